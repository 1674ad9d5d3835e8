"""Hermite evaluation of 100 tracks x 100,000 times, against scipy's CubicHermiteSpline.

Each track is built and evaluated by trackcore and then by scipy, track by track, and the
best of seven runs of each is kept per track: on a busy machine a batch of 100 tracks timed
as a whole swung from 0.2x to 1.2x from one run to the next.
"""

import numpy as np
from scipy.interpolate import CubicHermiteSpline

from _timing import interleaved, interleaved_each, report
from trackcore.sequence import Sequence
from trackcore.track import Track

TRACKS, TIMES, KEYS = 100, 100_000, 200


def main():
    rng = np.random.default_rng(1994)
    keys = []
    for _ in range(TRACKS):
        times = np.sort(rng.uniform(0, 10, KEYS))
        keys.append((times, rng.normal(size=KEYS), rng.normal(size=KEYS)))
    query = np.linspace(0, 10, TIMES)

    def ours(times, values, slopes):
        return Track(times, values, slopes)(query)

    def scipy_spline(times, values, slopes):
        return CubicHermiteSpline(times, values, slopes)(query)

    inside = [(query >= t[0]) & (query <= t[-1]) for t, _, _ in keys]
    error = max(np.abs(ours(*k) - scipy_spline(*k))[m].max() for k, m in zip(keys, inside))
    best = interleaved_each({"ours": ours, "scipy": scipy_spline}, keys)
    print(f"hermite: {TRACKS} tracks x {TIMES} times, {KEYS} keys each; max difference to scipy inside the keys {error:.2e}")
    print(f"  trackcore {best['ours'] * 1e3:.1f} ms, scipy CubicHermiteSpline {best['scipy'] * 1e3:.1f} ms")
    separate = report("hermite speed vs CubicHermiteSpline, own keys per track", best["scipy"] / best["ours"], 1.0)

    times = np.sort(rng.uniform(0, 10, KEYS))
    values, slopes = rng.normal(size=(KEYS, TRACKS)), rng.normal(size=(KEYS, TRACKS))
    names = [f"dof{j}" for j in range(TRACKS)]

    def ours_shared():  # built each time, as the spline is: a Sequence's tables are built once, then kept
        return Sequence.from_frames(times, names, values, slopes).sample(query)

    def scipy_shared():
        return CubicHermiteSpline(times, values, slopes)(query)

    best = interleaved({"ours": ours_shared, "scipy": scipy_shared}, repeat=5)
    print(f"  common time base: trackcore {best['ours'] * 1e3:.1f} ms, "
          f"scipy (one spline of {TRACKS} columns) {best['scipy'] * 1e3:.1f} ms")
    print(f"hermite speed vs CubicHermiteSpline, tracks on a common time base (scipy's PPoly inside): "
          f"{best['scipy'] / best['ours']:.2f}x")
    return separate


if __name__ == "__main__":
    raise SystemExit(0 if main() else 1)
