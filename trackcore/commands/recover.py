"""`track recover`: rebuild a take from the journal of a recorder that died."""

VERB = "recover"
HELP = ("rebuild a take from a recorder's journal (after a crash, kill -9 or a full disk): every complete "
        "frame whose checksum holds, written as OUT (.trk, .bvh or any motion format, atomically); records that "
        "fail it are skipped and counted")
EXAMPLE = "track recover takes/walker-20260101-120000-1.journal walker.trk"


def add_arguments(parser):
    from trackcore.commands._common import add_precision

    parser.add_argument("journal", help="the .journal file the recorder left")
    parser.add_argument("out", help="motion file to write (.trk, .bvh); never the journal (no --in-place: "
                                    "a journal is no motion file to replace)")
    add_precision(parser)
    parser.add_argument("--json", action="store_true", help="print what was recovered as JSON")


def run(args):
    from trackcore.commands._common import check_output, print_json, write_checked
    from trackcore.errors import FormatError
    from trackcore.nodes.recorder import take_of

    check_output(args.out, [args.journal], in_place=None)
    try:
        motion = take_of(args.journal)
    except (ValueError, KeyError, TypeError) as error:
        raise FormatError(f"damaged journal: {error}", args.journal) from None
    try:
        write_checked(args.out, motion, args.precision)
    except OSError as error:
        raise FormatError(f"cannot write: {error.strerror or error}", args.out) from None
    meta = motion.meta
    summary = {"input": str(args.journal), "output": str(args.out), "figure": meta["figure"],
               "source": meta["source"], "frames": meta["frames"], "lost_frames": meta["lost_frames"],
               "corrupt_records": meta["corrupt_records"], "clean_end": meta["journal_clean"]}
    if args.json:
        print_json(summary)
    else:
        notes = []
        if summary["corrupt_records"]:
            notes.append(f"{summary['corrupt_records']} records failing their checksum skipped")
        if not summary["clean_end"]:
            notes.append("a cut-off last record skipped")
        print(f"{summary['output']}: {summary['frames']} frames of {summary['figure']} recovered"
              + (f" ({'; '.join(notes)})" if notes else ""))
    return 0
