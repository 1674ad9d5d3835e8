"""The studio's messages to the page, framed like bus messages, and the page's requests.

To the page: ``studio/<type>``, a NUL byte, one msgpack map (the framing of the bus, so the
page reads both with the viewer's ``wire.js``); key arrays travel as little-endian bins:
``t`` and ``v``, ``s`` (float64) and ``m`` (int8 slope modes) per track, ``o`` the original
samples drawn under a compressed track. A track that kept its number of keys and changed in a
few of them travels as a patch: ``at`` (the first changed key) and the arrays from there on for
as many keys as changed, the rest being what the page has. From the page: one JSON map per text
message.
"""

import json

import msgpack
import numpy as np

from trackcore import formats
from trackcore.nodes.studio.operations import OperationError

MAX_REQUEST = 1 << 20  # bytes of one page request


def frame(kind, fields):
    """``studio/<kind>`` with ``fields`` as one frame."""
    return f"studio/{kind}".encode() + b"\0" + msgpack.packb(fields, use_bin_type=True, default=formats.plain)


def _bin(array, dtype):
    return np.ascontiguousarray(array, dtype=np.dtype(dtype).newbyteorder("<")).tobytes()


def track(sequence, name, originals):
    ch = sequence.channels[name]
    out = {"t": _bin(sequence.times[ch.index], "f8"), "v": _bin(ch.values, "f8"), "s": _bin(ch.slopes, "f8"),
           "m": _bin(ch.modes, "i1")}
    if name in originals:
        times, values = originals[name]
        out["o"] = {"t": _bin(times, "f8"), "v": _bin(values, "f8")}
    return out


def tracks(sequence, names, originals):
    return {name: track(sequence, name, originals) for name in names}


def changes(old, new, old_originals, new_originals):
    """What a page that has ``old`` needs for ``new``: ``(tracks, removed)``.

    ``tracks`` maps each track of ``new`` that differs from ``old`` (or whose originals do) to its
    arrays, a patch where few keys changed; ``removed`` names the tracks of ``old`` gone from ``new``.
    Each track's keys are compared once.
    """
    same_base = old.times is new.times or np.array_equal(old.times, new.times)
    out = {}
    for name in new.channels:
        if name not in old.channels or old_originals.get(name) is not new_originals.get(name):
            out[name] = track(new, name, new_originals)
        elif not (same_base and old.channels[name] is new.channels[name]):  # a shared Channel is the same track
            sent = _difference(old, new, name)
            if sent is not None:
                out[name] = sent
    return out, [name for name in old.channels if name not in new.channels]


def _difference(old, new, name):
    """The track ``name`` as a patch of the keys that differ, the whole track, or None when none differs."""
    a, b = old.channels[name], new.channels[name]
    if a.index.size != b.index.size:
        return track(new, name, {})
    times = new.times[b.index]
    differs = ((old.times[a.index] != times) | (a.values != b.values) | (a.slopes != b.slopes)
               | (a.modes != b.modes))
    changed = np.flatnonzero(differs)
    if changed.size == 0:
        return None
    first, last = int(changed[0]), int(changed[-1]) + 1
    if 2 * (last - first) > b.index.size:
        return track(new, name, {})
    part = slice(first, last)
    return {"at": first, "t": _bin(times[part], "f8"), "v": _bin(b.values[part], "f8"),
            "s": _bin(b.slopes[part], "f8"), "m": _bin(b.modes[part], "i1")}


def request(text):
    """A page's request as a dict with a string ``op``, or an OperationError."""
    if len(text) > MAX_REQUEST:
        raise OperationError("request too long")
    try:
        message = json.loads(text)
    except ValueError:
        raise OperationError("not JSON") from None
    if not isinstance(message, dict):
        raise OperationError("a request is a JSON map")
    if message.get("type") == "pointer":
        return message
    if not isinstance(message.get("op"), str):
        raise OperationError("a request names its op")
    return message
