"""BVH files: every shared file loads, positions agree with an independent reading of the spec,
round trips keep names, channel orders and positions, and bad files fail clearly."""

import subprocess
import sys

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st
from scipy.spatial.transform import Rotation

from trackcore import kinematics
from trackcore.errors import FormatError
from trackcore.formats import bvh
from trackcore.sequence import Motion, Sequence

SHARED = ["bvhio_example.bvh", "cmu_01_01.bvh", "cmu_mixed_line_endings.bvh", "cmu_rest_1frame.bvh",
          "mocapbank_19joint_crlf.bvh", "simple_2joint.bvh", "sinusoidal_4joint.bvh", "walk01_zxy.bvh",
          "zero_frames.bvh"]


def reference_positions(path):
    """World joint positions straight from the spec: T(position channels replacing OFFSET) . R,
    rotations intrinsic in the listed order, world = parent world . local."""
    words = open(path, "rb").read().decode().split()
    joints, stack, i = [], [], 1  # after HIERARCHY
    while words[i].upper() != "MOTION":
        word = words[i]
        if word in ("ROOT", "JOINT"):
            joints.append({"name": words[i + 1], "parent": stack[-1] if stack else None})
            i += 2
        elif word == "End":
            joints.append(None)  # a placeholder consumed by its closing brace
            i += 2
        elif word == "{":
            stack.append(len(joints) - 1)
            i += 1
        elif word == "}":
            stack.pop()
            i += 1
        elif word == "OFFSET":
            if joints[-1] is not None:
                joints[-1]["offset"] = np.array(words[i + 1:i + 4], float)
            i += 4
        elif word == "CHANNELS":
            count = int(words[i + 1])
            joints[-1]["channels"] = words[i + 2:i + 2 + count]
            i += 2 + count
        else:
            raise AssertionError(word)
    index = [k for k, j in enumerate(joints) if j is not None]
    frames = int(words[i + 2])
    channels = sum(len(joints[k]["channels"]) for k in index)
    numbers = np.array(words[i + 6:], float).reshape(frames, channels)
    world = {}
    column = 0
    out = np.zeros((frames, len(index), 3))
    for slot, k in enumerate(index):
        joint = joints[k]
        translation = np.tile(joint["offset"], (frames, 1))
        order, angles = "", []
        for channel in joint["channels"]:
            axis = "XYZ".index(channel[0].upper())
            if channel.lower().endswith("position"):
                translation[:, axis] = numbers[:, column]
            else:
                order += channel[0].upper()
                angles.append(numbers[:, column])
            column += 1
        local = np.tile(np.eye(4), (frames, 1, 1))
        if order:
            local[:, :3, :3] = Rotation.from_euler(order, np.column_stack(angles), degrees=True).as_matrix()
        local[:, :3, 3] = translation
        parent = joint["parent"]
        world[k] = local if parent is None else world[parent] @ local
        out[:, slot] = world[k][:, :3, 3]
    return [joints[k]["name"] for k in index], out


def our_positions(motion):
    return kinematics.positions(motion.hierarchy, motion.sequence.frames()[1])


def body_height(positions):
    return max(np.ptp(positions[..., 1], axis=1).max(), 1.0) if positions.size else 1.0


@pytest.mark.parametrize("name", SHARED)
def test_every_shared_file_loads_and_matches_the_spec(bvh_dir, name):
    motion = bvh.read(bvh_dir / name)
    names, expected = reference_positions(bvh_dir / name)
    assert motion.hierarchy.joint_names == names
    ours = our_positions(motion)
    assert ours.shape == expected.shape
    if expected.size:
        assert np.abs(ours - expected).max() <= 1e-9 * body_height(expected)


def test_channels_become_dofs_named_after_joint_and_channel(bvh_dir):
    motion = bvh.read(bvh_dir / "cmu_01_01.bvh")
    h = motion.hierarchy
    assert h.dofs[:6] == ["Hips.Xposition", "Hips.Yposition", "Hips.Zposition",
                          "Hips.Zrotation", "Hips.Yrotation", "Hips.Xrotation"]
    assert "LeftLeg.Xrotation" in h.dofs and len(h.dofs) == 96 == len(motion.sequence.channels)
    assert motion.sequence.times.size == 2752
    assert motion.sequence.rate == pytest.approx(1 / 0.0083333)
    # angles are radians inside: the file's degrees, converted
    text_first_row = (bvh_dir / "cmu_01_01.bvh").read_text().split("Frame Time:")[1].split("\n")[1].split()
    column = h.dofs.index("Hips.Zrotation")
    assert motion.sequence.channels["Hips.Zrotation"].values[0] == pytest.approx(np.radians(float(text_first_row[column])))


