"""`track concat`: one motion after another."""

from trackcore.commands._common import (add_dofs, add_json, add_map, add_output, add_scale, check_output, finite,
                                        print_json, read_pair, write_motion)

VERB = "concat"
HELP = ("concatenate B after A (after --delay seconds): 'absolute' keeps B's values, 'relative' makes B's "
        "root floor-plane translation and yaw continue from A's end; --repeat N then doubles the result "
        "N times (2^N copies). A and B must be of one figure (or --map renames B's joints)")
EXAMPLE = "track concat walk.bvh walk.bvh walk4.trk --mode relative --repeat 1"


def add_arguments(parser):
    parser.add_argument("first", help="motion A")
    parser.add_argument("second", help="motion B")
    add_output(parser)
    parser.add_argument("--mode", choices=("absolute", "relative"), default="absolute")
    parser.add_argument("--delay", type=finite, default=0.0,
                        help="seconds between A's end and B's start (default 0: the end keys merge)")
    add_dofs(parser, "relative mode: tracks of B to continue, separated by commas "
                     "(default: the root's X and Z translation and Y rotation)")
    parser.add_argument("--repeat", type=int, default=0, help="concatenate the result with itself N times (0 to 16)")
    add_map(parser)
    add_scale(parser)
    add_json(parser)


def run(args):
    from trackcore.compose import concat, repeat, root_heading
    from trackcore.errors import ParameterError

    if not 0 <= args.repeat <= 16:
        raise ParameterError("--repeat must be between 0 and 16")
    check_output(args.output, [args.first, args.second], args.in_place)
    first, second = read_pair(args)
    heading = root_heading(first.hierarchy)
    tracks = args.dofs or [n for n in heading if n]
    options = {"mode": args.mode, "delay": args.delay, "tracks": tracks, "heading": heading}
    result = repeat(concat(first.sequence, second.sequence, **options), args.repeat, **options)
    write_motion(args, first.replace(sequence=result))
    figures = {"input": [args.first, args.second], "output": args.output, "mode": args.mode,
               "delay_s": args.delay, "repeat": args.repeat, "start_s": result.start, "end_s": result.end,
               "duration_s": result.duration, "keys": result.key_count()}
    if args.json:
        print_json(figures)
    else:
        print(f"{args.mode} concatenation: {result.duration:g} s, {figures['keys']} keys; wrote {args.output}")
    return 0
