"""The spacenavd-compatible socket, read by the real libspnav; and the same pty streams fed to
the real spacenavd 1.1 and to our daemon, whose decoded motion and buttons must agree."""

import time

from bus_helpers import wait_until
from devices_helpers import emulators
from devices_helpers.running import Collector, daemon, running
from devices_helpers.spnav import Spacenavd, SpnavClient, libspnav

D1 = bytes.fromhex("44 00 10 00 64 FF 9C 01 00 00 00 00 00 00 01 0D")
D2 = bytes.fromhex("44 02 00 00 5E 4D 5E 51 00 FF FF 00 5E 5E 00 5E 53 FE D4 0D")
SB_HELLO_242 = emulators.SPACEBALL_HELLO.replace(b"{firmware}", b"2.42")


def d_packet(*axes):
    from trackcore_devices.spaceball_protocol import escape

    payload = (16).to_bytes(2, "big") + b"".join(a.to_bytes(2, "big", signed=True) for a in axes)
    return b"D" + escape(payload) + b"\r"


def split_after_escape(packet):
    """The packet in two writes, cut right after its first ``^``."""
    cut = packet.index(b"^") + 1
    return [packet[:cut], packet[cut:]]


#: Writes to the pty, one packet (or one part of a packet) each. The first part of a split
#: packet is never longer than the write before it, so that even when spacenavd reads two
#: writes at once its buffer bug (see the buffer test below) cannot strike.
WRITES = [
    b"\x00\x11\r", D1, *split_after_escape(D2),
    d_packet(-32768, 32767, 13, 0x11, 0x13, 0x5E),
    bytes.fromhex("4B 01 01 0D"), *split_after_escape(bytes.fromhex("4B 00 5E 4D 0D")), b"K\x00\x00\r",
    d_packet(5, 6, 7, 8, 9, 10)[:3], d_packet(5, 6, 7, 8, 9, 10)[3:],
    bytes.fromhex("2E 21 01 0D"), b"K\x00\x02\r", b".\x00\x00\r",
    d_packet(0, 0, 0, 0, 0, 0),
]
#: A packet with an unknown escape: spacenavd drops both bytes and then the packet (spec 1.2, 4.5).
UNKNOWN_ESCAPE = b"D\x00\x10\x00\x01\x00\x02\x00\x03\x00\x04\x00\x05\x00^A\r"


def feed(device, writes):
    for chunk in writes:
        device.write(chunk)
        time.sleep(0.01)


def through_spacenavd(tmp_path, monkeypatch, writes, hello_before_open=False):
    device = emulators.spaceball(firmware="2.42", answer_reset=not hello_before_open)
    if hello_before_open:
        device.write(SB_HELLO_242)
    spacenavd = Spacenavd(tmp_path, device.slave_path)
    try:
        spacenavd.wait_socket()
        assert wait_until(lambda: b"MSSV" in device.received or b"vQ" in device.received, 5.0)
        client = SpnavClient(libspnav(), spacenavd.socket, monkeypatch)
        try:
            feed(device, writes)
            return client.events(), spacenavd.log_text(), bytes(device.received)
        finally:
            client.close()
    finally:
        spacenavd.stop()
        device.close()


def through_ours(tmp_path, monkeypatch, writes, hello_before_open=False):
    device = emulators.spaceball(firmware="2.42", answer_reset=not hello_before_open)
    if hello_before_open:
        device.write(SB_HELLO_242)
    socket_path = tmp_path / "ours.sock"
    events = Collector()
    try:
        with running(daemon(events, serial=[device.slave_path], spnav_socket=str(socket_path))):
            events.wait_for(lambda e: e.kind == "added", 4.0)
            client = SpnavClient(libspnav(), socket_path, monkeypatch)
            try:
                feed(device, writes)
                return client.events(), client
            finally:
                client.close()
    finally:
        device.close()


def test_spacenavd_and_our_daemon_decode_the_same_stream_alike(tmp_path, monkeypatch):
    (tmp_path / "spacenavd").mkdir()
    theirs, log, _ = through_spacenavd(tmp_path / "spacenavd", monkeypatch, WRITES)
    ours, _ = through_ours(tmp_path, monkeypatch, WRITES)
    motions = [e for e in theirs if e[0] == "motion"]
    assert motions[:3] == [("motion", (100, -100, 256, 0, 0, 1)), ("motion", (13, 4352, -1, 94, 19, -300)),
                           ("motion", (-32768, 32767, 13, 0x11, 0x13, 0x5E))], log
    assert ("press", 0) in theirs and ("press", 7) in theirs
    assert ours == theirs


def test_an_unknown_escape_is_where_spacenavd_loses_a_packet_and_we_do_not(tmp_path, monkeypatch):
    stream = [D1, UNKNOWN_ESCAPE, D2]
    (tmp_path / "spacenavd").mkdir()
    theirs, log, _ = through_spacenavd(tmp_path / "spacenavd", monkeypatch, stream)
    ours, _ = through_ours(tmp_path, monkeypatch, stream)
    kept = ("motion", (1, 2, 3, 4, 5, 0x41))
    assert theirs == [("motion", (100, -100, 256, 0, 0, 1)), ("motion", (13, 4352, -1, 94, 19, -300))], log
    assert "invalid" in log and "expected 14 bytes" in log
    assert ours == [theirs[0], kept, theirs[1]]


