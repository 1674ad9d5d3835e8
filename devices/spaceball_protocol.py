"""The serial Spaceball protocol (2003/3003/4000 FLX): framing, ``^`` escapes, packet decoding.

Pure bytes in, packets out, no I/O, so every case of docs/devices.md is testable alone.
A packet is a type byte, a payload and a CR; CR, XON, XOFF and ``^`` inside a payload are
sent as ``^M ^Q ^S ^^``. The escape state is kept across reads, a raw CR right after ``^``
ends (and discards) the packet, an unknown escape keeps its second byte (as the kernel
and libsball do; spacenavd drops both), and a packet past 128 bytes is dropped up to the
next CR.
"""

import re
from dataclasses import dataclass

from .base import ProtocolError, Reply

CR = 0x0D
ESCAPE = 0x5E
MAX_PACKET = 128
ESCAPED = {ord("Q"): 0x11, ord("S"): 0x13, ord("M"): 0x0D, ESCAPE: ESCAPE}
#: Bytes that never start a packet: power-on noise (NUL, LF, XON, XOFF).
NOISE = frozenset((0x00, 0x0A, 0x11, 0x13))
#: Acknowledgements and replies to host commands, logged and otherwise ignored.
REPLIES = frozenset(b'CFMNPZYAH"%BS-?')

ERRORS_2003 = {
    "@": "hardware error", "B": "hardware error", "C": "hardware error",
    "A": "calibration checksum", "D": "transmit timeout", "E": "receive overflow (host ignored XOFF)",
    "F": "receive error", "G": "beeper queue overflow", "H": "packet too long",
}
ERRORS_4000 = {
    0x0001: "Eclipse register error", 0x0002: "EEPROM checksum", 0x0004: "Eclipse timeout",
    0x0008: "transmit timeout", 0x0010: "receive queue overflow", 0x0020: "receive error",
    0x0100: "packet too long", 0x0200: "packet ignored", 0x0400: "command unrecognised",
}

#: Firmware versions and the model they reveal: (name, buttons, spacenavd device type).
SB2003 = ("Spaceball 1003/2003/2003C", 8, 0x100)
SB3003 = ("Spaceball 3003/3003C", 2, 0x101)
SB4000 = ("Spaceball 4000FLX/5000FLX-A", 12, 0x102)
FIRMWARE = {
    "2.35": SB3003, "2.62": SB3003, "2.63": SB3003,
    "2.43": SB4000, "2.45": SB4000,
    "2.02": SB2003, "2.13": SB2003, "2.15": SB2003, "2.42": SB2003,
}
UNKNOWN_MODEL = ("Spaceball", 8, 0x100)

RESET = b"\r@RESET\r"
#: Binary mode, automatic ball data, and a key request so a 4000 shows itself by a "." packet.
START = b"\rCB\rMSSV\rk\r"


@dataclass(frozen=True)
class Motion:
    """A ``D`` packet: ``period`` in 1/16 ms since the previous one, six signed axes."""

    period: int
    axes: tuple


@dataclass(frozen=True)
class Keys:
    """A ``K`` (``advanced=False``) or ``.`` packet as a 0-based button mask."""

    mask: int
    advanced: bool
    right_handed: bool | None = None


@dataclass(frozen=True)
class Announcement:
    """An ``@`` line: ``@1`` says the device was reset, ``@2`` gives its firmware."""

    text: str


@dataclass(frozen=True)
class Fault:
    """An ``E`` packet: what the device reports as wrong."""

    problems: tuple


def escape(payload):
    """``payload`` as sent on the wire, each CR, XON, XOFF and ``^`` escaped."""
    out = bytearray()
    for byte in payload:
        if byte == 0x0D:
            out += b"^M"
        elif byte == 0x11:
            out += b"^Q"
        elif byte == 0x13:
            out += b"^S"
        elif byte == ESCAPE:
            out += b"^^"
        else:
            out.append(byte)
    return bytes(out)


def model_from_firmware(text):
    """(name, buttons, device type) guessed from a ``Firmware version M.mm`` line."""
    found = re.search(r"Firmware version\s+(\d+\.\d+)", text)
    return FIRMWARE.get(found.group(1), UNKNOWN_MODEL) if found else UNKNOWN_MODEL


