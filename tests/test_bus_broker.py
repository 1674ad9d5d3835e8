"""The broker as a real process on loopback: replay to late joiners, restarts, bad peers, slow peers, CURVE."""

import json
import signal
import subprocess
import sys
import threading
import time

import msgpack
import numpy as np
import zmq

from bus_helpers import ROOT, free_endpoint, json_line, receive_until, synthetic_skeleton, wait_until
from trackcore.bus import Publisher, Subscriber, messages, wire


def first(subscriber, kind, timeout=5):
    for message in subscriber.messages(timeout):
        if message.kind == kind:
            return message
    raise AssertionError(f"no {kind} message within {timeout}s; dropped {dict(subscriber.dropped)}")


def test_a_late_subscriber_gets_the_skeleton_and_an_early_one_sees_it_once(broker, bus_config):
    skeleton = synthetic_skeleton("walker", 3)
    with Publisher("pub", bus_config) as publisher, Subscriber(["frame/walker"], bus_config) as early:
        assert publisher.wait_for_subscriber("skeleton/walker", 5)
        publisher.send("skeleton/walker", skeleton, retain=True)
        assert first(early, "skeleton")["layout"] == skeleton["layout"]
        with Subscriber(["frame/walker"], bus_config) as late:
            got = first(late, "skeleton")
            assert got["dofs"] == skeleton["dofs"] and got["hierarchy"] == skeleton["hierarchy"]
            assert late.skeletons["walker"]["layout"] == skeleton["layout"]
            publisher.send("frame/walker", messages.frame("walker", skeleton["layout"], 7, 0.07, [1, 2, 3]))
            for subscriber in (early, late):
                frame = first(subscriber, "frame")
                assert frame["n"] == 7 and messages.values_of(frame).tolist() == [1, 2, 3]
            assert sum(1 for m in early.messages(0.3) if m.kind == "skeleton") == 0


def test_a_new_skeleton_layout_replaces_the_cached_one(broker, bus_config):
    old, new = synthetic_skeleton("walker", 2), synthetic_skeleton("walker", 5)
    with Publisher("pub", bus_config) as publisher, Subscriber(["skeleton/"], bus_config) as early:
        assert publisher.wait_for_subscriber("skeleton/walker", 5)
        publisher.send("skeleton/walker", old, retain=True)
        publisher.send("skeleton/walker", new, retain=True)
        list(early.messages(0.3))
        assert early.skeletons["walker"]["layout"] == new["layout"]
        with Subscriber(["skeleton/"], bus_config) as late:
            assert first(late, "skeleton")["layout"] == new["layout"]
            assert [m for m in late.messages(0.3) if m.kind == "skeleton"] == []