def test_a_read_that_ends_one_packet_and_starts_a_longer_one_corrupts_spacenavd(tmp_path, monkeypatch):
    """spacenavd keeps the unparsed tail of its buffer by moving as many bytes as it consumed,
    not as many as remain: a 4-byte K packet followed by 10 bytes of a D packet in one read
    leaves 6 stale bytes. (A spacenavd 1.1 bug found by this test; not in the spec's list.)"""
    writes = [bytes.fromhex("4B 00 01 0D") + D2[:10], D2[10:]]
    (tmp_path / "spacenavd").mkdir()
    theirs, _, _ = through_spacenavd(tmp_path / "spacenavd", monkeypatch, writes)
    ours, _ = through_ours(tmp_path, monkeypatch, writes)
    right = [("press", 0), ("motion", (13, 4352, -1, 94, 19, -300))]
    assert ours == right
    assert theirs[0] == ("press", 0) and theirs != right


def test_a_line_feed_before_a_packet_loses_it_in_spacenavd_but_not_in_ours(tmp_path, monkeypatch):
    """Power-on junk may hold CR or LF (spec 1.1): spacenavd takes the LF as a packet type."""
    (tmp_path / "spacenavd").mkdir()
    theirs, _, _ = through_spacenavd(tmp_path / "spacenavd", monkeypatch, [b"\r\n" + D1, D2])
    ours, _ = through_ours(tmp_path, monkeypatch, [b"\r\n" + D1, D2])
    assert theirs == [("motion", (13, 4352, -1, 94, 19, -300))]
    assert ours == [("motion", (100, -100, 256, 0, 0, 1))] + theirs


def test_a_spaceball_announced_before_the_reset_is_missed_by_spacenavd_but_not_by_us(tmp_path, monkeypatch):
    (tmp_path / "spacenavd").mkdir()
    theirs, log, sent = through_spacenavd(tmp_path / "spacenavd", monkeypatch, [D1], hello_before_open=True)
    assert theirs == [] and "Spaceball detected" not in log and b"vQ\r" in sent
    ours, _ = through_ours(tmp_path, monkeypatch, [D1], hello_before_open=True)
    assert ours == [("motion", (100, -100, 256, 0, 0, 1))]


def test_libspnav_protocol_1_requests_and_every_device_reaching_every_client(tmp_path, monkeypatch):
    hub = emulators.FakeHid()
    hub.plug(b"/dev/hidraw0", 0x256F, 0xC62E, "SpaceMouse Wireless")
    hub.plug(b"/dev/hidraw1", 0x046D, 0xC626, "SpaceNavigator")
    socket_path = tmp_path / "spnav.sock"
    events = Collector()
    lib = libspnav()
    with running(daemon(events, hid=hub, spnav_socket=str(socket_path))):
        events.wait_count(lambda e: e.kind == "added", 2)
        client = SpnavClient(lib, socket_path, monkeypatch)
        try:
            assert lib.spnav_protocol() == 1
            length, name = client.device_name()
            assert (length, name) == (len("SpaceMouse Wireless (cabled)"), "SpaceMouse Wireless (cabled)")
            assert lib.spnav_dev_buttons() == 2 and lib.spnav_dev_axes() == 6
            assert lib.spnav_dev_type() == 0x20C
            hub.send(b"/dev/hidraw0", bytes.fromhex("01 2C 01 00 00 A2 FE 00 00 00 00 5E 01"))
            hub.send(b"/dev/hidraw1", bytes.fromhex("01 0A 00 00 00 00 00"), bytes.fromhex("02 00 00 00 00 05 00"))
            hub.send(b"/dev/hidraw1", bytes.fromhex("03 02 00"))
            got = client.events()
            assert ("motion", (300, 350, 0, 0, -350, 0)) in got  # Y/Z swapped into the Spaceball frame
            assert ("motion", (10, 0, 0, 0, -5, 0)) in got  # the second device reaches the same client
            assert ("press", 1) in got
            hub.unplug(b"/dev/hidraw1")
            assert ("dev", 1, 0x206) in client.events()
        finally:
            client.close()


def test_protocol_0_client_and_its_float_sensitivity(tmp_path):
    """A spacenavd 0.x-era client: never asks for protocol 1, sends its sensitivity as a float."""
    import socket
    import struct

    hub = emulators.FakeHid()
    hub.plug(b"/dev/hidraw0", 0x256F, 0xC62E)
    socket_path = tmp_path / "spnav.sock"
    events = Collector()
    with running(daemon(events, hid=hub, spnav_socket=str(socket_path))) as running_daemon:
        events.wait_for(lambda e: e.kind == "added")
        with socket.socket(socket.AF_UNIX, socket.SOCK_STREAM) as client:
            client.settimeout(3.0)
            client.connect(str(socket_path))
            client.sendall(struct.pack("=f", 0.5))
            clients = running_daemon.spnav.clients
            assert wait_until(lambda: [c.sensitivity for c in list(clients.values())] == [0.5], 2.0)
            hub.send(b"/dev/hidraw0", bytes.fromhex("01 2C 01 00 00 A2 FE 00 00 00 00 5E 01"), bytes.fromhex("03 01 00"))
            received = b""
            while len(received) < 64:
                received += client.recv(64 - len(received))
            motion, press = struct.unpack("=8i", received[:32]), struct.unpack("=8i", received[32:])
            assert motion[:7] == (0, 150, 175, 0, 0, -175, 0)
            assert press[:2] == (1, 0)
