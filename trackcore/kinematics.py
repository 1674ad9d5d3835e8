"""Forward kinematics of a Hierarchy, batched over frames, with a movable motion root.

Poses are propagated level by level (nodes at the same distance from the motion root at
once), so F frames cost a handful of numpy operations per level, never a Python loop
over frames. Internally a transform is a rotation (..., 3, 3) and a translation (..., 3).

The motion root is the node whose world transform is held fixed (a stance foot): the
tree is walked from it as an undirected graph, with inverse local matrices used when
going from a child to its parent.
"""

import functools
from dataclasses import dataclass

import numpy as np

from trackcore.hierarchy import NodeType, rigid_inverse
from trackcore.rotations import axis_rotations


@dataclass
class MotionRoot:
    """A node index and its world transform: (4, 4), or (F, 4, 4) for one per frame."""

    node: int
    world: np.ndarray


def local_transforms(hierarchy, values):
    """Local rotations (F, N, 3, 3) and translations (F, N, 3) of every node at ``values`` (F, D)."""
    h = hierarchy
    values = np.atleast_2d(np.asarray(values, dtype=float))
    rotation = np.empty((values.shape[0], len(h), 3, 3))
    rotation[:] = h.rest[:, :3, :3]
    translation = np.empty((values.shape[0], len(h), 3))
    translation[:] = h.rest[:, :3, 3]
    rot = np.nonzero((h.dof_of_node >= 0) & ~h.translational)[0]
    if rot.size:
        rotation[:, rot] = np.swapaxes(axis_rotations(h.axis[rot], values[:, h.dof_of_node[rot]].T), 0, 1)
    trans = np.nonzero(h.translational)[0]
    if trans.size:
        translation[:, trans] += values[:, h.dof_of_node[trans], None] * h.axis[trans]
    return rotation, translation


def local_matrices(hierarchy, values):
    """Local direct matrices (F, N, 4, 4)."""
    return _to_matrices(*local_transforms(hierarchy, values))


def _to_matrices(rotation, translation):
    out = np.zeros(rotation.shape[:-2] + (4, 4))
    out[..., :3, :3] = rotation
    out[..., :3, 3] = translation
    out[..., 3, 3] = 1.0
    return out


@functools.lru_cache(maxsize=256)
def _plan(parent_key, root):
    """Propagation order from ``root`` (or from the world when None): (node, via, up) steps.

    ``via`` is -1 for a top-level node hanging from the world; ``up`` marks a step from
    a child to its parent, which goes through the inverse of the child's local matrix.
    """
    parent = np.frombuffer(parent_key, dtype=np.int64)
    n = parent.size
    children = [[] for _ in range(n)]
    for i, p in enumerate(parent):
        if p >= 0:
            children[p].append(i)
    seen = [False] * n
    top = root
    if root is not None:
        seen[root] = True
        while parent[top] >= 0:
            top = int(parent[top])
    steps = [(i, -1, False) for i in range(n) if parent[i] < 0 and i != top]
    stack = [s[0] for s in steps] + ([] if root is None else [root])
    for node, _, _ in steps:
        seen[node] = True
    while stack:
        node = stack.pop(0)
        for child in children[node]:
            if not seen[child]:
                seen[child] = True
                steps.append((child, node, False))
                stack.append(child)
        p = int(parent[node])
        if p >= 0 and not seen[p]:
            seen[p] = True
            steps.append((p, node, True))
            stack.append(p)
    return tuple(steps)


def _rotate_columns(world, axis, sign, cos, sin):
    """``world`` (F, 3, 3) times the rotation about a cardinal axis (angles as cos, sin (F,))."""
    b, c = (axis + 1) % 3, (axis + 2) % 3
    out = world.copy()
    sin = sin if sign > 0 else -sin
    col_b, col_c = world[:, :, b], world[:, :, c]
    out[:, :, b] = col_b * cos[:, None] + col_c * sin[:, None]
    out[:, :, c] = col_c * cos[:, None] - col_b * sin[:, None]
    return out


def _apply(rotation, vector):
    """(F, 3, 3) times a constant (3,) or per-frame (F, 3) vector."""
    if vector.ndim == 1:
        out = None
        for k in np.nonzero(vector)[0]:
            term = rotation[:, :, k] * vector[k]
            out = term if out is None else out + term
        return np.zeros(rotation.shape[:2]) if out is None else out
    return np.einsum("fij,fj->fi", rotation, vector)


