"""The foundation verbs of `track`: info, positions, convert; help and errors; the humanoid."""

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from bus_helpers import free_endpoint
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
    assert set(info) == {"input", "figure", "joints", "dofs", "frames", "rate_hz", "frame_time_s", "start_s",
                         "end_s", "duration_s", "units", "tracks", "sites", "takes"}
    assert info["joints"] == motion.hierarchy.joint_names and info["joints"][0] == "Hips"
    assert info["dofs"] == motion.hierarchy.dofs
    assert info["frames"] == 101 and info["rate_hz"] == pytest.approx(1 / 0.0416667)
    assert info["frame_time_s"] == 0.0416667 and info["start_s"] == 0
    assert info["end_s"] == info["duration_s"] == pytest.approx(100 * 0.0416667)
    assert info["units"] == {"length": None}
    assert info["tracks"]["Hips.Zrotation"] == {"keys": 101}
    assert main(["info", str(bvh_dir / "walk01_zxy.bvh")]) == 0
    assert "101 frames from 0 s to 4.16667 s (4.16667 s), frame time 0.0416667 s" in capsys.readouterr().out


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
    assert a["joints"] == b["joints"] and a["frame_numbers"] == b["frame_numbers"] == list(range(10, 20))
    assert a["frames"] == 10 and a["times_s"] == b["times_s"]
    assert np.array_equal(np.array(a["positions"]), np.array(b["positions"]))
    motion = bvh.read(source)
    direct = kinematics.positions(motion.hierarchy, motion.sequence.frames()[1])[10:20]
    assert np.allclose(a["positions"], direct, atol=1e-12)


def test_positions_csv_and_resampling(capsys, bvh_dir):
    assert main(["positions", str(bvh_dir / "simple_2joint.bvh"), "--csv", "--rate", "60"]) == 0
    rows = capsys.readouterr().out.strip().split("\r\n")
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


def test_every_verb_help_shows_an_example():
    for verb, sub in build_parser()._subparsers._group_actions[0].choices.items():
        assert f"example: track {verb}" in sub.format_help(), verb


@pytest.mark.parametrize("args, message", [
    (["info", "/nonexistent/file.bvh"], "No such file"),
    (["info", "README.md"], "unknown file type"),
    (["positions", "{bvh}", "--frames", "a:b"], "--frames"),
    (["convert", "{bvh}", "/nonexistent/dir/out.trk"], "cannot write"),
    (["positions", "{bvh}", "--rate", "-3"], "'-3' is not a positive finite number"),
    (["positions", "{bvh}", "--rate", "inf"], "'inf' is not a positive finite number"),
    (["positions", "{bvh}", "--rate", "1e9"], "GiB of memory"),
    (["info", "{bvh}", "--scale", "nan"], "'nan' is not a positive finite number"),
    (["convert", "{bvh}", "/"], "is a folder"),
    (["frobnicate"], "invalid choice"),
])
def test_user_errors_print_one_line_and_exit_2(bvh_dir, args, message):
    args = [a.format(bvh=bvh_dir / "simple_2joint.bvh") for a in args]
    done = track(*args)
    assert done.returncode == 2
    last = done.stderr.strip().splitlines()[-1]
    assert last.startswith("track: error: ") and message in last
    assert "Traceback" not in done.stderr


def _limited_memory():
    import resource

    resource.setrlimit(resource.RLIMIT_AS, (3 << 30, 3 << 30))  # a missed check fails fast, not the machine


def test_every_sampling_too_big_for_memory_is_refused_saying_how_big(bvh_dir, tmp_path):
    """Each verb that samples at a rate the user gives refuses, before allocating, a rate whose frames would
    not fit in memory, saying how many frames and how big (processes with their address space limited, so a
    missed check is a MemoryError, whose message says nothing of the size)."""
    walk = str(bvh_dir / "walk01_zxy.bvh")
    cases = [["positions", walk, "--rate", "1e9"], ["convert", walk, "o.trk", "--rate", "1e9"],
             ["convert", walk, "o.csv", "--rate", "1e12"], ["diff", walk, walk, "--rate", "1e9"],
             ["correct", walk, "o.trk", "--floor", "0", "--effectors", "LeftFoot", "--rate", "1e9"],
             ["render", walk, "--out", "o.mp4", "--fps", "1e7"], ["render", walk, "--out", "o.mp4", "--fps", "1e300"],
             ["walk", "o.trk", "--rate", "1e9"], ["walk", "o.trk", "--duration", "1e12"],
             ["sample", "walking", "o.trk", "--rate", "1e9"], ["demo", "--out", "d", "--rate", "1e9"]]
    started = [(argv, subprocess.Popen([sys.executable, "-m", "trackcore.cli", *argv], cwd=tmp_path, text=True,
                                       stdout=subprocess.PIPE, stderr=subprocess.PIPE, preexec_fn=_limited_memory))
               for argv in cases]
    for argv, process in started:
        _, err = process.communicate(timeout=120)
        assert process.returncode == 2 and err.count("\n") == 1, (argv, err)
        assert re.search(r"track: error: .*: [\d,.e+]+ frames would take about [\d.e+]+ [KMGTP]i?B of memory", err), \
            (argv, err)
    assert not list(tmp_path.iterdir())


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


