"""The viewer's relay without a browser: its WebSocket contract, latest-only delivery, and the `track view` CLI."""

import asyncio
import json
import signal
import socket
import subprocess
import sys
import time

import numpy as np
import zmq

from bus_helpers import ROOT, json_line, receive_until, synthetic_skeleton, wait_until
from trackcore.bus import Publisher, messages, wire
from trackcore.nodes.viewer.outbox import Outbox


def test_an_outbox_keeps_the_newest_message_of_each_topic_in_the_order_last_put():
    async def scenario():
        outbox = Outbox()
        for n in range(100):
            outbox.put("frame/a", b"a%d" % n)
        outbox.put("skeleton/b", b"skeleton")
        outbox.put("frame/b", b"b0")
        outbox.put("frame/a", b"a-last")
        first = await outbox.take()
        outbox.put("status", "{}")
        second = await asyncio.wait_for(outbox.take(), 1)
        return outbox, first, second

    outbox, first, second = asyncio.run(scenario())
    assert first == [b"skeleton", b"b0", b"a-last"]
    assert second == ["{}"]
    assert outbox.replaced == 100


class Page:
    """A WebSocket client of the relay standing in for a page; collects what it is sent."""

    def __init__(self, url):
        self.url = url.replace("http://", "ws://") + "ws"
        self.frames, self.texts = [], []

    async def read(self, until, timeout=10.0, pause=None):
        """Read until ``until(self)`` is true; with ``pause=(after, seconds)``, stop reading a while."""
        import aiohttp

        async with aiohttp.ClientSession() as client, client.ws_connect(self.url, max_msg_size=0) as socket:
            deadline = time.monotonic() + timeout
            while not until(self):
                if pause and pause[0](self):
                    await asyncio.sleep(pause[1])
                    pause = None
                message = await socket.receive(timeout=max(0.01, deadline - time.monotonic()))
                if message.type.name == "BINARY":
                    self.frames.append(wire.decode(message.data))
                elif message.type.name == "TEXT":
                    self.texts.append(json.loads(message.data))
                else:
                    raise AssertionError(f"relay closed the WebSocket: {message}")

    def of(self, kind):
        return [m for m in self.frames if m.kind == kind]


def start_viewer(processes):
    viewer = processes.start("view", "--port", "0", "--json")
    ready = json_line(viewer)
    assert ready["event"] == "ready"
    return viewer, ready["url"]


def status(url):
    import urllib.request

    with urllib.request.urlopen(url + "status", timeout=5) as response:
        return json.load(response)


def test_the_relay_forwards_checked_bus_frames_definitions_first(broker, bus_config, processes):
    _, url = start_viewer(processes)
    skeleton = synthetic_skeleton("walker", 3)
    broken = {**synthetic_skeleton("broken", 2), "hierarchy": {"nodes": [{"name": "x", "parent": "nowhere"}]}}
    raw = zmq.Context.instance().socket(zmq.PUB)
    raw.setsockopt(zmq.LINGER, 0)
    raw.connect(bus_config.pub)
    page = Page(url)
    with Publisher("test", bus_config) as publisher:
        assert publisher.wait_for_subscriber("skeleton/walker", 10)
        publisher.send("skeleton/broken", broken, retain=True)
        publisher.send("skeleton/walker", skeleton, retain=True)
        assert publisher.wait_for_subscriber("frame/walker", 10)
        common = {"v": 1, "src": "raw", "seq": 0, "stamp": 0}
        # the frame socket conflates: one bad frame at a time (sent again until the relay counts it)
        for reason, fields in (("no_skeleton", messages.frame("walker", "0" * 16, 1, 0.0, [1, 2, 3])),
                               ("bad_length", messages.frame("walker", skeleton["layout"], 2, 0.0, [1, 2]))):
            frame = wire.encode("frame/walker", {**common, **fields})
            assert wait_until(lambda: raw.send(frame) or status(url)["dropped"].get(reason, 0) >= 1, 10, step=0.1)

        async def publish_and_read():
            async def publish():
                while not page.texts:  # the page is connected
                    await asyncio.sleep(0.01)
                for n in range(3, 8):
                    publisher.send("frame/walker", messages.frame("walker", skeleton["layout"], n, n / 100, [n, 0, -n]))
                    await asyncio.sleep(0.05)
            await asyncio.gather(publish(), page.read(lambda p: any(f["n"] == 7 for f in p.of("frame"))))

        asyncio.run(publish_and_read())
        raw.close()
    assert page.texts[0]["type"] == "status" and page.texts[0]["trackball"] is True
    kinds = [m.kind for m in page.frames if m.kind != "heartbeat"]
    assert kinds[0] == "skeleton" and set(kinds[1:]) == {"frame"}
    assert [m.name for m in page.of("skeleton")] == ["walker"]
    assert page.of("skeleton")[0]["layout"] == skeleton["layout"]
    numbers = [f["n"] for f in page.of("frame")]
    assert numbers == sorted(numbers) and 1 not in numbers and 2 not in numbers and numbers[-1] == 7
    assert messages.values_of(page.of("frame")[-1]).tolist() == [7, 0, -7]
    dropped = status(url)["dropped"]
    assert dropped.get("no_skeleton", 0) >= 1 and dropped.get("bad_length", 0) >= 1 and dropped.get("bad_field", 0) >= 1


