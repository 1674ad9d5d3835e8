"""Tracks of Hermite keys: slope modes, exactness at keys, vectorized value and derivative."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.interpolate import CubicHermiteSpline

from trackcore.errors import EditError, ParameterError
from trackcore.track import BLOCK, SlopeMode, Track


@st.composite
def keys(draw, min_size=2, max_size=30):
    n = draw(st.integers(min_size, max_size))
    gaps = draw(st.lists(st.floats(0.01, 5.0), min_size=n, max_size=n))
    times = np.cumsum(gaps) - gaps[0] + draw(st.floats(-10, 10))
    values = np.array(draw(st.lists(st.floats(-100, 100), min_size=n, max_size=n)))
    slopes = np.array(draw(st.lists(st.floats(-50, 50), min_size=n, max_size=n)))
    return times, values, slopes


@given(keys(), st.sampled_from(list(SlopeMode)))
@settings(max_examples=150, deadline=None)
def test_value_at_every_key_is_exact(data, mode):
    times, values, slopes = data
    track = Track(times, values, slopes, modes=mode)
    assert np.array_equal(track(times), values)
    assert np.array_equal(track(times[::-1]), values[::-1])


@given(keys())
@settings(max_examples=100, deadline=None)
def test_free_slopes_match_scipy_cubic_hermite_inside_the_keys(data):
    times, values, slopes = data
    query = np.linspace(times[0], times[-1], 257)
    ours = Track(times, values, slopes)(query)
    theirs = CubicHermiteSpline(times, values, slopes)(query)
    scale = 1 + np.abs(values).max() + np.abs(slopes).max() * np.diff(times).max()
    assert np.allclose(ours, theirs, atol=1e-9 * scale)


@given(keys(), st.integers(2, 3 * BLOCK), st.integers(0, 2 ** 32 - 1))
@settings(max_examples=60, deadline=None)
def test_increasing_times_in_blocks_equal_scipy_and_the_search_for_any_order(data, count, seed):
    """Sorted times are evaluated block by block; across block edges, repeated times and times outside the
    keys the values and derivatives are scipy's inside the keys and those of the same times shuffled."""
    times, values, slopes = data
    rng = np.random.default_rng(seed)
    query = np.sort(rng.uniform(times[0] - 1, times[-1] + 1, count))
    query[count // 2:] = np.repeat(query[count // 2::2], 2)[:count - count // 2]  # each time twice
    track, spline = Track(times, values, slopes), CubicHermiteSpline(times, values, slopes)
    order = rng.permutation(count)
    inside = (query >= times[0]) & (query <= times[-1])
    scale = 1 + np.abs(values).max() + np.abs(slopes).max() * np.diff(times).max()
    for evaluate, derivative in ((track, 0), (track.derivative, 1)):
        sorted_out = evaluate(query)
        assert np.array_equal(sorted_out[order], evaluate(query[order]))
        assert np.allclose(sorted_out[inside], spline(query[inside], derivative), atol=2e-9 * scale)
    assert np.all(track(query[query < times[0]]) == values[0])
    assert np.all(track(query[query > times[-1]]) == values[-1])


@given(keys(min_size=3))
@settings(max_examples=100, deadline=None)
def test_derivative_matches_finite_differences(data):
    times, values, slopes = data
    track = Track(times, values, slopes)
    lows, highs = times[:-1], times[1:]
    inner = lows + (highs - lows) * 0.37  # well inside each segment
    h = 1e-6 * np.diff(times).min()
    numeric = (track(inner + h) - track(inner - h)) / (2 * h)
    scale = 1 + np.abs(track.derivative(inner)).max()
    assert np.allclose(track.derivative(inner), numeric, atol=1e-4 * scale)


@given(keys(min_size=2))
@settings(max_examples=100, deadline=None)
def test_derivative_at_a_free_key_is_its_slope(data):
    times, values, slopes = data
    track = Track(times, values, slopes)
    assert np.allclose(track.derivative(times[:-1]), slopes[:-1], rtol=1e-9, atol=1e-9)


def test_cardinal_convention_is_the_chord_from_previous_to_next_key():
    times = np.array([0.0, 1.0, 3.0, 4.0])
    values = np.array([0.0, 2.0, 1.0, 5.0])
    track = Track(times, values)  # cardinal by default, tension 0
    assert track.slopes[1] == pytest.approx((1.0 - 0.0) / (3.0 - 0.0))
    assert track.slopes[2] == pytest.approx((5.0 - 2.0) / (4.0 - 1.0))
    assert track.slopes[0] == pytest.approx(2.0)  # one-sided chord at the ends
    assert track.slopes[-1] == pytest.approx(4.0)
    tense = Track(times, values, modes="cardinal", tension=0.5)
    assert np.allclose(tense.slopes, 0.5 * track.slopes)


@given(keys(min_size=3))
@settings(max_examples=100, deadline=None)
def test_clamped_never_overshoots_its_keys(data):
    times, values, _ = data
    track = Track(times, values, modes="clamped")
    for a, b, va, vb in zip(times[:-1], times[1:], values[:-1], values[1:]):
        inside = track(np.linspace(a, b, 41))
        assert inside.min() >= min(va, vb) - 1e-9 * (1 + abs(va) + abs(vb))
        assert inside.max() <= max(va, vb) + 1e-9 * (1 + abs(va) + abs(vb))


def test_flat_linear_and_stepped_keys():
    times, values = np.array([0.0, 1.0, 2.0]), np.array([0.0, 4.0, 2.0])
    flat = Track(times, values, modes="flat")
    assert np.all(flat.slopes == 0) and flat.derivative([1.0])[0] == 0
    linear = Track(times, values, modes="linear")
    assert np.allclose(linear(np.linspace(0, 1, 11)), np.linspace(0, 4, 11))
    assert np.allclose(linear(np.linspace(1, 2, 11)), np.linspace(4, 2, 11))
    stepped = Track(times, values, modes="stepped")
    assert np.array_equal(stepped([0.0, 0.5, 0.999, 1.0, 1.5, 2.0, 3.0]), [0, 0, 0, 4, 4, 2, 2])


def test_constant_outside_the_keyed_range():
    track = Track([1.0, 2.0], [3.0, 5.0], [10.0, 10.0])
    assert np.array_equal(track([-5.0, 0.999, 2.001, 100.0]), [3.0, 3.0, 5.0, 5.0])
    assert np.array_equal(track.derivative([0.0, 3.0]), [0.0, 0.0])


def test_evaluation_keeps_the_shape_of_the_times():
    track = Track([0, 1, 2], [0, 1, 0])
    assert track(np.zeros((3, 4))).shape == (3, 4)
    assert track(0.5).shape == ()
    assert Track([1.0], [7.0])(np.arange(3)).tolist() == [7.0, 7.0, 7.0]


@pytest.mark.parametrize("times, values, message", [
    ([0, 1, 1], [0, 1, 2], "increase strictly"),
    ([0, 2, 1], [0, 1, 2], "increase strictly"),
    ([0, 1], [0, 1, 2], "values"),
    ([], [], "at least one key"),
    ([0, np.nan], [0, 1], "finite"),
    ([0, 1], [0, np.inf], "finite"),
])
def test_invalid_keys_raise_edit_errors(times, values, message):
    with pytest.raises(EditError, match=message):
        Track(times, values)


def test_unknown_mode_and_missing_free_slope_are_errors():
    with pytest.raises(ParameterError, match="unknown slope mode"):
        Track([0, 1], [0, 1], modes="bouncy")
    with pytest.raises(ParameterError, match="tension"):
        Track([0, 1], [0, 1], tension=2.0)
    with pytest.raises(EditError, match="needs a slope"):
        Track([0, 1], [0, 1], modes="free")


def test_keys_are_read_only():
    track = Track([0, 1], [0, 1])
    with pytest.raises(ValueError):
        track.values[0] = 3.0
