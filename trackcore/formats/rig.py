"""A figure as the joint trees of glTF and USD: one joint per group (and per end site), local transforms.

A *rig joint* is a group's frame node or a node outside every group (an end site, an
effector, a FREE prop); its parent is its nearest ancestor that is a rig joint. Local
transforms are the parent joint's inverse world matrix times the joint's world matrix,
so any chain layout converts. Where a group's translation is a sum of its translational
DOFs (they come before every rotation, later nodes add no offset), the translation is
also given exactly as Hermite curves (:func:`translation_curve`).
"""

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from trackcore.errors import FormatError
from trackcore.hierarchy import NodeType, rigid_inverse
from trackcore.kinematics import forward
from trackcore.sequence import dof_values
from trackcore.track import SlopeMode, segment_table


@dataclass(frozen=True)
class Rig:
    """Rig joints: names, hierarchy node of each, parent joint index (-1: top), group of each (or None)."""

    names: list
    nodes: np.ndarray
    parents: np.ndarray
    groups: list

    def __len__(self):
        return len(self.names)


def rig_of(hierarchy):
    """The rig joints of a hierarchy, parents before children (FIGURE and CAMERA nodes are left out)."""
    frame_group = {g.frame: g for g in hierarchy.groups}
    grouped = {i for g in hierarchy.groups for i in g.nodes}
    chosen = [i for i in range(len(hierarchy)) if i in frame_group or
              (i not in grouped and hierarchy.type[i] in (NodeType.NEUTRAL, NodeType.FREE))]
    position = {node: k for k, node in enumerate(chosen)}
    parents = []
    for node in chosen:
        up = hierarchy.parent[node]
        while up >= 0 and up not in position:
            up = hierarchy.parent[up]
        parents.append(position[up] if up >= 0 else -1)
    names = [frame_group[i].name if i in frame_group else hierarchy.nodes[i].name for i in chosen]
    return Rig(names, np.array(chosen, dtype=np.int64), np.array(parents, dtype=np.int64),
               [frame_group.get(i) for i in chosen])


def local_matrices(hierarchy, rig, values):
    """Local matrices (F, J, 4, 4) of the rig joints at DOF values (F, D); world for top joints."""
    world = forward(hierarchy, np.atleast_2d(values))[:, rig.nodes]
    local = world.copy()
    inner = np.flatnonzero(rig.parents >= 0)
    local[:, inner] = rigid_inverse(world[:, rig.parents[inner]]) @ world[:, inner]
    return local


def rest_world(hierarchy, rig):
    """World matrices (J, 4, 4) of the rig joints at the rest pose (every DOF zero)."""
    return forward(hierarchy, np.zeros((1, len(hierarchy.dofs))))[0, rig.nodes]


def pose_values(motion, times):
    """DOF values (F, D) of a motion at ``times`` (rest values for DOFs without a track)."""
    return dof_values(motion.hierarchy, motion.sequence, times)


def translation_terms(hierarchy, rig, joint):
    """(constant offset (3,), [(dof name, axis)]) when the joint's translation is exact, else None."""
    group = rig.groups[joint]
    if group is None:
        return None
    parent_node = hierarchy.parent[group.nodes[0]]
    if rig.parents[joint] >= 0 and parent_node != rig.nodes[rig.parents[joint]]:
        return None
    constant, terms, rotated = np.zeros(3), [], False
    for i in group.nodes:
        rotates = (hierarchy.type[i] == NodeType.JOINT and not hierarchy.translational[i]) or \
            (hierarchy.type[i] == NodeType.FREE and not np.allclose(hierarchy.rest[i, :3, :3], np.eye(3)))
        if rotated and (np.any(hierarchy.offset[i]) or hierarchy.translational[i]):
            return None
        rotated = rotated or rotates
        if not rotated:
            constant = constant + hierarchy.rest[i, :3, 3]
            if hierarchy.translational[i]:
                terms.append((hierarchy.nodes[i].name, hierarchy.axis[i]))
    return constant, terms


