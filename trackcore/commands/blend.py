"""`track blend`: go smoothly from one motion to another over an overlap."""

VERB = "blend"
HELP = ("blend A into B: B starts at T0 and over T0..T1 the result goes from A to B with the weight "
        "3u^2 - 2u^3 (rotations by the shorter arc); before T0 it is A, after T1 it is B. Both motions "
        "go through the Euler filter first")
EXAMPLE = "track blend walk.bvh run.bvh walk-run.trk --overlap 3.5:4.0"


def add_arguments(parser):
    parser.add_argument("first", help="motion A")
    parser.add_argument("second", help="motion B")
    parser.add_argument("output", help="where to write the result")
    parser.add_argument("--overlap", required=True, metavar="T0:T1", help="the blend zone, in A's seconds")
    parser.add_argument("--mode", choices=("absolute", "relative"), default="absolute",
                        help="relative: B's root floor-plane translation and yaw start from A's at T0")
    parser.add_argument("--tolerance", type=float, default=1e-4,
                        help="largest error of the zone's keys (radians or file units, default 1e-4)")
    parser.add_argument("--no-euler-filter", action="store_true", help="blend the rotation tracks as they are")
    parser.add_argument("--json", action="store_true", help="print the result as JSON")


def run(args):
    import json

    from trackcore import formats
    from trackcore.compose import blend, root_heading, rotational_tracks
    from trackcore.errors import ParameterError
    from trackcore.euler import euler_filter

    try:
        start, end = (float(x) for x in args.overlap.split(":"))
    except ValueError:
        raise ParameterError(f"--overlap takes T0:T1 in seconds, not {args.overlap!r}") from None
    if not args.tolerance > 0:
        raise ParameterError("--tolerance must be positive")
    first, second = formats.read(args.first), formats.read(args.second)
    a, b = first.sequence, second.sequence
    if not args.no_euler_filter:
        a, b = euler_filter(a, first.hierarchy), euler_filter(b, second.hierarchy)
    heading = root_heading(first.hierarchy)
    result = blend(a, b, start, end, rotational=rotational_tracks(first.hierarchy, a.names),
                   tolerance=args.tolerance, mode=args.mode, tracks=[n for n in heading if n], heading=heading)
    formats.write(args.output, first.replace(sequence=result))
    figures = {"output": args.output, "mode": args.mode, "overlap": [start, end], "start": result.start, "end": result.end,
               "duration": result.duration, "keys": result.key_count()}
    if args.json:
        print(json.dumps(figures))
    else:
        print(f"blend over {start:g}..{end:g} s: {result.duration:g} s, {figures['keys']} keys; wrote {args.output}")
    return 0
