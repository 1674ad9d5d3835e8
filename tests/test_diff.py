"""`track diff`: distances between two takes of one figure, rotations modulo 2 pi, exit 1 above the tolerance."""

import json

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from trackcore import formats
from trackcore.cli import main
from trackcore.diff import angle_difference, diff
from trackcore.edit import all_keys, assemble
from trackcore.errors import EditError
from trackcore.same_figure import renamed
from trackcore.sequence import Motion


@given(st.floats(-50, 50), st.floats(-50, 50), st.integers(-5, 5))
def test_angle_differences_ignore_whole_turns(a, b, turns):
    gap = angle_difference(a, b + 2 * np.pi * turns)
    assert 0 <= gap <= np.pi + 1e-12
    assert gap == pytest.approx(abs(np.angle(np.exp(1j * (a - b)))), abs=1e-9)


def _with_changes(motion, name, offset):
    tracks = all_keys(motion.sequence)
    tracks[name].values = tracks[name].values + offset
    return Motion(motion.hierarchy, assemble(motion.sequence, tracks), motion.source, dict(motion.meta))


def test_a_whole_turn_on_a_rotation_is_no_difference(bvh_dir):
    walk = formats.read(bvh_dir / "walk01_zxy.bvh")
    turned = _with_changes(walk, "LeftArm.Zrotation", 2 * np.pi)
    result = diff(walk, turned)
    assert result.dofs["LeftArm.Zrotation"] < 1e-9
    assert result.max_distance < 1e-9 * 180


def test_a_moved_joint_is_found_and_its_distance_measured(bvh_dir):
    walk = formats.read(bvh_dir / "walk01_zxy.bvh")
    raised = _with_changes(walk, "Hips.Yposition", 3.0)
    result = diff(walk, raised)
    assert result.max_distance == pytest.approx(3.0) and result.mean_distance == pytest.approx(3.0)
    assert result.dofs["Hips.Yposition"] == pytest.approx(3.0)
    assert all(figures["max"] == pytest.approx(3.0) for figures in result.joints.values())
    bent = diff(walk, _with_changes(walk, "LeftForeArm.Xrotation", np.radians(30)))
    moved = {j for j, figures in bent.joints.items() if figures["max"] > 1e-9}
    assert moved == {"LeftHand"}
    assert bent.dofs["LeftForeArm.Xrotation"] == pytest.approx(np.radians(30))


def test_the_exit_status_follows_the_tolerance(bvh_dir, tmp_path, capsys):
    walk = formats.read(bvh_dir / "walk01_zxy.bvh")
    raised = tmp_path / "raised.trk"
    formats.write(raised, _with_changes(walk, "Hips.Yposition", 3.0))
    source = str(bvh_dir / "walk01_zxy.bvh")
    assert main(["diff", source, source]) == 0
    capsys.readouterr()
    assert main(["diff", source, str(raised), "--json"]) == 1
    report = json.loads(capsys.readouterr().out)
    assert report["same"] is False and report["max_distance"] == pytest.approx(3.0)
    assert report["frames"] == walk.sequence.times.size
    assert set(report) == {"input", "frames", "start_s", "end_s", "max_distance", "mean_distance", "joints",
                           "dofs", "tolerance", "same", "units"}  # the fields docs/cli.md lists, no others
    assert main(["diff", source, str(raised), "--tolerance", "3.01"]) == 0
    height = report["tolerance"] / 1e-8  # the default is 1e-6 % of the height
    assert main(["diff", source, str(raised), "--tolerance", f"{300.0 / height * 1.01}%"]) == 0
    assert main(["diff", source, str(raised), "--tolerance", f"{300.0 / height * 0.99}%"]) == 1


def test_different_figures_and_bad_tolerances_are_one_line_errors(bvh_dir, capsys):
    assert main(["diff", str(bvh_dir / "walk01_zxy.bvh"), str(bvh_dir / "simple_2joint.bvh")]) == 2
    assert "not the same figure" in capsys.readouterr().err
    assert main(["diff", str(bvh_dir / "walk01_zxy.bvh"), str(bvh_dir / "walk01_zxy.bvh"),
                 "--tolerance", "much"]) == 2
    assert capsys.readouterr().err.startswith("track: error:")
    assert main(["diff", str(bvh_dir / "walk01_zxy.bvh"), str(bvh_dir / "walk01_zxy.bvh"),
                 "--top", "-1"]) == 2
    error = capsys.readouterr().err
    assert error.startswith("track: error:") and "--top" in error and error.count("\n") == 1


def test_the_library_refuses_motions_of_different_figures_naming_the_first_difference(bvh_dir):
    walk = formats.read(bvh_dir / "walk01_zxy.bvh")
    other = renamed(walk, {"LeftHand": "Hand"})  # every other joint still matches by name
    with pytest.raises(EditError, match="diff: not the same figure: .*'LeftHand'.*'Hand'"):
        diff(walk, other)
    assert diff(walk, renamed(other, {"Hand": "LeftHand"})).max_distance == 0.0
