"""Trimming a sequence to a span of its time base, the kept curves unchanged.

A cut within ``edit.TIME_TOLERANCE`` of a key of the common time base moves onto that key,
so every track is cut at the same two instants. Every track keeps its keys inside the span
and gets a key at each cut that falls inside its keyed range (unless it has one there)
holding the curve's value and slope; a track constant on the span (keyed only outside it) gets two
flat keys at the cuts, so the time base always runs from cut to cut. A key
whose slope was computed from a neighbour that the cut removes (cardinal, clamped) keeps
the slope it had, as a FREE key, so the trimmed curve equals the original on the span.
A key inserted inside a linear or stepped segment takes that segment's mode, which
reproduces it exactly too.
"""

import numpy as np

from trackcore.edit import TIME_TOLERANCE, Keys, assemble
from trackcore.errors import EditError
from trackcore.sequence import Sequence
from trackcore.track import SlopeMode, resolve_slopes

SAME_INSTANT = 1e-9  # seconds: a track's key this near a cut (already on the time base) is the cut's key


def trim(sequence: Sequence, start: float, end: float, rebase: bool = False) -> Sequence:
    """A new Sequence holding ``sequence`` from ``start`` to ``end`` seconds (``rebase``: from 0 s)."""
    start, end = float(start), float(end)
    if not np.isfinite(start) or not np.isfinite(end) or not start < end:
        raise EditError(f"trim: the span must run forward, not from {start:g} s to {end:g} s")
    if not sequence.times.size:
        raise EditError("trim: the sequence has no keys")
    if end < sequence.start - TIME_TOLERANCE or start > sequence.end + TIME_TOLERANCE:
        raise EditError(f"trim: {start:g}..{end:g} s lies outside the sequence "
                        f"({sequence.start:g}..{sequence.end:g} s)")
    start, end = _on_time_base(sequence.times, max(start, sequence.start)), \
        _on_time_base(sequence.times, min(end, sequence.end))
    if not end - start > TIME_TOLERANCE:
        raise EditError(f"trim: {start:g}..{end:g} s is shorter than {TIME_TOLERANCE:g} s inside the sequence")
    tracks = {name: _trim_track(sequence, name, start, end) for name in sequence.channels}
    if rebase:
        for keys in tracks.values():
            keys.times = keys.times - start
    return assemble(sequence, tracks)


def _on_time_base(times, at):
    """``at``, or the key time of the time base within the tolerance of it."""
    k = _key_near(times, at, TIME_TOLERANCE)
    return at if k is None else float(times[k])


def _trim_track(sequence, name, start, end):
    track = sequence.track(name)
    if track.end <= start + SAME_INSTANT or track.start >= end - SAME_INSTANT:
        return Keys(np.array([start, end]), np.full(2, float(track(start))), np.zeros(2),  # constant there
                    np.full(2, SlopeMode.FREE, np.int8), track.tension)
    inside = (track.times > start + SAME_INSTANT) & (track.times < end - SAME_INSTANT)
    at_start = _key_near(track.times, start, SAME_INSTANT)
    at_end = _key_near(track.times, end, SAME_INSTANT)
    kept = np.flatnonzero(inside | _mask(track.times.size, at_start) | _mask(track.times.size, at_end))
    times, values = track.times[kept], track.values[kept]
    slopes, modes = track.slopes[kept], track.modes[kept].copy()
    if at_start is None and track.start < start < track.end:
        times, values, slopes, modes = _with_key(track, start, times, values, slopes, modes, first=True)
    if at_end is None and track.start < end < track.end:
        times, values, slopes, modes = _with_key(track, end, times, values, slopes, modes, first=False)
    recomputed = resolve_slopes(times, values, modes, slopes, track.tension)
    changed = ~np.isclose(recomputed, slopes, rtol=1e-12, atol=1e-12)
    modes[changed] = SlopeMode.FREE
    return Keys(times, values, slopes, modes, track.tension)


def _key_near(times, at, tolerance):
    k = int(np.argmin(np.abs(times - at)))
    return k if abs(times[k] - at) <= tolerance else None


def _mask(size, k):
    mask = np.zeros(size, dtype=bool)
    if k is not None:
        mask[k] = True
    return mask


def _with_key(track, at, times, values, slopes, modes, first):
    """The keys with one more at ``at``: the curve's value and slope, the mode of its segment."""
    lead = np.searchsorted(track.times, at, side="right") - 1
    lead_mode = track.modes[lead] if 0 <= lead < track.times.size - 1 else SlopeMode.FREE
    mode = lead_mode if lead_mode in (SlopeMode.LINEAR, SlopeMode.STEPPED) else SlopeMode.FREE
    value, slope = float(track(at)), float(track.derivative(at))
    if first:
        return (np.r_[at, times], np.r_[value, values], np.r_[slope, slopes],
                np.r_[np.int8(mode), modes].astype(np.int8))
    return (np.r_[times, at], np.r_[values, value], np.r_[slopes, slope],
            np.r_[modes, np.int8(mode)].astype(np.int8))

