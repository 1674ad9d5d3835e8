"""`track plot`: value (and slope) curves of tracks as a PNG."""

VERB = "plot"
HELP = ("draw tracks of a motion file as a PNG: value curves with keys marked, optionally slopes, "
        "optionally a second file overlaid; time in seconds, angles in degrees")
EXAMPLE = "track plot walk.bvh --dofs LeftKnee.Xrotation,RightKnee.Xrotation --compare walk.trk --out fig.png"


def add_arguments(parser):
    parser.add_argument("file", help="a motion file")
    parser.add_argument("--out", required=True, help="the PNG to write")
    parser.add_argument("--dofs", help="comma-separated track names (default: the 4 that move most)")
    parser.add_argument("--slopes", action="store_true", help="add a column of slope curves")
    parser.add_argument("--compare", metavar="OTHER", help="a second motion file drawn over the first")
    parser.add_argument("--no-keys", action="store_true", help="do not mark the keys")
    parser.add_argument("--width", type=int, default=1200, help="width in pixels (default 1200)")
    parser.add_argument("--height", type=int, help="height in pixels (default: 100 + 220 per track)")
    parser.add_argument("--title", help="a title above the plot")
    parser.add_argument("--json", action="store_true", help="print the output path, size and tracks as JSON")


def run(args):
    import json
    from pathlib import Path

    from trackcore import formats
    from trackcore.errors import ParameterError
    from trackcore.plot import plot_tracks

    for name, value in (("--width", args.width), ("--height", args.height)):
        if value is not None and not 100 <= value <= 10000:
            raise ParameterError(f"{name} must be between 100 and 10000 pixels")
    motions = {Path(args.file).name: formats.read(args.file)}
    if args.compare:
        label = Path(args.compare).name
        motions[label if label not in motions else args.compare] = formats.read(args.compare)
    dofs = None if not args.dofs else [d.strip() for d in args.dofs.split(",") if d.strip()]
    info = plot_tracks(motions, dofs, args.out, slopes=args.slopes, keys=not args.no_keys,
                       width=args.width, height=args.height, title=args.title)
    if args.json:
        print(json.dumps(info))
    else:
        print(f"wrote {info['out']} ({info['width']}x{info['height']}): {', '.join(info['dofs'])}")
    return 0
