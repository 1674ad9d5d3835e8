"""`track sample`: record any registered generator into a motion file (batch, no bus)."""

import sys

from trackcore.commands._common import add_json, add_output, check_output, positive, print_json, write_motion

VERB = "sample"
HELP = ("run a registered generator for a duration on the built-in humanoid and write what it "
        "produced (values and velocities as keys) to .bvh, .trk or .csv")
EXAMPLE = "track sample walking walk.trk --duration 5 --param rv=1.5 --param path=circle:3"


def add_arguments(parser):
    parser.add_argument("generator", help="a generator name, as `track plugins` lists them")
    add_output(parser, help="output file (.bvh, .trk or .csv)")
    parser.add_argument("--duration", type=positive, default=5.0, help="seconds to record (default: 5)")
    parser.add_argument("--rate", type=positive, default=100.0, help="samples per second (default: 100)")
    parser.add_argument("--height", type=positive, default=1.75, help="humanoid height in metres (default: 1.75)")
    parser.add_argument("--param", action="append", default=[], metavar="NAME=VALUE",
                        help="a generator parameter (repeatable); see `track plugins`")
    parser.add_argument("--params", metavar="FILE", help="parameters from a TOML or JSON file (--param wins)")
    add_json(parser, "print what was written as JSON")


class _Progress:
    """A generator seen through a progress line on the terminal (stderr), updated every tenth."""

    def __init__(self, generator, duration, label):
        self.generator, self.duration, self.label, self.shown = generator, duration, label, -1
        self.dofs = generator.dofs

    def step(self, t, dt, inputs):
        tenth = int(10 * t / self.duration) if self.duration else 10
        if tenth != self.shown:
            self.shown = tenth
            print(f"\r{self.label}: {t:.1f} of {self.duration:g} s", end="", file=sys.stderr, flush=True)
        return self.generator.step(t, dt, inputs)


def record_with_progress(generator, duration, rate, label):
    """``record`` a generator, with a progress line when stderr is a terminal (quiet when piped)."""
    from trackcore.formats.budget import TRACK_BYTES, check_fits
    from trackcore.sequence import frame_count, record

    check_fits(frame_count(duration, rate, "--rate"), TRACK_BYTES * len(generator.dofs),
               f"{duration:g} s at {rate:g} Hz")
    if not sys.stderr.isatty():
        return record(generator, duration, rate)
    sequence = record(_Progress(generator, duration, label), duration, rate)
    print(f"\r{label}: {duration:g} of {duration:g} s", file=sys.stderr, flush=True)
    return sequence


def run(args):
    from trackcore import plugins
    from trackcore.errors import ParameterError
    from trackcore.figure import humanoid
    from trackcore.generator import create
    from trackcore.sequence import Motion

    check_output(args.output, [args.params] if args.params else [], args.in_place)
    found = plugins.generators()
    if args.generator not in found:
        raise ParameterError(f"no generator named {args.generator!r} (registered: {', '.join(sorted(found))})")
    schema = found[args.generator].params
    values = schema.load(args.params) if args.params else schema.defaults()
    values = schema.parse(args.param, base=values)
    figure = humanoid(args.height)
    generator = create(args.generator, figure, values)
    sequence = record_with_progress(generator, args.duration, args.rate, f"sample {args.generator}")
    write_motion(args, Motion(figure, sequence, source=args.generator,
                              meta={"generator": args.generator, "frame_time": 1.0 / args.rate}))
    summary = {"output": args.output, "generator": args.generator, "frames": int(sequence.times.size),
               "duration_s": sequence.duration, "rate_hz": args.rate}
    if args.json:
        print_json(summary)
    else:
        print(f"wrote {args.output} ({summary['frames']} frames of {args.generator} at {args.rate:g} Hz)")
    return 0
