"""`track studio`: the interactive track editor, a page on 127.0.0.1 over the core tools."""

VERB = "studio"
HELP = ("edit tracks in the browser with the figure beside them: curve editor, dope sheet, hierarchy, "
        "3D view and the tools (compress, Euler filter, correct, concat, blend, retime), undo and redo; "
        "with --bus it is a node on the bus: its play head publishes frames, it records generators "
        "and drives them")
EXAMPLE = "track studio walk.bvh --port 8766   (then open http://127.0.0.1:8766/; Ctrl-C stops)"


def add_arguments(parser):
    from trackcore.commands._common import node, port

    parser.add_argument("file", nargs="?", help="a motion file to open (.bvh, .trk); default: an empty "
                                                "sequence on the built-in humanoid")
    parser.add_argument("--port", type=port, default=8766,
                        help="TCP port on 127.0.0.1 for the page (default 8766; 0: any free port)")
    parser.add_argument("--no-browser", action="store_true", help="do not open the page in the default browser")
    parser.add_argument("--bus", action="store_true",
                        help="be a bus node: publish the play head as frames, record and control generators")
    parser.add_argument("--figure", type=node, default="studio",
                        help="the figure's name on the bus (default: studio)")
    parser.add_argument("--sub", help="bus endpoint to subscribe to (default: $TRACK_BUS_SUB, then the bus settings)")
    parser.add_argument("--pub", help="bus endpoint to publish to (default: $TRACK_BUS_PUB, then the bus settings)")
    parser.add_argument("--trackball-daemon", metavar="NODE", type=node,
                        help="with --bus: send Ctrl-drags in the 3D view to this device daemon instead of "
                             "publishing input/trackball")
    parser.add_argument("--map", metavar="FILE",
                        help='with --bus: a TOML or JSON file whose [joints] table renames a recorded figure\'s '
                             'joints to the open figure\'s: name_on_the_bus = "name_in_the_open_figure" (Record '
                             'and Key pose then take the DOFs it renames onto)')
    parser.add_argument("--json", action="store_true",
                        help='print {"event": "ready", "url": ..., "input": FILE} when serving and {"event": "stopped", '
                             '"input": the open file, "output": where unsaved changes were kept, ...} at the end')


def run(args):
    import webbrowser

    from trackcore.errors import ParameterError
    from trackcore.figure import humanoid
    from trackcore.nodes.lifecycle import event, status
    from trackcore.nodes.studio.server import serve
    from trackcore.nodes.studio.session import Session, recover
    from trackcore.nodes.viewer.web import run_until_signalled
    from trackcore.same_figure import read_joint_map

    for option, given in (("--trackball-daemon", args.trackball_daemon), ("--map", args.map)):
        if given and not args.bus:
            raise ParameterError(f"{option} goes with --bus")
    joint_map = read_joint_map(args.map) if args.map else None
    session = Session.open(args.file) if args.file else Session.empty(humanoid())
    live = None
    if args.bus:
        from trackcore.bus import config as bus_config
        from trackcore.nodes.studio.live import Live

        config = bus_config.load(args.pub, args.sub)

        def on_the_bus(studio, port):
            return Live(studio, config, f"studio-{port}", daemon=args.trackball_daemon, joint_map=joint_map)

        live = on_the_bus

    def ready(url):
        event(args.json, event="ready", url=url, input=args.file, figure=args.figure, bus=args.bus)
        status(f"studio: {url} ({args.file or 'new sequence on the humanoid'}; Ctrl-C stops)")
        if not args.no_browser:
            webbrowser.open(url)

    studio = run_until_signalled(lambda stopping: serve(session, args.port, stopping, ready, args.figure, live))
    kept = recover(studio.session) if studio.session.dirty else None
    if kept:
        status(f"studio: unsaved changes kept in {kept}")
    event(args.json, event="stopped", input=None if studio.session.path is None else str(studio.session.path),
          dirty=studio.session.dirty, output=None if kept is None else str(kept), edits=studio.handled,
          errors=studio.errors)
    return 0