# -- nothing is lost ------------------------------------------------------------------------------

def _writing_verbs(source, other, output):
    """argv of every verb that writes a motion from ``source`` (and ``other``) to ``output``."""
    return {
        "convert": ["convert", source, output],
        "compress": ["compress", source, output],
        "edit": ["edit", source, output, "--at", "0", "--value", "1"],
        "retime": ["retime", source, output, "--mode", "single", "--at", "0.0333333", "--to", "0.02"],
        "concat": ["concat", other, source, output],
        "blend": ["blend", other, source, output, "--overlap", "0:0.02"],
        "trim": ["trim", source, output, "--from", "0"],
        "mirror": ["mirror", source, output],
        "correct": ["correct", source, output, "--floor", "-100", "--effectors", "End"],
    }


# Verbs writing something else than a motion (or a motion from another input): the output's suffix, and
# whether the verb offers --in-place.
OTHER_OUTPUTS = {
    "convert to glTF": (["convert", "{source}", "{output}"], ".glb", True),
    "convert to USD": (["convert", "{source}", "{output}"], ".usda", True),
    "convert --mesh": (["convert", "{bvh}", "{output}", "--mesh", "{source}"], ".glb", True),
    "render": (["render", "{source}", "--out", "{output}"], ".png", False),
    "render --mesh": (["render", "{bvh}", "--out", "{output}", "--mesh", "{source}"], ".png", False),
    "plot": (["plot", "{source}", "--out", "{output}"], ".png", False),
    "walk --params": (["walk", "{output}", "--duration", "0.2", "--params", "{source}"], ".trk", True),
    "sample --params": (["sample", "walking", "{output}", "--duration", "0.2", "--params", "{source}"], ".trk", True),
}


