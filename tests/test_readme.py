"""The README runs as written: every line of its tour in an empty folder, in order, and `.ci/run` runs
its test command verbatim in a fresh virtual environment."""

import ast
import importlib.metadata
import json
import os
import re
import subprocess
import sys
import tomllib
from pathlib import Path


ROOT = Path(__file__).resolve().parent.parent
README = (ROOT / "README.md").read_text()
CI = (ROOT / ".ci" / "run").read_text()


def blocks(after):
    """The code blocks of the README section starting with the heading ``after``."""
    section = README.split(after, 1)[1].split("\n## ", 1)[0]
    return re.findall(r"```\n(.*?)```", section, re.S)


def test_every_line_of_the_tour_runs_as_it_stands_in_an_empty_folder(tmp_path):
    """Each line goes to a shell as written (comments and all), in order, in an empty folder, with this
    environment's `track` first on PATH, as a user pastes it after the README's install command."""
    lines = [line for line in blocks("## A tour")[0].splitlines() if line.strip()]
    assert len(lines) >= 15 and all(line.startswith("track ") for line in lines)
    env = dict(os.environ, PATH=f"{Path(sys.executable).parent}{os.pathsep}{os.environ.get('PATH', '')}")
    printed = {}
    for line in lines:
        done = subprocess.run(["bash", "-c", line], cwd=tmp_path, env=env, capture_output=True, text=True,
                              timeout=600)
        assert done.returncode == 0 and "Traceback" not in done.stderr, (line, done.stdout[-2000:], done.stderr)
        printed[line.split("#")[0].strip()] = done.stdout
    for made in ("walk.bvh", "walk.trk", "fixed.trk", "small.trk", "slow.trk", "ab.trk", "knee.png", "step.bvh",
                 "mirrored.bvh", "walk.glb", "walk.usda", "walk.gif"):
        assert (tmp_path / made).stat().st_size > 0, made
    info = json.loads(printed["track info walk.bvh --json"])
    assert {"l_heel", "l_toe_tip", "r_heel", "r_toe_tip"} <= {site["name"] for site in info["sites"]}
    corrected = json.loads(next(out for line, out in printed.items() if line.startswith("track correct")))
    assert corrected["output"] == "fixed.trk" and corrected["after"]["violating_frames"] == 0
    small = json.loads(next(out for line, out in printed.items() if line.startswith("track compress")))
    assert small["keys_after"] < small["keys_before"]


def test_ci_runs_the_readmes_test_command_verbatim_in_a_fresh_venv():
    """The README starts with exactly two commands: one installs and runs `track demo`, one installs the
    test dependencies and runs the whole suite; .ci/run runs the second as its last line, in a fresh venv."""
    install, test = blocks("# trackcore")[:2]
    assert README.startswith(f"# trackcore\n\n```\n{install}```\n```\n{test}```\n")
    assert test.strip() == "pip install -e '.[test]' && pytest"
    lines = CI.splitlines()
    venv = next(k for k, line in enumerate(lines) if re.match(r"python3? -m venv ", line))
    assert "activate" in " ".join(lines[venv:venv + 3])
    assert lines[-1] == test.strip()
    assert install.strip() == "pip install -e . && track demo"


def test_the_benchmark_command_installs_every_library_a_benchmark_imports():
    """`pip install -e '.[bench]' && python benchmarks/run.py` from a fresh venv: each module a benchmark
    imports comes from the standard library, trackcore, the base dependencies or the bench extra."""
    (command,) = blocks("## Benchmarks")
    assert command.strip() == "pip install -e '.[bench]' && python benchmarks/run.py"
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    wanted = {_name(d) for d in project["dependencies"] + project["optional-dependencies"]["bench"]}
    wanted.add(project["name"])  # trackcore installs trackcore_generators and trackcore_devices too
    local = {p.stem for p in (ROOT / "benchmarks").glob("*.py")} | {"trackcore"}
    distributions = importlib.metadata.packages_distributions()
    for script in (ROOT / "benchmarks").glob("*.py"):
        for module in _imported(script) - local - set(sys.stdlib_module_names):
            provided = {_name(d) for d in distributions.get(module, [module])}
            assert provided & wanted, f"{script.name} imports {module}, which the bench extra does not install"


def _name(requirement):
    return re.split(r"[<>=!~\[; ]", requirement, 1)[0].lower().replace("_", "-")


def _imported(script):
    tree = ast.parse(script.read_text())
    names = {alias.name for node in ast.walk(tree) if isinstance(node, ast.Import) for alias in node.names}
    names |= {node.module for node in ast.walk(tree) if isinstance(node, ast.ImportFrom) and node.module and not node.level}
    return {name.split(".")[0] for name in names}
