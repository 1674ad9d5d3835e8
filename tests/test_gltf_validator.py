"""The Khronos glTF validator (npm `gltf-validator`, run by node) finds no error and no warning in any
export of the shared files and the humanoid: .glb and .gltf, with and without a skinned mesh."""

import json
import os
import shutil
import subprocess
from pathlib import Path

import pytest

from conftest import require
from gltf_helpers import SOURCES, source_motion
from trackcore import formats
from trackcore.cli import main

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
    return files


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