@pytest.mark.parametrize("spelling", ["relative", "symlink", "hardlink"])
@pytest.mark.parametrize("verb", sorted(_writing_verbs("", "", "")))
def test_no_writing_verb_replaces_its_input(bvh_dir, tmp_path, monkeypatch, capsys, verb, spelling):
    monkeypatch.chdir(tmp_path)
    native.write(tmp_path / "a.trk", bvh.read(bvh_dir / "simple_2joint.bvh"))
    (tmp_path / "other.trk").write_bytes((tmp_path / "a.trk").read_bytes())
    output = {"relative": "./sub/../a.trk", "symlink": "link.trk", "hardlink": "hard.trk"}[spelling]
    (tmp_path / "sub").mkdir()
    if spelling == "symlink":
        (tmp_path / "link.trk").symlink_to(tmp_path / "a.trk")
    elif spelling == "hardlink":
        os.link(tmp_path / "a.trk", tmp_path / "hard.trk")
    before = (tmp_path / "a.trk").read_bytes()
    assert main(_writing_verbs(str(tmp_path / "a.trk"), "other.trk", output)[verb]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("track: error: ") and "--in-place" in err[0]
    assert (tmp_path / "a.trk").read_bytes() == before


@pytest.mark.parametrize("spelling", ["symlink", "hardlink"])
@pytest.mark.parametrize("case", sorted(OTHER_OUTPUTS))
def test_no_output_of_another_kind_replaces_an_input_through_a_link(bvh_dir, tmp_path, capsys, case, spelling):
    """An output named like a picture, a glTF or a USD file that is a link to an input (a motion, a mesh,
    a parameters file) is refused too, and the input keeps its bytes."""
    argv, suffix, offers_in_place = OTHER_OUTPUTS[case]
    source = {"convert --mesh": "mesh.obj", "render --mesh": "mesh.obj", "walk --params": "params.toml",
              "sample --params": "params.toml"}.get(case, "a.trk")
    if source == "a.trk":
        native.write(tmp_path / source, bvh.read(bvh_dir / "simple_2joint.bvh"))
    else:
        (tmp_path / source).write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n" if source == "mesh.obj" else "rv = 1.2\n")
    output = tmp_path / f"out{suffix}"
    if spelling == "symlink":
        output.symlink_to(tmp_path / source)
    else:
        os.link(tmp_path / source, output)
    before = (tmp_path / source).read_bytes()
    argv = [a.format(source=tmp_path / source, output=output, bvh=bvh_dir / "simple_2joint.bvh") for a in argv]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("track: error: ") and "is the input" in err[0], err
    assert ("--in-place" in err[0]) == offers_in_place
    assert (tmp_path / source).read_bytes() == before


def test_an_output_that_is_a_folder_is_refused_before_any_work(bvh_dir, tmp_path, capsys):
    """Every writing verb, the folder given as is or through a symbolic link: one line naming it."""
    source = str(bvh_dir / "simple_2joint.bvh")
    (tmp_path / "folder").mkdir()
    (tmp_path / "link").symlink_to(tmp_path / "folder")
    for output in (tmp_path / "folder", tmp_path / "link"):
        argvs = list(_writing_verbs(source, source, str(output)).values())
        argvs += [[a.format(source=source, output=output, bvh=source) for a in argv]
                  for argv, _, _ in OTHER_OUTPUTS.values() if "--mesh" not in argv and "--params" not in argv]
        argvs += [["walk", str(output), "--duration", "0.2"], ["sample", "walking", str(output), "--duration", "0.2"]]
        for argv in argvs:
            assert main([str(a) for a in argv]) == 2, argv
            err = capsys.readouterr().err.strip().splitlines()
            assert len(err) == 1 and err[0].startswith(f"track: error: {output}") and "folder" in err[0], (argv, err)
    assert not list((tmp_path / "folder").iterdir())


def test_demo_and_keys_refuse_a_file_in_the_way_or_a_place_they_cannot_write(tmp_path, capsys):
    (tmp_path / "a-file").write_text("not a folder")
    for argv in (["demo", "--out", tmp_path / "a-file"], ["keys", tmp_path / "a-file"],
                 ["demo", "--out", "/proc/no/such"], ["keys", "/proc/no/such"]):
        assert main([str(a) for a in argv]) == 2, argv
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and err[0].startswith("track: error: "), (argv, err)
    assert (tmp_path / "a-file").read_text() == "not a folder"
    assert main(["keys", str(tmp_path / "keys"), "--name", "server"]) == 0
    public = (tmp_path / "keys" / "server.key").read_bytes()
    assert main(["keys", str(tmp_path / "keys"), "--name", "server"]) == 2
    assert "track: error: " in capsys.readouterr().err and (tmp_path / "keys" / "server.key").read_bytes() == public


def test_in_place_replaces_the_input_atomically_keeping_its_permissions(bvh_dir, tmp_path, capsys):
    source = tmp_path / "a.trk"
    native.write(source, bvh.read(bvh_dir / "walk01_zxy.bvh"))
    source.chmod(0o640)
    keys = native.read(source).sequence.key_count()
    assert main(["compress", str(source), str(source), "--in-place", "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["input"] == report["output"] == str(source)
    assert native.read(source).sequence.key_count() == report["keys_after"] < keys
    assert source.stat().st_mode & 0o777 == 0o640
    assert [p.name for p in tmp_path.iterdir()] == ["a.trk"]  # no temporary file left


def test_what_bvh_cannot_hold_is_refused_naming_the_limit(bvh_dir, tmp_path, capsys):
    source = str(bvh_dir / "simple_2joint.bvh")
    assert main(["retime", source, str(tmp_path / "late.bvh"), "--mode", "shift", "--at", "0", "--to", "1",
                 "--side", "after"]) == 2
    err = capsys.readouterr().err
    assert "start at 0 s" in err and "starts at 1 s" in err and ".trk" in err
    assert not (tmp_path / "late.bvh").exists()
    assert main(["retime", source, str(tmp_path / "late.trk"), "--mode", "shift", "--at", "0", "--to", "1",
                 "--side", "after"]) == 0
    assert native.read(tmp_path / "late.trk").sequence.start == pytest.approx(1.0)


def test_glTF_and_USD_refuse_keys_and_formats_without_scalar_tracks_say_they_leave_them_out(bvh_dir, tmp_path,
                                                                                             capsys):
    from trackcore.sequence import Sequence

    source = str(bvh_dir / "simple_2joint.bvh")
    for suffix in (".glb", ".gltf", ".usda", ".bvh", ".csv"):
        assert main(["compress", source, str(tmp_path / f"c{suffix}")]) == 2
        err = capsys.readouterr().err
        assert "not keys" in err and ".trk" in err and not (tmp_path / f"c{suffix}").exists()
    motion = bvh.read(source)
    times, values = motion.sequence.frames()
    weighted = Sequence.from_frames(times, [*motion.sequence.names, "weight"], np.c_[values, np.ones(len(times))],
                                    rate=motion.sequence.rate)
    native.write(tmp_path / "w.trk", motion.replace(sequence=weighted))
    for suffix, kept in ((".bvh", False), (".glb", False), (".usda", False), (".csv", True), (".trk", True)):
        assert main(["convert", str(tmp_path / "w.trk"), str(tmp_path / f"out{suffix}")]) == 0
        err = capsys.readouterr().err
        assert ("scalar track weight: not written" in err and ".trk" in err) != kept, (suffix, err)
    assert "weight" in (tmp_path / "out.csv").read_text().splitlines()[0]


def test_a_figure_without_height_compresses_within_a_share_of_its_extent(tmp_path, capsys):
    from harness import FLAT

    """A chain lying flat (no height at rest, a joint without channels): 1% is a share of its largest
    extent (2 units from Hips to Foot), not of a zero height (once a ZeroDivisionError)."""
    (tmp_path / "flat.bvh").write_text(FLAT)
    report = track_json(capsys, "compress", tmp_path / "flat.bvh", tmp_path / "flat.trk", "--json")
    assert report["tolerance"] == pytest.approx(0.02) and report["max_position_error"] <= 0.02
    assert native.read(tmp_path / "flat.trk").sequence.key_count() == report["keys_after"]


def test_every_metric_has_a_default_tolerance_in_the_unit_the_docs_state(bvh_dir, tmp_path, capsys):
    """compress: 1% of the body height for position, 0.5 degrees for max and area (docs/cli.md); blend: the
    core's 1e-4 radians, given in degrees. Each result keeps within its bound."""
    from trackcore.compress import body_height

    source = bvh_dir / "walk01_zxy.bvh"
    height = body_height(bvh.read(source).hierarchy)
    position = track_json(capsys, "compress", source, tmp_path / "p.trk", "--json")
    assert position["tolerance"] == pytest.approx(0.01 * height) and position["max_position_error"] <= 0.01 * height
    for metric in ("max", "area"):
        report = track_json(capsys, "compress", source, tmp_path / f"{metric}.trk", "--metric", metric, "--json")
        assert report["tolerance_deg"] == 0.5 and report["units"] == {"length": None}
        assert report["max_value_error_deg"] <= (0.5 + 1e-9 if metric == "max" else 90)
        assert report["mean_value_error_deg"] <= 0.5 + 1e-9
    blended = track_json(capsys, "blend", source, source, tmp_path / "b.trk", "--overlap", "1:2", "--json")
    assert blended["tolerance_deg"] == pytest.approx(np.degrees(1e-4))


def test_text_output_gives_angles_in_degrees(bvh_dir, tmp_path, capsys):
    """Units for people (docs/cli.md): the text of correct, diff and compress gives rotations in degrees."""
    source = str(bvh_dir / "walk01_zxy.bvh")
    assert main(["edit", source, str(tmp_path / "e.trk"), "--at", "1", "--value", "30",
                 "--dofs", "Hips.Yrotation"]) == 0
    capsys.readouterr()
    assert main(["diff", source, str(tmp_path / "e.trk")]) == 1
    assert re.search(r"dof Hips\.Yrotation: max [\d.]+ deg", capsys.readouterr().out)
    assert main(["correct", source, str(tmp_path / "c.trk"), "--floor", "2", "--effectors", "LeftFoot"]) == 0
    out = capsys.readouterr().out
    assert " deg" in out and " rad" not in out
    assert main(["compress", source, str(tmp_path / "s.trk")]) == 0
    assert re.search(r"rotation error: max [\d.e-]+ deg", capsys.readouterr().out)


def test_convert_rate_resamples_a_trk_too(bvh_dir, tmp_path, capsys):
    source = bvh_dir / "walk01_zxy.bvh"
    report = track_json(capsys, "convert", source, tmp_path / "w.trk", "--rate", "12", "--json")
    motion = native.read(tmp_path / "w.trk")
    assert report["frames"] == motion.sequence.times.size == 51 and motion.sequence.rate == 12
    assert np.allclose(np.diff(motion.sequence.times), 1 / 12)
    original = bvh.read(source).sequence
    assert np.allclose(motion.sequence.sample(motion.sequence.times), original.sample(motion.sequence.times))


def test_bvh_written_by_convert_is_exact_or_has_the_precision_asked(bvh_dir, tmp_path, capsys):
    source = bvh_dir / "walk01_zxy.bvh"
    assert main(["convert", str(source), str(tmp_path / "exact.bvh")]) == 0
    assert main(["convert", str(source), str(tmp_path / "small.bvh"), "--precision", "2"]) == 0
    assert main(["convert", str(source), str(tmp_path / "x.trk"), "--precision", "2"]) == 2
    assert "--precision applies to text formats" in capsys.readouterr().err
    exact, small = (bvh.read(tmp_path / n).sequence for n in ("exact.bvh", "small.bvh"))
    original = bvh.read(source).sequence
    for name, channel in original.channels.items():
        assert np.array_equal(exact.channels[name].values, channel.values)
    assert (tmp_path / "small.bvh").stat().st_size < (tmp_path / "exact.bvh").stat().st_size


@pytest.mark.parametrize("verb", ["concat", "blend", "plot", "diff"])
def test_motions_of_different_figures_are_refused_unless_a_map_renames_them(bvh_dir, tmp_path, capsys, verb):
    source = bvh_dir / "walk01_zxy.bvh"
    renamed = tmp_path / "renamed.bvh"
    renamed.write_text(source.read_text().replace("LeftUpLeg", "l_thigh"))
    mapping = tmp_path / "map.toml"
    mapping.write_text('[joints]\nl_thigh = "LeftUpLeg"\n')
    def argv(second):
        return [str(a) for a in {
            "concat": ["concat", source, second, tmp_path / "out.trk"],
            "blend": ["blend", source, second, tmp_path / "out.trk", "--overlap", "1:2"],
            "plot": ["plot", source, "--compare", second, "--out", tmp_path / "out.png"],
            "diff": ["diff", source, second]}[verb]]

    assert main(argv(renamed)) == 2
    err = capsys.readouterr().err
    assert "not the same figure" in err and "'LeftUpLeg'" in err and "'l_thigh'" in err
    assert not list(tmp_path.glob("out.*"))
    assert main(argv(renamed) + ["--map", str(mapping)]) == 0
    assert main(argv(bvh_dir / "cmu_01_01.bvh")) == 2  # CMU after walk01: other joints, other orders
    assert "not the same figure" in capsys.readouterr().err
    for made in tmp_path.glob("out.*"):  # by the run with --map
        made.unlink()
    reordered = tmp_path / "reordered.bvh"  # the same joints, one of them rotating X then Z then Y
    text = source.read_text()
    first = text.index("CHANNELS 3 Zrotation Xrotation Yrotation")
    reordered.write_text(text[:first] + "CHANNELS 3 Xrotation Zrotation Yrotation" + text[first + 40:])
    assert main(argv(reordered)) == 2 and not list(tmp_path.glob("out.*"))
    err = capsys.readouterr().err
    assert "not the same figure" in err and "Zrotation (rotation about z)" in err and "Xrotation" in err


def test_every_writer_reports_a_full_disk_in_one_line_and_leaves_the_old_file(bvh_dir, tmp_path, monkeypatch):
    import errno

    from harness import run

    def full(fd):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    simple = str(bvh_dir / "simple_2joint.bvh")
    writers = [["convert", simple, "{out}.bvh"], ["convert", simple, "{out}.trk"], ["convert", simple, "{out}.csv"],
               ["convert", simple, "{out}.glb"], ["convert", simple, "{out}.usda"],
               ["compress", simple, "{out}.trk", "--tolerance", "0.1"],
               ["edit", simple, "{out}.trk", "--at", "0", "--value", "1"], ["walk", "{out}.bvh", "--duration", "0.1"],
               ["plot", simple, "--out", "{out}.png"], ["render", simple, "--out", "{out}.png"],
               ["trim", simple, "{out}.trk", "--from", "0"], ["mirror", simple, "{out}.bvh"],
               ["correct", simple, "{out}.trk", "--floor", "-100", "--effectors", "End"],
               ["retime", simple, "{out}.bvh", "--mode", "single", "--at", "0.0333333", "--to", "0.02"],
               ["concat", simple, simple, "{out}.bvh"], ["blend", simple, simple, "{out}.trk", "--overlap", "0:0.02"],
               ["sample", "walking", "{out}.csv", "--duration", "0.1"], ["render", simple, "--out", "{out}.gif"],
               ["convert", simple, "{out}.gltf"]]
    for k, argv in enumerate(writers):
        out = tmp_path / f"o{k}"
        argv = [a.format(out=out) for a in argv]
        written = Path(next(a for a in argv if a.startswith(str(out))))
        written.write_text("old")
        monkeypatch.setattr(os, "fsync", full)
        outcome = run(argv)
        monkeypatch.undo()
        err = outcome.err.strip().splitlines()
        assert outcome.code == 2 and len(err) == 1 and "No space left on device" in err[0], outcome
        assert written.read_text() == "old", argv
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # no temporary file left


def _small_files():
    import resource

    resource.setrlimit(resource.RLIMIT_FSIZE, (32 << 10, 32 << 10))  # Python ignores SIGXFSZ: writes fail


def test_every_writer_reports_a_real_write_failure_in_one_line_and_leaves_the_old_file(bvh_dir, tmp_path):
    """The system refusing the bytes (files limited to 32 KiB, as a full disk refuses them: EFBIG instead of
    ENOSPC) while each format's own writer runs, USD's C++ one and the ffmpeg process behind MP4 included
    (once a traceback, and a cut MP4 reported written): one error line, the old file kept, no temporary left."""
    source, walk = str(bvh_dir / "cmu_01_01.bvh"), str(bvh_dir / "walk01_zxy.bvh")
    runs = {f"out{suffix}": ["convert", source]
            for suffix in (".bvh", ".trk", ".csv", ".glb", ".gltf", ".usda", ".usdc")}
    runs.update({"pose.png": ["render", walk, "--size", "1600x1200", "--out"], "clip.gif": ["render", walk, "--out"],
                 "clip.mp4": ["render", walk, "--size", "1280x960", "--out"], "plot.png": ["plot", walk, "--out"]})
    started = []
    for name, argv in runs.items():
        out = tmp_path / name
        out.write_text("old")
        started.append((out, subprocess.Popen([sys.executable, "-m", "trackcore.cli", *argv, str(out)],
                                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                                              preexec_fn=_small_files)))
    for out, process in started:
        _, err = process.communicate(timeout=300)
        assert process.returncode == 2 and err.count("\n") == 1, (out.name, err[-3000:])
        reason = "ffmpeg could not write the whole MP4" if out.suffix == ".mp4" else "File too large"
        assert err.startswith(f"track: error: {out}: cannot write: {reason}"), (out.name, err)
        assert out.read_text() == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(out.name for out, _ in started)


# -- one interface --------------------------------------------------------------------------------

def test_version(capsys):
    with pytest.raises(SystemExit) as done:
        main(["--version"])
    assert done.value.code == 0 and capsys.readouterr().out.strip() == "track (trackcore) 0.1.0"


def _options(verb):
    parser = build_parser()
    sub = parser._subparsers._group_actions[0].choices[verb]
    return {o for action in sub._actions for o in action.option_strings}


def test_one_spelling_per_option():
    verbs = sorted(build_parser()._subparsers._group_actions[0].choices)
    for verb in verbs:
        options = _options(verb)
        assert "--json" in options, verb
        assert not options & {"--dof", "--tracks", "--output", "--file"}, verb
    maps = {verb: action.metavar for verb, sub in build_parser()._subparsers._group_actions[0].choices.items()
            for action in sub._actions if "--map" in action.option_strings}
    assert len(maps) >= 5 and set(maps.values()) == {"FILE"}, maps  # one meaning: a file of names


#: every verb that reads a BVH file offers --scale, but compress (not yet) and studio (it opens files from its page)
READS_BVH = {"info", "positions", "convert", "edit", "retime", "concat", "blend", "plot", "trim", "diff", "mirror",
             "correct", "render", "play", "view"}


def test_every_verb_that_reads_bvh_scales_its_lengths(bvh_dir, tmp_path, capsys):
    """--scale on each verb reading BVH; a writing verb's figure and root path come out S times as long
    (both inputs of concat and blend), and diff's percentage tolerance follows the scaled height."""
    assert all("--scale" in _options(verb) for verb in READS_BVH), READS_BVH - {
        v for v in READS_BVH if "--scale" in _options(v)}
    source = str(bvh_dir / "simple_2joint.bvh")
    for verb in sorted(_writing_verbs("", "", "")):
        if verb == "compress":
            continue
        outputs = [tmp_path / f"{verb}-{scale}.trk" for scale in (1, 3)]
        for output, scale in zip(outputs, (1, 3)):
            assert main([*_writing_verbs(source, source, str(output))[verb], "--scale", str(scale)]) == 0, verb
        capsys.readouterr()
        plain, scaled = (native.read(output) for output in outputs)
        offsets = [np.array([n["offset"] for n in m.hierarchy.to_dict()["nodes"]]) for m in (plain, scaled)]
        assert np.allclose(offsets[1], 3 * offsets[0]) and np.abs(offsets[0]).max() > 0, verb
        moved = [name for name in plain.sequence.names if not plain.hierarchy.is_rotational(name)]
        for name in moved if verb != "edit" else []:  # (edit writes the value it is given, --value 1)
            assert np.allclose(scaled.sequence.channels[name].values, 3 * plain.sequence.channels[name].values), verb
    tolerances = []
    for scale in ("1", "3"):
        assert main(["diff", source, source, "--tolerance", "1%", "--scale", scale, "--json"]) == 0
        tolerances.append(json.loads(capsys.readouterr().out)["tolerance"])
    assert tolerances[1] == pytest.approx(3 * tolerances[0])


def test_recover_writes_as_the_writing_verbs_do(tmp_path, capsys):
    """--precision in text formats (refused for .trk), never onto the journal however it is spelled, what .bvh
    cannot hold refused naming the limit."""
    from trackcore import formats
    from trackcore.bus import messages, wire
    from trackcore.figure import humanoid
    from trackcore.nodes import journal
    from trackcore.sequence import dof_values

    figure = humanoid()
    poses = np.sin(np.arange(5)[:, None] + np.arange(len(figure.dofs))[None, :]) / 3  # radians and metres

    def journal_of(first):
        skeleton = messages.skeleton("walker", figure, 10.0)
        writer = journal.create(tmp_path, "walker", skeleton, "src")
        for k, pose in enumerate(poses):
            n = first + k
            fields = messages.frame("walker", skeleton["layout"], n, n / 10, pose)
            writer.append(wire.decode(wire.encode("frame/walker", {"v": 1, "src": "src", "seq": n, "stamp": 0,
                                                                   **fields})), 0)
        writer.close()
        return writer.path

    taken = journal_of(0)
    assert main(["recover", str(taken), str(tmp_path / "exact.bvh")]) == 0
    assert main(["recover", str(taken), str(tmp_path / "short.bvh"), "--precision", "2"]) == 0
    assert main(["recover", str(taken), str(tmp_path / "take.trk")]) == 0
    take, exact, short = (formats.read(tmp_path / name) for name in ("take.trk", "exact.bvh", "short.bvh"))
    assert np.array_equal(take.sequence.sample(take.sequence.times), poses)
    joints = take.hierarchy.joint_names

    def where(motion):  # every joint's world position at every frame
        h = motion.hierarchy
        values = dof_values(h, motion.sequence, motion.sequence.times)
        return kinematics.positions(h, values, [h.group(j).frame for j in joints])

    assert np.abs(where(exact) - where(take)).max() < 1e-9  # exact: the same doubles
    digits = np.abs(short.sequence.sample(short.sequence.times) - exact.sequence.sample(exact.sequence.times))
    rotational = [short.hierarchy.is_rotational(name) for name in short.sequence.names]
    assert 0 < digits.max() and digits[:, rotational].max() <= np.radians(0.005) + 1e-12
    assert digits[:, ~np.array(rotational)].max() <= 0.005 + 1e-12
    assert (tmp_path / "short.bvh").stat().st_size < (tmp_path / "exact.bvh").stat().st_size
    capsys.readouterr()
    (tmp_path / "link.trk").symlink_to(taken)
    late = journal_of(20)
    before = taken.read_bytes()
    for argv, said in (([taken, tmp_path / "x.trk", "--precision", "2"], "--precision applies to text formats"),
                       ([taken, tmp_path / "link.trk"], f"is the input {taken}; give another output"),
                       ([late, tmp_path / "late.bvh"], "start at 0 s")):
        assert main(["recover", *map(str, argv)]) == 2, argv
        error = capsys.readouterr().err
        assert error.startswith("track: error:") and said in error and error.count("\n") == 1, error
    assert taken.read_bytes() == before and not (tmp_path / "late.bvh").exists()


def test_json_never_holds_nan_or_infinity_and_csv_quotes_as_rfc_4180(tmp_path, capsys):
    from trackcore.commands._common import print_json
    from trackcore.formats import csv
    from trackcore.sequence import Motion, Sequence

    print_json({"a": float("nan"), "b": [np.inf, 1.5], "c": np.array([1.0, -np.inf]), "d": np.float64(2)})
    assert json.loads(capsys.readouterr().out) == {"a": None, "b": [None, 1.5], "c": [1.0, None], "d": 2.0}
    names = ['plain', 'with,comma', 'with "quote"', "line\nbreak"]
    motion = Motion(None, Sequence.from_frames([0.0, 0.5], names, np.arange(8.0).reshape(2, 4), rate=2))
    csv.write(tmp_path / "t.csv", motion)
    import csv as stdlib_csv
    with open(tmp_path / "t.csv", newline="") as handle:
        rows = list(stdlib_csv.reader(handle))
    assert rows[0] == ["time", *names] and rows[2] == ["0.5", "4", "5", "6", "7"]
    assert (tmp_path / "t.csv").read_bytes().startswith(b'time,plain,"with,comma","with ""quote""","line\nbreak"\r\n')


# Names a verb's JSON must not use: a path is `input` or `output`; a time, a rate or an angle carries its
# unit in its name (`start_s`, `rate_hz`, `at_s`, `_deg`/`_rad`).
UNSUFFIXED = {"out", "file", "paths", "seconds", "duration", "start", "end", "rate", "time", "times", "at",
              "to", "from", "delay", "overlap", "cycle", "support", "stride", "speed", "tolerance_rad"}


def _keys(value):
    if isinstance(value, dict):
        for key, item in value.items():
            yield key, item
            yield from _keys(item)
    elif isinstance(value, list):
        for item in value:
            yield from _keys(item)


def test_every_verbs_json_names_paths_counts_and_units_alike(bvh_dir, tmp_path, monkeypatch, capsys):
    from harness import run

    monkeypatch.chdir(tmp_path)
    simple, walk = bvh_dir / "simple_2joint.bvh", bvh_dir / "walk01_zxy.bvh"
    runs = {
        "info": ["info", walk], "positions": ["positions", walk, "--frames", "0:3"],
        "convert": ["convert", walk, "w.trk"], "compress": ["compress", walk, "c.trk"],
        "edit": ["edit", simple, "e.trk", "--at", "0", "--value", "1"],
        "retime": ["retime", simple, "r.trk", "--mode", "single", "--at", "0.0333333", "--to", "0.02"],
        "concat": ["concat", simple, simple, "cc.trk"], "blend": ["blend", simple, simple, "b.trk", "--overlap", "0:0.02"],
        "plot": ["plot", simple, "--out", "p.png"], "walk": ["walk", "walk.trk", "--duration", "0.2"],
        "sample": ["sample", "walking", "s.trk", "--duration", "0.2"], "keys": ["keys", "keys"],
        "trim": ["trim", walk, "t.trk", "--from", "1"], "diff": ["diff", walk, "w.trk"],
        "mirror": ["mirror", walk, "m.trk"], "plugins": ["plugins"],
        "correct": ["correct", simple, "f.trk", "--floor", "-100", "--effectors", "End"],
        "render": ["render", simple, "--out", "r.png"],
    }
    for verb, argv in runs.items():
        outcome = run([*argv, "--json"])
        assert outcome.code == 0, outcome
        report = json.loads(outcome.out)
        for key, value in _keys(report):
            assert key not in UNSUFFIXED, f"{verb}: {key!r} in {outcome.out[:300]}"
            if key == "frames":
                assert isinstance(value, int), f"{verb}: frames = {value!r}"
            if re.search(r"_(s|hz|deg|rad|m|m_s|units)$|^(tolerance|keys|keys_before|keys_after)$", key):
                numbers = value if isinstance(value, list) else [value]
                assert all(v is None or isinstance(v, (int, float)) and not isinstance(v, bool)
                           for v in numbers), f"{verb}: {key} = {value!r} is no number"
        if len(argv) > 1 and verb not in ("walk", "sample", "keys", "plugins"):
            assert "input" in report, verb
        if verb not in ("info", "positions", "diff", "plugins"):
            assert "output" in report, verb


def test_the_daemons_json_lines_name_paths_and_units_alike(bvh_dir, tmp_path):
    """play and run (a short file, a short duration: they end by themselves) print JSON lines with the
    rules of every verb's JSON; bus endpoints nobody listens on."""
    env = dict(os.environ, TRACK_BUS_PUB=free_endpoint(), TRACK_BUS_SUB=free_endpoint())
    source = str(bvh_dir / "simple_2joint.bvh")
    for argv, paths in ((["play", source], {"input": source}),
                        (["run", "walking", "--duration", "0.2", "--record", "w.trk"], {"output": "w.trk"})):
        done = subprocess.run([sys.executable, "-m", "trackcore.cli", *argv, "--json"], cwd=tmp_path, env=env,
                              capture_output=True, text=True, timeout=120)
        assert done.returncode == 0, done.stderr
        events = [json.loads(line) for line in done.stdout.splitlines()]
        assert {e["event"] for e in events} >= {"ready", "done"}, events
        for key, _ in _keys(events):
            assert key not in UNSUFFIXED | {"rate", "seconds", "record", "out"}, (argv, key)
        found = {key: value for event in events for key, value in event.items() if key in paths}
        assert found == paths, (argv, events)


def test_docs_cli_lists_every_option_of_every_verb_it_documents():
    """Each `## track VERB ...` heading of docs/cli.md names exactly the verb's options (view and studio,
    which have a page of their own, at least name real ones)."""
    text = (Path(__file__).resolve().parent.parent / "docs" / "cli.md").read_text()
    headings = re.findall(r"^## `track (\w+) (.*)`$", text, re.M)
    assert len(headings) >= 15
    for verb, usage in headings:
        documented = set(re.findall(r"--[a-z][a-z-]*", usage))
        options = _options(verb) - {"-h", "--help"}
        if verb in ("view", "studio"):
            assert documented <= options, (verb, documented - options)
        else:
            assert documented == options, (verb, documented ^ options)
