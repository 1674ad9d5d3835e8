"""Measures of a walk on its output (DOF values per frame): how its feet hold, how smooth it is,
how far its legs are from the model's.

Shared by the tests and ``benchmarks/bench_walking.py``; every figure in docs/generators.md
comes from these functions.
"""

import numpy as np

from trackcore.kinematics import forward, positions

FLOOR_BAND = 1e-3  # m: a heel or toe tip this near the floor is on it
FEET = ("r_heel", "r_toe_tip", "l_heel", "l_toe_tip")
JOINTS = ("hip", "knee", "ankle")


def supports(figure, values, side="r"):
    """Frames [start, end) of each support phase of one foot (its heel or toe tip on the floor),
    and the heel's and toe tip's positions (F, 2, 3)."""
    feet = positions(figure, values, [f"{side}_heel", f"{side}_toe_tip"])
    down = feet[:, :, 1].min(axis=1) < FLOOR_BAND
    starts = np.flatnonzero(down[1:] & ~down[:-1]) + 1
    ends = np.flatnonzero(~down[1:] & down[:-1]) + 1
    return [(s, ends[ends > s][0]) for s in starts if np.any(ends > s)], feet


def slip_per_support(figure, values, side):
    """For each complete support phase, how far the heel and the toe tip slid while on the floor (m)."""
    phases, feet = supports(figure, values, side)
    slips = []
    for start, end in phases:
        worst = 0.0
        for k in range(2):
            down = feet[start:end, k, 1] < FLOOR_BAND
            if down.any():
                points = feet[start:end, k][down][:, [0, 2]]
                worst = max(worst, float(np.linalg.norm(points - points[0], axis=1).max()))
        slips.append(worst)
    return slips


def lowest_foot(figure, values):
    """The lowest height any heel or toe tip reaches (m; negative: below the floor)."""
    return float(positions(figure, values, FEET)[:, :, 1].min())


def largest_velocity_jump(times, values):
    """The largest change of any DOF's sampled velocity between two frames (rad/s, m/s)."""
    velocities = np.gradient(values, times, axis=0)
    return float(np.abs(np.diff(velocities, axis=0)).max())


def sagittal_angles(figure, values, side):
    """Hip, knee and ankle flexion of one leg (F, 3) in degrees, measured from joint positions:
    the thigh, shank and foot (ankle to toe joint) projected on the pelvis's sagittal plane,
    their angles counted from straight down, forward positive; the hip is the thigh's, the knee
    the thigh's less the shank's, the ankle the foot's less the shank's, less its value at rest."""
    names = [f"{side}_{joint}" for joint in ("hip", "knee", "ankle", "toe")]
    world = forward(figure, np.atleast_2d(values))
    pelvis = world[:, figure.index("pelvis.list"), :3, :3]
    at = world[:, [figure.index(n) for n in names]][..., :3, 3]
    down, ahead = -pelvis[:, :, 1], pelvis[:, :, 2]

    def angle(a, b):
        v = at[:, b] - at[:, a]
        return np.arctan2(np.einsum("fi,fi->f", v, ahead), np.einsum("fi,fi->f", v, down))

    thigh, shank, foot = angle(0, 1), angle(1, 2), angle(2, 3)
    rest = positions(figure, np.zeros((1, len(figure.dofs))), names[2:])[0]
    foot_rest = np.arctan2(rest[1, 2] - rest[0, 2], rest[0, 1] - rest[1, 1])
    return np.degrees(np.stack([thigh, thigh - shank, foot - shank - foot_rest], axis=1))


def difference_from_model(figure, values, model_values):
    """Per joint (hip, knee, ankle), the RMS and the largest difference (degrees) of both legs'
    sagittal angles from those of the same walk with the model's curves as they are."""
    d = np.concatenate([sagittal_angles(figure, values, side) - sagittal_angles(figure, model_values, side)
                        for side in ("r", "l")])
    return {joint: (float(np.sqrt(np.mean(d[:, k] ** 2))), float(np.abs(d[:, k]).max()))
            for k, joint in enumerate(JOINTS)}
