"""`track convert`: between .bvh, .trk and .csv, chosen by extension."""

from trackcore import formats
from trackcore.commands._common import add_scale, positive, read_motion

VERB = "convert"
HELP = "convert a motion file (.bvh, .trk, .csv by extension)"
EXAMPLE = "track convert walk.bvh walk.trk"


def add_arguments(parser):
    parser.add_argument("input", help="a .bvh or .trk file")
    parser.add_argument("output", help="a .bvh, .trk or .csv file (written atomically)")
    parser.add_argument("--rate", type=positive, metavar="HZ",
                        help="sampling rate for .bvh and .csv output (default: nominal)")
    add_scale(parser)


def run(args):
    motion = read_motion(args.input, args.scale)
    options = {"rate": args.rate} if args.rate and not args.output.lower().endswith(".trk") else {}
    formats.write(args.output, motion, **options)
    print(f"wrote {args.output}")
    return 0
