"""`track walk`: a walk of the built-in humanoid, written as .bvh or .trk."""

from trackcore.commands._common import (add_json, add_output, check_output, finite, positive, print_json,
                                        write_motion)

VERB = "walk"
HELP = ("walk the built-in humanoid at a speed (m/s) or normalized velocity RV along a straight line, "
        "a circle or waypoints, with planted feet; writes .bvh, .trk or .csv")
EXAMPLE = "track walk walk.bvh --speed 1.2 --duration 8 --path circle:4"


def add_arguments(parser):
    add_output(parser, help="output file (.bvh, .trk or .csv)")
    speed = parser.add_mutually_exclusive_group()
    speed.add_argument("--speed", type=finite, help="walking speed V in m/s")
    speed.add_argument("--rv", type=finite, help="normalized velocity RV = V / Ht, in (0, 3] (default: 1)")
    parser.add_argument("--height", type=positive, default=1.75, help="body height H in metres (default: 1.75)")
    parser.add_argument("--duration", type=positive, default=5.0, help="seconds (default: 5)")
    parser.add_argument("--path", default="straight", help="straight, circle:R (R < 0 turns right) or x,z;x,z;...")
    parser.add_argument("--rate", type=positive, default=100.0, help="frames per second (default: 100)")
    parser.add_argument("--param", action="append", default=[], metavar="NAME=VALUE",
                        help="a personification parameter, e.g. step_length=1.1 or knee_gain=1.2 "
                             "(see `track plugins`)")
    parser.add_argument("--params", metavar="FILE", help="parameters from a TOML or JSON file (flags win)")
    add_json(parser, "print the walk's figures as JSON")


def run(args):
    from trackcore import plugins
    from trackcore.errors import ParameterError
    from trackcore.figure import humanoid
    from trackcore.generator import create
    from trackcore.commands.sample import record_with_progress
    from trackcore.sequence import Motion

    check_output(args.output, [args.params] if args.params else [], args.in_place)
    walking = plugins.generators().get("walking")
    if walking is None:
        raise ParameterError("the walking generator is not registered (see `track plugins`)")
    base = walking.params.load(args.params) if args.params else None
    values = walking.params.parse(args.param, base=base)
    values.update(path=args.path)
    if args.speed is not None:
        values["speed"] = walking.params["speed"].coerce(args.speed)
    elif args.rv is not None:
        values["rv"] = walking.params["rv"].coerce(args.rv)
    figure = humanoid(args.height)
    generator = create("walking", figure, values)
    sequence = record_with_progress(generator, args.duration, args.rate, "walk")
    timing = generator.timing()
    write_motion(args, Motion(figure, sequence, source="walking",
                              meta={"generator": "walking", "frame_time": 1.0 / args.rate}))
    summary = {"output": args.output, "frames": int(sequence.times.size), "speed_m_s": generator.speed,
               "rv": generator.rv, "ht_m": generator.ht, "cycle_s": timing.cycle, "support_s": timing.support,
               "stride_m": timing.relative_length * generator.ht, "path": args.path, "rate_hz": args.rate}
    if args.json:
        print_json(summary)
    else:
        print(f"wrote {args.output}: {summary['frames']} frames, {generator.speed:.2f} m/s (RV {generator.rv:.2f}), "
              f"cycle {timing.cycle:.3f} s, stride {summary['stride_m']:.2f} m")
    return 0
