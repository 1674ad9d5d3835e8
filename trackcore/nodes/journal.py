"""The recorder's journal: an append-only file of msgpack records, synced to disk every half second.

The first record is the take's header: ``{"journal": "trackcore", "version": 1,
"skeleton": <skeleton fields>}``. Each further record is one frame: ``n``, ``t``,
``values`` (and ``velocities``) as float64 bytes, and ``lost``, the frames lost on the
wire so far in this take. A journal cut anywhere (power loss, ``kill -9``) still reads
up to its last complete record; :func:`read` says whether the end was clean.
"""

import os
import time

import msgpack
import numpy as np

from trackcore.errors import FormatError
from trackcore.formats import read_bytes
from trackcore.hierarchy import Hierarchy
from trackcore.sequence import Motion, Sequence

MAGIC = "trackcore"
VERSION = 1
SYNC_PERIOD = 0.5
_LIMITS = dict(max_buffer_size=256 * 1024 * 1024, max_str_len=1 << 20, max_bin_len=64 << 20,
               max_array_len=1 << 20, max_map_len=1 << 16)


class JournalWriter:
    """Appends frames of one take; :meth:`sync` (called often) flushes and fsyncs when due."""

    def __init__(self, path, skeleton):
        self.path = path
        self.skeleton = skeleton
        self.frames = 0
        self.lost = 0
        self._last_t = None
        self._file = open(path, "xb")
        self._append({"journal": MAGIC, "version": VERSION, "skeleton": skeleton})
        self._next_sync = 0.0
        self.sync(force=True)

    def append(self, message, lost):
        """Append one frame message; False (nothing written) if its time does not follow the last."""
        if self._last_t is not None and message["t"] <= self._last_t:
            return False
        record = {"n": message["n"], "t": message["t"], "values": message["values"], "lost": lost}
        if "velocities" in message.fields:
            record["velocities"] = message["velocities"]
        self._append(record)
        self._last_t = message["t"]
        self.frames += 1
        self.lost = lost
        return True

    def sync(self, force=False):
        """Flush and fsync if half a second has passed since the last time (or ``force``)."""
        now = time.monotonic()
        if force or now >= self._next_sync:
            self._file.flush()
            os.fsync(self._file.fileno())
            self._next_sync = now + SYNC_PERIOD

    def close(self):
        self.sync(force=True)
        self._file.close()

    def _append(self, record):
        self._file.write(msgpack.packb(record, use_bin_type=True))


def read(path):
    """(skeleton, frames, clean) of a journal: ``frames`` are the complete frame records."""
    data = read_bytes(path)
    unpacker = msgpack.Unpacker(raw=False, **_LIMITS)
    unpacker.feed(data)
    records, clean = [], True
    try:
        for record in unpacker:
            records.append(record)
    except (ValueError, msgpack.UnpackException):
        clean = False
    clean = clean and unpacker.tell() == len(data)
    if not records or not isinstance(records[0], dict) or records[0].get("journal") != MAGIC:
        raise FormatError("not a trackcore journal", path)
    if records[0].get("version") != VERSION:
        raise FormatError(f"journal version {records[0].get('version')!r}, this trackcore reads {VERSION}", path)
    frames = [r for r in records[1:] if isinstance(r, dict) and {"n", "t", "values"} <= r.keys()]
    return records[0]["skeleton"], frames, clean and len(frames) == len(records) - 1


def motion(skeleton, frames, meta=None):
    """The take as a Motion: the skeleton's hierarchy and one key per frame (values and velocities)."""
    hierarchy = Hierarchy.from_dict(skeleton["hierarchy"])
    dofs = skeleton["dofs"]
    times = np.array([f["t"] for f in frames], dtype=float)
    values = _stack(frames, "values", len(dofs))
    velocities = _stack(frames, "velocities", len(dofs)) if all("velocities" in f for f in frames) else None
    rate = skeleton.get("rate") or None
    lost = frames[-1]["lost"] if frames else 0
    meta = {"figure": skeleton["figure"], "frames": len(frames), "lost_frames": int(lost),
            "first_frame": frames[0]["n"] if frames else None, **(meta or {})}
    sequence = Sequence.from_frames(times, dofs, values, velocities, rate=rate, meta=meta)
    return Motion(hierarchy, sequence, meta=dict(meta))


def _stack(frames, key, width):
    data = b"".join(f[key] for f in frames)
    return np.frombuffer(data, dtype="<f8").reshape(len(frames), width)
