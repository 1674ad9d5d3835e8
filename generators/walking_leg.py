"""Kinematics of one leg of the built-in humanoid, in closed form, and of a foot rolling on the floor.

The leg is hip (flexion about -x, abduction about z, rotation about -y), knee (flexion about
x), ankle (flexion about -x, inversion about -z) and toe (flexion about x), with a straight
thigh and shank along -y: the humanoid's left leg. The right leg is its mirror image through
the pelvis's x = 0 plane, so it is solved as a left leg in mirrored coordinates.

The walking generator moves its legs in vertical planes (:func:`planar`, :func:`rooted`), as
its plan does (:mod:`generators.walking_plan`), and holds a trailing foot by :func:`inverse`.
A segment's angle in such a plane is counted from straight down, forward positive; a foot's
pitch is its toe-up turn (the ankle's dorsiflexion adds to it).
"""

import math
from dataclasses import dataclass

import numpy as np

from trackcore.errors import HierarchyError

MIRROR = np.diag([-1.0, 1.0, 1.0])
LEG_DOFS = ("hip.flexion", "hip.abduction", "hip.rotation", "knee.flexion", "ankle.flexion",
            "ankle.inversion", "toe.flexion")
DOWN = np.array([0.0, -1.0, 0.0])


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
        """Read the left leg of a humanoid-like hierarchy (names as in the humanoid's figure file)."""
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

    def hip_of(self, side):
        return MIRROR @ self.hip if side == "r" else self.hip


def foot_rotation(yaw, pitch):
    """A level foot turned by ``yaw`` about +Y and pitched toe-up by ``pitch``."""
    return ry(yaw) @ rx(-pitch)


def yaw_pitch(rotation):
    """Yaw about +Y and toe-up pitch of a foot's forward (+Z) axis."""
    forward = rotation[:, 2]
    return np.arctan2(forward[0], forward[2]), np.arctan2(forward[1], np.hypot(forward[0], forward[2]))


def _local(side, pelvis_r, rotation):
    """A world rotation of a leg segment as the leg's own (left-handed-mirrored for the right) frame."""
    m = MIRROR if side == "r" else np.eye(3)
    return m @ pelvis_r.T @ rotation @ m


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
    m = MIRROR if side == "r" else np.eye(3)
    world = {name: pelvis_p + pelvis_r @ (m @ p) for name, p in local.items()}
    world["foot"] = pelvis_r @ m @ foot_r @ m
    return world


def _hip_angles(side, pelvis_r, thigh):
    """Hip flexion, abduction and rotation turning the thigh to the world rotation ``thigh``."""
    r = _local(side, pelvis_r, thigh)  # = rx(-flexion) rz(abduction) ry(-rotation)
    return -math.atan2(r[2, 1], r[1, 1]), math.asin(max(-1.0, min(1.0, -r[0, 1]))), -math.atan2(r[0, 2], r[0, 0])


def _ankle_angles(side, shank, foot):
    """Ankle flexion and inversion turning the foot to ``foot`` from the shank ``shank`` (world rotations)."""
    m = MIRROR if side == "r" else np.eye(3)
    r = m @ shank.T @ foot @ m  # = rx(-flexion) rz(-inversion)
    return -math.atan2(-r[1, 2], r[2, 2]), -math.atan2(-r[0, 1], r[0, 0])


def _frame(lateral, along):
    """The rotation of a segment whose x axis is ``lateral`` and which hangs along ``along``."""
    y = -along
    return np.column_stack([lateral, y, np.cross(lateral, y)])


def _plane(yaw, roll):
    """The rotation of a leg's plane: turned by ``yaw`` about +Y, then rolled by ``roll`` about its length."""
    return ry(yaw) @ rz(roll)


def twist(roll, pitch):
    """How far a level foot at ``pitch`` turns from its leg's plane rolled by ``roll``: the knee's axis,
    the plane's normal, must be square to the foot's length (the ankle turns the foot about it)."""
    return math.asin(max(-1.0, min(1.0, -math.tan(roll) * math.tan(pitch))))


def planar(side, pelvis_r, yaw, roll, thigh, shank, pitch, toe):
    """Leg angles (LEG_DOFS order) of a leg in plane coordinates: its thigh and shank at in-plane
    angles ``thigh`` and ``shank`` in the plane turned by ``yaw`` and rolled by ``roll`` (0: a
    vertical plane), its foot level across and pitched by ``pitch``."""
    plane = _plane(yaw, roll)
    thigh_r, shank_r = plane @ rx(-thigh), plane @ rx(-shank)
    flexion, abduction, rotation = _hip_angles(side, pelvis_r, thigh_r)
    ankle, inversion = _ankle_angles(side, shank_r, foot_rotation(yaw + twist(roll, pitch), pitch))
    return np.array([flexion, abduction, rotation, thigh - shank, ankle, inversion, toe])


def plane_coordinates(side, pelvis_r, angles):
    """The plane coordinates (see :func:`planar`) of a leg at ``angles`` whose foot is level across."""
    m = MIRROR if side == "r" else np.eye(3)
    flexion, abduction, rotation, knee, ankle, inversion, toe = angles
    thigh_r = pelvis_r @ m @ rx(-flexion) @ rz(abduction) @ ry(-rotation) @ m
    shank_r = thigh_r @ rx(knee)
    foot_r = shank_r @ m @ rx(-ankle) @ rz(-inversion) @ m
    lateral = thigh_r[:, 0]
    yaw, roll = math.atan2(-lateral[2], lateral[0]), math.asin(max(-1.0, min(1.0, lateral[1])))
    plane = _plane(yaw, roll)

    def in_plane(rotation):
        along = plane.T @ (rotation @ DOWN)
        return math.atan2(along[2], -along[1])

    return np.array([yaw, roll, in_plane(thigh_r), in_plane(shank_r), float(yaw_pitch(foot_r)[1]), toe])


