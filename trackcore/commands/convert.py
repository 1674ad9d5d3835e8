"""`track convert`: between .bvh, .trk, .csv, .glb/.gltf (and to .usd*), chosen by extension."""

from pathlib import Path

from trackcore.commands._common import (add_json, add_output, check_output, positive, print_json, read_motion,
                                        write_motion)
from trackcore.errors import ParameterError
from trackcore.formats.budget import TRACK_BYTES, check_fits
from trackcore.sequence import Sequence, frame_count

VERB = "convert"
HELP = ("convert a motion file (.bvh, .trk, .csv, .glb, .gltf; written only: .usda, .usdc, .usd; by extension); "
        "--rate resamples it (every track keyed at every frame)")
EXAMPLE = "track convert walk.bvh walk.trk   (or: track convert walk.bvh walk.usda --scale 0.01 --up z)"
MESH_FORMATS = (".glb", ".gltf", ".usd", ".usda", ".usdc")


def add_arguments(parser):
    parser.add_argument("input", help="a .bvh, .trk, .glb or .gltf file")
    add_output(parser, help="a .bvh, .trk, .csv, .glb, .gltf, .usda, .usdc or .usd file")
    parser.add_argument("--rate", type=positive, metavar="HZ",
                        help="resample at this rate in Hz, whatever the output (and sample glTF rotations at it); "
                             "default: the nominal rate, and a .trk keeps its keys")
    parser.add_argument("--mesh", metavar="capsule|FILE.obj",
                        help="glTF or USD output: a mesh skinned to the figure as `track deform` does "
                             "(capsule: one capsule per bone; or an OBJ mesh in the rest pose)")
    parser.add_argument("--scale", type=positive, default=1.0, metavar="S",
                        help="multiply every length by S (BVH on reading, other files before writing), "
                             "e.g. 0.01 from centimetres to metres")
    parser.add_argument("--up", choices=("y", "z"), default="y",
                        help="the written file's up axis: z turns the world as Blender does, (x, y, z) -> "
                             "(x, -z, y) (default y; glTF is always Y up)")
    add_json(parser)


def bound_mesh(hierarchy, mesh):
    """The skin of ``--mesh`` (capsule or an OBJ file) bound to the figure, as `track deform` binds it."""
    from trackcore.nodes import obj, skin

    vertices, faces = skin.capsules(hierarchy) if mesh == "capsule" else obj.read(mesh)
    return skin.bind(hierarchy, vertices, faces)


def resample(sequence, rate):
    """Every track keyed at every frame at ``rate``, with the curves' values and slopes there."""
    if not sequence.times.size:
        return sequence
    check_fits(frame_count(sequence.duration, rate, "--rate"), TRACK_BYTES * (len(sequence.names) + 1),
               f"--rate {rate:g}")
    times = sequence.frame_times(rate)
    names = sequence.names
    return Sequence.from_frames(times, names, sequence.sample(times, names),
                                sequence.sample(times, names, derivative=True), rate=rate, meta=sequence.meta)


def run(args):
    from trackcore.reorient import reoriented

    inputs = [args.input] + ([args.mesh] if args.mesh and args.mesh != "capsule" else [])
    check_output(args.output, inputs, args.in_place)
    if args.mesh and Path(args.output).suffix.lower() not in MESH_FORMATS:
        raise ParameterError(f"--mesh goes with glTF or USD output ({', '.join(MESH_FORMATS)})")
    motion = read_motion(args.input, args.scale)
    motion = reoriented(motion, args.up, 1.0 if args.input.lower().endswith(".bvh") else args.scale)
    options = {}
    if args.rate:
        meta = {k: v for k, v in motion.meta.items() if k != "frame_time"}
        motion = motion.replace(sequence=resample(motion.sequence, args.rate), meta=meta)
        if not args.output.lower().endswith(".trk"):
            options["rate"] = args.rate
    if args.mesh:
        options["skin"] = bound_mesh(motion.hierarchy, args.mesh)
    write_motion(args, motion, **options)
    sequence = motion.sequence
    summary = {"input": args.input, "output": args.output, "frames": int(sequence.frame_times().size),
               "rate_hz": sequence.rate, "keys": sequence.key_count()}
    if args.json:
        print_json(summary)
    else:
        print(f"wrote {args.output} ({summary['frames']} frames)")
    return 0
