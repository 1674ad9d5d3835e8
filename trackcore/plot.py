"""Pictures of tracks and of paths, drawn with matplotlib's Agg canvas (no display needed).

- :func:`plot_tracks`: value curves of chosen tracks with their keys marked, optionally
  their slopes, for one or several sequences overlaid (coach vs trainee, before vs
  after compression); time in seconds, angles in degrees.
- :func:`plot_paths`: paths of points seen from above or aside (foot paths, targets).
- :func:`plot_correction`: the pictures of a Coach-Trainee correction.

Both write a PNG atomically and return its path and pixel size.
"""

from collections.abc import Mapping
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from trackcore.correct import deviations
from trackcore.errors import EditError, ParameterError
from trackcore.formats.atomic import atomic_writer
from trackcore.sequence import Motion, Sequence, dof_values

WIDTH = 1200
ROW_HEIGHT = 220
MARGIN = 100
DEFAULT_TRACKS = 4
MAX_TRACKS = 24
_CURVE_SAMPLES = 2000
_STYLES = ("-", "--", ":", "-.")  # one per overlaid sequence, so they read apart in grey too


def track_figure_size(rows, width=WIDTH):
    """Pixel size (width, height) of a track plot with ``rows`` tracks."""
    return width, MARGIN + ROW_HEIGHT * rows


def _sequences(items):
    """Label -> (Sequence, hierarchy or None) from a Sequence, a Motion or a mapping of them."""
    if isinstance(items, (Sequence, Motion)):
        items = {"": items}
    out = {}
    for label, item in items.items():
        if isinstance(item, Motion):
            out[str(label)] = (item.sequence, item.hierarchy)
        elif isinstance(item, Sequence):
            out[str(label)] = (item, None)
        else:
            raise ParameterError(f"cannot plot a {type(item).__name__} (a Sequence or a Motion)")
    if not out:
        raise ParameterError("nothing to plot")
    return out


def _is_angle(name, hierarchy):
    if hierarchy is not None and name in hierarchy.dof_position:
        return hierarchy.is_rotational(name)
    return name.lower().endswith("rotation")


def default_tracks(sequence, hierarchy=None, count=DEFAULT_TRACKS):
    """The ``count`` tracks that move most (range in degrees or file units), in file order."""
    if not sequence.names:
        return []
    spans = []
    for name in sequence.names:
        values = sequence.channels[name].values
        span = float(np.ptp(values)) if values.size else 0.0
        spans.append(np.degrees(span) if _is_angle(name, hierarchy) else span)
    chosen = set(np.argsort(spans, kind="stable")[::-1][:count].tolist())
    return [n for i, n in enumerate(sequence.names) if i in chosen]


def plot_tracks(sequences, dofs, out, slopes=False, keys=True, hierarchy=None,
                width=WIDTH, height=None, title=None):
    """Draw tracks of one or several sequences to a PNG; returns {"out", "width", "height", "dofs"}.

    ``sequences`` is a Sequence, a Motion, or a mapping label -> either (drawn over each
    other, the first one deciding the default tracks when ``dofs`` is None). Rotational DOFs (known from a
    Motion's or the given ``hierarchy``, else by a name ending in "rotation") are in
    degrees. One row per track; with ``slopes`` a second column shows derivatives.
    """
    series = _sequences(sequences)
    first_sequence, first_hierarchy = next(iter(series.values()))
    hierarchy_of = {label: h or hierarchy for label, (_, h) in series.items()}
    names = default_tracks(first_sequence, first_hierarchy or hierarchy) if dofs is None else list(dofs)
    if not names:
        raise ParameterError("no track to plot")
    if len(names) > MAX_TRACKS:
        raise ParameterError(f"{len(names)} tracks asked for; a picture holds at most {MAX_TRACKS}")
    missing = [n for n in names if not any(n in s.channels for s, _ in series.values())]
    if missing:
        raise EditError(f"no track named {', '.join(map(repr, missing))}")
    size = track_figure_size(len(names), width)
    size = (size[0], size[1] if height is None else int(height))
    figure = Figure(figsize=(size[0] / 100, size[1] / 100), dpi=100, layout="constrained")
    FigureCanvasAgg(figure)
    columns = 2 if slopes else 1
    axes = figure.subplots(len(names), columns, squeeze=False, sharex=True)
    for row, name in enumerate(names):
        for k, (label, (sequence, _)) in enumerate(series.items()):
            if name not in sequence.channels:
                continue
            angle = _is_angle(name, hierarchy_of[label])
            _draw_track(axes[row], sequence, name, label, angle, keys, slopes, _STYLES[k % len(_STYLES)])
        unit = "deg" if _is_angle(name, hierarchy_of[next(iter(series))]) else "units"
        axes[row, 0].set_ylabel(f"{name}\n({unit})", fontsize=8)
        if slopes:
            axes[row, 1].set_ylabel(f"slope ({unit}/s)", fontsize=8)
    for column in range(columns):
        axes[-1, column].set_xlabel("time (s)")
    if len(series) > 1 or next(iter(series)):
        axes[0, 0].legend(fontsize=8, loc="upper right")
    if title:
        figure.suptitle(title)
    _save(figure, out)
    return {"out": str(out), "width": size[0], "height": size[1], "dofs": names}


