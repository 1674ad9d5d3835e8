"""`track view FILE`: one command plays a file in the viewer, on a private bus, no broker started by hand."""

import asyncio
import json
import signal
import time
import urllib.request
from pathlib import Path

import numpy as np

from bus_helpers import json_line, wait_until
from trackcore import formats
from trackcore.bus import wire
from trackcore.nodes.player import frames


def status(url):
    with urllib.request.urlopen(url + "status", timeout=5) as response:
        return json.load(response)


def page_messages(url, until, timeout=20.0):
    """Open the page's WebSocket and collect decoded bus messages until ``until(messages)``."""
    import aiohttp

    async def read():
        messages = []
        async with aiohttp.ClientSession() as client, \
                client.ws_connect(url.replace("http://", "ws://") + "ws", max_msg_size=0) as socket:
            deadline = time.monotonic() + timeout
            while not until(messages):
                message = await socket.receive(timeout=max(0.01, deadline - time.monotonic()))
                if message.type.name == "BINARY":
                    messages.append(wire.decode(message.data))
        return messages

    return asyncio.run(read())


def test_the_file_plays_once_a_page_opens_with_the_files_own_values(processes, bvh_dir):
    source = bvh_dir / "sinusoidal_4joint.bvh"
    viewer = processes.start("view", source, "--port", "0", "--json")
    ready = json_line(viewer, timeout=30)
    assert ready["event"] == "ready" and ready["figure"] == "sinusoidal_4joint" and ready["input"] == str(source)
    assert ready["sub"].startswith("ipc://") and ready["pub"].startswith("ipc://")
    folder = Path(ready["sub"][len("ipc://"):]).parent
    url = ready["url"]
    assert wait_until(lambda: status(url)["received"].get("skeleton", 0) >= 1, 20)
    assert "frame" not in status(url)["received"]  # nothing is played to nobody
    motion = formats.read(source)
    _, values, _, _ = frames(motion)
    count = len(values)
    messages = page_messages(url, lambda m: any(x.kind == "frame" and x["n"] == count - 1 for x in m))
    assert messages[0].kind == "skeleton" and messages[0]["dofs"] == motion.hierarchy.dofs
    played = [m for m in messages if m.kind == "frame"]
    numbers = [m["n"] for m in played]
    assert numbers == sorted(numbers) and numbers[-1] == count - 1 and len(played) > count // 2
    for message in played:
        assert np.allclose(np.frombuffer(message["values"], "<f8"), values[message["n"]])
    assert processes.stop(viewer, signal.SIGTERM, timeout=20) == 0
    stopped = json_line(viewer)
    assert stopped["event"] == "stopped" and stopped["played"] == count
    assert not folder.exists()


def test_loop_plays_again_and_again(processes, bvh_dir):
    viewer = processes.start("view", bvh_dir / "simple_2joint.bvh", "--loop", "--port", "0", "--json")
    url = json_line(viewer, timeout=30)["url"]
    messages = page_messages(url, lambda m: any(x.kind == "frame" and x["n"] >= 6 for x in m))
    laps = {m["n"] // 2 for m in messages if m.kind == "frame"}
    assert len(laps) >= 2
    assert processes.stop(viewer, signal.SIGINT, timeout=20) == 0


def test_a_file_with_a_bus_option_or_a_missing_file_is_a_one_line_error(processes, bvh_dir, tmp_path):
    for args in ([bvh_dir / "walk01_zxy.bvh", "--sub", "tcp://127.0.0.1:1"], [tmp_path / "none.bvh"], ["--loop"]):
        viewer = processes.start("view", *args, "--port", "0")
        assert viewer.wait(30) == 2
        assert wait_until(lambda: viewer.errors, 5)
        lines = "".join(viewer.errors).strip().splitlines()
        assert lines[-1].startswith("track: error:") and not any("Traceback" in line for line in lines)


def test_a_file_name_that_is_no_bus_name_plays_under_a_safe_one(processes, bvh_dir, tmp_path):
    odd = tmp_path / ".my take (2).bvh"
    odd.write_bytes((bvh_dir / "simple_2joint.bvh").read_bytes())
    viewer = processes.start("view", odd, "--port", "0", "--json")
    ready = json_line(viewer, timeout=30)
    assert ready["figure"] == "my_take__2_"
    assert wait_until(lambda: status(ready["url"])["received"].get("skeleton", 0) >= 1, 20)
    assert processes.stop(viewer, signal.SIGTERM, timeout=20) == 0
    assert not any("Traceback" in line for line in viewer.errors)
