"""Tracks of keys (time, value, slope) interpolated by cubic Hermite segments.

Slope modes, per key:
- CARDINAL (default): (1 - tension) times the chord from the previous to the next key,
  (v[i+1] - v[i-1]) / (t[i+1] - t[i-1]); end keys use the one-sided chord.
- CLAMPED: the cardinal slope, zero at a local extremum and limited to three times the
  smaller neighbouring chord, so the curve never overshoots its keys (Fritsch-Carlson).
- FLAT: zero slope.
- LINEAR: the segment after the key is a straight line (the key's slope is its chord).
- FREE: the slope stored with the key (set by a user, or a recorded velocity).
- STEPPED: the value holds until the next key.

Evaluation is vectorized over any array of times, exact at key times, and constant
outside the keyed range (derivative zero there).
"""

from enum import IntEnum

import numpy as np
from numpy.typing import ArrayLike

from trackcore.errors import EditError, ParameterError


class SlopeMode(IntEnum):
    CARDINAL = 0
    CLAMPED = 1
    FLAT = 2
    LINEAR = 3
    FREE = 4
    STEPPED = 5


def parse_mode(mode):
    """A SlopeMode from a SlopeMode, an int or a name (case-insensitive)."""
    if isinstance(mode, SlopeMode):
        return mode
    if isinstance(mode, str):
        try:
            return SlopeMode[mode.upper()]
        except KeyError:
            names = ", ".join(m.name.lower() for m in SlopeMode)
            raise ParameterError(f"unknown slope mode {str(mode)!r} (one of {names})") from None
    try:
        return SlopeMode(int(mode))
    except (TypeError, ValueError):
        raise ParameterError(f"slope mode {mode!r}: a name or a code from 0 to {len(SlopeMode) - 1}") from None


def is_number(value):
    """Whether ``value`` is one real number (a Python or numpy int or float, not a bool)."""
    return isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool)


def check_mode_codes(codes, what="slope mode codes"):
    """A ParameterError unless every code in the array ``codes`` is a SlopeMode's."""
    if codes.size and (codes.min() < 0 or codes.max() >= len(SlopeMode)):
        raise ParameterError(f"{what} run from 0 to {len(SlopeMode) - 1}")


def _mode_array(modes):
    """An int8 array of slope modes from codes (checked at once) or names, or a ParameterError."""
    array = np.asarray(modes).reshape(-1)
    if array.dtype.kind in "iu":
        check_mode_codes(array)
        return array.astype(np.int8)
    return np.array([parse_mode(m) for m in array], dtype=np.int8)


def chords(times, values):
    """Chord slopes of consecutive keys: (n - 1,) or (n - 1, k) for column values."""
    dt = np.diff(times)
    return np.diff(values, axis=0) / (dt if values.ndim == 1 else dt[:, None])


def resolve_slopes(times, values, modes, slopes=None, tension=0.0):
    """The slope of every key from its mode; ``values`` may hold columns (n, k)."""
    times = np.asarray(times, dtype=float)
    values = np.asarray(values, dtype=float)
    modes = np.broadcast_to(np.asarray(modes, dtype=np.int8), values.shape)
    present = np.bincount(modes.reshape(-1), minlength=len(SlopeMode)) > 0
    out = np.zeros(values.shape)
    if present[SlopeMode.FREE]:
        if slopes is None:
            raise EditError("a FREE key needs a slope")
        slopes = np.broadcast_to(np.asarray(slopes, dtype=float), values.shape)
        free = modes == SlopeMode.FREE
        if not np.all(np.isfinite(slopes[free])):
            raise EditError("a FREE key's slope must be a finite number")
        out = np.where(free, slopes, out)
    if times.size < 2 or not (present[SlopeMode.CARDINAL] or present[SlopeMode.CLAMPED]
                              or present[SlopeMode.LINEAR]):
        return out
    d = chords(times, values)
    if present[SlopeMode.LINEAR]:
        outgoing = np.concatenate([d, d[-1:]], axis=0)
        out = np.where(modes == SlopeMode.LINEAR, outgoing, out)
    if not (present[SlopeMode.CARDINAL] or present[SlopeMode.CLAMPED]):
        return out
    cardinal = np.empty(values.shape)
    cardinal[0], cardinal[-1] = d[0], d[-1]
    if times.size > 2:
        span = times[2:] - times[:-2]
        cardinal[1:-1] = (values[2:] - values[:-2]) / (span if values.ndim == 1 else span[:, None])
    cardinal *= 1.0 - tension
    out = np.where(modes == SlopeMode.CARDINAL, cardinal, out)
    if present[SlopeMode.CLAMPED]:
        clamped = cardinal.copy()
        left, right = d[:-1], d[1:]
        limit = 3.0 * np.minimum(np.abs(left), np.abs(right))
        inner = cardinal[1:-1]
        clamped[1:-1] = np.where(left * right <= 0, 0.0, np.sign(inner) * np.minimum(np.abs(inner), limit))
        clamped[0], clamped[-1] = d[0], d[-1]
        out = np.where(modes == SlopeMode.CLAMPED, clamped, out)
    return out


