"""`track retime`: move key times: single, shift, or squeeze and stretch."""

VERB = "retime"
HELP = ("move key times: 'single' moves one key between its neighbours; 'shift' moves it with every key "
        "before (or after) it; 'squeeze-stretch' remaps [left, at] onto [left, to] and [at, right] onto "
        "[to, right], scaling slopes so the motion gets faster or slower; on every track or on --dofs")
EXAMPLE = "track retime walk.bvh walk-fast.trk --mode squeeze-stretch --at 2.0 --to 1.5 --left 0 --right 4"


def add_arguments(parser):
    parser.add_argument("file", help="the motion file")
    parser.add_argument("output", help="where to write the retimed motion")
    parser.add_argument("--mode", choices=("single", "shift", "squeeze-stretch"), required=True)
    parser.add_argument("--at", type=float, required=True, help="the instant to move (seconds)")
    parser.add_argument("--to", type=float, required=True, help="where it goes (seconds)")
    parser.add_argument("--left", type=float, help="squeeze-stretch: left limit TL (default: the start)")
    parser.add_argument("--right", type=float, help="squeeze-stretch: right limit TR (default: the end)")
    parser.add_argument("--side", choices=("before", "after"), default="before",
                        help="shift: move the keys before (default) or after the instant")
    parser.add_argument("--dofs", action="append", help="tracks to retime (comma-separated; default: all)")
    parser.add_argument("--json", action="store_true", help="print the result as JSON")


def run(args):
    import json

    from trackcore import edit, formats
    from trackcore.commands.edit import dof_list
    from trackcore.errors import EditError

    motion = formats.read(args.file)
    sequence = motion.sequence
    dofs = dof_list(args.dofs)
    if args.mode != "squeeze-stretch" and (args.left is not None or args.right is not None):
        raise EditError("--left and --right go with --mode squeeze-stretch")
    if args.mode == "single":
        retimed = edit.move_key(sequence, args.at, args.to, dofs)
    elif args.mode == "shift":
        retimed = edit.shift_keys(sequence, args.at, args.to, args.side, dofs)
    else:
        retimed = edit.squeeze_stretch(sequence, args.at, args.to, args.left, args.right, dofs)
    formats.write(args.output, motion.replace(sequence=retimed))
    result = {"output": args.output, "mode": args.mode, "at": args.at, "to": args.to,
              "start": retimed.start, "end": retimed.end, "duration_before": sequence.duration,
              "duration_after": retimed.duration, "keys": retimed.key_count()}
    if args.json:
        print(json.dumps(result))
    else:
        print(f"{args.mode}: {args.at:g} s -> {args.to:g} s; now {retimed.start:g}..{retimed.end:g} s; "
              f"wrote {args.output}")
    return 0
