"""`track mirror`: world positions reflect exactly with left and right swapped; names pair by a rule or a map."""

import json

import numpy as np
import pytest

from motions import humanoid_walk
from trackcore import formats, kinematics
from trackcore.cli import main
from trackcore.errors import EditError
from trackcore.mirror import joint_pairs, mirror, partner, read_map
from trackcore.sequence import dof_values


def world(motion):
    h = motion.hierarchy
    return kinematics.positions(h, dof_values(h, motion.sequence, motion.sequence.frame_times()))


def assert_reflected(original, mirrored, axis=0, pairs=None):
    names = original.hierarchy.joint_names
    partners = joint_pairs(original.hierarchy, pairs)
    order = [names.index(partners[j]) for j in names]
    flip = np.ones(3)
    flip[axis] = -1
    a, b = world(original), world(mirrored)
    height = np.ptp(a[..., 1], axis=1).max()
    assert np.abs(b - a[:, order] * flip).max() <= 1e-9 * height


@pytest.mark.parametrize("name", ["cmu_01_01.bvh", "walk01_zxy.bvh", "bvhio_example.bvh",
                                  "mocapbank_19joint_crlf.bvh", "sinusoidal_4joint.bvh"])
def test_shared_files_mirror_exactly_and_twice_is_the_original(bvh_dir, name):
    motion = formats.read(bvh_dir / name)
    mirrored = mirror(motion)
    assert_reflected(motion, mirrored)
    twice = mirror(mirrored)
    assert np.abs(world(twice) - world(motion)).max() <= 1e-9 * max(np.ptp(world(motion)[..., 1]), 1)


def test_the_humanoid_pairs_l_and_r_and_its_mirrored_axes_keep_the_values(bvh_dir):
    walk = humanoid_walk()
    pairs = joint_pairs(walk.hierarchy)
    assert pairs["l_hip"] == "r_hip" and pairs["pelvis"] == "pelvis"
    mirrored = mirror(walk)
    assert_reflected(walk, mirrored)
    times = walk.sequence.times
    # the right side's axes are the left's mirrored, so a flexion stays a flexion of the same sign
    assert np.allclose(mirrored.sequence.sample(times, ["r_knee.flexion"]),
                       walk.sequence.sample(times, ["l_knee.flexion"]))
    # a turn about the vertical reverses
    assert np.allclose(mirrored.sequence.sample(times, ["pelvis.torsion"]),
                       -walk.sequence.sample(times, ["pelvis.torsion"]))
    assert mirrored.hierarchy.node("r_hip.flexion").limits == walk.hierarchy.node("l_hip.flexion").limits


def test_other_axes_reflect_too(bvh_dir):
    motion = formats.read(bvh_dir / "walk01_zxy.bvh")
    for axis in (1, 2):
        assert_reflected(motion, mirror(motion, "xyz"[axis]), axis)


@pytest.mark.parametrize("name, names, expected", [
    ("LeftArm", {"RightArm"}, "RightArm"),
    ("mixamorig:LeftHand", {"mixamorig:RightHand"}, "mixamorig:RightHand"),
    ("left_knee", {"right_knee"}, "right_knee"),
    ("LThumb", {"RThumb"}, "RThumb"),
    ("l_hip", {"r_hip"}, "r_hip"),
    ("hand.L", {"hand.R"}, "hand.R"),
    ("foot_r", {"foot_l"}, "foot_l"),
    ("LEFT_EYE", {"RIGHT_EYE"}, "RIGHT_EYE"),
    ("Lumbar", {"Rumbar"}, "Lumbar"),  # a capital L starting a word is no side
    ("Cleft", {"Cright"}, "Cright"),   # "left" anywhere: the partner must exist, which guards the rest
    ("Neck", {"Neck"}, "Neck"),
])
def test_the_name_rule(name, names, expected):
    assert partner(name, names | {name}) == expected


def test_a_map_file_pairs_what_the_names_do_not(bvh_dir, tmp_path, capsys):
    source = bvh_dir / "mocapbank_19joint_crlf.bvh"
    motion = formats.read(source)
    # deliberately odd: pair the collars the other way round is refused, a consistent map is used
    bad = tmp_path / "bad.toml"
    bad.write_text('[pairs]\nLeftCollar = "RightCollar"\nRightCollar = "Head"\n')
    with pytest.raises(EditError, match="paired twice"):
        read_map(bad)
    good = tmp_path / "pairs.toml"
    good.write_text('[pairs]\nLeftHip = "RightHip"\n')
    out = tmp_path / "mirrored.bvh"
    assert main(["mirror", str(source), str(out), "--map", str(good), "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["pairs"]["LeftHip"] == "RightHip" and report["pairs"]["LeftKnee"] == "RightKnee"
    assert "Hips" in report["unpaired"]
    assert_reflected(motion, formats.read(out), pairs=read_map(good))


def test_a_map_naming_an_unknown_joint_or_breaking_symmetry_fails_clearly(bvh_dir, tmp_path, capsys):
    source = str(bvh_dir / "walk01_zxy.bvh")
    unknown = tmp_path / "unknown.toml"
    unknown.write_text('[pairs]\nLeftWing = "RightWing"\n')
    assert main(["mirror", source, str(tmp_path / "out.bvh"), "--map", str(unknown)]) == 2
    assert "no joint named 'LeftWing'" in capsys.readouterr().err
    crossed = tmp_path / "crossed.toml"
    crossed.write_text('[pairs]\nLeftArm = "RightLeg"\n')
    assert main(["mirror", source, str(tmp_path / "out.bvh"), "--map", str(crossed)]) == 2
    error = capsys.readouterr().err
    assert error.startswith("track: error: mirror:") and len(error.strip().splitlines()) == 1
    assert not (tmp_path / "out.bvh").exists()