def segment_table(times, values, slopes, modes):
    """Per-segment cubic coefficients in the time since the segment's start, d = t - t0.

    Returns (S, 5) for one track or (S, 5, k) for k columns: t0 and c0..c3 with
    value = c0 + d (c1 + d (c2 + d c3)), so c0 is the key value exactly.
    A LINEAR key makes its outgoing segment a line, a STEPPED key a constant.
    """
    width = np.diff(times)
    w = width if values.ndim == 1 else width[:, None]
    p0, p1 = values[:-1], values[1:]
    m0, m1 = slopes[:-1], slopes[1:]
    lead = np.broadcast_to(np.asarray(modes, dtype=np.int8), values.shape)[:-1]
    linear = lead == SlopeMode.LINEAR
    if linear.any():
        chord = (p1 - p0) / w
        m0, m1 = np.where(linear, chord, m0), np.where(linear, chord, m1)
    stepped = lead == SlopeMode.STEPPED
    if stepped.any():
        p1 = np.where(stepped, p0, p1)
        m0, m1 = np.where(stepped, 0.0, m0), np.where(stepped, 0.0, m1)
    chord = (p1 - p0) / w
    start = np.broadcast_to(times[:-1] if values.ndim == 1 else times[:-1, None], p0.shape)
    columns = [start, p0, m0, (3.0 * chord - 2.0 * m0 - m1) / w, (m0 + m1 - 2.0 * chord) / (w * w)]
    return np.stack(columns, axis=1)


def _segments_of_sorted(times, query):
    """Segment counts for increasing ``query`` times: how many fall in each segment."""
    inner = np.searchsorted(query, times[1:-1], side="left")
    return np.diff(inner, prepend=0, append=query.size)


BLOCK = 8192  # increasing query times evaluated per block: its coefficients and temporaries stay in the CPU cache


def _evaluate_sorted(times, table, query, derivative):
    """Values (or derivatives) of one track's segments at increasing ``query`` times, block by block: each
    block repeats the coefficients of the segments it spans, one per time, and runs Horner's scheme on them."""
    counts = _segments_of_sorted(times, query)
    ends = np.cumsum(counts)
    starts = ends - counts
    coefficients = table.T
    out = np.empty(query.size)
    for a in range(0, query.size, BLOCK):
        b = min(a + BLOCK, query.size)
        first, last = np.searchsorted(ends, (a, b - 1), side="right")
        spans = np.minimum(ends[first:last + 1], b) - np.maximum(starts[first:last + 1], a)
        _horner(*np.repeat(coefficients[:, first:last + 1], spans, axis=1), query[a:b], derivative, out[a:b])
    return out


def _horner(t0, c0, c1, c2, c3, query, derivative, out):
    """c0 + d (c1 + d (c2 + d c3)) (or its derivative) at d = query - t0 into ``out``; works in the
    coefficient arrays it is given (fresh ones, never a table's)."""
    d = np.subtract(query, t0, out=t0)
    if derivative:
        c3 *= 3.0
        c3 *= d
        c2 *= 2.0
        c3 += c2
        c3 *= d
        np.add(c3, c1, out=out)
        return out
    c3 *= d
    c3 += c2
    c3 *= d
    c3 += c1
    c3 *= d
    np.add(c3, c0, out=out)
    return out


def evaluate_table(times, table, last_values, query, derivative=False):
    """Evaluate a :func:`segment_table` at ``query`` times (any shape); constant outside the keys.

    Increasing query times (the usual sampling) are assigned to segments by counting,
    others by binary search.
    """
    query = query_times(query)
    flat = query.reshape(-1)
    if table.ndim == 2 and flat.size > 1 and np.all(flat[1:] >= flat[:-1]):
        out = _evaluate_sorted(times, table, flat, derivative)
        first, last = np.searchsorted(flat, (times[0], times[-1]), side="left")
        if derivative:
            out[:first] = 0.0
            out[np.searchsorted(flat, times[-1], side="right"):] = 0.0
        else:
            out[:first] = table[0, 1]
            out[last:] = last_values
        return out.reshape(query.shape)
    if table.ndim == 3:  # many columns on one time base: scipy's compiled piecewise polynomial
        from scipy.interpolate import PPoly  # imported here: reading or listing a file never needs scipy

        spline = PPoly(table[:, :0:-1].transpose(1, 0, 2), times, extrapolate=True)
        out = spline(flat, nu=1 if derivative else 0)
    else:
        seg = np.searchsorted(times, flat, side="right") - 1
        np.clip(seg, 0, table.shape[0] - 1, out=seg)
        rows = table[seg].T
        out = _horner(*rows, flat, derivative, np.empty(flat.size))
    if derivative:
        out[(flat < times[0]) | (flat > times[-1])] = 0.0
    else:
        out[flat < times[0]] = table[0, 1]
        out[flat >= times[-1]] = last_values
    return out.reshape(query.shape + table.shape[2:])


