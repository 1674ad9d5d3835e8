"""Key value editing: insert, remove, set value / slope / mode, from Python and from `track edit`."""

import json

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from trackcore import edit, formats
from trackcore.cli import main
from trackcore.errors import EditError, ParameterError
from trackcore.sequence import Sequence
from trackcore.track import SlopeMode, Track


@pytest.fixture(scope="module")
def walk(bvh_dir):
    return formats.read(bvh_dir / "walk01_zxy.bvh")


def snapshot(sequence):
    return (sequence.times.copy(), {n: (c.index.copy(), c.values.copy(), c.slopes.copy(), c.modes.copy())
                                    for n, c in sequence.channels.items()})


def assert_unchanged(sequence, before):
    times, channels = before
    assert np.array_equal(sequence.times, times)
    for name, arrays in channels.items():
        ch = sequence.channels[name]
        for got, expected in zip((ch.index, ch.values, ch.slopes, ch.modes), arrays):
            assert np.array_equal(got, expected)


def two_tracks():
    a = Track([0.0, 1.0, 2.0, 3.0], [0.0, 1.0, 0.5, 2.0], [0.0, 1.0, -1.0, 0.5])
    b = Track([0.0, 2.0, 3.0], [5.0, 4.0, 6.0])
    return Sequence.from_tracks({"a": a, "b": b}, rate=10)


@st.composite
def free_tracks(draw):
    count = draw(st.integers(3, 8))
    gaps = draw(st.lists(st.floats(0.05, 1.0), min_size=count - 1, max_size=count - 1))
    times = np.concatenate([[0.0], np.cumsum(gaps)])
    values = draw(st.lists(st.floats(-5, 5), min_size=count, max_size=count))
    slopes = draw(st.lists(st.floats(-5, 5), min_size=count, max_size=count))
    return Track(times, values, slopes)


@settings(max_examples=60, deadline=None)
@given(free_tracks(), st.floats(0.0, 1.0))
def test_inserting_a_key_from_the_curve_keeps_a_free_curve_exactly(track, where):
    sequence = Sequence.from_tracks({"x": track})
    at = track.start + where * (track.end - track.start)
    if np.min(np.abs(track.times - at)) <= 2 * edit.TIME_TOLERANCE:
        return
    inserted = edit.insert_key(sequence, at, "x")
    new = inserted.track("x")
    assert len(new) == len(track) + 1
    probe = np.linspace(track.start, track.end, 301)
    np.testing.assert_allclose(new(probe), track(probe), atol=1e-9)
    np.testing.assert_allclose(new.derivative(probe), track.derivative(probe), atol=1e-8)


def test_insert_with_a_given_value_and_mode():
    sequence = two_tracks()
    out = edit.insert_key(sequence, 1.5, "a", value=7.0, mode="flat")
    track = out.track("a")
    k = int(np.flatnonzero(track.times == 1.5)[0])
    assert track.values[k] == 7.0 and track.slopes[k] == 0.0 and track.modes[k] == SlopeMode.FLAT
    assert len(out.track("b")) == 3


def test_insert_on_every_track_and_on_a_key_that_exists():
    sequence = two_tracks()
    out = edit.insert_key(sequence, 0.5)
    assert all(0.5 in out.track(n).times for n in ("a", "b"))
    before = snapshot(sequence)
    with pytest.raises(EditError, match="already has a key"):
        edit.insert_key(sequence, 1.0, "a")
    assert_unchanged(sequence, before)


def test_remove_on_the_tracks_keyed_there_only():
    sequence = two_tracks()
    out = edit.remove_key(sequence, 2.0)
    assert 2.0 not in out.track("a").times and 2.0 not in out.track("b").times
    out = edit.remove_key(sequence, 1.0)
    assert 1.0 not in out.times  # no track keys it any more
    assert len(out.track("b")) == 3


def test_remove_refuses_to_empty_a_track_and_leaves_the_sequence_as_it_was():
    sequence = Sequence.from_tracks({"a": Track([0.0, 1.0], [1.0, 2.0]), "b": Track([1.0], [3.0])})
    before = snapshot(sequence)
    with pytest.raises(EditError, match="only key"):
        edit.remove_key(sequence, 1.0)
    assert_unchanged(sequence, before)


def test_set_value_slope_and_mode():
    sequence = two_tracks()
    out = edit.set_value(sequence, 2.0, {"a": 3.0, "b": -1.0})
    assert out.track("a")(2.0) == 3.0 and out.track("b")(2.0) == -1.0
    out = edit.set_slope(sequence, 2.0, 4.0, "b")
    assert out.track("b").derivative(2.0) == pytest.approx(4.0)
    assert out.track("b").modes[1] == SlopeMode.FREE
    out = edit.set_mode(sequence, 1.0, "linear", "a")
    assert out.track("a")(1.5) == pytest.approx(0.5 * (1.0 + 0.5))  # the segment after 1.0 is a line
    frozen = edit.set_mode(sequence, 2.0, "free", "b")
    assert frozen.track("b").slopes[1] == sequence.track("b").slopes[1]


