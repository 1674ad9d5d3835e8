"""A client written from docs/wire-format.md alone: plain pyzmq and msgpack, no trackcore import.

`foreign_subscriber` runs in its own interpreter, which checks that trackcore was never imported.
"""

import json
import os
import subprocess
import sys
from pathlib import Path

from bus_helpers import ROOT, SHARED_BVH, json_line


def foreign_subscriber(figure, count, timeout_ms=20000):
    """Subscribe to skeleton/<figure> (and its replay) and frame/<figure>; return the skeleton and ``count`` frames."""
    import secrets
    import struct

    import msgpack
    import zmq

    socket = zmq.Context.instance().socket(zmq.SUB)
    socket.setsockopt(zmq.LINGER, 0)
    envelope = f"replay/{secrets.token_hex(8)}/".encode()
    for kind in ("skeleton", "frame"):
        socket.setsockopt(zmq.SUBSCRIBE, f"{kind}/{figure}".encode() + b"\0")
    socket.setsockopt(zmq.SUBSCRIBE, envelope + f"skeleton/{figure}".encode() + b"\0")
    socket.connect(os.environ["TRACK_BUS_SUB"])
    skeletons, frames, replays = {}, [], 0
    while len(frames) < count:
        if not socket.poll(timeout_ms):
            raise TimeoutError(f"{len(frames)} frames only")
        data = socket.recv()
        if data.startswith(envelope):
            data, replays = data[len(envelope):], replays + 1
        topic, _, body = data.partition(b"\0")
        message = msgpack.unpackb(body, raw=False, max_str_len=65536, max_bin_len=16 << 20,
                                  max_array_len=65536, max_map_len=4096, max_ext_len=0)
        assert message["v"] == 1 and topic.decode() in (f"skeleton/{figure}", f"frame/{figure}")
        if topic.startswith(b"skeleton/"):
            skeletons[message["layout"]] = message
        elif message["layout"] in skeletons:
            dofs = skeletons[message["layout"]]["dofs"]
            values = struct.unpack(f"<{len(dofs)}d", message["values"])
            frames.append({"n": message["n"], "t": message["t"], "values": values, "seq": message["seq"]})
    (skeleton,) = skeletons.values()
    nodes = [(n["name"], n["type"], n["parent"]) for n in skeleton["hierarchy"]["nodes"]]
    return {"dofs": skeleton["dofs"], "rate": skeleton["rate"], "nodes": nodes, "frames": frames,
            "replays": replays, "trackcore_imported": any(name.startswith("trackcore") for name in sys.modules)}


def foreign_client(count):
    code = ("import json, sys; sys.path.insert(0, sys.argv[1]); "
            "from test_bus_foreign_client import foreign_subscriber; "
            "print(json.dumps(foreign_subscriber('sine', int(sys.argv[2]))))")
    return subprocess.Popen([sys.executable, "-c", code, str(Path(__file__).parent), str(count)],
                            stdout=subprocess.PIPE, env={**os.environ, "PYTHONPATH": ""}, cwd="/")


def result(client):
    try:
        return json.loads(client.communicate(timeout=30)[0])
    finally:
        client.kill()
        client.wait(5)


def test_a_client_written_from_the_document_decodes_skeleton_and_frames(broker, processes, bus_config):
    from trackcore import formats

    source = SHARED_BVH / "sinusoidal_4joint.bvh"
    count = 60
    client = foreign_client(count)
    try:
        player = processes.start("play", source, "--figure", "sine", "--speed", "2", "--wait", "10", "--json")
        assert json_line(player)["subscriber"] is True
    finally:
        got = result(client)
    motion = formats.read(source)
    times, values = motion.sequence.frames()
    assert got["trackcore_imported"] is False
    assert got["dofs"] == motion.hierarchy.dofs and got["rate"] == motion.sequence.rate
    assert got["nodes"] == [[n.name, n.type.name, n.parent] for n in motion.hierarchy.nodes]
    assert [f["n"] for f in got["frames"]] == list(range(count))
    assert [f["seq"] for f in got["frames"]] == list(range(count))
    assert [f["t"] for f in got["frames"]] == times[:count].tolist()
    assert [f["values"] for f in got["frames"]] == values[:count].tolist()


def test_a_foreign_client_joining_late_gets_the_skeleton_by_replay(broker, processes, bus_config):
    from trackcore import formats
    from trackcore.bus import Subscriber

    source = SHARED_BVH / "sinusoidal_4joint.bvh"
    json_line(processes.start("play", source, "--figure", "sine", "--loop", "--json"), 30)
    with Subscriber(["frame/sine"], bus_config) as witness:
        assert any(m.kind == "frame" for m in witness.messages(15))
    got = result(foreign_client(20))
    times, values = formats.read(source).sequence.frames()
    assert got["replays"] >= 1 and got["dofs"] == formats.read(source).hierarchy.dofs
    numbers = [f["n"] for f in got["frames"]]
    assert numbers == list(range(numbers[0], numbers[0] + 20))
    assert [f["values"] for f in got["frames"]] == [values[n % len(times)].tolist() for n in numbers]


def test_the_documented_example_bytes_are_a_valid_frame():
    import re

    import msgpack

    text = (ROOT / "docs" / "wire-format.md").read_text()
    block = text[text.index("## Example"):].split("```")[1]
    data = bytes.fromhex(" ".join(re.findall(r"\b[0-9a-f]{2}\b", " ".join(
        line.split('"')[0] for line in block.splitlines()))))
    topic, _, body = data.partition(b"\0")
    assert topic == b"frame/w"
    assert msgpack.unpackb(body) == {"v": 1, "src": "play", "seq": 0, "stamp": 0, "figure": "w",
                                     "layout": "abcd", "n": 5, "t": 0.25,
                                     "values": b"\0" * 6 + b"\xe0\x3f" + b"\0" * 6 + b"\xf0\xbf"}
