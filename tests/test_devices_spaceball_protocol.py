"""The Spaceball parser against every worked example and edge case of the spec (section 1)."""

from hypothesis import given, settings, strategies as st

from trackcore_devices.base import ProtocolError
from trackcore_devices.spaceball_protocol import (
    Announcement, Fault, Keys, Motion, Reply, SpaceballParser, escape, model_from_firmware,
)

EXAMPLE_1 = bytes.fromhex("44 00 10 00 64 FF 9C 01 00 00 00 00 00 00 01 0D")
EXAMPLE_2 = bytes.fromhex("44 02 00 00 5E 4D 5E 51 00 FF FF 00 5E 5E 00 5E 53 FE D4 0D")
STARTUP = (
    b"\x11\r@1 Spaceball alive and well after a poweron reset.\r"
    b"@2 Firmware version 2.63 created on 11-Jan-1994.\r"
)


def parse(data):
    return SpaceballParser(source="test").feed(data)


def test_worked_example_1_plain_displacement():
    assert parse(EXAMPLE_1) == [Motion(16, (100, -100, 256, 0, 0, 1))]


def test_worked_example_2_every_escape():
    assert len(EXAMPLE_2) == 20
    assert parse(EXAMPLE_2) == [Motion(512, (13, 4352, -1, 94, 19, -300))]


def test_escape_is_the_inverse_of_the_decoder():
    payload = bytes.fromhex("0200 000D 1100 FFFF 005E 0013 FED4")
    assert b"D" + escape(payload) + b"\r" == EXAMPLE_2


def test_worked_example_3_keys():
    assert parse(bytes.fromhex("4B 01 01 0D")) == [Keys(0b10001, advanced=False)]
    assert parse(bytes.fromhex("4B 00 5E 4D 0D")) == [Keys(0b1101, advanced=False)]


def test_3003_left_right_merge_onto_buttons_0_and_1_and_pick_is_7():
    assert parse(b"K\x00\x30\r") == [Keys(0b11, advanced=False)]
    assert parse(b"K\x10\x00\r") == [Keys(1 << 7, advanced=False)]
    assert parse(b"K\x28\x00\r") == [Keys(0, advanced=False)]  # rezero bits are not buttons


def test_worked_example_4_advanced_keys_and_handedness():
    assert parse(bytes.fromhex("2E 21 01 0D")) == [Keys(0b10000001, advanced=True, right_handed=True)]
    assert parse(bytes.fromhex("2E 00 80 0D")) == [Keys(1 << 6, advanced=True, right_handed=False)]
    assert parse(b".\x1f\x00\r") == [Keys(0b11111 << 7, advanced=True, right_handed=False)]


def test_worked_example_5_startup_lines_and_model():
    packets = parse(STARTUP)
    assert [type(p) for p in packets] == [Announcement, Announcement]
    assert packets[0].text.startswith("@1 Spaceball alive")
    assert model_from_firmware(packets[1].text) == ("Spaceball 3003/3003C", 2, 0x101)


def test_firmware_table():
    assert model_from_firmware("@2 Firmware version 2.43 created")[1] == 12
    assert model_from_firmware("@2 Firmware version 2.42 created")[1] == 8
    assert model_from_firmware("@2 Firmware version 9.99 created") == ("Spaceball", 8, 0x100)


def test_power_on_junk_is_skipped():
    assert parse(b"\x00\x00\x11\r\n" + EXAMPLE_1) == [Motion(16, (100, -100, 256, 0, 0, 1))]


def test_packet_split_at_every_offset_including_right_after_escape():
    stream = EXAMPLE_2 + EXAMPLE_1 + bytes.fromhex("4B 00 5E 4D 0D")
    expected = parse(stream)
    assert len(expected) == 3
    for cut in range(1, len(stream)):
        parser = SpaceballParser()
        assert parser.feed(stream[:cut]) + parser.feed(stream[cut:]) == expected, cut
    byte_by_byte = SpaceballParser()
    assert [p for b in stream for p in byte_by_byte.feed(bytes([b]))] == expected


def test_cr_right_after_escape_discards_the_packet_and_resynchronizes():
    results = parse(b"D\x00\x10^\r" + EXAMPLE_1)
    assert isinstance(results[0], ProtocolError) and "right after ^" in str(results[0])
    assert results[1] == Motion(16, (100, -100, 256, 0, 0, 1))


def test_unknown_escape_keeps_its_second_byte():
    assert parse(b"K^A\x01\r") == [Keys(1 | (1 << 4), advanced=False)]


def test_wrong_displacement_lengths_are_named_with_their_offset():
    thirteen = b"D" + bytes(13) + b"\r"
    fifteen = b"D" + bytes(15) + b"\r"
    first, second = parse(thirteen + fifteen)
    assert isinstance(first, ProtocolError) and "13 bytes" in str(first) and "byte 0" in str(first)
    assert isinstance(second, ProtocolError) and "15 bytes" in str(second) and f"byte {len(thirteen)}" in str(second)
    assert "test" in str(first)


def test_overlong_packet_is_dropped_up_to_the_next_cr():
    results = parse(b"D" + b"\x01" * 200 + b"\r" + EXAMPLE_1)
    assert isinstance(results[0], ProtocolError) and "longer than 128" in str(results[0])
    assert results[1:] == [Motion(16, (100, -100, 256, 0, 0, 1))]


def test_error_packets_in_both_formats():
    assert parse(b"EDE\r") == [Fault(("transmit timeout", "receive overflow (host ignored XOFF)"))]
    assert parse(b"E\x04\x01\r") == [Fault(("Eclipse register error", "command unrecognised"))]


def test_replies_and_unknown_types():
    assert parse(b"?bad\r") == [Reply("?", b"bad")]
    (error,) = parse(b"\x7fxyz\r")
    assert isinstance(error, ProtocolError) and "0x7f" in str(error)


@settings(max_examples=300, deadline=None)
@given(st.binary(max_size=400))
def test_random_bytes_only_ever_give_packets_or_protocol_errors(data):
    for result in parse(data):
        assert isinstance(result, (Motion, Keys, Announcement, Fault, Reply, ProtocolError))


@settings(max_examples=300, deadline=None)
@given(st.binary(max_size=300), st.lists(st.integers(-32768, 32767), min_size=6, max_size=6),
       st.integers(0, 0xFFFF))
def test_the_next_valid_packet_after_garbage_and_a_cr_is_found(garbage, axes, period):
    payload = period.to_bytes(2, "big") + b"".join(a.to_bytes(2, "big", signed=True) for a in axes)
    packet = b"D" + escape(payload) + b"\r"
    results = parse(garbage + b"\r" + packet)
    assert results[-1] == Motion(period, tuple(axes))
