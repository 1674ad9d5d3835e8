"""Coach-Trainee benchmark: the two-leg floor case at 100 Hz, against real time.

Two inputs: the walking generator's model walk of the built-in humanoid at 1.2 m/s (its
C1 curves as they are: heels and toes sink below y = 0) with the floor at y = -0.01 and a
2 cm zone, and walk01_zxy.bvh (a real walk, centimetres) with the floor raised to y = 9 and
a 3 cm zone. Heel and toe of both legs are constrained. Prints seconds of motion corrected
per second of computation at 100 Hz (bar: 10x real time), the penetration before and
after, and, at several sampling rates (the model walk recorded at each, the file
resampled), the largest frame-to-frame joint velocity jump where the chains' constraints
come or go, with the transition zone and with hard switching (bar: 10x smaller): the
trainee's own (the case study's figure), the correction's (trainee - coach, which leaves
out the coach's own accelerations) and the coach's, with the coach's fastest crossing of
the floor and the bound that sets on any zone of that thickness.
Run: ``python benchmarks/bench_correct.py``.
"""

import argparse
import sys
import time
from pathlib import Path

from trackcore import formats
from trackcore.constraints import floor
from trackcore.correct import boundary_jumps, coach_trainee, crossing_speed

BVH = Path(__file__).resolve().parents[2] / "shared" / "data" / "bvh" / "walk01_zxy.bvh"


def humanoid_case(seconds):
    from trackcore.figure import humanoid
    from trackcore.generator import create
    from trackcore.sequence import record

    h = humanoid()

    def at(rate):
        return record(create("walking", h, {"feet": "model", "speed": 1.2}), seconds, rate), None

    return "humanoid model walk at 1.2 m/s, floor y = -0.01, zone 2 cm", h, at, \
        ["l_heel", "l_toe_tip", "r_heel", "r_toe_tip"], -0.01, 0.02


def bvh_case(path):
    motion = formats.read(path)
    return f"{path.name}, floor y = 9, zone 3 (cm)", motion.hierarchy, lambda rate: (motion.sequence, rate), \
        ["LeftFoot", "LeftFoot.end", "RightFoot", "RightFoot.end"], 9.0, 3.0


def report(label, h, sequence_at, effectors, level, thickness, rates):
    """Print the case's figures; return its real-time factor and, per rate, the trainee's jump ratio."""
    sequence, rate = sequence_at(100.0)
    began, began_cpu = time.perf_counter(), time.process_time()
    result = coach_trainee(sequence, h, [floor(level, thickness)], effectors, rate=rate)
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
    print(f"  velocity jumps at the boundary (rad/s per frame): trainee | correction (trainee - coach) | coach")
    ratios = {}
    for rate in rates:
        sequence, resample = sequence_at(rate)
        soft = coach_trainee(sequence, h, [floor(level, thickness)], effectors, rate=resample)
        zone = boundary_jumps(soft)
        hard = boundary_jumps(coach_trainee(sequence, h, [floor(level, 0.0)], effectors, rate=resample))
        speed = crossing_speed(soft)
        print(f"  {rate:5.0f} Hz: zone {zone['trainee']:.3f} | {zone['correction']:.3f} | {zone['coach']:.3f}; "
              f"hard {hard['trainee']:.3f} | {hard['correction']:.3f} | {hard['coach']:.3f}; "
              f"{hard['trainee'] / zone['trainee']:.1f}x | {hard['correction'] / zone['correction']:.1f}x smaller "
              f"with the zone (the coach crosses at up to {speed:.3g}/s, {speed / rate:.3g} per frame: a zone "
              f"this thick can do at most {2 * thickness * rate / speed:.1f}x against a steady crossing)")
        ratios[rate] = hard["trainee"] / zone["trainee"]
    return duration / seconds, ratios


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=10.0, help="length of the humanoid walk")
    parser.add_argument("--bvh", type=Path, default=BVH)
    parser.add_argument("--rates", default="100,200,400,800", help="rates for the velocity-jump comparison")
    args = parser.parse_args(argv)
    rates = [float(r) for r in args.rates.split(",")]
    missed = []
    for case in (humanoid_case(args.seconds), bvh_case(args.bvh)):
        speed, ratios = report(*case, rates)
        name = case[0].split(",")[0]
        if speed < 10:
            missed.append(f"{name}: {speed:.1f}x real time at 100 Hz (bar 10x)")
        best = max(ratios, key=ratios.get)
        if ratios[best] < 10:
            missed.append(f"{name}: the zone's velocity jump is at best {ratios[best]:.1f}x smaller (bar 10x)")
        else:
            print(f"  the zone's jump is 10x smaller from {min(r for r in ratios if ratios[r] >= 10):.0f} Hz")
    for line in missed:
        print(f"MISSED {line}")
    return 1 if missed else 0


if __name__ == "__main__":
    sys.exit(main())
