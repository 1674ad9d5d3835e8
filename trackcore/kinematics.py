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
def _plan_arrays(parent_key, root):
    """The steps of :func:`_plan` as three arrays: nodes, vias and whether each steps up."""
    steps = _plan(parent_key, root)
    return (np.array([s[0] for s in steps], dtype=np.int64), np.array([s[1] for s in steps], dtype=np.int64),
            np.array([s[2] for s in steps], dtype=bool))


@functools.lru_cache(maxsize=256)
def _needed(parent_key, root, wanted):
    """Which nodes the ``wanted`` ones (a tuple, or None for all) need placed, and which turned:
    (world translations to compute, world rotations to compute), as masks over the nodes."""
    n = len(parent_key) // 8
    if wanted is None:
        return np.ones(n, dtype=bool), np.ones(n, dtype=bool)
    place, turn = [False] * n, [False] * n
    for node in wanted:
        place[node] = True
    for node, via, up in reversed(_plan(parent_key, root)):
        if place[node]:
            turn[node] |= up  # a step up places the parent through its own rotation
            if via >= 0:
                place[via] = turn[via] = True
    return np.array(place), np.array(turn)


KEEP, AXIS, MATRIX, HELD = 0, 1, 2, -1  # how a part of a stage turns (see _Part)


class _Part:
    """Nodes of one stage placed alike: by the same kind of local rotation, in one direction.

    ``kind`` is KEEP (no rotation, or one nobody needs), AXIS (about a signed x, y or z: ``axis``;
    ``trig`` its rows of the plan's cosines and sines), MATRIX (about any other axis, or a FREE node's
    rest rotation) or HELD (the motion root, its world given). The nodes are placed through their own
    local transforms or, on a step ``up`` (child to parent), through the child's, inverted; ``sources``
    are the positions in the previous stage they are placed from (a slice when a run; None: the world);
    ``offsets`` the (axis, lengths) of their constant translations, ``slides`` those along DOF axes.
    """

    def __init__(self, nodes, up, kind, sources, offsets, slides):
        self.nodes, self.up, self.kind, self.size = nodes, up, kind, nodes.size
        self.sources, self.offsets, self.slides = sources, offsets, slides

    def turning_about(self, h, local):
        """Its MATRIX rotations: FREE nodes' rest rotations, JOINTs' rotations about their axes."""
        self.rest = np.where(h.type[local, None, None] == NodeType.FREE, h.rest[local, :3, :3], np.eye(3))
        self.turning = np.flatnonzero(h.dof_of_node[local] >= 0)
        self.columns = h.dof_of_node[local[self.turning]]
        self.axes = h.axis[local[self.turning]]


class _Plan:
    """How to propagate a hierarchy from a motion root (or the world) to the wanted nodes: ``stages``, each
    a list of :class:`_Part` placed from the previous stage's arrays; ``stage`` and ``position`` of each
    node (-1 when not placed); the DOF columns and axis signs of every AXIS part's rows of cosines and
    sines (``trig_columns``, ``trig_signs``), computed for a whole chunk of frames at once."""

    def __init__(self, h, root, wanted):
        key = (h.parent.tobytes(), root)
        place, turn = _needed(*key, wanted)
        node, via, up = _plan_arrays(*key)
        placed = place[node]
        node, via, up = node[placed], via[placed], up[placed]
        if root is not None:
            node, via, up = np.append(node, root), np.append(via, -1), np.append(up, False)
        self.stage = np.full(len(h), -1, dtype=np.int64)
        if root is not None:
            self.stage[root] = 0
        stage = self.stage
        for i, j in zip(node.tolist(), via.tolist()):  # breadth first: a node's via is placed before it
            stage[i] = 0 if j < 0 else stage[j] + 1
        local = np.where(up, via, node)
        rotational = (h.type[local] == NodeType.JOINT) & ~h.translational[local]
        kind = np.where(rotational & h.cardinal[local], AXIS,
                        np.where(rotational | (h.type[local] == NodeType.FREE), MATRIX, KEEP))
        kind = np.where(turn[node], kind, KEEP)
        if root is not None:
            kind[-1] = HELD
        axis = np.where(kind == AXIS, h.axis_index[local], 0)
        order = np.lexsort((axis, kind, up, stage[node]))
        node, via, up, local, kind, axis = (a[order] for a in (node, via, up, local, kind, axis))
        stages_of = stage[node]
        first = np.searchsorted(stages_of, np.arange(stages_of[-1] + 2 if node.size else 1))
        self.position = np.full(len(h), -1, dtype=np.int64)
        self.position[node] = np.arange(node.size) - first[stages_of]
        self.stages = [[] for _ in range(len(first) - 1)]
        self.picks = None  # filled by _collect
        cut = np.flatnonzero(np.diff(stages_of) | np.diff(up) | np.diff(kind) | np.diff(axis)) + 1
        starts = np.concatenate(([0], cut)) if node.size else np.zeros(0, dtype=np.int64)
        ends = np.append(starts[1:], node.size)
        # what each part needs, found for all at once: every node's sources, constant and sliding translations
        source = np.where(via >= 0, self.position[via], -1)
        run = np.concatenate(([0], np.cumsum(np.diff(source) != 1)))  # one number per run of sources
        rest = h.rest[local, :3, 3]
        sliding = h.translational[local]
        slide_axes = np.where(sliding[:, None], h.axis[local], 0.0)
        slide_dofs = np.where(sliding, h.dof_of_node[local], 0)
        moves = np.logical_or.reduceat(rest != 0, starts).tolist() if starts.size else []
        slides = np.logical_or.reduceat(slide_axes != 0, starts).tolist() if starts.size else []
        trig, count = [], 0
        for p, (a, b) in enumerate(zip(starts.tolist(), ends.tolist())):
            if source[a] < 0:
                sources = None
            elif run[b - 1] == run[a]:
                sources = slice(int(source[a]), int(source[a]) + b - a)
            else:
                sources = source[a:b]
            part = _Part(node[a:b], bool(up[a]), int(kind[a]), sources,
                         [(k, rest[a:b, k, None]) for k in range(3) if moves[p][k]],
                         ([(k, slide_axes[a:b, k, None]) for k in range(3) if slides[p][k]], slide_dofs[a:b])
                         if any(slides[p]) else None)
            if part.kind == AXIS:
                part.axis, part.trig = int(axis[a]), slice(count, count + b - a)
                trig.append(local[a:b])
                count += b - a
            elif part.kind == MATRIX:
                part.turning_about(h, local[a:b])
            self.stages[stages_of[a]].append(part)
        trig = np.concatenate(trig) if trig else np.zeros(0, dtype=np.int64)
        self.trig_columns, self.trig_signs = h.dof_of_node[trig], h.axis_sign[trig, None]


