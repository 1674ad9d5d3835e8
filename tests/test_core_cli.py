"""The foundation verbs of `track`: info, positions, convert; help and errors; the humanoid."""

import json
import subprocess
import sys

import numpy as np
import pytest

from trackcore import kinematics
from trackcore.cli import build_parser, main
from trackcore.formats import bvh, native


def track(*args):
    done = subprocess.run([sys.executable, "-m", "trackcore.cli", *map(str, args)],
                          capture_output=True, text=True, timeout=120)
    return done


def track_json(capsys, *args):
    assert main([str(a) for a in args]) == 0
    return json.loads(capsys.readouterr().out)


def test_info_json_fields(capsys, bvh_dir):
    info = track_json(capsys, "info", bvh_dir / "walk01_zxy.bvh", "--json")
    motion = bvh.read(bvh_dir / "walk01_zxy.bvh")
    assert set(info) == {"figure", "joints", "dofs", "frames", "rate", "duration", "units", "tracks", "sites"}
    assert info["joints"] == motion.hierarchy.joint_names and info["joints"][0] == "Hips"
    assert info["dofs"] == motion.hierarchy.dofs
    assert info["frames"] == 101 and info["rate"] == pytest.approx(1 / 0.0416667)
    assert info["duration"] == pytest.approx(100 * 0.0416667)
    assert info["tracks"]["Hips.Zrotation"] == {"keys": 101}


def test_info_keys_gives_times_values_slopes_in_radians(capsys, bvh_dir):
    info = track_json(capsys, "info", bvh_dir / "simple_2joint.bvh", "--json", "--keys")
    key = info["tracks"]["End.Xrotation"]
    assert key["keys"] == 2 and len(key["t"]) == len(key["v"]) == len(key["s"]) == 2
    assert key["v"] == pytest.approx([0.0, np.radians(1.0)])
    assert key["t"] == pytest.approx([0.0, 0.033333333])
    assert key["s"][0] == pytest.approx(np.radians(1.0) / 0.033333333)


def test_positions_of_a_bvh_and_its_trk_are_the_same_frames(capsys, bvh_dir, tmp_path):
    source = bvh_dir / "mocapbank_19joint_crlf.bvh"
    converted = tmp_path / "m.trk"
    assert main(["convert", str(source), str(converted)]) == 0
    capsys.readouterr()
    a = track_json(capsys, "positions", source, "--json", "--frames", "10:20")
    b = track_json(capsys, "positions", converted, "--json", "--frames", "10:20")
    assert a["joints"] == b["joints"] and a["frames"] == b["frames"] == list(range(10, 20))
    assert np.array_equal(np.array(a["positions"]), np.array(b["positions"]))
    motion = bvh.read(source)
    direct = kinematics.positions(motion.hierarchy, motion.sequence.frames()[1])[10:20]
    assert np.allclose(a["positions"], direct, atol=1e-12)


def test_positions_csv_and_resampling(capsys, bvh_dir):
    assert main(["positions", str(bvh_dir / "simple_2joint.bvh"), "--csv", "--rate", "60"]) == 0
    rows = capsys.readouterr().out.strip().splitlines()
    assert rows[0] == "frame,time,Base.x,Base.y,Base.z,End.x,End.y,End.z"
    assert len(rows) == 1 + 3  # 0, 1/60, 2/60 s inside 0.0333 s
    first = [float(x) for x in rows[1].split(",")]
    assert first[:5] == [0, 0, 0, 0, 0]


def test_convert_to_bvh_and_csv(capsys, bvh_dir, tmp_path):
    out = tmp_path / "walk.bvh"
    assert main(["convert", str(bvh_dir / "walk01_zxy.bvh"), str(out)]) == 0
    assert bvh.read(out).hierarchy.joint_names == bvh.read(bvh_dir / "walk01_zxy.bvh").hierarchy.joint_names
    table = tmp_path / "walk.csv"
    assert main(["convert", str(bvh_dir / "walk01_zxy.bvh"), str(table), "--rate", "12"]) == 0
    data = np.loadtxt(table, delimiter=",", skiprows=1)
    assert data.shape == (51, 61) and np.allclose(np.diff(data[:, 0]), 1 / 12)


@pytest.mark.parametrize("verb", ["info", "positions", "convert", "demo"])
def test_every_verb_help_shows_an_example(verb):
    parser = build_parser()
    sub = parser._subparsers._group_actions[0].choices[verb]
    assert "example: track " in sub.format_help()


