"""The wire format in isolation: round trips, and every kind of bad frame refused with its reason."""

import msgpack
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from bus_helpers import synthetic_skeleton
from trackcore.bus import config, messages, wire

SKELETON = synthetic_skeleton("walker", 2)


def common(seq=0):
    return {"v": 1, "src": "test", "seq": seq, "stamp": 1}


@given(st.lists(st.floats(allow_nan=False), min_size=1, max_size=64), st.integers(0, 2**40))
def test_frame_round_trip_keeps_every_bit_of_the_values(values, n):
    fields = messages.frame("walker", "abc", n, n / 100, values, velocities=values)
    message = wire.decode(wire.encode("frame/walker", {**common(), **fields}))
    assert (message.kind, message.name, message["n"]) == ("frame", "walker", n)
    assert messages.values_of(message).tolist() == values
    assert messages.values_of(message, "velocities").tolist() == values


def test_the_frame_is_topic_nul_msgpack_map():
    frame = wire.encode("skeleton/walker", {**common(), **SKELETON})
    head, body = frame.split(b"\0", 1)
    assert head == b"skeleton/walker"
    assert msgpack.unpackb(body)["dofs"] == ["j0.t", "j1.t"]


def test_the_skeleton_carries_the_hierarchy_and_its_layout():
    other = synthetic_skeleton("walker", 3)
    assert SKELETON["dofs"] == ["j0.t", "j1.t"] and SKELETON["hierarchy"]["dofs"] == SKELETON["dofs"]
    assert SKELETON["layout"] != other["layout"]
    assert synthetic_skeleton("runner", 2)["layout"] == SKELETON["layout"]


def _body(**fields):
    return msgpack.packb(fields, use_bin_type=True)


GOOD_FRAME = {**common(), **messages.frame("walker", "abc", 1, 0.01, [1.0, 2.0])}
BAD = {
    "no_topic": b"frame/walker" + b"x" * 300,
    "bad_topic": b"\xff\xfe/x\0" + _body(**GOOD_FRAME),
    "foreign": b"weather/today\0" + _body(**GOOD_FRAME),
    "bad_msgpack": b"frame/walker\0" + _body(**GOOD_FRAME)[:-3],
    "not_map": b"frame/walker\0" + msgpack.packb([1, 2, 3]),
    "version": b"frame/walker\0" + _body(**{**GOOD_FRAME, "v": 2}),
    "missing_field": b"frame/walker\0" + _body(**{k: v for k, v in GOOD_FRAME.items() if k != "n"}),
    "bad_field": b"frame/walker\0" + _body(**{**GOOD_FRAME, "values": [1.0, 2.0]}),
    "bad_length": b"frame/walker\0" + _body(**{**GOOD_FRAME, "values": b"1234567"}),
    "oversized": b"frame/walker\0" + b"\0" * wire.MAX_MESSAGE,
}


@pytest.mark.parametrize("reason", sorted(BAD))
def test_bad_frames_are_refused_with_their_reason(reason):
    with pytest.raises(wire.WireError) as error:
        wire.decode(BAD[reason])
    assert error.value.reason == reason


def test_size_limits_apply_inside_the_map():
    huge_array = b"frame/walker\0\x81\xa1x\xdd\xff\xff\xff\xff"
    deep = b"frame/walker\0" + b"\x91" * 5000
    for frame in (huge_array, deep):
        with pytest.raises(wire.WireError) as error:
            wire.decode(frame)
        assert error.value.reason == "bad_msgpack"


def test_settings_come_from_flags_then_environment_then_file(tmp_path, monkeypatch):
    settings = tmp_path / "bus.toml"
    settings.write_text('[endpoints]\npub = "tcp://127.0.0.1:1"\nsub = "tcp://127.0.0.1:2"\n'
                        '[security]\nserver_public = "keys/server.key"\n')
    monkeypatch.delenv("TRACK_BUS_PUB", raising=False)
    monkeypatch.setenv("TRACK_BUS_SUB", "tcp://127.0.0.1:3")
    loaded = config.load(path=settings)
    assert (loaded.pub, loaded.sub) == ("tcp://127.0.0.1:1", "tcp://127.0.0.1:3")
    assert loaded.keys.server_public == str(tmp_path / "keys" / "server.key")
    assert config.load(pub="ipc:///tmp/x", path=settings).pub == "ipc:///tmp/x"


