"""Sequences: tracks on one common time base, bound to the DOFs of a hierarchy.

Each track's keys point to instants of the sequence's time base (``index`` into
``times``), so moving an instant moves it in every track that keys it. Names that are
not DOFs of the hierarchy are scalar tracks (a walking velocity, a blend weight).
"""

from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field, replace
from types import MappingProxyType
from typing import Protocol

import numpy as np
from numpy.typing import ArrayLike

from trackcore.errors import EditError, ParameterError
from trackcore.hierarchy import Hierarchy
from trackcore.metadata import FrozenDict, frozen_map
from trackcore.track import (SlopeMode, Track, check_mode_codes, check_tension, evaluate_table, is_number,
                             key_numbers, query_times, resolve_slopes, segment_table)


def read_only(array, dtype, what):
    """``array`` as a flat read-only array of ``dtype``: itself when it is read-only all the way down to
    the memory it owns (the model's own arrays and a reader's rows: numpy lets only that memory's owner
    make it writable again), else a read-only copy owning its memory; an EditError when it is not numbers."""
    if isinstance(array, np.ndarray) and array.dtype == dtype and array.ndim == 1 and _unchangeable(array):
        return array
    out = key_numbers(array, what, dtype)
    out.flags.writeable = False
    return out


def _unchangeable(array):
    while isinstance(array, np.ndarray):
        if array.flags.writeable:
            return False
        array = array.base
    return array is None


def _frozen_rows(columns, dtype):
    """The columns of a (F, D) array as read-only rows (D, F): the array's own rows when they already are
    rows no one can change (a reader's frame array), else one private copy."""
    if columns.dtype == dtype and columns.T.flags.c_contiguous and _unchangeable(columns):
        return columns.T
    rows = np.array(columns.T, dtype=dtype, order="C")
    rows.flags.writeable = False
    return rows


class _CardinalSlopes:
    """The cardinal slopes of frame rows (D, F) on their time base, resolved for every row at once when
    first asked for: a motion read only to be sampled at its frames never pays for them."""

    def __init__(self, times, rows):
        self.times, self.rows, self._slopes = times, rows, None

    def row(self, j):
        if self._slopes is None:
            self._slopes = cardinal_rows(self.times, self.rows)
        return self._slopes[j]


def cardinal_rows(times, rows):
    """The cardinal slopes (tension 0, as :func:`~trackcore.track.resolve_slopes` makes them) of rows
    (D, F) of values on ``times``, read-only rows (D, F) themselves: one array, no temporary of its size."""
    out = np.empty(rows.shape)
    if times.size > 1:
        out[:, 0] = (rows[:, 1] - rows[:, 0]) / (times[1] - times[0])
        out[:, -1] = (rows[:, -1] - rows[:, -2]) / (times[-1] - times[-2])
        np.subtract(rows[:, 2:], rows[:, :-2], out=out[:, 1:-1])
        out[:, 1:-1] /= times[2:] - times[:-2]
    else:
        out[:] = 0.0
    out.flags.writeable = False
    return out


class _Deferred:
    """Row ``j`` of a :class:`_CardinalSlopes`, as a Channel holds it until its slopes are asked for."""

    def __init__(self, table, j):
        self.table, self.j = table, j
        self.size = table.rows.shape[1]


@dataclass(frozen=True, eq=False)
class Channel:
    """The keys of one track, as indices into the sequence's time base; read-only copies of what it is given.

    Built as ``Channel(index, values, slopes, modes, tension)``.
    """

    index: np.ndarray
    values: np.ndarray
    _slopes: np.ndarray
    modes: np.ndarray
    tension: float = 0.0

    def __post_init__(self):
        for name, dtype in (("index", np.int64), ("values", float), ("modes", np.int8)):
            object.__setattr__(self, name, read_only(getattr(self, name), dtype, f"a channel's {name}"))
        if not isinstance(self._slopes, _Deferred):
            object.__setattr__(self, "_slopes", read_only(self._slopes, float, "a channel's slopes"))
        object.__setattr__(self, "tension", check_tension(self.tension))
        if not self.index.size == self.values.size == self._slopes.size == self.modes.size:
            raise EditError(f"a channel's key arrays differ in length ({self.index.size} indices, "
                            f"{self.values.size} values, {self._slopes.size} slopes, {self.modes.size} modes)")

    @classmethod
    def _made(cls, index, values, slopes, modes):
        """A Channel of arrays its maker made read-only, of the right types and sizes (no checks: a
        sequence of frames builds one per track from rows of one array it checked)."""
        channel = object.__new__(cls)
        for name, value in (("index", index), ("values", values), ("_slopes", slopes), ("modes", modes),
                            ("tension", 0.0)):
            object.__setattr__(channel, name, value)
        return channel

    @property
    def slopes(self):
        """The slope of every key (resolved from the frames on first use for a sequence made of frames)."""
        if isinstance(self._slopes, _Deferred):
            object.__setattr__(self, "_slopes", self._slopes.table.row(self._slopes.j))
        return self._slopes


