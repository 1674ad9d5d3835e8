"""`track convert`: between .bvh, .trk, .csv, .glb/.gltf, chosen by extension."""

from pathlib import Path

from trackcore import formats
from trackcore.commands._common import positive, read_motion
from trackcore.errors import ParameterError

VERB = "convert"
HELP = "convert a motion file (.bvh, .trk, .csv, .glb, .gltf; written only: .usda, .usdc, .usd; by extension)"
EXAMPLE = "track convert walk.bvh walk.trk   (or: track convert walk.bvh walk.usda --scale 0.01 --up z)"
MESH_FORMATS = (".glb", ".gltf", ".usd", ".usda", ".usdc")


def add_arguments(parser):
    parser.add_argument("input", help="a .bvh or .trk file")
    parser.add_argument("output", help="a .bvh, .trk, .csv, .glb, .gltf, .usda, .usdc or .usd file (written atomically)")
    parser.add_argument("--rate", type=positive, metavar="HZ",
                        help="sampling rate for .bvh and .csv output, and of glTF rotations (default: nominal)")
    parser.add_argument("--mesh", metavar="capsule|FILE.obj",
                        help="glTF or USD output: a mesh skinned to the figure as `track deform` does "
                             "(capsule: one capsule per bone; or an OBJ mesh in the rest pose)")
    parser.add_argument("--scale", type=positive, default=1.0, metavar="S",
                        help="multiply every length by S (BVH on reading, other files before writing), "
                             "e.g. 0.01 from centimetres to metres")
    parser.add_argument("--up", choices=("y", "z"), default="y",
                        help="the written file's up axis: z turns the world as Blender does, (x, y, z) -> "
                             "(x, -z, y) (default y; glTF is always Y up)")


def bound_mesh(hierarchy, mesh):
    """The skin of ``--mesh`` (capsule or an OBJ file) bound to the figure, as `track deform` binds it."""
    from trackcore.nodes import obj, skin

    vertices, faces = skin.capsules(hierarchy) if mesh == "capsule" else obj.read(mesh)
    return skin.bind(hierarchy, vertices, faces)


def run(args):
    from trackcore.reorient import reoriented

    motion = read_motion(args.input, args.scale)
    motion = reoriented(motion, args.up, 1.0 if args.input.lower().endswith(".bvh") else args.scale)
    options = {"rate": args.rate} if args.rate and not args.output.lower().endswith(".trk") else {}
    if args.mesh:
        if Path(args.output).suffix.lower() not in MESH_FORMATS:
            raise ParameterError(f"--mesh goes with glTF or USD output ({', '.join(MESH_FORMATS)})")
        options["skin"] = bound_mesh(motion.hierarchy, args.mesh)
    formats.write(args.output, motion, **options)
    print(f"wrote {args.output}")
    return 0
