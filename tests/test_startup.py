"""Start-up: `track --help` and the verbs that only read, list and write BVH or .trk files never import
scipy, matplotlib or zmq (which take most of a start-up), as ``python -X importtime`` lists the imports of
a fresh interpreter. The time itself is benchmarks/bench_startup.py's."""

import re
import subprocess
import sys

import pytest

HEAVY = ("scipy", "matplotlib", "zmq")


def imported(*argv, cwd):
    """The top-level modules a fresh ``track ARGV`` imports, and its exit status."""
    done = subprocess.run([sys.executable, "-X", "importtime", "-m", "trackcore.cli", *argv], cwd=cwd,
                          capture_output=True, text=True, timeout=120)
    names = re.findall(r"^import time:\s+\d+ \|\s+\d+ \|\s*([\w.]+)\s*$", done.stderr, re.M)
    assert names, done.stderr[-2000:]  # importtime listed them: an empty list would prove nothing
    return {name.split(".")[0] for name in names}, done.returncode


@pytest.mark.parametrize("argv", [
    ["--help"],
    ["info", "{bvh}/simple_2joint.bvh"],
    ["info", "{bvh}/walk01_zxy.bvh", "--json"],
    ["positions", "{bvh}/walk01_zxy.bvh", "--json"],
    ["convert", "{bvh}/walk01_zxy.bvh", "{tmp}/walk.trk"],
    ["edit", "--help"],
], ids=lambda argv: " ".join(argv[:1] + [a.rsplit("/", 1)[-1] for a in argv[1:]]))
def test_reading_and_listing_import_no_heavy_library(bvh_dir, tmp_path, argv):
    argv = [a.format(bvh=bvh_dir, tmp=tmp_path) for a in argv]
    modules, code = imported(*argv, cwd=tmp_path)
    assert code == 0
    assert "numpy" in modules or argv[-1] == "--help"
    assert not modules & set(HEAVY), f"track {' '.join(argv)} imports {sorted(modules & set(HEAVY))}"


def test_the_verbs_that_need_them_still_import_them(bvh_dir, tmp_path):
    """The check above sees a heavy import when there is one: compress's banded solve is scipy's."""
    modules, code = imported("compress", str(bvh_dir / "walk01_zxy.bvh"), str(tmp_path / "small.trk"),
                             cwd=tmp_path)
    assert code == 0 and "scipy" in modules
