"""Key value and key time editing of a Sequence.

Every edit returns a new Sequence and never changes the one it was given; an edit that
would break an invariant (times out of order, a key outside its neighbours, a track
left without keys) raises EditError. Instants are matched within ``TIME_TOLERANCE``
seconds. After an edit the time base is the union of the tracks' key instants.

Time edits act on the sequence's time base (every track keying the instant) or on the
chosen tracks only (``dofs``):

- single: one key time moves, strictly between the previous and next key of its track;
- shift: the key and every key before it (or after it) move by the same delta;
- squeeze and stretch: with TL < T < TR, moving T to T' maps [TL, T] linearly onto
  [TL, T'] and [T, TR] onto [T', TR]; values at keys stay, slopes of moved keys are
  scaled by the inverse of the local time scale, so the motion is faster when squeezed.
"""

from dataclasses import dataclass

import numpy as np

from trackcore.errors import EditError, ParameterError
from trackcore.sequence import Channel, Sequence
from trackcore.track import SlopeMode, parse_mode, resolve_slopes

TIME_TOLERANCE = 5e-4  # seconds: well under a frame at any capture rate up to 1 kHz
_ROUNDING = 1e-12


@dataclass
class Keys:
    """One track's keys as plain arrays (times in seconds), free to edit."""

    times: np.ndarray
    values: np.ndarray
    slopes: np.ndarray
    modes: np.ndarray
    tension: float

    def find(self, at):
        """Index of the key at ``at`` (within the tolerance), or None."""
        return _key_at(self.times, at)


def _key_at(times, at):
    if not times.size:
        return None
    k = int(np.argmin(np.abs(times - at)))
    return k if abs(times[k] - at) <= TIME_TOLERANCE else None


def _keyed(sequence, name, at):
    """Whether track ``name`` of ``sequence`` has a key at ``at``, its keys not copied."""
    return _key_at(sequence.times[sequence.channels[name].index], at) is not None


def keys_of(sequence, name):
    """A copy of one track's keys, times in seconds."""
    ch = sequence.channels[name]
    return Keys(sequence.times[ch.index].copy(), ch.values.copy(), ch.slopes.copy(), ch.modes.copy(), ch.tension)


class Edited(dict):
    """The tracks an edit changes, name -> Keys, copied from ``sequence`` on first access; the others stay
    the sequence's own Channels, which :func:`assemble` shares instead of rebuilding (the model is
    immutable), so an edit costs what it changes, not the whole figure."""

    def __init__(self, sequence):
        super().__init__()
        self.sequence = sequence

    def __missing__(self, name):
        self[name] = keys = keys_of(self.sequence, name)
        return keys


def _check(name, keys):
    """Validate one track's keys (raises EditError naming it) and resolve its slopes."""
    if keys.times.size == 0:
        raise EditError(f"track {name!r} would be left without keys")
    if not np.all(np.isfinite(keys.times)) or not np.all(np.isfinite(keys.values)):
        raise EditError(f"track {name!r}: key times and values must be finite numbers")
    steps = np.diff(keys.times)
    if np.any(steps <= 0):
        k = int(np.flatnonzero(steps <= 0)[0])
        raise EditError(f"track {name!r}: key times must increase strictly (a key at "
                        f"{keys.times[k + 1]:g} s would follow one at {keys.times[k]:g} s)")
    try:
        keys.slopes = resolve_slopes(keys.times, keys.values, keys.modes, keys.slopes, keys.tension)
    except EditError as error:
        raise EditError(f"track {name!r}: {error}") from None


def assemble(sequence, tracks):
    """A new Sequence (rate and meta of ``sequence``, if given) from tracks name -> Keys.

    Validates every track given (raises EditError naming it) and resolves its slopes. ``tracks`` an
    :class:`Edited` of ``sequence``: the tracks it holds replace theirs, the others are shared.
    """
    for name, keys in tracks.items():
        _check(name, keys)
    kept = {} if not isinstance(tracks, Edited) else \
        {name: ch for name, ch in sequence.channels.items() if name not in tracks}
    kept_indices = {id(ch.index): ch.index for ch in kept.values()}
    instants = [k.times for k in tracks.values()] + [sequence.times[i] for i in kept_indices.values()]
    base = np.unique(np.concatenate(instants)) if instants else np.zeros(0)
    new = {name: Channel(np.searchsorted(base, k.times), k.values, k.slopes, k.modes.astype(np.int8), k.tension)
           for name, k in tracks.items()}
    if kept and not np.array_equal(base, sequence.times):
        moved = {key: np.searchsorted(base, sequence.times[index]) for key, index in kept_indices.items()}
        kept = {name: Channel(moved[id(ch.index)], ch.values, ch.slopes, ch.modes, ch.tension)
                for name, ch in kept.items()}
    order = sequence.channels if isinstance(tracks, Edited) else tracks
    channels = {name: new[name] if name in new else kept[name] for name in order}
    if sequence is None:
        return Sequence(base, channels)
    return Sequence(base, channels, sequence.rate, dict(sequence.meta))


