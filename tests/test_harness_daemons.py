"""The hardening harness for the verbs that run until stopped (bus, play, run, record, deform, up, view,
studio, devices): what a user gets wrong makes each fail at once with one error line, as a real process.

They run as processes, all at once, because a case that wrongly succeeded would serve forever; the bus
endpoints point at ports nobody listens on, so nothing reaches another test's broker.
"""

import os
import subprocess
import sys

import pytest

from bus_helpers import free_endpoint, free_port
from harness import Outcome, Snapshot, check


@pytest.fixture(scope="module")
def files(tmp_path_factory, bvh_dir):
    root = tmp_path_factory.mktemp("daemons")
    (root / "a.bvh").write_bytes((bvh_dir / "simple_2joint.bvh").read_bytes())
    (root / "garbage.bvh").write_bytes(b"HIERARCHY\nROOT x\n{\nOFFSET 0 0\n")
    (root / "garbage.toml").write_bytes(b"[endpoints\npub = \n")
    (root / "garbage.obj").write_bytes(b"v 0 0\nf 1 2 9\n")
    (root / "unknown.toml").write_bytes(b'[[node]]\nverb = "frobnicate"\n')
    (root / "section.toml").write_bytes(b'[nosuch]\nx = 1\n')
    (root / "a-file").write_text("not a folder")
    return root


CASES = {
    "bus: missing config": (["bus", "--config", "{root}/missing.toml"], "no such bus settings file"),
    "bus: broken config": (["bus", "--config", "{root}/garbage.toml"], "garbage.toml"),
    "bus: unknown section": (["bus", "--config", "{root}/section.toml"], "unknown section"),
    "bus: off loopback without keys": (["bus", "--pub", "tcp://0.0.0.0:{port}"], "CURVE"),
    "play: missing file": (["play", "{root}/missing.bvh"], "No such file"),
    "play: broken file": (["play", "{root}/garbage.bvh"], "garbage.bvh"),
    "play: speed": (["play", "{root}/a.bvh", "--speed", "nan"], "--speed"),
    "play: scale": (["play", "{root}/a.bvh", "--scale", "-1"], "--scale"),
    "run: no such generator": (["run", "nosuch"], "nosuch"),
    "run: not a generator": (["run", "os.path:join"], "os.path:join"),
    "run: module not found": (["run", "no_such_module:Thing"], "no_such_module"),
    "run: infinite rate": (["run", "walking", "--rate", "inf"], "--rate"),
    "run: zero rate": (["run", "walking", "--rate", "0"], "--rate"),
    "run: unknown parameter": (["run", "walking", "--param", "nosuch=1"], "nosuch"),
    "record: folder is a file": (["record", "--out", "{root}/a-file"], "a-file"),
    "record: folder cannot be made": (["record", "--out", "/proc/no/such"], "/proc/no/such"),
    "record: tolerance": (["record", "--out", "{root}/takes", "--compress", "abc"], "abc"),
    "deform: missing mesh": (["deform", "--mesh", "{root}/missing.obj"], "missing.obj"),
    "deform: broken mesh": (["deform", "--mesh", "{root}/garbage.obj"], "garbage.obj"),
    "deform: sides": (["deform", "--sides", "2"], "--sides"),
    "up: missing setup": (["up", "{root}/missing.toml"], "missing.toml"),
    "up: broken setup": (["up", "{root}/garbage.toml"], "garbage.toml"),
    "up: unknown verb": (["up", "{root}/unknown.toml"], "frobnicate"),
    "view: port": (["view", "--port", "70000"], "--port"),
    "view: missing file": (["view", "{root}/missing.bvh", "--port", "0"], "No such file"),
    "view: broken file": (["view", "{root}/garbage.bvh", "--port", "0"], "garbage.bvh"),
    "studio: missing file": (["studio", "{root}/missing.bvh", "--port", "0", "--no-browser"], "No such file"),
    "studio: broken file": (["studio", "{root}/garbage.bvh", "--port", "0", "--no-browser"], "garbage.bvh"),
    "studio: figure name": (["studio", "--figure", "a/b", "--port", "0", "--no-browser"], "--figure"),
    "view: daemon name": (["view", "--trackball-daemon", "a/b"], "--trackball-daemon"),
    "devices: broken config": (["devices", "--config", "{root}/garbage.toml", "--no-hid"], "garbage.toml"),
}


def test_every_daemon_refuses_what_a_user_gets_wrong_at_once_in_one_line(files):
    env = dict(os.environ, TRACK_BUS_PUB=free_endpoint(), TRACK_BUS_SUB=free_endpoint())
    env.pop("TRACK_BUS_CONFIG", None)
    before = Snapshot(files)
    started = {}
    for name, (argv, _) in CASES.items():
        argv = [a.format(root=files, port=free_port()) for a in argv]
        started[name] = (argv, subprocess.Popen([sys.executable, "-m", "trackcore.cli", *argv], cwd=files, env=env,
                                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True))
    failures = []
    for name, (argv, process) in started.items():
        try:
            out, err = process.communicate(timeout=120)
        except subprocess.TimeoutExpired:
            process.kill()
            out, err = process.communicate()
            failures.append(f"{name}: still running after 120 s")
            continue
        outcome = Outcome(argv, process.returncode, out, err)
        try:
            check(outcome, ())
            assert outcome.code == 2 and CASES[name][1] in err, outcome
        except AssertionError as error:
            failures.append(f"{name}: {error}")
    before.assert_unchanged()
    assert not failures, "\n\n".join(failures)
