"""`track demo`: the case study end to end, its files and the figures of its report."""

import json
import subprocess
import sys
import time

import numpy as np
import pytest

from trackcore import cli, formats

PNG = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def demo(tmp_path_factory):
    out = tmp_path_factory.mktemp("demo") / "track-demo"
    began = time.perf_counter()
    done = subprocess.run([sys.executable, "-m", "trackcore.cli", "demo", "--out", str(out)],
                          capture_output=True, text=True, timeout=120)
    return out, done, time.perf_counter() - began


def test_the_demo_runs_headless_well_under_a_minute_and_says_where_each_file_went(demo):
    out, done, seconds = demo
    assert done.returncode == 0, done.stderr
    assert seconds < 60
    report = json.loads((out / "report.json").read_text())
    printed = done.stdout
    for name in ("coach.bvh", "coach.trk", "report.json", "tracks_coach_vs_trainee.png", "foot_path.png",
                 "reach_wave.bvh"):
        assert (out / name).is_file(), name
        assert str(out / name) in printed, name
    assert "demo:" not in done.stderr  # no progress when not on a terminal
    assert report["walk"]["frames"] == formats.read(out / "coach.trk").sequence.frame_times().size


def test_the_coach_sinks_into_the_floor_and_the_trainee_does_not(demo):
    out, _, _ = demo
    report = json.loads((out / "report.json").read_text())
    assert report["coach"]["deepest_penetration_m"] > 0.01
    assert report["trainee"]["deepest_penetration_m"] <= 0.001
    assert report["correction"]["zone_m"] > 0  # corrected with a transition zone, not hard switching
    assert report["correction"]["after"]["violating_frames"] < report["correction"]["before"]["violating_frames"]
    trainee = formats.read(out / "trainee.bvh")
    assert trainee.sequence.frame_times().size == report["walk"]["frames"]


def test_the_correction_anticipates_and_switches_10x_more_smoothly_than_hard_switching(demo):
    out, done, _ = demo
    correction = json.loads((out / "report.json").read_text())["correction"]
    assert correction["lookahead_s"] > 0
    jumps = correction["velocity_jump_per_frame"]
    assert jumps["hard_switching_rad_s"] >= 10 * jumps["correction_rad_s"]
    assert jumps["times_smaller"] == jumps["hard_switching_rad_s"] / jumps["correction_rad_s"]
    assert f"{jumps['times_smaller']:.0f}x less than hard switching" in done.stdout


def test_the_compression_keeps_few_keys_within_its_bound(demo):
    out, _, _ = demo
    report = json.loads((out / "report.json").read_text())
    compression = report["compression"]
    assert compression["keys_after"] < compression["keys_before"] / 5
    assert compression["max_position_error"] <= 0.005 * 1.75 + 1e-9
    compressed = formats.read(out / "trainee_compressed.trk")
    assert compressed.sequence.key_count() == compression["keys_after"]


def test_the_planted_walk_beside_it_keeps_its_feet(demo):
    out, _, _ = demo
    planted = json.loads((out / "report.json").read_text())["planted_walk"]
    assert planted["deepest_penetration_m"] <= 0.005
    assert planted["largest_slide_on_floor_m"] <= 0.01
    assert planted["largest_velocity_jump_rad_s"] > 0
    assert formats.read(out / "walk_planted.bvh").sequence.frame_times().size == 401


def test_the_plots_are_pictures(demo):
    out, _, _ = demo
    for name in ("tracks_coach_vs_trainee.png", "tracks_compressed.png", "foot_path.png"):
        path = out / name
        assert path.read_bytes()[:8] == PNG and path.stat().st_size > 10_000


def test_demo_json_reports_files_and_figures(tmp_path, capsys):
    assert cli.main(["demo", "--out", str(tmp_path), "--duration", "1.5", "--json"]) == 0
    printed = json.loads(capsys.readouterr().out)
    assert printed["report"]["walk"]["frames"] == 151
    assert printed["output"] == str(tmp_path) and all(str(tmp_path) in path for path in printed["files"].values())


def test_the_gif_shows_coach_and_trainee_walking_side_by_side(demo):
    from matplotlib.colors import to_rgb
    from PIL import Image

    from trackcore.render import FLOOR

    out, done, _ = demo
    gif = out / "coach_trainee.gif"
    assert str(gif) in done.stdout
    frames = []
    with Image.open(gif) as image:
        for k in range(image.n_frames):
            image.seek(k)
            frames.append(np.asarray(image.convert("RGB")).astype(int))
    report = json.loads((out / "report.json").read_text())
    assert len(frames) == int(report["walk"]["duration_s"] * 20 + 1e-6) + 1  # 20 frames a second
    height, width, _ = frames[0].shape
    assert (width, height) == (960, 360)
    background, floor = frames[0][2, 2], np.round(np.array(to_rgb(FLOOR)) * 255)

    def figure(frame):
        return (np.abs(frame - background).max(axis=2) > 60) & (np.abs(frame - floor).max(axis=2) > 60)

    for half in (slice(0, width // 2), slice(width // 2, width)):  # a walker in each panel, moving
        ink = [figure(f[:, half]) for f in (frames[0], frames[-1])]
        assert ink[0].sum() > 200 and ink[1].sum() > 200
        assert np.nonzero(ink[1].any(axis=0))[0].mean() > np.nonzero(ink[0].any(axis=0))[0].mean() + 20
