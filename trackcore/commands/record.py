"""`track record`: the headless recorder daemon."""

VERB = "record"
HELP = ("record figures from the bus: an append-only journal while recording (synced twice a second), "
        "a .trk take per figure, source and skeleton when stopped (SIGINT/SIGTERM); exit status 2 if a take "
        "could not be written (its journal is kept for `track recover`)")
EXAMPLE = "track record --figure walker --out takes/ --bvh"


def add_arguments(parser):
    parser.add_argument("--out", required=True, help="directory for journals and takes")
    parser.add_argument("--figure", help="record only this figure (default: every figure)")
    parser.add_argument("--bvh", action="store_true", help="also write each take as .bvh")
    parser.add_argument("--compress", metavar="TOLERANCE",
                        help="compress each take, keeping every joint within TOLERANCE of its recorded "
                             "position: a length in the figure's units, or a share of its height like 1%%")
    parser.add_argument("--max-jump", type=float, metavar="SECONDS",
                        help="a frame further than this after its take's last one starts a new take if "
                             "the next frame follows it, else it is a stray, dropped (default 10)")
    parser.add_argument("--name", help="node id on the bus (default: record-<pid>)")
    parser.add_argument("--json", action="store_true",
                        help="print JSON lines: ready, each take, warnings, errors, stopped")


def run(args):
    import math
    import os
    import sys

    from trackcore.bus import Publisher, Subscriber, wire
    from trackcore.errors import ParameterError
    from trackcore.nodes.lifecycle import event, status, stop_on_signals
    from trackcore.nodes.recorder import MAX_JUMP, Recorder, record

    max_jump = MAX_JUMP if args.max_jump is None else args.max_jump
    if not (math.isfinite(max_jump) and max_jump > 0):
        raise ParameterError(f"--max-jump {max_jump}: must be a positive number of seconds")
    figure = wire.checked_name(args.figure, "--figure") if args.figure else None
    node = wire.checked_name(args.name, "--name") if args.name else f"record-{os.getpid()}"
    compress = _compressor(args.compress) if args.compress is not None else None
    stopping = []
    stop_on_signals(lambda: stopping.append(True))
    topics = [f"frame/{figure}" if figure else "frame/", "heartbeat/"]

    def report(fields):
        event(args.json, **fields)
        if fields["event"] == "take":
            status(f"take: {', '.join(fields['paths'])} ({fields['frames']} frames, {fields['lost']} lost)")
        elif fields["event"] in ("error", "warning"):
            print(f"track: {fields['event']}: {fields['message']}", file=sys.stderr, flush=True)
        else:
            status(f"{fields['figure']}: writing again into {fields['journal']}")

    with Subscriber(topics) as subscriber, Publisher(node) as publisher:
        recorder = Recorder(subscriber, args.out, bvh=args.bvh, compress=compress, max_jump=max_jump,
                            report=report)
        event(args.json, event="ready", output=str(recorder.out))
        status(f"recording into {recorder.out} (Ctrl-C writes the takes)")
        record(subscriber, recorder, publisher, lambda: bool(stopping))
        event(args.json, event="stopped", takes=recorder.count, dropped=dict(subscriber.dropped + recorder.dropped),
              kept=[str(p) for p in recorder.kept])
    return 2 if recorder.kept else 0


def _compressor(spec):
    from trackcore.compress import compress_motion
    from trackcore.display import parse_tolerance, resolve_tolerance

    parse_tolerance(spec)  # refuse a malformed tolerance now, not at the first take

    def apply(motion):
        tolerance = resolve_tolerance(motion.hierarchy, motion.sequence.names, spec, "position")
        return compress_motion(motion, tolerance, metric="position")[0]

    return apply