@pytest.mark.parametrize("args, message", [
    (["info", "/nonexistent/file.bvh"], "No such file"),
    (["info", "README.md"], "unknown file type"),
    (["positions", "{bvh}", "--frames", "a:b"], "--frames"),
    (["convert", "{bvh}", "/nonexistent/dir/out.trk"], "cannot write"),
    (["positions", "{bvh}", "--rate", "-3"], "invalid positive value"),
    (["frobnicate"], "invalid choice"),
])
def test_user_errors_print_one_line_and_exit_2(bvh_dir, args, message):
    args = [a.format(bvh=bvh_dir / "simple_2joint.bvh") for a in args]
    done = track(*args)
    assert done.returncode == 2
    last = done.stderr.strip().splitlines()[-1]
    assert last.startswith("track: error: ") and message in last
    assert "Traceback" not in done.stderr


def test_demo_writes_the_reach_and_wave(tmp_path):
    done = subprocess.run([sys.executable, "-m", "trackcore.cli", "demo", "--out", str(tmp_path / "d")],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    written = sorted(p.name for p in (tmp_path / "d").iterdir())
    assert any(n.endswith(".bvh") for n in written) and any(n.endswith(".trk") for n in written)
    for name in written:
        assert name in done.stdout


def test_humanoid_is_sized_by_its_height(humanoid):
    from trackcore.figure import humanoid as build
    rest = np.zeros((1, len(humanoid.dofs)))
    for height in (1.75, 1.2):
        figure = build(height)
        where = dict(zip(["l_hip", "r_heel", "l_toe_tip", "head_top"],
                         kinematics.positions(figure, rest, ["l_hip", "r_heel", "l_toe_tip", "head_top"])[0]))
        assert where["l_hip"][1] == pytest.approx(0.491 * height)
        assert where["r_heel"][1] == pytest.approx(0.0, abs=1e-12)
        assert where["l_toe_tip"][1] == pytest.approx(0.0, abs=1e-12)
        assert where["head_top"][1] == pytest.approx(height)
        assert where["l_hip"][0] > 0  # the figure's left is +x, it faces +z
        assert where["l_toe_tip"][2] > where["r_heel"][2]


def test_humanoid_joints_are_anatomical_with_limits(humanoid):
    expected = {"pelvis.tx", "pelvis.ty", "pelvis.tz", "pelvis.tilt", "pelvis.list", "pelvis.torsion",
                "lumbar.flexion", "thorax.torsion", "neck.flexion", "head.flexion"}
    for side in "lr":
        expected |= {f"{side}_{dof}" for dof in (
            "hip.flexion", "hip.abduction", "hip.rotation", "knee.flexion", "ankle.flexion",
            "ankle.inversion", "toe.flexion", "clavicle.elevation", "shoulder.flexion",
            "shoulder.abduction", "shoulder.rotation", "elbow.flexion", "wrist.flexion", "wrist.deviation")}
    assert expected <= set(humanoid.dofs)
    knee = humanoid.dof_index(["l_knee.flexion"])[0]
    assert humanoid.limits[knee] == pytest.approx(np.radians([-5, 150]))
    # flexing the hip brings the knee forward on both sides
    values = np.zeros((1, len(humanoid.dofs)))
    values[0, humanoid.dof_index(["l_hip.flexion", "r_hip.flexion"])] = np.radians(90)
    knees = kinematics.positions(humanoid, values, ["l_knee", "r_knee"])[0]
    assert knees[0, 2] > 0.4 and knees[1, 2] > 0.4


def test_humanoid_exports_one_bvh_joint_per_anatomical_joint(humanoid, tmp_path):
    from trackcore.sequence import Motion, Sequence
    rng = np.random.default_rng(7)
    times = np.arange(40) / 20
    values = rng.uniform(-0.5, 0.5, size=(times.size, len(humanoid.dofs)))
    motion = Motion(humanoid, Sequence.from_frames(times, humanoid.dofs, values, rate=20))
    bvh.write(tmp_path / "h.bvh", motion)
    native.write(tmp_path / "h.trk", motion)
    exported = bvh.read(tmp_path / "h.bvh")
    assert exported.hierarchy.joint_names == humanoid.joint_names
    again = native.read(tmp_path / "h.trk")
    a = kinematics.positions(exported.hierarchy, exported.sequence.frames()[1])
    times, values = again.sequence.frames(again.hierarchy.dofs)
    b = kinematics.positions(again.hierarchy, values)
    assert np.abs(a - b).max() < 1e-6 * 1.75