_PLANS = weakref.WeakKeyDictionary()  # Hierarchy -> its propagation plans (a Hierarchy never changes)
_PLANS_KEPT = 64  # plans kept per hierarchy


def _planned(hierarchy, root, wanted):
    """The :class:`_Plan` of ``hierarchy`` from ``root`` (a node index or None) for the ``wanted`` nodes
    (a tuple, or None for all), made once."""
    cache = _PLANS.setdefault(hierarchy, {})
    if (root, wanted) not in cache:
        if len(cache) >= _PLANS_KEPT:  # the oldest goes: a caller asking for ever new sets of nodes
            del cache[next(iter(cache))]
        cache[root, wanted] = _Plan(hierarchy, root, wanted)
    return cache[root, wanted]


def _propagate(hierarchy, values, root, wanted=None):
    """World rotations and translations, stage by stage, held fixed at ``root``: yields each stage's
    (nodes, rotation columns, translations), the columns three (3, n, F) arrays (column k of the n nodes'
    rotations, frames last) and the translations (3, n, F).

    Only what the ``wanted`` nodes (default: all) depend on is computed; a stage's arrays are shared with
    the previous one's where its nodes' local rotation (or translation) is the identity.
    """
    frames = values.shape[0]
    plan = _planned(hierarchy, None if root is None else int(root.node), wanted)
    rows = values.T  # one row per DOF
    cos, sin = _cos_sin(rows[plan.trig_columns], plan.trig_signs)
    previous = None
    for parts in plan.stages:
        done = [_place(part, previous, rows, cos, sin, root, frames) for part in parts]
        if len(done) == 1:
            (columns, translations), nodes = done[0], parts[0].nodes
        else:
            columns = tuple(np.concatenate([d[0][k] for d in done], axis=1) for k in range(3))
            translations = np.concatenate([d[1] for d in done], axis=1)
            nodes = np.concatenate([part.nodes for part in parts])
        yield nodes, columns, translations
        previous = columns, translations


_AXES = tuple(np.eye(3)[:, k, None, None] for k in range(3))  # the world's rotation columns


def _place(part, previous, rows, cos, sin, root, frames):
    """The rotation columns and translations of one part of a stage, from the previous stage's."""
    if part.kind == HELD:
        held = np.broadcast_to(np.asarray(root.world, dtype=float), (frames, 4, 4))
        return tuple(held[:, :3, k].T[:, None] for k in range(3)), held[:, :3, 3].T[:, None]
    if part.sources is None:  # from the world
        parent = tuple(np.broadcast_to(_AXES[k], (3, part.size, frames)) for k in range(3))
        origin = np.broadcast_to(0.0, (3, part.size, frames))
    else:
        columns, sources = previous[0], part.sources
        parent = (columns[0][:, sources], columns[1][:, sources], columns[2][:, sources])
        origin = previous[1][:, sources]
    if not part.up:
        return _rotated(part, parent, rows, cos, sin, False), _moved(part, parent, origin, rows, 1.0)
    columns = _rotated(part, parent, rows, cos, sin, True)
    return columns, _moved(part, columns, origin, rows, -1.0)


