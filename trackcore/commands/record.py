"""`track record`: the headless recorder daemon."""

VERB = "record"
HELP = ("record figures from the bus: an append-only journal while recording (synced twice a second), "
        "a .trk take per figure and skeleton when stopped (SIGINT/SIGTERM)")
EXAMPLE = "track record --figure walker --out takes/ --bvh"


def add_arguments(parser):
    parser.add_argument("--out", required=True, help="directory for journals and takes")
    parser.add_argument("--figure", help="record only this figure (default: every figure)")
    parser.add_argument("--bvh", action="store_true", help="also write each take as .bvh")
    parser.add_argument("--compress", metavar="TOLERANCE",
                        help="compress each take, keeping every joint within TOLERANCE of its recorded "
                             "position: a length in the figure's units, or a share of its height like 1%%")
    parser.add_argument("--name", help="node id on the bus (default: record-<pid>)")
    parser.add_argument("--json", action="store_true", help="print JSON lines: ready, each take, stopped")


def run(args):
    import os
    import sys

    from trackcore.bus import Publisher, Subscriber
    from trackcore.nodes.lifecycle import event, status, stop_on_signals
    from trackcore.nodes.recorder import Recorder, record

    compress = _compressor(args.compress) if args.compress is not None else None
    stopping = []
    stop_on_signals(lambda: stopping.append(True))
    topics = [f"frame/{args.figure}"] if args.figure else ["frame/", "skeleton/"]

    def announce(paths, meta):
        event(args.json, event="take", paths=[str(p) for p in paths], **meta)
        if paths:
            status(f"take: {', '.join(map(str, paths))} ({meta['frames']} frames, {meta['lost']} lost)")
        else:
            print(f"track: error: take of {meta['figure']} not written ({meta['error']}); "
                  f"journal kept: {meta['journal']}", file=sys.stderr)

    with Subscriber(topics) as subscriber, Publisher(args.name or f"record-{os.getpid()}") as publisher:
        recorder = Recorder(subscriber, args.out, bvh=args.bvh, compress=compress, on_take=announce)
        event(args.json, event="ready", out=str(recorder.out))
        status(f"recording into {recorder.out} (Ctrl-C writes the takes)")
        record(subscriber, recorder, publisher, lambda: bool(stopping))
        event(args.json, event="stopped", takes=recorder.count, dropped=dict(subscriber.dropped))
    return 0


def _compressor(spec):
    from trackcore.compress import compress_motion, resolve_tolerance
    from trackcore.figure import humanoid

    resolve_tolerance(humanoid(), [], spec, "position")  # refuse a malformed tolerance now, not at the first take

    def apply(motion):
        tolerance = resolve_tolerance(motion.hierarchy, motion.sequence.names, spec, "position")
        return compress_motion(motion, tolerance, metric="position")[0]

    return apply
