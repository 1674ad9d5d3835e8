"""`track studio` as a process: its URL, the WebSocket protocol, loopback only, one-line errors, stopping."""

import asyncio
import json
import signal
import socket
import subprocess
import sys

import aiohttp
import msgpack
import numpy as np
import pytest

from bus_helpers import ROOT, Processes, json_line, wait_until
from studio_helpers import sparse_motion, write
from trackcore import formats
from trackcore.cli import main


def started(folder, motion, *options, env=None):
    """A `track studio` process on ``motion`` written to ``folder``; yields (process, url, file)."""
    opened = write(folder / "walk.trk", motion)
    processes = Processes({"PYTHONUNBUFFERED": "1", "PATH": "/usr/bin:/bin"})
    process = processes.start("studio", opened, "--port", "0", "--json", *options, env=env)
    ready = json_line(process, timeout=30)
    assert ready["event"] == "ready" and ready["input"] == str(opened) and ready["url"].startswith("http://127.0.0.1:")
    yield process, ready["url"], opened
    processes.cleanup()


@pytest.fixture(scope="module")
def sparse(bvh_dir):
    return sparse_motion(bvh_dir)


@pytest.fixture(scope="module")
def studio(sparse, tmp_path_factory):
    """One `track studio` process on a copy of a short compressed clip for the tests that leave it running."""
    yield from started(tmp_path_factory.mktemp("studio-server"), sparse, "--no-browser")


@pytest.fixture
def own_studio(sparse, tmp_path):
    """A `track studio` process of the test's own (it stops it), opening "the default browser": $BROWSER, a
    command that writes the URL it is given to ``tmp_path / "opened"``."""
    opener = f"{sys.executable} -c 'import pathlib, sys; pathlib.Path(sys.argv[2]).write_text(sys.argv[1])' %s"
    yield from started(tmp_path, sparse, env={"BROWSER": f"{opener} {tmp_path / 'opened'}"})


def decode(data):
    topic, _, body = data.partition(b"\0")
    return topic.decode(), msgpack.unpackb(body)


async def exchange(url, requests, headers=None):
    """Connect, take the session, send each request and collect one reply per request."""
    async with aiohttp.ClientSession() as client:
        async with client.ws_connect(url + "ws", max_msg_size=0, headers=headers) as ws:
            replies = [decode((await ws.receive(timeout=20)).data)]
            for request in requests:
                await ws.send_str(request if isinstance(request, str) else json.dumps(request))
                replies.append(decode((await ws.receive(timeout=20)).data))
            return replies


def test_the_page_gets_the_session_and_each_edit_answers_with_the_changed_tracks(studio):
    process, url, opened = studio
    motion = formats.read(opened)
    name = "LeftLeg.Xrotation"
    replies = asyncio.run(exchange(url, [
        {"id": 1, "op": "set_value", "keys": [{"dof": name, "index": 2, "value": 0.75}]},
        "{broken", {"id": 3, "op": "undo"}, {"id": 4, "op": "redo"}, {"id": 5, "op": "save"}]))
    (kind, session), (_, update), (_, error), (_, undone), (_, redone), (_, saved) = replies
    assert kind == "studio/session" and session["file"] == str(opened) and session["figure"] == "studio"
    assert session["order"] == motion.sequence.names and session["skeleton"]["dofs"] == motion.hierarchy.dofs
    sent = session["tracks"][name]
    ch = motion.sequence.channels[name]
    assert np.array_equal(np.frombuffer(sent["t"], "<f8"), motion.sequence.times[ch.index])
    assert np.array_equal(np.frombuffer(sent["s"], "<f8"), ch.slopes)
    assert list(update["tracks"]) == [name] and update["reply"] == 1 and update["dirty"]
    patch = update["tracks"][name]  # the keys around the one that moved (its neighbours' slopes follow it)
    values = np.frombuffer(patch["v"], "<f8")
    assert patch["at"] <= 2 < patch["at"] + values.size <= 4 and values[2 - patch["at"]] == 0.75
    expected = ch.values.copy()
    expected[patch["at"]:patch["at"] + values.size] = values
    assert np.flatnonzero(expected != ch.values).tolist() == [2] and update["ms"] >= 0
    assert update["history"] == ["open", "move key"] and update["position"] == 1
    assert error == {"reply": None, "message": "not JSON"}
    assert undone["position"] == 0 and not undone["dirty"] and list(undone["tracks"]) == [name]
    assert redone["position"] == 1 and redone["dirty"]
    assert saved["file"] == str(opened) and not saved["dirty"]
    assert formats.read(opened).sequence.channels[name].values[2] == 0.75
    status = asyncio.run(get_json(url + "status"))
    assert status["handled"] == 5 and status["errors"] == 1 and status["pages"] == 0 and not status["dirty"]


