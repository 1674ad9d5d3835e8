"""`track deform`: the skin deformation process."""

VERB = "deform"
HELP = ("deform a skin with the figure's frames (linear blend skinning): meshdef/<figure> once, "
        "mesh/<figure> per frame; without --mesh a capsule skin is made around the segments")
EXAMPLE = "track deform --figure walking --mesh body.obj"


def add_arguments(parser):
    parser.add_argument("--figure", help="figure to deform (default: every figure; give it when several play)")
    parser.add_argument("--mesh", metavar="FILE.obj", help="mesh in the figure's rest pose (default: capsules)")
    parser.add_argument("--sides", type=int, default=12, help="capsule skin: vertices around each segment")
    parser.add_argument("--rings", type=int, default=8, help="capsule skin: rings per half capsule")
    parser.add_argument("--name", help="node id on the bus (default: deform-<figure>)")
    parser.add_argument("--json", action="store_true", help="print JSON lines when ready and when stopped")


def run(args):
    from trackcore.bus import Publisher, Subscriber, wire
    from trackcore.errors import ParameterError
    from trackcore.nodes import obj
    from trackcore.nodes.deformer import Deformer
    from trackcore.nodes.lifecycle import event, status, stop_on_signals

    if args.sides < 3 or args.rings < 1:
        raise ParameterError("--sides must be at least 3 and --rings at least 1")
    if args.figure:
        wire.checked_name(args.figure, "--figure")
    mesh = obj.read(args.mesh) if args.mesh else None
    stopping = []
    stop_on_signals(lambda: stopping.append(True))
    topic = f"frame/{args.figure}" if args.figure else "frame/"
    name = args.name or f"deform-{args.figure or 'all'}"
    with Subscriber([topic], latest=True) as subscriber, Publisher(name) as publisher:
        deformer = Deformer(publisher, mesh, args.sides, args.rings)
        event(args.json, event="ready", node=name)
        status(f"deforming {args.figure or 'every figure'} (Ctrl-C stops)")
        while not stopping:
            message = subscriber.recv(0.1)
            if message is not None:
                deformer.handle(message)
            publisher.beat("running", deformed=deformer.deformed, figures=len(deformer.skins))
        event(args.json, event="stopped", deformed=deformer.deformed)
    return 0
