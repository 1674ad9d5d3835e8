"""`track recover`: rebuild a take from the journal of a recorder that died."""

VERB = "recover"
HELP = ("rebuild a take from a recorder's journal (after a crash or kill -9): every complete frame, "
        "written as OUT (.trk or .bvh)")
EXAMPLE = "track recover takes/walker-20260101-120000-1.journal walker.trk"


def add_arguments(parser):
    parser.add_argument("journal", help="the .journal file the recorder left")
    parser.add_argument("out", help="motion file to write (.trk, .bvh)")
    parser.add_argument("--json", action="store_true", help="print what was recovered as JSON")


def run(args):
    import json

    from trackcore.errors import FormatError
    from trackcore.nodes.recorder import write_take

    try:
        paths, motion = write_take(args.journal, args.out)
    except (ValueError, KeyError, TypeError) as error:
        raise FormatError(f"damaged journal: {error}", args.journal) from None
    meta = motion.meta
    summary = {"out": str(paths[0]), "figure": meta["figure"], "frames": meta["frames"],
               "lost_frames": meta["lost_frames"], "clean_end": meta["journal_clean"]}
    if args.json:
        print(json.dumps(summary))
    else:
        print(f"{summary['out']}: {summary['frames']} frames of {summary['figure']} recovered"
              + ("" if summary["clean_end"] else " (a cut-off last record was skipped)"))
    return 0