def test_errors_name_the_problem_and_change_nothing():
    sequence = two_tracks()
    before = snapshot(sequence)
    with pytest.raises(EditError, match="no key at 1.5"):
        edit.set_value(sequence, 1.5, 0.0)
    with pytest.raises(EditError, match="no key at 1 s in track 'b'"):
        edit.set_value(sequence, 1.0, 0.0, ["a", "b"])
    with pytest.raises(EditError, match="no track named 'nope'"):
        edit.set_value(sequence, 1.0, 0.0, "nope")
    with pytest.raises(ParameterError, match="unknown slope mode"):
        edit.set_mode(sequence, 1.0, "wobbly")
    with pytest.raises(EditError, match="finite"):
        edit.set_value(sequence, 1.0, float("nan"), "a")
    assert_unchanged(sequence, before)


def test_a_mocap_edit_changes_one_key_only(walk):
    sequence = walk.sequence
    name = "LeftLeg.Xrotation"
    at = float(sequence.times[100])
    out = edit.set_value(sequence, at, 0.25, name)
    assert out.track(name)(at) == 0.25
    changed = [n for n in sequence.names if not np.array_equal(out.channels[n].values, sequence.channels[n].values)]
    assert changed == [name]
    assert int(np.sum(out.channels[name].values != sequence.channels[name].values)) == 1


def test_an_edit_shares_the_tracks_it_leaves_alone_and_reindexes_them_when_the_time_base_grows():
    sequence = two_tracks()
    kept = edit.set_value(sequence, 2.0, 9.0, "b")
    assert kept.channels["a"] is sequence.channels["a"] and kept.channels["b"] is not sequence.channels["b"]
    grown = edit.insert_key(sequence, 2.5, "b", value=5.0)
    assert grown.times.tolist() == [0.0, 1.0, 2.0, 2.5, 3.0] and grown.names == sequence.names
    assert np.array_equal(grown.times[grown.channels["a"].index], [0.0, 1.0, 2.0, 3.0])
    assert np.array_equal(grown.channels["a"].slopes, sequence.channels["a"].slopes)
    assert grown.track("a")(2.7) == sequence.track("a")(2.7)


def test_cli_edit_sets_degrees_and_writes_the_file(walk, bvh_dir, tmp_path, capsys):
    out = tmp_path / "edited.trk"
    at = float(walk.sequence.times[60])
    code = main(["edit", str(bvh_dir / "walk01_zxy.bvh"), str(out), "--dofs", "LeftLeg.Xrotation",
                 "--at", repr(at), "--value", "30", "--json"])
    assert code == 0
    report = json.loads(capsys.readouterr().out)
    assert report["tracks"] == ["LeftLeg.Xrotation"] and report["action"] == "value"
    edited = formats.read(out)
    assert edited.sequence.track("LeftLeg.Xrotation")(at) == pytest.approx(np.radians(30.0))


def test_cli_insert_and_remove(bvh_dir, tmp_path, capsys):
    source = str(bvh_dir / "walk01_zxy.bvh")
    removed = tmp_path / "removed.trk"
    assert main(["edit", source, str(removed), "--dofs", "LeftLeg.Xrotation", "--at", "0.52", "--remove"]) == 2
    motion = formats.read(source)
    at = float(motion.sequence.times[30])
    assert main(["edit", source, str(removed), "--dofs", "LeftLeg.Xrotation", "--at", repr(at), "--remove",
                 "--json"]) == 0
    assert json.loads(capsys.readouterr().out.splitlines()[-1])["keys_after"] == motion.sequence.key_count() - 1
    inserted = tmp_path / "inserted.trk"
    assert main(["edit", str(removed), str(inserted), "--dofs", "LeftLeg.Xrotation", "--at", repr(at),
                 "--insert", "--insert-value", "10"]) == 0
    assert formats.read(inserted).sequence.track("LeftLeg.Xrotation")(at) == pytest.approx(np.radians(10.0))


def test_cli_user_errors_are_one_line_exit_2(bvh_dir, tmp_path, capsys):
    source = str(bvh_dir / "walk01_zxy.bvh")
    out = tmp_path / "never.trk"
    code = main(["edit", source, str(out), "--dofs", "NoSuch.Xrotation", "--at", "0", "--value", "1"])
    err = capsys.readouterr().err
    assert code == 2 and err.startswith("track: error:") and len(err.strip().splitlines()) == 1
    assert not out.exists()


@pytest.mark.parametrize("verb", ["edit", "retime", "compress", "concat", "blend", "plot"])
def test_every_editing_verb_has_help_with_an_example(verb, capsys):
    with pytest.raises(SystemExit) as done:
        main([verb, "--help"])
    assert done.value.code == 0
    text = capsys.readouterr().out
    assert f"example: track {verb} " in text and "--json" in text