def _draw_track(row_axes, sequence, name, label, angle, keys, slopes, style):
    track = sequence.track(name)
    scale = np.degrees(1.0) if angle else 1.0
    start, end = sequence.start, sequence.end
    times = np.linspace(start, end, _CURVE_SAMPLES) if end > start else np.array([start])
    line, = row_axes[0].plot(times, track(times) * scale, style, linewidth=1.0, label=label or None)
    if keys:
        row_axes[0].plot(track.times, track.values * scale, "o", markersize=2.5, color=line.get_color())
    if slopes:
        row_axes[1].plot(times, track.derivative(times) * scale, style, linewidth=1.0, color=line.get_color())
        if keys:
            row_axes[1].plot(track.times, track.slopes * scale, "o", markersize=2.5, color=line.get_color())
    for axes in row_axes:
        axes.grid(True, linewidth=0.3)
        axes.tick_params(labelsize=8)


def plot_paths(paths, out, plane="xz", width=800, height=800, title=None, marks=None):
    """Draw point paths (label -> (F, 3) array) projected on ``plane`` ("xz": from above).

    ``marks`` optionally maps a label to (K, 3) points drawn as crosses (footprints,
    targets). Returns {"out", "width", "height"}.
    """
    if len(plane) != 2 or any(c not in "xyz" for c in plane):
        raise ParameterError(f"plane must name two of x, y, z (like 'xz'), not {plane!r}")
    axes_index = ["xyz".index(c) for c in plane]
    if not isinstance(paths, Mapping) or not paths:
        raise ParameterError("paths must map labels to (F, 3) arrays")
    figure = Figure(figsize=(width / 100, height / 100), dpi=100, layout="constrained")
    FigureCanvasAgg(figure)
    axes = figure.subplots()
    for label, path in paths.items():
        path = np.asarray(path, dtype=float).reshape(-1, 3)
        line, = axes.plot(path[:, axes_index[0]], path[:, axes_index[1]], linewidth=1.2, label=str(label))
        axes.plot(path[:1, axes_index[0]], path[:1, axes_index[1]], "o", color=line.get_color())
    for label, points in (marks or {}).items():
        points = np.asarray(points, dtype=float).reshape(-1, 3)
        axes.plot(points[:, axes_index[0]], points[:, axes_index[1]], "x", label=str(label))
    axes.set_xlabel(plane[0])
    axes.set_ylabel(plane[1])
    axes.set_aspect("equal", adjustable="datalim")
    axes.grid(True, linewidth=0.3)
    axes.legend(fontsize=8)
    if title:
        axes.set_title(title)
    _save(figure, out)
    return {"out": str(out), "width": int(width), "height": int(height)}


def plot_correction(correction, hierarchy, directory, compressed=None):
    """Pictures of a Coach-Trainee correction (:class:`trackcore.correct.Correction`) as PNG files in
    ``directory``: coach vs trainee tracks of the first chain's joints, the same with the trainee's
    ``compressed`` sequence and its keys (when given), and the effector paths seen from the side.
    Returns the paths written."""
    out = Path(directory)
    out.mkdir(parents=True, exist_ok=True)
    c = correction
    coach = Sequence.from_frames(c.times, c.dofs, c.coach, rate=c.sequence.rate)
    trainee = Sequence.from_frames(c.times, c.dofs, c.trainee, rate=c.sequence.rate)
    shown = _most_corrected(c, hierarchy)
    written = [plot_tracks({"coach": coach, "trainee": trainee}, dofs=shown, out=out / "tracks_sampled.png",
                           keys=False, hierarchy=hierarchy, title="coach vs trainee (sampled)")["out"]]
    if compressed is not None:
        written.append(plot_tracks({"coach": coach, f"trainee, {compressed.key_count()} keys": compressed},
                                   dofs=shown, out=out / "tracks_compressed.png", hierarchy=hierarchy,
                                   title="coach vs compressed trainee")["out"])
    paths = {f"{label} {name}": points[:, k] for label, points in (("coach", c.coach_points),
                                                                    ("trainee", c.trainee_points))
             for k, name in enumerate(c.effectors)}
    written.append(plot_paths(paths, out=out / "effector_paths.png", plane="zy", width=1200, height=500,
                              title="effector paths, side view (z forward, y up)")["out"])
    return written


def _most_corrected(correction, hierarchy):
    """For each joint of the first chain (hip, knee, ankle, toe), its DOF the correction moved most."""
    root = next(iter(correction.chains))
    nodes = set(hierarchy.chain(root, correction.chains[root][-1]))
    deviation = deviations(correction.trainee, correction.coach, correction.rotational).max(axis=0)
    shown = []
    for group in hierarchy.groups:
        columns = [correction.dofs.index(hierarchy.nodes[n].name) for n in group.nodes
                   if n in nodes and hierarchy.nodes[n].name in correction.dofs]
        if columns:
            shown.append(correction.dofs[max(columns, key=lambda k: deviation[k])])
    return shown


def joint_paths(motion, joints, rate=None):
    """World paths (label -> (F, 3)) of named joints of a Motion, sampled at ``rate``."""
    from trackcore.kinematics import positions

    hierarchy = motion.hierarchy
    values = dof_values(hierarchy, motion.sequence, motion.sequence.frame_times(rate))
    nodes = [hierarchy.nodes[hierarchy.group(j).frame].name for j in joints]
    world = positions(hierarchy, values, nodes=nodes)
    return {joint: world[:, k] for k, joint in enumerate(joints)}


def _save(figure, out):
    out = Path(out)
    if out.suffix.lower() != ".png":
        raise ParameterError(f"pictures are written as PNG: {out} should end in .png")
    with atomic_writer(out, "wb") as handle:
        figure.savefig(handle, format="png", dpi=100)
