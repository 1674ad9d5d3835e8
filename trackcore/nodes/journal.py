"""The recorder's journal: an append-only file of checksummed msgpack records, synced every half second.

Each record is a msgpack array ``[crc32, payload]``: ``payload`` (bin) is the msgpack map of the
record and ``crc32`` its CRC-32 (zlib's). The first record is the take's header:
``{"journal": "trackcore", "version": 2, "figure", "source", "skeleton": <skeleton fields>}``.
Each further record is one frame: ``n``, ``t``, ``values`` (and ``velocities``) as float64
bytes, and ``lost``, the frames lost on the wire so far in this take. Records are written
as they come (no buffer in the process: a ``kill -9`` loses none) and fsynced every
:data:`SYNC_PERIOD`. A journal cut anywhere (power loss, a full disk) still reads up to its
last complete record; :func:`read` says whether the end was clean and how many records
failed their checksum (skipped). Journals of version 1 (before the checksums: each record its
own msgpack map, no ``figure`` or ``source`` in the header) are read too, so a take that a
recorder of an earlier trackcore left behind can still be salvaged.

Journal names are ``<figure>-<YYYYmmdd-HHMMSS>-<pid>-<k>.journal``, created with O_EXCL and
never beside a take of the same name, so recorders sharing a directory never collide.
"""

import os
import time
import zlib
from dataclasses import dataclass
from pathlib import Path

import msgpack
import numpy as np

from trackcore.bus import wire
from trackcore.errors import FormatError
from trackcore.formats import read_bytes
from trackcore.hierarchy import Hierarchy
from trackcore.sequence import Motion, Sequence

MAGIC = "trackcore"
VERSION = 2
#: every version :func:`read` salvages: 1 had no checksums
READABLE = (1, 2)
SUFFIX = ".journal"
SYNC_PERIOD = 0.5
TAKE_SUFFIXES = (".trk", ".bvh")
_LIMITS = dict(max_buffer_size=256 * 1024 * 1024, max_str_len=1 << 20, max_bin_len=64 << 20,
               max_array_len=1 << 20, max_map_len=1 << 16)


def create(directory, figure, skeleton, source):
    """A new :class:`JournalWriter` in ``directory`` for ``figure`` (a checked bus name) from ``source``."""
    if not wire.valid_name(figure):
        raise ValueError(f"{figure!r} is not a figure name: {wire.NAME_RULE}")
    stem = f"{figure}-{time.strftime('%Y%m%d-%H%M%S')}-{os.getpid()}"
    for k in range(1, 10_000):
        path = Path(directory) / f"{stem}-{k}{SUFFIX}"
        if any(path.with_suffix(s).exists() for s in TAKE_SUFFIXES):
            continue
        try:
            fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_APPEND, 0o666)
        except FileExistsError:
            continue
        try:
            return JournalWriter(path, fd, skeleton, {"figure": figure, "source": source})
        except BaseException:
            path.unlink()
            raise
    raise FileExistsError(f"no free journal name for {stem} in {directory}")


class JournalWriter:
    """Appends the frames of one take; :meth:`sync` (called often) fsyncs when due. OSError on a storage error."""

    def __init__(self, path, fd, skeleton, header):
        self.path = path
        self.skeleton = skeleton
        self.frames = 0
        self.lost = 0
        self._fd = fd
        self._next_sync = 0.0
        try:
            self._append({"journal": MAGIC, "version": VERSION, **header, "skeleton": skeleton})
            self.sync(force=True)
        except BaseException:
            self.close()
            raise

    def append(self, message, lost):
        """Append one frame message, with the count of frames ``lost`` on the wire so far in this take."""
        record = {"n": message["n"], "t": message["t"], "values": message["values"], "lost": lost}
        if "velocities" in message.fields:
            record["velocities"] = message["velocities"]
        self._append(record)
        self.frames += 1
        self.lost = lost

    def sync(self, force=False):
        """fsync if half a second has passed since the last time (or ``force``)."""
        now = time.monotonic()
        if force or now >= self._next_sync:
            os.fsync(self._fd)
            self._next_sync = now + SYNC_PERIOD

    def close(self):
        """fsync and close; the file is closed even when the fsync fails (the error is raised)."""
        if self._fd is None:
            return
        try:
            os.fsync(self._fd)
        finally:
            os.close(self._fd)
            self._fd = None

    def _append(self, record):
        payload = msgpack.packb(record, use_bin_type=True)
        data = memoryview(msgpack.packb([zlib.crc32(payload), payload], use_bin_type=True))
        while data:
            data = data[os.write(self._fd, data):]


