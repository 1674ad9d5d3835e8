"""`track demo`: the paper's case study on the built-in humanoid, headless, into ./track-demo/."""

from trackcore.commands._common import positive

VERB = "demo"
HELP = ("the TRACK case study end to end: a walk (the model's curves, the coach), its Coach-Trainee "
        "correction of heels and toes against the floor, anticipating (the trainee), the compression filter, "
        "the generator's planted walk beside them; writes BVH and .trk files, PNG plots, a GIF of coach and "
        "trainee and report.json into ./track-demo/ (or --out), plus a "
        "key-framed reach and wave")
EXAMPLE = "track demo --out ./track-demo --speed 1.3"


def add_arguments(parser):
    parser.add_argument("--out", default="track-demo", help="output folder (default: ./track-demo)")
    parser.add_argument("--speed", type=positive, default=1.2, help="walking speed in m/s (default: 1.2)")
    parser.add_argument("--duration", type=positive, default=4.0, help="seconds of walking (default: 4)")
    parser.add_argument("--rate", type=positive, default=100.0, help="frames per second (default: 100)")
    parser.add_argument("--json", action="store_true", help="print the folder (output), the files and the report as JSON")


def run(args):
    import sys

    from pathlib import Path

    from trackcore import demo
    from trackcore.commands._common import print_json
    from trackcore.errors import ParameterError
    from trackcore.figure import humanoid
    from trackcore.formats.budget import TRACK_BYTES, check_fits
    from trackcore.sequence import frame_count

    if Path(args.out).exists() and not Path(args.out).is_dir():
        raise ParameterError(f"--out {args.out}: exists and is not a folder")
    check_fits(frame_count(args.duration, args.rate, "--rate"), TRACK_BYTES * len(humanoid().dofs),
               f"--duration {args.duration:g} at --rate {args.rate:g}")

    def progress(text):
        if sys.stderr.isatty() and not args.json:
            print(f"demo: {text}...", file=sys.stderr, flush=True)

    result = demo.run(args.out, speed=args.speed, duration=args.duration, rate=args.rate, progress=progress)
    if args.json:
        print_json({"output": str(args.out), "files": result.files, "report": result.report})
        return 0
    width = max(len(role) for role in result.files)
    for role, path in result.files.items():
        print(f"{role:<{width}}  {path}")
    report = result.report
    print(f"floor penetration of heels and toes: {report['coach']['deepest_penetration_m'] * 1000:.1f} mm "
          f"before, {report['trainee']['deepest_penetration_m'] * 1000:.1f} mm after the correction")
    jumps = report["correction"]["velocity_jump_per_frame"]
    print(f"correction anticipating {report['correction']['lookahead_s']:g} s: where contacts come or go it changes "
          f"the joint velocities (trainee - coach) by at most {jumps['correction_rad_s']:.3f} rad/s per frame, "
          f"{jumps['times_smaller']:.0f}x less than hard switching; the trainee's own velocity changes there are "
          f"the coach's ({jumps['trainee_rad_s']:.2f} and {jumps['coach_rad_s']:.2f} rad/s per frame)")
    compression = report["compression"]
    print(f"keys: {compression['keys_before']} before, {compression['keys_after']} after the compression")
    print(f"done in {report['seconds']['total']:.1f} s")
    return 0
