"""`track concat`: one motion after another."""

VERB = "concat"
HELP = ("concatenate B after A (after --delay seconds): 'absolute' keeps B's values, 'relative' makes B's "
        "root floor-plane translation and yaw continue from A's end; --repeat N then doubles the result "
        "N times (2^N copies)")
EXAMPLE = "track concat walk.bvh walk.bvh walk4.trk --mode relative --repeat 1"


def add_arguments(parser):
    parser.add_argument("first", help="motion A")
    parser.add_argument("second", help="motion B")
    parser.add_argument("output", help="where to write the result")
    parser.add_argument("--mode", choices=("absolute", "relative"), default="absolute")
    parser.add_argument("--delay", type=float, default=0.0,
                        help="seconds between A's end and B's start (default 0: the end keys merge)")
    parser.add_argument("--tracks", help="relative mode: comma-separated tracks of B to continue "
                                         "(default: the root's X and Z translation and Y rotation)")
    parser.add_argument("--repeat", type=int, default=0, help="concatenate the result with itself N times")
    parser.add_argument("--json", action="store_true", help="print the result as JSON")


def run(args):
    import json

    from trackcore import formats
    from trackcore.compose import concat, repeat, root_heading
    from trackcore.errors import ParameterError

    if args.repeat < 0 or args.repeat > 16:
        raise ParameterError("--repeat must be between 0 and 16")
    first, second = formats.read(args.first), formats.read(args.second)
    heading = root_heading(first.hierarchy)
    tracks = [t.strip() for t in args.tracks.split(",")] if args.tracks else [n for n in heading if n]
    options = {"mode": args.mode, "delay": args.delay, "tracks": tracks, "heading": heading}
    result = repeat(concat(first.sequence, second.sequence, **options), args.repeat, **options)
    formats.write(args.output, first.replace(sequence=result))
    figures = {"output": args.output, "mode": args.mode, "delay": args.delay, "repeat": args.repeat,
               "start": result.start, "end": result.end, "duration": result.duration,
               "keys": result.key_count()}
    if args.json:
        print(json.dumps(figures))
    else:
        print(f"{args.mode} concatenation: {result.duration:g} s, {figures['keys']} keys; wrote {args.output}")
    return 0
