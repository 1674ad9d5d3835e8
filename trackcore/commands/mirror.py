"""`track mirror`: a motion reflected left to right, joints paired by name."""

from trackcore.commands._common import add_output, add_scale, check_output, write_motion

VERB = "mirror"
HELP = ("mirror a motion through the plane normal to --axis (x: the figure's left-right), swapping left and "
        "right joints; pairs come from the names (Left/Right, L/R, l_/r_, .L/.R; docs/cli.md) or a --map file")
EXAMPLE = "track mirror walk.bvh walk-mirrored.bvh --map pairs.toml"


def add_arguments(parser):
    parser.add_argument("input", help="a motion file")
    add_output(parser, help="where to write the mirrored motion")
    add_scale(parser)
    parser.add_argument("--axis", choices=("x", "y", "z"), default="x",
                        help="the world axis the reflection flips (default x)")
    parser.add_argument("--map", metavar="FILE",
                        help='a TOML or JSON file whose [pairs] table pairs joints: LHipJoint = "RHipJoint"')
    parser.add_argument("--json", action="store_true", help="print the pairs used as JSON")


def run(args):
    from trackcore.commands._common import print_json, read_motion
    from trackcore.mirror import joint_pairs, mirror, read_map

    check_output(args.output, [args.input] + ([args.map] if args.map else []), args.in_place)
    motion = read_motion(args.input, args.scale)
    pairs = read_map(args.map) if args.map else None
    mirrored = mirror(motion, args.axis, pairs)
    write_motion(args, mirrored)
    used = {a: b for a, b in joint_pairs(motion.hierarchy, pairs).items() if a != b}
    if args.json:
        print_json({"input": args.input, "output": args.output, "axis": args.axis, "pairs": used,
                    "unpaired": [j for j in motion.hierarchy.joint_names if j not in used]})
    else:
        print(f"mirrored through {args.axis} = 0, {len(used) // 2} left/right pairs; wrote {args.output}")
    return 0