async def get_json(url):
    async with aiohttp.ClientSession() as client:
        async with client.get(url) as response:
            return await response.json()


def test_only_pages_of_this_machine_are_answered(studio):
    _, url, _ = studio

    async def ask(headers):
        async with aiohttp.ClientSession() as client:
            async with client.get(url, headers=headers) as response:
                return response.status

    assert asyncio.run(ask({})) == 200
    assert asyncio.run(ask({"Host": "evil.example:80"})) == 403
    assert asyncio.run(ask({"Origin": "http://evil.example"})) == 403
    assert asyncio.run(ask({"Origin": "http://127.0.0.1:9"})) == 200
    with pytest.raises(aiohttp.WSServerHandshakeError):
        asyncio.run(exchange(url, [], headers={"Origin": "http://evil.example"}))


def test_without_no_browser_it_opens_the_page_and_stopping_keeps_unsaved_changes_apart(own_studio):
    process, url, opened = own_studio
    assert wait_until(lambda: (opened.parent / "opened").exists() and (opened.parent / "opened").read_text() == url, 10)
    asyncio.run(exchange(url, [{"op": "remove", "keys": [{"dof": "Hips.Xrotation", "index": 1}]}]))
    before = opened.read_bytes()
    process.send_signal(signal.SIGTERM)
    assert process.wait(15) == 0
    stopped = json_line(process)
    assert stopped["event"] == "stopped" and stopped["dirty"] and stopped["edits"] == 1
    assert stopped["input"] == str(opened)
    kept = formats.read(stopped["output"]).sequence
    assert kept.key_count() == formats.read(opened).sequence.key_count() - 1
    assert opened.read_bytes() == before  # the opened file is only replaced by a save


def run_track(*args):
    return subprocess.run([sys.executable, "-m", "trackcore.cli", *map(str, args)], capture_output=True,
                          text=True, cwd=ROOT, timeout=60)


def test_user_errors_are_one_line(tmp_path, capsys):
    """One `track studio` process shows the exit code and the line; the other mistakes go through the same
    `trackcore.cli.main` in this process (the studio never starts serving for any of them)."""
    result = run_track("studio", tmp_path / "missing.bvh", "--no-browser")
    assert result.returncode == 2 and result.stderr.strip() == f"track: error: {tmp_path / 'missing.bvh'}: No such file"
    (tmp_path / "broken.bvh").write_text("HIERARCHY\nROOT x\n{\nOFFSET 0 0\n")
    (tmp_path / "notes.txt").write_text("not motion\n")
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        for args, words in ((["studio", tmp_path / "broken.bvh"], "broken.bvh"),
                            (["studio", "--port", "70000"], "--port"), (["studio", "--figure", "a/b"], "--figure"),
                            (["studio", tmp_path / "notes.txt"], "notes.txt"),
                            (["studio", "--trackball-daemon", "devices"], "--trackball-daemon goes with --bus"),
                            (["studio", "--port", taken.getsockname()[1]], "cannot serve on 127.0.0.1")):
            assert main([*map(str, args), "--no-browser"]) == 2, args
            said = capsys.readouterr().err.strip().splitlines()
            assert len(said) == 1 and said[0].startswith("track: error:") and words in said[0], (args, said)
    with pytest.raises(SystemExit) as exited:
        main(["studio", "--help"])
    help_text = capsys.readouterr().out
    assert exited.value.code == 0
    assert "example: track studio" in help_text and "--bus" in help_text and "--no-browser" in help_text


async def _next(ws, wanted, timeout=30):
    """The first message from the studio for which ``wanted(topic, fields)`` holds (the others pass by)."""
    async def read():
        while True:
            topic, fields = decode((await ws.receive(timeout=timeout)).data)
            if wanted(topic, fields):
                return fields
    return await asyncio.wait_for(read(), timeout)


