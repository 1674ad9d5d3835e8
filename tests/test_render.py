"""`track render`: the outputs decode with the frame count asked for, and the figure's pixels move."""

import json
import os
import pty
import subprocess
import sys

import numpy as np
import pytest
from matplotlib.colors import to_rgb

from gltf_helpers import needed
from motions import humanoid_walk
from trackcore import formats
from trackcore.cli import main
from trackcore.render import BACKGROUND, FLOOR

BACK = np.round(np.array(to_rgb(BACKGROUND)) * 255)
GROUND = np.round(np.array(to_rgb(FLOOR)) * 255)


@pytest.fixture(scope="module")
def walk(tmp_path_factory):
    path = tmp_path_factory.mktemp("render") / "walk.trk"
    formats.write(path, humanoid_walk(duration=1.0, rate=50.0))
    return path


@pytest.fixture(scope="module")
def imageio():
    needed("imageio_ffmpeg", "render")
    return needed("imageio.v3", "render")


def figure_mask(frame):
    """Pixels that are neither the background nor the floor line."""
    pixels = frame[..., :3].astype(float)
    return (np.abs(pixels - BACK).max(axis=2) > 40) & (np.abs(pixels - GROUND).max(axis=2) > 40)


def centre(frame):
    rows, columns = np.nonzero(figure_mask(frame))
    return columns.mean(), rows.mean()


def test_a_gif_has_a_frame_per_output_instant_and_the_walker_moves_right(imageio, walk, tmp_path, capsys):
    out = tmp_path / "walk.gif"
    assert main(["render", str(walk), "--out", str(out), "--size", "320x240", "--fps", "20", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["frames"] == 21  # 1 s at 20 fps, both ends
    frames = imageio.imread(out, index=None)
    assert frames.shape[:3] == (21, 240, 320)
    first, last = centre(frames[0]), centre(frames[-1])
    assert last[0] - first[0] > 10  # the side camera sees the walk go left to right
    assert figure_mask(frames[0]).sum() > 300
    changed = [np.abs(frames[k].astype(int) - frames[k - 1]).max(axis=2) > 40 for k in range(1, len(frames))]
    assert all(c.sum() > 20 for c in changed)  # every frame shows a new pose


def test_an_mp4_decodes_to_its_frames_and_an_orbit_turns_the_figure(imageio, walk, tmp_path):
    out = tmp_path / "orbit.mp4"
    assert main(["render", str(walk), "--out", str(out), "--camera", "orbit", "--frames", "0:25",
                 "--size", "256x192"]) == 0
    frames = np.stack(list(imageio.imiter(out, plugin="FFMPEG")))
    assert frames.shape == (13, 192, 256, 3)  # 25 frames at 50 Hz: 0.48 s at 25 fps
    widths = []
    for frame in frames:
        columns = np.nonzero(figure_mask(frame).any(axis=0))[0]
        widths.append(columns.max() - columns.min())
    assert max(widths) > 1.5 * min(widths)  # seen from the side, then from the front: shoulders apart


def test_a_png_is_one_pose_and_a_mesh_covers_the_bones(imageio, walk, tmp_path):
    bones, skin, later = tmp_path / "bones.png", tmp_path / "skin.png", tmp_path / "later.png"
    assert main(["render", str(walk), "--out", str(bones), "--frames", "10", "--camera", "front"]) == 0
    assert main(["render", str(walk), "--out", str(skin), "--frames", "10", "--camera", "front",
                 "--mesh", "capsule"]) == 0
    assert main(["render", str(walk), "--out", str(later), "--frames", "30", "--camera", "front"]) == 0
    picture = imageio.imread(bones)
    assert picture.shape[:2] == (480, 640)
    assert figure_mask(imageio.imread(skin)).sum() > 2 * figure_mask(picture).sum()
    assert np.abs(imageio.imread(later).astype(int) - picture).max() > 40


def test_progress_is_drawn_on_a_terminal_and_nothing_when_piped(imageio, walk, tmp_path):
    command = [sys.executable, "-m", "trackcore.cli", "render", str(walk), "--out", str(tmp_path / "a.gif"),
               "--size", "64x48", "--frames", "0:10"]
    piped = subprocess.run(command, capture_output=True, text=True, timeout=120)
    assert piped.returncode == 0 and piped.stderr == ""
    leader, follower = pty.openpty()
    process = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=follower)
    os.close(follower)
    seen = b""
    while True:
        try:
            chunk = os.read(leader, 4096)
        except OSError:
            break
        if not chunk:
            break
        seen += chunk
    assert process.wait(120) == 0
    os.close(leader)
    assert b"render [" in seen and b"5/5" in seen


@pytest.mark.parametrize("arguments, message", [
    (["--out", "x.jpg"], "must end in"),
    (["--out", "x.mp4", "--size", "321x240"], "even width"),
    (["--out", "x.gif", "--frames", "40:30"], "selects none"),
    (["--out", "x.gif", "--fps", "60"], "at most 50 frames a second"),
])
def test_bad_requests_are_one_line_errors_and_write_nothing(walk, tmp_path, capsys, monkeypatch, arguments, message):
    monkeypatch.chdir(tmp_path)
    assert main(["render", str(walk), *arguments]) == 2
    assert message in capsys.readouterr().err
    assert not any(tmp_path.iterdir())
