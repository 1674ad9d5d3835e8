"""The publisher never blocks: against a broker that stops reading it drops and counts, and says so."""

import time
from dataclasses import replace

import numpy as np
import zmq

from bus_helpers import free_endpoint, synthetic_skeleton
from trackcore.bus import Publisher, messages, wire


def test_a_stalled_broker_makes_the_publisher_drop_never_wait(bus_config):
    stalled = zmq.Context.instance().socket(zmq.XSUB)
    stalled.setsockopt(zmq.RCVHWM, 1)
    stalled.setsockopt(zmq.RCVBUF, 4096)
    stalled.setsockopt(zmq.LINGER, 0)
    endpoint = free_endpoint()
    stalled.bind(endpoint)
    stalled.send(b"\x01")
    skeleton = synthetic_skeleton("w", 180)
    count = 20000
    frame = messages.frame("w", skeleton["layout"], 0, 0.0, np.zeros(180))
    with Publisher("pub", replace(bus_config, pub=endpoint, publisher_hwm=10), linger=0) as publisher:
        deadline = time.monotonic() + 10
        while not stalled.poll(10):
            assert time.monotonic() < deadline, "the publisher never reached the broker"
            publisher.send("frame/w", frame)
        stalled.recv()
        before = publisher.sent
        results = [publisher.send("frame/w", frame) for _ in range(count)]
        assert publisher.sent - before + publisher.dropped == count
        assert publisher.dropped == results.count(False) > count / 2
    stalled.close()


def test_retained_messages_answer_replay_subscriptions_to_their_token_alone(bus_config):
    endpoint = free_endpoint()
    broker_side = zmq.Context.instance().socket(zmq.XSUB)
    broker_side.setsockopt(zmq.LINGER, 0)
    broker_side.bind(endpoint)
    broker_side.send(b"\x01heartbeat/")
    beat = messages.heartbeat("pub", 1, 0.0, "running")

    def answer(subscription, publisher, wait=0.3):
        broker_side.send(b"\x01" + subscription)
        deadline = time.monotonic() + wait
        while time.monotonic() < deadline:
            publisher.serve()
            if broker_side.poll(10):
                return broker_side.recv()
        return None

    with Publisher("pub", replace(bus_config, pub=endpoint)) as publisher:
        publisher.send("skeleton/w", synthetic_skeleton("w", 2), retain=True)
        deadline = time.monotonic() + 10
        while not broker_side.poll(10):
            assert time.monotonic() < deadline, "the publisher never reached the broker"
            publisher.send("heartbeat/pub", beat)
        assert broker_side.recv().startswith(b"heartbeat/pub\0")
        while broker_side.poll(50):
            broker_side.recv()
        assert answer(b"skeleton/", publisher) is None
        assert answer(wire.replay_subscription("c0ffee", b"meshdef/"), publisher) is None
        for token in ("a1", "b2"):
            replayed = answer(wire.replay_subscription(token, b"skeleton/w\0"), publisher, wait=10)
            assert replayed.startswith(f"replay/{token}/skeleton/w\0".encode())
            message = wire.decode(replayed)
            assert (message.topic, message.replay, message["seq"]) == ("skeleton/w", token, 0)
            assert message.raw.startswith(b"skeleton/w\0")
        assert not broker_side.poll(200)
    goodbye = wire.decode(broker_side.recv()) if broker_side.poll(2000) else None
    assert goodbye.topic == "heartbeat/pub" and goodbye["state"] == messages.GOODBYE
    broker_side.close()
