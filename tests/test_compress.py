"""The compression filter: bounds kept (max, area, position), the paper's method, the verb, a library."""

import json

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import simpson

from trackcore import formats
from trackcore.cli import main
from trackcore.compress import _span_edges, body_height, compress, measure, position_error
from trackcore.display import resolve_tolerance
from trackcore.errors import ParameterError
from trackcore.sequence import Sequence
from trackcore.track import SlopeMode, Track


@pytest.fixture(scope="module")
def cmu(bvh_dir):
    return formats.read(bvh_dir / "cmu_01_01.bvh")


@pytest.fixture(scope="module")
def walk(bvh_dir):
    return formats.read(bvh_dir / "walk01_zxy.bvh")


def sampled(values, rate=100.0):
    values = np.asarray(values, dtype=float).reshape(len(values), -1)
    times = np.arange(values.shape[0]) / rate
    return Sequence.from_frames(times, [f"t{j}" for j in range(values.shape[1])], values, rate=rate)


@st.composite
def signals(draw):
    """Sums of a few sines plus a little noise, sampled at 100 Hz."""
    count = draw(st.integers(30, 300))
    t = np.arange(count) / 100.0
    out = np.zeros(count)
    for _ in range(draw(st.integers(1, 3))):
        out += draw(st.floats(0.1, 3.0)) * np.sin(draw(st.floats(0.2, 8.0)) * t + draw(st.floats(0, 6)))
    seed = draw(st.integers(0, 2 ** 16))
    return out + np.random.default_rng(seed).normal(0.0, draw(st.sampled_from([0.0, 1e-3, 1e-2])), count)


@settings(max_examples=40, deadline=None)
@given(signals(), st.sampled_from([1e-3, 1e-2, 0.1]), st.sampled_from(["refit", "track1994"]),
       st.sampled_from([1024, 16]))
def test_the_max_metric_is_a_guaranteed_bound(signal, tolerance, method, span):
    sequence = sampled(signal)
    out = compress(sequence, tolerance, method=method, metric="max", span=span)
    error = np.abs(out.sample(sequence.times, ["t0"])[:, 0] - signal)
    assert error.max() <= tolerance * (1 + 1e-9)
    assert out.key_count() <= sequence.key_count()
    track = out.track("t0")
    assert track.times[0] == sequence.start and track.times[-1] == sequence.end
    assert np.array_equal(track.values, signal[np.searchsorted(sequence.times, track.times)])  # keys on samples


@settings(max_examples=25, deadline=None)
@given(signals(), st.sampled_from([1e-3, 1e-2]), st.sampled_from([1024, 16]))
def test_track1994_meets_the_area_criterion_on_every_segment(signal, tolerance, span):
    sequence = sampled(signal)
    out = compress(sequence, tolerance, method="track1994", metric="area", span=span)
    times = sequence.times
    error = np.abs(out.sample(times, ["t0"])[:, 0] - signal)
    keys = np.searchsorted(times, out.track("t0").times)
    for a, b in zip(keys[:-1], keys[1:]):
        if b - a >= 2:
            area = simpson(error[a:b + 1], x=times[a:b + 1]) / (times[b] - times[a])
            assert area <= tolerance * (1 + 1e-9)


def test_constant_and_linear_tracks_keep_their_two_end_keys():
    t = np.arange(200) / 100.0
    sequence = sampled(np.column_stack([np.full(200, 0.3), 2.0 * t - 1.0]))
    for method in ("refit", "track1994"):
        out = compress(sequence, 1e-6, method=method, metric="max")
        assert len(out.track("t0")) == 2 and len(out.track("t1")) == 2
        np.testing.assert_allclose(out.sample(sequence.times), sequence.sample(sequence.times), atol=1e-9)
    paper = compress(sequence, 1e-6, method="track1994", metric="max")
    assert paper.track("t1").modes[0] == SlopeMode.LINEAR  # a linear subset, kept as a line


