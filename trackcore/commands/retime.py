"""`track retime`: move key times: single, shift, or squeeze and stretch."""

from trackcore.commands._common import (add_dofs, add_json, add_output, add_scale, check_output, finite, print_json,
                                        read_motion, write_motion)

VERB = "retime"
HELP = ("move key times: 'single' moves one key between its neighbours; 'shift' moves it with every key "
        "before (or after) it; 'squeeze-stretch' remaps [left, at] onto [left, to] and [at, right] onto "
        "[to, right], scaling slopes so the motion gets faster or slower; on every track or on --dofs")
EXAMPLE = "track retime walk.bvh walk-fast.trk --mode squeeze-stretch --at 2.0 --to 1.5 --left 0 --right 4"


def add_arguments(parser):
    parser.add_argument("input", help="the motion file")
    add_output(parser, help="where to write the retimed motion (.bvh only when it still starts at 0 s)")
    add_scale(parser)
    parser.add_argument("--mode", choices=("single", "shift", "squeeze-stretch"), required=True)
    parser.add_argument("--at", type=finite, required=True, help="the instant to move (seconds)")
    parser.add_argument("--to", type=finite, required=True, help="where it goes (seconds)")
    parser.add_argument("--left", type=finite, help="squeeze-stretch: left limit TL (default: the start)")
    parser.add_argument("--right", type=finite, help="squeeze-stretch: right limit TR (default: the end)")
    parser.add_argument("--side", choices=("before", "after"), default="before",
                        help="shift: move the keys before (default) or after the instant")
    add_dofs(parser, "tracks to retime, separated by commas (default: all)")
    add_json(parser)


def run(args):
    from trackcore import edit
    from trackcore.errors import EditError

    check_output(args.output, [args.input], args.in_place)
    motion = read_motion(args.input, args.scale)
    sequence = motion.sequence
    dofs = args.dofs
    if args.mode != "squeeze-stretch" and (args.left is not None or args.right is not None):
        raise EditError("--left and --right go with --mode squeeze-stretch")
    if args.mode == "single":
        retimed = edit.move_key(sequence, args.at, args.to, dofs)
    elif args.mode == "shift":
        retimed = edit.shift_keys(sequence, args.at, args.to, args.side, dofs)
    else:
        retimed = edit.squeeze_stretch(sequence, args.at, args.to, args.left, args.right, dofs)
    write_motion(args, motion.replace(sequence=retimed))
    result = {"input": args.input, "output": args.output, "mode": args.mode, "at_s": args.at, "to_s": args.to,
              "start_s": retimed.start, "end_s": retimed.end, "duration_before_s": sequence.duration,
              "duration_after_s": retimed.duration, "keys": retimed.key_count()}
    if args.json:
        print_json(result)
    else:
        print(f"{args.mode}: {args.at:g} s -> {args.to:g} s; now {retimed.start:g}..{retimed.end:g} s; "
              f"wrote {args.output}")
    return 0