def test_garbage_truncated_foreign_and_oversized_messages_are_counted_and_dropped(tmp_path, broker, processes,
                                                                                   bus_config):
    recorder = processes.start("record", "--out", tmp_path, "--json")
    json_line(recorder)
    context = zmq.Context.instance()
    raw = context.socket(zmq.PUB)
    raw.setsockopt(zmq.LINGER, 0)
    raw.connect(bus_config.pub)
    skeleton = synthetic_skeleton("walker", 2)
    good = {"v": 1, "src": "raw", "seq": 0, "stamp": 0}
    frame = {**good, **messages.frame("walker", skeleton["layout"], 1, 0.0, [4.0, 5.0])}
    with Subscriber([""], bus_config) as subscriber:
        def recorder_beats():
            message = subscriber.recv(0.05)
            return message is not None and message.kind == "heartbeat" and message.name.startswith("record-")

        assert wait_until(recorder_beats, 5)
        bad = [
            b"\x00\x01\x02 not a message",
            b"no terminator " * 40,
            b"frame/walker\0" + msgpack.packb(frame)[:-5],
            b"frame/walker\0" + msgpack.packb({**frame, "values": b"1234567"}),
            b"frame/walker\0" + msgpack.packb({**frame, "keyed": b"\1\1\1"}),
            b"frame/nobody\0" + msgpack.packb({**frame, "figure": "nobody", "layout": "unknown"}),
            b"frame/nobody\0" + msgpack.packb(frame),
            b"skeleton/a/b\0" + msgpack.packb({**good, **skeleton, "figure": "a/b"}),
            b"frame/..\0" + msgpack.packb({**frame, "figure": ".."}),
            b"frame/walker\0" + msgpack.packb({**frame, "values": np.array([4.0, np.nan]).tobytes()}),
            b"frame/walker\0" + msgpack.packb({**frame, "t": float("inf")}),
            b"weather/today\0" + msgpack.packb(frame),
            b"frame/walker\0" + b"\xdd\xff\xff\xff\xff",
            b"frame/walker\0" + bytes(wire.MAX_MESSAGE + 1),
        ]
        raw.send(wire.encode("skeleton/walker", {**good, **skeleton}))
        for message in bad:
            raw.send(message)
        raw.send(wire.encode("frame/walker", {**frame, "seq": 1}))
        got = first(subscriber, "frame")
        assert messages.values_of(got).tolist() == [4.0, 5.0]
        assert subscriber.dropped == {"bad_topic": 1, "no_topic": 1, "bad_msgpack": 2, "bad_length": 2, "no_skeleton": 1,
                                      "foreign": 1, "oversized": 1, "bad_field": 1, "bad_name": 2, "non_finite": 2}
        beat = first(subscriber, "heartbeat", timeout=3)
        assert beat.name == "bus" and broker.poll() is None
    raw.close()
    assert processes.stop(recorder) == 0
    take, stopped = json_line(recorder), json_line(recorder)
    assert take["frames"] == 1 and stopped["dropped"] == {"bad_msgpack": 2, "bad_length": 2, "no_skeleton": 1,
                                                          "oversized": 1, "bad_field": 1, "bad_name": 2,
                                                          "non_finite": 2}
    assert processes.stop(broker) == 0
    assert json_line(broker) == {"event": "stopped", "cached": ["skeleton/walker"]}


def test_clients_resume_by_themselves_when_the_broker_is_killed_and_restarted(processes, bus_config):
    bus = processes.start("bus", "--json")
    json_line(bus)
    skeleton = synthetic_skeleton("walker", 4)
    stop = threading.Event()

    def publish():
        with Publisher("pub", bus_config) as publisher:
            publisher.send("skeleton/walker", skeleton, retain=True)
            n = 0
            while not stop.wait(0.005):
                publisher.send("frame/walker", messages.frame("walker", skeleton["layout"], n, 0, [n] * 4))
                publisher.beat()
                n += 1

    thread = threading.Thread(target=publish)
    thread.start()
    try:
        with Subscriber(["frame/walker"], bus_config) as subscriber:
            before = first(subscriber, "frame")["n"]
            bus.send_signal(signal.SIGKILL)
            bus.wait(5)
            list(subscriber.messages(0.3))
            assert subscriber.recv(0.5) is None
            restarted = processes.start("bus", "--json")
            json_line(restarted)
            after = first(subscriber, "frame", timeout=10)["n"]
            assert after > before
            assert subscriber.lost["frame/walker"] > 0
            for topics in (["skeleton/"], ["frame/walker"]):
                with Subscriber(topics, bus_config) as newcomer:
                    assert first(newcomer, "skeleton", timeout=5)["layout"] == skeleton["layout"]
    finally:
        stop.set()
        thread.join(5)


