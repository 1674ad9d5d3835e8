"""`track run`: a generator, live on the bus."""

VERB = "run"
HELP = ("run a generator live: publish its skeleton and frames at --rate, read input/* events and "
        "control/<name> parameter changes; GENERATOR is a registered name or module:Class")
EXAMPLE = "track run walking --param rv=1.2 --drive tz=rv:0.2:2.5 --record walk.trk"


def add_arguments(parser):
    parser.add_argument("generator", help="registered generator name (see `track plugins`) or module:Class")
    parser.add_argument("--param", action="append", default=[], metavar="K=V", help="parameter value (repeatable)")
    parser.add_argument("--drive", action="append", default=[], metavar="AXIS=PARAM:LOW:HIGH",
                        help="drive PARAM from an input axis (tx ty tz rx ry rz) in [-1, 1] (repeatable)")
    parser.add_argument("--figure", help="figure name on the bus (default: the generator's name)")
    parser.add_argument("--name", help="node id, and the NAME of control/NAME (default: the figure)")
    parser.add_argument("--rate", type=float, default=100.0, help="frames per second (default 100)")
    parser.add_argument("--duration", type=float, help="stop after this many seconds (default: run until stopped)")
    parser.add_argument("--height", type=float, help="height of the built-in humanoid in metres")
    parser.add_argument("--record", metavar="FILE", help="also write what was published to FILE (.trk, .bvh)")
    parser.add_argument("--json", action="store_true", help="print JSON lines when ready and when done")


def run(args):
    import math
    import sys

    from trackcore import formats
    from trackcore.bus import Publisher, Subscriber, wire
    from trackcore.errors import ParameterError
    from trackcore.figure import humanoid
    from trackcore.nodes.lifecycle import event, status, stop_on_signals
    from trackcore.nodes.runner import AxisMap, Runner, load_generator

    for option, value in (("--rate", args.rate), ("--duration", args.duration), ("--height", args.height)):
        if value is not None and not (math.isfinite(value) and value > 0):
            raise ParameterError(f"{option} {value}: must be a positive number")
    mappings = [AxisMap.parse(text) for text in args.drive]
    generator = load_generator(args.generator, humanoid(args.height), args.param)
    figure = wire.checked_name(args.figure, "--figure") if args.figure else wire.safe_name(generator.name)
    node = wire.checked_name(args.name, "--name") if args.name else figure
    stopping = []
    stop_on_signals(lambda: stopping.append(True))

    def behind(seconds, n):
        event(args.json, event="behind", behind_s=round(seconds, 3), frame=n)
        print(f"track: warning: run {figure} is {seconds:.2f} s behind real time at frame {n}: its steps take "
              f"longer than 1/{args.rate:g} s; lower --rate or lighten the generator", file=sys.stderr, flush=True)

    with Publisher(node) as publisher, Subscriber(["input/", f"control/{node}"]) as subscriber:
        runner = Runner(generator, publisher, subscriber, figure, node, args.rate, mappings,
                        keep=bool(args.record), on_behind=behind)
        event(args.json, event="ready", figure=figure, node=node, dofs=len(runner.skeleton["dofs"]))
        status(f"run {generator.name} as {figure} at {args.rate:g} Hz (Ctrl-C stops)")
        sent = runner.run(lambda: bool(stopping), args.duration)
    if args.record:
        formats.write(args.record, runner.recorded())
    event(args.json, event="done", sent=sent, refused=runner.refused, late=runner.late, output=args.record)
    return 0