def test_refit_keeps_fewer_keys_than_the_papers_method_on_mocap(walk):
    tolerance = resolve_tolerance(walk.hierarchy, walk.sequence.names, 0.5, "max")
    refit = compress(walk.sequence, tolerance, method="refit", metric="max")
    paper = compress(walk.sequence, tolerance, method="track1994", metric="max")
    for out in (refit, paper):
        report = measure(walk.sequence, out)
        assert all(report.max_value_error[n] <= tolerance[n] * (1 + 1e-9) for n in walk.sequence.names)
    assert refit.key_count() < paper.key_count() < walk.sequence.key_count()


def test_position_error_is_the_largest_distance_of_each_point_and_zero_for_the_same_poses(cmu):
    from trackcore.kinematics import positions

    h = cmu.hierarchy
    pose = cmu.sequence.sample(cmu.sequence.times[:40], h.dofs)
    moved = pose + np.random.default_rng(1).normal(0.0, 0.05, pose.shape)
    error = position_error(h, pose, moved)
    distance = np.linalg.norm(positions(h, pose, nodes=range(len(h))) - positions(h, moved, nodes=range(len(h))),
                              axis=2).max(axis=0)
    assert error.size < len(h) and error.max() > 0 and np.all(np.isin(error, distance))
    assert np.array_equal(position_error(h, pose, pose.copy()), np.zeros(error.size))


def test_the_position_metric_bounds_every_joint_of_the_figure(cmu):
    bound = 0.01 * body_height(cmu.hierarchy)
    out = compress(cmu.sequence, bound, metric="position", hierarchy=cmu.hierarchy)
    times = cmu.sequence.times
    worst = position_error(cmu.hierarchy, cmu.sequence.sample(times, cmu.hierarchy.dofs),
                           out.sample(times, cmu.hierarchy.dofs))
    assert worst.max() <= bound
    assert worst.max() > 0.5 * bound  # the bound is used, not wasted
    assert out.key_count() < 0.15 * cmu.sequence.key_count()
    for group in cmu.hierarchy.groups:  # the DOFs of a joint are keyed at the same instants
        names = [cmu.hierarchy.nodes[i].name for i in group.nodes if cmu.hierarchy.dof_of_node[i] >= 0]
        instants = [tuple(out.track(n).times) for n in names]
        assert all(i == instants[0] for i in instants)


def test_a_long_take_compressed_in_spans_keeps_the_bound_with_c1_keys_across_them(cmu):
    h, sequence = cmu.hierarchy, cmu.sequence
    bound = 0.01 * body_height(h)
    whole = compress(sequence, bound, metric="position", hierarchy=h, span=10 ** 6)
    spans = compress(sequence, bound, metric="position", hierarchy=h, span=256)  # 11 spans of 250 frames
    report = measure(sequence, spans, h)
    assert report.max_position_error <= bound
    assert 0.8 * whole.key_count() <= spans.key_count() <= 1.05 * whole.key_count()  # as few keys as in one span
    edges = _span_edges(sequence.times.size, 256)
    assert edges.size == 12
    inner = sequence.times[edges[1:-1]]
    for name in sequence.names:  # every track keyed at every boundary, with the sample's value and slope
        track = spans.track(name)
        at = np.searchsorted(track.times, inner)
        assert np.array_equal(track.times[at], inner) and np.all(track.modes[at] == SlopeMode.FREE)
        assert np.array_equal(track.values[at], sequence.channels[name].values[edges[1:-1]])
        assert np.array_equal(track.slopes[at], sequence.channels[name].slopes[edges[1:-1]])
    step = 1e-6 * np.diff(sequence.times[:2])  # the curves' slope on either side of each boundary: C1
    before = spans.sample(inner - step, sequence.names, derivative=True)
    after = spans.sample(inner + step, sequence.names, derivative=True)
    scale = np.abs(spans.sample(inner, sequence.names, derivative=True)).max(axis=0) + 1.0
    assert np.abs(after - before).max(axis=0).max() < 1e-3 * scale.min()