def translation_curve(motion, rig, joint):
    """The joint's local translation as exact Hermite keys, or None when it is not exact or not keyed.

    Returns (times (K,), values (K, 3), in_tangents (K, 3), out_tangents (K, 3)) on the union of
    the translational tracks' key times; in and out tangents differ where a segment is linear.
    A stepped key (a jump) cannot be a Hermite curve: None.
    """
    found = translation_terms(motion.hierarchy, rig, joint)
    if found is None:
        return None
    constant, terms = found
    sequence = motion.sequence
    keyed = [(name, axis) for name, axis in terms if name in sequence.channels]
    if not keyed:
        return None
    tracks = [sequence.track(name) for name, _ in keyed]
    if any(np.any(t.modes[:-1] == SlopeMode.STEPPED) for t in tracks):
        return None
    times = np.unique(np.concatenate([t.times for t in tracks]))
    pose = dict(zip(motion.hierarchy.dofs, motion.hierarchy.rest_pose))
    values = np.tile(constant, (times.size, 1))
    tangents_in, tangents_out = np.zeros((times.size, 3)), np.zeros((times.size, 3))
    for name, axis in terms:
        if name in sequence.channels:
            value, left, right = _sides(sequence.track(name), times)
        else:
            value, left, right = np.full(times.size, pose[name]), np.zeros(times.size), np.zeros(times.size)
        values += value[:, None] * axis
        tangents_in += left[:, None] * axis
        tangents_out += right[:, None] * axis
    tangents_in[0], tangents_out[-1] = tangents_out[0], tangents_in[-1]  # unused by glTF: the key's own slope
    return times, values, tangents_in, tangents_out


def _sides(track, times):
    """Values and the derivatives from the left and from the right of a track at ``times``."""
    value = track(times)
    if track.times.size == 1:
        return value, np.zeros(times.size), np.zeros(times.size)
    table = segment_table(track.times, track.values, track.slopes, track.modes)
    last = table.shape[0] - 1

    def slope(segment, at):
        t0, _, c1, c2, c3 = table[segment].T
        d = at - t0
        return c1 + d * (2 * c2 + 3 * c3 * d)

    right_seg = np.clip(np.searchsorted(track.times, times, side="right") - 1, 0, last)
    left_seg = np.clip(np.searchsorted(track.times, times, side="left") - 1, 0, last)
    right, left = slope(right_seg, times), slope(left_seg, times)
    right[(times < track.times[0]) | (times >= track.times[-1])] = 0.0
    left[(times <= track.times[0]) | (times > track.times[-1])] = 0.0
    return value, left, right


def continuous_quaternions(matrices):
    """Unit quaternions (F, 4) in glTF's x, y, z, w order, each on the same side as the one before."""
    quaternions = Rotation.from_matrix(matrices[..., :3, :3]).as_quat()
    if len(quaternions) > 1:
        flips = np.einsum("fi,fi->f", quaternions[1:], quaternions[:-1]) < 0
        signs = np.cumprod(np.r_[1.0, np.where(flips, -1.0, 1.0)])
        quaternions = quaternions * signs[:, None]
    return quaternions / np.linalg.norm(quaternions, axis=1, keepdims=True)


def skin_influences(skin, rig, hierarchy):
    """Four (rig joint, weight) pairs per vertex of a bound skin: weights of bones carried by one joint
    added up, the four largest kept and normalized, unused slots joint 0 with weight 0."""
    joint_of = {int(node): k for k, node in enumerate(rig.nodes)}
    missing = sorted({hierarchy.nodes[int(n)].name for n in skin.bone_nodes if int(n) not in joint_of})
    if missing:
        raise FormatError(f"the mesh is bound to nodes that are not joints: {', '.join(missing)}")
    carriers, count = np.array([joint_of[int(n)] for n in skin.bone_nodes]), len(rig)
    rows = np.repeat(np.arange(len(skin.vertices)), skin.influences.shape[1])
    dense = np.zeros((len(skin.vertices), count))
    np.add.at(dense, (rows, carriers[skin.influences].reshape(-1)), np.asarray(skin.weights).reshape(-1))
    joints = np.argsort(-dense, axis=1, kind="stable")[:, :4]
    weights = np.take_along_axis(dense, joints, axis=1)
    if joints.shape[1] < 4:
        joints = np.pad(joints, ((0, 0), (0, 4 - joints.shape[1])))
        weights = np.pad(weights, ((0, 0), (0, 4 - weights.shape[1])))
    weights[weights < 1e-6 * weights[:, :1]] = 0.0
    joints[weights == 0] = 0
    return joints, weights / weights.sum(axis=1, keepdims=True)
