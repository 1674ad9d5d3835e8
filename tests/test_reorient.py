"""`convert --up z --scale S`: every joint lands at the turned, scaled position; BVH stays plain BVH."""

import numpy as np
import pytest

from gltf_helpers import SHARED, height, source_motion, world_positions
from trackcore import formats
from trackcore.cli import main
from trackcore.reorient import Z_UP, reoriented


@pytest.mark.parametrize("name", [n for n in SHARED if n != "zero_frames.bvh"] + ["humanoid"])
def test_every_joint_is_turned_and_scaled_and_bvh_keeps_it(bvh_dir, tmp_path, name):
    motion = source_motion(bvh_dir, name)
    turned = reoriented(motion, "z", 0.01)
    expected = 0.01 * world_positions(motion) @ Z_UP.T
    assert np.abs(world_positions(turned) - expected).max() <= 1e-12 * height(expected) + 1e-15
    formats.write(tmp_path / "z.bvh", turned)
    back = formats.read(tmp_path / "z.bvh")
    assert np.abs(world_positions(back) - expected).max() <= 1e-9 * height(expected)
    assert reoriented(motion) is motion


def test_bvh_channels_follow_their_axes(bvh_dir):
    walk = formats.read(bvh_dir / "walk01_zxy.bvh")
    turned = reoriented(walk, "z")
    assert turned.hierarchy.group("Hips").meta["channels"] == ["Xposition", "Zposition", "Yposition",
                                                               "Yrotation", "Xrotation", "Zrotation"]
    times = walk.sequence.times
    # Y up becomes Z up; Z (forward) becomes -Y, so those values change sign
    assert np.allclose(turned.sequence.sample(times, ["Hips.Zposition"]), walk.sequence.sample(times, ["Hips.Yposition"]))
    assert np.allclose(turned.sequence.sample(times, ["Hips.Yposition"]), -walk.sequence.sample(times, ["Hips.Zposition"]))
    assert np.allclose(turned.sequence.sample(times, ["Hips.Yrotation"]), -walk.sequence.sample(times, ["Hips.Zrotation"]))


def test_the_command_scales_any_input_and_sets_the_usd_up_axis(bvh_dir, tmp_path, capsys):
    source = bvh_dir / "walk01_zxy.bvh"
    native = tmp_path / "walk.trk"
    assert main(["convert", str(source), str(native)]) == 0
    assert main(["convert", str(native), str(tmp_path / "m.trk"), "--scale", "0.01", "--up", "z"]) == 0
    expected = 0.01 * world_positions(formats.read(source)) @ Z_UP.T
    assert np.abs(world_positions(formats.read(tmp_path / "m.trk")) - expected).max() < 1e-12
    assert main(["convert", str(source), str(tmp_path / "z.usda"), "--up", "z"]) == 0
    assert 'upAxis = "Z"' in (tmp_path / "z.usda").read_text()
    capsys.readouterr()
    assert main(["convert", str(source), str(tmp_path / "z.glb"), "--up", "z"]) == 2
    assert "glTF is Y up" in capsys.readouterr().err
    assert not (tmp_path / "z.glb").exists()
