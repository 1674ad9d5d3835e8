"""The serial Magellan / SpaceMouse protocol: even-parity nibble characters, CR-ended lines.

Pure bytes in, packets out. Every nibble character is validated against the encoding
table (a packet with one bad character is rejected whole, as the kernel does); ``d``
packets come in the 24-nibble form or the compressed 12 + 2 checksum form; ``k`` has 3
or 4 nibbles; echoes of host commands are replies.
"""

from dataclasses import dataclass

from .base import ProtocolError, Reply

CR = 0x0D
MAX_LINE = 128
NIBBLES = bytes(0x30 | v if bin(v).count("1") % 2 == 0 else 0x40 | v for v in range(16))
NOISE = frozenset((0x00, 0x0A, 0x11, 0x13))
ECHOES = frozenset(b"mcnqpzb")

QUERY_VERSION = b"vQ\r"
#: 3D mode with translation and rotation, no dominant axis; then extended keys on, compress off.
START = (b"m3\r", b"c3B\r")

#: Version text -> (name, buttons, spacenavd device type).
MODELS = (
    ("MAGELLAN", ("Magellan SpaceMouse", 11, 0x103)),
    ("SPACEBALL", ("Spaceball 5000", 12, 0x104)),
    ("CadMan", ("CadMan", 4, 0x105)),
)
UNKNOWN_MODEL = ("Magellan SpaceMouse", 8, 0x103)


@dataclass(frozen=True)
class Motion:
    """A ``d`` packet: X Y Z A B C as the device sends them (no sign changes)."""

    axes: tuple


@dataclass(frozen=True)
class Keys:
    """A ``k`` packet as a 0-based button mask: 0-7 keys 1-8, 8 ``*``, 9 ``+``, 10 ``-``."""

    mask: int


@dataclass(frozen=True)
class Version:
    text: str


@dataclass(frozen=True)
class Fault:
    problem: str


def encode_nibble(value):
    return NIBBLES[value & 0x0F]


def encode_axes(axes):
    """The 24 characters of a ``d`` packet for six axis values."""
    out = bytearray()
    for value in axes:
        word = (value + 0x8000) & 0xFFFF
        out += bytes(encode_nibble(word >> shift) for shift in (12, 8, 4, 0))
    return bytes(out)


def model_from_version(text):
    """(name, buttons, device type) guessed from the ``v`` reply."""
    for marker, model in MODELS:
        if marker in text:
            return model
    return UNKNOWN_MODEL


class MagellanParser:
    """Turns a Magellan byte stream into packets; ``feed`` never raises on bad bytes.

    A malformed packet appears as a :class:`ProtocolError` in the returned list, naming
    the character and the byte offset in the stream.
    """

    def __init__(self, source=None):
        self.source = source
        self._line = bytearray()
        self._start = 0
        self._offset = 0
        self._overlong = False

    def feed(self, data):
        results = []
        for byte in data:
            offset = self._offset
            self._offset += 1
            if byte == CR:
                if self._line and not self._overlong:
                    results.append(self._decode(bytes(self._line)))
                self._line.clear()
                self._overlong = False
            elif self._overlong:
                continue
            elif not self._line and byte in NOISE:
                continue
            else:
                if not self._line:
                    self._start = offset
                self._line.append(byte)
                if len(self._line) > MAX_LINE:
                    results.append(self._error(f"line longer than {MAX_LINE} bytes: dropped up to the next CR"))
                    self._overlong = True
        return results

    def _error(self, message, at=0):
        return ProtocolError(message, self.source, self._start + at)

    def _nibbles(self, payload):
        for index, char in enumerate(payload):
            if NIBBLES[char & 0x0F] != char:
                shown = chr(char) if 32 <= char < 127 else f"0x{char:02x}"
                return self._error(f"{chr(self._line[0])} packet: invalid nibble character {shown!r}", index + 1)
        return [char & 0x0F for char in payload]

    def _decode(self, line):
        kind, payload = chr(line[0]), line[1:]
        if kind == "d":
            if len(payload) == 24:
                nibbles = self._nibbles(payload)
                if isinstance(nibbles, ProtocolError):
                    return nibbles
                words = [
                    (n[0] << 12 | n[1] << 8 | n[2] << 4 | n[3]) - 0x8000
                    for n in (nibbles[i:i + 4] for i in range(0, 24, 4))
                ]
                return Motion(tuple(words))
            if len(payload) == 14:
                return self._compressed(payload)
            return self._error(f"d packet with {len(payload)} characters, expected 24 (or 14 compressed)")
        if kind == "k":
            if len(payload) not in (3, 4):
                return self._error(f"k packet with {len(payload)} characters, expected 3 or 4")
            nibbles = self._nibbles(payload)
            if isinstance(nibbles, ProtocolError):
                return nibbles
            return Keys(sum(n << (4 * i) for i, n in enumerate(nibbles)))
        if kind == "v":
            return Version(line.decode("latin-1").strip())
        if kind == "e":
            return Fault(_fault_text(payload))
        if line[0] in ECHOES:
            return Reply(kind, payload)
        return self._error(f"unknown packet type 0x{line[0]:02x}")

    def _compressed(self, payload):
        values = [c & 0x3F for c in payload]
        checksum = (values[12] << 6) | values[13]
        if checksum != sum(payload[:12]) & 0xFFF:
            return self._error("compressed d packet: checksum mismatch")
        return Motion(tuple(values[i] * 64 + values[i + 1] - 2048 for i in range(0, 12, 2)))


def _fault_text(payload):
    """``e`` packets: code 1 is an illegal command (two characters follow), 2 a framing error.

    The code is read both raw and nibble-coded (``A`` = 1, ``B`` = 2); spacenavd only
    compares it raw.
    """
    code = payload[0] & 0x0F if payload and payload[0] in (1, 2, ord("A"), ord("B")) else None
    if code == 1:
        return f"illegal command {payload[1:3].decode('latin-1')!r}"
    if code == 2:
        return "framing error"
    return f"device error {payload.decode('latin-1')!r}"
