"""Which protocol speaks on a serial port: Spaceball first, then Magellan, as spacenavd tries them."""

from dataclasses import dataclass

from .base import DeviceError
from .magellan import Magellan
from .serial_port import SerialLink
from .spaceball import Spaceball

PROTOCOLS = ("spaceball", "magellan")


@dataclass(frozen=True)
class SerialTiming:
    """How long the handshakes wait: the defaults are spacenavd's."""

    startup_delay: float = 1.0
    spaceball_reply: float = 2.0
    magellan_reply: float = 0.25


def parse_serial_spec(text):
    """``PORT[:spaceball|magellan]`` -> (port, protocol or None)."""
    port, sep, protocol = text.rpartition(":")
    if sep and protocol in PROTOCOLS:
        return port, protocol
    if sep and protocol and "/" not in protocol:
        raise DeviceError(f"serial port {text!r}: unknown protocol {protocol!r}; use spaceball or magellan")
    return text, None


def open_serial(port, protocol=None, timing=SerialTiming()):
    """Open the device on ``port`` with ``protocol``, or find which one answers."""
    if protocol == "magellan":
        return Magellan.open(port, reply_timeout=timing.magellan_reply)
    link = SerialLink(port, stopbits=1, xonxoff=True)
    try:
        return Spaceball.open(
            port, startup_delay=timing.startup_delay, reply_timeout=timing.spaceball_reply, link=link
        )
    except DeviceError as spaceball_error:
        if protocol == "spaceball":
            link.close()
            raise
        try:
            return Magellan.open(port, reply_timeout=timing.magellan_reply, link=link)
        except DeviceError:
            link.close()
            raise DeviceError(f"{port}: neither a Spaceball nor a Magellan answered ({spaceball_error})") from None
