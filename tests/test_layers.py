"""The layering docs/architecture.md states holds: import-linter checks pyproject.toml's contracts."""

import shutil
import subprocess
import sys
from pathlib import Path

from conftest import require

ROOT = Path(__file__).resolve().parents[1]


def lint_imports(*args):
    require(shutil.which("lint-imports", path=str(Path(sys.executable).parent)) is not None,
            "import-linter (in the test extra) checks the layers")
    command = [str(Path(sys.executable).parent / "lint-imports"), "--no-cache", *args]
    return subprocess.run(command, cwd=ROOT, capture_output=True, text=True, timeout=300)


def test_every_layering_contract_is_kept():
    done = lint_imports()
    assert done.returncode == 0, done.stdout + done.stderr
    assert "0 broken" in done.stdout and "6 kept" in done.stdout


def test_a_broken_contract_fails_the_check(tmp_path):
    config = tmp_path / "broken.toml"
    config.write_text('[tool.importlinter]\nroot_packages = ["trackcore"]\n\n[[tool.importlinter.contracts]]\n'
                      'name = "kinematics without the skeleton"\ntype = "forbidden"\n'
                      'source_modules = ["trackcore.kinematics"]\nforbidden_modules = ["trackcore.hierarchy"]\n')
    done = lint_imports("--config", str(config))
    assert done.returncode == 1 and "BROKEN" in done.stdout and "trackcore.kinematics -> trackcore.hierarchy" in done.stdout
