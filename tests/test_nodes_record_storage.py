"""The recorder against real storage errors: a full tmpfs (ENOSPC), a read-only remount (EROFS), a directory it
may not write (EACCES). Each is reported as a JSON event and a `track: error` line, the journal is kept for
`track recover`, and recording goes on once the storage is back.

Mounting needs root (as CI runs); a recorder run as root is made subject to file permissions by dropping
CAP_DAC_OVERRIDE from its bounding set (setpriv), so a directory's mode applies to it.
"""

import contextlib
import json
import os
import shutil
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from bus_helpers import json_line, synthetic_skeleton, wait_until
from conftest import require
from trackcore import formats
from trackcore.bus import Publisher, messages


@contextlib.contextmanager
def tmpfs(path, size):
    """A tmpfs of ``size`` bytes mounted at ``path`` for the duration."""
    require(os.geteuid() == 0 and shutil.which("mount"), "mounting a tmpfs needs root and mount(8)")
    path.mkdir()
    done = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size},mode=0755", "tmpfs", str(path)],
                          capture_output=True, text=True)
    require(done.returncode == 0, f"cannot mount a tmpfs: {done.stderr.strip()}")
    try:
        yield path
    finally:
        subprocess.run(["umount", "-l", str(path)], capture_output=True)


def remount(path, mode):
    subprocess.run(["mount", "-o", f"remount,{mode}", str(path)], check=True, capture_output=True)


@pytest.fixture
def unprivileged(tmp_path, monkeypatch):
    """Start `track` processes without CAP_DAC_OVERRIDE, so a directory's permissions bind them even as root."""
    if os.geteuid() != 0:
        return
    require(shutil.which("setpriv"), "setpriv(1) drops the recorder's file-permission override")
    wrapper = tmp_path / "python-without-override"
    wrapper.write_text(f'#!/bin/sh\nexec setpriv --bounding-set=-dac_override,-dac_read_search '
                       f'{sys.executable} "$@"\n')
    wrapper.chmod(0o755)
    monkeypatch.setattr(sys, "executable", str(wrapper))


def events_until(process, wanted, timeout=15):
    """JSON lines of ``process`` up to the first whose event is ``wanted``; that one last."""
    lines = []
    while not lines or lines[-1]["event"] != wanted:
        lines.append(json_line(process, timeout))
    return lines


def publish(publisher, skeleton, first, count):
    """Send frames first..first+count-1 of ``skeleton`` at 0.01 s intervals of t; return the next frame number."""
    for n in range(first, first + count):
        values = np.full(len(skeleton["dofs"]), float(n))
        publisher.send(f"frame/{skeleton['figure']}", messages.frame(skeleton["figure"], skeleton["layout"], n,
                                                                     n / 100, values))
        publisher.beat()
    return first + count


def publish_until(recorder, wanted, publisher, skeleton, first, timeout=15):
    """Send frames from ``first`` on, a pair every 20 ms, until ``recorder`` prints event ``wanted``.

    Returns the next frame number and that event.
    """
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        first = publish(publisher, skeleton, first, 2)
        while not recorder.lines.empty():
            fields = json.loads(recorder.lines.get())
            if fields["event"] == wanted:
                return first, fields
        time.sleep(0.02)
    raise AssertionError(f"no {wanted} event within {timeout}s; stderr: {''.join(recorder.errors)}")


def stderr_lines(process, count=1):
    assert wait_until(lambda: sum(line.startswith("track: ") for line in process.errors) >= count, 5)
    return [line.rstrip("\n") for line in process.errors if line.startswith("track: ")]


