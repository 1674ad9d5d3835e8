"""Player -> broker -> recorder with real processes: exact takes, new takes, lost frames, kill -9 and recover."""

import contextlib
import io
import os
import signal
import time

import msgpack
import numpy as np
import pytest
import zmq

from bus_helpers import SHARED_BVH, json_line, synthetic_skeleton, wait_until
from trackcore import formats
from trackcore.bus import Subscriber, messages, wire


def take_of(event):
    assert event["event"] == "take", event
    return formats.read(event["paths"][0])


def test_a_played_bvh_file_is_recorded_exactly(tmp_path, broker, processes):
    source = SHARED_BVH / "walk01_zxy.bvh"
    recorder = processes.start("record", "--out", tmp_path, "--json", "--bvh")
    assert json_line(recorder)["event"] == "ready"
    player = processes.start("play", source, "--figure", "walker", "--speed", "4", "--wait", "10", "--json")
    assert json_line(player)["subscriber"] is True
    assert json_line(player, timeout=20) == {"event": "done", "figure": "walker", "sent": 101, "dropped": 0}
    event = json_line(recorder, timeout=20)  # the player's goodbye ends the take
    assert processes.stop(recorder, signal.SIGINT) == 0
    take, original = take_of(event), formats.read(source)
    times, values = original.sequence.frames()
    assert event["frames"] == 101 and event["lost"] == 0 and take.sequence.meta["lost_frames"] == 0
    assert np.array_equal(take.sequence.times, times)
    assert np.array_equal(take.sequence.sample(times), values)
    assert take.hierarchy.dofs == original.hierarchy.dofs
    assert take.hierarchy.to_dict()["nodes"] == original.hierarchy.to_dict()["nodes"]
    assert np.allclose(formats.read(event["paths"][1]).sequence.sample(times), values, atol=1e-5)
    assert not list(tmp_path.glob("*.journal"))


def test_takes_can_be_compressed_within_a_position_tolerance(tmp_path, broker, processes):
    from trackcore.compress import body_height
    from trackcore.kinematics import positions

    source = SHARED_BVH / "walk01_zxy.bvh"
    recorder = processes.start("record", "--out", tmp_path, "--compress", "1%", "--json")
    json_line(recorder)
    player = processes.start("play", source, "--figure", "walker", "--speed", "4", "--wait", "10", "--json")
    json_line(player)
    assert json_line(player, timeout=20)["sent"] == 101
    take, original = take_of(json_line(recorder, timeout=20)), formats.read(source)  # ended by the goodbye
    assert processes.stop(recorder) == 0
    times, values = original.sequence.frames()
    assert take.sequence.key_count() < original.sequence.key_count() / 2
    error = np.linalg.norm(positions(take.hierarchy, take.sequence.sample(times))
                           - positions(original.hierarchy, values), axis=2)
    assert error.max() <= 0.01 * body_height(original.hierarchy) * (1 + 1e-9)


