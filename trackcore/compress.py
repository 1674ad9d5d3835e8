"""The compression filter: keep few keys of a densely sampled sequence, within a bound.

Two methods share one engine, which refines every track (or every joint) at once, a
pass at a time, until each segment between kept keys meets the criterion:

- ``track1994`` (Boulic et al. 1994): a segment whose samples lie within the tolerance
  of its chord is linear (its first key gets the LINEAR mode); any other segment is the
  Hermite cubic between its end keys with the sampled values and slopes, accepted when
  the area between it and the samples (Simpson), divided by its duration, is below the
  tolerance; a rejected segment is split in the middle.
- ``refit`` (the default): a rejected segment is split at its worst sample, and the
  slopes of the kept keys are refitted by least squares at every pass; the result
  always meets the **max-abs** bound it was given.

Metrics: ``max`` (largest value error of each track), ``area`` (mean error, the paper's
criterion) and ``position``: one bound, in file units, on the world position error of
every joint and bone tip of the figure, with the DOFs of a joint keyed at the same
instants. Value tolerances are in each track's own units (radians for angles).
"""

import weakref
from dataclasses import dataclass, field, replace

import numpy as np
from scipy.integrate import simpson
from scipy.linalg import solveh_banded

from trackcore.errors import ParameterError
from trackcore.kinematics import positions
from trackcore.sequence import Channel, Sequence, dof_values
from trackcore.track import SlopeMode

METHODS = ("refit", "track1994")
METRICS = ("max", "area", "position")
_CUT_POWER = 0.25  # a cubic's error falls as the fourth power of its length
_LEVER_STRIDE = 4  # frames apart at which lever arms are measured
_ROUNDS = 8  # rounds of tightening of the position metric before the last resort
_REGULARIZATION = 1e-3  # pull of the sampled slope in the refit, relative to one frame interval squared
SPAN = 768  # samples compressed at a time: a long take needs the working memory of several hundred frames
MEASURE_SPAN = 16384  # samples measured at a time: each Sequence.sample call groups a compressed take's
# tracks by their key indices (bytes as long as the take's keys), so few calls, of a bounded size


# -- the engine ------------------------------------------------------------------------------

@dataclass
class _Problem:
    """Samples of D tracks on N instants, in G groups that share key instants.

    ``member`` (D,) is each track's group, ``weight`` (D,) the factor turning its value
    error into the group's error, ``tolerance`` (G,) each group's bound; ``spacing`` is
    the instants' typical interval (their median, found when not given).
    """

    times: np.ndarray
    values: np.ndarray  # (D, N)
    slopes: np.ndarray  # (D, N) sampled derivatives
    member: np.ndarray
    weight: np.ndarray
    tolerance: np.ndarray
    spacing: float | None = None

    def __post_init__(self):
        step = np.diff(self.member, prepend=-1)
        if np.any(step < 0):
            raise ValueError("tracks of a group must be contiguous")
        self.first = np.flatnonzero(step)
        if self.spacing is None:
            self.spacing = float(np.median(np.diff(self.times)))

    @property
    def groups(self):
        return self.tolerance.size

    def subset(self, groups):
        """The problem restricted to the groups flagged in ``groups`` (G,) bool."""
        if groups.all():
            return self
        rows = groups[self.member]
        renumber = np.cumsum(groups) - 1
        return _Problem(self.times, self.values[rows], self.slopes[rows], renumber[self.member[rows]],
                        self.weight[rows], self.tolerance[groups], self.spacing)


