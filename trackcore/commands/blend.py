"""`track blend`: go smoothly from one motion to another over an overlap."""

import math

from trackcore.commands._common import (add_json, add_map, add_output, add_scale, check_output, positive, print_json,
                                        read_pair, write_motion)

VERB = "blend"
HELP = ("blend A into B: B starts at T0 and over T0..T1 the result goes from A to B with the weight "
        "3u^2 - 2u^3 (rotations by the shorter arc); before T0 it is A, after T1 it is B. Both motions "
        "go through the Euler filter first. A and B must be of one figure (or --map renames B's joints)")
EXAMPLE = "track blend walk.bvh run.bvh walk-run.trk --overlap 3.5:4.0"
DEFAULT_TOLERANCE = 1e-4  # compose.blend's own, in track units (radians or file units), as the studio blends


def add_arguments(parser):
    parser.add_argument("first", help="motion A")
    parser.add_argument("second", help="motion B")
    add_output(parser)
    parser.add_argument("--overlap", required=True, metavar="T0:T1", help="the blend zone, in A's seconds")
    parser.add_argument("--mode", choices=("absolute", "relative"), default="absolute",
                        help="relative: B's root floor-plane translation and yaw start from A's at T0")
    parser.add_argument("--tolerance", type=positive,
                        help="largest error of the zone's keys: degrees for rotations, file units for the other "
                             f"tracks (default {math.degrees(DEFAULT_TOLERANCE):.2g} degrees and "
                             f"{DEFAULT_TOLERANCE:g} file units, the core's {DEFAULT_TOLERANCE:g} in track units)")
    parser.add_argument("--no-euler-filter", action="store_true", help="blend the rotation tracks as they are")
    add_map(parser)
    add_scale(parser)
    add_json(parser)


def run(args):
    from trackcore.compose import blend, root_heading, rotational_tracks
    from trackcore.errors import ParameterError
    from trackcore.euler import euler_filter

    try:
        start, end = (float(x) for x in args.overlap.split(":"))
    except ValueError:
        raise ParameterError(f"--overlap takes T0:T1 in seconds, not {args.overlap!r}") from None
    if not (math.isfinite(start) and math.isfinite(end)):
        raise ParameterError(f"--overlap {args.overlap}: both ends must be finite numbers of seconds")
    check_output(args.output, [args.first, args.second], args.in_place)
    first, second = read_pair(args)
    a, b = first.sequence, second.sequence
    if not args.no_euler_filter:
        a, b = euler_filter(a, first.hierarchy), euler_filter(b, second.hierarchy)
    rotational = rotational_tracks(first.hierarchy, a.names)
    if args.tolerance is None:
        tolerance, degrees, lengths = DEFAULT_TOLERANCE, math.degrees(DEFAULT_TOLERANCE), DEFAULT_TOLERANCE
    else:
        degrees = lengths = args.tolerance
        tolerance = {n: math.radians(degrees) if n in rotational else lengths for n in set(a.names) | set(b.names)}
    heading = root_heading(first.hierarchy)
    result = blend(a, b, start, end, rotational=rotational, tolerance=tolerance, mode=args.mode,
                   tracks=[n for n in heading if n], heading=heading)
    write_motion(args, first.replace(sequence=result))
    figures = {"input": [args.first, args.second], "output": args.output, "mode": args.mode,
               "overlap_s": [start, end], "tolerance_deg": degrees, "tolerance": lengths, "start_s": result.start,
               "end_s": result.end, "duration_s": result.duration, "keys": result.key_count()}
    if args.json:
        print_json(figures)
    else:
        print(f"blend over {start:g}..{end:g} s: {result.duration:g} s, {figures['keys']} keys; wrote {args.output}")
    return 0
