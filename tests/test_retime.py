"""Key time editing: single, shift, squeeze and stretch (property tests), and `track retime`."""

import json

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from trackcore import edit, formats
from trackcore.cli import main
from trackcore.errors import EditError, ParameterError
from trackcore.sequence import Sequence
from trackcore.track import Track


@st.composite
def free_sequences(draw):
    """One or two FREE tracks (value + slope at every key) on their own key times."""
    tracks = {}
    for name in draw(st.sampled_from([("x",), ("x", "y")])):
        count = draw(st.integers(4, 10))
        gaps = draw(st.lists(st.floats(0.02, 1.0), min_size=count - 1, max_size=count - 1))
        times = np.concatenate([[0.0], np.cumsum(gaps)])
        values = draw(st.lists(st.floats(-5, 5), min_size=count, max_size=count))
        slopes = draw(st.lists(st.floats(-5, 5), min_size=count, max_size=count))
        tracks[name] = Track(times, values, slopes)
    return Sequence.from_tracks(tracks)


@st.composite
def squeezes(draw):
    sequence = draw(free_sequences())
    start, end = sequence.start, sequence.end
    points = sorted(draw(st.lists(st.floats(0.0, 1.0), min_size=4, max_size=4)))
    left, at, right = (start + p * (end - start) for p in (points[0], points[1], points[3]))
    keys = sequence.times
    if draw(st.booleans()):  # T is a key of the time base
        inside = keys[(keys > left + 0.02) & (keys < right - 0.02)]
        assume(inside.size)
        at = float(draw(st.sampled_from(list(inside))))
    else:  # T lies between keys, not near one (it would be taken for that key)
        assume(np.all(np.abs(keys - at) > 2 * edit.TIME_TOLERANCE))
    to = left + draw(st.floats(0.05, 0.95)) * (right - left)
    assume(right - left > 0.1 and at - left > 0.02 and right - at > 0.02 and abs(to - at) > 1e-3)
    moved = edit.time_map(at, to, left, right)(keys)
    assume(np.all(np.abs(moved - to) > 2 * edit.TIME_TOLERANCE))  # nor, going back, T'
    return sequence, at, to, left, right


@settings(max_examples=80, deadline=None)
@given(squeezes())
def test_squeeze_stretch_is_the_curve_composed_with_the_time_map(case):
    sequence, at, to, left, right = case
    remap = edit.time_map(at, to, left, right)
    out = edit.squeeze_stretch(sequence, at, to, left, right)
    before_ratio, after_ratio = (at - left) / (to - left), (right - at) / (right - to)
    for name in sequence.names:
        old, new = sequence.track(name), out.track(name)
        assert np.array_equal(new.times, remap(old.times))
        assert np.array_equal(new.values, old.values)  # values at keys stay, exactly
        inside = (old.times > left) & (old.times < right)
        near_at = old.times == at
        ratio = np.where(old.times < at, before_ratio, after_ratio)
        expected = np.where(inside & ~near_at, old.slopes * ratio, new.slopes)
        assert np.array_equal(new.slopes, expected)  # moved keys: slopes scaled by the ratio
        assert np.array_equal(new.slopes[~inside], old.slopes[~inside])
        assert np.array_equal(new.slopes[near_at], old.slopes[near_at] * np.sqrt(before_ratio * after_ratio))
        assert np.all(new.times[near_at] == to)
        # the retimed curve at the retimed keys is the original at the original keys
        assert np.array_equal(new(remap(old.times)), old(old.times))
        # and between two keys of one linear piece it is the original composed with the map
        for k in range(len(old) - 1):
            a, b = old.times[k], old.times[k + 1]
            for low, high in ((left, at), (at, right)):
                moved = inside & ~near_at
                if low <= a and b <= high and moved[k] and moved[k + 1]:
                    probe = np.linspace(a, b, 7)
                    np.testing.assert_allclose(new(remap(probe)), old(probe), atol=1e-9)