@dataclass
class Journal:
    """What a journal holds: the skeleton, the complete frame records, and how it ended."""

    skeleton: dict
    frames: list
    clean: bool
    corrupt: int
    source: str


def read(path):
    """The :class:`Journal` at ``path``: records that fail their checksum are skipped and counted."""
    data = read_bytes(path)
    unpacker = msgpack.Unpacker(raw=False, **_LIMITS)
    unpacker.feed(data)
    items, clean, end = [], True, 0
    try:
        for item in unpacker:
            items.append(item)
            end = unpacker.tell()  # after a complete record (within a cut one, tell() counts its bytes read)
    except (ValueError, msgpack.UnpackException):
        clean = False
    clean = clean and end == len(data)
    unchecked = bool(items) and isinstance(items[0], dict)  # version 1: records without checksums
    records = items if unchecked else [_checked(item) for item in items]
    header = records[0] if records else None
    if not isinstance(header, dict) or header.get("journal") != MAGIC:
        damaged = not unchecked and None in records
        raise FormatError("the journal's header is damaged" if damaged else "not a trackcore journal", path)
    version = header.get("version")
    if version not in READABLE or (version == 1) != unchecked:
        raise FormatError(f"journal version {version!r}, this trackcore reads versions "
                          f"{', '.join(map(str, READABLE))}", path)
    frames = [r for r in records[1:] if isinstance(r, dict) and {"n", "t", "values"} <= r.keys()]
    skeleton = header.get("skeleton")
    if not isinstance(skeleton, dict):
        raise FormatError("the journal's header holds no skeleton", path)
    return Journal(skeleton, frames, clean, len(records) - 1 - len(frames), str(header.get("source", "")))


def _checked(item):
    """The record inside ``[crc32, payload]`` if the checksum holds, else None."""
    if not (isinstance(item, list) and len(item) == 2 and type(item[0]) is int and isinstance(item[1], bytes)):
        return None
    crc, payload = item
    if zlib.crc32(payload) != crc:
        return None
    try:
        return msgpack.unpackb(payload, raw=False, **{k: v for k, v in _LIMITS.items() if k != "max_buffer_size"})
    except (ValueError, msgpack.UnpackException):
        return None


def motion(journal, meta=None):
    """The take as a Motion: the skeleton's hierarchy and one key per frame (values and velocities)."""
    skeleton, frames = journal.skeleton, journal.frames
    hierarchy = Hierarchy.from_dict(skeleton["hierarchy"])
    dofs = skeleton["dofs"]
    times = np.array([f["t"] for f in frames], dtype=float)
    values = _stack(frames, "values", len(dofs))
    velocities = _stack(frames, "velocities", len(dofs)) if all("velocities" in f for f in frames) else None
    rate = skeleton.get("rate") or None
    lost = frames[-1]["lost"] if frames else 0
    meta = {"figure": skeleton["figure"], "source": journal.source, "frames": len(frames),
            "lost_frames": int(lost), "first_frame": frames[0]["n"] if frames else None, **(meta or {})}
    sequence = Sequence.from_frames(times, dofs, values, velocities, rate=rate, meta=meta)
    return Motion(hierarchy, sequence, meta=dict(meta))


def _stack(frames, key, width):
    data = b"".join(f[key] for f in frames)
    return np.frombuffer(data, dtype="<f8").reshape(len(frames), width)
