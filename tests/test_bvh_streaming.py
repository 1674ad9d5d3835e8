"""The BVH reader's streaming path (rows parsed block by block as the file comes in) gives exactly what
parsing the whole text gives, at any block size, and leaves every other file to the whole-text parser."""

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from trackcore.errors import FormatError
from trackcore.formats import bvh

SHARED = ["bvhio_example.bvh", "cmu_01_01.bvh", "cmu_mixed_line_endings.bvh", "cmu_rest_1frame.bvh",
          "mocapbank_19joint_crlf.bvh", "simple_2joint.bvh", "sinusoidal_4joint.bvh", "walk01_zxy.bvh",
          "zero_frames.bvh"]

HEAD = """HIERARCHY
ROOT Hips
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  JOINT Spine
  {
    OFFSET 0 10 0
    CHANNELS 3 Zrotation Xrotation Yrotation
    End Site
    {
      OFFSET 0 5 0
    }
  }
}
MOTION
"""


def same_motion(a, b):
    assert a.hierarchy.to_dict() == b.hierarchy.to_dict()
    assert a.meta == b.meta and a.source == b.source
    assert np.array_equal(a.sequence.times, b.sequence.times)
    for name, channel in b.sequence.channels.items():
        got = a.sequence.channels[name].values
        assert np.array_equal(got, channel.values) and np.array_equal(np.signbit(got), np.signbit(channel.values))


def whole_text(path, scale=1.0):
    return bvh.parse(bvh._decode(path.read_bytes()), path=str(path), scale=scale)


def streamed(path, scale=1.0):
    with open(path, "rb") as handle:
        return bvh._read_streaming(handle, str(path), scale)


def same_error(path, expected):
    """Reading ``path`` fails with the whole-text parser's error ``expected``: same message, same line."""
    with pytest.raises(FormatError) as caught:
        bvh.read(path)
    assert (str(caught.value), caught.value.line) == (str(expected), expected.line)


@pytest.mark.parametrize("name", SHARED)
def test_every_shared_file_reads_as_its_whole_text_parses(bvh_dir, name):
    same_motion(bvh.read(bvh_dir / name, scale=0.5), whole_text(bvh_dir / name, scale=0.5))


def test_the_shared_files_with_frames_take_the_streaming_path(bvh_dir):
    for name in SHARED:
        motion = streamed(bvh_dir / name)
        assert (motion is None) == (name == "zero_frames.bvh"), name


@pytest.mark.parametrize("block", [1, 7, 100, 4096])
def test_any_block_size_gives_the_same_values(bvh_dir, monkeypatch, block):
    monkeypatch.setattr(bvh, "_BLOCK_VALUES", block)
    monkeypatch.setattr(bvh, "_HEAD_START", max(block, 16))
    for name in ("cmu_mixed_line_endings.bvh", "walk01_zxy.bvh", "sinusoidal_4joint.bvh", "bvhio_example.bvh"):
        same_motion(streamed(bvh_dir / name), whole_text(bvh_dir / name))


ROWS = "Frames: 2\nFrame Time: 0.5\n1 2 3 10 20 30 40 50 60\n-1 -2 -3 -10 -20 -30 -40 -50 -60\n"
STREAMED = {
    "old Mac line ends in the rows": (HEAD + ROWS).replace("\n", "\r")[len(HEAD):],
    "blank lines and spaces": ROWS.replace("\n", " \n\n\t").replace(" ", "  "),
    "Windows line ends": ROWS.replace("\n", "\r\n"),
}


@pytest.mark.parametrize("case", sorted(STREAMED))
def test_line_ends_and_blanks_stream_as_they_parse(tmp_path, case):
    path = tmp_path / "rows.bvh"
    path.write_bytes((HEAD + STREAMED[case]).encode())
    motion = streamed(path)
    assert motion is not None
    same_motion(motion, whole_text(path))


LEFT_TO_PARSE = {
    "wrapped frame": ROWS.replace("10 20 30 40", "10 20\n30 40"),
    "old Mac line ends": (HEAD + ROWS).replace("\n", "\r"),
    "a lone carriage return in a row": ROWS.replace("10 20 30 40", "10 20\r30 40"),
    "a non-ASCII space": ROWS.replace("10 20", "10\u00a020"),
    "underscores in a number": ROWS.replace(" 20 ", " 2_0 "),
}


@pytest.mark.parametrize("case", sorted(LEFT_TO_PARSE))
def test_rows_the_streaming_path_does_not_take_are_read_whole(tmp_path, case):
    path = tmp_path / "odd.bvh"
    text = LEFT_TO_PARSE[case]
    path.write_bytes((text if text.startswith("HIERARCHY") else HEAD + text).encode())
    assert streamed(path) is None
    try:
        expected = whole_text(path)
    except FormatError as error:
        same_error(path, error)
    else:
        same_motion(bvh.read(path), expected)


BROKEN = {
    "a word": ROWS.replace("-20", "abc"),
    "not finite": ROWS.replace("-20", "nan"),
    "a row too long": ROWS.replace("60\n-1", "60 7\n-1"),
    "a frame missing": ROWS.replace("Frames: 2", "Frames: 3"),
    "a frame too many": ROWS.replace("Frames: 2", "Frames: 1"),
    "a huge frame count": ROWS.replace("Frames: 2", "Frames: 99999999999999"),
}


@pytest.mark.parametrize("case", sorted(BROKEN))
def test_broken_rows_get_the_whole_text_parsers_error(tmp_path, case):
    path = tmp_path / "bad.bvh"
    path.write_bytes((HEAD + BROKEN[case]).encode())
    with pytest.raises(FormatError) as expected:
        whole_text(path)
    same_error(path, expected.value)


numbers = st.floats(-1e5, 1e5, allow_nan=False).map(lambda x: round(x, 6)) | st.integers(-999, 999)
spelling = st.sampled_from(["{!r}", "{:.4f}", "{:g}", "{:.3e}", "{:+.2f}"])
gap = st.sampled_from([" ", "  ", "\t", " \t "])
line_end = st.sampled_from(["\n", "\r\n", " \n", "\n\n", "\r"])


@settings(max_examples=60, deadline=None)
@given(st.lists(st.lists(st.tuples(numbers, spelling, gap), min_size=9, max_size=9), min_size=1, max_size=6),
       st.lists(line_end, min_size=6, max_size=6), st.sampled_from([1, 9, 64, 1 << 19]))
def test_values_are_the_correctly_rounded_doubles_of_their_text(tmp_path_factory, rows, ends, block):
    texts = [[form.format(float(x) if "e" in form or "f" in form else x) for x, form, _ in row] for row in rows]
    body = "".join("".join(t + g for t, (_, _, g) in zip(row, spec)).rstrip() + end
                   for row, spec, end in zip(texts, rows, ends))
    path = tmp_path_factory.mktemp("rows") / "rows.bvh"
    path.write_bytes((HEAD + f"Frames: {len(rows)}\nFrame Time: 0.04\n" + body).encode())
    original = bvh._BLOCK_VALUES
    bvh._BLOCK_VALUES = block
    try:
        motion = streamed(path)
    finally:
        bvh._BLOCK_VALUES = original
    assert motion is not None
    expected = np.array([[float(t) for t in row] for row in texts])
    rotational = motion.hierarchy.rotational
    expected[:, rotational] = np.radians(expected[:, rotational])
    for j, name in enumerate(motion.hierarchy.dofs):
        assert np.array_equal(motion.sequence.channels[name].values, expected[:, j])