@settings(max_examples=80, deadline=None)
@given(squeezes())
def test_squeeze_then_stretch_back_restores_the_keys(case):
    sequence, at, to, left, right = case
    back = edit.squeeze_stretch(edit.squeeze_stretch(sequence, at, to, left, right), to, at, left, right)
    for name in sequence.names:
        np.testing.assert_allclose(back.track(name).times, sequence.track(name).times, atol=1e-9)
        np.testing.assert_allclose(back.track(name).slopes, sequence.track(name).slopes, rtol=1e-9, atol=1e-12)


def test_a_squeeze_makes_the_motion_faster():
    track = Track([0.0, 1.0, 2.0, 3.0, 4.0], [0.0, 1.0, 2.0, 3.0, 4.0], [1.0, 1.0, 1.0, 1.0, 1.0])
    sequence = Sequence.from_tracks({"x": track})
    out = edit.squeeze_stretch(sequence, 2.0, 1.0, 0.0, 4.0).track("x")
    assert out(1.0) == 2.0 and out.derivative(0.5) == pytest.approx(2.0)  # twice as fast before
    assert out(2.5) == 3.0 and out.derivative(2.5) == pytest.approx(2.0 / 3.0)  # slower after
    assert out.times[-1] == 4.0


def test_a_squeeze_leaves_tracks_without_keys_inside_the_range_as_they_were():
    sequence = Sequence.from_tracks({"x": Track([0.0, 1.0, 2.0, 3.0, 4.0], [0.0, 1.0, 2.0, 3.0, 4.0]),
                                     "y": Track([0.0, 4.0], [1.0, 2.0], [0.5, -0.5]),
                                     "z": Track([0.0, 2.0, 4.0], [1.0, 2.0, 1.0])})
    out = edit.squeeze_stretch(sequence, 2.0, 1.0, 0.0, 4.0)
    assert list(out.track("x").times) == [0.0, 0.5, 1.0, 2.5, 4.0] and list(out.track("z").times) == [0.0, 1.0, 4.0]
    y = out.channels["y"]  # keys only at the limits: nothing of it moves, its arrays are shared, not copied
    assert y.values is sequence.channels["y"].values and y.slopes is sequence.channels["y"].slopes
    assert list(out.track("y").times) == [0.0, 4.0] and list(out.track("y").slopes) == [0.5, -0.5]


def test_a_track_named_twice_is_edited_once():
    sequence = Sequence.from_tracks({"x": Track([0.0, 1.0, 2.0, 3.0], [0.0, 1.0, 0.0, 1.0]),
                                     "y": Track([0.0, 3.0], [0.0, 1.0])})
    for retime in (lambda dofs: edit.shift_keys(sequence, 1.0, 1.5, "before", dofs),
                   lambda dofs: edit.squeeze_stretch(sequence, 1.0, 1.5, dofs=dofs),
                   lambda dofs: edit.move_key(sequence, 1.0, 1.5, dofs)):
        assert list(retime(["x", "x"]).track("x").times) == list(retime(["x"]).track("x").times)
    assert list(edit.insert_key(sequence, 1.5, ["y", "y"]).track("y").times) == [0.0, 1.5, 3.0]


def test_retime_with_a_dof_given_twice_moves_its_keys_once(bvh_dir, tmp_path):
    source, name = bvh_dir / "walk01_zxy.bvh", "Hips.Xrotation"
    at, following = map(float, formats.read(source).sequence.times[[12, 13]])
    to = at + 0.5 * (following - at)  # once moves it halfway to the next frame, twice would pass that frame
    outputs = {}
    for given in ([name], [name, name]):
        outputs[len(given)] = tmp_path / f"out{len(given)}.trk"
        assert main(["retime", str(source), str(outputs[len(given)]), "--mode", "shift", "--at", repr(at),
                     "--to", repr(to), "--dofs", ",".join(given)]) == 0
    assert outputs[1].read_bytes() == outputs[2].read_bytes()