def all_keys(sequence):
    """Copies of every track's keys, by name."""
    return {name: keys_of(sequence, name) for name in sequence.channels}


def _chosen(sequence, dofs):
    """The tracks named by ``dofs`` (all when None), each once however often it is named."""
    names = sequence.names if dofs is None else [dofs] if isinstance(dofs, str) else list(dict.fromkeys(dofs))
    unknown = [n for n in names if n not in sequence.channels]
    if unknown:
        raise EditError(f"no track named {', '.join(map(repr, unknown))}")
    return names


def _keyed_at(sequence, names, at, dofs):
    """The chosen tracks keyed at ``at``: all of them when named, at least one otherwise."""
    keyed = [n for n in names if _keyed(sequence, n, at)]
    if dofs is not None and len(keyed) < len(names):
        missing = [n for n in names if n not in keyed]
        raise EditError(f"no key at {at:g} s in track {', '.join(map(repr, missing))}")
    if not keyed:
        raise EditError(f"no key at {at:g} s")
    return keyed


def _per_track(value, names, what):
    if isinstance(value, dict):
        missing = [n for n in names if n not in value]
        if missing:
            raise EditError(f"no {what} given for track {', '.join(map(repr, missing))}")
        return {n: float(value[n]) for n in names}
    return {n: float(value) for n in names}


# -- key values --------------------------------------------------------------------------------

def insert_key(sequence, at, dofs=None, value=None, slope=None, mode=None):
    """Insert a key at ``at`` in the chosen tracks (default: every track).

    Without ``value`` the key takes the curve's value; without ``mode`` it is FREE with
    the curve's slope (unless ``slope`` is given), so the curve keeps its shape where
    its neighbours' slopes are stored.
    """
    at = float(at)
    names = _chosen(sequence, dofs)
    tracks = Edited(sequence)
    taken = [n for n in names if _keyed(sequence, n, at)]
    if taken:
        raise EditError(f"track {', '.join(map(repr, taken))} already has a key at {at:g} s")
    values = None if value is None else _per_track(value, names, "value")
    slopes = None if slope is None else _per_track(slope, names, "slope")
    chosen_mode = SlopeMode.FREE if mode is None else parse_mode(mode)
    curve = sequence.sample([at], names)[0]
    rate = sequence.sample([at], names, derivative=True)[0]
    for j, name in enumerate(names):
        keys = tracks[name]
        k = int(np.searchsorted(keys.times, at))
        keys.times = np.insert(keys.times, k, at)
        keys.values = np.insert(keys.values, k, curve[j] if values is None else values[name])
        keys.slopes = np.insert(keys.slopes, k, rate[j] if slopes is None else slopes[name])
        keys.modes = np.insert(keys.modes, k, SlopeMode.FREE if slope is not None else chosen_mode)
    return assemble(sequence, tracks)


def remove_key(sequence, at, dofs=None):
    """Remove the key at ``at`` from the chosen tracks (default: every track keyed there)."""
    at = float(at)
    tracks = Edited(sequence)
    for name in _keyed_at(sequence, _chosen(sequence, dofs), at, dofs):
        keys = tracks[name]
        if keys.times.size == 1:
            raise EditError(f"track {name!r}: cannot remove its only key")
        k = keys.find(at)
        keys.times, keys.values = np.delete(keys.times, k), np.delete(keys.values, k)
        keys.slopes, keys.modes = np.delete(keys.slopes, k), np.delete(keys.modes, k)
    return assemble(sequence, tracks)


def set_value(sequence, at, value, dofs=None):
    """Set the value of the key at ``at`` (a number, or a mapping track name -> number)."""
    return _set(sequence, at, dofs, value, "value")


def set_slope(sequence, at, slope, dofs=None):
    """Set the slope (units per second) of the key at ``at``; the key becomes FREE."""
    return _set(sequence, at, dofs, slope, "slope")


def set_mode(sequence, at, mode, dofs=None):
    """Set the slope mode of the key at ``at``; FREE keeps the slope the key has now."""
    return _set(sequence, at, dofs, parse_mode(mode), "mode")


def _set(sequence, at, dofs, what, field):
    at = float(at)
    tracks = Edited(sequence)
    names = _keyed_at(sequence, _chosen(sequence, dofs), at, dofs)
    given = what if field == "mode" else _per_track(what, names, field)
    for name in names:
        keys = tracks[name]
        k = keys.find(at)
        if field == "value":
            keys.values[k] = given[name]
        elif field == "slope":
            keys.slopes[k], keys.modes[k] = given[name], SlopeMode.FREE
        else:
            keys.modes[k] = given
    return assemble(sequence, tracks)


# -- key times ----------------------------------------------------------------------------------

