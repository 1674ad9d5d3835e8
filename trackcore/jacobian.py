"""Compact kinematic chains and their analytic Jacobian, for the per-step math of IK.

A :class:`Chain` copies, once, the few nodes from a root node down to one or more end
effectors into small arrays, so an IK step costs a short loop of 4x4 products instead
of a forward pass over the whole figure. The chain hangs from a *base* transform (the
world transform of the root's parent), given by the caller for each frame.
"""

from dataclasses import dataclass

import numpy as np

from trackcore.errors import HierarchyError
from trackcore.hierarchy import NodeType
from trackcore.rotations import cardinal_axes, rodrigues_terms

_NEUTRAL, _ROTATIONAL, _TRANSLATIONAL, _FIXED_ROTATION = 0, 1, 2, 3
_IDENTITY4 = np.eye(4)
_IDENTITY4.flags.writeable = False
_NEXT, _AFTER = np.array([1, 2, 0]), np.array([2, 0, 1])  # row k of a x b is a[k+1] b[k+2] - a[k+2] b[k+1]


class Chain:
    """The nodes from ``root`` to each of ``effectors`` (names or indices) of a hierarchy.

    ``dofs`` are the hierarchy's value columns driven by the chain, in chain order; a
    pose is a vector of those values. ``limits`` (D, 2) are theirs. ``base`` is the node
    index of the root's parent (-1 when the root is a top-level node).
    """

    def __init__(self, hierarchy, root, effectors):
        h = hierarchy
        self.hierarchy = h
        self.root = h.index(root)
        self.effectors = [h.index(e) for e in effectors]
        if not self.effectors:
            raise HierarchyError("a chain needs at least one end effector")
        paths = [h.chain(self.root, e) for e in self.effectors]
        self.nodes = np.array(sorted(set().union(*paths)), dtype=np.int64)
        local = {int(n): i for i, n in enumerate(self.nodes)}
        self.parent = np.array([local.get(int(h.parent[n]), -1) for n in self.nodes], dtype=np.int64)
        self.parent[0] = -1
        self.offset = h.rest[self.nodes, :3, 3].copy()
        self.axis = h.axis[self.nodes].copy()
        self.rest_rotation = h.rest[self.nodes, :3, :3].copy()
        self.kind = np.full(self.nodes.size, _NEUTRAL, dtype=np.int8)
        joint = h.dof_of_node[self.nodes] >= 0
        self.kind[joint & ~h.translational[self.nodes]] = _ROTATIONAL
        self.kind[joint & h.translational[self.nodes]] = _TRANSLATIONAL
        self.kind[h.type[self.nodes] == int(NodeType.FREE)] = _FIXED_ROTATION
        self.joint_nodes = np.nonzero(joint)[0]
        self.dofs = h.dof_of_node[self.nodes[self.joint_nodes]].copy()
        self.limits = h.limits[self.dofs].copy()
        self.effector_nodes = np.array([local[e] for e in self.effectors], dtype=np.int64)
        self.base = int(h.parent[self.root])
        on_path = [set(path) for path in paths]
        self.moves = np.array([[int(self.nodes[j]) in nodes for j in self.joint_nodes] for nodes in on_path])
        self.rotational = self.kind[self.joint_nodes] == _ROTATIONAL
        self._all_rotational = bool(self.rotational.all())
        self._all_move = bool(self.moves.all())
        self._prepare_local_matrices()

    def _prepare_local_matrices(self):
        """Constant parts of the local matrices, and where each joint's value goes in them."""
        rotational = np.nonzero(self.kind == _ROTATIONAL)[0]
        sliding = np.nonzero(self.kind == _TRANSLATIONAL)[0]
        joint_of_node = np.full(self.nodes.size, -1, dtype=np.int64)
        joint_of_node[self.joint_nodes] = np.arange(self.joint_nodes.size)
        self._rotational_nodes, self._rotational_dofs = rotational, joint_of_node[rotational]
        self._sliding_nodes, self._sliding_dofs = sliding, joint_of_node[sliding]
        axes = self.axis[rotational]
        self._outer, self._across, self._cross = (term.reshape(-1, 9) for term in rodrigues_terms(axes))
        self._elementary = _elementary_entries(rotational, axes)
        joint_axes = self.axis[self.joint_nodes]
        self._joint_axes = joint_axes[:, :, None]
        cardinal, column, sign = cardinal_axes(joint_axes)
        self._cardinal = (column, sign) if cardinal.all() else None  # world axis = a signed column
        self._rest = np.tile(np.eye(4), (self.nodes.size, 1, 1))
        self._rest[:, :3, 3] = self.offset
        fixed = self.kind == _FIXED_ROTATION
        self._rest[fixed, :3, :3] = self.rest_rotation[fixed]
        self._steps = [(i, int(self.parent[i])) for i in range(self.nodes.size)]

    @property
    def size(self):
        """The number of DOFs of the chain."""
        return self.dofs.size

    def base_transforms(self, world_rotations, world_translations):
        """The base (F, 3, 3), (F, 3) from a figure's world transforms (F, N, 3, 3), (F, N, 3)."""
        frames = world_rotations.shape[0]
        if self.base < 0:
            return np.broadcast_to(np.eye(3), (frames, 3, 3)), np.zeros((frames, 3))
        return world_rotations[:, self.base], world_translations[:, self.base]

    def pose(self, theta, base_rotation=None, base_translation=None):
        """The chain's world frames at values ``theta`` (D,), hanging from the base transform."""
        local = self._local_matrices(np.asarray(theta, dtype=float))
        base = _IDENTITY4
        if base_rotation is not None or base_translation is not None:
            base = np.eye(4)
            if base_rotation is not None:
                base[:3, :3] = base_rotation
            if base_translation is not None:
                base[:3, 3] = base_translation
        world = [None] * self.nodes.size
        for i, parent in self._steps:
            world[i] = (base if parent < 0 else world[parent]).dot(local[i])
        world = np.array(world)
        rotations = world[:, :3, :3]
        if self._cardinal is not None:
            column, sign = self._cardinal
            axes = rotations[self.joint_nodes, :, column].T * sign
        else:
            axes = np.matmul(rotations[self.joint_nodes], self._joint_axes)[:, :, 0].T
        return ChainPose(rotations, world[:, :3, 3], axes)

    def _local_matrices(self, theta):
        """Local 4x4 matrices (n, 4, 4): offset, then the joint's rotation or translation."""
        local = self._rest.copy()
        angles = theta[self._rotational_dofs]
        if self._elementary is not None:  # rotations about +-x, y or z: four entries each
            cos_at, sin_at, minus_sin_at, sign = self._elementary
            flat = local.reshape(-1)
            cos, sin = np.cos(angles), np.sin(angles) * sign
            flat[cos_at] = np.repeat(cos, 2)
            flat[sin_at] = sin
            flat[minus_sin_at] = -sin
        else:  # Rodrigues: R = a a^T + cos (I - a a^T) + sin [a]x
            turns = self._outer + np.cos(angles)[:, None] * self._across + np.sin(angles)[:, None] * self._cross
            local[self._rotational_nodes, :3, :3] = turns.reshape(-1, 3, 3)
        if self._sliding_nodes.size:
            local[self._sliding_nodes, :3, 3] += theta[self._sliding_dofs, None] * self.axis[self._sliding_nodes]
        return local

    def effector_positions(self, pose):
        """World positions (E, 3) of the effectors."""
        return pose.origins[self.effector_nodes]

    def effector_rotations(self, pose):
        """World rotations (E, 3, 3) of the effector nodes."""
        return pose.rotations[self.effector_nodes]

    def jacobian(self, pose, orientation=False):
        """d(effector position)/d(theta) (E, 3, D); with ``orientation``, also d(angular)/d(theta) (E, 3, D).

        A rotational joint about world axis w at o moves a point p by w x (p - o) and turns
        it by w; a translational joint moves it along w and does not turn it.
        """
        axes = pose.axes
        origins = pose.origins
        lever = origins[self.effector_nodes][:, :, None] - origins[self.joint_nodes].T
        linear = axes[_NEXT] * lever[:, _AFTER] - axes[_AFTER] * lever[:, _NEXT]
        if not self._all_rotational:
            linear[:, :, ~self.rotational] = axes[:, ~self.rotational]
        if not self._all_move:
            linear *= self.moves[:, None, :]
        if not orientation:
            return linear
        angular = np.where(self.rotational, axes, 0.0)[None] * self.moves[:, None, :]
        return linear, angular


    def frame_jacobians(self, world_rotations, world_translations):
        """d(effector position)/d(theta) (F, E, 3, D) at every frame of a figure's world transforms
        (F, N, 3, 3), (F, N, 3), as :meth:`jacobian` gives it for one pose."""
        joints = self.nodes[self.joint_nodes]
        axes = np.einsum("fdij,dj->fdi", world_rotations[:, joints], self.axis[self.joint_nodes])
        lever = world_translations[:, self.effectors][:, :, None] - world_translations[:, joints][:, None]
        linear = np.where(self.rotational[:, None], np.cross(axes[:, None], lever), axes[:, None])
        return np.swapaxes(linear * self.moves[None, :, :, None], 2, 3)


def _elementary_entries(nodes, axes):
    """Flat indices into (n, 4, 4) of the cos, sin and -sin entries of rotations about cardinal axes
    (with each axis' sign), or None when an axis is not cardinal."""
    cardinal, which, sign = cardinal_axes(axes)
    if nodes.size == 0 or not cardinal.all():
        return None
    b, c = (which + 1) % 3, (which + 2) % 3
    base = nodes * 16
    cos_at = np.stack([base + 4 * b + b, base + 4 * c + c], axis=1).reshape(-1)
    return cos_at, base + 4 * c + b, base + 4 * b + c, sign


@dataclass
class ChainPose:
    """A chain's world frames: node rotations (n, 3, 3), origins (n, 3), joint axes (3, D)."""

    rotations: np.ndarray
    origins: np.ndarray
    axes: np.ndarray