def keys_mask(b1, b2):
    """``K`` bytes to buttons: b2 bits 0-3 -> 0-3, 3003 L/R (b2 bits 4, 5) -> 0, 1,
    b1 bits 0-2 -> 4-6, the 2003 pick (b1 bit 4) -> 7; the rezero bits are not buttons."""
    return (b2 & 0x0F) | ((b2 >> 4) & 0x03) | ((b1 & 0x07) << 4) | ((b1 & 0x10) << 3)


def advanced_keys_mask(b1, b2):
    """``.`` bytes to buttons 0-11: b2 bits 0-5 -> 0-5, b2 bit 7 -> 6, b1 bits 0-4 -> 7-11."""
    return (b2 & 0x3F) | ((b2 & 0x80) >> 1) | ((b1 & 0x1F) << 7)


def _signed16(hi, lo):
    value = (hi << 8) | lo
    return value - 0x10000 if value & 0x8000 else value


def _fault(payload):
    letters = payload.decode("latin-1")
    if len(payload) == 2 and not all(c in ERRORS_2003 for c in letters):
        mask = (payload[0] << 8) | payload[1]
        problems = [text for bit, text in ERRORS_4000.items() if mask & bit]
        problems += [f"unknown error bit 0x{bit:04x}" for bit in _bits(mask) if bit not in ERRORS_4000]
        return Fault(tuple(problems))
    return Fault(tuple(ERRORS_2003.get(c, f"unknown error code {c!r}") for c in letters))


def _bits(mask):
    return [1 << i for i in range(16) if mask & (1 << i)]


class SpaceballParser:
    """Turns a Spaceball byte stream into packets; ``feed`` never raises on bad bytes.

    ``feed`` returns the decoded packets in order, with a :class:`ProtocolError` in place
    of each packet that was malformed (its message says what and at which byte offset).
    """

    def __init__(self, source=None):
        self.source = source
        self._packet = bytearray()
        self._start = 0
        self._offset = 0
        self._escaped = False
        self._overlong = False

    def feed(self, data):
        results = []
        for byte in data:
            offset = self._offset
            self._offset += 1
            if self._overlong:
                if byte == CR:
                    self._overlong = False
                continue
            if not self._packet and not self._escaped:
                if byte in NOISE or byte == CR:
                    continue
                self._start = offset
            if byte == CR:
                if self._escaped:
                    results.append(self._error("CR right after ^: packet discarded"))
                else:
                    results.append(self._decode(bytes(self._packet)))
                self._reset()
            elif self._escaped:
                self._escaped = False
                self._packet.append(ESCAPED.get(byte, byte))
            elif byte == ESCAPE:
                self._escaped = True
            elif byte in (0x11, 0x13):
                continue
            else:
                self._packet.append(byte)
            if len(self._packet) > MAX_PACKET:
                results.append(self._error(f"packet longer than {MAX_PACKET} bytes: dropped up to the next CR"))
                self._reset()
                self._overlong = True
        return results

    def _reset(self):
        self._packet.clear()
        self._escaped = False

    def _error(self, message):
        return ProtocolError(message, self.source, self._start)

    def _decode(self, packet):
        kind, payload = chr(packet[0]), packet[1:]
        if kind == "D":
            if len(payload) != 14:
                return self._error(f"D packet with {len(payload)} bytes after unescaping, expected 14")
            axes = tuple(_signed16(payload[i], payload[i + 1]) for i in range(2, 14, 2))
            return Motion((payload[0] << 8) | payload[1], axes)
        if kind in "K.":
            if len(payload) != 2:
                return self._error(f"{kind} packet with {len(payload)} bytes, expected 2")
            b1, b2 = payload
            if kind == "K":
                return Keys(keys_mask(b1, b2), advanced=False)
            return Keys(advanced_keys_mask(b1, b2), advanced=True, right_handed=bool(b1 & 0x20))
        if kind == "@":
            return Announcement(packet.decode("latin-1"))
        if kind == "E":
            return _fault(payload)
        if packet[0] in REPLIES:
            return Reply(kind, payload)
        return self._error(f"unknown packet type 0x{packet[0]:02x}")
