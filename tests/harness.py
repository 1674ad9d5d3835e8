"""The hardening harness's tools: valid inputs to start from, mutations of them, and one verb run checked.

A verb run passes when it ends with status 0 (or another status the verb documents), or with
status 2 and exactly one line, ``track: error: ...``, on standard error; never a traceback,
never an input changed by a single byte, never ``NaN`` or ``Infinity`` in its JSON.
"""

import contextlib
import io
import json
import shutil
from pathlib import Path

import msgpack
from hypothesis import strategies as st

from trackcore.cli import main

# Tokens that break readers in interesting ways: numbers no parser should accept, keywords in the
# wrong place, structure characters, encodings.
BAD_TOKENS = ["nan", "inf", "-inf", "1e999", "-0", "", "abc", "{", "}", "[", "]", "=", '"', "ROOT", "JOINT",
              "End Site", "CHANNELS", "CHANNELS 0", "OFFSET", "MOTION", "Frames: 3", "Frame Time: 0",
              "Frame Time: 1e-300", "0", "-1", "99999999999", "1e-300", "1e308", "\x00", "\u00e9", "\r",
              "\t", "[[node]]", "[joints]", "f 1 2 99", "v 1 2", "Xposition", "Zrotation Zrotation"]
# Values put anywhere in a decoded msgpack structure.
BAD_VALUES = [None, True, -1, 0, 2 ** 63, 1e308, float("nan"), float("inf"), "", "x", "a/b", "../x", b"",
              b"\x00" * 7, [], {}, [1, 2], {"a": 1}]
# Option values: invalid ones a user types, and a few valid small ones.
BAD_NUMBERS = ["-1", "0", "-0", "nan", "inf", "-inf", "1e9", "1e309", "abc", "", "1e-12", "99999999999"]

# A chain lying flat along x (no height at its rest pose) with a joint without channels: once a
# ZeroDivisionError in compress and an IndexError in every verb.
FLAT = """HIERARCHY
ROOT Hips
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  JOINT Leg
  {
    OFFSET 1 0 0
    CHANNELS 0
    JOINT Foot
    {
      OFFSET 1 0 0
      CHANNELS 3 Zrotation Xrotation Yrotation
      End Site
      {
        OFFSET 1 0 0
      }
    }
  }
}
MOTION
Frames: 4
Frame Time: 0.1
0 0 0 0 0 0 0 0 0
1 0 0 0 10 0 5 0 0
2 0 0 0 20 0 9 0 0
3 0 0 0 25 0 12 0 0
"""


def text_mutations(data):
    """A strategy of byte strings made from the text ``data`` by one or a few edits."""
    lines = data.split(b"\n")

    @st.composite
    def mutate(draw):
        out = list(lines)
        for _ in range(draw(st.integers(1, 3))):
            kind = draw(st.sampled_from(["token", "token", "drop", "duplicate", "truncate", "flip", "insert"]))
            k = draw(st.integers(0, max(len(out) - 1, 0)))
            if kind == "token" and out:
                words = out[k].split(b" ")
                j = draw(st.integers(0, len(words) - 1))
                words[j] = draw(st.sampled_from(BAD_TOKENS)).encode()
                out[k] = b" ".join(words)
            elif kind == "drop" and out:
                del out[k]
            elif kind == "duplicate" and out:
                out.insert(k, out[k])
            elif kind == "insert":
                out.insert(k, draw(st.sampled_from(BAD_TOKENS)).encode())
            else:
                whole = b"\n".join(out)
                cut = draw(st.integers(0, len(whole)))
                if kind == "truncate":
                    whole = whole[:cut]
                elif whole:
                    cut = min(cut, len(whole) - 1)
                    whole = whole[:cut] + bytes([whole[cut] ^ draw(st.integers(1, 255))]) + whole[cut + 1:]
                out = whole.split(b"\n")
        return b"\n".join(out)

    return st.one_of(mutate(), st.binary(max_size=200))


def _paths(value, prefix=()):
    """Every place in a decoded msgpack structure, as a tuple of keys and indices."""
    yield prefix
    if isinstance(value, dict):
        for key, item in value.items():
            yield from _paths(item, prefix + (key,))
    elif isinstance(value, list):
        for index, item in enumerate(value):
            yield from _paths(item, prefix + (index,))


def _replaced(value, path, new):
    if not path:
        return new
    head, rest = path[0], path[1:]
    if isinstance(value, dict):
        return {k: (_replaced(v, rest, new) if k == head else v) for k, v in value.items()}
    return [_replaced(v, rest, new) if i == head else v for i, v in enumerate(value)]


def msgpack_mutations(data, records=False):
    """A strategy of byte strings made from msgpack ``data`` (a stream of ``records`` if set): a value
    replaced somewhere in the structure, or the bytes cut or flipped."""
    items = list(msgpack.Unpacker(io.BytesIO(data), raw=False, strict_map_key=False)) if records else \
        [msgpack.unpackb(data, raw=False, strict_map_key=False)]
    places = [(k, p) for k, item in enumerate(items) for p in _paths(item)]

    @st.composite
    def structured(draw):
        k, path = draw(st.sampled_from(places))
        out = list(items)
        out[k] = _replaced(out[k], path, draw(st.sampled_from(BAD_VALUES)))
        return b"".join(msgpack.packb(item, use_bin_type=True) for item in out)

    @st.composite
    def damaged(draw):
        cut = draw(st.integers(0, len(data) - 1))
        if draw(st.booleans()):
            return data[:cut]
        return data[:cut] + bytes([data[cut] ^ draw(st.integers(1, 255))]) + data[cut + 1:]

    return st.one_of(structured(), structured(), damaged())


class Outcome:
    """What one run of ``track`` printed and returned."""

    def __init__(self, argv, code, out, err):
        self.argv, self.code, self.out, self.err = argv, code, out, err

    def __repr__(self):
        return f"track {' '.join(self.argv)} -> {self.code}\nstdout: {self.out[-2000:]}\nstderr: {self.err[-2000:]}"


def run(argv):
    """``track argv`` in this process, its output captured; an exception other than SystemExit escapes
    (it is the traceback a user would have seen)."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = main([str(a) for a in argv])
        except SystemExit as done:
            code = done.code
    return Outcome([str(a) for a in argv], code, out.getvalue(), err.getvalue())


def _no_constant(name):
    raise ValueError(f"{name} in JSON")


def check(outcome, allowed=(0,)):
    """Assert the rules every verb keeps (see the module docstring)."""
    assert outcome.code in (*allowed, 2), outcome
    assert "Traceback" not in outcome.err, outcome
    if outcome.code == 2:
        lines = outcome.err.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("track: error: "), outcome
    elif "--json" in outcome.argv and outcome.out.strip():
        for line in outcome.out.strip().splitlines():
            json.loads(line, parse_constant=_no_constant)


class Snapshot:
    """The bytes of every file under some paths, to show that a run changed none of them."""

    def __init__(self, *paths):
        self.files = {}
        for path in map(Path, paths):
            for file in ([path] if path.is_file() else sorted(path.rglob("*")) if path.is_dir() else []):
                if file.is_file() and not file.is_symlink():
                    self.files[file] = file.read_bytes()

    def assert_unchanged(self, outcome=None):
        for file, data in self.files.items():
            assert file.is_file() and file.read_bytes() == data, f"{file} changed by {outcome!r}"


def fresh_dir(root, name):
    """An empty folder ``root/name`` (emptied if it exists): where one example writes."""
    folder = Path(root) / name
    shutil.rmtree(folder, ignore_errors=True)
    folder.mkdir(parents=True)
    return folder
