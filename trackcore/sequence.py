"""Sequences: tracks on one common time base, bound to the DOFs of a hierarchy.

Each track's keys point to instants of the sequence's time base (``index`` into
``times``), so moving an instant moves it in every track that keys it. Names that are
not DOFs of the hierarchy are scalar tracks (a walking velocity, a blend weight).
"""

from dataclasses import dataclass, field

import numpy as np

from trackcore.errors import EditError
from trackcore.track import SlopeMode, Track, evaluate_table, resolve_slopes, segment_table


@dataclass
class Channel:
    """The keys of one track, as indices into the sequence's time base."""

    index: np.ndarray
    values: np.ndarray
    slopes: np.ndarray
    modes: np.ndarray
    tension: float = 0.0


@dataclass
class Motion:
    """What a file holds: a hierarchy and its sequence."""

    hierarchy: object
    sequence: "Sequence"
    source: str | None = None
    meta: dict = field(default_factory=dict)


class Sequence:
    """Tracks by name on the common time base ``times``; ``rate`` is the nominal rate (Hz)."""

    def __init__(self, times, channels, rate=None, meta=None):
        times = np.asarray(times, dtype=float).reshape(-1)
        if times.size and np.any(np.diff(times) <= 0):
            raise EditError("the time base must increase strictly")
        self.times = times
        self.channels = dict(channels)
        for name, ch in self.channels.items():
            if ch.index.size and (ch.index.min() < 0 or ch.index.max() >= times.size
                                  or np.any(np.diff(ch.index) <= 0)):
                raise EditError(f"track {name!r}: key indices must increase inside the time base")
        self.rate = None if rate is None else float(rate)
        self.meta = dict(meta or {})
        self._tracks = {}

    # -- construction ---------------------------------------------------------------
    @classmethod
    def from_frames(cls, times, names, values, velocities=None, rate=None, meta=None):
        """Every track keyed at every instant: values (F, D); velocities become FREE slopes."""
        times = np.asarray(times, dtype=float).reshape(-1)
        values = np.asarray(values, dtype=float).reshape(times.size, len(names))
        if velocities is None:
            modes = np.full(values.shape, SlopeMode.CARDINAL, np.int8)
            slopes = resolve_slopes(times, values, modes) if times.size else values.copy()
        else:
            slopes = np.asarray(velocities, dtype=float).reshape(values.shape)
            modes = np.full(values.shape, SlopeMode.FREE, np.int8)
        index = np.arange(times.size)
        channels = {name: Channel(index, values[:, j].copy(), slopes[:, j].copy(), modes[:, j].copy())
                    for j, name in enumerate(names)}
        return cls(times, channels, rate=rate, meta=meta)

    @classmethod
    def from_tracks(cls, tracks, rate=None, meta=None):
        """Merge standalone Tracks (name -> Track) onto the union of their key times."""
        times = np.unique(np.concatenate([t.times for t in tracks.values()])) if tracks else np.zeros(0)
        channels = {}
        for name, track in tracks.items():
            index = np.searchsorted(times, track.times)
            channels[name] = Channel(index, np.array(track.values), np.array(track.slopes),
                                     np.array(track.modes), track.tension)
        return cls(times, channels, rate=rate, meta=meta)

    def copy(self):
        channels = {n: Channel(c.index.copy(), c.values.copy(), c.slopes.copy(), c.modes.copy(), c.tension)
                    for n, c in self.channels.items()}
        return Sequence(self.times.copy(), channels, self.rate, dict(self.meta))

    # -- access ---------------------------------------------------------------------
    @property
    def names(self):
        return list(self.channels)

    @property
    def start(self):
        return float(self.times[0]) if self.times.size else 0.0

    @property
    def end(self):
        return float(self.times[-1]) if self.times.size else 0.0

    @property
    def duration(self):
        return self.end - self.start

    def key_count(self):
        return sum(c.index.size for c in self.channels.values())

    def track(self, name):
        """The Track of a name (cached until the sequence changes)."""
        if name not in self._tracks:
            try:
                ch = self.channels[name]
            except KeyError:
                raise EditError(f"no track named {name!r}") from None
            self._tracks[name] = Track(self.times[ch.index], ch.values, ch.slopes, ch.modes, ch.tension)
        return self._tracks[name]

    def changed(self):
        """Forget cached Tracks after the channels were edited in place."""
        self._tracks.clear()

    def sample(self, times, names=None, derivative=False):
        """Values (or derivatives) of tracks at ``times``: (len(times), len(names)).

        Tracks keyed at the same instants are evaluated together.
        """
        names = self.names if names is None else list(names)
        times = np.asarray(times, dtype=float).reshape(-1)
        if not derivative and self._keyed_everywhere(names) and np.array_equal(times, self.times):
            return np.column_stack([self.channels[n].values for n in names]) if names \
                else np.empty((times.size, 0))
        by_index = {}
        for j, name in enumerate(names):
            if name not in self.channels:
                raise EditError(f"no track named {name!r}")
            ch = self.channels[name]
            by_index.setdefault((ch.index.size, ch.index.tobytes()), []).append(j)
        out = np.empty((times.size, len(names)))
        for columns in by_index.values():
            chans = [self.channels[names[j]] for j in columns]
            key_times = self.times[chans[0].index]
            if key_times.size == 1:
                out[:, columns] = 0.0 if derivative else [c.values[0] for c in chans]
                continue
            values = np.column_stack([c.values for c in chans])
            modes = np.column_stack([c.modes for c in chans])
            slopes = np.column_stack([self._slopes(c) for c in chans])
            table = segment_table(key_times, values, slopes, modes)
            evaluated = evaluate_table(key_times, table, values[-1], times, derivative)
            if len(columns) == len(names):
                return evaluated
            out[:, columns] = evaluated
        return out

    def _slopes(self, channel):
        """The channel's slopes, recomputed from its modes unless every key is FREE (edits may
        have changed the values in place)."""
        if np.all(channel.modes == SlopeMode.FREE):
            return channel.slopes
        return resolve_slopes(self.times[channel.index], channel.values, channel.modes, channel.slopes,
                              channel.tension)

    def _keyed_everywhere(self, names):
        return all(n in self.channels and self.channels[n].index.size == self.times.size for n in names)

    def frame_times(self, rate=None):
        """Instants from the first to the last at ``rate`` (default: the nominal rate)."""
        rate = rate or self.rate
        if not self.times.size:
            return np.zeros(0)
        if not rate:
            return self.times.copy()
        count = int(np.floor(self.duration * rate + 1e-6)) + 1
        return self.start + np.arange(count) / rate

    def frames(self, names=None, rate=None):
        """(times, values) sampled at the nominal rate, as a BVH file holds them."""
        times = self.frame_times(rate)
        return times, self.sample(times, names)