def test_a_full_disk_is_reported_the_journal_kept_and_recording_goes_on(tmp_path, broker, processes, bus_config):
    skeleton = synthetic_skeleton("wide", 100)
    with tmpfs(tmp_path / "small", 512 * 1024) as small:
        filler = small / "filler"
        filler.write_bytes(bytes(448 * 1024))
        recorder = processes.start("record", "--out", small, "--json")
        json_line(recorder)
        with Publisher("wide-source", bus_config) as publisher:
            assert publisher.wait_for_subscriber("frame/wide", 10)
            publisher.send("skeleton/wide", skeleton, retain=True)
            sent, error = publish_until(recorder, "error", publisher, skeleton, 0)
            assert error["errno"] == "ENOSPC" and error["figure"] == "wide" and error["source"] == "wide-source"
            kept = error["journal"]
            assert error["recover"] == f"track recover {kept} {kept[:-len('.journal')]}.trk"
            (line,) = stderr_lines(recorder)
            assert line.startswith("track: error: take of wide stopped: No space left on device (ENOSPC)")
            assert "its journal is kept" in line and error["recover"] in line
            filler.unlink()
            sent, resumed = publish_until(recorder, "resumed", publisher, skeleton, sent)
            assert resumed["unwritten"] >= 1 and resumed["journal"] != kept
            sent = publish(publisher, skeleton, sent, 20)
        take = events_until(recorder, "take")[-1]
        assert processes.stop(recorder, signal.SIGINT) == 2
        stopped = json_line(recorder)
        assert stopped["kept"] == [kept] and os.path.exists(kept)
        recovered = subprocess.run([sys.executable, "-m", "trackcore.cli", "recover", kept, tmp_path / "salvaged.trk",
                                    "--json"], capture_output=True, text=True, timeout=60)
        assert recovered.returncode == 0, recovered.stderr
    summary = json.loads(recovered.stdout)
    salvaged = formats.read(tmp_path / "salvaged.trk").sequence
    assert summary["corrupt_records"] == 0 and summary["frames"] == len(salvaged.times) > 10
    assert np.array_equal(salvaged.times, np.arange(summary["frames"]) / 100)
    assert summary["frames"] + stopped["dropped"]["unwritten"] + take["frames"] == sent
    assert take["frames"] >= 20 and set(stopped["dropped"]) == {"unwritten"}


def test_read_only_and_forbidden_directories_are_reported_and_recording_resumes(
        tmp_path, broker, processes, bus_config, unprivileged):
    skeleton = synthetic_skeleton("arm", 2)
    with tmpfs(tmp_path / "disk", 1 << 20) as disk:
        out = disk / "takes"
        recorder = processes.start("record", "--out", out, "--json")
        json_line(recorder)
        for attempt, (block, unblock, code) in enumerate([
                (lambda: out.chmod(0o555), lambda: out.chmod(0o755), "EACCES"),
                (lambda: remount(disk, "ro"), lambda: remount(disk, "rw"), "EROFS")]):
            with Publisher(f"arm-{attempt}", bus_config) as publisher:
                assert publisher.wait_for_subscriber("frame/arm", 10)
                publisher.send("skeleton/arm", skeleton, retain=True)
                block()
                sent, error = publish_until(recorder, "error", publisher, skeleton, 0)
                assert error["errno"] == code and "journal" not in error
                assert stderr_lines(recorder, attempt + 1)[-1].startswith(
                    f"track: error: cannot start a take of arm in {out}: ")
                unblock()
                sent, resumed = publish_until(recorder, "resumed", publisher, skeleton, sent)
                sent = publish(publisher, skeleton, sent, 10)
            take = events_until(recorder, "take")[-1]
            assert take["source"] == f"arm-{attempt}" and take["frames"] + resumed["unwritten"] == sent
            times = formats.read(take["paths"][0]).sequence.times
            assert np.array_equal(times, np.arange(sent - take["frames"], sent) / 100)
        with Publisher("arm-last", bus_config) as publisher:
            assert publisher.wait_for_subscriber("frame/arm", 10)
            publisher.send("skeleton/arm", skeleton, retain=True)
            publish(publisher, skeleton, 0, 5)
            assert wait_until(lambda: len(list(out.glob("arm-*.journal"))) == 1, 5)
            out.chmod(0o555)
            assert processes.stop(recorder, signal.SIGTERM) == 2
        error, stopped = events_until(recorder, "stopped")[-2:]
        assert error["event"] == "error" and error["journal"] in stopped["kept"]
        assert stderr_lines(recorder, 3)[-1].startswith("track: error: take of arm not written: ")
        assert error["errno"] in (None, "EACCES") and "Permission denied" in error["error"]
        out.chmod(0o755)
