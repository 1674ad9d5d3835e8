"""`track trim`: keep a span of a motion, the curves unchanged on it."""

from trackcore.commands._common import add_output, add_scale, check_output, write_motion

VERB = "trim"
HELP = ("keep the span --from T --to T (seconds) or --frames A:B of a motion; keys are inserted at the cuts "
        "from the curves, so the trimmed motion equals the original on the span")
EXAMPLE = "track trim walk.bvh step.bvh --from 1.2 --to 2.4"


def add_arguments(parser):
    parser.add_argument("input", help="a motion file")
    add_output(parser, help="where to write the trimmed motion (any motion format)")
    add_scale(parser)
    parser.add_argument("--from", dest="start", type=float, metavar="T", help="first instant kept (seconds)")
    parser.add_argument("--to", dest="end", type=float, metavar="T", help="last instant kept (seconds)")
    parser.add_argument("--frames", metavar="A:B",
                        help="frames A (included) to B (excluded) at the nominal rate, instead of --from/--to")
    parser.add_argument("--rebase", action="store_true", help="shift the kept span to start at 0 s")
    parser.add_argument("--json", action="store_true", help="print the result as JSON")


def run(args):
    from trackcore.commands._common import frame_range, print_json, read_motion
    from trackcore.errors import ParameterError
    from trackcore.trim import trim

    check_output(args.output, [args.input], args.in_place)
    motion = read_motion(args.input, args.scale)
    sequence = motion.sequence
    if args.frames is not None:
        if args.start is not None or args.end is not None:
            raise ParameterError("give --frames or --from/--to, not both")
        times = sequence.frame_times()
        numbers = frame_range(args.frames, times.size)
        if numbers.size < 2:
            raise ParameterError(f"--frames {args.frames}: select at least two of the {times.size} frames")
        start, end = float(times[numbers[0]]), float(times[numbers[-1]])
    else:
        start = sequence.start if args.start is None else args.start
        end = sequence.end if args.end is None else args.end
    trimmed = trim(sequence, start, end, rebase=args.rebase)
    write_motion(args, motion.replace(sequence=trimmed), timing=False)
    result = {"input": args.input, "output": args.output, "from_s": start, "to_s": end, "start_s": trimmed.start,
              "end_s": trimmed.end,
              "frames": int(trimmed.frame_times().size), "keys_before": sequence.key_count(),
              "keys_after": trimmed.key_count()}
    if args.json:
        print_json(result)
    else:
        print(f"kept {start:g}..{end:g} s ({result['frames']} frames, {result['keys_after']} keys); "
              f"wrote {args.output}")
    return 0

