"""Coach-Trainee benchmark: the two-leg floor case at 100 Hz, against real time.

Two inputs: a walk of the built-in humanoid (the walking generator) with the floor raised
1 cm, and walk01_zxy.bvh (a real walk, centimetres) with the floor at y = 9. Heel and
toe of both legs are constrained. Prints seconds of motion corrected per second of
computation, the penetration before and after, and the largest frame-to-frame joint
velocity jump at the constraint boundaries (the trainee's own, and that of its deviation
from the coach, which leaves out the coach's own accelerations) with the transition zone
and with hard switching, at several sampling rates. Run: ``python benchmarks/bench_correct.py``.
"""

import argparse
import sys
import time
from pathlib import Path

from trackcore import formats
from trackcore.constraints import floor
from trackcore.correct import boundary_frames, coach_trainee, velocity_jumps

BVH = Path(__file__).resolve().parents[2] / "shared" / "data" / "bvh" / "walk01_zxy.bvh"


def humanoid_case(seconds):
    from generators.walking import Walking
    from trackcore.figure import humanoid
    from trackcore.sequence import record

    h = humanoid()
    return "humanoid walk, floor raised 1 cm, zone 1 cm", h, record(Walking(h), seconds, 100.0), \
        ["l_heel", "l_toe_tip", "r_heel", "r_toe_tip"], 0.01, 0.01


def bvh_case(path):
    motion = formats.read(path)
    return f"{path.name}, floor y = 9, zone 3 (cm)", motion.hierarchy, motion.sequence, \
        ["LeftFoot", "LeftFoot.end", "RightFoot", "RightFoot.end"], 9.0, 3.0


def boundary_jumps(result):
    """The trainee's joint velocity jump, and that of its deviation from the coach, at the boundary frames."""
    near = boundary_frames(result.coach_distance)
    return (float(velocity_jumps(result.times, result.trainee)[near].max()),
            float(velocity_jumps(result.times, result.trainee - result.coach)[near].max()))


def report(label, h, sequence, effectors, level, thickness, rates):
    began, began_cpu = time.perf_counter(), time.process_time()
    result = coach_trainee(sequence, h, [floor(level, thickness)], effectors, rate=100.0)
    seconds, cpu = time.perf_counter() - began, time.process_time() - began_cpu
    duration = float(result.times[-1] - result.times[0])
    summary = result.summary()
    print(label)
    print(f"  {result.times.size} frames at 100 Hz ({duration:.2f} s of motion) corrected in {seconds:.3f} s: "
          f"{duration / seconds:.1f}x real time ({cpu:.3f} s of CPU: {duration / cpu:.1f}x; the machine is shared)")
    print(f"  deepest penetration before {summary['before']['deepest_penetration']:.4g}, "
          f"after {summary['after']['deepest_penetration']:.4g}; violating frames "
          f"{summary['before']['violating_frames']} -> {summary['after']['violating_frames']}; "
          f"largest joint deviation {summary['after']['largest_deviation']:.3f} rad")
    for rate in rates:
        zone = boundary_jumps(coach_trainee(sequence, h, [floor(level, thickness)], effectors, rate=rate))
        hard = boundary_jumps(coach_trainee(sequence, h, [floor(level, 0.0)], effectors, rate=rate))
        print(f"  {rate:5.0f} Hz: joint velocity jump at the boundary, zone {zone[0]:.3f} rad/s, hard switching "
              f"{hard[0]:.3f} rad/s: {hard[0] / zone[0]:.1f}x smaller with the zone; jump of the deviation "
              f"from the coach {zone[1]:.3f} vs {hard[1]:.3f}: {hard[1] / zone[1]:.1f}x")


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=10.0, help="length of the humanoid walk")
    parser.add_argument("--bvh", type=Path, default=BVH)
    parser.add_argument("--rates", default="100,200,400", help="rates for the velocity-jump comparison")
    args = parser.parse_args(argv)
    rates = [float(r) for r in args.rates.split(",")]
    report(*humanoid_case(args.seconds), rates)
    report(*bvh_case(args.bvh), rates)
    return 0


if __name__ == "__main__":
    sys.exit(main())
