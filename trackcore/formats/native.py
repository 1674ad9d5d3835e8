"""The native .trk format: msgpack, a versioned header, the hierarchy and its sequences, exactly.

Layout (one msgpack map): ``format`` = "trackcore", ``version`` = 1, ``hierarchy`` (see
Hierarchy.to_dict), ``sequences``: a list of maps with ``times`` (float64 bytes,
little-endian), ``rate``, ``meta``, and ``tracks`` by name, each with ``index`` (int64
bytes), ``values`` and ``slopes`` (float64 bytes), ``modes`` (int8 bytes), ``tension``.
The first sequence is the motion; ``meta`` holds the motion's metadata.
"""

import msgpack
import numpy as np

from trackcore import collector
from trackcore.errors import FormatError, TrackError
from trackcore.formats import plain, read_bytes
from trackcore.formats.atomic import atomic_writer
from trackcore.hierarchy import Hierarchy
from trackcore.sequence import Channel, Motion, Sequence

MAGIC = "trackcore"
VERSION = 1
_LIMIT = 1 << 30


_LITTLE = {code: np.dtype(code).newbyteorder("<") for code in ("f8", "i8", "i1")}


def _pack_array(array, dtype):
    return np.ascontiguousarray(array, dtype=_LITTLE[dtype]).tobytes()


def _unpack_array(data, dtype, what, path):
    if not isinstance(data, bytes) or len(data) % np.dtype(dtype).itemsize:
        raise FormatError(f"{what}: not an array of {np.dtype(dtype).name}", path)
    return np.frombuffer(data, dtype=np.dtype(dtype).newbyteorder("<")).astype(dtype)


def sequence_to_dict(sequence):
    shared = {}  # the bytes of an index or modes array many channels share, packed once

    def packed(array, dtype):
        if id(array) not in shared:
            shared[id(array)] = _pack_array(array, dtype)
        return shared[id(array)]

    return {"times": _pack_array(sequence.times, "f8"), "rate": sequence.rate, "meta": sequence.meta,
            "tracks": {name: {"index": packed(ch.index, "i8"), "values": _pack_array(ch.values, "f8"),
                              "slopes": _pack_array(ch.slopes, "f8"), "modes": packed(ch.modes, "i1"),
                              "tension": float(ch.tension)}
                       for name, ch in sequence.channels.items()}}


def sequence_from_dict(data, path):
    times = _unpack_array(data["times"], "f8", "times", path)
    if not np.all(np.isfinite(times)):
        raise FormatError("times: an instant that is not a finite number", path)
    channels = {}
    for name, item in data["tracks"].items():
        where = f"track {name!r}"
        index = _unpack_array(item["index"], "i8", where, path)
        values = _unpack_array(item["values"], "f8", where, path)
        slopes = _unpack_array(item["slopes"], "f8", where, path)
        modes = _unpack_array(item["modes"], "i1", where, path)
        if not index.size == values.size == slopes.size == modes.size:
            raise FormatError(f"{where}: key arrays of different lengths", path)
        if not (np.all(np.isfinite(values)) and np.all(np.isfinite(slopes))):
            raise FormatError(f"{where}: a value or slope that is not a finite number", path)
        channels[name] = Channel(index, values, slopes, modes, float(item.get("tension", 0.0)))
    return Sequence(times, channels, rate=data.get("rate"), meta=data.get("meta"))


def write(path, motion, extra_sequences=()):
    """Write a Motion, its further sequences (and any given here) as .trk, atomically."""
    sequences = (motion.sequence, *motion.extra_sequences, *extra_sequences)
    with collector.paused():  # the plain data of a wide figure is objects in the hundreds of thousands
        payload = {"format": MAGIC, "version": VERSION, "hierarchy": motion.hierarchy.to_dict(),
                   "meta": motion.meta, "sequences": [sequence_to_dict(s) for s in sequences]}
        data = msgpack.packb(payload, use_bin_type=True, default=plain)
    with atomic_writer(path) as handle:
        handle.write(data)


def read(path):
    """Read a .trk file; refuses newer versions and truncated or foreign files clearly."""
    data = read_bytes(path)
    try:
        payload = msgpack.unpackb(data, raw=False, strict_map_key=False, max_bin_len=_LIMIT,
                                  max_str_len=_LIMIT, max_array_len=_LIMIT, max_map_len=_LIMIT)
    except msgpack.ExtraData:
        raise FormatError("trailing bytes after the data (not a .trk file?)", path) from None
    except (ValueError, TypeError, msgpack.UnpackException) as error:  # TypeError: a map key msgpack cannot hash
        reason = "truncated file" if "insufficient" in str(error).lower() or not data else f"not a .trk file ({error})"
        raise FormatError(reason, path) from None
    if not isinstance(payload, dict) or payload.get("format") != MAGIC:
        raise FormatError("not a .trk file (no trackcore header)", path)
    version = payload.get("version")
    if not isinstance(version, int) or version > VERSION:
        raise FormatError(f"written by a newer trackcore (format version {version}; this one reads "
                          f"up to {VERSION})", path)
    try:
        hierarchy = Hierarchy.from_dict(payload["hierarchy"])
        sequences = [sequence_from_dict(s, path) for s in payload["sequences"]]
        if not sequences:
            raise FormatError("no sequence in the file", path)
        return Motion(hierarchy, sequences[0], source=str(path), meta=payload.get("meta"),
                      extra_sequences=sequences[1:])
    except FormatError:
        raise
    except (KeyError, TypeError, ValueError, AttributeError, OverflowError, TrackError) as error:
        raise FormatError(f"ill-formed .trk content: {error}", path) from None
