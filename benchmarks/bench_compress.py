"""Benchmark of the compression filter on cmu_01_01.bvh, every track.

At a largest joint-position error of 1 % of the body height, compare the number of keys
kept by the default (method=refit, metric=position) with

- Ramer-Douglas-Peucker on every track with linear interpolation, and
- track1994 (the paper's method, per track with its area criterion),

each searched (bisection) for the loosest setting that meets the same bound, in two
ways: "standard", one tolerance for every track as a curve editor takes it (degrees
for rotations, file units for lengths), the bars' reference; and "lever-arm scaled",
each track's tolerance divided by the farthest distance its DOF moves a point, which
lends the baselines half of the position metric's idea. Also times the default
against loading the file, in the same run (best of several runs).

Run: python benchmarks/bench_compress.py
"""

import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from trackcore import formats  # noqa: E402
from trackcore.compress import _points, body_height, compress, position_weights  # noqa: E402
from trackcore.kinematics import positions  # noqa: E402

FILE = ROOT.parent / "shared" / "data" / "bvh" / "cmu_01_01.bvh"
BARS = {"refit / RDP keys": 0.5, "refit / track1994 keys": 0.7, "refit time / load time": 10.0}


def best_times(actions, repeats):
    """Best wall time of each action, run in turn ``repeats`` times (so they share the machine's load)."""
    best, results = [np.inf] * len(actions), [None] * len(actions)
    for _ in range(repeats):
        for k, action in enumerate(actions):
            started = time.perf_counter()
            results[k] = action()
            best[k] = min(best[k], time.perf_counter() - started)
    return best, results


def rdp_keys(times, values, tolerance):
    """Indices kept by Ramer-Douglas-Peucker (linear interpolation, max-abs error)."""
    keep = np.zeros(times.size, dtype=bool)
    keep[[0, -1]] = True
    stack = [(0, times.size - 1)]
    while stack:
        a, b = stack.pop()
        if b - a < 2:
            continue
        span = times[a:b + 1]
        line = values[a] + (values[b] - values[a]) * (span - times[a]) / (times[b] - times[a])
        error = np.abs(values[a:b + 1] - line)
        worst = int(np.argmax(error))
        if error[worst] > tolerance:
            keep[a + worst] = True
            stack += [(a, a + worst), (a + worst, b)]
    return np.flatnonzero(keep)


class Figure:
    """The motion, its reference joint positions and what a bound means per DOF."""

    def __init__(self, motion):
        self.motion = motion
        self.hierarchy = motion.hierarchy
        self.sequence = motion.sequence
        self.times = self.sequence.times
        self.values = self.sequence.sample(self.times, self.hierarchy.dofs)
        self.points = _points(self.hierarchy)
        self.reference = positions(self.hierarchy, self.values, nodes=self.points)
        self.bound = 0.01 * body_height(self.hierarchy)
        weights = position_weights(self.hierarchy, self.hierarchy.dofs, self.values)
        self.scales = {"standard": np.where(self.hierarchy.rotational, np.radians(1.0), 1.0),
                       "scaled": np.where(weights > 0, self.bound / np.maximum(weights, 1e-12), 10.0 * self.bound)}

    def error(self, values):
        moved = positions(self.hierarchy, values, nodes=self.points)
        return float(np.sqrt(((moved - self.reference) ** 2).sum(axis=2)).max())

    def rdp(self, scale, scheme):
        keys, approx = 0, np.empty_like(self.values)
        for j in range(self.values.shape[1]):
            kept = rdp_keys(self.times, self.values[:, j], scale * self.scales[scheme][j])
            keys += kept.size
            approx[:, j] = np.interp(self.times, self.times[kept], self.values[kept, j])
        return keys, self.error(approx)

    def track1994(self, scale, scheme):
        tolerance = dict(zip(self.hierarchy.dofs, scale * self.scales[scheme]))
        out = compress(self.sequence, tolerance, "track1994", "area")
        return out.key_count(), self.error(out.sample(self.times, self.hierarchy.dofs))


def loosest(run, low, high, steps=10):
    """Bisection (on a log scale) for the largest factor whose error meets the bound."""
    best = None
    for _ in range(steps):
        middle = np.sqrt(low * high)
        keys, error = run(middle)
        if error <= FIGURE.bound:
            best, low = (keys, error, middle), middle
        else:
            high = middle
    if best is None:
        keys, error = run(low)
        best = (keys, error, low)
    return best


def main():
    global FIGURE
    motion = formats.read(FILE)  # imports and plugin discovery are not part of loading the file
    FIGURE = Figure(motion)
    bound = FIGURE.bound
    (load_time, run_time), (_, ours) = best_times(
        [lambda: formats.read(FILE),
         lambda: compress(motion.sequence, bound, hierarchy=motion.hierarchy, metric="position")], 7)
    our_keys = ours.key_count()
    our_error = FIGURE.error(ours.sample(FIGURE.times, motion.hierarchy.dofs))
    rdp = loosest(lambda s: FIGURE.rdp(s, "standard"), 1e-4, 10.0)
    paper = loosest(lambda s: FIGURE.track1994(s, "standard"), 1e-5, 1.0)
    rdp_scaled = loosest(lambda s: FIGURE.rdp(s, "scaled"), 0.02, 50.0)
    paper_scaled = loosest(lambda s: FIGURE.track1994(s, "scaled"), 0.01, 20.0)
    total = FIGURE.values.size
    print(f"file: {FILE.name}, {len(FIGURE.times)} frames x {FIGURE.values.shape[1]} tracks = {total} keys")
    print(f"bound: max joint-position error <= {bound:.4f} (1% of the body height {bound * 100:.3f})")
    print(f"{'method':<44} {'keys':>8} {'kept':>7} {'error/bound':>12} {'setting':>10}")
    rows = (("refit, position metric (the default)", (our_keys, our_error, None)),
            ("RDP, linear, one tolerance (deg/units)", rdp),
            ("track1994, area, one tolerance (deg/units)", paper),
            ("RDP, linear, lever-arm scaled", rdp_scaled),
            ("track1994, area, lever-arm scaled", paper_scaled))
    for label, (keys, error, setting) in rows:
        shown = "" if setting is None else f"{setting:.4g}"
        print(f"{label:<44} {keys:>8} {keys / total:>7.3f} {error / bound:>12.3f} {shown:>10}")
    ratios = {"refit / RDP keys": our_keys / rdp[0],
              "refit / track1994 keys": our_keys / paper[0],
              "refit time / load time": run_time / load_time}
    print(f"load {load_time * 1000:.1f} ms, default compression {run_time * 1000:.1f} ms (best of runs)")
    print(f"against the lever-arm scaled baselines (no bar): refit / RDP {our_keys / rdp_scaled[0]:.3f}, "
          f"refit / track1994 {our_keys / paper_scaled[0]:.3f}")
    failed = False
    for name, value in ratios.items():
        ok = value <= BARS[name]
        failed |= not ok
        print(f"{name:<26} {value:6.3f}  (bar <= {BARS[name]}: {'met' if ok else 'NOT MET'})")
    if our_error > bound:
        print("the default broke its bound")
        failed = True
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
