"""`track up`: start and supervise the nodes of a setup file."""

VERB = "up"
HELP = ("start the nodes of a setup file (bus, devices, run, play, record, deform, view) as processes, "
        "restart crashed ones with backoff, show their status; Ctrl-C stops them all")
EXAMPLE = "track up configs/setups/studio.toml"


def add_arguments(parser):
    parser.add_argument("setup", help="setup file (TOML, see configs/setups/)")
    parser.add_argument("--json", action="store_true", help="print one JSON line per start, exit and stop")


def run(args):
    import pkgutil

    from trackcore import commands
    from trackcore.bus import Subscriber, load
    from trackcore.nodes import supervisor
    from trackcore.nodes.lifecycle import event, status, stop_on_signals

    verbs = {info.name for info in pkgutil.iter_modules(commands.__path__) if not info.name.startswith("_")}
    setup = supervisor.load(args.setup, verbs)

    def report(**fields):
        event(args.json, **fields)
        status(" ".join(f"{k}={v}" for k, v in fields.items() if v is not None))

    running = supervisor.Supervisor(setup, report)
    stop_on_signals(running.stop)
    bus = load(setup.env.get("TRACK_BUS_PUB"), setup.env.get("TRACK_BUS_SUB"))
    def show(nodes):
        status("  ".join(f"{n['node']}: {n['reported'] or n['state']}"
                         + (f" (restarts {n['restarts']})" if n["restarts"] else "") for n in nodes))

    with Subscriber(["heartbeat/"], bus) as heartbeats:
        running.run(heartbeats, on_status=show)
    event(args.json, event="down", nodes=running.status())
    return 0
