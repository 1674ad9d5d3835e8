"""Forward kinematics of a Hierarchy, batched over frames, with a movable motion root.

Poses are propagated node by node in breadth-first order from the motion root, each step a
handful of numpy operations on whole arrays of F frames, never a Python loop over frames;
only the nodes the asked-for ones depend on are computed. Internally a world rotation is
held as three (3, F) columns and a translation as (3, F): an elementary rotation about
x, y or z then mixes two columns and shares the third.

The motion root is the node whose world transform is held fixed (a stance foot): the
tree is walked from it as an undirected graph, with inverse local matrices used when
going from a child to its parent.
"""

import functools
import weakref
from collections import deque
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from trackcore.errors import ParameterError
from trackcore.hierarchy import Hierarchy, NodeType, rigid_inverse
from trackcore.rotations import axis_rotations


@dataclass
class MotionRoot:
    """A node index and its world transform: (4, 4), or (F, 4, 4) for one per frame."""

    node: int
    world: np.ndarray


def pose_values(hierarchy: Hierarchy, values: ArrayLike) -> np.ndarray:
    """``values`` as (F, D) floats, one column per DOF of ``hierarchy``, or a ParameterError saying why not."""
    try:
        values = np.atleast_2d(np.asarray(values, dtype=float))
    except (TypeError, ValueError):
        raise ParameterError("DOF values must be numbers") from None
    if values.ndim != 2 or values.shape[1] != len(hierarchy.dofs):
        raise ParameterError(f"{hierarchy.name}: DOF values need {len(hierarchy.dofs)} columns (one per DOF), "
                             f"not an array of shape {values.shape}")
    return values