def test_a_compression_measured_in_spans_gives_the_figures_of_one_pass(cmu):
    out = compress(cmu.sequence, 0.01 * body_height(cmu.hierarchy), metric="position", hierarchy=cmu.hierarchy)
    one, spans = measure(cmu.sequence, out, cmu.hierarchy, span=10 ** 6), measure(cmu.sequence, out, cmu.hierarchy,
                                                                                   span=300)
    assert spans.max_position_error == one.max_position_error > 0
    assert spans.max_value_error == one.max_value_error
    assert spans.mean_value_error == pytest.approx(one.mean_value_error, rel=1e-12)


def test_tolerances_as_people_give_them(walk):
    h, names = walk.hierarchy, walk.sequence.names
    assert resolve_tolerance(h, names, "1%", "position") == pytest.approx(0.01 * body_height(h))
    per_track = resolve_tolerance(h, names, 2, "max")
    assert per_track["LeftLeg.Xrotation"] == pytest.approx(np.radians(2)) and per_track["Hips.Xposition"] == 2
    with pytest.raises(ParameterError, match="percentage"):
        resolve_tolerance(h, names, "1%", "max")
    with pytest.raises(ParameterError, match="positive"):
        resolve_tolerance(h, names, "-1", "max")
    with pytest.raises(ParameterError, match="hierarchy"):
        compress(walk.sequence, 1.0, metric="position")
    with pytest.raises(ParameterError, match="method"):
        compress(walk.sequence, 1.0, method="zip")


def test_cli_compress_json(bvh_dir, tmp_path, capsys):
    out = tmp_path / "walk.trk"
    assert main(["compress", str(bvh_dir / "walk01_zxy.bvh"), str(out), "--tolerance", "1%", "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    for field in ("keys_before", "keys_after", "kept_ratio", "max_value_error_deg", "mean_value_error_deg",
                  "max_value_error_units", "mean_value_error_units", "max_position_error", "body_height"):
        assert field in report
    assert report["keys_after"] < report["keys_before"]
    assert report["max_position_error"] <= 0.01 * report["body_height"]
    again = formats.read(out)
    assert again.sequence.key_count() == report["keys_after"]


def test_cli_compress_with_the_papers_method_and_a_refusal_to_write_keys_as_bvh(bvh_dir, tmp_path, capsys):
    out = tmp_path / "walk.trk"
    assert main(["compress", str(bvh_dir / "walk01_zxy.bvh"), str(out), "--method", "track1994",
                 "--metric", "area", "--tolerance", "0.2"]) == 0
    assert "keys" in capsys.readouterr().out
    assert formats.read(out).sequence.key_count() < formats.read(bvh_dir / "walk01_zxy.bvh").sequence.key_count()
    assert main(["compress", str(bvh_dir / "walk01_zxy.bvh"), str(tmp_path / "walk.bvh")]) == 2
    err = capsys.readouterr().err
    assert "not keys" in err and "write .trk" in err and not (tmp_path / "walk.bvh").exists()


def test_cli_compress_errors_are_one_line(bvh_dir, tmp_path, capsys):
    code = main(["compress", str(bvh_dir / "walk01_zxy.bvh"), str(tmp_path / "x.trk"), "--tolerance", "abc"])
    err = capsys.readouterr().err
    assert code == 2 and err.startswith("track: error:") and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "x.trk").exists()


def test_cli_compress_a_library_skips_a_bad_file(bvh_dir, tmp_path, capsys):
    library = tmp_path / "library"
    (library / "walks").mkdir(parents=True)
    (library / "walks" / "walk.bvh").write_bytes((bvh_dir / "walk01_zxy.bvh").read_bytes())
    (library / "simple.bvh").write_bytes((bvh_dir / "simple_2joint.bvh").read_bytes())
    (library / "broken.bvh").write_text("HIERARCHY\nROOT Hips\n{\n")
    (library / "notes.txt").write_text("not motion")
    out = tmp_path / "compressed"
    code = main(["compress", str(library), str(out), "--jobs", "2", "--json"])
    report = json.loads(capsys.readouterr().out)
    assert code == 1 and report["count"] == 3 and report["failed"] == 1
    status = {r["input"].split("/")[-1]: r for r in report["files"]}
    assert status["broken.bvh"]["status"] == "error" and "broken.bvh" in status["broken.bvh"]["error"]
    assert status["walk.bvh"]["status"] == "ok" and status["walk.bvh"]["keys_after"] > 0
    assert (out / "walks" / "walk.trk").is_file() and (out / "simple.trk").is_file()  # .trk holds the keys
    assert not (out / "broken.trk").exists()


