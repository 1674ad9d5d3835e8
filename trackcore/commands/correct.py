"""`track correct`: Coach-Trainee correction of a motion against half-space constraints."""


from trackcore.commands._batch import add_batch_options, refuse_batch_options, run_folder
from trackcore.commands._common import (add_output, add_scale, check_output, check_sampling, length_units,
                                        print_json, read_motion, write_checked)
from trackcore.library import Column

VERB = "correct"
HELP = ("correct a motion so chosen end effectors respect half-space constraints (a floor, planes, "
        "spheres, cylinders), the trainee following the input (the coach) everywhere else; prints, "
        "before and after, the violating frames, the deepest penetration and the largest joint deviation")
EXAMPLE = ("track correct walk.bvh walk_fixed.bvh --floor 9 --thickness 2 --lookahead 0.2 "
           "--effectors LeftFoot,LeftFoot.end,RightFoot,RightFoot.end --plots ./pictures")


def add_arguments(parser):
    parser.add_argument("input", help="the motion to correct (.bvh, .trk), or a folder of them")
    add_output(parser, help="where to write the corrected motion (any motion format), or a folder")
    add_scale(parser)
    parser.add_argument("--floor", type=float, action="append", default=[], metavar="Y",
                        help="keep the effectors above the floor y = Y (file units)")
    parser.add_argument("--plane", action="append", default=[], metavar="PX,PY,PZ,NX,NY,NZ",
                        help="keep the effectors on the side of the plane through P its normal N points to")
    parser.add_argument("--sphere", action="append", default=[], metavar="CX,CY,CZ,R[:inside]",
                        help="keep the effectors outside (or, with :inside, inside) a sphere")
    parser.add_argument("--cylinder", action="append", default=[], metavar="PX,PY,PZ,AX,AY,AZ,R[:inside]",
                        help="keep the effectors outside (or inside) the infinite cylinder of axis A through P")
    parser.add_argument("--effectors", required=True,
                        help="comma-separated nodes to constrain (e.g. l_heel,l_toe_tip,r_heel,r_toe_tip)")
    parser.add_argument("--chains", default=None,
                        help="comma-separated chain roots (default: the joint below the root joint, e.g. hips)")
    parser.add_argument("--thickness", type=float, default=0.0,
                        help="transition zone thickness in file units (default 0: hard switching)")
    parser.add_argument("--rate", type=float, default=None, help="resample at this rate in Hz (default: the file's)")
    parser.add_argument("--lookahead", type=float, default=0.0, metavar="SECONDS",
                        help="anticipate, knowing the whole motion: start easing an effector up to SECONDS "
                             "before it reaches a zone and smooth the joints' correction over that time "
                             "(default 0: online, each frame from itself alone, as live on the bus)")
    parser.add_argument("--max-step", type=float, default=0.25,
                        help="largest change per frame of the trainee's deviation from the coach, radians "
                             "(default 0.25; the coach's own motion is never limited)")
    parser.add_argument("--plots", default=None, metavar="DIR",
                        help="write coach/trainee track plots and foot paths (PNG) into DIR")
    add_batch_options(parser)
    parser.add_argument("--json", action="store_true", help="print the figures as JSON")


COLUMNS = (Column("violating before", 16, lambda f: f["before"]["violating_frames"],
                  lambda done: sum(f["before"]["violating_frames"] for f in done)),
           Column("violating after", 15, lambda f: f["after"]["violating_frames"],
                  lambda done: sum(f["after"]["violating_frames"] for f in done)),
           Column("deepest after", 13, lambda f: f"{f['after']['deepest_penetration_units']:.4g}"))


def _numbers(text, option, counts):
    from trackcore.errors import ParameterError

    body, _, flag = text.partition(":")
    if flag not in ("", "inside", "outside"):
        raise ParameterError(f"--{option} {text}: the suffix must be :inside or :outside")
    try:
        numbers = [float(x) for x in body.split(",")]
    except ValueError:
        raise ParameterError(f"--{option} {text}: expected numbers separated by commas") from None
    if len(numbers) not in counts:
        raise ParameterError(f"--{option} {text}: expected {' or '.join(map(str, counts))} numbers")
    return numbers, flag == "inside"


def constraints_from(args):
    """The constraints the options describe, each with the --thickness zone."""
    from trackcore.constraints import Cylinder, Plane, Sphere, floor
    from trackcore.errors import ParameterError

    if not (0 <= args.thickness < float("inf")):
        raise ParameterError(f"--thickness must be a finite number >= 0, not {args.thickness:g}")
    found = [floor(y, args.thickness) for y in args.floor]
    for text in args.plane:
        numbers, _ = _numbers(text, "plane", (6,))
        found.append(Plane(numbers[:3], numbers[3:], args.thickness))
    for text in args.sphere:
        numbers, inside = _numbers(text, "sphere", (4,))
        found.append(Sphere(numbers[:3], numbers[3], inside, args.thickness))
    for text in args.cylinder:
        numbers, inside = _numbers(text, "cylinder", (7,))
        found.append(Cylinder(numbers[:3], numbers[3:6], numbers[6], inside, args.thickness))
    if not found:
        raise ParameterError("give at least one constraint: --floor, --plane, --sphere or --cylinder")
    return found


