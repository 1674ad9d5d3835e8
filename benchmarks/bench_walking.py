"""The walking generator: issue 15's bars for the default planted walk, per RV, and the live headroom.

Per RV on the built-in humanoid, over 5 cycles: the worst stance slip per support phase (straight
and on a 2 m circle; bar 1 mm), the lowest heel or toe tip (bar: not below the floor, to 0.01 mm), the largest velocity jump
of any DOF at 100 / 200 / 400 Hz (bar: each doubling leaves at most 0.65 of it, as
tests/test_walking_smoothness.py), and the RMS and largest difference of the sagittal hip, knee and
ankle angles from the ``feet = "model"`` walk's (bars 1 / 2 / 3 degrees RMS, 6 at every frame,
at RV 0.5 to 2). A step must also take well under a frame at 100 Hz (10 ms), and so must the
slowest step of a live walk whose speed changes at every step, in CPU time (what the step costs;
on a shared machine the wall clock adds other processes' turns): the plan then comes from the
shipped grid, never from a solve.
"""

import sys
import time

from _timing import best_time, report
from trackcore_generators import walking_measure as measure
from trackcore_generators import walking_model as model
from trackcore_generators.walking import Walking
from trackcore.figure import humanoid
from trackcore.sequence import record

RATE, SECONDS = 100.0, 4.0
CYCLES = 5  # cycles walked for the slip and the difference from the model
SPEEDS = (0.3, 0.5, 1.0, 1.5, 2.0, 3.0)
MODEL_SPEEDS = (0.5, 1.0, 1.5, 2.0)  # where the issue bars the difference from the model
RATES = (100.0, 200.0, 400.0)
CIRCLE = "circle:2"
SLIP, HALVING, LARGEST = 1e-3, 0.65, 6.0
FLOOR = -1e-5  # m: "not below the floor", to a hundredth of a millimetre (the solvers' rounding)
RMS = {"hip": 1.0, "knee": 2.0, "ankle": 3.0}


def _frames(figure, rv, duration, rate=RATE, **params):
    return record(Walking(figure, rv=rv, **params), duration, rate).frames()


def measure_speed(figure, rv):
    """One row of the table: a dict of the figures at ``rv`` and whether each bar holds."""
    cycle = model.timing(rv).cycle
    _, planted = _frames(figure, rv, CYCLES * cycle)
    _, circle = _frames(figure, rv, CYCLES * cycle, path=CIRCLE)
    _, plain = _frames(figure, rv, CYCLES * cycle, feet="model")
    row = {"slip": max(max(measure.slip_per_support(figure, planted, side), default=0.0) for side in "rl"),
           "circle_slip": max(max(measure.slip_per_support(figure, circle, side), default=0.0) for side in "rl"),
           "lowest": min(measure.lowest_foot(figure, planted), measure.lowest_foot(figure, circle)),
           "jumps": [measure.largest_velocity_jump(*_frames(figure, rv, 1.2 * cycle, rate)) for rate in RATES],
           "model": measure.difference_from_model(figure, planted, plain)}
    ok = {"planted": max(row["slip"], row["circle_slip"]) <= SLIP and row["lowest"] >= FLOOR,
          "c1": all(fine <= HALVING * coarse for coarse, fine in zip(row["jumps"], row["jumps"][1:]))}
    if rv in MODEL_SPEEDS:
        ok["model"] = all(rms <= RMS[joint] and largest <= LARGEST for joint, (rms, largest) in row["model"].items())
    return row, ok


def print_table(rows):
    print("| RV | slip straight / circle | lowest foot | largest velocity jump 100 / 200 / 400 Hz (rad/s) "
          "| hip RMS / max | knee RMS / max | ankle RMS / max |")
    print("|---|---|---|---|---|---|---|")
    for rv, (row, _) in rows.items():
        joints = " | ".join(f"{rms:.1f} / {largest:.1f}" for rms, largest in row["model"].values())
        print(f"| {rv:g} | {row['slip'] * 1e3:.2f} / {row['circle_slip'] * 1e3:.2f} mm | {row['lowest'] * 1e3:+.2f} mm "
              f"| {' / '.join(f'{j:.2f}' for j in row['jumps'])} | {joints} |")


def main():
    figure = humanoid()
    rows = {rv: measure_speed(figure, rv) for rv in SPEEDS}
    print_table(rows)
    results = []
    for rv, (_, ok) in rows.items():
        for bar, held in ok.items():
            print(f"walking RV {rv:g}, {bar}: {'PASS' if held else 'FAIL'}")
            results.append(held)
    frames = int(RATE * SECONDS) + 1
    for feet in ("model", "planted"):
        seconds = best_time(lambda: record(Walking(figure, speed=1.2, feet=feet), SECONDS, RATE), repeat=3)
        per_step = seconds / frames
        print(f"walking, feet = {feet}: {per_step * 1e3:.2f} ms a step ({frames} steps at {RATE:g} Hz)")
        results.append(report(f"walking ({feet}) headroom at {RATE:g} Hz", (1.0 / RATE) / per_step, 2.0))
    results.append(report(f"walking (planted) slowest step (CPU) at {RATE:g} Hz with the speed changing every step",
                          (1.0 / RATE) / slowest_live_step(figure), 1.0))
    return all(results)


def slowest_live_step(figure, seconds=SECONDS):
    """The longest single step (CPU s) of a planted walk whose RV ramps from 0.6 to 2.4 and back, set each step."""
    generator = Walking(figure, rv=0.6)
    frames = int(RATE * seconds)
    slowest = 0.0
    for i in range(frames):
        rv = 0.6 + 1.8 * (1 - abs(2 * i / frames - 1))
        start = time.process_time()
        generator.set(rv=rv)
        generator.step(i / RATE, 0.0 if i == 0 else 1.0 / RATE, {})
        slowest = max(slowest, time.process_time() - start)
    return slowest


if __name__ == "__main__":
    sys.exit(0 if main() else 1)
