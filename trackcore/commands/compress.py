"""`track compress`: fewer keys within a bound, for one file or a whole library."""

from trackcore.commands._batch import add_batch_options, refuse_batch_options, run_folder
from trackcore.commands._common import add_json, add_output, check_output, length_units, print_json, write_motion
from trackcore.library import Column

VERB = "compress"
HELP = ("compress the tracks of a motion file (or of every .bvh/.trk below a directory) to few keys "
        "within a tolerance; prints keys before/after and the errors")
EXAMPLE = "track compress walk.bvh walk.trk --tolerance 1% --metric position --json"
DEFAULT_TOLERANCE = {"position": "1%", "max": "0.5", "area": "0.5"}


def add_arguments(parser):
    parser.add_argument("input", help="a .bvh or .trk file, or a directory of them")
    add_output(parser, help="the .trk file to write (a format holding keys), or a directory")
    parser.add_argument("--tolerance",
                        help="position metric: a length in file units or a percentage of the body height "
                             f"(default {DEFAULT_TOLERANCE['position'].replace('%', '%%')}); max/area metrics: degrees for "
                             f"rotations, file units for other tracks (default {DEFAULT_TOLERANCE['max']})")
    parser.add_argument("--metric", choices=("position", "max", "area"), default="position",
                        help="position: world error of every joint (default); max: largest value error "
                             "of each track; area: mean value error")
    parser.add_argument("--method", choices=("refit", "track1994"), default="refit",
                        help="refit: split at the worst sample, least-squares slopes (default); "
                             "track1994: the paper's linear subsets and middle splits")
    add_batch_options(parser)
    add_json(parser, "print the figures as JSON")


def _kept(done):
    before = sum(f["keys_before"] for f in done)
    return f"{sum(f['keys_after'] for f in done) / before if before else 1.0:.3f}"


COLUMNS = (Column("keys before", 12, lambda f: f["keys_before"], lambda done: sum(f["keys_before"] for f in done)),
           Column("keys after", 11, lambda f: f["keys_after"], lambda done: sum(f["keys_after"] for f in done)),
           Column("kept", 7, lambda f: f"{f['kept_ratio']:.3f}", _kept),
           Column("max pos err", 12, lambda f: "-" if f.get("max_position_error") is None
                  else f"{f['max_position_error']:.4g}"))


def compress_file(source, target, bound, method="refit", metric="position"):
    """One file of a folder: read, compress within ``bound(hierarchy, names)`` (in the compression's
    units: a module-level function or a partial of one, so that workers can receive it), write ``target``;
    the compression's figures."""
    from trackcore import formats
    from trackcore.compress import compress_motion

    motion = formats.read(source)
    compressed, report = compress_motion(motion, bound(motion.hierarchy, motion.sequence.names), method, metric)
    formats.write(target, compressed)
    return report.figures(motion.hierarchy)


def run(args):
    import time
    from functools import partial
    from pathlib import Path

    from trackcore.display import in_degrees, parse_tolerance, resolve_tolerance
    from trackcore.errors import ParameterError

    tolerance = args.tolerance or DEFAULT_TOLERANCE[args.metric]
    if Path(args.input).is_dir():
        if args.in_place or args.precision is not None:
            raise ParameterError("--in-place and --precision apply to one file, not a folder (which is written "
                                 "as .trk files beside each other)")
        parse_tolerance(tolerance, args.metric)  # refused once, not once per file
        bound = partial(resolve_tolerance, spec=tolerance, metric=args.metric)
        job = partial(compress_file, bound=bound, method=args.method, metric=args.metric)
        return run_folder(args, job, ".trk", COLUMNS, in_degrees)  # .trk holds keys

    refuse_batch_options(args)
    from trackcore import formats
    from trackcore.compress import compress_motion

    check_output(args.output, [args.input], args.in_place, keys=True)
    started = time.perf_counter()
    motion = formats.read(args.input)
    bound = resolve_tolerance(motion.hierarchy, motion.sequence.names, tolerance, args.metric)
    compressed, report = compress_motion(motion, bound, args.method, args.metric)
    write_motion(args, compressed, keys=True)
    given = {"tolerance": bound} if args.metric == "position" else \
        {"tolerance_deg": float(tolerance), "tolerance": float(tolerance)}
    figures = {"input": args.input, "output": args.output, "method": args.method, "metric": args.metric,
               **given, **in_degrees(report.figures(motion.hierarchy)), "units": length_units(motion.hierarchy),
               "elapsed_s": round(time.perf_counter() - started, 4)}
    if args.json:
        print_json(figures)
    else:
        print(f"{args.input} -> {args.output}: {figures['keys_before']} keys -> {figures['keys_after']} "
              f"(kept {figures['kept_ratio']:.1%})")
        if figures["max_value_error_deg"] is not None:
            print(f"  rotation error: max {figures['max_value_error_deg']:.4g} deg, "
                  f"mean {figures['mean_value_error_deg']:.4g} deg")
        if figures["max_value_error_units"] is not None:
            print(f"  other tracks: max {figures['max_value_error_units']:.4g}, "
                  f"mean {figures['mean_value_error_units']:.4g} (file units)")
        if figures["max_position_error"] is not None:
            share = (f" ({figures['max_position_error'] / figures['body_height']:.2%} of the body height)"
                     if figures["body_height"] else "")
            print(f"  joint position error: max {figures['max_position_error']:.4g}{share}")
    return 0
