"""`track convert`: between .bvh, .trk, .csv, .glb/.gltf (and to .usd*), chosen by extension."""

from functools import partial
from pathlib import Path

from trackcore import formats
from trackcore.commands._batch import add_batch_options, refuse_batch_options, run_folder
from trackcore.commands._common import (add_json, add_output, check_output, check_sampling, positive, print_json,
                                        read_motion, write_checked)
from trackcore.errors import ParameterError
from trackcore.library import Column
from trackcore.formats.budget import TRACK_BYTES
from trackcore.sequence import Sequence

VERB = "convert"
HELP = ("convert a motion file (.bvh, .trk, .csv, .glb, .gltf; written only: .usda, .usdc, .usd; by extension); "
        "--rate resamples it (every track keyed at every frame)")
EXAMPLE = ("track convert walk.bvh walk.trk   (or: track convert walk.bvh walk.usda --scale 0.01 --up z; "
           "a folder: track convert mocap/ converted/ --to .trk --scheduler tcp://10.0.0.5:8786)")
MESH_FORMATS = (".glb", ".gltf", ".usd", ".usda", ".usdc")


def add_arguments(parser):
    parser.add_argument("input", help="a .bvh, .trk, .glb or .gltf file, or a folder of .bvh and .trk files")
    add_output(parser, help="a .bvh, .trk, .csv, .glb, .gltf, .usda, .usdc or .usd file, or a folder")
    parser.add_argument("--to", metavar=".EXT",
                        help="a folder: the outputs' format by extension (.trk, .bvh, .csv, .glb...; "
                             "default: each file's own)")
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
    add_batch_options(parser)
    add_json(parser)


COLUMNS = (Column("frames", 8, lambda f: f["frames"], lambda done: sum(f["frames"] for f in done)),
           Column("rate Hz", 8, lambda f: "-" if f["rate_hz"] is None else f"{f['rate_hz']:.4g}"),
           Column("keys", 10, lambda f: f["keys"], lambda done: sum(f["keys"] for f in done)))


def bound_mesh(hierarchy, mesh):
    """The skin of ``--mesh`` (capsule or an OBJ file) bound to the figure, as `track deform` binds it."""
    from trackcore.nodes import obj, skin

    vertices, faces = skin.capsules(hierarchy) if mesh == "capsule" else obj.read(mesh)
    return skin.bind(hierarchy, vertices, faces)


def resample(sequence, rate):
    """Every track keyed at every frame at ``rate``, with the curves' values and slopes there."""
    if not sequence.times.size:
        return sequence
    check_sampling(sequence, rate, TRACK_BYTES * (len(sequence.names) + 1))
    times = sequence.frame_times(rate)
    names = sequence.names
    return Sequence.from_frames(times, names, sequence.sample(times, names),
                                sequence.sample(times, names, derivative=True), rate=rate, meta=sequence.meta)


def convert_file(source, target, scale=1.0, up="y", rate=None, mesh=None, precision=None):
    """Convert one file as `track convert` does (options as its flags); the figures: frames, rate_hz, keys."""
    from trackcore.reorient import reoriented

    if mesh and Path(target).suffix.lower() not in MESH_FORMATS:
        raise ParameterError(f"--mesh goes with glTF or USD output ({', '.join(MESH_FORMATS)})")
    motion = read_motion(source, scale)
    motion = reoriented(motion, up, 1.0 if str(source).lower().endswith(".bvh") else scale)
    options = {}
    if rate:
        meta = {k: v for k, v in motion.meta.items() if k != "frame_time"}
        motion = motion.replace(sequence=resample(motion.sequence, rate), meta=meta)
        if not str(target).lower().endswith(".trk"):
            options["rate"] = rate
    if mesh:
        options["skin"] = bound_mesh(motion.hierarchy, mesh)
    write_checked(str(target), motion, precision, **options)
    sequence = motion.sequence
    return {"frames": int(sequence.frame_times().size), "rate_hz": sequence.rate, "keys": sequence.key_count()}


def run(args):
    options = {"scale": args.scale, "up": args.up, "rate": args.rate, "mesh": args.mesh, "precision": args.precision}
    if Path(args.input).is_dir():
        if args.in_place:
            raise ParameterError("--in-place applies to one file, not a folder")
        suffix = None if args.to is None else args.to if args.to.startswith(".") else f".{args.to}"
        if suffix is not None and not hasattr(formats.format_for(f"output{suffix}"), "write"):
            raise ParameterError(f"--to {args.to}: files of that kind can be read, not written")
        if args.mesh and (suffix or "").lower() not in MESH_FORMATS:
            raise ParameterError(f"--mesh goes with glTF or USD output: --to one of {', '.join(MESH_FORMATS)}")
        return run_folder(args, partial(convert_file, **options), suffix, COLUMNS)
    refuse_batch_options(args)
    if args.to is not None:
        raise ParameterError("--to applies to a folder: one file's output names its format")
    check_output(args.output, [args.input] + ([args.mesh] if args.mesh and args.mesh != "capsule" else []),
                 args.in_place)
    summary = {"input": args.input, "output": args.output, **convert_file(args.input, args.output, **options)}
    if args.json:
        print_json(summary)
    else:
        print(f"wrote {args.output} ({summary['frames']} frames)")
    return 0