@pytest.mark.parametrize("name", [n for n in SHARED if n != "zero_frames.bvh"])
def test_read_write_read_keeps_names_channel_orders_and_positions(bvh_dir, tmp_path, name):
    first = bvh.read(bvh_dir / name)
    bvh.write(tmp_path / name, first)
    second = bvh.read(tmp_path / name)
    assert second.hierarchy.joint_names == first.hierarchy.joint_names
    assert second.hierarchy.dofs == first.hierarchy.dofs
    assert [g.meta["channels"] for g in second.hierarchy.groups] == [g.meta["channels"] for g in first.hierarchy.groups]
    a, b = our_positions(first), our_positions(second)
    assert a.shape == b.shape
    assert np.abs(a - b).max() <= 1e-6 * body_height(a)
    assert second.sequence.rate == pytest.approx(first.sequence.rate, rel=1e-6)


def test_zero_frames_is_a_skeleton_without_motion(bvh_dir, tmp_path):
    motion = bvh.read(bvh_dir / "zero_frames.bvh")
    assert motion.sequence.times.size == 0 and len(motion.hierarchy.dofs) == 9
    bvh.write(tmp_path / "zero.bvh", motion)
    again = bvh.read(tmp_path / "zero.bvh")
    assert again.sequence.times.size == 0 and again.hierarchy.joint_names == ["Base", "End"]


SIMPLE = """HIERARCHY
ROOT mixamorig:Hips
{
  OFFSET 1 2 3
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  JOINT mixamorig:Spine
  {
    OFFSET 0 10 0
    CHANNELS 3 ZROTATION xrotation Yrotation
    End Site
    {
      OFFSET 0 5 0
    }
  }
}
MOTION
Frames: 2
Frame Time: 0.5
0 0 0 0 0 0 0 0 0
1 2 3 10 20 30 -0 1e-005 2E-1
"""


def test_text_variants_parse_alike(tmp_path):
    reference = bvh.parse(SIMPLE)
    variants = {
        "crlf": SIMPLE.replace("\n", "\r\n"),
        "cr": SIMPLE.replace("\n", "\r"),
        "tabs": SIMPLE.replace("Frames: 2", "Frames:\t\t2").replace(" ", "  "),
        "no final newline": SIMPLE.rstrip("\n"),
        "wrapped frame": SIMPLE.replace("1 2 3 10 20", "1 2 3\n10 20"),
        "blank lines": SIMPLE.replace("{\n", "{\n\n\n"),
    }
    for label, text in variants.items():
        path = tmp_path / f"{label}.bvh"
        path.write_bytes(text.encode())
        motion = bvh.read(path)
        assert motion.hierarchy.joint_names == ["mixamorig:Hips", "mixamorig:Spine"], label
        assert np.allclose(our_positions(motion), our_positions(reference)), label
    assert reference.hierarchy.dofs[6] == "mixamorig:Spine.ZROTATION"  # spelled as in the file


def test_position_channels_replace_the_offset(tmp_path):
    motion = bvh.parse(SIMPLE)
    positions = our_positions(motion)
    assert np.allclose(positions[0, 0], [0, 0, 0])  # not the OFFSET (1, 2, 3): replaced
    assert np.allclose(positions[1, 0], [1, 2, 3])
    partial = SIMPLE.replace("CHANNELS 6 Xposition Yposition Zposition", "CHANNELS 4 Yposition")
    partial = partial.replace("0 0 0 0 0 0 0 0 0", "0 0 0 0 0 0 0").replace("1 2 3 10 20", "2 10 20")
    moved = our_positions(bvh.parse(partial))
    assert np.allclose(moved[1, 0], [1, 2, 3]) and np.allclose(moved[0, 0], [1, 0, 3])