@dataclass(frozen=True, eq=False)
class Motion:
    """What a file holds: a hierarchy, its sequence and any further sequences (other takes), and metadata."""

    hierarchy: Hierarchy
    sequence: "Sequence"
    source: str | None = None
    meta: dict = field(default_factory=FrozenDict)
    extra_sequences: tuple = ()

    def __post_init__(self):
        object.__setattr__(self, "meta", frozen_map(self.meta, "motion meta"))
        object.__setattr__(self, "extra_sequences", tuple(self.extra_sequences))

    def replace(self, **changes) -> "Motion":
        """A new Motion with some fields replaced (``sequence=...``, ``meta=...``)."""
        return replace(self, **changes)


def _frame_array(values, count, names, what):
    """Frame ``values`` as a float (F, D) array for ``count`` instants and D ``names``, or an EditError."""
    try:
        array = np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        raise EditError(f"frame {what} must be numbers") from None
    if array.size != count * len(names):
        raise EditError(f"{count} instants of {len(names)} tracks need {count} x {len(names)} {what}, "
                        f"not an array of shape {array.shape}")
    return array.reshape(count, len(names))


class Sequence:
    """Tracks by name on the common time base ``times``; ``rate`` is the nominal rate (Hz).

    A Sequence never changes: its arrays are read-only, its ``channels`` and ``meta`` are
    read-only mappings, and every edit returns a new Sequence (see :meth:`replace`).
    """

    def __init__(self, times: ArrayLike, channels: Mapping[str, Channel], rate: float | None = None,
                 meta: Mapping | None = None):
        times = read_only(times, float, "the time base")
        if times.size and np.any(np.diff(times) <= 0):
            raise EditError("the time base must increase strictly")
        channels = dict(channels)
        checked = set()  # Channels often share one index and one modes array: each is checked once
        for name, ch in channels.items():
            if not isinstance(ch, Channel):
                raise EditError(f"track {name!r}: a {type(ch).__name__} is not a Channel")
            if id(ch.index) not in checked:
                if ch.index.size and (ch.index.min() < 0 or ch.index.max() >= times.size
                                      or np.any(np.diff(ch.index) <= 0)):
                    raise EditError(f"track {name!r}: key indices must increase inside the time base")
                checked.add(id(ch.index))
            if id(ch.modes) not in checked:
                check_mode_codes(ch.modes, f"track {name!r}: slope mode codes")
                checked.add(id(ch.modes))
        state = {"times": times, "_channels": channels, "rate": None if rate is None else check_rate(rate),
                 "meta": frozen_map(meta, "sequence meta"), "_tracks": {}, "_tables": {}, "_resolved": {},
                 "_smooth": {}}
        self.__dict__.update(state)

    def __setattr__(self, name, value):
        raise AttributeError(f"a Sequence is read-only (cannot set {name!r}): edits return a new one")

    def __delattr__(self, name):
        raise AttributeError(f"a Sequence is read-only (cannot delete {name!r}): edits return a new one")

    # -- construction ---------------------------------------------------------------
    @classmethod
    def from_frames(cls, times: ArrayLike, names: Iterable[str], values: ArrayLike,
                    velocities: ArrayLike | None = None, rate: float | None = None,
                    meta: Mapping | None = None) -> "Sequence":
        """Every track keyed at every instant: values (F, D); velocities become FREE slopes.

        Without velocities the keys are CARDINAL, their slopes resolved only when asked for.
        The Channels are rows of one read-only copy of ``values`` (of ``values`` itself when
        it is the transposed view of rows no one can change).
        """
        times = read_only(times, float, "the time base")
        names = list(names)
        if len(set(names)) < len(names):
            twice = next(name for name in names if names.count(name) > 1)
            raise EditError(f"track {twice!r} is named twice")
        values = _frame_array(values, times.size, names, "values")
        rows = _frozen_rows(values, float)
        if velocities is None:
            mode = SlopeMode.CARDINAL
            table = _CardinalSlopes(times, rows)
            slopes = [_Deferred(table, j) for j in range(len(names))]
        else:
            mode = SlopeMode.FREE
            slopes = _frozen_rows(_frame_array(velocities, times.size, names, "velocities"), float)
        modes = np.full(times.size, mode, np.int8)
        index = np.arange(times.size)
        index.flags.writeable = modes.flags.writeable = False
        channels = {name: Channel._made(index, rows[j], slopes[j], modes) for j, name in enumerate(names)}
        return cls(times, channels, rate=rate, meta=meta)

    @classmethod
    def from_tracks(cls, tracks: Mapping[str, Track], rate: float | None = None,
                    meta: Mapping | None = None) -> "Sequence":
        """Merge standalone Tracks (name -> Track) onto the union of their key times."""
        times = np.unique(np.concatenate([t.times for t in tracks.values()])) if tracks else np.zeros(0)
        channels = {name: Channel(np.searchsorted(times, track.times), track.values, track.slopes, track.modes,
                                  track.tension) for name, track in tracks.items()}
        return cls(times, channels, rate=rate, meta=meta)

    def replace(self, times: ArrayLike | None = None, channels: Mapping[str, Channel] | None = None,
                rate: float | None = None, meta: Mapping | None = None) -> "Sequence":
        """A new Sequence with some parts replaced (unchanged Channels are shared: they never change)."""
        return Sequence(self.times if times is None else times, self._channels if channels is None else channels,
                        self.rate if rate is None else rate, self.meta if meta is None else meta)

    # -- access ---------------------------------------------------------------------
    @property
    def channels(self) -> Mapping[str, Channel]:
        """The channels by name (a read-only mapping)."""
        return MappingProxyType(self._channels)

    @property
    def names(self) -> list[str]:
        return list(self._channels)

    @property
    def start(self) -> float:
        return float(self.times[0]) if self.times.size else 0.0

    @property
    def end(self) -> float:
        return float(self.times[-1]) if self.times.size else 0.0

    @property
    def duration(self) -> float:
        return self.end - self.start

    def key_count(self) -> int:
        return sum(c.index.size for c in self._channels.values())

    def channel(self, name: str) -> Channel:
        """The Channel of a name, or an EditError saying there is none."""
        try:
            return self._channels[name]
        except KeyError:
            raise EditError(f"no track named {name!r}") from None

    def track(self, name: str) -> Track:
        """The Track of a name (built once: the sequence never changes)."""
        if name not in self._tracks:
            ch = self.channel(name)
            self._tracks[name] = Track(self.times[ch.index], ch.values, ch.slopes, ch.modes, ch.tension)
        return self._tracks[name]

    def sample(self, times: ArrayLike, names: Iterable[str] | None = None, derivative: bool = False) -> np.ndarray:
        """Values (or derivatives) of tracks at ``times``: (len(times), len(names)).

        Tracks keyed at the same instants are evaluated together, from segment tables built
        once per group of tracks.
        """
        names = self.names if names is None else list(names)
        times = query_times(times).reshape(-1)
        if self._keyed_everywhere(names) and (not derivative or self._slopes_at_keys(names)):
            at = self._key_instants(times)
            if at is not None:  # every time is a key's: its values (or slopes), no curve needed
                pick = self._slopes if derivative else (lambda channel: channel.values)
                return _side_by_side([pick(self._channels[n])[at] for n in names], times.size)
        by_index, keys = {}, {}  # tracks keyed at the same instants, found once per distinct index array
        for j, name in enumerate(names):
            ch = self.channel(name)
            if id(ch.index) not in keys:
                keys[id(ch.index)] = (ch.index.size, ch.index.tobytes())
            by_index.setdefault(keys[id(ch.index)], []).append(j)
        out = np.empty((times.size, len(names)))
        for columns in by_index.values():
            key_times, table, last = self._table(tuple(names[j] for j in columns))
            if key_times.size == 1:
                out[:, columns] = 0.0 if derivative else last
                continue
            evaluated = evaluate_table(key_times, table, last, times, derivative)
            if len(columns) == len(names):
                return evaluated
            out[:, columns] = evaluated
        return out

    def _table(self, group):
        """Key times, segment table and last values of tracks keyed at the same instants."""
        if group not in self._tables:
            chans = [self._channels[n] for n in group]
            key_times = self.times[chans[0].index]
            values = np.column_stack([c.values for c in chans])
            table = None
            if key_times.size > 1:
                slopes = np.column_stack([self._slopes(c) for c in chans])
                table = segment_table(key_times, values, slopes, np.column_stack([c.modes for c in chans]))
            self._tables[group] = (key_times, table, values[-1])
        return self._tables[group]

    def _slopes(self, channel):
        """The channel's slopes as its modes make them (as a Track resolves them): stored ones if all FREE,
        the frames' cardinal slopes (resolved for every track at once) for a sequence made of frames."""
        key = id(channel)  # remembered per channel the sequence holds: a player asks once per chunk of a take
        if key not in self._resolved:
            if isinstance(channel._slopes, _Deferred) or np.all(channel.modes == SlopeMode.FREE):
                self._resolved[key] = channel.slopes
            else:
                self._resolved[key] = resolve_slopes(self.times[channel.index], channel.values, channel.modes,
                                                     channel.slopes, channel.tension)
        return self._resolved[key]

    def _slopes_at_keys(self, names):
        """Whether the curves' derivative at each key of these tracks is the key's slope (no LINEAR or
        STEPPED key, which bend a segment's ends); each distinct modes array is looked at once."""
        modes = {id(self._channels[n].modes): self._channels[n].modes for n in names}
        for key, m in modes.items():  # remembered, as the slopes are
            if key not in self._smooth:
                self._smooth[key] = not np.isin(m, (SlopeMode.LINEAR, SlopeMode.STEPPED)).any()
        return all(self._smooth[key] for key in modes)

    def _key_instants(self, times):
        """The indices of ``times`` in the time base when each is exactly one of its instants, else None."""
        if times.size == self.times.size and np.array_equal(times, self.times):
            return slice(None)
        at = np.searchsorted(self.times, times)
        if np.any(at >= self.times.size):
            return None
        return at if np.array_equal(self.times[at], times) else None

    def _keyed_everywhere(self, names):
        channels, count = self._channels, self.times.size
        return all(n in channels and channels[n].index.size == count for n in names)

    def frame_times(self, rate: float | None = None) -> np.ndarray:
        """Instants from the first to the last at ``rate`` (default: the nominal rate; without one, the time base)."""
        rate = self.rate if rate is None else rate
        if not self.times.size:
            return np.zeros(0)
        if rate is None:
            return self.times.copy()
        return frame_times(self.start, self.duration, rate)

    def frames(self, names: Iterable[str] | None = None, rate: float | None = None) -> tuple[np.ndarray, np.ndarray]:
        """(times, values) sampled at the nominal rate, as a BVH file holds them."""
        times = self.frame_times(rate)
        return times, self.sample(times, names)