def dof_values(hierarchy, sequence, times, derivative=False):
    """Values (or velocities) (F, D) of every DOF of ``hierarchy`` at ``times``, in its DOF order.

    A DOF without a track in ``sequence`` holds the hierarchy's pose (velocity zero).
    """
    times = np.asarray(times, dtype=float).reshape(-1)
    rest = np.zeros(len(hierarchy.dofs)) if derivative else np.asarray(hierarchy.pose, dtype=float)
    out = np.tile(rest, (times.size, 1))
    columns = [j for j, name in enumerate(hierarchy.dofs) if name in sequence.channels]
    if columns and times.size:
        out[:, columns] = sequence.sample(times, [hierarchy.dofs[j] for j in columns], derivative)
    return out


def record(source, duration, rate=100.0, inputs=None, start=0.0):
    """Sample ``source`` (``dofs``, ``step(t, dt, inputs)``) into a Sequence of value + velocity keys.

    ``step`` returns values, or (values, velocities); without velocities they are taken
    from the samples by central differences. The first step gets dt = 0.
    """
    if rate <= 0 or not np.isfinite(rate):
        raise EditError(f"rate must be a positive number of Hz, not {rate}")
    if duration < 0:
        raise EditError(f"duration must not be negative, not {duration}")
    count = int(np.floor(duration * rate + 1e-9)) + 1
    times = start + np.arange(count) / rate
    names = list(source.dofs)
    values = np.empty((count, len(names)))
    velocities = np.empty((count, len(names)))
    known = True
    for i, t in enumerate(times):
        out = source.step(float(t), 0.0 if i == 0 else 1.0 / rate, inputs if inputs is not None else {})
        if isinstance(out, tuple):
            values[i], velocities[i] = out
        else:
            values[i] = out
            known = False
    if not known:
        if count > 2:
            velocities = np.gradient(values, times, axis=0, edge_order=2)
        else:
            velocities = np.gradient(values, times, axis=0) if count == 2 else np.zeros_like(values)
    return Sequence.from_frames(times, names, values, velocities, rate=rate)