BAD = {
    "unknown channel": (SIMPLE.replace("Yrotation\n    End", "Wrotation\n    End"), "unknown channel 'Wrotation'", 9),
    "too few values": (SIMPLE.replace(" 2E-1", ""), "18 values declared, but 17 follow", 17),
    "too many values": (SIMPLE + "4\n", "18 values declared, but 19 follow", 17),
    "text for a number": (SIMPLE.replace("-0 1e-005", "-0 abc"), "expected a number, found 'abc'", 20),
    "text in an offset": (SIMPLE.replace("OFFSET 0 10 0", "OFFSET 0 ten 0"), "found 'ten'", 8),
    "missing MOTION": (SIMPLE.split("MOTION")[0], "no MOTION section", None),
    "unclosed brace": (SIMPLE.replace("    }\n  }\n}", "    }\n  }"), "never closed", 2),
    "extra brace": (SIMPLE.replace("MOTION", "}\nMOTION"), "unbalanced '}'", 16),
    "duplicate names": (SIMPLE.replace("mixamorig:Spine", "mixamorig:Hips"), "duplicate joint name", 6),
    "zero frame time": (SIMPLE.replace("Frame Time: 0.5", "Frame Time: 0"), "at least 1 us", 18),
    "negative frame time": (SIMPLE.replace("Frame Time: 0.5", "Frame Time: -0.1"), "at least 1 us", 18),
    "negative frames": (SIMPLE.replace("Frames: 2", "Frames: -2"), "not a whole number", 17),
    "channel count": (SIMPLE.replace("CHANNELS 3", "CHANNELS 4"), "declares 4 channels but lists 3", 9),
    "no hierarchy": ("MOTION\nFrames: 0\nFrame Time: 1\n", "expected HIERARCHY", 1),
    "infinite value": (SIMPLE.replace("2E-1", "inf"), "not a finite number", 20),
    "frame time below 1 us": (SIMPLE.replace("Frame Time: 0.5", "Frame Time: 1e-9"), "at least 1 us", 18),
    "rows misaligned": (SIMPLE.replace("0 0 0 0 0 0 0 0 0\n1", "0 0 0 0 0 0 0 0 0 1\n"),
                        "holds 10 values where a frame has 9", 19),
    "empty file": ("", "no MOTION section", None),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_files_raise_format_errors_naming_file_and_line(tmp_path, case):
    text, message, line = BAD[case]
    path = tmp_path / "bad.bvh"
    path.write_text(text)
    with pytest.raises(FormatError) as caught:
        bvh.read(path)
    error = caught.value
    assert message in str(error)
    assert error.path == str(path)
    if line is not None:
        assert error.line == line, str(error)


def test_the_command_line_prints_one_line_and_exits_2_on_a_bad_file(tmp_path):
    path = tmp_path / "bad.bvh"
    path.write_text(BAD["too few values"][0])
    done = subprocess.run([sys.executable, "-m", "trackcore.cli", "info", str(path)],
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 2
    assert done.stderr.strip().count("\n") == 0
    assert done.stderr.startswith("track: error: ") and "bad.bvh:17" in done.stderr
    assert "Traceback" not in done.stderr


def test_a_truncated_large_file_fails_fast_instead_of_waiting(bvh_dir, tmp_path):
    data = (bvh_dir / "cmu_01_01.bvh").read_bytes()
    path = tmp_path / "cut.bvh"
    path.write_bytes(data[: len(data) // 2])
    with pytest.raises(FormatError, match="2752 x 96 channels"):
        bvh.read(path)


def test_scale_converts_lengths_but_not_angles(bvh_dir):
    plain = bvh.read(bvh_dir / "walk01_zxy.bvh")
    scaled = bvh.read(bvh_dir / "walk01_zxy.bvh", scale=0.01)
    assert np.allclose(our_positions(scaled), our_positions(plain) * 0.01)


def motion_numbers(path):
    """The frame time and every MOTION value of a BVH file, as the doubles its text reads as."""
    after = path.read_text().split("Frame Time:")[1].split()
    return float(after[0]), np.array(after[1:], float)


def offsets(path):
    words = path.read_text().split()
    return [tuple(map(float, words[i + 1:i + 4])) for i, w in enumerate(words) if w == "OFFSET"]


@pytest.mark.parametrize("name", [n for n in SHARED if n != "zero_frames.bvh"])
def test_read_then_write_gives_back_the_files_own_numbers(bvh_dir, tmp_path, name):
    bvh.write(tmp_path / name, bvh.read(bvh_dir / name))
    source_time, source = motion_numbers(bvh_dir / name)
    written_time, written = motion_numbers(tmp_path / name)
    assert written_time == source_time
    assert np.array_equal(written, source)
    assert offsets(tmp_path / name) == offsets(bvh_dir / name)


# angles whose radians are subnormal (below about 1.3e-306 degrees) lose bits in the conversion itself: many
# texts then read back as the same radians and the writer, which has only the radians, cannot know which one
# the file held; the shortest-text property is asked of normal radians only
ANGLES = st.floats(-720, 720, allow_nan=False).filter(lambda d: d == 0 or abs(np.radians(d)) >= np.finfo(float).tiny)


@settings(max_examples=40, deadline=None)
@given(st.lists(ANGLES, min_size=9, max_size=9), st.integers(1, 7),
       st.sampled_from([0.0417083750417, 0.033333333, 1 / 120, 0.0083333, 1 / 23.976]))
def test_degrees_and_frame_time_come_back_as_the_same_doubles(tmp_path_factory, row, digits, frame_time):
    short = [round(x, digits) for x in row]  # as files hold them: a few decimals
    text = SIMPLE.replace("Frame Time: 0.5", f"Frame Time: {frame_time!r}").replace(
        "0 0 0 0 0 0 0 0 0", " ".join(map(repr, short))).replace(
        "1 2 3 10 20 30 -0 1e-005 2E-1", " ".join(map(repr, row)))
    first = bvh.parse(text)
    path = tmp_path_factory.mktemp("exact") / "again.bvh"
    bvh.write(path, first)
    written_time, written = motion_numbers(path)
    assert written_time == frame_time
    assert np.array_equal(written[:9], np.array(short))
    # any double: the text read back gives the same radians, and is never longer than repr's
    last_row = path.read_text().strip().splitlines()[-1].split()
    assert all(len(t) <= len(repr(x)) for t, x in zip(last_row, row))
    again = bvh.read(path)
    for name, channel in first.sequence.channels.items():
        assert np.array_equal(again.sequence.channels[name].values, channel.values)


def test_precision_writes_that_many_digits_after_the_point(tmp_path):
    bvh.write(tmp_path / "p.bvh", bvh.parse(SIMPLE.replace("2E-1", "0.123456789")), precision=3)
    _, written = motion_numbers(tmp_path / "p.bvh")
    last_row = (tmp_path / "p.bvh").read_text().strip().splitlines()[-1].split()
    assert last_row[-1] == "0.123" and written[-1] == 0.123
    with pytest.raises(FormatError, match="precision"):
        bvh.write(tmp_path / "q.bvh", bvh.parse(SIMPLE), precision=40)


def test_the_humanoids_sites_survive_a_bvh_round_trip(humanoid, tmp_path):
    times = np.arange(5) / 10
    values = np.random.default_rng(3).uniform(-0.4, 0.4, size=(times.size, len(humanoid.dofs)))
    bvh.write(tmp_path / "h.bvh", Motion(humanoid, Sequence.from_frames(times, humanoid.dofs, values, rate=10)))
    text = (tmp_path / "h.bvh").read_text()
    assert "JOINT l_heel" in text and "End Site" not in text
    back = bvh.read(tmp_path / "h.bvh")
    sites = ["l_heel", "r_heel", "l_toe_tip", "r_toe_tip", "l_hand", "r_hand", "head_top"]
    assert back.hierarchy.joint_names == humanoid.joint_names  # sites are not joints
    expected = kinematics.positions(humanoid, values, sites)
    found = kinematics.positions(back.hierarchy, back.sequence.frames(back.hierarchy.dofs)[1], sites)
    assert np.abs(found - expected).max() < 1e-9


def test_end_sites_are_sites_named_after_their_joint_and_written_back_as_end_sites(tmp_path):
    two_ends = SIMPLE.replace("      OFFSET 0 5 0\n    }", "      OFFSET 0 5 0\n    }\n    End Site\n    {\n"
                              "      OFFSET 1 0 0\n    }")
    motion = bvh.parse(two_ends)
    names = [n.name for n in motion.hierarchy.nodes]
    assert "mixamorig:Spine.end" in names and "mixamorig:Spine.end2" in names
    bvh.write(tmp_path / "e.bvh", motion)
    text = (tmp_path / "e.bvh").read_text()
    assert text.count("End Site") == 2 and "CHANNELS 0" not in text
    assert [n.name for n in bvh.read(tmp_path / "e.bvh").hierarchy.nodes] == names


def test_a_channel_less_joint_with_children_stays_a_joint():
    fixed = SIMPLE.replace("CHANNELS 3 ZROTATION xrotation Yrotation", "CHANNELS 0")
    fixed = fixed.replace("0 0 0 0 0 0 0 0 0", "0 0 0 0 0 0").replace(" -0 1e-005 2E-1", "")
    motion = bvh.parse(fixed)
    assert motion.hierarchy.joint_names == ["mixamorig:Hips", "mixamorig:Spine"]
    assert our_positions(motion).shape == (2, 2, 3)


def test_a_figure_without_any_channel_reads_and_writes(tmp_path):
    still = """HIERARCHY
ROOT Hips
{
  OFFSET 0 0 0
  CHANNELS 0
  JOINT Tip
  {
    OFFSET 0 5 0
    CHANNELS 0
  }
}
MOTION
Frames: 3
Frame Time: 0.1
"""
    motion = bvh.parse(still)
    assert motion.hierarchy.dofs == [] and motion.hierarchy.joint_names == ["Hips"]
    assert motion.sequence.times.size == 3
    bvh.write(tmp_path / "still.bvh", motion)
    text = (tmp_path / "still.bvh").read_text()
    assert "JOINT Tip" in text and "Frames: 3" in text
    assert bvh.read(tmp_path / "still.bvh").sequence.times.size == 3