class _Layout:
    """Where every sample lies between its group's keys: the keys (G, N) and the tracks' (D, N) segments,
    and the Hermite basis at every sample (D, N).

    Segment j of a row runs from its key j to the sample before key j + 1 (a row's last key is a segment
    of one sample); the tracks of a group share its keys, so the basis is computed per group.
    """

    def __init__(self, problem, mask, group_keys, group_next):
        """``group_keys``, ``group_next``: the flat positions of the keys of ``mask`` and of the key after
        each (:func:`_segments`)."""
        times, n = problem.times, mask.shape[1]
        rows = problem.member
        self.group_keys = group_keys
        group_lengths = np.diff(group_keys, append=mask.size)
        start = times[group_keys % n]
        width = np.repeat(times[group_next % n] - start, group_lengths).reshape(mask.shape)
        start = np.repeat(start, group_lengths).reshape(mask.shape)
        safe = np.where(width > 0, width, 1.0)
        u = np.where(width > 0, (times - start) / safe, 0.0)
        u2 = u * u
        self.g10 = u * safe - 2.0 * u2 * safe + u2 * u * safe
        self.g11 = (u2 * u - u2) * safe
        counts = np.count_nonzero(mask, axis=1)
        per_row = counts[rows]
        row_first = np.cumsum(per_row) - per_row
        self.of_group = np.arange(per_row.sum()) + np.repeat((np.cumsum(counts) - counts)[rows] - row_first, per_row)
        row_of_key = np.repeat(np.arange(rows.size) * n, per_row)
        self.keys = row_of_key + group_keys[self.of_group] % n  # flat (D, N) position of every track key
        self.next = row_of_key + group_next[self.of_group] % n
        self.lengths = group_lengths[self.of_group]
        self.h10, self.h11 = self.g10[rows], self.g11[rows]
        self._u, self._rows = u, rows
        self.p0, self.p1 = self.ends(problem.values)
        self.through = self.p0 + (self.p1 - self.p0) * (3.0 * u2 - 2.0 * u2 * u)[rows]  # the value part

    @property
    def u(self):
        return self._u[self._rows]

    def at_keys(self, array):
        """``array`` (D, N) at every track key."""
        return array.ravel()[self.keys]

    def spread(self, per_key):
        """A value per track key (or per its next key) given to every sample of its segment: (D, N)."""
        return np.repeat(per_key, self.lengths).reshape(self.h10.shape)

    def ends(self, array):
        """``array`` (D, N) at every sample's left and right key."""
        flat = array.ravel()
        return self.spread(flat[self.keys]), self.spread(flat[self.next])

    def evaluate(self, slopes, linear):
        """The keyed curves at every sample: Hermite segments, or lines after LINEAR keys."""
        s0, s1 = self.ends(slopes)
        curve = self.through + s0 * self.h10 + s1 * self.h11
        if not linear.any():
            return curve
        return np.where(self.spread(self.at_keys(linear)), self.p0 + (self.p1 - self.p0) * self.u, curve)


def _group_error(problem, deviation):
    """(G, N) group errors: the largest weighted absolute deviation among the group's tracks."""
    return np.maximum.reduceat(np.abs(deviation) * problem.weight[:, None], problem.first, axis=0)


def _segments(mask):
    """Flat positions of every key of the (G, N) mask, and of the key after it (same row)."""
    flat = np.flatnonzero(mask.ravel())
    following = np.append(flat[1:], flat[-1])
    last = (flat % mask.shape[1]) == mask.shape[1] - 1
    following[last] = flat[last]
    return flat, following


def _segment_max(error, starts):
    return np.maximum.reduceat(error.ravel(), starts)


def _segment_area(error, times, starts, ends):
    """Simpson integral of the error over each segment, divided by its duration."""
    flat = error.ravel()
    n = error.shape[1]
    out = np.zeros(starts.size)
    lengths = ends - starts + 1
    for length in np.unique(lengths[lengths >= 3]):
        which = np.nonzero(lengths == length)[0]
        span = starts[which, None] + np.arange(length)
        x = times[span % n]
        out[which] = simpson(flat[span], x=x, axis=1) / (x[:, -1] - x[:, 0])
    return out


def _refit_slopes(problem, layout, pinned):
    """Least-squares slopes of every track's keys, pulled lightly towards the sampled ones.

    Each track's error is linear in its key slopes and each sample involves the two
    slopes of its segment, so the normal equations are tridiagonal (one banded solve).
    Their matrix depends on the keys only, so it is summed once per group.
    """
    group_keys, tracks = layout.group_keys, layout.of_group

    def per_group_segment(weights):
        return np.add.reduceat(weights.ravel(), group_keys)

    def per_segment(weights):
        return np.add.reduceat(weights.ravel(), layout.keys)

    diagonal = per_group_segment(layout.g10 * layout.g10)
    diagonal[1:] += per_group_segment(layout.g11 * layout.g11)[:-1]
    diagonal, upper = diagonal[tracks], per_group_segment(layout.g10 * layout.g11)[tracks]
    target = problem.values - layout.through
    rhs = per_segment(layout.h10 * target)
    rhs[1:] += per_segment(layout.h11 * target)[:-1]
    unknowns = rhs.size
    spacing = problem.spacing
    pull = np.full(unknowns, _REGULARIZATION * spacing ** 2)
    sampled = layout.at_keys(problem.slopes)
    if pinned is not None:
        pull[layout.at_keys(pinned)] = 1e8 * max(float(diagonal.max(initial=0.0)), spacing ** 2)
    diagonal += pull
    rhs += pull * sampled
    banded = np.zeros((2, unknowns))
    banded[0, 1:] = upper[:-1]
    banded[1] = diagonal
    out = problem.slopes.copy()
    out.ravel()[layout.keys] = solveh_banded(banded, rhs, check_finite=False)
    if pinned is not None:
        out[pinned] = problem.slopes[pinned]
    return out


