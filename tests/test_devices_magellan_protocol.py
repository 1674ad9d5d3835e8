"""The Magellan parser against the worked examples and edge cases of the spec (section 2)."""

from hypothesis import given, settings, strategies as st

from trackcore.errors import DeviceError, FormatError
from trackcore_devices.base import ProtocolError
from trackcore_devices.magellan import to_spaceball_frame
from trackcore_devices.magellan_protocol import (
    NIBBLES, Fault, Keys, MagellanParser, Motion, Reply, Version, encode_axes, model_from_version,
)

MANUAL_SAMPLE = b"dHBA5G?HKH000H0A6GNA6H06B\r"


def parse(data):
    return MagellanParser(source="test").feed(data)


def test_nibble_table_is_even_parity():
    assert NIBBLES == bytes.fromhex("30 41 42 33 44 35 36 47 48 39 3A 4B 3C 4D 4E 3F")
    assert all(bin(c).count("1") % 2 == 0 for c in NIBBLES)


def test_manual_sample_and_the_spaceball_frame():
    assert MANUAL_SAMPLE.hex(" ").upper().startswith("64 48 42 41 35 47 3F")
    (motion,) = parse(MANUAL_SAMPLE)
    assert motion == Motion((533, -117, 0, 22, -490, 98))
    assert to_spaceball_frame(motion.axes) == (533, -117, 0, 22, -490, -98)


def test_rest_and_encoding_examples():
    assert parse(b"dH000H000H000H000H000H000\r") == [Motion((0,) * 6)]
    encoded = encode_axes((-200, 50, 1000, 0, -7, 300))
    assert b"d" + encoded + b"\r" == b"dG?3HH03BH3NHH000G??9HAB<\r"
    assert parse(b"d" + encoded + b"\r") == [Motion((-200, 50, 1000, 0, -7, 300))]


def test_keys_with_three_and_four_nibbles():
    assert parse(b"kABA\r") == [Keys((1 << 0) | (1 << 5) | (1 << 8))]
    assert parse(b"k00" + bytes([NIBBLES[0b110]]) + b"\r") == [Keys((1 << 9) | (1 << 10))]
    assert parse(b"k000A\r") == [Keys(1 << 12)]


def test_invalid_nibble_rejects_the_packet_and_names_the_character():
    (error,) = parse(b"dHBA5G?HKH000H0I6GNA6H06B\r")
    assert isinstance(error, ProtocolError)
    assert str(error).startswith("test: byte 15: ") and "'I'" in str(error)
    assert isinstance(error, DeviceError) and not isinstance(error, FormatError)  # a device failing, not a file


def test_wrong_lengths():
    for line in (b"d" + b"0" * 23, b"d" + b"0" * 25):
        (error,) = parse(line + b"\r")
        assert isinstance(error, ProtocolError) and f"{len(line) - 1} characters" in str(error)
    (error,) = parse(b"kA\r")
    assert isinstance(error, ProtocolError)


def test_echoes_version_and_lf_after_cr():
    results = parse(b"m3\r\nc3B\r\nnH\rq00\rv  MAGELLAN  Version 6.70\r")
    assert results[:4] == [Reply("m", b"3"), Reply("c", b"3B"), Reply("n", b"H"), Reply("q", b"00")]
    assert results[4] == Version("v  MAGELLAN  Version 6.70")
    assert model_from_version(results[4].text) == ("Magellan SpaceMouse", 11, 0x103)
    assert model_from_version("v SPACEBALL Version 8.20")[1] == 12
    assert model_from_version("v CadMan")[1] == 4


def test_error_codes_raw_and_nibble_coded():
    assert parse(b"e\x01xy\r") == [Fault("illegal command 'xy'")]
    assert parse(b"eAxy\r") == [Fault("illegal command 'xy'")]
    assert parse(b"eB\r") == [Fault("framing error")]


def compressed(axes):
    data = bytearray()
    for value in axes:
        word = value + 2048
        data += bytes((0x40 | (word >> 6), 0x40 | (word & 0x3F)))
    checksum = sum(data) & 0xFFF
    return b"d" + bytes(data) + bytes((0x40 | (checksum >> 6), 0x40 | (checksum & 0x3F))) + b"\r"


def test_compressed_motion_and_its_checksum():
    packet = compressed((0, 5, -5, 100, -2048, 2047))
    assert len(packet) == 16
    assert parse(packet) == [Motion((0, 5, -5, 100, -2048, 2047))]
    broken = packet[:3] + bytes([packet[3] ^ 1]) + packet[4:]
    (error,) = parse(broken)
    assert isinstance(error, ProtocolError) and "checksum" in str(error)


@settings(max_examples=300, deadline=None)
@given(st.binary(max_size=400))
def test_random_bytes_only_ever_give_packets_or_protocol_errors(data):
    for result in parse(data):
        assert isinstance(result, (Motion, Keys, Version, Fault, Reply, ProtocolError))


@settings(max_examples=300, deadline=None)
@given(st.binary(max_size=300), st.lists(st.integers(-32768, 32767), min_size=6, max_size=6))
def test_the_next_valid_packet_after_garbage_and_a_cr_is_found(garbage, axes):
    results = parse(garbage + b"\r" + b"d" + encode_axes(axes) + b"\r")
    assert results[-1] == Motion(tuple(axes))


def test_split_at_every_offset():
    stream = MANUAL_SAMPLE + b"kABA\r" + compressed((1, 2, 3, 4, 5, 6))
    expected = parse(stream)
    assert len(expected) == 3
    for cut in range(1, len(stream)):
        parser = MagellanParser()
        assert parser.feed(stream[:cut]) + parser.feed(stream[cut:]) == expected
