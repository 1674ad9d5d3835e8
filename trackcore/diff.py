"""How far apart two motions of one figure are: joint positions and DOF values, frame by frame.

Both motions are sampled at the same instants (the first one's frames, or a given rate,
over the span both cover). Motions of different figures are refused (``track diff --map``
renames joints first); a rotational DOF's difference is taken modulo 2 pi (359 degrees and
-1 degree are 1 degree apart).
"""

from dataclasses import dataclass, field

import numpy as np

from trackcore.compose import rotational_tracks
from trackcore.edit import TIME_TOLERANCE
from trackcore.errors import EditError
from trackcore.kinematics import positions
from trackcore.same_figure import first_difference
from trackcore.sequence import Motion, dof_values


@dataclass
class Difference:
    """Per joint: largest and mean distance; per DOF: largest value difference; overall figures."""

    frames: int
    start: float
    end: float
    joints: dict = field(default_factory=dict)
    dofs: dict = field(default_factory=dict)
    max_distance: float = 0.0
    mean_distance: float = 0.0

    def as_dict(self) -> dict:
        """The figures as plain data (the JSON of ``track diff --json``)."""
        return {"frames": self.frames, "start_s": self.start, "end_s": self.end,
                "max_distance": self.max_distance, "mean_distance": self.mean_distance,
                "joints": self.joints, "dofs": self.dofs}


def angle_difference(a: float | np.ndarray, b: float | np.ndarray) -> np.ndarray:
    """|a - b| modulo 2 pi, in [0, pi]."""
    return np.abs((np.asarray(a) - np.asarray(b) + np.pi) % (2 * np.pi) - np.pi)


def diff(first: Motion, second: Motion, rate: float | None = None) -> Difference:
    """A :class:`Difference` between two Motions of one figure (offsets may differ); an EditError
    naming the first difference when the figures differ."""
    h1, h2 = first.hierarchy, second.hierarchy
    difference = first_difference(h1, h2, ("the first", "the second"))
    if difference:
        raise EditError(f"diff: not the same figure: {difference}")
    times = _common_times(first.sequence, second.sequence, rate)
    values1, values2 = dof_values(h1, first.sequence, times), dof_values(h2, second.sequence, times)
    joints = h1.joint_names
    where1, where2 = [h1.group(j).frame for j in joints], [h2.group(j).frame for j in joints]
    distance = np.linalg.norm(positions(h1, values1, where1) - positions(h2, values2, where2), axis=2)
    result = Difference(int(times.size), float(times[0]), float(times[-1]))
    result.joints = {j: {"max": float(distance[:, k].max()), "mean": float(distance[:, k].mean())}
                     for k, j in enumerate(joints)}
    result.max_distance, result.mean_distance = float(distance.max()), float(distance.mean())
    rotational = rotational_tracks(h1, h1.dofs)
    columns2 = h2.dof_index(h1.dofs)  # one figure: the same DOFs, maybe in another value order
    for k, name in enumerate(h1.dofs):
        a, b = values1[:, k], values2[:, columns2[k]]
        gap = angle_difference(a, b) if name in rotational else np.abs(a - b)
        result.dofs[name] = float(gap.max())
    return result


def _common_times(a, b, rate):
    if not a.times.size or not b.times.size:
        raise EditError("diff: a motion without frames has nothing to compare")
    start, end = max(a.start, b.start), min(a.end, b.end)
    if end < start - TIME_TOLERANCE:
        raise EditError(f"diff: the motions do not overlap in time ({a.start:g}..{a.end:g} s and "
                        f"{b.start:g}..{b.end:g} s)")
    times = a.frame_times(rate)
    times = times[(times >= start - TIME_TOLERANCE) & (times <= end + TIME_TOLERANCE)]
    return times if times.size else np.array([start])