def test_a_slow_subscriber_slows_neither_the_publisher_nor_the_others(tmp_path, processes, bus_config):
    settings = tmp_path / "bus.toml"
    settings.write_text(f'[endpoints]\npub = "{bus_config.pub}"\nsub = "{bus_config.sub}"\n'
                        "[queues]\nbroker_hwm = 500\n")
    bus = processes.start("bus", "--json", env={"TRACK_BUS_CONFIG": str(settings)})
    json_line(bus)
    count, dofs = 3000, 180
    fast = [Subscriber(["frame/walker"], bus_config) for _ in range(2)]
    subscribed(fast, synthetic_skeleton("walker", dofs), bus_config)
    context = zmq.Context.instance()
    slow = context.socket(zmq.SUB)
    slow.setsockopt(zmq.RCVHWM, 10)
    slow.setsockopt(zmq.RCVBUF, 4096)
    slow.setsockopt(zmq.LINGER, 0)
    slow.setsockopt(zmq.SUBSCRIBE, b"frame/")
    slow.connect(bus_config.sub)
    publisher = subprocess.Popen([sys.executable, str(ROOT / "tests" / "bus_helpers.py"), "walker",
                                  str(count), "1000", str(dofs)], stdout=subprocess.PIPE, cwd=ROOT)
    try:
        numbers = [[], []]
        deadline = time.monotonic() + 30
        while min(map(len, numbers)) < count and time.monotonic() < deadline:
            for got, subscriber in zip(numbers, fast):
                message = subscriber.recv(0.001)
                if message is not None and message.kind == "frame":
                    got.append(message["n"])
        summary = json.loads(publisher.communicate(timeout=20)[0])
        assert summary["dropped"] == 0 and summary["sent"] > count
        for got, subscriber in zip(numbers, fast):
            assert got == list(range(count)) and subscriber.lost["frame/walker"] == 0
        received = []
        while slow.poll(200):
            received.append(wire.decode(slow.recv())["n"])
        assert 0 < len(received) < count
        assert np.all(np.diff(received) > 0)
    finally:
        publisher.kill()
        publisher.wait(5)
        publisher.stdout.close()
        for subscriber in fast:
            subscriber.close()
        slow.close()


def subscribed(subscribers, skeleton, config, timeout=20):
    """Return once the broker forwards ``skeleton``'s topic to every one of ``subscribers``: their
    frame subscriptions, made with it, are then in place too (the publisher, started next, waits
    for a subscriber of its frames, which the slow one alone would satisfy)."""
    figure, heard = skeleton["figure"], set()
    with Publisher("probe", config) as probe:
        def everyone():
            probe.send(f"skeleton/{figure}", skeleton)
            heard.update(i for i, s in enumerate(subscribers) if any(m.kind == "skeleton" for m in s.messages(0.05)))
            return len(heard) == len(subscribers)

        assert wait_until(everyone, timeout), f"{len(heard)} of {len(subscribers)} subscribers heard the broker"


def test_binding_off_loopback_without_keys_is_refused_in_one_line(processes):
    bus = processes.start("bus", "--pub", "tcp://0.0.0.0:0", "--sub", free_endpoint())
    assert bus.wait(10) == 2
    errors = "".join(bus.errors) if wait_until(lambda: bus.errors, 2) else ""
    assert errors.startswith("track: error: refusing to bind tcp://0.0.0.0:0 without CURVE keys")
    assert errors.count("\n") == 1 and "Traceback" not in errors


def test_a_second_broker_on_the_same_endpoints_is_refused_in_one_line(broker, processes):
    second = processes.start("bus")
    assert second.wait(20) == 2
    assert wait_until(lambda: second.errors, 2)
    assert "".join(second.errors).startswith("track: error: cannot bind the bus") and broker.poll() is None


def test_a_conflating_subscriber_gets_the_skeleton_then_only_the_newest_frame(broker, bus_config):
    skeleton = synthetic_skeleton("walker", 3)
    with Publisher("pub", bus_config) as publisher, Subscriber(["frame/walker"], bus_config) as witness, \
            Subscriber(["frame/walker"], bus_config, latest=True) as viewer:
        assert publisher.wait_for_subscriber("frame/walker", 5)
        publisher.send("skeleton/walker", skeleton, retain=True)
        for n in range(500):
            publisher.send("frame/walker", messages.frame("walker", skeleton["layout"], n, n / 100, [n] * 3))
        assert receive_until(witness, [], lambda m: m.kind == "frame" and m["n"] == 499, 10)  # all passed the broker
        received = []
        assert receive_until(viewer, received, lambda m: m.kind == "frame" and m["n"] == 499, 10)
    got = [(m.kind, m.get("n")) for m in received]
    frames = [n for kind, n in got[1:]]
    assert got[0] == ("skeleton", None) and frames == sorted(frames) and frames[-1] == 499
    assert len(frames) <= 3, frames  # conflated: the newest frame, never a backlog of 500