def _names(text):
    return [n.strip() for n in text.split(",") if n.strip()]


def _correct(source, target, constraints, effectors, chains, precision, scale, options):
    """Correct one file and write the trainee's motion: (the motion read, the Correction, its figures)."""
    from trackcore.correct import coach_trainee
    from trackcore.formats.budget import NODE_BYTES, TRACK_BYTES

    motion = read_motion(source, scale)
    h = motion.hierarchy
    # a --rate whose frames would not fit is refused before the work, saying how big
    check_sampling(motion.sequence, options["rate"], TRACK_BYTES * len(h.dofs) + NODE_BYTES * len(h.nodes))
    correction = coach_trainee(motion.sequence, motion.hierarchy, constraints, effectors, chains, **options)
    write_checked(str(target), motion.replace(sequence=correction.sequence), precision)
    figures = {"frames": int(correction.times.size), "units": length_units(motion.hierarchy),
               "lookahead_s": options["lookahead"], "effectors": correction.effectors, "chains": correction.chains,
               "constraints": [c.describe() for c in constraints], **correction.summary()}
    return motion, correction, figures


def correct_file(source, target, constraints, effectors, chains=None, precision=None, scale=1.0, **options):
    """One file of a folder, corrected as `track correct` does (``options``: rate, lookahead, max_step); its figures."""
    return _correct(source, target, constraints, effectors, chains, precision, scale, options)[2]


def run(args):
    import math
    from functools import partial
    from pathlib import Path

    from trackcore.errors import ParameterError

    if not Path(args.input).is_dir():
        check_output(args.output, [args.input], args.in_place)
    constraints = constraints_from(args)
    if args.rate is not None and not args.rate > 0:
        raise ParameterError(f"--rate must be positive, not {args.rate:g}")
    if not args.max_step > 0:
        raise ParameterError(f"--max-step must be positive, not {args.max_step:g}")
    if not (args.lookahead >= 0 and math.isfinite(args.lookahead)):
        raise ParameterError(f"--lookahead must be a number of seconds >= 0, not {args.lookahead:g}")
    options = {"rate": args.rate, "lookahead": args.lookahead, "max_step": args.max_step}
    chains = None if args.chains is None else _names(args.chains)
    if Path(args.input).is_dir():
        if args.in_place or args.plots:
            raise ParameterError("--in-place and --plots apply to one file, not a folder")
        job = partial(correct_file, constraints=constraints, effectors=_names(args.effectors), chains=chains,
                      precision=args.precision, scale=args.scale, **options)
        return run_folder(args, job, None, COLUMNS)
    refuse_batch_options(args)
    plots = _plots_folder(args.plots) if args.plots else None
    motion, correction, figures = _correct(args.input, args.output, constraints, _names(args.effectors), chains,
                                           args.precision, args.scale, options)
    figures = {"input": args.input, "output": args.output, **figures}
    if plots:
        figures["plots"] = _plots(correction, motion.hierarchy, plots)
    if args.json:
        print_json(figures)
        return 0
    mode = f"anticipating {args.lookahead:g} s" if args.lookahead else "online"
    print(f"corrected {args.input} -> {args.output} ({mode}): {figures['frames']} frames, "
          f"effectors {', '.join(correction.effectors)}")
    print(f"{'':8}{'violating frames':>18}{'deepest penetration':>21}{'largest deviation':>19}")
    for label in ("before", "after"):
        row = figures[label]
        where = f" ({row['largest_angle_deviation_dof']})" if row["largest_angle_deviation_dof"] else ""
        print(f"{label:8}{row['violating_frames']:>18}{row['deepest_penetration_units']:>21.6g}"
              f"{math.degrees(row['largest_angle_deviation_rad']):>13.4f} deg{where}")
    for path in figures.get("plots", []):
        print(f"wrote {path}")
    return 0


def _plots_folder(directory):
    """The --plots folder, made now so that one that cannot be made is said before the work."""
    from pathlib import Path

    from trackcore.errors import ParameterError

    folder = Path(directory)
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise ParameterError(f"--plots {directory}: cannot make the folder: {error.strerror or error}") from None
    return folder


def _plots(correction, hierarchy, directory):
    """The correction's pictures, the compressed one with the trainee kept within 0.1 % of the body height."""
    from trackcore.compress import compress
    from trackcore.display import resolve_tolerance
    from trackcore.plot import plot_correction

    bound = resolve_tolerance(hierarchy, correction.sequence.names, "0.1%", "position")
    keys = compress(correction.sequence, bound, metric="position", hierarchy=hierarchy)
    return plot_correction(correction, hierarchy, directory, keys)
