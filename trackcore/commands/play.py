"""`track play`: publish a motion file on the bus in real time."""

from trackcore.commands._common import add_scale, positive, read_motion

VERB = "play"
HELP = "publish a motion file (.bvh, .trk) on the bus in real time at its own rate: skeleton, then frames"
EXAMPLE = "track play walk.bvh --loop --speed 0.5"


def add_arguments(parser):
    parser.add_argument("file", help="motion file to play")
    parser.add_argument("--figure", help="figure name on the bus (default: the file's name without extension, "
                        "other characters than A-Z a-z 0-9 _ - . made _)")
    parser.add_argument("--loop", action="store_true", help="start again at the end, until stopped")
    parser.add_argument("--speed", type=positive, default=1.0, help="playback speed factor (default 1)")
    parser.add_argument("--wait", type=float, default=0.0, metavar="SECONDS",
                        help="wait up to this long for a subscriber to the frames before starting")
    parser.add_argument("--name", help="node id on the bus (default: play-<figure>-<pid>)")
    parser.add_argument("--json", action="store_true", help="print JSON lines when ready and when done")
    add_scale(parser)


def run(args):
    import math
    import os
    from pathlib import Path

    from trackcore.bus import Publisher, wire
    from trackcore.errors import ParameterError
    from trackcore.nodes.lifecycle import event, status, stop_on_signals
    from trackcore.nodes.player import play

    if not (math.isfinite(args.speed) and math.isfinite(args.wait) and args.wait >= 0):
        raise ParameterError(f"--speed {args.speed:g}, --wait {args.wait:g}: must be finite, --wait not negative")
    figure = wire.checked_name(args.figure, "--figure") if args.figure else wire.safe_name(Path(args.file).stem)
    node = wire.checked_name(args.name, "--name") if args.name else wire.safe_name(f"play-{figure}-{os.getpid()}")
    motion = read_motion(args.file, args.scale)
    stopping = []
    stop_on_signals(lambda: stopping.append(True))
    with Publisher(node) as publisher:
        waited = publisher.wait_for_subscriber(f"frame/{figure}", args.wait) if args.wait else None
        event(args.json, event="ready", input=args.file, figure=figure, frames=len(motion.sequence.times),
              rate_hz=motion.sequence.rate, subscriber=waited)
        every = max(1, round(motion.sequence.rate or 1))
        sent = play(motion, publisher, figure, loop=args.loop, speed=args.speed,
                    stopped=lambda: bool(stopping),
                    progress=lambda n, count: n % every or status(f"play {figure}: frame {n % count + 1}/{count}", "\r"))
        status("")
        event(args.json, event="done", figure=figure, sent=sent, dropped=publisher.dropped)
    return 0
