"""Pictures: `track plot` and the plot API write PNGs of the expected size that are not blank."""

import json

import numpy as np
import pytest
from matplotlib import image

from trackcore import formats
from trackcore.cli import main
from trackcore.errors import EditError, ParameterError
from trackcore.plot import default_tracks, joint_paths, plot_paths, plot_tracks, track_figure_size
from trackcore.sequence import Sequence
from trackcore.track import Track


def picture(path):
    pixels = image.imread(path)
    return pixels[..., :3]


def assert_drawn(path, width, height):
    pixels = picture(path)
    assert pixels.shape[:2] == (height, width)
    colours = np.unique((pixels.reshape(-1, 3) * 255).astype(np.uint8), axis=0)
    assert len(colours) > 20  # curves, markers, text: more than a blank canvas
    assert (pixels < 0.9).any(axis=2).mean() > 0.01  # a share of the pixels is inked


def test_track_plot_has_one_row_per_track(tmp_path):
    sequence = Sequence.from_tracks({"a": Track([0, 1, 2], [0, 1, 0]), "b": Track([0, 2], [1, 3])})
    info = plot_tracks(sequence, ["a", "b"], tmp_path / "ab.png")
    assert (info["width"], info["height"]) == track_figure_size(2)
    assert_drawn(tmp_path / "ab.png", *track_figure_size(2))


def test_a_plot_differs_with_its_data(tmp_path):
    one = Sequence.from_tracks({"a": Track([0, 1, 2], [0, 1, 0])})
    two = Sequence.from_tracks({"a": Track([0, 1, 2], [0, -3, 5])})
    plot_tracks(one, ["a"], tmp_path / "one.png")
    plot_tracks(two, ["a"], tmp_path / "two.png")
    assert not np.array_equal(picture(tmp_path / "one.png"), picture(tmp_path / "two.png"))


def test_plot_checks_its_inputs(tmp_path):
    sequence = Sequence.from_tracks({"a": Track([0, 1], [0, 1])})
    with pytest.raises(EditError, match="no track named 'zz'"):
        plot_tracks(sequence, ["zz"], tmp_path / "x.png")
    many = Sequence.from_tracks({f"t{k}": Track([0, 1], [0, k]) for k in range(30)})
    with pytest.raises(ParameterError, match="at most 24"):
        plot_tracks(many, many.names, tmp_path / "x.png")
    with pytest.raises(ParameterError, match="PNG"):
        plot_tracks(sequence, ["a"], tmp_path / "x.jpg")
    assert not (tmp_path / "x.png").exists()


def test_default_tracks_are_those_that_move_most(bvh_dir):
    motion = formats.read(bvh_dir / "walk01_zxy.bvh")
    chosen = default_tracks(motion.sequence, motion.hierarchy)
    assert len(chosen) == 4
    spans = {n: np.ptp(motion.sequence.channels[n].values) for n in motion.sequence.names}
    rotations = [n for n in motion.sequence.names if n.endswith("rotation")]
    smallest_chosen = min(np.degrees(spans[n]) for n in chosen if n in rotations)
    assert all(np.degrees(spans[n]) <= smallest_chosen for n in rotations if n not in chosen)


def test_paths_of_the_feet(bvh_dir, tmp_path):
    motion = formats.read(bvh_dir / "walk01_zxy.bvh")
    feet = joint_paths(motion, ["LeftFoot", "RightFoot"])
    assert feet["LeftFoot"].shape == (motion.sequence.frame_times().size, 3)
    assert np.ptp(feet["LeftFoot"][:, 2]) > 10  # the walk goes somewhere
    info = plot_paths(feet, tmp_path / "feet.png", width=640, height=480)
    assert_drawn(tmp_path / "feet.png", 640, 480)
    assert info["width"] == 640
    with pytest.raises(ParameterError, match="plane"):
        plot_paths(feet, tmp_path / "bad.png", plane="xw")


def test_cli_plot_compare_with_slopes(bvh_dir, tmp_path, capsys):
    source = bvh_dir / "walk01_zxy.bvh"
    compressed = tmp_path / "walk.trk"
    assert main(["compress", str(source), str(compressed)]) == 0
    out = tmp_path / "fig.png"
    assert main(["plot", str(source), "--compare", str(compressed), "--dofs", "LeftLeg.Xrotation,RightLeg.Xrotation",
                 "--slopes", "--out", str(out), "--json"]) == 0
    info = json.loads(capsys.readouterr().out.splitlines()[-1])
    assert info["dofs"] == ["LeftLeg.Xrotation", "RightLeg.Xrotation"]
    assert_drawn(out, *track_figure_size(2))


def test_cli_plot_size_and_errors(bvh_dir, tmp_path, capsys):
    source = str(bvh_dir / "walk01_zxy.bvh")
    out = tmp_path / "small.png"
    assert main(["plot", source, "--out", str(out), "--width", "800", "--height", "600"]) == 0
    assert_drawn(out, 800, 600)
    code = main(["plot", source, "--dofs", "Nope", "--out", str(tmp_path / "x.png")])
    err = capsys.readouterr().err
    assert code == 2 and err.startswith("track: error:") and len(err.strip().splitlines()) == 1
