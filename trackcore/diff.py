"""How far apart two motions of one figure are: joint positions and DOF values, frame by frame.

Both motions are sampled at the same instants (the first one's frames, or a given rate,
over the span both cover). Joints are matched by name, and so are DOFs; a rotational
DOF's difference is taken modulo 2 pi (359 degrees and -1 degree are 1 degree apart).
"""

from dataclasses import dataclass, field

import numpy as np

from trackcore.compose import rotational_tracks
from trackcore.edit import TIME_TOLERANCE
from trackcore.errors import EditError
from trackcore.kinematics import positions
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
    only_in_first: list = field(default_factory=list)
    only_in_second: list = field(default_factory=list)

    def as_dict(self) -> dict:
        """The figures as plain data (the JSON of ``track diff --json``)."""
        return {"frames": self.frames, "start_s": self.start, "end_s": self.end,
                "max_distance": self.max_distance, "mean_distance": self.mean_distance,
                "joints": self.joints, "dofs": self.dofs,
                "only_in_first": self.only_in_first, "only_in_second": self.only_in_second}


def angle_difference(a: float | np.ndarray, b: float | np.ndarray) -> np.ndarray:
    """|a - b| modulo 2 pi, in [0, pi]."""
    return np.abs((np.asarray(a) - np.asarray(b) + np.pi) % (2 * np.pi) - np.pi)


def diff(first: Motion, second: Motion, rate: float | None = None) -> Difference:
    """A :class:`Difference` between two Motions of one figure (joints matched by name)."""
    h1, h2 = first.hierarchy, second.hierarchy
    joints = [name for name in h1.joint_names if name in set(h2.joint_names)]
    if not joints:
        raise EditError("diff: the two motions share no joint name (not the same figure?)")
    times = _common_times(first.sequence, second.sequence, rate)
    values1, values2 = dof_values(h1, first.sequence, times), dof_values(h2, second.sequence, times)
    where1 = [h1.group(j).frame for j in joints]
    where2 = [h2.group(j).frame for j in joints]
    distance = np.linalg.norm(positions(h1, values1, where1) - positions(h2, values2, where2), axis=2)
    result = Difference(int(times.size), float(times[0]), float(times[-1]),
                        only_in_first=[j for j in h1.joint_names if j not in set(joints)],
                        only_in_second=[j for j in h2.joint_names if j not in set(h1.joint_names)])
    result.joints = {j: {"max": float(distance[:, k].max()), "mean": float(distance[:, k].mean())}
                     for k, j in enumerate(joints)}
    result.max_distance, result.mean_distance = float(distance.max()), float(distance.mean())
    shared = [d for d in h1.dofs if d in set(h2.dofs)]
    rotational = rotational_tracks(h1, shared)
    columns1, columns2 = h1.dof_index(shared), h2.dof_index(shared)
    for k, name in enumerate(shared):
        a, b = values1[:, columns1[k]], values2[:, columns2[k]]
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