def test_single_moves_one_key_between_its_neighbours():
    sequence = Sequence.from_tracks({"x": Track([0.0, 1.0, 2.0], [0.0, 1.0, 0.0]),
                                     "y": Track([0.0, 1.0, 3.0], [1.0, 2.0, 3.0])})
    out = edit.move_key(sequence, 1.0, 1.5)
    assert list(out.track("x").times) == [0.0, 1.5, 2.0] and list(out.track("y").times) == [0.0, 1.5, 3.0]
    only = edit.move_key(sequence, 1.0, 2.5, "y")
    assert list(only.track("y").times) == [0.0, 2.5, 3.0] and list(only.track("x").times) == [0.0, 1.0, 2.0]
    with pytest.raises(EditError, match="strictly between 0 s and 2 s"):
        edit.move_key(sequence, 1.0, 2.0)
    with pytest.raises(EditError, match="strictly between"):
        edit.move_key(sequence, 1.0, 2.5)  # fine for y, not for x: nothing moves
    assert list(sequence.track("x").times) == [0.0, 1.0, 2.0]


def test_shift_before_and_after():
    sequence = Sequence.from_tracks({"x": Track([0.0, 1.0, 2.0, 3.0], [0.0, 1.0, 0.0, 1.0])})
    before = edit.shift_keys(sequence, 1.0, 1.5, "before").track("x")
    assert list(before.times) == [0.5, 1.5, 2.0, 3.0] and list(before.values) == [0.0, 1.0, 0.0, 1.0]
    after = edit.shift_keys(sequence, 2.0, 1.5, "after").track("x")
    assert list(after.times) == [0.0, 1.0, 1.5, 2.5]
    with pytest.raises(EditError, match="past its key at 2"):
        edit.shift_keys(sequence, 1.0, 2.0, "before")
    with pytest.raises(ParameterError, match="side"):
        edit.shift_keys(sequence, 1.0, 2.0, "sideways")


@settings(max_examples=40, deadline=None)
@given(free_sequences(), st.floats(-2.0, 2.0))
def test_shifting_everything_translates_the_curve(sequence, delta):
    at = sequence.end
    out = edit.shift_keys(sequence, at, at + delta, "before")
    probe = np.linspace(sequence.start, sequence.end, 50)
    for name in sequence.names:
        np.testing.assert_allclose(out.track(name)(probe + delta), sequence.track(name)(probe), atol=1e-9)


def test_time_map_limits_are_checked():
    with pytest.raises(EditError, match="strictly between the limits"):
        edit.time_map(1.0, 0.5, 1.0, 2.0)
    with pytest.raises(EditError, match="new instant"):
        edit.time_map(1.5, 2.0, 1.0, 2.0)


def test_squeeze_on_mocap_keeps_every_key_value_and_the_ends(bvh_dir):
    motion = formats.read(bvh_dir / "walk01_zxy.bvh")
    sequence = motion.sequence
    at = float(sequence.times[48])
    out = edit.squeeze_stretch(sequence, at, at - 0.5, dofs=["LeftLeg.Xrotation", "LeftLeg.Yrotation"])
    assert out.start == sequence.start and out.end == sequence.end
    moved = out.track("LeftLeg.Xrotation")
    assert np.array_equal(moved.values, sequence.track("LeftLeg.Xrotation").values)
    assert moved.times[48] == pytest.approx(at - 0.5)
    assert np.array_equal(out.track("RightLeg.Xrotation").times, sequence.track("RightLeg.Xrotation").times)


def test_cli_retime(bvh_dir, tmp_path, capsys):
    source = str(bvh_dir / "walk01_zxy.bvh")
    motion = formats.read(source)
    at = float(motion.sequence.times[48])
    out = tmp_path / "fast.trk"
    assert main(["retime", source, str(out), "--mode", "shift", "--at", repr(at), "--to", repr(at + 0.25),
                 "--side", "after", "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["duration_after_s"] == pytest.approx(motion.sequence.duration + 0.25)
    assert formats.read(out).sequence.end == pytest.approx(motion.sequence.end + 0.25)
    code = main(["retime", source, str(out), "--mode", "shift", "--at", repr(at), "--to", repr(at - 0.25),
                 "--side", "after"])
    assert code == 2 and "past its key" in capsys.readouterr().err
    code = main(["retime", source, str(out), "--mode", "single", "--at", repr(at), "--to", repr(at + 1)])
    err = capsys.readouterr().err
    assert code == 2 and err.startswith("track: error:") and "strictly between" in err
