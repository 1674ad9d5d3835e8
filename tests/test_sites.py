"""`track info` and `track positions --sites`: end sites and named sites, with their positions."""

import json

import numpy as np

from motions import humanoid_walk
from trackcore import formats, kinematics
from trackcore.cli import main
from trackcore.sequence import dof_values


def test_info_lists_end_sites_with_their_joint_offset_and_first_position(bvh_dir, capsys):
    source = bvh_dir / "walk01_zxy.bvh"
    assert main(["info", str(source), "--json"]) == 0
    sites = json.loads(capsys.readouterr().out)["sites"]
    assert [s["name"] for s in sites] == ["RightFoot.end", "LeftFoot.end", "Head.end", "RightHand.end",
                                          "LeftHand.end"]
    assert [s["joint"] for s in sites] == ["RightFoot", "LeftFoot", "Head", "RightHand", "LeftHand"]
    motion = formats.read(source)
    h = motion.hierarchy
    world = kinematics.forward(h, dof_values(h, motion.sequence, motion.sequence.times[:1]))[0]
    for site in sites:
        assert np.allclose(site["position"], world[h.index(site["name"]), :3, 3])
        assert np.allclose(site["offset"], h.node(site["name"]).offset)
    assert main(["info", str(source)]) == 0
    assert "LeftHand.end on LeftHand:" in capsys.readouterr().out


def test_the_humanoids_named_sites_survive_bvh_and_positions_reports_them(tmp_path, capsys):
    walk = humanoid_walk()
    formats.write(tmp_path / "walk.bvh", walk)
    assert main(["info", str(tmp_path / "walk.bvh"), "--json"]) == 0
    named = {s["name"]: s["joint"] for s in json.loads(capsys.readouterr().out)["sites"]}
    assert named["l_heel"] == "l_ankle" and named["r_toe_tip"] == "r_toe" and named["head_top"] == "head"
    assert main(["positions", str(tmp_path / "walk.bvh"), "--sites", "--frames", "0:5", "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    h = walk.hierarchy
    expected = kinematics.positions(h, dof_values(h, walk.sequence, walk.sequence.times[:5]), report["sites"])
    assert np.abs(np.array(report["site_positions"]) - expected).max() < 1e-9 * 1.75 + 1e-12
    assert main(["positions", str(tmp_path / "walk.bvh"), "--sites", "--frames", "0:1"]) == 0
    header, row = capsys.readouterr().out.splitlines()[:2]
    columns = header.split(",")
    heel = columns.index("l_heel.y")
    assert abs(float(row.split(",")[heel]) - expected[0, report["sites"].index("l_heel"), 1]) < 1e-9
    assert main(["positions", str(tmp_path / "walk.bvh"), "--frames", "0:1", "--json"]) == 0
    assert "sites" not in json.loads(capsys.readouterr().out)  # only when asked
