"""The anticipating correction's mathematics: velocity changes of a span, the eased lift."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from trackcore.anticipation import eased_lift, second_differences, smoothest, switching_speed

frame_steps = st.lists(st.floats(0.005, 0.05), min_size=6, max_size=40).map(np.array)


@settings(max_examples=100, deadline=None)
@given(frame_steps, st.data())
def test_second_differences_are_the_velocity_changes_with_zeros_outside_the_span(steps, data):
    times = np.r_[0.0, np.cumsum(steps)]
    values = np.array(data.draw(st.lists(st.floats(-3, 3), min_size=times.size, max_size=times.size)))
    first = data.draw(st.integers(0, times.size - 2))
    end = data.draw(st.integers(first + 1, times.size))
    inside = np.zeros_like(values)
    inside[first:end] = values[first:end]
    velocity = np.diff(inside) / np.diff(times)
    change = np.diff(velocity)  # at frames 1 .. F-2
    low, high = max(first - 1, 1), min(end, times.size - 2)
    assert np.allclose(second_differences(times, first, end) @ values[first:end], change[low - 1:high], atol=1e-9)


@settings(max_examples=60, deadline=None)
@given(st.floats(0.2, 3.0), st.floats(0.05, 0.3), st.floats(0.6, 1.4))
def test_an_eased_crossing_starts_its_lookahead_early_and_bends_within_the_bound(speed, lookahead, crossing):
    """p = max(0, v (t - t0)) (hard switching's lift as the coach sinks at v): the eased lift is
    above it, bends at most v / 2L, and leaves 0 a lookahead before the crossing (within two
    frames), the coach's own lift after it has caught up."""
    times = np.arange(0, 2.0 + 1e-9, 0.01)
    required = np.maximum(0.0, speed * (times - crossing))
    curvature = switching_speed(required, times, lookahead) / (2 * lookahead)
    assert curvature == pytest.approx(speed / (2 * lookahead), rel=1e-6)
    lift = eased_lift(required, times, curvature)
    assert np.all(lift >= required - 1e-12)
    bends = np.diff(np.diff(lift) / 0.01) / 0.01
    assert np.abs(bends).max() <= curvature * (1 + 1e-6) + 1e-6
    first = times[np.argmax(lift > 1e-9)]
    assert crossing - lookahead - 0.021 <= first <= crossing - lookahead + 0.021
    assert np.all(lift[times < crossing - lookahead - 0.021] == 0)
    joined = times > crossing + lookahead + 0.02
    assert np.allclose(lift[joined], required[joined], atol=1e-6 * speed)


def test_a_lift_that_never_switches_is_kept():
    times = np.arange(0, 1.0, 0.01)
    assert np.array_equal(eased_lift(np.zeros_like(times), times, 1.0), np.zeros_like(times))
    assert switching_speed(np.full(times.size, 0.2), times, 0.1) == 0.0


def test_a_joint_held_on_its_limit_is_let_go_where_the_smoothest_change_is_inside_it():
    """One row (DOF 0 of frame 10 at least 0.05 up) and a start whose DOF 1 is past its upper limit
    at frame 10: the search holds DOF 1 on the limit at first, then lets it go, since the smoothest
    change that keeps the row leaves DOF 1 alone (it was held there for good)."""
    times = np.arange(21) / 100.0
    start = np.zeros((21, 2))
    start[10] = 0.05, 0.5
    bounds = np.full((21, 2), -1.0), np.full((21, 2), 0.1)

    def linearize(first, end, change):
        gradient = np.array([[1.0, 0.0]])
        return np.array([10]), gradient, np.array([0.05 - change[10, 0]]), np.array([True])

    change = smoothest(linearize, times, 0, 21, start, bounds, 0.05, 1e-6)
    assert change[10, 0] >= 0.05 - 1e-6
    assert np.abs(change[:, 1]).max() < 1e-3
