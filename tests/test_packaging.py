"""The distribution: every folder of Python code is installed under the project's names, and a wheel
installed (not editable) in a fresh venv carries its data and runs from any folder."""

import importlib.util
import json
import os
import shutil
import subprocess
import sys
import tomllib
import urllib.request
import zipfile
from pathlib import Path

from bus_helpers import json_line
from conftest import require
from venv_helpers import QUIET_PIP, fresh_venv, pip_install

ROOT = Path(__file__).resolve().parent.parent


def test_every_package_folder_is_listed_in_pyproject():
    setuptools = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
    folders = {name: Path(folder) for name, folder in setuptools["package-dir"].items()}
    found = set()
    for name, folder in folders.items():
        for init in (ROOT / folder).rglob("__init__.py"):
            relative = init.parent.relative_to(ROOT / folder).parts
            found.add(".".join((name, *relative)))
    assert found == set(setuptools["packages"])


def test_built_in_plugins_install_under_the_projects_own_names():
    import trackcore_devices
    import trackcore_generators

    assert Path(trackcore_generators.__file__).parent == ROOT / "generators"
    assert Path(trackcore_devices.__file__).parent == ROOT / "devices"


def _project_copy(target):
    """The project's files without what builds and runs leave behind (a build from the tree itself
    would leave build/ there, whose stale files later wheels would carry)."""
    left_behind = shutil.ignore_patterns(".git", "build", "dist", "*.egg-info", "__pycache__", ".*cache*",
                                         ".hypothesis", "track-demo", ".venv")
    return shutil.copytree(ROOT, target, ignore=left_behind)


def _package_data(source):
    """Every file inside the installed packages' folders that is not Python code, as wheel paths."""
    folders = tomllib.loads((source / "pyproject.toml").read_text())["tool"]["setuptools"]["package-dir"]
    return {f"{name}/{path.relative_to(source / folder).as_posix()}"
            for name, folder in folders.items() for path in (source / folder).rglob("*")
            if path.is_file() and path.suffix not in (".py", ".pyc") and "__pycache__" not in path.parts}


RESOURCES = """
import json, trackcore, trackcore_devices, trackcore_generators
from importlib.resources import files
from trackcore.bus import config
print(json.dumps({"packages": [trackcore.__file__, trackcore_devices.__file__, trackcore_generators.__file__],
                  "data": [str(files("trackcore.data") / "figures" / "humanoid.toml"),
                           str(files("trackcore.data") / "bus.toml"), str(files("trackcore_devices") / "defaults.toml"),
                           str(files("trackcore.nodes.viewer") / "static" / "index.html")],
                  "bus": config.load().pub}))
"""


def test_a_wheel_installed_in_a_fresh_venv_runs_from_another_folder(tmp_path, processes):
    require(importlib.util.find_spec("wheel") is not None, "the wheel package (test extra) builds the wheel")
    source = _project_copy(tmp_path / "source")
    build = subprocess.run([sys.executable, "-m", "pip", "wheel", "--quiet", "--no-deps", "--no-build-isolation",
                            "--no-index", "--wheel-dir", str(tmp_path / "dist"), str(source)],
                           capture_output=True, text=True, timeout=300, env={**os.environ, **QUIET_PIP})
    assert build.returncode == 0, build.stderr
    (wheel,) = (tmp_path / "dist").glob("trackcore-*.whl")
    with zipfile.ZipFile(wheel) as archive:
        inside = set(archive.namelist())
    assert _package_data(source) <= inside  # the humanoid, the bus and device defaults, the viewer's page
    assert {"trackcore/data/figures/humanoid.toml", "trackcore_devices/defaults.toml",
            "trackcore/nodes/viewer/static/index.html"} <= inside
    assert not any(name.startswith(("tests/", "generators/", "devices/", "configs/")) for name in inside)

    python = fresh_venv(tmp_path / "venv")
    pip_install(python, wheel)
    installed = tmp_path / "venv"
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    environment = {k: v for k, v in os.environ.items() if not k.startswith(("TRACK_", "PYTHON"))}

    def track(*argv):
        done = subprocess.run([str(installed / "bin" / "track"), *argv], cwd=elsewhere, env=environment,
                              capture_output=True, text=True, timeout=300)
        assert done.returncode == 0, done.stderr
        return done.stdout

    found = json.loads(subprocess.run([str(python), "-c", RESOURCES], cwd=elsewhere, env=environment,
                                      capture_output=True, text=True, check=True).stdout)
    for path in found["packages"] + found["data"]:  # the wheel's, not the source tree's
        assert Path(path).is_relative_to(installed) and Path(path).is_file(), path
    assert found["bus"] == "tcp://127.0.0.1:7410"  # the bus defaults, read from the wheel

    listed = json.loads(track("plugins", "--json"))
    assert {g["name"] for g in listed["generators"]} >= {"keyframe", "walking", "ik", "coach_trainee"}
    assert {d["name"] for d in listed["devices"]} >= {"spaceball", "magellan", "spacemouse", "trackball"}
    assert listed["failed"] == []
    assert [(d["module"], d["in_use"]) for d in listed["device_daemons"]] == [("trackcore_devices.service", True)]
    demo = json.loads(track("demo", "--out", "demo", "--duration", "1", "--json"))
    written = [elsewhere / path for path in demo["files"].values()]  # relative to the folder it ran in
    assert written and all(path.is_relative_to(elsewhere / "demo") and path.is_file() for path in written)
    assert demo["report"]["trainee"]["deepest_penetration_m"] < demo["report"]["coach"]["deepest_penetration_m"]
    devices = [json.loads(line) for line in track("devices", "--list", "--json", "--no-hid").splitlines()]
    assert devices == []  # the device defaults (from the wheel) name no port

    view = processes.start("view", "--port", "0", "--json", track=[str(installed / "bin" / "track")], cwd=elsewhere)
    url = json_line(view, timeout=30)["url"]
    with urllib.request.urlopen(url, timeout=10) as page:
        assert page.read() == Path(found["data"][3]).read_bytes()  # the installed page, served
    assert processes.stop(view) == 0
