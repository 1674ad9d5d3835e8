"""`track trim`: the kept span of every curve equals the original, whatever the keys' slope modes."""

import json

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from trackcore import formats
from trackcore.cli import main
from trackcore.errors import EditError
from trackcore.sequence import Sequence
from trackcore.track import SlopeMode, Track
from trackcore.trim import trim


@st.composite
def sequences(draw):
    """Two tracks on different key times, with every slope mode, tension and free slopes."""
    tracks = {}
    for name in ("a", "b"):
        count = draw(st.integers(1, 7))
        gaps = draw(st.lists(st.floats(0.01, 1.0), min_size=count - 1, max_size=count - 1))
        times = draw(st.floats(-1, 1)) + np.concatenate([[0.0], np.cumsum(gaps)])
        values = draw(st.lists(st.floats(-5, 5), min_size=count, max_size=count))
        slopes = draw(st.lists(st.floats(-5, 5), min_size=count, max_size=count))
        modes = draw(st.lists(st.sampled_from(list(SlopeMode)), min_size=count, max_size=count))
        tension = draw(st.floats(-1, 1))
        tracks[name] = Track(times, values, slopes, np.array(modes, np.int8), tension)
    return Sequence.from_tracks(tracks, rate=25)


@settings(max_examples=200, deadline=None)
@given(sequences(), st.floats(0, 1), st.floats(0, 1))
def test_the_trimmed_curves_equal_the_original_on_the_span(sequence, u, w):
    if sequence.duration < 0.01:
        return
    start = sequence.start + min(u, w) * sequence.duration
    end = sequence.start + max(u, w) * sequence.duration
    if end - start < 0.002:
        return
    trimmed = trim(sequence, start, end)
    assert trimmed.start == pytest.approx(start, abs=5e-4) and trimmed.end == pytest.approx(end, abs=5e-4)
    # stepped segments jump at their end key: compare inside the span, away from key instants
    keys = sequence.times
    probe = np.linspace(max(start, trimmed.start), min(end, trimmed.end), 301)
    probe = probe[np.min(np.abs(probe[:, None] - keys[None]), axis=1) > 1e-6]
    scale = 1 + np.abs(sequence.sample(probe)).max() if probe.size else 1
    assert np.abs(trimmed.sample(probe) - sequence.sample(probe)).max(initial=0) <= 1e-9 * scale
    shifted = trim(sequence, start, end, rebase=True)
    assert shifted.start == 0.0
    assert np.allclose(shifted.sample(probe - trimmed.start), trimmed.sample(probe), atol=1e-9 * scale)


def test_a_real_file_trimmed_matches_the_original_and_the_input_is_untouched(bvh_dir, tmp_path):
    source = bvh_dir / "walk01_zxy.bvh"
    before = source.read_bytes()
    out = tmp_path / "step.trk"
    assert main([ "trim", str(source), str(out), "--from", "0.52", "--to", "2.2"]) == 0
    original, trimmed = formats.read(source).sequence, formats.read(out).sequence
    probe = np.linspace(0.52, 2.2, 500)
    assert np.abs(trimmed.sample(probe) - original.sample(probe)).max() < 1e-9
    assert (trimmed.start, trimmed.end) == (0.52, 2.2)
    assert source.read_bytes() == before


def test_frames_select_a_to_b_excluded_and_json_reports_them(bvh_dir, tmp_path, capsys):
    out = tmp_path / "part.bvh"
    assert main(["trim", str(bvh_dir / "walk01_zxy.bvh"), str(out), "--frames", "10:50", "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["frames"] == 40
    original = formats.read(bvh_dir / "walk01_zxy.bvh")
    kept = formats.read(out)
    assert kept.sequence.times.size == 40
    rows = original.sequence.frames()[1][10:50]
    assert np.abs(kept.sequence.frames()[1] - rows).max() < 1e-5  # BVH keeps 6 decimals (degrees)


@pytest.mark.parametrize("arguments, message", [
    (["--from", "2", "--to", "1"], "must run forward"),
    (["--from", "50", "--to", "60"], "outside the sequence"),
    (["--frames", "3:4"], "at least two"),
    (["--frames", "a:b"], "expected A:B"),
    (["--frames", "1:9", "--from", "0"], "not both"),
])
def test_bad_spans_are_one_line_errors(bvh_dir, tmp_path, capsys, arguments, message):
    out = tmp_path / "never.bvh"
    assert main(["trim", str(bvh_dir / "walk01_zxy.bvh"), str(out), *arguments]) == 2
    error = capsys.readouterr().err.strip().splitlines()
    assert error[-1].startswith("track: error:") and message in error[-1]
    assert not out.exists()


def test_a_track_keyed_once_or_before_the_span_holds_its_value():
    sequence = Sequence.from_tracks({"early": Track([0.0, 0.5], [1.0, 2.0]), "once": Track([3.0], [7.0]),
                                     "long": Track([0.0, 4.0], [0.0, 4.0])})
    trimmed = trim(sequence, 1.0, 2.0)
    assert np.allclose(trimmed.sample([1.0, 1.5, 2.0], ["early", "once"]), [[2, 7]] * 3)
    assert np.allclose(trimmed.sample([1.0, 1.5, 2.0], ["long"]).ravel(), sequence.sample([1, 1.5, 2], ["long"]).ravel())
    with pytest.raises(EditError):
        trim(Sequence(np.zeros(0), {}), 0, 1)


def test_a_cut_just_before_a_steep_key_moves_onto_it_for_every_track():
    """Found by the property test: a key 0.47 ms after the cut was taken as the cut's key by one track only,
    which then started later than the others and lost the curve before it."""
    steep = Track([0.0, 0.01, 0.02, 0.03, 0.04, 0.05], [0, 0, 0, 1, 0, 0], [0, 0, 50, 0, -50, 0],
                  np.full(6, SlopeMode.CARDINAL, np.int8))
    sequence = Sequence.from_tracks({"steep": steep, "held": Track([0.0], [0.0])}, rate=25)
    trimmed = trim(sequence, 0.01953125, 0.05)
    assert trimmed.start == 0.02 and trimmed.track("held").start == 0.02
    probe = np.linspace(0.02, 0.05, 301)
    assert np.abs(trimmed.sample(probe) - sequence.sample(probe)).max() <= 1e-12
