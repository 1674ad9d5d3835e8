"""The posture-design IK generator live on the bus: device events in, the hand following out."""

import signal

import numpy as np

from bus_helpers import json_line, wait_until
from trackcore.bus import Publisher, Subscriber, messages
from trackcore.figure import humanoid
from trackcore.kinematics import positions


def motion(axes):
    return {"device": "spaceball", "kind": "motion", "axes": list(axes), "raw": [0] * 6, "buttons": 0,
            "pressed": [], "released": []}


def test_device_events_on_the_bus_move_the_hand_of_track_run_ik(broker, processes, bus_config):
    runner = processes.start("run", "ik", "--param", "root=r_shoulder", "--param", "end=r_hand",
                             "--param", "speed=0.2", "--rate", "50", "--json")
    assert json_line(runner)["node"] == "ik"
    figure = humanoid()

    def hand(subscriber):
        for message in subscriber.messages(5):
            if message.kind == "frame":
                dofs = subscriber.skeletons["ik"]["dofs"]
                pose = figure.rest_pose.copy()
                pose[figure.dof_index(dofs)] = messages.values_of(message)
                return positions(figure, pose[None], ["r_hand"])[0, 0]
        raise AssertionError("no frame from track run ik")

    with Subscriber(["frame/ik"], bus_config) as subscriber, Publisher("test", bus_config) as device:
        rest = hand(subscriber)
        assert np.allclose(hand(subscriber), rest)  # no input: the hand stays where it is
        assert device.wait_for_subscriber("input/spaceball", 5)
        device.send("input/spaceball", motion((1.0, 0.0, 0.0, 0.0, 0.0, 0.0)))  # push along +x
        assert wait_until(lambda: hand(subscriber)[0] - rest[0] > 0.05, 5, step=0)
        device.send("input/spaceball", motion((0.0,) * 6))  # let go: the hand settles on the target
        assert wait_until(lambda: np.linalg.norm(hand(subscriber) - hand(subscriber)) < 1e-9, 5, step=0)
        held = hand(subscriber)
        moved = held - rest
        assert moved[0] > 0.05 and np.abs(moved[1:]).max() < 0.1 * moved[0]  # mostly along the push
    assert processes.stop(runner, signal.SIGINT) == 0