def local_transforms(hierarchy: Hierarchy, values: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """Local rotations (F, N, 3, 3) and translations (F, N, 3) of every node at ``values`` (F, D)."""
    h = hierarchy
    values = pose_values(h, values)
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


def local_matrices(hierarchy: Hierarchy, values: ArrayLike) -> np.ndarray:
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
    stack = deque([s[0] for s in steps] + ([] if root is None else [root]))
    for node, _, _ in steps:
        seen[node] = True
    while stack:
        node = stack.popleft()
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


@functools.lru_cache(maxsize=256)
def _needed(parent_key, root, wanted):
    """Which nodes the ``wanted`` ones (a tuple, or None for all) need placed, and which turned:
    (world translations to compute, world rotations to compute), as masks over the nodes."""
    n = len(parent_key) // 8
    if wanted is None:
        return np.ones(n, dtype=bool), np.ones(n, dtype=bool)
    place, turn = np.zeros(n, dtype=bool), np.zeros(n, dtype=bool)
    place[list(wanted)] = True
    for node, via, up in reversed(_plan(parent_key, root)):
        if place[node]:
            turn[node] |= up  # a step up places the parent through its own rotation
            if via >= 0:
                place[via] = turn[via] = True
    return place, turn


class _Pose:
    """What propagation needs of the local transforms at given values, computed once for every node.

    A world rotation is held as its three columns, each (3, F) with frames last, so that
    turning about a signed x, y or z axis mixes two columns with whole-array products and
    leaves the third shared, and a translation is (3, F).
    """

    def __init__(self, hierarchy, values, turned):
        h = self.h = hierarchy
        self.values = values
        rotating = np.nonzero((h.dof_of_node >= 0) & ~h.translational & turned)[0]
        angles = values.T[h.dof_of_node[rotating]]
        cos, sin = np.cos(angles), np.sin(angles)
        self.turns = {}  # node -> (cos, sin, axis index or -1 when not cardinal) of its rotation
        for k, (node, cardinal, axis, sign) in enumerate(zip(rotating.tolist(), h.cardinal[rotating].tolist(),
                                                             h.axis_index[rotating].tolist(),
                                                             h.axis_sign[rotating].tolist())):
            self.turns[node] = (cos[k], -sin[k] if cardinal and sign < 0 else sin[k], axis if cardinal else -1)
        self.free, self.offsets = _rest_parts(h)
        self.slides = {int(node): ([(int(k), float(h.axis[node, k])) for k in np.flatnonzero(h.axis[node])],
                                   values[:, h.dof_of_node[node]]) for node in np.flatnonzero(h.translational)}

    def rotate(self, columns, node, inverse):
        """``columns`` times the node's local rotation (or its inverse); the same columns when identity."""
        turn = self.turns.get(node)
        if turn is not None:
            cos, sin, a = turn
            if inverse:
                sin = -sin
            if a >= 0:
                b, c = (a + 1) % 3, (a + 2) % 3
                out = list(columns)
                out[b] = columns[b] * cos + columns[c] * sin
                out[c] = columns[c] * cos - columns[b] * sin
                return tuple(out)
            local = axis_rotations(self.h.axis[node][None], np.arctan2(sin, cos)[None])[0]
            return _mix(columns, local.transpose(1, 2, 0))
        if node in self.free:  # a constant rest rotation
            rest = self.h.rest[node, :3, :3]
            return _mix(columns, rest.T if inverse else rest)
        return columns

    def moved(self, columns, origin, node, sign):
        """``origin`` (3, F) plus (``sign`` 1) or minus (-1) ``columns`` times the node's local translation."""
        out = origin
        for k, length in self.offsets.get(node, ()):
            out = out + columns[k] * (sign * length)
        if node in self.slides:
            axis, amount = self.slides[node]
            along = sum(columns[k] * component for k, component in axis)
            out = out + along * (sign * amount)
        return out


_REST_PARTS = weakref.WeakKeyDictionary()


def _rest_parts(hierarchy):
    """(the FREE nodes, node -> [(axis, length)] of its constant local translation) of ``hierarchy``, found
    once per Hierarchy (it never changes; propagation asks on every call, each chunk of a long take)."""
    if hierarchy not in _REST_PARTS:
        rest = hierarchy.rest
        offsets = {}
        for node, k in zip(*np.nonzero(rest[:, :3, 3])):
            offsets.setdefault(int(node), []).append((int(k), float(rest[node, k, 3])))
        _REST_PARTS[hierarchy] = (frozenset(np.flatnonzero(hierarchy.type == NodeType.FREE).tolist()), offsets)
    return _REST_PARTS[hierarchy]


def _mix(columns, matrix):
    """The columns of (rotation given by ``columns``) times ``matrix``: (3, 3), or (3, 3, F) per frame."""
    return tuple(sum(columns[k] * matrix[k, j] for k in range(3)) for j in range(3))


def _propagate(hierarchy, values, root, wanted=None):
    """Per-node world rotations (as three (3, F) columns) and translations (3, F), held fixed at ``root``.

    Only what the ``wanted`` nodes (default: all) depend on is computed; a node whose local
    rotation (or translation) is the identity shares its neighbour's arrays.
    """
    frames = values.shape[0]
    n = len(hierarchy)
    key = (hierarchy.parent.tobytes(), None if root is None else int(root.node))
    place, turn = _needed(*key, None if wanted is None else tuple(int(i) for i in wanted))
    pose = _Pose(hierarchy, values, turn)
    world_r, world_t = [None] * n, [None] * n
    identity = tuple(np.broadcast_to(np.eye(3)[:, k, None], (3, frames)) for k in range(3))
    origin = np.broadcast_to(np.zeros((3, 1)), (3, frames))
    if root is not None:
        held = np.broadcast_to(np.asarray(root.world, dtype=float), (frames, 4, 4))
        world_r[root.node] = tuple(held[:, :3, k].T for k in range(3))
        world_t[root.node] = held[:, :3, 3].T
    for node, via, up in _plan(*key):
        if not place[node]:
            continue
        if via < 0:
            parent_r, parent_t = identity, origin
        else:
            parent_r, parent_t = world_r[via], world_t[via]
        if not up:
            if turn[node]:
                world_r[node] = pose.rotate(parent_r, node, inverse=False)
            world_t[node] = pose.moved(parent_r, parent_t, node, 1.0)
        else:
            world_r[node] = pose.rotate(parent_r, via, inverse=True)
            world_t[node] = pose.moved(world_r[node], parent_t, via, -1.0)
    return world_r, world_t


def forward_transforms(hierarchy: Hierarchy, values: ArrayLike,
                       root: MotionRoot | None = None) -> tuple[np.ndarray, np.ndarray]:
    """World rotations (F, N, 3, 3) and translations (F, N, 3) at ``values`` (F, D)."""
    values = pose_values(hierarchy, values)
    frames = values.shape[0]
    world_r, world_t = _propagate(hierarchy, values, root)
    rotation = np.empty((len(hierarchy), 3, 3, frames))  # node, column, row, frame
    for i, columns in enumerate(world_r):
        rotation[i] = columns
    return rotation.transpose(3, 0, 2, 1).copy(), _frames_first(world_t, range(len(hierarchy)), frames)


def forward(hierarchy: Hierarchy, values: ArrayLike, root: MotionRoot | None = None) -> np.ndarray:
    """World matrices (F, N, 4, 4) of every node at ``values`` (F, D), held at ``root``."""
    return _to_matrices(*forward_transforms(hierarchy, values, root))


CHUNK_FRAMES = 2048  # frames propagated at a time: a long take needs memory for its result only, and each
# chunk's arrays stay in the cache (8192 frames cost twice as much per frame as 1200)


def positions(hierarchy: Hierarchy, values: ArrayLike, nodes: Iterable[str | int] | None = None,
              root: MotionRoot | None = None) -> np.ndarray:
    """World positions (F, K, 3) of ``nodes`` (indices or names; default: every group's frame).

    Many frames are computed in chunks of :data:`CHUNK_FRAMES` (a root held per frame is cut alike),
    so the memory beyond the result stays that of one chunk's propagation.
    """
    if nodes is None:
        index = hierarchy.joint_frames
    else:
        index = np.array([hierarchy.index(n) for n in nodes], dtype=np.int64)
    values = pose_values(hierarchy, values)
    frames = values.shape[0]
    if frames <= CHUNK_FRAMES:
        return _frames_first(_propagate(hierarchy, values, root, index)[1], index, frames)
    out = np.empty((frames, len(index), 3))
    per_frame = root is not None and np.ndim(root.world) == 3
    for start in range(0, frames, CHUNK_FRAMES):
        part = slice(start, start + CHUNK_FRAMES)
        held = MotionRoot(root.node, root.world[part]) if per_frame else root
        out[part] = _frames_first(_propagate(hierarchy, values[part], held, index)[1], index,
                                  values[part].shape[0])
    return out


def _frames_first(translations, index, frames):
    """The (3, F) translations of the nodes ``index`` as one (F, K, 3) array."""
    out = np.empty((len(index), 3, frames))
    for k, i in enumerate(index):
        out[k] = translations[i]
    return out.transpose(2, 0, 1).copy()


def forward_with_root_changes(hierarchy: Hierarchy, values: ArrayLike, changes: Iterable[tuple[int, str | int]],
                              initial_root: MotionRoot | None = None) -> np.ndarray:
    """World matrices (F, N, 4, 4) where the motion root changes at given frames.

    ``changes`` is a list of ``(frame, node)``: from that frame on, ``node`` is held at
    the world transform it had at that frame under the previous root, so the pose stays
    continuous across every change while the propagation flow changes.
    """
    values = pose_values(hierarchy, values)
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
