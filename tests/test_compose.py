"""Concatenation, blending and the Euler filter, from Python and from `track concat` / `track blend`."""

import json
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from trackcore import formats
from trackcore.cli import main
from trackcore.compose import blend, blend_weight, concat, repeat, root_heading, rotational_tracks
from trackcore.errors import EditError, ParameterError
from trackcore.euler import _filter_triple, euler_filter
from trackcore.kinematics import axis_rotations, positions
from trackcore.sequence import Sequence
from trackcore.track import Track


@pytest.fixture(scope="module")
def walk(bvh_dir):
    return formats.read(bvh_dir / "walk01_zxy.bvh")


def periodic(period=1.0, rate=50.0):
    """One period of a smooth loop: the last key repeats the first, slopes included."""
    times = np.arange(int(period * rate) + 1) / rate
    w = 2 * np.pi / period
    values = np.column_stack([np.sin(w * times), 0.5 * np.cos(2 * w * times)])
    slopes = np.column_stack([w * np.cos(w * times), -w * np.sin(2 * w * times)])
    return Sequence.from_frames(times, ["a", "b"], values, slopes, rate=rate)


@pytest.mark.parametrize("doublings", [1, 2, 3])
def test_self_concatenation_gives_2_to_the_n_periods(doublings):
    loop = periodic()
    out = repeat(loop, doublings)
    copies = 2 ** doublings
    assert out.duration == pytest.approx(copies * loop.duration)
    assert len(out.track("a")) == copies * (len(loop.track("a")) - 1) + 1  # end keys merged
    probe = np.linspace(0.0, loop.duration, 97)
    for k in range(copies):
        np.testing.assert_allclose(out.sample(probe + k * loop.duration), loop.sample(probe), atol=1e-12)


def test_concatenating_a_sequence_with_itself_leaves_it_unchanged():
    loop = periodic()
    before = loop.sample(loop.times).copy()
    out = concat(loop, loop)
    assert out is not loop and np.array_equal(loop.sample(loop.times), before)
    assert out.end == pytest.approx(2 * loop.end)


def test_absolute_concat_with_a_delay_and_disjoint_tracks():
    a = Sequence.from_tracks({"x": Track([0.0, 1.0], [0.0, 1.0]), "only_a": Track([0.0, 1.0], [5.0, 5.0])})
    b = Sequence.from_tracks({"x": Track([0.0, 2.0], [3.0, 4.0]), "only_b": Track([0.0, 2.0], [7.0, 8.0])})
    out = concat(a, b, delay=0.5)
    assert list(out.track("x").times) == [0.0, 1.0, 1.5, 3.5]
    assert list(out.track("x").values) == [0.0, 1.0, 3.0, 4.0]
    assert list(out.track("only_b").times) == [1.5, 3.5] and list(out.track("only_a").times) == [0.0, 1.0]


def test_coincident_end_keys_merge_into_one_continuous_key():
    a = Sequence.from_tracks({"x": Track([0.0, 1.0], [0.0, 1.0], [1.0, 2.0])})
    b = Sequence.from_tracks({"x": Track([0.0, 1.0], [3.0, 4.0], [4.0, 1.0])})
    track = concat(a, b).track("x")
    assert list(track.times) == [0.0, 1.0, 2.0]
    assert track.values[1] == 2.0 and track.slopes[1] == 3.0
    probe = np.array([1.0 - 1e-9, 1.0 + 1e-9])
    assert abs(np.diff(track(probe))[0]) < 1e-6


def test_overlap_raises_and_points_to_blend():
    loop = periodic()
    with pytest.raises(EditError, match="use blend"):
        concat(loop, loop, delay=-0.1)
    with pytest.raises(ParameterError, match="mode"):
        concat(loop, loop, mode="sideways")


def test_relative_concat_continues_the_root_and_turns_its_path():
    path = np.column_stack([np.linspace(0, 2, 21), np.zeros(21), np.linspace(0.1, 0.1 + np.pi / 2, 21)])
    times = np.linspace(0, 2, 21)
    walk = Sequence.from_frames(times, ["x", "z", "yaw"], path)
    out = concat(walk, walk, mode="relative", tracks=["x", "z", "yaw"], heading=("x", "z", "yaw"))
    end = out.sample([out.end])[0]
    # the second walk starts where the first ended, turned by the yaw gained (pi/2): 2 along -Z
    np.testing.assert_allclose(end[:2], [2.0, -2.0], atol=1e-9)
    assert end[2] == pytest.approx(0.1 + np.pi)
    joint = out.sample([walk.end - 1e-6, walk.end + 1e-6])
    assert np.abs(np.diff(joint, axis=0)).max() < 1e-4


