"""Coach-Trainee benchmark: the two-leg floor case, online and anticipating, against hard switching.

Two inputs: the walking generator's model walk of the built-in humanoid at 1.2 m/s (its
C1 curves as they are: heels and toes sink below y = 0) with the floor at y = -0.01, and
walk01_zxy.bvh (a real walk, centimetres) with the floor raised to y = 9. Heel and toe of
both legs are constrained. Three corrections of each, on the same input: hard switching
(no zone, online), the online zone (2 cm on the humanoid, 3 cm on the file: the case study's)
and the anticipating correction (a 2 cm zone and a 0.2 s lookahead).

Prints seconds of motion corrected per second of computation at 100 Hz, of the process's
CPU time (bar: 10x real time for the online correction; the anticipating one is reported) and
of the wall clock (which on a shared machine counts the others' work too), the penetration before and
after, and, at several sampling rates (the model walk recorded at each, the file resampled),
the largest frame-to-frame joint velocity jump where the chains' constraints come or go:
the correction's (trainee - coach, what the switching adds) and the trainee's own, with the
coach's, and each as a ratio against hard switching's (bar: 10x smaller with the
anticipating correction at 100 Hz, on both inputs). The online zone's bound, 2 W / (v dt)
for the coach's fastest crossing v, is printed beside it.
Run: ``python benchmarks/bench_correct.py``.
"""

import argparse
import sys
import time
from pathlib import Path

from trackcore import formats
from trackcore.constraints import floor
from trackcore.correct import coach_trainee
from trackcore.jumps import boundary_jumps, crossing_speed

BVH = Path(__file__).resolve().parents[2] / "shared" / "data" / "bvh" / "walk01_zxy.bvh"
LOOKAHEAD = 0.2  # s
ANTICIPATING_ZONE = {"humanoid": 0.02, "walk01": 2.0}  # the "at most 2 cm"


def humanoid_case(seconds):
    from trackcore.figure import humanoid
    from trackcore.generator import create
    from trackcore.sequence import record

    h = humanoid()

    def at(rate):
        return record(create("walking", h, {"feet": "model", "speed": 1.2}), seconds, rate), None

    return "humanoid", "humanoid model walk at 1.2 m/s, floor y = -0.01 (m)", h, at, \
        ["l_heel", "l_toe_tip", "r_heel", "r_toe_tip"], -0.01, 0.02


def bvh_case(path):
    motion = formats.read(path)
    return "walk01", f"{path.name}, floor y = 9 (cm)", motion.hierarchy, lambda rate: (motion.sequence, rate), \
        ["LeftFoot", "LeftFoot.end", "RightFoot", "RightFoot.end"], 9.0, 3.0


def timed(sequence, h, constraints, effectors, rate, lookahead):
    """The correction and its real-time factor (wall clock and CPU)."""
    began, began_cpu = time.perf_counter(), time.process_time()
    result = coach_trainee(sequence, h, constraints, effectors, rate=rate, lookahead=lookahead)
    seconds, cpu = time.perf_counter() - began, time.process_time() - began_cpu
    duration = float(result.times[-1] - result.times[0])
    return result, duration / seconds, duration / cpu


def report(name, label, h, sequence_at, effectors, level, zone, rates):
    """Print the case's figures; return the online real-time factor (CPU time) and, per rate, the
    anticipating correction's jump ratio against hard switching."""
    anticipating_zone = ANTICIPATING_ZONE[name]
    sequence, rate = sequence_at(100.0)
    print(label)
    for mode, width, lookahead in (("online", zone, 0.0), ("anticipating", anticipating_zone, LOOKAHEAD)):
        result, speed, cpu_speed = timed(sequence, h, [floor(level, width)], effectors, rate, lookahead)
        summary = result.summary()
        print(f"  {mode} (zone {width:g}, lookahead {lookahead:g} s): {result.times.size} frames at 100 Hz "
              f"corrected at {cpu_speed:.1f}x real time in CPU time ({speed:.1f}x by the wall clock); "
              f"deepest penetration {summary['before']['deepest_penetration_units']:.4g} -> "
              f"{summary['after']['deepest_penetration_units']:.4g}; violating frames "
              f"{summary['before']['violating_frames']} -> {summary['after']['violating_frames']}; largest joint "
              f"deviation {summary['after']['largest_angle_deviation_rad']:.3f} rad")
        if mode == "online":
            online_speed = cpu_speed
    print("  velocity jumps at the boundary, rad/s per frame: correction (trainee - coach) | trainee | coach")
    ratios = {}
    for rate in rates:
        sequence, resample = sequence_at(rate)
        hard = boundary_jumps(coach_trainee(sequence, h, [floor(level)], effectors, rate=resample))
        online = coach_trainee(sequence, h, [floor(level, zone)], effectors, rate=resample)
        eased = boundary_jumps(coach_trainee(sequence, h, [floor(level, anticipating_zone)], effectors,
                                             rate=resample, lookahead=LOOKAHEAD))
        speed = crossing_speed(online)
        online = boundary_jumps(online)
        print(f"  {rate:5.0f} Hz: hard {hard['correction']:.3f} | {hard['trainee']:.3f}; "
              f"online {online['correction']:.3f} | {online['trainee']:.3f} "
              f"({hard['correction'] / online['correction']:.1f}x | {hard['trainee'] / online['trainee']:.1f}x; "
              f"its bound {2 * zone * rate / speed:.1f}x); anticipating {eased['correction']:.3f} | "
              f"{eased['trainee']:.3f} ({hard['correction'] / eased['correction']:.1f}x | "
              f"{hard['trainee'] / eased['trainee']:.1f}x); coach {eased['coach']:.3f}")
        ratios[rate] = hard["correction"] / eased["correction"]
    return online_speed, ratios


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=10.0, help="length of the humanoid walk")
    parser.add_argument("--bvh", type=Path, default=BVH)
    parser.add_argument("--rates", default="100,200,400", help="rates for the velocity-jump comparison")
    args = parser.parse_args(argv)
    rates = [float(r) for r in args.rates.split(",")]
    missed = []
    for case in (humanoid_case(args.seconds), bvh_case(args.bvh)):
        speed, ratios = report(*case, rates)
        name = case[0]
        if speed < 10:
            missed.append(f"{name}: the online correction runs at {speed:.1f}x real time at 100 Hz, in CPU time "
                          "(bar 10x)")
        if 100.0 in ratios and ratios[100.0] < 10:
            missed.append(f"{name}: the anticipating correction's velocity jump at 100 Hz is {ratios[100.0]:.1f}x "
                          "smaller than hard switching's (bar 10x)")
    for line in missed:
        print(f"MISSED {line}")
    return 1 if missed else 0


if __name__ == "__main__":
    sys.exit(main())