async def _record_walking(url, frames):
    """Record ``frames`` frames or more of the figure ``walking`` at 0 s, key its newest pose at 60 s and save:
    the replies to start, stop and save."""
    async with aiohttp.ClientSession() as client:
        async with client.ws_connect(url + "ws", max_msg_size=0) as ws:
            await _next(ws, lambda topic, _: topic == "studio/session")
            await _next(ws, lambda topic, _: topic == "skeleton/walking")  # the studio sees the figure on the bus
            await ws.send_str(json.dumps({"id": 1, "op": "record", "action": "start", "figure": "walking", "at": 0.0}))
            started = await _next(ws, lambda topic, f: f.get("reply") == 1)
            await _next(ws, lambda topic, f: topic == "studio/live" and (f["recording"] or {}).get("frames", 0) >= frames)
            await ws.send_str(json.dumps({"id": 2, "op": "record", "action": "stop"}))
            stopped = await _next(ws, lambda topic, f: f.get("reply") == 2)
            await ws.send_str(json.dumps({"id": 3, "op": "key_pose", "figure": "walking", "at": 60.0}))
            await _next(ws, lambda topic, f: f.get("reply") == 3)
            await ws.send_str(json.dumps({"id": 4, "op": "save"}))
            return started, stopped, await _next(ws, lambda topic, f: f.get("reply") == 4)


def test_record_with_a_joint_map_keys_a_generators_frames_onto_a_figure_of_other_names(tmp_path, broker, processes,
                                                                                        humanoid, capsys):
    """`track studio FILE --bus --map FILE` on a figure whose every joint is named otherwise than the humanoid
    `track run walking` drives: Record keys each published frame, exactly, on the renamed DOFs, and Key pose
    one of them."""
    from trackcore.same_figure import renamed
    from trackcore.sequence import Motion, Sequence

    names = {joint: f"b_{joint}" for joint in humanoid.joint_names}  # bus name -> the open figure's name
    (tmp_path / "names.toml").write_text("[joints]\n" + "".join(f'{a} = "{b}"\n' for a, b in names.items()))
    pose = Sequence.from_frames([0.0, 0.02], ["pelvis.ty"], [[0.9], [0.9]], rate=50.0)  # within any take: replaced
    opened = write(tmp_path / "other.trk", renamed(Motion(humanoid, pose), names))
    for args, said in ((["--map", tmp_path / "names.toml"], "--map goes with --bus"),
                       (["--bus", "--map", tmp_path / "missing.toml"], "missing.toml: No such file")):
        assert main(["studio", str(opened), *map(str, args), "--no-browser"]) == 2  # refused before serving
        error = capsys.readouterr().err
        assert error.startswith("track: error:") and said in error and error.count("\n") == 1, error
    studio = processes.start("studio", opened, "--bus", "--map", tmp_path / "names.toml", "--port", "0",
                             "--no-browser", "--json")
    url = json_line(studio, timeout=30)["url"]
    runner = processes.start("run", "walking", "--rate", "50", "--record", tmp_path / "published.trk", "--json")
    assert json_line(runner, timeout=30)["event"] == "ready"
    started, stopped, saved = asyncio.run(_record_walking(url, 40))
    assert started == {"reply": 1, "recording": "walking", "dofs": len(humanoid.dofs), "left_out": []}
    assert stopped["label"].startswith("record walking ") and saved["path"] == str(opened)
    assert processes.stop(runner, signal.SIGINT) == 0  # the runner writes what it published
    while json_line(runner, timeout=30)["event"] != "done":  # (a loaded machine may have had it say it was behind)
        pass
    published, taken = formats.read(tmp_path / "published.trk").sequence, formats.read(opened)
    assert taken.hierarchy.dofs == renamed(Motion(humanoid, pose), names).hierarchy.dofs
    assert sorted(taken.sequence.names) == sorted(f"b_{dof}" for dof in humanoid.dofs)
    frames = published.sample(published.times)
    posed = taken.sequence.sample([60.0], [f"b_{dof}" for dof in published.names])[0]
    assert np.all(frames == posed, axis=1).any()  # Key pose: a frame the runner published, on the renamed DOFs
    keyed = np.array([taken.sequence.channels[f"b_{dof}"].values[:-1] for dof in published.names]).T
    first = int(np.flatnonzero(np.all(frames == keyed[0], axis=1))[0])  # where the take began
    assert len(keyed) >= 40
    np.testing.assert_array_equal(keyed, frames[first:first + len(keyed)])  # every frame, on the renamed DOFs