def test_a_new_skeleton_starts_a_new_take_and_wire_losses_are_counted(tmp_path, broker, processes, bus_config):
    recorder = processes.start("record", "--out", tmp_path, "--figure", "arm", "--json")
    json_line(recorder)
    raw = zmq.Context.instance().socket(zmq.PUB)
    raw.connect(bus_config.pub)
    first, second = synthetic_skeleton("arm", 2), synthetic_skeleton("arm", 3)
    with Subscriber(["frame/arm"], bus_config) as witness:
        opening = wire.encode("skeleton/arm", {"v": 1, "src": "raw", "seq": 0, "stamp": 0, **first})
        until_heard(bus_config, recorder, lambda: raw.send(opening))  # the recorder hears the raw socket
        assert wait_until(lambda: witness.recv(0.05) is not None or "arm" in witness.skeletons, 5)  # so does the witness
        for seq, n in enumerate(range(8)):
            skeleton = first if n < 5 else second
            if n in (0, 5):
                raw.send(wire.encode("skeleton/arm", {"v": 1, "src": "raw", "seq": n // 5, "stamp": 0, **skeleton}))
            if n in (2, 3):
                continue
            frame = messages.frame("arm", skeleton["layout"], n, n * 0.1, [n] * len(skeleton["dofs"]))
            raw.send(wire.encode("frame/arm", {"v": 1, "src": "raw", "seq": seq, "stamp": 0, **frame}))
        assert [m["n"] for m in witness.messages(0.5) if m.kind == "frame"] == [0, 1, 4, 5, 6, 7]
    assert processes.stop(recorder) == 0
    takes = [take_of(json_line(recorder)) for _ in range(2)]
    assert [t.sequence.times.tolist() for t in takes] == [[n * 0.1 for n in (0, 1, 4)], [n * 0.1 for n in (5, 6, 7)]]
    assert [t.sequence.meta["lost_frames"] for t in takes] == [2, 0]
    assert [len(t.hierarchy.dofs) for t in takes] == [2, 3]
    raw.close()


class Raw:
    """A bare PUB socket sending frames as ``src`` (any topic, checked or not), counting ``seq`` per topic."""

    def __init__(self, endpoint, src="raw"):
        self.socket = zmq.Context.instance().socket(zmq.PUB)
        self.socket.setsockopt(zmq.LINGER, 1000)
        self.socket.connect(endpoint)
        self.src, self.seq = src, {}

    def send(self, topic, fields):
        seq = self.seq[topic] = self.seq.get(topic, -1) + 1
        body = {"v": 1, "src": self.src, "seq": seq, "stamp": 0, **fields}
        self.socket.send(topic.encode() + b"\0" + msgpack.packb(body, use_bin_type=True))

    def frame(self, skeleton, n, t, values):
        self.send(f"frame/{skeleton['figure']}", messages.frame(skeleton["figure"], skeleton["layout"], n, t, values))

    def close(self):
        self.socket.close()


def recording(processes, tmp_path, *args):
    recorder = processes.start("record", "--out", tmp_path, "--json", *args)
    assert json_line(recorder)["event"] == "ready"
    return recorder


def until_heard(bus_config, recorder, send):
    """Call ``send()`` (a skeleton) until the recorder's heartbeat says it holds one: the path is open."""
    with Subscriber([f"heartbeat/record-{recorder.pid}"], bus_config) as beats:
        def heard():
            send()
            beat = beats.recv(0.3)
            return beat is not None and beat["stats"]["skeletons"] > 0
        assert wait_until(heard, 20)


def stopped_takes(processes, recorder):
    """Stop the recorder; its take events (by source then first time) and its stopped event."""
    assert processes.stop(recorder) == 0
    lines = []
    while not lines or lines[-1]["event"] != "stopped":
        lines.append(json_line(recorder))
    return [e for e in lines if e["event"] == "take"], [e for e in lines if e["event"] == "warning"], lines[-1]


@contextlib.contextmanager
def heard_by(recorder, bus_config, figure):
    """A Raw publisher whose skeleton of ``figure`` the recorder holds; on leaving, its frames passed the broker."""
    raw = Raw(bus_config.pub)
    skeleton = synthetic_skeleton(figure, 2)
    until_heard(bus_config, recorder, lambda: raw.send(f"skeleton/{figure}", skeleton))
    with Subscriber([f"frame/{figure}"], bus_config) as witness:
        assert wait_until(lambda: witness.recv(0.05) is not None or figure in witness.skeletons, 5)
        yield raw, skeleton
        assert wait_until(lambda: not any(m.kind == "frame" for m in witness.messages(0.2)), 5)
    raw.close()


def test_stray_frames_are_dropped_and_counted_and_never_stretch_a_take(tmp_path, broker, processes, bus_config):
    recorder = recording(processes, tmp_path)
    with heard_by(recorder, bus_config, "arm") as (raw, skeleton):
        timeline = [0.0, 0.1, 0.2, ("nan", 0.3), 1e9, 0.4, 0.5, float("inf"), 0.6, 100.0, 100.1, 0.0, 0.1, -5.0]
        for n, t in enumerate(timeline):
            values = [np.nan, 1.0] if isinstance(t, tuple) else [n, n]
            raw.frame(skeleton, n, t[1] if isinstance(t, tuple) else t, values)
    takes, _, stopped = stopped_takes(processes, recorder)
    times = [formats.read(e["paths"][0]).sequence.times.tolist() for e in takes]
    assert times == [[0.0, 0.1, 0.2, 0.4, 0.5, 0.6], [100.0, 100.1], [0.0, 0.1]]
    assert [e["strays"] for e in takes] == [1, 0, 1]
    assert stopped["dropped"] == {"non_finite": 2, "stray": 2}


def test_two_publishers_of_one_figure_make_a_take_each_and_two_recorders_never_collide(
        tmp_path, broker, processes, bus_config):
    sources = {"sine": SHARED_BVH / "sinusoidal_4joint.bvh", "walk": SHARED_BVH / "walk01_zxy.bvh"}
    recorders = [recording(processes, tmp_path) for _ in range(2)]
    raw = Raw(bus_config.pub)
    for recorder in recorders:
        until_heard(bus_config, recorder, lambda: raw.send("skeleton/probe", synthetic_skeleton("probe", 1)))
    raw.close()
    with Subscriber(["frame/walker"], bus_config) as witness:
        players = [processes.start("play", path, "--figure", "walker", "--name", name, "--loop", "--speed", "4",
                                   "--wait", "10") for name, path in sources.items()]
        heard = dict.fromkeys(sources, 0)

        def both_play_a_while():
            for message in witness.messages(0.2):
                if message.kind == "frame" and message["src"] in heard:
                    heard[message["src"]] += 1
            return min(heard.values()) > 15

        assert wait_until(both_play_a_while, 30), heard
    for player in players:
        assert processes.stop(player) == 0
    results = [stopped_takes(processes, recorder) for recorder in recorders]
    names = set()
    for takes, warnings, stopped in results:
        assert sorted(e["source"] for e in takes) == sorted(sources)
        assert len(warnings) == 1 and sorted(warnings[0]["sources"]) == sorted(sources)
        assert stopped["dropped"] == {} and stopped["kept"] == []
        for event in takes:
            take, original = formats.read(event["paths"][0]), formats.read(sources[event["source"]])
            times, values = original.sequence.frames()
            n = np.arange(event["frames"])
            cycle = times[-1] - times[0] + 1 / original.sequence.rate
            assert take.sequence.meta["first_frame"] == 0 and event["frames"] > 10
            assert np.array_equal(take.sequence.times, times[n % len(times)] + n // len(times) * cycle)
            assert np.array_equal(take.sequence.sample(take.sequence.times), values[n % len(times)])
            names.add(event["paths"][0])
    assert len(names) == 4 and sorted(map(str, tmp_path.glob("*.trk"))) == sorted(names)


def test_bad_figure_names_are_dropped_counted_and_never_become_paths(tmp_path, broker, processes, bus_config):
    out = tmp_path / "takes"
    recorder = recording(processes, out)
    with heard_by(recorder, bus_config, "good") as (raw, good):
        for name in ("a/b", "../escape", "..", ".hidden", "x" * 65):
            raw.send(f"skeleton/{name}", {**good, "figure": name})
            for n in range(3):
                raw.send(f"frame/{name}", messages.frame(name, good["layout"], n, n / 10, [n, n]))
        for n in range(3):
            raw.frame(good, n, n / 10, [n, n])
    late = recording(processes, tmp_path / "late")
    takes, _, stopped = stopped_takes(processes, recorder)
    assert [e["figure"] for e in takes] == ["good"] and stopped["dropped"] == {"bad_name": 20}
    assert sorted(p.name for p in tmp_path.iterdir()) == ["late", "takes"]
    assert [p.suffix for p in out.iterdir()] == [".trk"]
    assert stopped_takes(processes, late)[2]["dropped"] == {}


def journaled(folder, figure):
    """Frames in the journal of ``figure`` the recorder is writing into ``folder`` now (0 before it has one)."""
    from trackcore.nodes import journal

    found = list(folder.glob(f"{figure}-*.journal"))
    return len(journal.read(found[0]).frames) if found else 0


def test_kill_9_mid_take_then_recover_loses_at_most_the_last_second(tmp_path, broker, processes, bus_config):
    """Killed once the witness saw two seconds of frames and the journal holds all but at most the last
    second of them (waits on both, however slow the machine); recover then gives every frame written
    before the kill and none sent after the recorder died."""
    source = SHARED_BVH / "cmu_01_01.bvh"
    rate = 120
    recorder = recording(processes, tmp_path)
    probe = Raw(bus_config.pub)  # the recorder's subscription is open before the player's first frame
    until_heard(bus_config, recorder, lambda: probe.send("skeleton/probe", synthetic_skeleton("probe", 2)))
    probe.close()
    seen = []  # (n, stamp) of each frame, as the witness hears them
    with Subscriber(["frame/cmu"], bus_config) as witness:
        def hear():
            seen.extend((m["n"], m["stamp"]) for m in witness.messages(0.05) if m.kind == "frame")
            return seen

        def two_seconds_journaled():
            return len(hear()) > 2 * rate and journaled(tmp_path, "cmu") >= len(seen) - rate

        player = processes.start("play", source, "--figure", "cmu", "--wait", "10", "--json")
        assert json_line(player, timeout=30)["subscriber"] is True
        assert wait_until(two_seconds_journaled, 60, step=0)
        before_kill, written = len(seen), journaled(tmp_path, "cmu")
        recorder.send_signal(signal.SIGKILL)
        recorder.wait(5)
        died = time.time_ns()  # every frame the recorder took in was sent before this
        assert wait_until(lambda: hear()[-1][1] > died, 20, step=0)  # the witness heard every one of them
    processes.stop(player)
    sent_alive = sum(stamp <= died for _, stamp in seen)
    (journal,) = tmp_path.glob("cmu-*.journal")
    out = tmp_path / "recovered.trk"
    recover = processes.start("recover", journal, out, "--json")
    assert recover.wait(20) == 0
    summary = json_line(recover)
    recovered = formats.read(out)
    times, values = formats.read(source).sequence.frames()
    count = summary["frames"]
    assert [n for n, _ in seen] == list(range(len(seen))) and before_kill > 2 * rate
    assert max(written, before_kill - rate) <= count <= sent_alive  # kill -9 lost nothing written
    assert recovered.sequence.meta["lost_frames"] == 0
    assert np.array_equal(recovered.sequence.times, times[:count])
    assert np.array_equal(recovered.sequence.sample(times[:count]), values[:count])


def test_recover_refuses_a_file_that_is_no_journal_in_one_line(tmp_path, processes):
    bogus = tmp_path / "x.journal"
    bogus.write_bytes(b"\x93\x01\x02")
    recover = processes.start("recover", bogus, tmp_path / "out.trk")
    assert recover.wait(20) == 2
    assert wait_until(lambda: recover.stderr.closed, 5)  # all of stderr has been read
    assert "".join(recover.errors) == f"track: error: {bogus}: not a trackcore journal\n"


def test_player_and_recorder_ride_out_a_broker_restart_and_the_take_counts_the_gap(tmp_path, processes, bus_config):
    bus = processes.start("bus", "--json")
    json_line(bus)
    recorder = processes.start("record", "--out", tmp_path, "--json")
    json_line(recorder)
    player = processes.start("play", SHARED_BVH / "sinusoidal_4joint.bvh", "--figure", "sine", "--loop",
                             "--wait", "10", "--json")
    json_line(player)
    with Subscriber(["frame/sine"], bus_config) as witness:
        before = [m["n"] for m in witness.messages(1.5) if m.kind == "frame"]
        bus.send_signal(signal.SIGKILL)
        bus.wait(5)
        time.sleep(1.0)
        json_line(processes.start("bus", "--json"))
        after = [m["n"] for m in witness.messages(2.5) if m.kind == "frame"]
    assert before and after and after[0] > before[-1] + 30
    assert processes.stop(recorder) == 0 and player.poll() is None
    event = json_line(recorder)
    take = take_of(event)
    frame_numbers = np.rint(take.sequence.times * 60).astype(int)
    missing = frame_numbers[-1] - frame_numbers[0] + 1 - len(frame_numbers)
    assert missing >= 30 and take.sequence.meta["lost_frames"] == event["lost"] == missing


def test_recover_skips_and_counts_records_whose_checksum_fails(tmp_path, capsys):
    import json

    from trackcore.cli import main
    from trackcore.nodes import journal

    skeleton = synthetic_skeleton("arm", 2)
    writer = journal.create(tmp_path, "arm", skeleton, "src")
    for n in range(10):
        writer.append(wire.decode(wire.encode("frame/arm", {"v": 1, "src": "src", "seq": n, "stamp": 0, **messages.frame(
            "arm", skeleton["layout"], n, n / 10, [n + 0.5, -n])})), 0)
    writer.close()
    data = bytearray(writer.path.read_bytes())
    spot = data.index(np.array([4.5, -4.0]).tobytes())
    data[spot] ^= 0x40
    writer.path.write_bytes(bytes(data))
    assert main(["recover", str(writer.path), str(tmp_path / "out.trk"), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["corrupt_records"] == 1 and summary["frames"] == 9 and summary["clean_end"] is True
    assert summary["source"] == "src" and summary["input"] == str(writer.path)
    times = formats.read(tmp_path / "out.trk").sequence.times
    assert np.allclose(times, [n / 10 for n in range(10) if n != 4])
    *_, (_, payload) = msgpack.Unpacker(io.BytesIO(bytes(data)))
    after_checksum = len(payload) + 2  # the payload and its bin header
    for cut in (1, after_checksum, after_checksum + 2):  # a cut in the last record's payload, after its checksum, in it
        writer.path.write_bytes(bytes(data[:-cut]))
        assert main(["recover", str(writer.path), str(tmp_path / "out.trk"), "--json"]) == 0
        summary = json.loads(capsys.readouterr().out)
        assert summary["frames"] == 8 and summary["clean_end"] is False, cut


def test_recover_salvages_a_version_1_journal_left_by_an_earlier_recorder(tmp_path, capsys):
    """Version 1 (before the checksums) wrote each record as its own msgpack map; a crashed take of it is cut
    mid-record. Its complete frames come back, the cut one is said."""
    import json

    from trackcore.cli import main

    skeleton = synthetic_skeleton("arm", 2)
    records = [{"journal": "trackcore", "version": 1, "skeleton": skeleton}]
    records += [{"n": n, "t": n / 10, "values": np.array([n + 0.5, -n], "<f8").tobytes(), "lost": n // 4}
                for n in range(8)]
    data = b"".join(msgpack.packb(r, use_bin_type=True) for r in records)
    old = tmp_path / "arm-20250101-120000.journal"
    old.write_bytes(data[:-5])
    assert main(["recover", str(old), str(tmp_path / "out.trk"), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["frames"] == 7 and summary["clean_end"] is False and summary["corrupt_records"] == 0
    assert summary["figure"] == "arm" and summary["source"] == "" and summary["lost_frames"] == 1
    take = formats.read(tmp_path / "out.trk").sequence
    assert np.array_equal(take.times, np.arange(7) / 10)
    assert np.array_equal(take.sample(take.times), [[n + 0.5, -n] for n in range(7)])
    assert old.read_bytes() == data[:-5]
    records[0]["version"] = 3
    old.write_bytes(b"".join(msgpack.packb(r, use_bin_type=True) for r in records))
    assert main(["recover", str(old), str(tmp_path / "out3.trk")]) == 2
    assert capsys.readouterr().err == f"track: error: {old}: journal version 3, this trackcore reads versions 1, 2\n"
    assert not (tmp_path / "out3.trk").exists()


def test_journal_names_are_unique_and_never_beside_an_existing_take(tmp_path):
    from trackcore.nodes import journal

    skeleton = synthetic_skeleton("arm", 2)
    first = journal.create(tmp_path, "arm", skeleton, "a")
    first.path.with_suffix(".trk").write_bytes(b"a take")
    first.close()
    first.path.unlink()
    others = [journal.create(tmp_path, "arm", skeleton, "b") for _ in range(3)]
    names = [w.path.name for w in others]
    assert len(set(names)) == 3 and first.path.name not in names
    assert all(name.startswith(f"arm-") and f"-{os.getpid()}-" in name for name in names)
    for writer in others:
        writer.close()
    with pytest.raises(ValueError):
        journal.create(tmp_path, "../arm", skeleton, "c")
