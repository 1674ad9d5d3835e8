"""The player's clock: frames due at start + n / (rate * speed), whatever each send costs; and the verbs' CLI."""

import subprocess
import sys

import numpy as np
import pytest

from bus_helpers import ROOT, SHARED_BVH
from trackcore import formats
from trackcore.cli import main
from trackcore.nodes import player


class Clock:
    """A fake monotonic clock: sleeping advances it exactly, each send costs ``cost`` seconds."""

    def __init__(self, cost):
        self.now, self.cost = 100.0, cost

    def monotonic(self):
        return self.now

    def sleep(self, seconds):
        self.now += seconds


class Recording:
    def __init__(self, clock):
        self.clock, self.sent = clock, []

    def send(self, topic, fields, retain=False):
        self.sent.append((self.clock.now, topic, fields))
        self.clock.now += self.clock.cost

    def beat(self, *args, **kwargs):
        pass


@pytest.mark.parametrize("cost, speed", [(0.0, 1.0), (0.003, 1.0), (0.0005, 4.0)])
def test_a_long_loop_never_drifts(monkeypatch, cost, speed):
    motion = formats.read(SHARED_BVH / "sinusoidal_4joint.bvh")
    clock = Clock(cost)
    monkeypatch.setattr(player, "time", clock)
    publisher = Recording(clock)
    frames = 10 * len(motion.sequence.times)
    player.play(motion, publisher, "sine", loop=True, speed=speed, stopped=lambda: len(publisher.sent) > frames)
    sent = [(at, fields) for at, topic, fields in publisher.sent if topic == "frame/sine"]
    period = 1 / (60 * speed)
    lateness = np.array([at - 100.0 - fields["n"] * period for at, fields in sent[1:]])
    assert np.all(lateness >= -1e-9) and lateness.max() <= cost + 1e-9
    assert [fields["n"] for _, fields in sent] == list(range(len(sent)))
    t = np.array([fields["t"] for _, fields in sent])
    assert np.all(np.diff(t) > 0) and np.allclose(np.diff(t), 1 / 60)


def test_frames_follow_the_hierarchy_and_mark_the_keyed_instants():
    from trackcore.sequence import Motion, Sequence
    from trackcore.track import Track

    original = formats.read(SHARED_BVH / "sinusoidal_4joint.bvh")
    times, values = original.sequence.frames()
    dofs = original.hierarchy.dofs
    tracks = {dofs[0]: Track(times[::2], values[::2, 0]), dofs[2]: Track(times, values[:, 2])}
    sparse = Motion(original.hierarchy, Sequence.from_tracks(tracks, rate=60.0))
    played_times, played, velocities, keyed = player.frames(sparse)
    assert np.array_equal(played_times, times)
    assert np.array_equal(played[::2, 0], values[::2, 0]) and np.array_equal(played[:, 2], values[:, 2])
    assert np.all(played[:, 1] == 0) and np.all(velocities[:, 1] == 0)
    assert keyed[:, 0].tolist() == [1, 0] * (len(times) // 2)
    assert keyed[:, 1].sum() == 0 and keyed[:, 2].all()


VERBS = ["bus", "keys", "play", "run", "record", "recover", "deform", "up"]


@pytest.mark.parametrize("verb", VERBS)
def test_every_verb_has_help_with_an_example(verb, capsys):
    with pytest.raises(SystemExit) as done:
        main([verb, "--help"])
    assert done.value.code == 0
    assert f"example: track {verb} " in capsys.readouterr().out


@pytest.mark.parametrize("args, message", [
    (["play", "missing.bvh"], "missing.bvh"),
    (["play", str(SHARED_BVH / "simple_2joint.bvh"), "--speed", "0"], "--speed"),
    (["record", "--out", "/tmp/x", "--compress", "much"], "tolerance"),
    (["record", "--out", "/proc/no/such/dir"], "cannot record here"),
    (["run", "level", "--drive", "tz=rv"], "--drive"),
    (["deform", "--mesh", "nowhere.obj"], "nowhere.obj"),
    (["up", "nowhere.toml"], "nowhere.toml"),
])
def test_user_errors_are_one_line_and_exit_2(args, message):
    done = subprocess.run([sys.executable, "-m", "trackcore.cli", *args], capture_output=True, text=True,
                          timeout=60, cwd=ROOT, env={"TRACK_BUS_PUB": "tcp://127.0.0.1:1", "PATH": ""})
    lines = done.stderr.strip().splitlines()
    assert done.returncode == 2 and "Traceback" not in done.stderr
    assert lines[-1].startswith("track: error: ") and message in lines[-1]


@pytest.mark.parametrize("args, message", [
    (["play", str(SHARED_BVH / "simple_2joint.bvh"), "--wait", "nan"], "--wait"),
    (["play", str(SHARED_BVH / "simple_2joint.bvh"), "--speed", "inf"], "--speed"),
    (["play", str(SHARED_BVH / "simple_2joint.bvh"), "--figure", "a/b"], "--figure 'a/b': a name on the bus is"),
    (["run", "os:path"], "is not a generator class"),
    (["run", "level", "--rate", "inf"], "--rate inf"),
    (["run", "level", "--duration", "-1"], "--duration -1"),
    (["record", "--out", "/tmp/x", "--max-jump", "0"], "--max-jump"),
    (["record", "--out", "/tmp/x", "--figure", "../up"], "--figure '../up'"),
    (["bus", "--pub", "tcp://127.0.0.1:99999"], "PORT 0 to 65535"),
    (["keys", "/tmp/x", "--name", "../evil"], "--name '../evil'"),
])
def test_bad_arguments_of_the_bus_verbs_are_one_line_before_any_socket(args, message, capsys, monkeypatch):
    monkeypatch.setenv("TRACK_BUS_PUB", "tcp://127.0.0.1:1")
    monkeypatch.setenv("TRACK_BUS_SUB", "tcp://127.0.0.1:2")
    assert main(args) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("track: error: ") and message in err
