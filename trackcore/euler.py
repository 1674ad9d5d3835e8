"""The Euler filter: rotation tracks without jumps of a whole turn or gimbal flips.

Euler angles (a, b, c) about three distinct axes and (a + pi, pi - b, c + pi) give the
same rotation, as do angles differing by whole turns. The filter picks, key after key,
the equivalent closest to the previous key, so a curve never jumps where the rotation
does not. Apply it after import and before blending or compressing.
"""

import math

import numpy as np

from trackcore.edit import all_keys, assemble

TURN = 2.0 * math.pi


def unwrap(values):
    """Angles (n,) with whole turns added so consecutive ones differ by at most half a turn."""
    return np.unwrap(np.asarray(values, dtype=float))


def _closest_turn(value, previous):
    return value + TURN * round((previous - value) / TURN)


def _filter_triple(values, slopes):
    """Per key (n, 3) choose between the two equivalent triples and whole turns."""
    rows = values.tolist()
    flips = np.zeros(len(rows), dtype=bool)
    previous = rows[0]
    for k in range(1, len(rows)):
        a, b, c = rows[k]
        plain = [_closest_turn(v, p) for v, p in zip((a, b, c), previous)]
        flipped = [_closest_turn(v, p) for v, p in zip((a + math.pi, math.pi - b, c + math.pi), previous)]
        if sum(abs(v - p) for v, p in zip(flipped, previous)) < sum(abs(v - p) for v, p in zip(plain, previous)):
            rows[k], flips[k] = flipped, True
        else:
            rows[k] = plain
        previous = rows[k]
    rates = slopes.copy()
    rates[flips, 1] = -slopes[flips, 1]
    return np.array(rows), rates


def euler_filter(sequence, hierarchy):
    """A new Sequence whose rotation tracks are filtered (values and slopes of keys).

    The three rotation tracks of a joint keyed at the same instants are filtered
    together (flips included); any other rotation track is unwrapped on its own.
    """
    tracks = all_keys(sequence)
    done = set()
    for group in hierarchy.groups:
        names = [hierarchy.nodes[i].name for i in group.nodes]
        names = [n for n in names if n in tracks and hierarchy.is_rotational(n)]
        if len(names) == 3 and all(np.array_equal(tracks[n].times, tracks[names[0]].times) for n in names):
            values = np.column_stack([tracks[n].values for n in names])
            slopes = np.column_stack([tracks[n].slopes for n in names])
            values, slopes = _filter_triple(values, slopes)
            for j, n in enumerate(names):
                tracks[n].values, tracks[n].slopes = values[:, j], slopes[:, j]
            done.update(names)
    for name, keys in tracks.items():
        if name not in done and hierarchy.is_rotational(name):
            keys.values = unwrap(keys.values)
    return assemble(sequence, tracks)