def test_default_endpoints_are_on_loopback(monkeypatch):
    for name in ("TRACK_BUS_PUB", "TRACK_BUS_SUB", "TRACK_BUS_CONFIG"):
        monkeypatch.delenv(name, raising=False)
    loaded = config.load()
    assert config.is_local(loaded.pub) and config.is_local(loaded.sub)


@pytest.mark.parametrize("endpoint, local", [
    ("tcp://127.0.0.1:7410", True), ("tcp://127.5.0.1:1", True), ("tcp://[::1]:7410", True),
    ("tcp://localhost:1", True), ("ipc:///tmp/bus", True), ("tcp://0.0.0.0:7410", False),
    ("tcp://*:7410", False), ("tcp://192.168.1.2:7410", False), ("tcp://studio.example:1", False),
])
def test_what_counts_as_local(endpoint, local):
    assert config.is_local(endpoint) is local


def test_values_are_little_endian_float64():
    fields = messages.frame("w", "l", 0, 0.0, np.array([1.5], dtype=">f8"))
    assert fields["values"] == np.float64(1.5).astype("<f8").tobytes()


@pytest.mark.parametrize("name", ["a/b", "..", ".hidden", "../takes", "", "x" * 65, "tab\there", "ünï", "a b", "c:d",
                                  "-rf"])
def test_names_outside_the_documented_set_are_refused_both_ways(name):
    assert not wire.valid_name(name)
    body = _body(**{**GOOD_FRAME, "figure": name})
    with pytest.raises(wire.WireError) as error:
        wire.decode(f"frame/{name}".encode() + b"\0" + body)
    assert error.value.reason in ("bad_name", "bad_topic")
    with pytest.raises(wire.WireError):
        wire.encode(f"frame/{name}", GOOD_FRAME)


@given(st.text(max_size=100))
def test_safe_name_always_makes_a_valid_name_and_keeps_valid_ones(text):
    made = wire.safe_name(text)
    assert wire.valid_name(made) and "/" not in made and not made.startswith((".", "-"))
    if wire.valid_name(text):
        assert made == text


def test_a_frame_must_carry_its_topic_s_figure():
    with pytest.raises(wire.WireError) as error:
        wire.decode(b"frame/other\0" + _body(**GOOD_FRAME))
    assert error.value.reason == "bad_field"


def test_a_replayed_message_is_the_frame_under_its_envelope():
    frame = wire.encode("skeleton/walker", {**common(3), **SKELETON})
    message = wire.decode(wire.replayed("ab12", frame))
    assert (message.topic, message.replay, message["seq"], message.raw) == ("skeleton/walker", "ab12", 3, frame)
    assert wire.replay_subscription("ab12", b"skeleton/") == b"replay/ab12/skeleton/"
    for bad in (b"replay/a/b/../x\0" + _body(**GOOD_FRAME), b"replay/../frame/walker\0" + _body(**GOOD_FRAME)):
        with pytest.raises(wire.WireError):
            wire.decode(bad)


def test_a_frame_carries_its_generator_s_targets_as_4x4_transforms_and_bad_ones_are_refused():
    target = np.arange(16.0).reshape(4, 4)
    fields = {**common(), **messages.frame("walker", "abc", 1, 0.01, [1.0, 2.0], targets={"target": target})}
    message = wire.decode(wire.encode("frame/walker", fields))
    assert np.frombuffer(message["targets"]["target"], "<f8").reshape(4, 4).tolist() == target.tolist()
    nan = np.frombuffer(fields["targets"]["target"], "<f8").copy()
    nan[5] = np.nan
    for targets, reason in (({"target": b"\0" * 120}, "bad_length"), ({"target": nan.tobytes()}, "non_finite"),
                            ({"a/b": bytes(128)}, "bad_field"), ({"target": [0.0] * 16}, "bad_field"),
                            ({f"t{k}": bytes(128) for k in range(wire.MAX_TARGETS + 1)}, "bad_field")):
        with pytest.raises(wire.WireError) as error:
            wire.decode(b"frame/walker\0" + _body(**{**GOOD_FRAME, "targets": targets}))
        assert error.value.reason == reason, targets
