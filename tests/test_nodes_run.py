"""`track run` as a process: live frames, control/<node> changes (refused when out of schema), input axis maps, --record."""

import signal

import numpy as np

from bus_helpers import json_line, receive_until, wait_until
from trackcore import formats
from trackcore.bus import Publisher, Subscriber, messages
from trackcore.generator import Generator
from trackcore.params import Schema

GENERATOR = '''
from trackcore.generator import Generator
from trackcore.params import Param, Schema


class Level(Generator):
    """Holds the pelvis at (amplitude, offset) in x and y: a generator whose output shows its parameters."""

    name = "level"
    params = Schema(Param("amplitude", float, 1.0, low=0, high=10), Param("offset", float, 0.0, low=-5, high=5))

    def start(self):
        self.dofs = ["pelvis.tx", "pelvis.ty"]

    def step(self, t, dt, inputs):
        return [self.values["amplitude"], self.values["offset"]]
'''


def pelvis(subscriber, timeout=5):
    """The (tx, ty) of the next frame, with its number and time."""
    for message in subscriber.messages(timeout):
        if message.kind == "frame":
            dofs = subscriber.skeletons["level"]["dofs"]
            values = messages.values_of(message)
            return message["n"], message["t"], (values[dofs.index("pelvis.tx")], values[dofs.index("pelvis.ty")])
    raise AssertionError("no frame")


def test_runner_obeys_control_and_input_and_records_what_it_published(tmp_path, broker, processes, bus_config):
    (tmp_path / "level_gen.py").write_text(GENERATOR)
    record = tmp_path / "live.trk"
    runner = processes.start("run", "level_gen:Level", "--param", "amplitude=2", "--rate", "50",
                             "--drive", "tz=offset:-1:3", "--record", record, "--json",
                             env={"PYTHONPATH": str(tmp_path)})
    assert json_line(runner)["node"] == "level"
    seen = {}
    with Subscriber(["frame/level", "heartbeat/level"], bus_config) as subscriber, \
            Publisher("test", bus_config) as control:

        def settles(expected):
            def check():
                n, t, value = pelvis(subscriber)
                seen[n] = t
                return value == expected
            return wait_until(check, 5, step=0)

        assert settles((2.0, 0.0))
        assert control.wait_for_subscriber("control/level", 5)
        control.send("control/level", messages.control(amplitude=3.5))
        assert settles((3.5, 0.0))
        control.send("control/level", messages.control(amplitude=99.0))
        control.send("control/level", messages.control(nonsense=1))
        event = {"device": "spaceball", "kind": "motion", "axes": [0, 0, 0.5, 0, 0, 0], "raw": [0] * 6,
                 "buttons": 0, "pressed": [], "released": []}
        control.send("input/spaceball", event)
        assert settles((3.5, 2.0))
        heard = []  # the next heartbeat, however long a loaded machine takes to send it (one a second)
        assert receive_until(subscriber, heard, lambda m: m.kind == "heartbeat", 20)
        assert [m for m in heard if m.kind == "heartbeat"][0]["stats"]["refused"] == 2
    assert processes.stop(runner, signal.SIGINT) == 0
    done = json_line(runner)
    assert done["event"] == "done" and done["refused"] == 2
    take = formats.read(record)
    assert take.sequence.times.size == done["sent"]
    assert np.array_equal(take.sequence.times, np.arange(done["sent"]) / 50)
    assert all(take.sequence.times[n] == t for n, t in seen.items())
    tx = take.sequence.sample(take.sequence.times, ["pelvis.tx"])[:, 0]
    assert tx[0] == 2.0 and tx[-1] == 3.5 and set(np.unique(tx)) == {2.0, 3.5}


def test_an_unknown_generator_is_one_line_exit_2(processes):
    runner = processes.start("run", "no-such-generator")
    assert runner.wait(20) == 2
    assert wait_until(lambda: runner.errors, 2)
    assert "".join(runner.errors).startswith("track: error: no generator named 'no-such-generator'")


SLOW = '''
import time

from trackcore.generator import Generator
from trackcore.params import Schema


class Slow(Generator):
    """Takes 20 ms a step: at 100 Hz it falls behind real time by 10 ms a frame."""

    name = "slow"
    params = Schema()

    def start(self):
        self.dofs = ["pelvis.tx"]

    def step(self, t, dt, inputs):
        time.sleep(0.02)
        return [t]
'''


def test_a_runner_that_falls_behind_real_time_says_so_and_still_sends_every_frame(tmp_path, broker, processes):
    """Each line is awaited as it comes (a loaded machine starts the process slowly), and stderr is read to
    its end before its warning is looked for (the thread reading it may lag behind the process's exit)."""
    (tmp_path / "slow_gen.py").write_text(SLOW)
    runner = processes.start("run", "slow_gen:Slow", "--rate", "100", "--duration", "1", "--json",
                             env={"PYTHONPATH": str(tmp_path)})
    assert json_line(runner, timeout=60)["event"] == "ready"
    behind = json_line(runner, timeout=30)
    assert behind["event"] == "behind" and behind["behind_s"] >= 0.2 and 0 < behind["frame"] < 100
    done = json_line(runner, timeout=60)
    assert done["event"] == "done" and done["sent"] == 101 and done["late"] > 50
    assert runner.wait(30) == 0
    assert wait_until(lambda: runner.stderr.closed, 30)  # all of stderr has been read
    warnings = [line for line in runner.errors if line.startswith("track: warning: ")]
    assert warnings[0].startswith("track: warning: run slow is ") and "behind real time" in warnings[0]


class Reaching(Generator):
    """Reaches for a target that moves along x with time; counts how often its ``targets`` is looked up."""

    name = "reaching"
    params = Schema()
    dofs = ["pelvis.tx"]
    lookups = 0

    def start(self):
        self.goal = np.eye(4)

    def step(self, t, dt, inputs):
        self.goal = np.eye(4)
        self.goal[0, 3] = t
        return [t]

    @property
    def targets(self):
        type(self).lookups += 1
        return lambda: {"target": self.goal}


def test_the_runner_publishes_each_frames_targets_and_asks_the_generator_for_them_once(broker, bus_config):
    from trackcore.figure import humanoid
    from trackcore.nodes.runner import Runner

    generator = Reaching(humanoid())
    with Publisher("reaching", bus_config) as publisher, Subscriber(["control/reaching"], bus_config) as control, \
            Subscriber(["frame/reaching"], bus_config) as witness:
        runner = Runner(generator, publisher, control, "reaching", "reaching", rate=100.0)
        assert publisher.wait_for_subscriber("frame/reaching", 10)
        sent = runner.run(lambda: False, duration=0.1)
        frames = []
        assert receive_until(witness, frames, lambda m: m.kind == "frame" and m["n"] == sent - 1, 20)
    targets = {m["n"]: np.frombuffer(m["targets"]["target"], "<f8").reshape(4, 4) for m in frames if m.kind == "frame"}
    assert sent == 11 and sorted(targets) == list(range(sent))
    assert all(matrix[0, 3] == n / 100.0 for n, matrix in targets.items())  # each frame's own target
    assert Reaching.lookups == 1