class _Pose:
    """Local transforms of every node at given values, computed on demand, shared across steps."""

    def __init__(self, hierarchy, values):
        self.h, self.values = hierarchy, values
        self._trig = {}

    def trig(self, node):
        if node not in self._trig:
            angle = self.values[:, self.h.dof_of_node[node]]
            self._trig[node] = (np.cos(angle), np.sin(angle))
        return self._trig[node]

    def rotate(self, world, node, inverse):
        """``world`` times node's local rotation (or its inverse); the same object when identity."""
        h = self.h
        if h.dof_of_node[node] >= 0 and not h.translational[node]:
            cos, sin = self.trig(node)
            if inverse:
                sin = -sin
            if h.cardinal[node]:
                return _rotate_columns(world, h.axis_index[node], h.axis_sign[node], cos, sin)
            local = axis_rotations(h.axis[node][None], np.arctan2(sin, cos)[None])[0]
            return world @ local
        if h.type[node] == NodeType.FREE:  # a constant rest rotation
            rest = h.rest[node, :3, :3]
            return world @ (rest.T if inverse else rest)
        return world

    def translation(self, node):
        """Local translation: constant (3,) or per frame (F, 3)."""
        h = self.h
        if h.translational[node]:
            return h.rest[node, :3, 3] + self.values[:, h.dof_of_node[node], None] * h.axis[node]
        return h.rest[node, :3, 3]


def _propagate(hierarchy, values, root):
    """Per-node world rotations (F, 3, 3) and translations (F, 3), held fixed at ``root``.

    Elementary rotations are applied by mixing two columns, and a node whose local
    rotation (or translation) is the identity shares its neighbour's array.
    """
    frames = values.shape[0]
    n = len(hierarchy)
    pose = _Pose(hierarchy, values)
    world_r, world_t = [None] * n, [None] * n
    identity = np.broadcast_to(np.eye(3), (frames, 3, 3))
    origin = np.zeros((frames, 3))
    if root is not None:
        held = np.broadcast_to(np.asarray(root.world, dtype=float), (frames, 4, 4))
        world_r[root.node], world_t[root.node] = held[:, :3, :3], held[:, :3, 3]
    for node, via, up in _plan(hierarchy.parent.tobytes(), None if root is None else int(root.node)):
        if via < 0:
            parent_r, parent_t = identity, origin
        else:
            parent_r, parent_t = world_r[via], world_t[via]
        if not up:
            world_r[node] = pose.rotate(parent_r, node, inverse=False)
            offset = pose.translation(node)
            world_t[node] = parent_t + _apply(parent_r, offset) if np.any(offset) else parent_t
        else:
            world_r[node] = pose.rotate(parent_r, via, inverse=True)
            offset = pose.translation(via)
            world_t[node] = parent_t - _apply(world_r[node], offset) if np.any(offset) else parent_t
    return world_r, world_t


def forward_transforms(hierarchy, values, root=None):
    """World rotations (F, N, 3, 3) and translations (F, N, 3) at ``values`` (F, D)."""
    values = np.atleast_2d(np.asarray(values, dtype=float))
    world_r, world_t = _propagate(hierarchy, values, root)
    return np.stack(np.broadcast_arrays(*world_r), axis=1), np.stack(np.broadcast_arrays(*world_t), axis=1)


def forward(hierarchy, values, root=None):
    """World matrices (F, N, 4, 4) of every node at ``values`` (F, D), held at ``root``."""
    return _to_matrices(*forward_transforms(hierarchy, values, root))


def positions(hierarchy, values, nodes=None, root=None):
    """World positions (F, K, 3) of ``nodes`` (indices or names; default: every group's frame)."""
    if nodes is None:
        index = hierarchy.joint_frames
    else:
        index = np.array([hierarchy.index(n) for n in nodes], dtype=np.int64)
    values = np.atleast_2d(np.asarray(values, dtype=float))
    world_t = _propagate(hierarchy, values, root)[1]
    return np.stack([np.broadcast_to(world_t[i], (values.shape[0], 3)) for i in index], axis=1)


def forward_with_root_changes(hierarchy, values, changes, initial_root=None):
    """World matrices (F, N, 4, 4) where the motion root changes at given frames.

    ``changes`` is a list of ``(frame, node)``: from that frame on, ``node`` is held at
    the world transform it had at that frame under the previous root, so the pose stays
    continuous across every change while the propagation flow changes.
    """
    values = np.atleast_2d(np.asarray(values, dtype=float))
    frames = values.shape[0]
    out = np.empty((frames, len(hierarchy), 4, 4))
    bounds = sorted((int(f), hierarchy.index(n)) for f, n in changes)
    root = initial_root
    start = 0
    for frame, node in bounds + [(frames, None)]:
        frame = min(max(frame, start), frames)
        if frame > start:
            out[start:frame] = forward(hierarchy, values[start:frame], root)
        if node is None:
            break
        held = forward(hierarchy, values[frame:frame + 1], root)[0, node] if frame < frames else None
        if held is not None:
            root = MotionRoot(node, held)
        start = frame
    return out


__all__ = ["MotionRoot", "axis_rotations", "local_transforms", "local_matrices", "forward_transforms",
           "forward", "positions", "forward_with_root_changes", "rigid_inverse"]