def _rotated(part, columns, rows, cos, sin, inverse):
    """``columns`` times each node's local rotation (or its inverse): the same arrays when identity."""
    if part.kind == AXIS:
        cos, sin = cos[part.trig], sin[part.trig]
        if inverse:
            sin = -sin
        a = part.axis
        b, c = (a + 1) % 3, (a + 2) % 3
        out = list(columns)
        term = np.multiply(columns[c], sin)
        out[b] = np.multiply(columns[b], cos)
        out[b] += term
        np.multiply(columns[b], sin, out=term)
        out[c] = np.multiply(columns[c], cos)
        out[c] -= term
        return tuple(out)
    if part.kind == MATRIX:
        local = np.broadcast_to(part.rest[:, None], (part.size, rows.shape[1], 3, 3)).copy()
        if part.turning.size:
            local[part.turning] = axis_rotations(part.axes, rows[part.columns])
        if inverse:
            local = np.swapaxes(local, -1, -2)
        return tuple(sum(columns[k] * local[:, :, k, j] for k in range(3)) for j in range(3))
    return columns


def _cos_sin(angles, signs):
    """cos and ``signs`` times sin of ``angles`` (n, F), from the tangent of their halves:
    cos = 2 / (1 + t^2) - 1, sin = 2 t / (1 + t^2), within a few units of 1e-16 of np.cos and np.sin.

    numpy's tangent is vectorized and its sine and cosine are not: this is a quarter of their time,
    the larger part of forward kinematics on a BVH skeleton before.
    """
    t = np.tan(angles * 0.5)
    q = t * t
    q += 1.0
    np.divide(2.0, q, out=q)
    t *= q
    q -= 1.0
    if (signs < 0).any():
        t *= signs
    return q, t


def _moved(part, columns, origin, rows, sign):
    """``origin`` (3, n, F) plus (``sign`` 1) or minus (-1) ``columns`` times each local translation."""
    terms = [(columns[k], sign * length) for k, length in part.offsets]
    if part.slides is not None:
        axes, dofs = part.slides
        amount = rows[dofs] * sign
        terms += [(columns[k], component * amount) for k, component in axes]
    if not terms:
        return origin
    out = np.add(origin, np.multiply(*terms[0]))
    term = np.empty_like(out) if len(terms) > 1 else None
    for factors in terms[1:]:
        out += np.multiply(*factors, out=term)
    return out


def forward_transforms(hierarchy: Hierarchy, values: ArrayLike,
                       root: MotionRoot | None = None) -> tuple[np.ndarray, np.ndarray]:
    """World rotations (F, N, 3, 3) and translations (F, N, 3) at ``values`` (F, D)."""
    values = pose_values(hierarchy, values)
    frames = values.shape[0]
    rotation = np.empty((len(hierarchy), 3, 3, frames))  # node, column, row, frame
    translation = np.empty((len(hierarchy), 3, frames))
    for nodes, columns, translations in _propagate(hierarchy, values, root):
        for k in range(3):
            rotation[nodes, k] = columns[k].transpose(1, 0, 2)
        translation[nodes] = translations.transpose(1, 0, 2)
    return rotation.transpose(3, 0, 2, 1).copy(), translation.transpose(2, 0, 1).copy()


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
    wanted = tuple(index.tolist())
    out = np.empty((frames, len(index), 3))
    per_frame = root is not None and np.ndim(root.world) == 3
    for start in range(0, max(frames, 1), CHUNK_FRAMES):
        part = slice(start, start + CHUNK_FRAMES)
        held = MotionRoot(root.node, root.world[part]) if per_frame else root
        _collect(_propagate(hierarchy, values[part], held, wanted), hierarchy, held, wanted, out[part])
    return out


def _collect(stages, hierarchy, root, wanted, out):
    """Fill ``out`` (F, K, 3) with the translations of the ``wanted`` nodes as the stages yield them (each
    chunk of a long take into its own frames: no transposing copy of the whole result after)."""
    plan = _planned(hierarchy, None if root is None else int(root.node), wanted)
    if plan.picks is None:  # per stage, (columns of the result, positions in the stage) of the wanted nodes
        index = np.array(wanted, dtype=np.int64)
        stage = plan.stage[index]
        plan.picks = {int(s): (np.flatnonzero(stage == s), plan.position[index[stage == s]])
                      for s in np.unique(stage)}
    for s, (_, _, translations) in enumerate(stages):
        if s in plan.picks:
            columns, positions = plan.picks[s]
            out[:, columns] = translations[:, positions].transpose(2, 1, 0)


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