def test_library_summary_table_when_piped(bvh_dir, tmp_path, capsys):
    library = tmp_path / "library"
    library.mkdir()
    (library / "walk.bvh").write_bytes((bvh_dir / "walk01_zxy.bvh").read_bytes())
    assert main(["compress", str(library), str(tmp_path / "out"), "--jobs", "1"]) == 0
    captured = capsys.readouterr()
    assert "walk.bvh" in captured.out and "1 files, 0 failed" in captured.out
    assert captured.err == ""  # no progress bar when not on a terminal


def test_a_sparse_authored_track_is_never_given_more_keys():
    times = np.arange(101) / 100.0
    authored = Track([0.0, 0.37, 1.0], [0.0, 2.0, 1.0], modes="clamped")
    sequence = Sequence.from_tracks({"authored": authored, "dense": Track(times, np.sin(5 * times))}, rate=100)
    out = compress(sequence, 1e-4)
    assert len(out.track("authored")) == 3
    np.testing.assert_array_equal(out.track("authored")(times), authored(times))
    assert len(out.track("dense")) < len(times)


def test_the_progress_bar_draws_on_a_terminal_only():
    import io

    from trackcore.library import FileResult, ProgressBar

    class Terminal(io.StringIO):
        def isatty(self):
            return True

    screen, pipe = Terminal(), io.StringIO()
    result = FileResult("a/walk.bvh", "b/walk.bvh", "ok")
    for stream in (screen, pipe):
        bar = ProgressBar(stream, width=10)
        bar(1, 2, result)
        bar(2, 2, result)
    assert "[#####.....] 1/2 walk.bvh" in screen.getvalue() and screen.getvalue().endswith("\n")
    assert pipe.getvalue() == ""


def test_every_shared_mocap_file_compresses_within_the_bound(bvh_dir, tmp_path, capsys):
    out = tmp_path / "all"
    assert main(["compress", str(bvh_dir), str(out), "--jobs", "2", "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["failed"] == 0 and report["count"] >= 8
    for record in report["files"]:
        assert record["keys_after"] <= record["keys_before"]
        if record["max_position_error"] is not None:
            assert record["max_position_error"] <= 0.01 * record["body_height"] * (1 + 1e-9)
        assert formats.read(record["output"]).hierarchy.dofs == formats.read(record["input"]).hierarchy.dofs


@pytest.mark.parametrize("method", ["refit", "track1994"])
def test_the_position_metric_on_the_built_in_humanoid(humanoid, method):
    times = np.arange(400) / 100.0
    rng = np.random.default_rng(7)
    values = np.column_stack([0.3 * np.sin(rng.uniform(1, 6) * times + rng.uniform(0, 6)) for _ in humanoid.dofs])
    sequence = Sequence.from_frames(times, humanoid.dofs, values, rate=100)
    bound = 0.01 * body_height(humanoid)
    out = compress(sequence, bound, method=method, metric="position", hierarchy=humanoid)
    report = measure(sequence, out, humanoid)
    assert report.max_position_error <= bound
    assert report.keys_after < 0.1 * report.keys_before


def test_a_library_with_a_malformed_tolerance_is_one_error(bvh_dir, tmp_path, capsys):
    code = main(["compress", str(bvh_dir), str(tmp_path / "out"), "--metric", "max", "--tolerance", "2%"])
    err = capsys.readouterr().err
    assert code == 2 and err.startswith("track: error:") and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "out").exists()
