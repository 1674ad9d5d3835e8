"""Concatenation and blending of sequences.

- :func:`concat`: B follows A after a delay; ``absolute`` keeps B's values, ``relative``
  makes chosen tracks of B (by default the root's floor-plane translation and yaw)
  continue from A's end, B's floor-plane path turned by the change of yaw. Coincident
  end keys merge into one. A, B and the result may be the same sequence.
- :func:`blend`: B starts at the zone's start; over the zone the result goes from A to B
  with the weight 3u^2 - 2u^3, rotations along the shorter arc; the zone is sampled and
  compressed back to keys. Outside the zone the result is exactly A before, B after.
"""

import numpy as np

from trackcore.compress import compress
from trackcore.edit import TIME_TOLERANCE, Keys, all_keys, assemble, keys_of
from trackcore.errors import EditError, ParameterError
from trackcore.sequence import Sequence
from trackcore.track import SlopeMode

MODES = ("absolute", "relative")


def root_heading(hierarchy):
    """The root's X translation, Z translation and yaw (Y rotation) track names (None if absent).

    These are the tracks a relative concatenation continues by default.
    """
    if not hierarchy.groups:
        raise EditError("the figure has no joints, so no root tracks")
    found = {}
    for i in hierarchy.groups[0].nodes:
        if hierarchy.dof_of_node[i] < 0:
            continue
        kind = "translation" if hierarchy.translational[i] else "rotation"
        found.setdefault((kind, int(hierarchy.axis_index[i])), hierarchy.nodes[i].name)
    return found.get(("translation", 0)), found.get(("translation", 2)), found.get(("rotation", 1))


def rotational_tracks(hierarchy, names):
    """The names among ``names`` that are rotational DOFs of ``hierarchy``."""
    return {n for n in names if hierarchy.is_rotational(n)}


def _shifted(sequence, offset):
    tracks = all_keys(sequence)
    for keys in tracks.values():
        keys.times = keys.times + offset
    return tracks


def concat(first, second, mode="absolute", delay=0.0, tracks=None, heading=None):
    """A new Sequence: ``second`` starting ``delay`` seconds after ``first`` ends.

    ``relative`` mode offsets the ``tracks`` of B so they continue from A's end values;
    ``heading`` = (x, z, yaw) names among them also turns B's floor-plane displacement
    by the yaw offset. A negative delay that makes a shared track overlap raises.
    """
    if mode not in MODES:
        raise ParameterError(f"unknown concatenation mode {mode!r} (one of {', '.join(MODES)})")
    if not first.times.size or not second.times.size:
        raise EditError("cannot concatenate an empty sequence")
    if not np.isfinite(delay):
        raise ParameterError(f"the delay must be a finite number of seconds, not {delay}")
    offset = first.end + float(delay) - second.start
    a, b = all_keys(first), _shifted(second, offset)
    for name in a.keys() & b.keys():
        if a[name].times[-1] > b[name].times[0] + TIME_TOLERANCE:
            raise EditError(f"track {name!r} of the first sequence ends at {a[name].times[-1]:g} s, after the "
                            f"second starts at {b[name].times[0]:g} s: use blend for overlapping sequences")
    if mode == "relative":
        _continue({n: k.values[-1] for n, k in a.items()}, b, [] if tracks is None else list(tracks), heading)
    out = dict(a)
    for name, keys in b.items():
        out[name] = _join(a[name], keys) if name in a else keys
    order = list(first.channels) + [n for n in second.channels if n not in first.channels]
    return assemble(first, {n: out[n] for n in order})


def _join(a, b):
    """A's keys then B's; coincident end keys become one key (mean value and slope)."""
    if abs(a.times[-1] - b.times[0]) > TIME_TOLERANCE:
        return Keys(np.concatenate([a.times, b.times]), np.concatenate([a.values, b.values]),
                    np.concatenate([a.slopes, b.slopes]), np.concatenate([a.modes, b.modes]), a.tension)
    values = np.concatenate([a.values[:-1], [0.5 * (a.values[-1] + b.values[0])], b.values[1:]])
    slopes = np.concatenate([a.slopes[:-1], [0.5 * (a.slopes[-1] + b.slopes[0])], b.slopes[1:]])
    free = SlopeMode.FREE in (a.modes[-1], b.modes[0])
    middle = SlopeMode.FREE if free else a.modes[-1]
    modes = np.concatenate([a.modes[:-1], [middle], b.modes[1:]]).astype(np.int8)
    return Keys(np.concatenate([a.times, b.times[1:]]), values, slopes, modes, a.tension)


def _continue(targets, b, names, heading):
    """Offset B's ``names`` so they start at ``targets`` (name -> value), its path turned with its yaw."""
    missing = [n for n in names if n not in targets or n not in b]
    if missing:
        raise EditError(f"relative mode: track {', '.join(map(repr, missing))} is not in both sequences")
    if heading is not None and all(n is not None and n in names for n in heading):
        x, z, yaw = heading
        _turn_path(b, x, z, targets[yaw] - b[yaw].values[0])
    for name in names:
        b[name].values = b[name].values + (targets[name] - b[name].values[0])


def _turn_path(b, x, z, angle):
    """Turn B's floor-plane path about its start by ``angle`` about the vertical (Y) axis.

    Both tracks are rekeyed on the union of their key times with their own values and
    derivatives (FREE), which keeps each curve exactly, then rotated together.
    """
    times = np.union1d(b[x].times, b[z].times)
    path = assemble(None, {x: b[x], z: b[z]})
    (px, pz), (vx, vz) = path.sample(times, [x, z]).T, path.sample(times, [x, z], derivative=True).T
    cos, sin = np.cos(angle), np.sin(angle)
    dx, dz = px - px[0], pz - pz[0]
    free = np.full(times.size, SlopeMode.FREE, np.int8)
    b[x] = Keys(times, px[0] + cos * dx + sin * dz, cos * vx + sin * vz, free, b[x].tension)
    b[z] = Keys(times.copy(), pz[0] - sin * dx + cos * dz, -sin * vx + cos * vz, free.copy(), b[z].tension)


