"""`track plot`: value (and slope) curves of tracks as a PNG."""

from trackcore.commands._common import add_dofs, add_json, add_map, add_scale, check_output, print_json, read_motion

VERB = "plot"
HELP = ("draw tracks of a motion file as a PNG: value curves with keys marked, optionally slopes, "
        "optionally a second motion of the same figure overlaid; time in seconds, angles in degrees")
EXAMPLE = "track plot walk.bvh --dofs LeftKnee.Xrotation,RightKnee.Xrotation --compare walk.trk --out fig.png"


def add_arguments(parser):
    parser.add_argument("input", help="a motion file")
    parser.add_argument("--out", required=True, help="the PNG to write (atomically, never over an input)")
    add_dofs(parser, "tracks to draw, separated by commas (default: the 4 that move most)")
    parser.add_argument("--slopes", action="store_true", help="add a column of slope curves")
    parser.add_argument("--compare", metavar="OTHER", help="a second motion of the same figure, drawn over the first")
    add_map(parser)
    add_scale(parser)
    parser.add_argument("--no-keys", action="store_true", help="do not mark the keys")
    parser.add_argument("--width", type=int, default=1200, help="width in pixels (default 1200)")
    parser.add_argument("--height", type=int, help="height in pixels (default: 100 + 220 per track)")
    parser.add_argument("--title", help="a title above the plot")
    add_json(parser, "print the output path, size and tracks as JSON")


def run(args):
    from pathlib import Path

    from trackcore.errors import ParameterError
    from trackcore.plot import plot_tracks
    from trackcore.same_figure import read_joint_map, require_same_figure

    for name, value in (("--width", args.width), ("--height", args.height)):
        if value is not None and not 100 <= value <= 10000:
            raise ParameterError(f"{name} must be between 100 and 10000 pixels")
    if args.map and not args.compare:
        raise ParameterError("--map goes with --compare")
    inputs = [args.input] + ([args.compare] if args.compare else [])
    check_output(args.out, inputs, None)
    first = read_motion(args.input, args.scale)
    motions = {Path(args.input).name: first}
    if args.compare:
        mapping = read_joint_map(args.map) if args.map else None
        other = require_same_figure(first, read_motion(args.compare, args.scale), (args.input, args.compare), mapping)
        label = Path(args.compare).name
        motions[label if label not in motions else args.compare] = other
    info = plot_tracks(motions, args.dofs, args.out, slopes=args.slopes, keys=not args.no_keys,
                       width=args.width, height=args.height, title=args.title)
    figures = {"input": inputs[0] if len(inputs) == 1 else inputs, "output": info["out"], "width": info["width"],
               "height": info["height"], "dofs": info["dofs"]}
    if args.json:
        print_json(figures)
    else:
        print(f"wrote {figures['output']} ({figures['width']}x{figures['height']}): {', '.join(figures['dofs'])}")
    return 0