def test_a_page_that_stops_reading_gets_the_newest_frame_never_a_backlog(broker, bus_config, processes):
    _, url = start_viewer(processes)
    dofs, count = 16000, 300  # 128 KB frames: far more than the socket buffers between relay and page
    skeleton = synthetic_skeleton("heavy", dofs)
    page = Page(url)
    with Publisher("heavy", bus_config) as publisher:
        assert publisher.wait_for_subscriber("skeleton/heavy", 10)
        publisher.send("skeleton/heavy", skeleton, retain=True)
        assert publisher.wait_for_subscriber("frame/heavy", 20)
        values = np.zeros(dofs)

        async def publish_and_read():
            async def publish():
                while not page.of("frame"):
                    await asyncio.sleep(0.01)
                for n in range(1, count):
                    values[0] = n
                    publisher.send("frame/heavy", messages.frame("heavy", skeleton["layout"], n, n / 100, values))
                    await asyncio.sleep(0.005)
            publisher.send("frame/heavy", messages.frame("heavy", skeleton["layout"], 0, 0.0, values))
            await asyncio.gather(publish(), page.read(
                lambda p: any(f["n"] == count - 1 for f in p.of("frame")), timeout=30,
                pause=(lambda p: bool(p.of("frame")), 2.0)))

        asyncio.run(publish_and_read())
    numbers = [f["n"] for f in page.of("frame")]
    assert numbers == sorted(numbers) and numbers[-1] == count - 1
    assert len(numbers) < count * 2 / 3, f"{len(numbers)} of {count} frames: the relay queued a backlog"
    assert messages.values_of(page.of("frame")[-1])[0] == count - 1


def test_pages_from_other_origins_and_other_host_names_are_refused(processes):
    import urllib.error
    import urllib.request

    import aiohttp

    _, url = start_viewer(processes)

    async def handshake(origin):
        async with aiohttp.ClientSession() as client:
            try:
                async with client.ws_connect(url.replace("http", "ws") + "ws", headers={"Origin": origin}):
                    return 101
            except aiohttp.WSServerHandshakeError as error:
                return error.status

    assert asyncio.run(handshake("http://evil.example")) == 403
    assert asyncio.run(handshake("null")) == 403
    assert asyncio.run(handshake(url.rstrip("/"))) == 101
    rebound = urllib.request.Request(url + "status", headers={"Host": f"evil.example:{url.rstrip('/').rsplit(':', 1)[1]}"})
    try:
        urllib.request.urlopen(rebound, timeout=5)
        raise AssertionError("a request for another host name was answered")
    except urllib.error.HTTPError as error:
        assert error.code == 403
    assert status(url)["type"] == "status"


def test_with_a_daemon_named_drags_go_to_it_as_control_messages_it_accepts(broker, bus_config, processes):
    import aiohttp

    from trackcore_devices.bus_pointer import pointer_of
    from trackcore.bus import Subscriber

    viewer = processes.start("view", "--port", "0", "--json", "--trackball-daemon", "devices")
    url = json_line(viewer)["url"]
    drag = [{"type": "pointer", "x": x, "y": 0.5 * x, "buttons": 1, "shift": False} for x in (0.0, 0.2, 0.4)]
    drag.append({"type": "pointer", "x": 2.0, "y": 0.2, "buttons": 0, "shift": True, "wheel": 0.1})

    async def send():
        async with aiohttp.ClientSession() as client, client.ws_connect(url.replace("http", "ws") + "ws") as socket:
            for event in drag:
                await socket.send_str(json.dumps(event))
            while status(url)["input_sent"] < len(drag):  # the relay took them all before the page leaves
                await asyncio.sleep(0.02)

    with Subscriber(["control/devices", "input/"], bus_config) as listener, \
            Publisher("witness", bus_config) as witness:
        assert witness.wait_for_subscriber("control/devices", 5)  # the broker has passed the subscription on
        asyncio.run(send())
        got = []
        assert receive_until(listener, got, lambda _: len([g for g in got if g.kind == "control"]) == len(drag), 5)
    assert [m.topic for m in got if m.kind != "heartbeat"] == ["control/devices"] * len(drag)
    pointers = [pointer_of(m["set"]) for m in got if m.kind == "control"]
    assert pointers == [(0.0, 0.0, 1, False, 0.0), (0.2, 0.1, 1, False, 0.0), (0.4, 0.2, 1, False, 0.0),
                        (1.0, 0.2, 0, True, 0.1)]
    assert status(url)["input_sent"] == len(drag)


def run_track(*args, timeout=20):
    return subprocess.run([sys.executable, "-m", "trackcore.cli", *args], capture_output=True, text=True,
                          timeout=timeout, cwd=ROOT)


def test_view_help_has_an_example():
    result = run_track("view", "--help")
    assert result.returncode == 0
    assert "example: track view --port" in result.stdout and "--port" in result.stdout


def test_a_port_in_use_is_a_one_line_error(bus_config):
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        result = run_track("view", "--port", str(port))
    assert result.returncode == 2
    assert result.stderr.strip().splitlines() == [
        f"track: error: cannot serve on 127.0.0.1:{port}: Address already in use"]


def test_a_bad_port_is_refused():
    result = run_track("view", "--port", "70000")
    assert result.returncode == 2 and "track: error: argument --port" in result.stderr


def test_sigint_stops_the_viewer_cleanly(processes):
    viewer, url = start_viewer(processes)
    assert status(url)["node"].startswith("view-")
    assert processes.stop(viewer, signal.SIGINT) == 0
    assert json_line(viewer)["event"] == "stopped"
    assert "Traceback" not in "".join(viewer.errors)