FRAME_SLACK = 1e-6  # of a frame: a duration this close below a whole number of frames counts as whole


def check_rate(rate: float, what: str = "rate") -> float:
    """``rate`` as a float, or a ParameterError: a rate is a positive finite number of Hz."""
    if not is_number(rate) or not 0 < rate < np.inf:
        raise ParameterError(f"{what} {rate}: must be a positive finite number of Hz")
    return float(rate)


def frame_count(duration: float, rate: float, what: str = "rate") -> int:
    """How many frames at ``rate`` fit from 0 to ``duration`` seconds, both ends included."""
    rate = check_rate(rate, what)
    if not is_number(duration) or not duration >= 0:
        raise ParameterError(f"duration {duration}: must be a number of seconds, not negative")
    count = np.floor(duration * rate + FRAME_SLACK) + 1
    if not np.isfinite(count):
        raise ParameterError(f"{what} {rate:g}: {duration:g} s at {rate:g} Hz is too many frames to count")
    return int(count)


def frame_times(start: float, duration: float, rate: float, what: str = "rate") -> np.ndarray:
    """The frame instants from ``start`` over ``duration`` seconds at ``rate``: start + n / rate."""
    return start + np.arange(frame_count(duration, rate, what)) / float(rate)


def dof_values(hierarchy: Hierarchy, sequence: Sequence, times: ArrayLike, derivative: bool = False) -> np.ndarray:
    """Values (or velocities) (F, D) of every DOF of ``hierarchy`` at ``times``, in its DOF order.

    The one way to sample a pose: a DOF without a track in ``sequence`` holds its value
    in the hierarchy's rest pose (0; velocity 0).
    """
    times = query_times(times).reshape(-1)
    rest = np.zeros(len(hierarchy.dofs)) if derivative else hierarchy.rest_pose
    out = np.tile(rest, (times.size, 1))
    channels = sequence.channels
    columns = [j for j, name in enumerate(hierarchy.dofs) if name in channels]
    if columns and times.size:
        out[:, columns] = sequence.sample(times, [hierarchy.dofs[j] for j in columns], derivative)
    return out


def _side_by_side(columns, count):
    """Arrays of ``count`` values as the columns of one (count, len(columns)) array, each column's values
    next to each other in memory (the layout of the rows they are copied from: a copy as fast as memcpy,
    and each DOF's values a contiguous row for forward kinematics)."""
    out = np.empty((len(columns), count))
    for j, column in enumerate(columns):
        out[j] = column
    return out.T


class Source(Protocol):
    """What :func:`record` samples: a generator's ``dofs`` and its ``step``."""

    dofs: Iterable[str]

    def step(self, t: float, dt: float, inputs: Mapping) -> np.ndarray | tuple[np.ndarray, np.ndarray]:
        """Values (D,), or values and velocities, at time ``t``, ``dt`` after the previous step."""


def record(source: Source, duration: float, rate: float = 100.0, inputs: Mapping | None = None,
           start: float = 0.0) -> Sequence:
    """Sample ``source`` (``dofs``, ``step(t, dt, inputs)``) into a Sequence of value + velocity keys.

    ``step`` returns values, or (values, velocities); without velocities they are taken
    from the samples by central differences. The first step gets dt = 0.
    """
    times = frame_times(start, duration, rate)
    count = times.size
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