def _refine(problem, method, criterion, pins=(False, False), mask=None, active=None, out=None):
    """Key masks (G, N), and slopes, LINEAR flags and the keyed curves at the samples (D, N).

    ``pins`` (first, last): whether the first and last keys keep their sampled slopes (and FREE mode).

    The refinement goes on from ``mask`` when given (keys are only ever added), for the
    ``active`` groups only (default: all), whose rows it writes in ``out`` (slopes, flags,
    curves) when given (the other rows are left as they are). Groups are independent, so
    a group that meets the criterion is set aside for good.
    """
    g, n = problem.groups, problem.times.size
    mask = np.zeros((g, n), dtype=bool) if mask is None else mask.copy()
    mask[:, [0, -1]] = True
    if out is None:
        out = (problem.slopes.copy(), np.zeros(problem.values.shape, dtype=bool), problem.values.copy())
    slopes, linear, approx = out
    active = np.ones(g, dtype=bool) if active is None else active.copy()
    while active.any():
        groups = np.flatnonzero(active)
        sub = problem.subset(active)
        sub_mask = mask[groups]
        fitted, lines, curve, split = _pass(sub, sub_mask, method, criterion, pins)
        sub_mask.ravel()[split] = True
        mask[groups] = sub_mask
        again = np.zeros(groups.size, dtype=bool)
        again[split // n] = True
        done = ~again[sub.member]  # the rows of the groups met: this pass's curves are theirs
        rows = np.flatnonzero(active[problem.member])[done]
        slopes[rows], linear[rows], approx[rows] = fitted[done], lines[done], curve[done]
        active[groups[~again]] = False
    return mask, slopes, linear, approx


def _pass(problem, mask, method, criterion, pins):
    """One refinement pass: slopes, LINEAR flags and curves for ``mask``, and where to split."""
    n = problem.times.size
    starts, ends = _segments(mask)
    layout = _Layout(problem, mask, starts, ends)
    linear = np.zeros(problem.values.shape, dtype=bool)
    if method == "refit":
        pinned = None
        if any(pins):
            pinned = np.zeros(problem.values.shape, dtype=bool)
            pinned[:, [end for end, pin in zip((0, -1), pins) if pin]] = True
        slopes = _refit_slopes(problem, layout, pinned)
    else:
        chord = layout.evaluate(problem.slopes, ~linear)
        straight = _segment_max(_group_error(problem, problem.values - chord), starts) \
            <= problem.tolerance[starts // n]
        if pins[0]:  # a LINEAR first key would take its chord's slope, not the sampled one
            straight[starts % n == 0] = False
        flags = np.zeros(mask.size, dtype=bool)
        flags[starts[straight & (ends > starts)]] = True
        linear = flags.reshape(mask.shape)[problem.member]
        slopes = np.where(linear, _chord_slopes(problem, layout), problem.slopes)
    approx = layout.evaluate(slopes, linear)
    error = _group_error(problem, problem.values - approx)
    if criterion == "area":
        score = _segment_area(error, problem.times, starts, ends)
    else:
        score = _segment_max(error, starts)
    bound = problem.tolerance[starts // n]
    failing = (score > bound) & (ends - starts >= 2)
    if not failing.any():
        split = np.zeros(0, dtype=np.int64)
    elif method == "refit":
        split = np.concatenate([_worst_samples(error, mask, problem.tolerance, failing),
                                _even_cuts(starts, ends, score / np.maximum(bound, 1e-300), failing)])
    else:
        split = (starts[failing] + ends[failing]) // 2
    return slopes, linear, approx, split


def _chord_slopes(problem, layout):
    """At every key, the slope of the chord to the track's next key."""
    y, t = problem.values, problem.times
    return (layout.p1 - y) / np.maximum(layout.spread(t[layout.next % t.size]) - t, 1e-300)


def _even_cuts(starts, ends, ratio, failing):
    """Extra cuts for segments far out of tolerance: about ratio^(1/4) even pieces.

    A cubic segment's error falls with the fourth power of its length, so a segment
    ``ratio`` times over its bound needs at least that many pieces; cutting them at once
    saves refinement passes.
    """
    pieces = np.floor(np.minimum(np.where(failing, ratio, 0.0) ** _CUT_POWER, ends - starts)).astype(np.int64)
    which = np.flatnonzero(pieces >= 2)
    if which.size == 0:
        return np.zeros(0, dtype=np.int64)
    count = pieces[which]
    segment = np.repeat(which, count - 1)
    step = np.arange(segment.size) - np.repeat(np.cumsum(count - 1) - (count - 1), count - 1) + 1
    cuts = starts[segment] + (ends[segment] - starts[segment]) * step // np.repeat(count, count - 1)
    return cuts[(cuts > starts[segment]) & (cuts < ends[segment])]


def _worst_samples(error, mask, tolerance, failing):
    """In every failing segment, the worst sample of each stretch that is out of tolerance."""
    segment = np.cumsum(mask.ravel()) - 1
    out = np.flatnonzero((error > tolerance[:, None]).ravel() & failing[segment])
    values = error.ravel()[out]
    run = np.cumsum(np.diff(out, prepend=-2) > 1) - 1
    starts = np.flatnonzero(np.diff(run, prepend=-1))
    peaks = np.maximum.reduceat(values, starts)
    hits = np.flatnonzero(values == peaks[run])
    return out[hits[np.unique(run[hits], return_index=True)[1]]]


# -- sequences in, sequences out -----------------------------------------------------------------

@dataclass
class Compression:
    """A compressed sequence and how it compares with its source."""

    sequence: Sequence
    keys_before: int
    keys_after: int
    max_value_error: dict = field(default_factory=dict)  # track name -> largest error at the samples
    mean_value_error: dict = field(default_factory=dict)
    max_position_error: float | None = None
    body_height: float | None = None

    @property
    def kept_ratio(self):
        return self.keys_after / self.keys_before if self.keys_before else 1.0

    def figures(self, hierarchy=None):
        """Plain figures: key counts, value errors over the rotational DOFs (radians) and over the other
        tracks (their units; None where there are none), and the position error (file units)."""
        angles = {n for n in self.max_value_error if hierarchy is not None and hierarchy.is_rotational(n)}
        others = [n for n in self.max_value_error if n not in angles]

        def worst(table, names, reduce):
            return float(reduce([table[n] for n in names])) if names else None

        return {"keys_before": self.keys_before, "keys_after": self.keys_after,
                "kept_ratio": round(self.kept_ratio, 6),
                "max_rotation_error_rad": worst(self.max_value_error, sorted(angles), max),
                "mean_rotation_error_rad": worst(self.mean_value_error, sorted(angles), np.mean),
                "max_value_error_units": worst(self.max_value_error, others, max),
                "mean_value_error_units": worst(self.mean_value_error, others, np.mean),
                "max_position_error": self.max_position_error,
                "body_height": self.body_height}


def sample_times(sequence):
    """The instants a compression is measured at: the time base and the nominal frames."""
    return np.union1d(sequence.times, sequence.frame_times())


def compress(sequence, tolerance, method="refit", metric="max", hierarchy=None, names=None,
             pin_ends=False, span=SPAN):
    """A new Sequence with few keys reproducing ``sequence`` within ``tolerance``.

    ``tolerance`` is a number or a mapping track name -> number for the value metrics,
    a length (file units) for ``metric="position"``, which needs ``hierarchy``. Tracks
    not in ``names`` (default: all) are kept as they are. ``pin_ends`` keeps the sampled
    slopes of the first and last keys (for splicing a compressed zone between others).

    A long sequence is compressed in spans of about ``span`` samples, one after the
    other, so its working memory is a span's. Consecutive spans share a sample, which is
    a key of every track with its sampled value and slope (pinned ends, as above): the
    curves stay C1 across spans, and each span meets the bound on its own.
    """
    if method not in METHODS:
        raise ParameterError(f"unknown compression method {method!r} (one of {', '.join(METHODS)})")
    if metric not in METRICS:
        raise ParameterError(f"unknown compression metric {metric!r} (one of {', '.join(METRICS)})")
    if int(span) < 4:
        raise ParameterError(f"a compression span of {span} samples is too short (at least 4)")
    names = sequence.names if names is None else list(names)
    times = sample_times(sequence)
    if times.size < 3 or not names:
        return sequence
    if metric == "position":
        if hierarchy is None:
            raise ParameterError("the position metric needs the figure's hierarchy")
        if not float(tolerance) > 0:
            raise ParameterError("a position tolerance must be a positive length")
        figure = _PositionFigure(hierarchy, names)
        names = figure.names

        def solve(instants, values, slopes, pins):
            return figure.compress(sequence, float(tolerance), method, instants, values, slopes, pins)
    else:
        bound = _value_bounds(names, tolerance)
        member = np.arange(len(names))

        def solve(instants, values, slopes, pins):
            problem = _Problem(instants, values, slopes, member, np.ones(member.size), bound)
            mask, fitted, linear, _ = _refine(problem, method, metric, pins)
            return member, mask, fitted, linear
    samples, keys = _Samples(sequence, names, times), _Keys()
    edges = _span_edges(times.size, int(span))
    for first, last in zip(edges[:-1], edges[1:]):
        values, slopes = samples.span(first, last + 1)
        pins = (pin_ends or first > 0, pin_ends or last < times.size - 1)
        member, mask, fitted, linear = solve(times[first:last + 1], values, slopes, pins)
        keys.add(first, member, mask, values, fitted, linear)
    return _no_worse(sequence, _build(sequence, times, dict(zip(names, keys.per_track(len(names))))))


def _span_edges(count, span):
    """First sample of every span of about ``span`` samples (from 0.75 to 1.5 times), and the last sample."""
    pieces = max(1, int(round((count - 1) / span)))
    return np.linspace(0, count - 1, pieces + 1).round().astype(np.int64)


class _Samples:
    """Values and derivatives (D, n) of tracks at runs of the instants ``times``: the keys' own values and
    slopes where every track is keyed at every instant (a take read from frames), else the curves'."""

    def __init__(self, sequence, names, times):
        self.sequence, self.names, self.times = sequence, names, times
        self.channels = [sequence.channels[n] for n in names]
        modes = {id(c.modes): c.modes for c in self.channels}.values()  # frames share one modes array
        self.keyed = (np.array_equal(times, sequence.times) and all(c.index.size == times.size for c in self.channels)
                      and not any(np.isin(m, (SlopeMode.LINEAR, SlopeMode.STEPPED)).any() for m in modes))

    def span(self, start, stop):
        """Samples ``start`` to ``stop`` (excluded)."""
        if self.keyed:
            return (np.stack([c.values[start:stop] for c in self.channels]),
                    np.stack([c.slopes[start:stop] for c in self.channels]))
        instants = self.times[start:stop]
        return (np.ascontiguousarray(self.sequence.sample(instants, self.names).T),
                np.ascontiguousarray(self.sequence.sample(instants, self.names, derivative=True).T))


class _Keys:
    """The keys chosen span by span: sample indices, values, slopes and LINEAR flags of every track."""

    def __init__(self):
        self.parts = []

    def add(self, offset, member, mask, values, slopes, linear):
        """A span's keys (its masks (G, n) and rows (D, n)), starting at sample ``offset``; its first sample is
        the previous span's last key (the same value and pinned slope) unless it is the first span."""
        keyed = mask[member]
        if self.parts:
            keyed[:, 0] = False
        rows, columns = np.nonzero(keyed)
        self.parts.append((rows, columns + offset, values[rows, columns], slopes[rows, columns],
                           linear[rows, columns]))

    def per_track(self, count):
        """For each of ``count`` tracks: (sample indices, values, slopes, LINEAR flags)."""
        rows, *columns = (np.concatenate(part) for part in zip(*self.parts))
        order = np.argsort(rows, kind="stable")  # spans came in order: each track's keys stay in time order
        bounds = np.searchsorted(rows[order], np.arange(count + 1))
        columns = [c[order] for c in columns]
        return [tuple(c[a:b] for c in columns) for a, b in zip(bounds[:-1], bounds[1:])]


def _no_worse(sequence, out):
    """``out`` with every track that did not lose keys given back as it was (exact)."""
    kept = [n for n in sequence.names if out.channels[n].index.size >= sequence.channels[n].index.size]
    if not kept:
        return out
    tracks = {n: (sequence if n in kept else out).track(n) for n in sequence.names}
    return Sequence.from_tracks(tracks, sequence.rate, dict(sequence.meta))


def _value_bounds(names, tolerance):
    """Each track's value tolerance (G,), one group per track."""
    if isinstance(tolerance, dict):
        missing = [n for n in names if n not in tolerance]
        if missing:
            raise ParameterError(f"no tolerance for track(s) {', '.join(missing)}")
        bound = np.array([float(tolerance[n]) for n in names])
    else:
        bound = np.full(len(names), float(tolerance))
    if not np.all(bound > 0):
        raise ParameterError("a compression tolerance must be a positive number")
    return bound


def _build(sequence, times, keys):
    """The Sequence keyed as ``keys`` says (name -> sample indices into ``times``, values, slopes, LINEAR
    flags), its other tracks copied."""
    chosen = np.unique(np.concatenate([index for index, *_ in keys.values()]))
    base = np.union1d(times[chosen], np.concatenate([sequence.times[c.index] for n, c in sequence.channels.items()
                                                     if n not in keys] or [np.zeros(0)]))
    channels = {}
    for name, ch in sequence.channels.items():
        if name in keys:
            index, values, slopes, linear = keys[name]
            modes = np.where(linear, SlopeMode.LINEAR, SlopeMode.FREE).astype(np.int8)
            channels[name] = Channel(np.searchsorted(base, times[index]), values, slopes, modes)
        else:
            channels[name] = replace(ch, index=np.searchsorted(base, sequence.times[ch.index]))
    return Sequence(base, channels, sequence.rate, dict(sequence.meta))


# -- the position metric ------------------------------------------------------------------------

def _points(hierarchy):
    """Nodes whose world position the position metric bounds: every joint and bone tip."""
    frames = set(hierarchy.joint_frames.tolist())  # once: a set per node made wide figures quadratic
    tips = [i for i in range(len(hierarchy)) if not hierarchy.children[i]
            and hierarchy.dof_of_node[i] < 0 and i not in frames]
    return np.unique(np.concatenate([hierarchy.joint_frames, np.array(tips, dtype=np.int64)]))


def _ancestors(hierarchy, node):
    out = []
    while node >= 0:
        out.append(int(node))
        node = hierarchy.parent[node]
    return out


def _dof_groups(hierarchy, names):
    """Group index of every track: the hierarchy group holding its DOF, else a group of its own."""
    node_group = {}
    for k, group in enumerate(hierarchy.groups):
        for node in group.nodes:
            node_group[int(node)] = k
    labels, member = {}, []
    for name in names:
        if name in hierarchy.dof_position:
            node = int(hierarchy.node_of_dof[hierarchy.dof_position[name]])
            key = ("group", node_group.get(node, ("node", node)))
        else:
            key = ("track", name)
        member.append(labels.setdefault(key, len(labels)))
    return np.array(member, dtype=np.int64)


class _Levers:
    """Which points each track's DOF moves (joints and bone tips below it), found once per figure, and the
    nodes whose world positions its lever arms and the position metric need (``nodes``: the points, then
    the rotations' pivots)."""

    def __init__(self, hierarchy, names):
        self.hierarchy, self.points = hierarchy, _points(hierarchy)
        chains = {int(p): set(_ancestors(hierarchy, int(hierarchy.parent[p])) if hierarchy.parent[p] >= 0 else [])
                  for p in self.points}
        position, points = hierarchy.dof_position, set(self.points.tolist())
        self.node = np.array([hierarchy.node_of_dof[position[n]] if n in position else -1 for n in names])
        self.below = [tuple(int(p) for p in self.points if node in chains[int(p)]) if node >= 0 else ()
                      for node in self.node.tolist()]
        self.translation = np.array([node >= 0 and bool(hierarchy.translational[node]) for node in self.node])
        self.fixed = np.array([bool(below) or node in points for below, node in zip(self.below, self.node.tolist())])
        self.moving = [np.array([j for j, node in enumerate(self.node.tolist()) if node >= 0
                                 and (node in chains[int(p)] or node == int(p))
                                 and (self.translation[j] or node != int(p))], dtype=np.int64) for p in self.points]
        turning = np.flatnonzero(~self.translation & (self.node >= 0) & np.array([bool(b) for b in self.below]))
        pivots = np.setdiff1d(self.node[turning], self.points)
        self.nodes = np.concatenate([self.points, pivots]).astype(np.int64)
        column = dict(zip(self.nodes.tolist(), range(self.nodes.size)))
        arms = {}  # the DOFs of one joint turn about one place (nodes without an offset of their own)
        for j in turning.tolist():
            node = int(self.node[j])
            while hierarchy.parent[node] >= 0 and not hierarchy.rest[node, :3, 3].any() \
                    and not hierarchy.translational[node]:
                node = int(hierarchy.parent[node])
            arms.setdefault((self.below[j], node), (column[int(self.node[j])], [column[p] for p in self.below[j]],
                                                    []))[2].append(j)
        self.arms = list(arms.values())  # (pivot column, the columns of the points below, the tracks)

    def weights(self, world):
        """Per track: its lever arm over the world positions ``world`` (F, K, 3) of ``nodes`` at some poses
        (see :func:`position_weights`)."""
        weights = np.where(self.translation & self.fixed, 1.0, 0.0)
        for pivot, below, tracks in self.arms:
            weights[tracks] = np.sqrt(((world[:, below] - world[:, [pivot]]) ** 2).sum(axis=2).max())
        return weights


def position_weights(hierarchy, names, values):
    """Per track of ``names``: the farthest distance its DOF moves a point, per unit of value error, over
    the poses ``values`` (F, D).

    A rotation moves a point below it by at most (angle) x (distance from its pivot,
    the largest over the frames), a translation by the translation itself; tracks that
    move no point get 0.
    """
    levers = _Levers(hierarchy, names)
    return levers.weights(positions(hierarchy, values[::_LEVER_STRIDE], nodes=levers.nodes))


def position_error(hierarchy, reference, values):
    """Largest world distance, per point (joints and bone tips), between two pose arrays (F, D)."""
    points = _points(hierarchy)
    if np.array_equal(reference, values):  # the same poses place every point alike: no kinematics needed
        return np.zeros(points.size)
    world = positions(hierarchy, np.concatenate([reference, values]), nodes=points)  # one pass
    delta = world[:len(reference)] - world[len(reference):]
    return np.linalg.norm(delta, axis=2).max(axis=0)


class _PositionFigure:
    """The position metric on one figure: its tracks in group order (a joint's DOFs together), and what
    each span's compression needs of the hierarchy, found once."""

    def __init__(self, hierarchy, names):
        member = _dof_groups(hierarchy, names)
        order = np.argsort(member, kind="stable")
        self.hierarchy, self.names, self.member = hierarchy, [names[k] for k in order], member[order]
        self.levers = _Levers(hierarchy, self.names)
        dofs = hierarchy.dof_position
        self.scalar = np.array([n not in dofs for n in self.names])
        self.columns = hierarchy.dof_index([n for n in self.names if n in dofs])
        self.rows = np.flatnonzero(~self.scalar)

    def compress(self, sequence, bound, method, times, values, slopes, pins):
        """Joint-wise keys of one span such that no joint or bone tip moves more than ``bound``: the
        groups (D,), key masks (G, n), slopes and LINEAR flags (D, n).

        A joint's error is the largest of its tracks' value errors, each weighted by the
        farthest distance it can move a point (its lever arm). Every joint starts with the
        whole bound; the result is checked by forward kinematics, and the joints above any
        point still out of bound are tightened (most those whose error is largest where the
        point is worst), the refinement going on from the keys already chosen. After a few
        rounds they are held to zero error (every sample kept), so the bound is always met
        at the samples.
        """
        hierarchy, member, points = self.hierarchy, self.member, self.levers.points
        frames = dof_values(hierarchy, sequence, times)
        world = positions(hierarchy, frames, nodes=self.levers.nodes)  # the points', then the pivots'
        weights = self.levers.weights(world[::_LEVER_STRIDE])
        reference = world[:, :points.size]
        movers = [np.unique(member[moving[weights[moving] > 0]]) for moving in self.levers.moving]
        groups = int(member.max()) + 1
        tolerance = np.full(groups, bound)
        moves = np.zeros(groups, dtype=bool)
        moves[np.concatenate(movers or [np.zeros(0, np.int64)])] = True
        tolerance[~moves] = np.inf  # moves no point: two keys are enough
        tolerance[np.unique(member[self.scalar])] = bound  # tracks that are not DOFs: held to the bound as values
        weights = np.where(self.scalar | (weights == 0), 1.0, weights)
        mask, active = None, None
        out = slopes.copy(), np.zeros(values.shape, bool), values.copy()  # each round rewrites the groups it refines
        for attempt in range(_ROUNDS + 1):
            problem = _Problem(times, values, slopes, member, weights, tolerance)
            mask, slopes_out, linear_out, approx_out = _refine(problem, method, "max", pins, mask, active, out)
            pose = frames.copy()
            pose[:, self.columns] = approx_out[self.rows].T
            distance = np.sqrt(((reference - positions(hierarchy, pose, nodes=points)) ** 2).sum(axis=2))
            error = distance.max(axis=0)
            if np.all(error <= bound):
                break
            group_error = _group_error(problem, values - approx_out)
            if attempt < _ROUNDS - 1:
                margin = 0.8 if attempt == 0 else 0.7  # then a little more, to end in fewer rounds
                factor = _tightening(group_error, distance, error, movers, bound, margin)
            else:  # the last resort: every joint moving a point out of bound keeps all its samples
                factor = np.ones(groups)
                factor[[g for k in np.flatnonzero(error > bound) for g in movers[k]]] = 0.0
            tolerance = tolerance * factor
            active = factor < 1.0
            if method == "refit":  # its curves depend on the keys only: a group within its new tolerance is done
                active &= group_error.max(axis=1) > tolerance
        return member, mask, slopes_out, linear_out


def _tightening(group_error, distance, error, movers, bound, margin):
    """Per group, the factor its tolerance is multiplied by for the points out of bound.

    At the frame where a point is worst, each group moving it is tightened by
    (margin x bound / error) raised to its share of the largest group error there, so
    the joints that caused the excess are tightened most and the others hardly at all.
    """
    factor = np.ones(group_error.shape[0])
    for k in np.flatnonzero(error > bound):
        moving = np.array(movers[k])
        at_worst = group_error[moving, int(np.argmax(distance[:, k]))]
        share = at_worst / max(float(at_worst.max()), 1e-300)
        factor[moving] = np.minimum(factor[moving], (margin * bound / error[k]) ** share)
    return factor


_HEIGHTS = weakref.WeakKeyDictionary()


def body_height(hierarchy):
    """The figure's height: vertical extent of its joints and bone tips at the rest pose (computed once per
    Hierarchy, which never changes: a verb asks for it to resolve a tolerance and again to report)."""
    if hierarchy not in _HEIGHTS:
        rest = positions(hierarchy, hierarchy.rest_pose[None], nodes=_points(hierarchy))[0]
        _HEIGHTS[hierarchy] = float(np.ptp(rest[:, 1]))
    return _HEIGHTS[hierarchy]


def measure(original, compressed, hierarchy=None, names=None, span=MEASURE_SPAN):
    """A Compression comparing ``compressed`` with ``original`` at the original's samples (``span`` samples at
    a time, so a long take is measured in the memory of some thousands of frames)."""
    names = original.names if names is None else list(names)
    times = sample_times(original)
    result = Compression(compressed, original.key_count(), compressed.key_count())
    if not times.size:
        return result
    worst, total, moved = np.zeros(len(names)), np.zeros(len(names)), 0.0
    for start in range(0, times.size, span):
        instants = times[start:start + span]
        error = np.abs(original.sample(instants, names) - compressed.sample(instants, names))
        worst, total = np.maximum(worst, error.max(axis=0, initial=0.0)), total + error.sum(axis=0)
        if hierarchy is not None:
            moved = max(moved, float(position_error(hierarchy, dof_values(hierarchy, original, instants),
                                                    dof_values(hierarchy, compressed, instants)).max(initial=0.0)))
    result.max_value_error = dict(zip(names, worst.tolist()))
    result.mean_value_error = dict(zip(names, (total / times.size).tolist()))
    if hierarchy is not None:
        result.max_position_error, result.body_height = moved, body_height(hierarchy)
    return result


def compress_motion(motion, tolerance, method="refit", metric="position"):
    """Compress a Motion's sequence and measure it: a (Motion, Compression) pair."""
    compressed = compress(motion.sequence, tolerance, method, metric, hierarchy=motion.hierarchy)
    return motion.replace(sequence=compressed), measure(motion.sequence, compressed, motion.hierarchy)
