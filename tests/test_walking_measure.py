"""The walk's measures (generators/walking_measure.py), checked on poses whose answers are known."""

import math

import numpy as np
import pytest

from trackcore_generators import walking_measure as measure
from trackcore_generators.walking import Walking
from trackcore.kinematics import positions
from trackcore.sequence import record

LEGS = ("hip", "knee", "ankle")


def _columns(figure, side):
    return figure.dof_index([f"{side}_{joint}.flexion" for joint in LEGS])


def test_sagittal_angles_of_a_plain_model_walk_are_its_flexions(humanoid):
    """With the model's curves as they are, every leg moves in the pelvis's sagittal plane: the angles
    measured from joint positions are the flexion DOFs, whatever the pelvis's tilt, list and torsion."""
    _, values = record(Walking(humanoid, rv=1.3, feet="model", path="circle:3"), 1.5, 50.0).frames()
    for side in ("r", "l"):
        got = measure.sagittal_angles(humanoid, values, side)
        assert got == pytest.approx(np.degrees(values[:, _columns(humanoid, side)]), abs=1e-9)


def test_sagittal_angles_see_a_bent_knee_and_ignore_a_rotated_hip(humanoid):
    values = np.zeros((2, len(humanoid.dofs)))
    values[:, humanoid.dof_index(["r_knee.flexion"])[0]] = math.radians(30)
    values[1, humanoid.dof_index(["r_hip.abduction"])[0]] = math.radians(10)
    angles = measure.sagittal_angles(humanoid, values, "r")
    assert angles[0] == pytest.approx([0.0, 30.0, 0.0], abs=1e-9)
    assert angles[1, 0] == pytest.approx(0.0, abs=1e-9)  # the thigh swings out, not forward
    assert measure.difference_from_model(humanoid, values, values)["knee"] == (0.0, 0.0)


def test_a_kink_is_a_velocity_jump_that_stays_and_a_smooth_curve_one_that_halves():
    def jump(curve, rate):
        times = np.arange(0.0, 1.0, 1.0 / rate)
        return measure.largest_velocity_jump(times, curve(times)[:, None])
    kink, smooth = (lambda t: np.abs(t - 0.5013)), (lambda t: np.sin(3 * t))
    assert jump(kink, 400) > 0.9 * jump(kink, 100) > 0.5
    assert jump(smooth, 400) < 0.3 * jump(smooth, 100)


def test_slip_counts_only_what_slides_on_the_floor(humanoid):
    frames = 40
    values = np.zeros((frames, len(humanoid.dofs)))
    lift = -positions(humanoid, values[:1], ["r_heel"])[0, 0, 1]
    values[:, humanoid.dof_index(["pelvis.ty"])[0]] = lift + np.r_[np.full(5, 0.05), np.zeros(30), np.full(5, 0.05)]
    values[5:35, humanoid.dof_index(["pelvis.tz"])[0]] = np.linspace(0.0, 0.02, 30)  # slides 2 cm on the floor
    assert measure.slip_per_support(humanoid, values, "r") == pytest.approx([0.02], abs=1e-9)
    assert measure.lowest_foot(humanoid, values) == pytest.approx(0.0, abs=1e-9)