def repeat(sequence, times, **options):
    """``sequence`` concatenated with itself ``times`` times over: 2**times copies."""
    out = sequence
    for _ in range(int(times)):
        out = concat(out, out, **options)
    return out


# -- blending ------------------------------------------------------------------------------------

def blend_weight(u):
    """The normalized cubic step 3u^2 - 2u^3 (0 before the zone, 1 after) and its derivative in u."""
    u = np.clip(np.asarray(u, dtype=float), 0.0, 1.0)
    return u * u * (3.0 - 2.0 * u), 6.0 * u * (1.0 - u)


def blend(first, second, start, end, rotational=(), rate=None, tolerance=1e-4, mode="absolute", tracks=None,
          heading=None):
    """A new Sequence going from ``first`` to ``second`` over [start, end].

    ``second`` is moved to begin at ``start``; in ``relative`` mode its ``tracks`` are
    also offset to start from A's values at ``start`` (``heading`` as in :func:`concat`). Tracks named in ``rotational`` take the
    shorter arc (the part of B after the zone then differs from B by whole turns).
    The zone is sampled at ``rate`` (default: the sequences' rate, else 100 Hz) and
    compressed back to keys within ``tolerance`` (track units).
    """
    start, end = float(start), float(end)
    if not start < end:
        raise EditError(f"the blend zone {start:g}:{end:g} is empty")
    if start < first.start - TIME_TOLERANCE or end > first.end + TIME_TOLERANCE:
        raise EditError(f"the blend zone {start:g}:{end:g} s must lie within the first sequence "
                        f"({first.start:g}..{first.end:g} s)")
    if end - start > second.duration + TIME_TOLERANCE:
        raise EditError(f"the blend zone lasts {end - start:g} s, longer than the second sequence "
                        f"({second.duration:g} s)")
    if mode not in MODES:
        raise ParameterError(f"unknown blend mode {mode!r} (one of {', '.join(MODES)})")
    offset = start - second.start
    a, b = all_keys(first), _shifted(second, offset)
    if mode == "relative":
        names = [] if tracks is None else list(tracks)
        _continue({n: float(first.track(n)(start)) for n in names if n in first.channels}, b, names, heading)
    moved = assemble(second, b) if b else second
    rate = rate or first.rate or second.rate or 100.0
    zone_times = np.linspace(start, end, max(int(np.ceil((end - start) * rate)) + 1, 3))
    shared = [n for n in first.channels if n in second.channels]
    zone, turns = _blend_zone(first, moved, shared, zone_times, set(rotational))
    keyed = compress(zone, tolerance, method="refit", metric="max", pin_ends=True) if shared else zone
    out = {}
    for name in first.channels:
        out[name] = a[name] if name not in b else _splice(a[name], keys_of(keyed, name), b[name],
                                                          start, end, turns[name])
    for name in second.channels:
        if name not in out:
            out[name] = b[name]
    return assemble(first, out)


def _blend_zone(first, moved, names, times, rotational):
    """Values and slopes of the blend at ``times``, as a Sequence keyed at every instant."""
    u = (times - times[0]) / (times[-1] - times[0])
    weight, rate = blend_weight(u)
    rate = rate / (times[-1] - times[0])
    a, da = first.sample(times, names), first.sample(times, names, derivative=True)
    b, db = moved.sample(times, names), moved.sample(times, names, derivative=True)
    turns = {}
    for j, name in enumerate(names):
        whole = 0.0
        if name in rotational:
            middle = b[len(times) // 2, j] - a[len(times) // 2, j]
            whole = 2.0 * np.pi * np.round(middle / (2.0 * np.pi))
        turns[name] = whole
        b[:, j] -= whole
    values = (1.0 - weight)[:, None] * a + weight[:, None] * b
    slopes = (1.0 - weight)[:, None] * da + weight[:, None] * db + rate[:, None] * (b - a)
    values[0], slopes[0], values[-1], slopes[-1] = a[0], da[0], b[-1], db[-1]
    return Sequence.from_frames(times, names, values, slopes), turns


def _splice(a, zone, b, start, end, whole):
    """A's keys before the zone, the zone's keys, B's keys after it (less ``whole`` turns)."""
    before = a.times < start - TIME_TOLERANCE
    after = b.times > end + TIME_TOLERANCE
    head = _freeze(Keys(a.times[before], a.values[before], a.slopes[before], a.modes[before], a.tension), -1)
    tail = _freeze(Keys(b.times[after], b.values[after] - whole, b.slopes[after], b.modes[after], b.tension), 0)
    return Keys(np.concatenate([head.times, zone.times, tail.times]),
                np.concatenate([head.values, zone.values, tail.values]),
                np.concatenate([head.slopes, zone.slopes, tail.slopes]),
                np.concatenate([head.modes, zone.modes, tail.modes]).astype(np.int8), a.tension)


def _freeze(keys, k):
    """Key ``k`` keeps its present slope whatever its new neighbour (CARDINAL/CLAMPED become FREE)."""
    if keys.times.size and keys.modes[k] in (SlopeMode.CARDINAL, SlopeMode.CLAMPED):
        keys.modes = keys.modes.copy()
        keys.modes[k] = SlopeMode.FREE
    return keys