def move_key(sequence, at, to, dofs=None):
    """Single: move the key at ``at`` to ``to``, strictly between its track's neighbours."""
    at, to = float(at), float(to)
    tracks = Edited(sequence)
    for name in _keyed_at(sequence, _chosen(sequence, dofs), at, dofs):
        keys = tracks[name]
        k = keys.find(at)
        low = keys.times[k - 1] if k > 0 else -np.inf
        high = keys.times[k + 1] if k + 1 < keys.times.size else np.inf
        if not low < to < high:
            raise EditError(f"track {name!r}: the key at {at:g} s must stay strictly between "
                            f"{low:g} s and {high:g} s, not go to {to:g} s")
        keys.times[k] = to
    return assemble(sequence, _snap(sequence, tracks))


def shift_keys(sequence, at, to, side="before", dofs=None):
    """Shift: move the key at ``at`` to ``to`` with every key before (or after) it."""
    if side not in ("before", "after"):
        raise ParameterError(f"side must be 'before' or 'after', not {side!r}")
    at, to = float(at), float(to)
    delta = to - at
    tracks = Edited(sequence)
    names = _chosen(sequence, dofs)
    _keyed_at(sequence, names, at, None)
    for name in names:
        keys = tracks[name]
        moving = keys.times <= at + TIME_TOLERANCE if side == "before" else keys.times >= at - TIME_TOLERANCE
        staying = keys.times[~moving]
        moved = keys.times[moving] + delta
        if staying.size and moved.size:
            limit = staying[0] if side == "before" else staying[-1]
            edge = moved[-1] if side == "before" else moved[0]
            if (side == "before" and not edge < limit) or (side == "after" and not edge > limit):
                raise EditError(f"track {name!r}: shifting by {delta:g} s would move the key at {at:g} s "
                                f"past its key at {limit:g} s")
        keys.times = keys.times.copy()
        keys.times[moving] = moved
    return assemble(sequence, _snap(sequence, tracks))


def time_map(at, to, left, right):
    """The squeeze-and-stretch map of times: [left, at] -> [left, to], [at, right] -> [to, right]."""
    at, to, left, right = float(at), float(to), float(left), float(right)
    if not left < at < right:
        raise EditError(f"the instant {at:g} s must lie strictly between the limits {left:g} s and {right:g} s")
    if not left < to < right:
        raise EditError(f"the new instant {to:g} s must lie strictly between the limits {left:g} s "
                        f"and {right:g} s")

    def apply(t):
        t = np.asarray(t, dtype=float)
        out = t.copy()
        before = (t > left) & (t < at)
        after = (t > at) & (t < right)
        exact = t == at
        out[before] = left + (t[before] - left) * ((to - left) / (at - left))
        out[after] = right - (right - t[after]) * ((right - to) / (right - at))
        out[exact] = to
        return out

    return apply


def squeeze_stretch(sequence, at, to, left=None, right=None, dofs=None):
    """Squeeze and stretch: remap [left, at] onto [left, to] and [at, right] onto [to, right].

    ``left``/``right`` default to the sequence's start and end. A key inside [left, at]
    has its slope scaled by (at - left) / (to - left), one inside [at, right] by
    (right - at) / (right - to), a key at ``at`` by the geometric mean of the two (so
    moving it back restores it); values stay.
    """
    left = sequence.start if left is None else float(left)
    right = sequence.end if right is None else float(right)
    at, to = _instant(sequence, float(at)), float(to)
    remap = time_map(at, to, left, right)
    before, after = (at - left) / (to - left), (right - at) / (right - to)
    tracks = Edited(sequence)
    for name in _chosen(sequence, dofs):
        times = sequence.times[sequence.channels[name].index]
        inside = (times > left) & (times < right)
        if not inside.any():  # nothing moves: the track stays the sequence's own
            continue
        keys = tracks[name]
        ratio = np.where(times < at, before, after)
        ratio[times == at] = np.sqrt(before * after)
        keys.slopes = np.where(inside, keys.slopes * ratio, keys.slopes)
        keys.times = np.where(inside, remap(times), times)
    return assemble(sequence, _snap(sequence, tracks))


def _instant(sequence, at):
    """The instant of the time base within the tolerance of ``at`` (the nearest), else ``at``."""
    if sequence.times.size:
        k = int(np.argmin(np.abs(sequence.times - at)))
        if abs(sequence.times[k] - at) <= TIME_TOLERANCE:
            return float(sequence.times[k])
    return at


def _snap(sequence, tracks):
    """Moved key times a rounding error away from an instant of the old time base land on it."""
    base = sequence.times
    if not base.size:
        return tracks
    for keys in tracks.values():
        nearest = np.clip(np.searchsorted(base, keys.times), 1, base.size - 1) if base.size > 1 else \
            np.zeros(keys.times.size, dtype=np.int64)
        for candidate in (nearest - 1, nearest):
            candidate = np.clip(candidate, 0, base.size - 1)
            close = np.abs(base[candidate] - keys.times) <= _ROUNDING * np.maximum(1.0, np.abs(keys.times))
            keys.times = np.where(close, base[candidate], keys.times)
    return tracks
