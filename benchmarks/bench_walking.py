"""The walking generator live: a step must take well under a frame at 100 Hz (10 ms)."""

import sys

from _timing import best_time, report
from trackcore_generators.walking import Walking
from trackcore.figure import humanoid
from trackcore.sequence import record

RATE, SECONDS = 100.0, 4.0


def main():
    figure = humanoid()
    frames = int(RATE * SECONDS) + 1
    results = []
    for feet in ("model", "planted"):
        seconds = best_time(lambda: record(Walking(figure, speed=1.2, feet=feet), SECONDS, RATE), repeat=3)
        per_step = seconds / frames
        print(f"walking, feet = {feet}: {per_step * 1e3:.2f} ms a step ({frames} steps at {RATE:g} Hz)")
        results.append(report(f"walking ({feet}) headroom at {RATE:g} Hz", (1.0 / RATE) / per_step, 2.0))
    return all(results)


if __name__ == "__main__":
    sys.exit(0 if main() else 1)
