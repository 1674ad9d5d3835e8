"""`track diff`: how far apart two motions of one figure are; exit 1 above a tolerance."""

VERB = "diff"
HELP = ("compare two motions of one figure frame by frame: the largest and mean joint-position distance per "
        "joint and overall, the largest value difference per DOF (rotations modulo 2 pi); exit status 1 when "
        "the largest distance is above --tolerance, 0 otherwise; motions of different figures are refused "
        "unless --map renames the second's joints")
EXAMPLE = "track diff take1.bvh take2.bvh --tolerance 0.5% --json"

DEFAULT_TOLERANCE = "1e-6%"


def add_arguments(parser):
    from trackcore.commands._common import add_map, add_scale, count, positive

    parser.add_argument("first", help="a motion file")
    parser.add_argument("second", help="a motion file of the same figure")
    parser.add_argument("--tolerance", default=DEFAULT_TOLERANCE,
                        help="largest joint distance still 'the same': file units, or a percentage of the "
                             f"first figure's height (default {DEFAULT_TOLERANCE.replace('%', '%%')})")
    parser.add_argument("--rate", type=positive, metavar="HZ",
                        help="compare at this rate (default: the first motion's frames)")
    parser.add_argument("--top", type=count, default=5, metavar="N", help="joints and DOFs listed (default 5)")
    add_map(parser)
    add_scale(parser)
    parser.add_argument("--json", action="store_true", help="every figure as JSON")


def run(args):
    import math

    from trackcore.commands._common import check_sampling, length_units, print_json, read_pair
    from trackcore.display import resolve_tolerance
    from trackcore.diff import diff
    from trackcore.formats.budget import NODE_BYTES

    first, second = read_pair(args)
    check_sampling(first.sequence, args.rate, NODE_BYTES * (len(first.hierarchy) + len(second.hierarchy)))
    tolerance = resolve_tolerance(first.hierarchy, [], args.tolerance, "position")
    result = diff(first, second, args.rate)
    same = result.max_distance <= tolerance
    if args.json:
        print_json({"input": [args.first, args.second], **result.as_dict(), "tolerance": tolerance, "same": same,
                    "units": length_units(first.hierarchy, "rad")})
        return 0 if same else 1
    print(f"{result.frames} frames, {result.start:g}..{result.end:g} s: joint distance max "
          f"{result.max_distance:.6g}, mean {result.mean_distance:.6g} (tolerance {tolerance:.6g}): "
          f"{'same' if same else 'DIFFERENT'}")
    worst = sorted(result.joints.items(), key=lambda item: -item[1]["max"])[:args.top]
    for name, figures in worst:
        print(f"  joint {name}: max {figures['max']:.6g}, mean {figures['mean']:.6g}")
    rotational = first.hierarchy.is_rotational
    for name, gap in sorted(result.dofs.items(), key=lambda item: -item[1])[:args.top]:
        print(f"  dof {name}: max {math.degrees(gap):.6g} deg" if rotational(name) else f"  dof {name}: max {gap:.6g}")
    return 0 if same else 1