def key_numbers(values, what, dtype=float):
    """``values`` as a flat copy of ``dtype`` that owns its memory (not a view of a writable copy, which
    no flag could make unchangeable), or an EditError saying what is not numbers."""
    try:
        out = np.array(values, dtype=dtype)
    except (TypeError, ValueError, OverflowError):
        raise EditError(f"{what} must be numbers") from None
    return out if out.ndim == 1 else out.flatten()


def query_times(times):
    """The times to evaluate at as a float array, or a ParameterError when they are not numbers."""
    try:
        return np.asarray(times, dtype=float)
    except (TypeError, ValueError):
        raise ParameterError("the times to evaluate at must be numbers") from None


def check_tension(tension):
    """``tension`` as a float, or a ParameterError: a tension is a number in [-1, 1]."""
    if not is_number(tension) or not -1.0 <= tension <= 1.0:
        raise ParameterError(f"tension {tension!r}: must be a number in [-1, 1]")
    return float(tension)


def _validated_times(times):
    times = key_numbers(times, "key times")
    if times.size == 0:
        raise EditError("a track needs at least one key")
    if not np.all(np.isfinite(times)):
        raise EditError("key times must be finite")
    if np.any(np.diff(times) <= 0):
        bad = int(np.nonzero(np.diff(times) <= 0)[0][0])
        raise EditError(f"key times must increase strictly (key {bad + 1} at {times[bad + 1]!r} "
                        f"follows {times[bad]!r})")
    return times


class Track:
    """A Hermite track; build with ``Track(times, values, slopes=None, modes=None, tension=0)``.

    Without ``modes``, a key with a given slope is FREE and one without is CARDINAL.
    The Track keeps read-only copies of the arrays it is given (as scipy's
    CubicHermiteSpline does), so a caller's later change to them changes nothing; edits
    make a new Track.
    """

    def __init__(self, times: ArrayLike, values: ArrayLike, slopes: ArrayLike | None = None,
                 modes: ArrayLike | str | SlopeMode | None = None, tension: float = 0.0):
        times = _validated_times(times)
        values = key_numbers(values, "key values")
        if values.shape != times.shape:
            raise EditError(f"{times.size} key times but {values.size} values")
        if not np.all(np.isfinite(values)):
            raise EditError("key values must be finite")
        if slopes is not None:
            slopes = key_numbers(slopes, "key slopes")
            if slopes.size not in (1, times.size):
                raise EditError(f"{times.size} key times but {slopes.size} slopes")
            slopes = np.broadcast_to(slopes, times.shape)
        if modes is None:
            modes = np.full(times.size, SlopeMode.CARDINAL if slopes is None else SlopeMode.FREE, np.int8)
            if slopes is not None:
                modes[np.isnan(slopes)] = SlopeMode.CARDINAL
        elif isinstance(modes, (str, SlopeMode, int)):
            modes = np.full(times.size, parse_mode(modes), np.int8)
        else:
            modes = _mode_array(modes)
            if modes.shape != times.shape:
                raise EditError(f"{times.size} keys but {modes.size} slope modes")
        tension = check_tension(tension)
        resolved = resolve_slopes(times, values, modes, slopes, tension)
        for array in (times, values, resolved, modes):
            array.flags.writeable = False
        self.times, self.values, self.slopes, self.modes, self.tension = times, values, resolved, modes, tension
        self._table = None

    def __len__(self) -> int:
        return self.times.size

    def __repr__(self):
        return f"Track({self.times.size} keys, {self.times[0]:g}..{self.times[-1]:g} s)"

    @property
    def start(self) -> float:
        return float(self.times[0])

    @property
    def end(self) -> float:
        return float(self.times[-1])

    def _segments(self):
        if self._table is None:
            self._table = segment_table(self.times, self.values, self.slopes, self.modes)
        return self._table

    def __call__(self, t: ArrayLike) -> np.ndarray:
        """Values at times ``t`` (any shape)."""
        if self.times.size == 1:
            return np.full(query_times(t).shape, self.values[0])
        return evaluate_table(self.times, self._segments(), self.values[-1], t)

    def derivative(self, t: ArrayLike) -> np.ndarray:
        """Derivatives (units per second) at times ``t``."""
        if self.times.size == 1:
            return np.zeros(query_times(t).shape)
        return evaluate_table(self.times, self._segments(), self.values[-1], t, derivative=True)

    def replace(self, times: ArrayLike | None = None, values: ArrayLike | None = None,
                slopes: ArrayLike | None = None, modes: ArrayLike | None = None,
                tension: float | None = None) -> "Track":
        """A new Track with some key arrays replaced; FREE slopes are kept unless given."""
        free = self.slopes if slopes is None else slopes
        return Track(self.times if times is None else times,
                     self.values if values is None else values,
                     free,
                     self.modes if modes is None else modes,
                     self.tension if tension is None else tension)