def test_relative_concat_on_mocap_keeps_the_root_path_continuous(walk):
    heading = root_heading(walk.hierarchy)
    assert heading == ("Hips.Xposition", "Hips.Zposition", "Hips.Yrotation")
    out = concat(walk.sequence, walk.sequence, mode="relative", tracks=list(heading), heading=heading)
    seam = walk.sequence.end
    step = walk.sequence.sample([seam - 1 / walk.sequence.rate, seam])
    across = out.sample([seam, seam + 1 / walk.sequence.rate], list(heading))
    typical = np.abs(np.diff(step[:, [0, 2]], axis=0)).max()
    assert np.abs(np.diff(across[:, :2], axis=0)).max() < 3 * typical + 1e-9


@settings(max_examples=50, deadline=None)
@given(st.floats(0.0, 1.0), st.floats(0.0, 1.0))
def test_the_blend_weight_is_a_monotone_cubic_step(u, v):
    w, dw = blend_weight([u, v])
    assert w[0] == pytest.approx(3 * u * u - 2 * u ** 3)
    assert (w[0] - w[1]) * (u - v) >= -1e-15 and np.all(dw >= 0)
    assert blend_weight(0.0)[0] == 0.0 and blend_weight(1.0)[0] == 1.0 and blend_weight(0.0)[1] == 0.0


def test_blend_is_exactly_a_before_and_b_after():
    a = Sequence.from_tracks({"x": Track(np.linspace(0, 4, 9), np.sin(np.linspace(0, 4, 9)))})
    b = Sequence.from_tracks({"x": Track(np.linspace(0, 3, 7), np.cos(np.linspace(0, 3, 7)) + 2)})
    out = blend(a, b, 2.2, 3.4, rate=50)
    before = np.linspace(0.0, 2.2, 200)
    after = np.linspace(3.4, 2.2 + 3.0, 200)
    np.testing.assert_allclose(out.track("x")(before), a.track("x")(before), rtol=0, atol=1e-12)
    np.testing.assert_allclose(out.track("x")(after), b.track("x")(after - 2.2), rtol=0, atol=1e-12)
    zone = np.linspace(2.2, 3.4, 61)
    w = blend_weight((zone - 2.2) / 1.2)[0]
    expected = (1 - w) * a.track("x")(zone) + w * b.track("x")(zone - 2.2)
    np.testing.assert_allclose(out.track("x")(zone), expected, atol=2e-4)
    assert out.end == pytest.approx(5.2)


def test_blend_takes_the_shorter_arc_for_rotations():
    a = Sequence.from_tracks({"r": Track([0.0, 2.0], [np.radians(170), np.radians(170)], [0.0, 0.0])})
    b = Sequence.from_tracks({"r": Track([0.0, 2.0], [np.radians(-170), np.radians(-170)], [0.0, 0.0])})
    out = blend(a, b, 1.0, 2.0, rotational={"r"}, rate=50).track("r")
    middle = np.degrees(out(1.5))
    assert middle == pytest.approx(180.0, abs=0.05)  # through 180, not through 0
    straight = blend(a, b, 1.0, 2.0, rate=50).track("r")
    assert np.degrees(straight(1.5)) == pytest.approx(0.0, abs=0.05)


def test_blend_checks_its_zone():
    loop = periodic()
    with pytest.raises(EditError, match="empty"):
        blend(loop, loop, 0.5, 0.5)
    with pytest.raises(EditError, match="within the first"):
        blend(loop, loop, 0.5, 1.5)


def test_the_two_euler_triples_are_the_same_rotation():
    rng = np.random.default_rng(3)
    axes = np.eye(3)[[2, 0, 1]]  # Z, X, Y as in many BVH files
    for a, b, c in rng.uniform(-np.pi, np.pi, (20, 3)):
        def rotation(angles):
            r = axis_rotations(axes, np.asarray(angles)[:, None])[:, 0]
            return r[0] @ r[1] @ r[2]
        np.testing.assert_allclose(rotation([a, b, c]), rotation([a + np.pi, np.pi - b, c + np.pi]), atol=1e-12)


