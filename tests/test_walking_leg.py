"""The closed-form leg: inverse after forward gives the angles back; it matches the figure's kinematics."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from trackcore_generators import walking_leg as leg
from trackcore_generators import walking_model as model
from trackcore.figure import humanoid
from trackcore.kinematics import forward

FIGURE = humanoid()
GEOMETRY = leg.LegGeometry.of(FIGURE)
PELVIS_DOFS = ["pelvis.tx", "pelvis.ty", "pelvis.tz", "pelvis.torsion", "pelvis.tilt", "pelvis.list"]

legs = st.tuples(
    st.floats(-25, 45), st.floats(-12, 12), st.floats(-20, 20), st.floats(3, 100),
    st.floats(-35, 25), st.floats(-12, 12), st.floats(-50, 20)).map(lambda a: np.radians(a))
pelvises = st.tuples(st.floats(-1, 1), st.floats(-0.1, 0.1), st.floats(-1, 1),
                     st.floats(-180, 180), st.floats(-10, 10), st.floats(-10, 10))


def _pose(side, angles, pelvis):
    values = np.zeros(len(FIGURE.dofs))
    values[FIGURE.dof_index([f"{side}_{d}" for d in leg.LEG_DOFS])] = angles
    values[FIGURE.dof_index(PELVIS_DOFS)] = [*pelvis[:3], *np.radians(pelvis[3:])]
    world = forward(FIGURE, values[None])[0]
    frame = world[FIGURE.index("pelvis.list")]
    return world, frame[:3, :3], frame[:3, 3]


@settings(max_examples=60, deadline=None)
@given(st.sampled_from("lr"), legs, pelvises)
def test_the_closed_form_leg_is_the_figures_leg(side, angles, pelvis):
    world, pelvis_r, pelvis_p = _pose(side, angles, pelvis)
    feet = leg.forward(GEOMETRY, side, pelvis_r, pelvis_p, angles)
    for node, name in ((f"{side}_ankle.inversion", "ankle"), (f"{side}_heel", "heel"),
                       (f"{side}_toe.flexion", "ball"), (f"{side}_toe_tip", "tip")):
        assert np.allclose(world[FIGURE.index(node), :3, 3], feet[name], atol=1e-9)
    assert np.allclose(world[FIGURE.index(f"{side}_ankle.inversion"), :3, :3], feet["foot"], atol=1e-9)


@settings(max_examples=60, deadline=None)
@given(st.sampled_from("lr"), legs, pelvises)
def test_inverse_after_forward_gives_the_angles_back(side, angles, pelvis):
    _, pelvis_r, pelvis_p = _pose(side, angles, pelvis)
    feet = leg.forward(GEOMETRY, side, pelvis_r, pelvis_p, angles)
    solved, reached = leg.inverse(GEOMETRY, side, pelvis_r, pelvis_p, feet["ankle"], feet["foot"], angles[6])
    assert reached
    again = leg.forward(GEOMETRY, side, pelvis_r, pelvis_p, solved)
    assert np.allclose(again["ankle"], feet["ankle"], atol=1e-9)
    assert np.allclose(again["foot"], feet["foot"], atol=1e-5)
    assert np.allclose(solved, angles, atol=1e-4)


def test_a_target_out_of_reach_is_said_so_and_approached_straight():
    pelvis_r, pelvis_p = np.eye(3), np.zeros(3)
    far = GEOMETRY.hip + [0.0, -2 * GEOMETRY.reach, 0.0]
    solved, reached = leg.inverse(GEOMETRY, "l", pelvis_r, pelvis_p, far, np.eye(3))
    assert not reached and abs(solved[3]) < 1e-3


@settings(max_examples=50, deadline=None)
@given(st.floats(0.05, 3.0), st.floats(-2.0, 2.0))
def test_model_curves_are_periodic_and_pass_through_their_points(rv, t):
    for points in (model.hip_points(rv), model.knee_points(rv), model.elbow_points(rv)):
        assert float(model.periodic_curve(points, t)) == pytest.approx(float(model.periodic_curve(points, t + 1.0)))
        for phase, degrees in points:
            assert float(model.periodic_curve(points, phase)) == pytest.approx(degrees, abs=1e-9)
