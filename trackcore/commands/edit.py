"""`track edit`: insert, remove or change a key of one track or of every track at an instant."""

from trackcore.commands._common import (add_dofs, add_json, add_output, add_scale, check_output, finite, print_json,
                                        read_motion, write_motion)

VERB = "edit"
HELP = ("edit the key at an instant: set its value, slope or slope mode, insert a key (value taken from "
        "the curve unless given) or remove it; on the tracks named by --dofs, else on every track keyed "
        "there. Values in degrees for rotations, slopes in degrees (or units) per second")
EXAMPLE = "track edit walk.bvh walk-edited.trk --dofs LeftKnee.Xrotation --at 1.25 --value 40"


def add_arguments(parser):
    parser.add_argument("input", help="the motion file to edit")
    add_output(parser, help="where to write the edited motion")
    add_scale(parser)
    add_dofs(parser, "tracks to edit, separated by commas (default: every track keyed at --at)")
    parser.add_argument("--at", type=finite, required=True, help="the key's time in seconds")
    what = parser.add_mutually_exclusive_group(required=True)
    what.add_argument("--value", type=finite, help="set the key's value")
    what.add_argument("--slope", type=finite, help="set the key's slope (the key becomes FREE)")
    what.add_argument("--mode", help="set the slope mode: cardinal, clamped, flat, linear, free, stepped")
    what.add_argument("--insert", action="store_true", help="insert a key (with --insert-value to give its value)")
    what.add_argument("--remove", action="store_true", help="remove the key")
    parser.add_argument("--insert-value", type=finite, help="the value of an inserted key (default: the curve's)")
    add_json(parser, "print what was edited as JSON")


def display_scale(hierarchy, name):
    """Factor from a person's units (degrees for rotations) to the track's (radians)."""
    import math

    if hierarchy.is_rotational(name):
        return math.pi / 180.0
    return 1.0


def run(args):
    from trackcore import edit
    from trackcore.errors import EditError

    check_output(args.output, [args.input], args.in_place)
    motion = read_motion(args.input, args.scale)
    sequence, hierarchy = motion.sequence, motion.hierarchy
    dofs = args.dofs
    if args.insert_value is not None and not args.insert:
        raise EditError("--insert-value goes with --insert")
    if args.insert:
        names = dofs or sequence.names
        value = None if args.insert_value is None else \
            {n: args.insert_value * display_scale(hierarchy, n) for n in names}
        edited = edit.insert_key(sequence, args.at, names, value=value)
        action = "insert"
    elif args.remove:
        edited, action = edit.remove_key(sequence, args.at, dofs), "remove"
    elif args.mode is not None:
        edited, action = edit.set_mode(sequence, args.at, args.mode, dofs), "mode"
    else:
        given = args.value if args.value is not None else args.slope
        names = dofs or [n for n in sequence.names if edit.keys_of(sequence, n).find(args.at) is not None]
        scaled = {n: given * display_scale(hierarchy, n) for n in names}
        if args.value is not None:
            edited, action = edit.set_value(sequence, args.at, scaled, names or None), "value"
        else:
            edited, action = edit.set_slope(sequence, args.at, scaled, names or None), "slope"
    write_motion(args, motion.replace(sequence=edited))
    changed = [n for n in edited.names if n in sequence.channels and _differs(sequence, edited, n)]
    result = {"input": args.input, "output": args.output, "action": action, "at_s": args.at, "tracks": changed,
              "keys_before": sequence.key_count(), "keys_after": edited.key_count()}
    if args.json:
        print_json(result)
    else:
        print(f"{action} at {args.at:g} s on {len(changed)} track(s); {result['keys_before']} -> "
              f"{result['keys_after']} keys; wrote {args.output}")
    return 0


def _differs(before, after, name):
    import numpy as np

    a, b = before.channels[name], after.channels[name]
    if a is b:  # an edit shares the tracks it leaves alone
        return False
    if a.index.size != b.index.size:
        return True
    return not (np.array_equal(before.times[a.index], after.times[b.index]) and np.array_equal(a.values, b.values)
                and np.array_equal(a.slopes, b.slopes) and np.array_equal(a.modes, b.modes))