def test_the_filter_removes_turns_and_flips_but_not_the_pose(walk):
    triple = np.column_stack([np.linspace(0, 1, 50), np.linspace(0, 0.5, 50), np.linspace(0, -1, 50)])
    broken = triple.copy()
    broken[20:] += [2 * np.pi, 0.0, -2 * np.pi]
    broken[35:] = np.column_stack([broken[35:, 0] + np.pi, np.pi - broken[35:, 1], broken[35:, 2] + np.pi])
    fixed, _ = _filter_triple(broken, np.zeros_like(broken))
    np.testing.assert_allclose(fixed, triple, atol=1e-12)
    hierarchy, name = walk.hierarchy, "LeftLeg.Xrotation"
    turned = walk.sequence.channel(name)
    sequence = walk.sequence.replace(channels={**walk.sequence.channels, name: replace(
        turned, values=turned.values + np.where(np.arange(turned.values.size) >= 30, 2 * np.pi, 0.0))})
    filtered = euler_filter(sequence, hierarchy)
    assert np.abs(np.diff(filtered.track(name).values)).max() < np.pi
    times = sequence.times
    np.testing.assert_allclose(positions(hierarchy, filtered.sample(times, hierarchy.dofs)),
                               positions(hierarchy, sequence.sample(times, hierarchy.dofs)), atol=1e-9)


def test_cli_concat_and_blend(walk, bvh_dir, tmp_path, capsys):
    source = str(bvh_dir / "walk01_zxy.bvh")
    out = tmp_path / "four.trk"
    assert main(["concat", source, source, str(out), "--mode", "relative", "--repeat", "1", "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["duration_s"] == pytest.approx(4 * walk.sequence.duration)
    four = formats.read(out).sequence
    assert four.duration == pytest.approx(4 * walk.sequence.duration)
    floor = ["Hips.Xposition", "Hips.Zposition"]
    one = np.linalg.norm(np.diff(walk.sequence.sample([walk.sequence.start, walk.sequence.end], floor), axis=0))
    far = np.linalg.norm(np.diff(four.sample([four.start, four.end], floor), axis=0))
    assert far > 3.5 * one  # the walk goes on from where it stopped, four times
    code = main(["concat", source, source, str(tmp_path / "no.trk"), "--delay", "-1"])
    assert code == 2 and "use blend" in capsys.readouterr().err
    blended = tmp_path / "blend.trk"
    assert main(["blend", source, source, str(blended), "--overlap", "3:4", "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["end_s"] == pytest.approx(3.0 + walk.sequence.duration)
    motion = formats.read(blended)
    name = "LeftLeg.Xrotation"
    early = walk.sequence.times[walk.sequence.times < 2.9]
    np.testing.assert_allclose(motion.sequence.track(name)(early), walk.sequence.track(name)(early), atol=1e-12)
    assert main(["blend", source, source, str(blended), "--overlap", "4"]) == 2
    assert "T0:T1" in capsys.readouterr().err
    assert rotational_tracks(walk.hierarchy, [name, "Hips.Xposition"]) == {name}


def test_relative_blend_starts_b_from_where_a_is(walk):
    heading = root_heading(walk.hierarchy)
    sequence = walk.sequence
    out = blend(sequence, sequence, 2.0, 3.0, rotational=rotational_tracks(walk.hierarchy, sequence.names),
                mode="relative", tracks=list(heading), heading=heading)
    x = heading[0]
    zone = np.linspace(2.0, 3.0, 50)
    path = out.track(x)(zone)
    assert np.abs(np.diff(path)).max() < 3 * np.abs(np.diff(sequence.track(x)(zone))).max() + 1e-9
    assert out.track(x)(2.0) == pytest.approx(sequence.track(x)(2.0))
    absolute = blend(sequence, sequence, 2.0, 3.0)
    assert abs(absolute.track(x)(3.0) - sequence.track(x)(1.0)) < 1e-9  # B as it is, moved in time only
    with pytest.raises(ParameterError, match="mode"):
        blend(sequence, sequence, 2.0, 3.0, mode="sideways")
