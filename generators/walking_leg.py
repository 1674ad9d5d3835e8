"""Forward and inverse kinematics of one leg of the built-in humanoid, in closed form.

The leg is hip (flexion about -x, abduction about z, rotation about -y), knee (flexion
about x), ankle (flexion about -x, inversion about -z) and toe (flexion about x), with a
straight thigh and shank along -y: the humanoid's left leg. The right leg is its mirror
image through the pelvis's x = 0 plane, so it is solved as a left leg in mirrored
coordinates. The inverse puts the ankle exactly on a target and turns the foot to a target
orientation (hip rotation absorbs its yaw), which is how the walking generator plants feet.
"""

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from trackcore.errors import HierarchyError

MIRROR = np.diag([-1.0, 1.0, 1.0])
LEG_DOFS = ("hip.flexion", "hip.abduction", "hip.rotation", "knee.flexion", "ankle.flexion",
            "ankle.inversion", "toe.flexion")


def rx(angle):
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def ry(angle):
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rz(angle):
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


@dataclass(frozen=True)
class LegGeometry:
    """Segment lengths and foot points of the left leg (right legs use the mirror image)."""

    hip: np.ndarray  # hip joint in the pelvis frame
    thigh: float
    shank: float
    heel: np.ndarray  # in the foot (ankle) frame
    ball: np.ndarray  # the toe joint, in the foot frame
    tip: np.ndarray  # toe tip, in the toe frame

    @classmethod
    def of(cls, hierarchy):
        """Read the left leg of a humanoid-like hierarchy (names as in configs/figures/humanoid.toml)."""
        def offset(name):
            return np.array(hierarchy.node(name).offset, dtype=float)
        for name in ("l_hip", "l_knee", "l_ankle", "l_toe", "l_heel", "l_toe_tip"):
            hierarchy.index(name)
        knee, ankle = offset("l_knee"), offset("l_ankle")
        if np.abs(knee[[0, 2]]).max() > 1e-9 or np.abs(ankle[[0, 2]]).max() > 1e-9:
            raise HierarchyError(f"{hierarchy.name}: the walking generator needs straight thigh and shank")
        return cls(offset("l_hip"), -knee[1], -ankle[1], offset("l_heel"), offset("l_toe"), offset("l_toe_tip"))

    @property
    def reach(self):
        return self.thigh + self.shank


def foot_rotation(yaw, pitch):
    """A level foot turned by ``yaw`` about +Y and pitched toe-up by ``pitch``."""
    return ry(yaw) @ rx(-pitch)


def yaw_pitch(rotation):
    """Yaw about +Y and toe-up pitch of a foot's forward (+Z) axis."""
    forward = rotation[:, 2]
    return np.arctan2(forward[0], forward[2]), np.arctan2(forward[1], np.hypot(forward[0], forward[2]))


def _to_leg(side, pelvis_r, pelvis_p, point=None, rotation=None):
    """World point/rotation into the leg's (left-handed-mirrored for the right) pelvis frame."""
    m = MIRROR if side == "r" else np.eye(3)
    out_p = None if point is None else m @ (pelvis_r.T @ (point - pelvis_p))
    out_r = None if rotation is None else m @ pelvis_r.T @ rotation @ m
    return out_p, out_r


def _to_world(side, pelvis_r, pelvis_p, point=None, rotation=None):
    m = MIRROR if side == "r" else np.eye(3)
    out_p = None if point is None else pelvis_p + pelvis_r @ (m @ point)
    out_r = None if rotation is None else pelvis_r @ m @ rotation @ m
    return out_p, out_r


def forward(geom, side, pelvis_r, pelvis_p, angles):
    """World ankle, foot rotation, heel, ball and toe tip of a leg at ``angles`` (LEG_DOFS order)."""
    flexion, abduction, rotation, knee, ankle, inversion, toe = angles
    thigh_r = rx(-flexion) @ rz(abduction) @ ry(-rotation)
    shank_r = thigh_r @ rx(knee)
    knee_p = geom.hip + thigh_r @ np.array([0.0, -geom.thigh, 0.0])
    ankle_p = knee_p + shank_r @ np.array([0.0, -geom.shank, 0.0])
    foot_r = shank_r @ rx(-ankle) @ rz(-inversion)
    ball_p = ankle_p + foot_r @ geom.ball
    local = {"ankle": ankle_p, "heel": ankle_p + foot_r @ geom.heel, "ball": ball_p,
             "tip": ball_p + foot_r @ rx(toe) @ geom.tip}
    world = {name: _to_world(side, pelvis_r, pelvis_p, point=p)[0] for name, p in local.items()}
    world["foot"] = _to_world(side, pelvis_r, pelvis_p, rotation=foot_r)[1]
    return world


def inverse(geom, side, pelvis_r, pelvis_p, ankle_world, foot_world, toe=0.0, iterations=6):
    """Leg angles (LEG_DOFS order) putting the ankle on ``ankle_world`` and the foot at ``foot_world``.

    Returns (angles, reached): ``reached`` is False when the target was beyond the leg's
    reach and the ankle was put as close as the straight leg allows.
    """
    target, foot_r = _to_leg(side, pelvis_r, pelvis_p, ankle_world, foot_world)
    p = target - geom.hip
    distance = np.linalg.norm(p)
    low, high = abs(geom.thigh - geom.shank) + 1e-9, geom.reach - 1e-9
    reached = distance <= high
    distance = float(np.clip(distance, low, high))
    cos_knee = (distance ** 2 - geom.thigh ** 2 - geom.shank ** 2) / (2 * geom.thigh * geom.shank)
    knee = float(np.arccos(np.clip(cos_knee, -1.0, 1.0)))
    p = p / np.linalg.norm(p) * distance
    def solve(rotation):
        flexion, abduction = _aim(geom, p, knee, rotation)
        shank_r = rx(-flexion) @ rz(abduction) @ ry(-rotation) @ rx(knee)
        x_angle, z_angle, residual = Rotation.from_matrix(shank_r.T @ foot_r).as_euler("XZY")
        return np.array([flexion, abduction, rotation, knee, -x_angle, -z_angle, toe]), residual

    # hip rotation turns the foot about the leg: find the one leaving no yaw between foot and target
    before, before_residual = 0.0, solve(0.0)[1]
    rotation = -before_residual
    for _ in range(iterations):
        angles, residual = solve(rotation)
        if abs(residual) < 1e-12 or residual == before_residual:
            break
        rotation, before, before_residual = (
            rotation - residual * (rotation - before) / (residual - before_residual), rotation, residual)
    angles, _ = solve((rotation + np.pi) % (2 * np.pi) - np.pi)
    return angles, bool(reached)


def _aim(geom, p, knee, rotation):
    """Hip flexion and abduction pointing the (rotated, bent) leg at ``p``."""
    q0 = np.array([0.0, -geom.thigh - geom.shank * np.cos(knee), -geom.shank * np.sin(knee)])
    q = ry(-rotation) @ q0
    radius, delta = np.hypot(q[0], q[1]), np.arctan2(q[1], q[0])
    abduction = -delta - np.arccos(np.clip(p[0] / radius, -1.0, 1.0))
    abduction = (abduction + np.pi) % (2 * np.pi) - np.pi
    y = q[0] * np.sin(abduction) + q[1] * np.cos(abduction)
    flexion = np.arctan2(q[2], y) - np.arctan2(p[2], p[1])
    return float((flexion + np.pi) % (2 * np.pi) - np.pi), float(abduction)
