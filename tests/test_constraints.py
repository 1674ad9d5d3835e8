"""Half-space constraints: signed distances, their gradients, and the transition function."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from trackcore.constraints import Cylinder, Plane, Sphere, floor, in_transition, transition
from trackcore.errors import ParameterError

point = st.lists(st.floats(-5, 5), min_size=3, max_size=3).map(np.array)
direction = st.lists(st.floats(-1, 1), min_size=3, max_size=3).filter(lambda v: np.linalg.norm(v) > 0.1)


def shapes():
    return st.one_of(
        st.builds(lambda p, n: Plane(p, n), point, direction),
        st.builds(lambda c, r, i: Sphere(c, r, i), point, st.floats(0.1, 3), st.booleans()),
        st.builds(lambda p, a, r, i: Cylinder(p, a, r, i), point, direction, st.floats(0.1, 3), st.booleans()))


def test_distances_follow_the_geometry():
    assert floor(0.5).distance([[1.0, 0.2, 3.0], [0.0, 2.0, 0.0]]) == pytest.approx([-0.3, 1.5])
    ball = Sphere((0, 1, 0), 0.5)
    assert ball.distance([0, 1, 2]) == pytest.approx(1.5)
    assert Sphere((0, 1, 0), 0.5, inside=True).distance([0, 1, 0.2]) == pytest.approx(0.3)
    pole = Cylinder((1, 0, 0), (0, 1, 0), 0.25)
    assert pole.distance([1, 100, 1]) == pytest.approx(0.75)  # the height along the axis does not count
    assert Cylinder((1, 0, 0), (0, 1, 0), 0.25, inside=True).distance([1, -7, 0.1]) == pytest.approx(0.15)


@settings(max_examples=150, deadline=None)
@given(shapes(), point)
def test_normal_is_the_gradient_of_the_distance(shape, at):
    if isinstance(shape, Sphere) and np.linalg.norm(at - shape.center) < 1e-3:
        return  # no gradient at the centre
    if isinstance(shape, Cylinder) and np.linalg.norm(shape._radial(at)) < 1e-3:
        return  # nor on the axis
    step = 1e-6
    numeric = np.array([(shape.distance(at + step * e) - shape.distance(at - step * e)) / (2 * step)
                        for e in np.eye(3)])
    assert np.allclose(shape.normal_at(at), numeric, atol=1e-5)
    assert np.linalg.norm(shape.normal_at(at)) == pytest.approx(1.0)


def test_transition_is_zero_outside_the_zone_and_grows_with_penetration():
    thickness = 0.03
    depths = np.linspace(-0.02, 0.3, 400)
    f = transition(thickness - depths, thickness)
    assert np.all(f[depths <= 0] == 0.0)
    assert np.all(np.diff(f) >= 0)
    assert np.all((f >= 0) & (f < 1))
    assert transition(-10 * thickness, thickness) > 0.85


def test_transition_is_c1_at_the_edge_of_the_zone():
    thickness, h = 0.05, 1e-7
    slope_inside = (transition(thickness - h, thickness) - transition(thickness - 2 * h, thickness)) / h
    assert abs(slope_inside) < 1e-4  # matches the zero slope outside
    distance = np.linspace(-0.2, 0.2, 4001)
    slope = np.gradient(transition(distance, thickness), distance)
    assert np.abs(np.diff(slope)).max() < 0.05 * np.abs(slope).max()  # no jump in the slope anywhere


def test_hard_switching_is_a_step_at_the_boundary():
    assert transition([0.001, 0.0, -0.001], 0.0).tolist() == [0.0, 0.0, 1.0]


@settings(max_examples=200, deadline=None)
@given(st.floats(1e-3, 1.0), st.floats(-5, 5))
def test_blended_path_never_crosses_the_boundary_and_rejoins_the_coach(thickness, coach):
    f = float(transition(coach, thickness))
    trainee = (1 - f) * coach + f * thickness
    assert trainee >= -1e-12
    assert trainee >= coach - 1e-12
    if coach >= thickness:
        assert trainee == coach


@settings(max_examples=200, deadline=None)
@given(st.floats(1e-3, 1.0), st.floats(0.3, 100.0), st.floats(0.0, 1.0))
def test_the_blended_path_turns_a_velocity_jump_into_a_bounded_acceleration(thickness, frames, phase):
    """A coach crossing the zone at constant speed v, sampled every dt: hard switching stops it
    at once (a velocity jump of v); the blended path's velocity changes by at most
    0.555 v^2 dt / W from a frame to the next (0.5 is the least any zone can do)."""
    speed, dt = 1.0, thickness / (frames * 1.0)
    coach = thickness + speed * dt * (3 - phase - np.arange(int(3 * frames) + 8))  # from above the zone to below
    f = transition(coach, thickness)
    trainee = (1 - f) * coach + f * thickness
    change = np.abs(np.diff(trainee, 2)) / dt
    assert change.max() <= 0.555 * speed ** 2 * dt / thickness * (1 + 1e-6) + 1e-9 * speed
    hard = np.maximum(coach, 0.0)
    assert np.abs(np.diff(hard, 2)).max() / dt > 0.4 * speed


def test_bad_shapes_are_refused_in_one_line():
    with pytest.raises(ParameterError, match="normal"):
        Plane((0, 0, 0), (0, 0, 0))
    with pytest.raises(ParameterError, match="radius"):
        Sphere((0, 0, 0), -1)
    with pytest.raises(ParameterError, match="thickness"):
        floor(0.0, thickness=-0.1)


def test_with_thickness_keeps_the_shape():
    ball = Sphere((1, 2, 3), 0.5, inside=True, thickness=0.1)
    hard = ball.with_thickness(0.0)
    assert hard.thickness == 0.0 and ball.thickness == 0.1
    assert hard.distance([1, 2, 3.2]) == ball.distance([1, 2, 3.2])


@settings(max_examples=200, deadline=None)
@given(st.floats(-5, 5), st.floats(0.01, 2))
def test_in_transition_is_where_the_trainee_is_between_free_and_on_the_boundary(scaled, thickness):
    distance = scaled * thickness
    f = transition(distance, thickness)
    trainee = (1 - f) * distance + f * thickness  # where the correction puts an effector whose coach is at distance
    passing = bool(in_transition(distance, thickness))
    if distance >= thickness:
        assert not passing and f == 0  # free: on the coach
    elif passing:
        assert 0 < f < 1 and trainee > 0
    else:
        assert trainee == pytest.approx(0.0, abs=1e-12 * thickness)  # landed on the boundary
    assert not in_transition(distance, 0.0)
