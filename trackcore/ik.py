"""Inverse kinematics: the pseudo-inverse solution with a secondary task in the null space.

One step is  dtheta = J+ dx + (I - J+ J) dz : the main task dx (effector displacements) is
solved by damped least squares, whose damping grows only near a singularity; the
projector onto the null space of J uses the exact pseudo-inverse, so the secondary task
dz (a joint-space preference) never disturbs the main one. Steps are norm-limited (the
small-movement hypothesis of the linearization) and keep the joints inside their limits.
"""

import math
from dataclasses import dataclass

import numpy as np
from scipy.linalg import lapack
from scipy.spatial.transform import Rotation

from trackcore.jacobian import Chain

_EPS = float(np.finfo(float).eps)


@dataclass(frozen=True)
class Damping:
    """Damped least squares near singularities, relative to the largest singular value.

    Below ``threshold * s_max`` the smallest singular value s gets the damping
    lambda^2 = (maximum * s_max)^2 * (1 - (s / (threshold * s_max))^2); above it, none.
    """

    threshold: float = 0.005
    maximum: float = 0.02


def _decompose(jacobian, damping):
    """Right singular vectors of the row space, and the damped inverse singular values."""
    if jacobian.size == 0:
        return np.zeros((jacobian.shape[0], 0)), np.zeros((0, jacobian.shape[1])), np.zeros(0)
    u, s, vt, info = lapack.dgesdd(jacobian, full_matrices=0)  # LAPACK directly: small matrices, many calls
    if info != 0:
        u, s, vt = np.linalg.svd(jacobian, full_matrices=False)
    if s.size == 0 or s[0] == 0.0:
        return u[:, :0], vt[:0], s[:0]
    largest, smallest = float(s[0]), float(s[-1])
    if smallest <= largest * max(jacobian.shape) * _EPS:
        rank = int(np.count_nonzero(s > largest * max(jacobian.shape) * _EPS))
        u, s, vt = u[:, :rank], s[:rank], vt[:rank]
        smallest = float(s[-1])
    edge = damping.threshold * largest
    if smallest >= edge:
        return u, vt, 1.0 / s
    lam2 = (damping.maximum * largest) ** 2 * (1.0 - (smallest / edge) ** 2)
    return u, vt, s / (s * s + lam2)


def inverses(jacobian, damping=Damping()):
    """The damped pseudo-inverse (D, M) of ``jacobian`` (M, D) and the exact null-space projector (D, D)."""
    u, vt, weights = _decompose(jacobian, damping)
    return (vt.T * weights) @ u.T, np.eye(jacobian.shape[1]) - vt.T @ vt


def pseudo_inverse_step(jacobian, dx, dz=None, damping=Damping()):
    """dtheta = J+ dx + (I - J+ J) dz, damped main task, exact projector."""
    u, vt, weights = _decompose(jacobian, damping)
    out = vt.T.dot(weights * u.T.dot(dx))
    if dz is not None:
        out = out + dz - vt.T.dot(vt.dot(dz))
    return out


def clip_norm(vector, limit):
    """``vector`` scaled down to norm ``limit`` when longer (None: unlimited)."""
    if limit is None:
        return vector
    norm = math.sqrt(float(vector.dot(vector)))
    return vector if norm <= limit else vector * (limit / norm)


def limited_step(jacobian, dx, dz, theta, limits, damping=Damping()):
    """A pseudo-inverse step that keeps ``theta + dtheta`` inside ``limits`` (D, 2).

    A joint that would leave its range is stopped on its bound, and the task is solved
    again with the remaining joints (a few rounds at most), so the others compensate.
    """
    step = pseudo_inverse_step(jacobian, dx, dz, damping)
    low, high = limits[:, 0], limits[:, 1]
    new = theta + step
    if (new >= low).all() and (new <= high).all():
        return step
    out = (new < low) | (new > high)
    free = np.ones(theta.size, dtype=bool)
    for _ in range(3):
        if not out.any():
            return step
        step[out] = np.clip(new[out], low[out], high[out]) - theta[out]
        free &= ~out
        fixed = ~free
        remaining = dx - jacobian[:, fixed] @ step[fixed]
        step[free] = pseudo_inverse_step(jacobian[:, free], remaining, None if dz is None else dz[free], damping)
        new = theta + step
        out = free & ((new < low) | (new > high))
    return np.clip(theta + step, low, high) - theta


def orientation_error(target, current):
    """The rotation vector (3,) turning ``current`` (3, 3) onto ``target`` (3, 3), in the world frame."""
    return Rotation.from_matrix(target @ current.T).as_rotvec()


@dataclass
class Solution:
    """What :func:`solve` found: chain values, remaining position error (norm), iterations used."""

    values: np.ndarray
    error: float
    iterations: int
    reached: bool
    orientation_error: float = 0.0


def solve(chain, positions, start, *, orientations=None, base=(None, None), tolerance=1e-6,
          angle_tolerance=1e-6, iterations=100, max_step=None, max_joint_step=1.0, secondary=None, damping=Damping()):
    """Iterate pseudo-inverse steps until every effector of ``chain`` reaches its target.

    ``positions`` (E, 3) are world targets of the chain's effectors (NaN rows are free);
    ``orientations`` (E, 3, 3) optional target rotations of the effector nodes (None rows
    free). ``start`` (D,) are the chain's values to start from, ``base`` the world
    rotation and translation the chain hangs from. ``max_step`` limits each Cartesian
    displacement (default: a quarter of the chain's length), ``max_joint_step`` the norm
    of each joint-space step (radians or lengths); ``secondary(theta) -> dz``
    gives a null-space preference.
    """
    positions = np.asarray(positions, dtype=float).reshape(-1, 3)
    wanted = ~np.isnan(positions).any(axis=1)
    targets, nodes = positions[wanted], chain.effector_nodes[wanted]
    oriented = [] if orientations is None else [i for i, r in enumerate(orientations) if r is not None]
    if max_step is None:
        max_step = 0.25 * float(np.linalg.norm(chain.offset, axis=1).sum()) or None
    theta = np.array(start, dtype=float)
    every = bool(wanted.all())
    for count in range(iterations + 1):
        pose = chain.pose(theta, *base)
        gap = targets - pose.origins[nodes]
        error = math.sqrt(float((gap * gap).sum(axis=1).max())) if gap.size else 0.0
        angle_error, rows, task = 0.0, [], []
        if oriented:
            linear, angular = chain.jacobian(pose, orientation=True)
            for i in oriented:
                turn = orientation_error(np.asarray(orientations[i]), pose.rotations[chain.effector_nodes[i]])
                angle_error = max(angle_error, float(np.linalg.norm(turn)))
                rows.append(angular[i])
                task.append(clip_norm(turn, 0.5))
        if (error <= tolerance and angle_error <= angle_tolerance) or count == iterations:
            break
        if not oriented:
            linear = chain.jacobian(pose)
        jacobian = (linear if every else linear[wanted]).reshape(-1, theta.size)
        dx = clip_norm(gap.reshape(-1), max_step)
        if rows:
            jacobian, dx = np.vstack([jacobian] + rows), np.concatenate([dx] + task)
        dz = None if secondary is None else secondary(theta)
        theta = theta + clip_norm(limited_step(jacobian, dx, dz, theta, chain.limits, damping), max_joint_step)
    reached = error <= tolerance and angle_error <= angle_tolerance
    return Solution(theta, error, count, reached, angle_error)


__all__ = ["Chain", "Damping", "Solution", "clip_norm", "inverses", "limited_step", "orientation_error",
           "pseudo_inverse_step", "solve"]