def rooted(geom, side, pelvis_r, footprint, foot_yaw, roll, thigh, shank, pitch, toe):
    """A leg in plane coordinates (see :func:`planar`) whose foot, turned by ``foot_yaw``, rolls on
    ``footprint`` (its heel's place on the floor): about the heel while ``pitch`` > 0, else about
    the toe tip. Returns the leg angles, the pelvis position that puts the leg there (the body over
    its foot), and the plane's yaw."""
    yaw = foot_yaw - twist(roll, pitch)
    plane = _plane(yaw, roll)
    foot_r = foot_rotation(foot_yaw, pitch)
    m = MIRROR if side == "r" else np.eye(3)
    if pitch >= 0:
        ankle = footprint - foot_r @ (m @ geom.heel)
    else:
        ankle = footprint + sole(geom, foot_yaw) - foot_r @ (m @ (geom.ball + rx(toe) @ geom.tip))
    hip = ankle - plane @ rx(-shank) @ DOWN * geom.shank - plane @ rx(-thigh) @ DOWN * geom.thigh
    pelvis = hip - pelvis_r @ geom.hip_of(side)
    return planar(side, pelvis_r, yaw, roll, thigh, shank, pitch, toe), pelvis, yaw


def inverse(geom, side, pelvis_r, pelvis_p, ankle_world, foot_world, toe=0.0):
    """Leg angles (LEG_DOFS order) putting the ankle on ``ankle_world`` and the foot at ``foot_world``.

    The knee axis is the one square to both the leg's line and the foot's length (the ankle turns
    the foot about it, then about the foot's length), the one of its two senses nearer the
    pelvis's left, so the solution is direct. Returns (angles,
    reached): ``reached`` is False when the target was beyond reach and the leg was put straight
    toward it.
    """
    hip = pelvis_p + pelvis_r @ geom.hip_of(side)
    line = ankle_world - hip
    distance = float(np.linalg.norm(line))
    low, high = abs(geom.thigh - geom.shank) + 1e-9, geom.reach - 1e-9
    reached = distance <= high
    down = line / distance
    distance = min(max(distance, low), high)
    lateral = np.cross(foot_world[:, 2], down)
    lateral *= math.copysign(1.0 / np.linalg.norm(lateral), np.dot(lateral, pelvis_r[:, 0]))
    ahead = np.cross(down, lateral)
    cos_thigh = (geom.thigh ** 2 + distance ** 2 - geom.shank ** 2) / (2 * geom.thigh * distance)
    angle = math.acos(max(-1.0, min(1.0, cos_thigh)))
    thigh_dir = math.cos(angle) * down + math.sin(angle) * ahead
    shank_dir = hip + down * distance - (hip + thigh_dir * geom.thigh)
    shank_dir /= np.linalg.norm(shank_dir)
    thigh_r, shank_r = _frame(lateral, thigh_dir), _frame(lateral, shank_dir)
    flexion, abduction, rotation = _hip_angles(side, pelvis_r, thigh_r)
    knee = math.atan2(np.dot(np.cross(thigh_dir, shank_dir), lateral), np.dot(thigh_dir, shank_dir))
    ankle, inversion = _ankle_angles(side, shank_r, foot_world)
    return np.array([flexion, abduction, rotation, knee, ankle, inversion, toe]), bool(reached)


TOE_SHARE = 0.8  # how much of a foot's roll onto its toes the toe takes (the rest tips the toe down)


def toe_roll(pitch, limit):
    """Toe flexion of a foot on its toes at ``pitch`` (< 0, scalar or array): the toe takes most of the
    roll, ever less as it nears ``limit``, so the foot rests on its toe tip; 0 on the heel."""
    return np.where(pitch < 0, TOE_SHARE * limit * np.tanh(np.minimum(pitch, 0.0) / limit), 0.0)


def softplus(x, width):
    """A smooth max(x, 0): width log(1 + exp(x / width))."""
    return width * np.logaddexp(0.0, np.asarray(x) / width)


def toe_swing(pitch, limit, width=math.radians(3)):
    """Toe flexion of a swinging foot at ``pitch``: as :func:`toe_roll`, the toes kept up as the foot
    points down (they clear the floor), but smooth through flat (a softplus of ``width``)."""
    return -TOE_SHARE * limit * np.tanh(softplus(-pitch, width) / limit)


def flat_pass(pitch, width):
    """The pitch of a stance foot whose leg would roll it to ``pitch``: the same, except that it
    comes to rest as it passes flat, p (1 - exp(-(p / width)^2)), so the pivot passes from heel
    to toe tip at rest (the ankle takes the difference, at most 0.43 ``width``)."""
    return pitch * (1.0 - np.exp(-(pitch / width) ** 2))


def flat_pass_inverse(pitch, width):
    """The leg's pitch that :func:`flat_pass` turns into ``pitch``."""
    leg_pitch = float(pitch)
    for _ in range(60):
        gap = float(flat_pass(leg_pitch, width)) - pitch
        if abs(gap) < 1e-13:
            break
        x = leg_pitch / width
        slope = 1.0 - math.exp(-x * x) * (1.0 - 2.0 * x * x)
        leg_pitch -= gap / max(slope, 1e-3)
    return leg_pitch


def sole(geom, yaw):
    """Heel-to-toe-tip vector of a flat foot turned by ``yaw``: where its tip rests from its heel."""
    return foot_rotation(yaw, 0.0) @ (geom.ball + geom.tip - geom.heel)
