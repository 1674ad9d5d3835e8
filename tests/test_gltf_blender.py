"""Blender (the bpy module) imports our glTF exports: every joint's world position at every frame equals
ours within 1e-4 of the body height (Blender turns glTF's Y-up world into its Z-up one: x, -z, y). And we
read Blender's own export: a rig with two actions comes back as two takes, every bone where Blender has it.

bpy pins numpy below 2, so it lives in a virtual environment of its own: ``$TRACK_BLENDER_PYTHON``, else
``.ci/blender/bin/python`` (made by .ci/run), else this interpreter if it has bpy."""

import importlib.util
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from conftest import require
from gltf_helpers import SOURCES, height, source_motion, world_positions
from trackcore import formats
from trackcore.nodes import skin

ROOT = Path(__file__).resolve().parent.parent
SCRIPT = Path(__file__).parent / "gltf" / "blender_positions.py"
EXPORT = Path(__file__).parent / "gltf" / "blender_export.py"


def blender_python():
    for candidate in (os.environ.get("TRACK_BLENDER_PYTHON"), ROOT / ".ci" / "blender" / "bin" / "python"):
        if candidate and Path(candidate).is_file():
            return str(candidate)
    return sys.executable if importlib.util.find_spec("bpy") else None


@pytest.fixture(scope="module")
def python():
    pytest.importorskip("trackcore.formats.gltf")
    found = blender_python()
    require(found is not None, "no Python with bpy (pip install 'trackcore[blender]' in a venv of its own, "
                               "then set TRACK_BLENDER_PYTHON)")
    return found


@pytest.mark.parametrize("name, mesh", [(n, False) for n in SOURCES if n != "zero_frames.bvh"]
                         + [("humanoid", True), ("walk01_zxy.bvh", True)])
def test_blender_places_every_joint_where_we_do(python, bvh_dir, tmp_path, name, mesh):
    motion = source_motion(bvh_dir, name)
    bound = skin.bind(motion.hierarchy, *skin.capsules(motion.hierarchy)) if mesh else None
    path = tmp_path / "motion.glb"
    formats.write(path, motion, skin=bound)
    times = motion.sequence.frame_times()
    (tmp_path / "times.json").write_text(json.dumps({"times": times.tolist()}))
    result = subprocess.run([python, str(SCRIPT), str(path), str(tmp_path / "times.json"),
                             str(tmp_path / "blender.json")], capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, result.stderr[-2000:]
    report = json.loads((tmp_path / "blender.json").read_text())
    ours = world_positions(motion)
    columns = [report["bones"].index(joint) for joint in motion.hierarchy.joint_names]
    theirs = np.array(report["positions"])[:, columns]
    error = np.abs(theirs - ours[..., [0, 2, 1]] * [1, -1, 1]).max()
    assert error <= 1e-4 * height(ours)
    print(f"Blender {report['version']}: {name}{' with capsules' if mesh else ''}, {len(times)} frames, "
          f"{len(columns)} joints: largest error {error / height(ours):.2e} of the height")


def test_we_read_blenders_export_every_action_a_take_every_bone_where_blender_has_it(python, tmp_path):
    path, report_path = tmp_path / "rig.glb", tmp_path / "blender.json"
    result = subprocess.run([python, str(EXPORT), str(path), str(report_path)], capture_output=True, text=True,
                            timeout=600)
    assert result.returncode == 0, result.stderr[-2000:]
    report = json.loads(report_path.read_text())
    motion = formats.read(path)
    takes = {take.meta["name"]: take for take in (motion.sequence, *motion.extra_sequences)}
    assert sorted(takes) == sorted(report["actions"]) and motion.sequence.rate == report["fps"]
    h = motion.hierarchy
    for name, rows in report["actions"].items():
        times = takes[name].frame_times()
        assert times.size == len(rows)
        ours = world_positions(motion.replace(sequence=takes[name]), times)[..., [0, 2, 1]] * [1, -1, 1]
        columns = [h.joint_names.index(bone) for bone in rows[0]]
        theirs = np.array([list(row.values()) for row in rows])
        error = np.abs(ours[:, columns] - theirs).max()
        assert error <= 1e-5 * height(theirs[..., [0, 2, 1]])
        assert np.ptp(theirs, axis=0).max() > 0.1  # the bones move
        print(f"Blender {report['version']} export, action {name}: {len(rows)} frames, {len(columns)} bones: "
              f"largest error {error:.2e} m")
