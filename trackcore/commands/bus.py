"""`track bus`: the broker every node talks through."""

VERB = "bus"
HELP = ("run the message broker: publishers connect to --pub, subscribers to --sub; "
        "the newest skeleton/* and meshdef/* are replayed to every new subscriber")
EXAMPLE = "track bus --pub tcp://127.0.0.1:7410 --sub tcp://127.0.0.1:7411"


def add_arguments(parser):
    parser.add_argument("--pub", help="endpoint publishers connect to (default: $TRACK_BUS_PUB, then the bus settings)")
    parser.add_argument("--sub", help="endpoint subscribers connect to (default: $TRACK_BUS_SUB, then the bus settings)")
    parser.add_argument("--secret", help="the broker's CURVE secret key file (required off loopback)")
    parser.add_argument("--authorized", help="directory of the public keys of admitted clients")
    parser.add_argument("--config", help="bus settings file overriding the defaults (default: $TRACK_BUS_CONFIG; example: configs/bus.toml)")
    parser.add_argument("--json", action="store_true", help="print a JSON line when ready and when stopped")


def run(args):
    from dataclasses import replace

    from trackcore.bus import config as bus_config  # zmq is imported by the verbs that talk on the bus only
    from trackcore.bus.broker import Broker
    from trackcore.nodes.lifecycle import event, status, stop_on_signals

    config = bus_config.load(args.pub, args.sub, args.config)
    keys = replace(config.keys, server_secret=args.secret or config.keys.server_secret,
                   authorized=args.authorized or config.keys.authorized)
    broker = Broker(replace(config, keys=keys))
    stop_on_signals(broker.stop)
    event(args.json, event="ready", pub=config.pub, sub=config.sub, curve=bool(keys.server_secret))
    status(f"bus: publishers connect to {config.pub}, subscribers to {config.sub} (Ctrl-C stops)")
    code = broker.run()
    event(args.json, event="stopped", cached=sorted(broker.cached))
    return code
