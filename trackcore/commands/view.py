"""`track view`: the web viewer, a page on 127.0.0.1 fed by the bus over a WebSocket; or one file on a
bus of its own (`track view FILE`)."""

VERB = "view"
HELP = ("serve the live 3D viewer on 127.0.0.1: every figure, mesh and chosen track curve on the bus, "
        "in a web page; Ctrl-drags in the page send input/trackball events. With FILE, no bus to start: "
        "the viewer plays that file on a private bus of its own (once a page opens, or --loop)")
EXAMPLE = "track view --port 8765   (then open http://127.0.0.1:8765/), or: track view walk.bvh --loop"


def add_arguments(parser):
    from trackcore.commands._common import add_scale, node, port

    parser.add_argument("file", nargs="?", help="a motion file to play on a private bus (default: watch the bus)")
    parser.add_argument("--loop", action="store_true", help="with FILE: play it again and again from the start")
    parser.add_argument("--port", type=port, default=8765,
                        help="TCP port on 127.0.0.1 for the page (default 8765; 0: any free port)")
    parser.add_argument("--sub", help="bus endpoint to subscribe to (default: $TRACK_BUS_SUB, then the bus settings)")
    parser.add_argument("--pub", help="bus endpoint to publish input/trackball to (default: $TRACK_BUS_PUB)")
    parser.add_argument("--trackball-daemon", metavar="NODE", type=node,
                        help="send Ctrl-drags to this device daemon (control/NODE, e.g. devices) instead of "
                             "publishing input/trackball from the viewer")
    parser.add_argument("--open", action="store_true", help="open the page in the default web browser")
    parser.add_argument("--json", action="store_true", help="print a JSON line when ready and when stopped")
    add_scale(parser)


def run(args):
    import contextlib
    import webbrowser

    from trackcore.bus import config as bus_config
    from trackcore.errors import ParameterError
    from trackcore.nodes.lifecycle import event, status
    from trackcore.nodes.viewer.server import serve
    from trackcore.nodes.viewer.web import run_until_signalled

    player = None
    with contextlib.ExitStack() as stack:
        if args.file:
            if args.sub or args.pub or args.trackball_daemon:
                raise ParameterError("with FILE the viewer has a bus of its own: no --sub, --pub or --trackball-daemon")
            player = _file_player(args, stack)
            config = player.config
        elif args.loop:
            raise ParameterError("--loop goes with FILE")
        else:
            config = bus_config.load(args.pub, args.sub)

        def ready(url):
            event(args.json, event="ready", url=url, sub=config.sub, pub=config.pub,
                  **({"input": args.file, "figure": player.figure} if player else {}))
            status(f"view: {url} ({f'playing {args.file}' if player else f'bus {config.sub}'}; Ctrl-C stops)")
            if player:
                player.start(url)
            if args.open:
                webbrowser.open(url)

        relay = run_until_signalled(lambda stopping: serve(config, args.port, stopping, ready,
                                                           daemon=args.trackball_daemon))
        if player:
            player.stop()
        event(args.json, event="stopped", pages=relay.pages, received=dict(relay.feed.received),
              dropped=dict(relay.feed.dropped), input_sent=relay.input_sent,
              **({"played": player.sent} if player else {}))
    return 0


def _file_player(args, stack):
    """The file's motion on a private bus (closed with ``stack``), ready to play."""
    from pathlib import Path

    from trackcore.bus import wire
    from trackcore.commands._common import read_motion
    from trackcore.nodes.solo import FilePlayer, SoloBus

    motion = read_motion(args.file, args.scale)
    bus = stack.enter_context(SoloBus())
    player = FilePlayer(motion, wire.safe_name(Path(args.file).stem), bus.config, loop=args.loop)
    stack.callback(player.stop)
    return player
