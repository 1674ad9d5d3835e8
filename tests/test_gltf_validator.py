"""The Khronos glTF validator (npm `gltf-validator`, run by node) finds no error and no warning in any
export of the shared files and the humanoid: .glb and .gltf, with and without a skinned mesh, with two takes."""

import json
import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from conftest import require
from gltf_helpers import SOURCES, source_motion
from trackcore import formats
from trackcore.cli import main
from trackcore.trim import trim

ROOT = Path(__file__).resolve().parent.parent
VALIDATOR_MODULES = Path(os.environ.get("TRACK_GLTF_VALIDATOR", ROOT / ".ci" / "node" / "node_modules"))
SCRIPT = Path(__file__).parent / "gltf" / "validate.js"


@pytest.fixture(scope="module")
def exports(bvh_dir, tmp_path_factory):
    """Every export: each source as .glb and .gltf, and with the capsule skin."""
    pytest.importorskip("trackcore.formats.gltf")
    require(shutil.which("node") is not None, "node is not installed")
    require((VALIDATOR_MODULES / "gltf-validator").is_dir(),
            f"gltf-validator is not installed in {VALIDATOR_MODULES} "
            "(npm install --prefix .ci/node gltf-validator)")
    folder = tmp_path_factory.mktemp("gltf")
    files = []
    for name in SOURCES:
        stem = Path(name).stem
        formats.write(folder / f"{stem}.glb", source_motion(bvh_dir, name))
        source = str(bvh_dir / name) if name != "humanoid" else str(folder / "humanoid.trk")
        if name == "humanoid":
            formats.write(source, source_motion(bvh_dir, name))
        assert main(["convert", source, str(folder / f"{stem}.gltf")]) == 0
        files += [folder / f"{stem}.glb", folder / f"{stem}.gltf"]
        if name not in ("zero_frames.bvh", "cmu_rest_1frame.bvh"):
            assert main(["convert", source, str(folder / f"{stem}_capsules.glb"), "--mesh", "capsule"]) == 0
            files.append(folder / f"{stem}_capsules.glb")
    obj = folder / "boxes.obj"  # an OBJ mesh of the user's: a box around every joint of the walk's rest pose
    obj.write_text(_boxes(source_motion(bvh_dir, "walk01_zxy.bvh")))
    assert main(["convert", str(bvh_dir / "walk01_zxy.bvh"), str(folder / "walk_obj.gltf"), "--mesh", str(obj)]) == 0
    walk = source_motion(bvh_dir, "humanoid")  # two takes: two animations
    formats.write(folder / "takes.glb", walk.replace(extra_sequences=(trim(walk.sequence, 0.2, 0.6),)))
    return files + [folder / "walk_obj.gltf", folder / "takes.glb"]


def _boxes(motion, size=3.0):
    """OBJ text: a quad-faced box around each joint at the rest pose."""
    from trackcore.formats.rig import rest_world, rig_of

    corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]) * size
    quads = [(1, 3, 4, 2), (5, 6, 8, 7), (1, 2, 6, 5), (3, 7, 8, 4), (1, 5, 7, 3), (2, 4, 8, 6)]
    lines = []
    for k, world in enumerate(rest_world(motion.hierarchy, rig_of(motion.hierarchy))):
        lines += [f"v {x:.6f} {y:.6f} {z:.6f}" for x, y, z in corners + world[:3, 3]]
        lines += ["f " + " ".join(str(8 * k + i) for i in quad) for quad in quads]
    return "\n".join(lines) + "\n"


def test_the_khronos_validator_reports_no_error_and_no_warning(exports, capsys):
    capsys.readouterr()
    result = subprocess.run(["node", str(SCRIPT), *map(str, exports)], capture_output=True, text=True,
                            timeout=300, env={**os.environ, "NODE_PATH": str(VALIDATOR_MODULES)})
    assert result.returncode == 0, result.stderr
    reports = [json.loads(line) for line in result.stdout.splitlines()]
    assert len(reports) == len(exports)
    for report in reports:
        issues = report["issues"]
        serious = [m for m in issues["messages"] if m["severity"] <= 1]
        assert issues["numErrors"] == 0 and issues["numWarnings"] == 0, (report["file"], serious)
    infos = sorted({m["code"] for r in reports for m in r["issues"]["messages"]})
    print(f"gltf-validator {reports[0]['validator']}: {len(reports)} files, 0 errors, 0 warnings; infos: {infos}")
