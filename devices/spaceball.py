"""Serial Spaceball 2003/3003/4000 FLX plugin: 9600 8N1 XON/XOFF, reset handshake, model detection."""

import logging
import os

from .base import DeviceError, Identity, SerialDevice
from .serial_port import SerialLink
from . import spaceball_protocol as proto
from trackcore.plugins import hookimpl

log = logging.getLogger(__name__)


def serial_device_id(kind, path):
    """``spaceball-ttyS0``: the kind and the port's file name."""
    return f"{kind}-{os.path.basename(path)}"


class Spaceball(SerialDevice):
    """Serial Spaceball 1003/2003/3003/4000 FLX (9600 8N1 XON/XOFF).

    The host waits ``startup_delay`` (some units need about a second after open), sends
    ``@RESET`` and listens up to ``reply_timeout`` for the ``@1``/``@2`` lines; an ``@1``
    that arrived before the reset counts too. Later ``@`` lines mean the device reset
    itself, and it is initialised again.
    """

    name = "spaceball"
    #: Device units mapped to 1.0: the ranges the Linux driver declares (translation, rotation).
    full_scale = (8000.0,) * 3 + (1600.0,) * 3

    def __init__(self, link, identity, parser):
        super().__init__(link, identity, parser)
        self.advanced = False
        self.right_handed = None

    @classmethod
    def probe(cls):
        """Serial ports cannot be enumerated safely; Spaceballs are named in the configuration."""
        return []

    @classmethod
    def open(cls, spec, *, startup_delay=1.0, reply_timeout=2.0, link=None):
        """Open ``spec`` (a port path), run the reset handshake, or raise DeviceError."""
        owned = link is None
        link = link or SerialLink(spec, stopbits=1, xonxoff=True)
        parser = proto.SpaceballParser(source=spec)
        lines = []

        def listen(chunk):
            lines.extend(p.text for p in parser.feed(chunk) if isinstance(p, proto.Announcement))
            return any(t.startswith("@1") for t in lines) and any(t.startswith("@2") for t in lines)

        try:
            link.read_for(startup_delay, listen)
            link.write(proto.RESET)
            link.read_for(reply_timeout, listen)
            if not any(text.startswith("@1") for text in lines):
                raise DeviceError(f"{spec}: no Spaceball answered @RESET within {reply_timeout:g} s")
            link.write(proto.START)
        except DeviceError:
            if owned:
                link.close()
            raise
        name, buttons, devtype = proto.model_from_firmware("\n".join(lines))
        identity = Identity(serial_device_id(cls.name, spec), spec, name, buttons, devtype)
        log.info("%s: %s (%d buttons)", spec, name, buttons)
        return cls(link, identity, parser)

    def _handle(self, packet):
        if isinstance(packet, proto.Motion):
            return self._motion(packet.axes, packet.axes)
        if isinstance(packet, proto.Keys):
            if packet.advanced:
                self._become_4000(packet.right_handed)
            elif self.advanced:
                return None
            return self._buttons(packet.mask)
        if isinstance(packet, proto.Announcement):
            self._announced(packet.text)
        elif isinstance(packet, proto.Fault):
            log.warning("%s: device reports: %s", self.identity.path, ", ".join(packet.problems))
        elif isinstance(packet, Exception):
            log.warning("%s", packet)
        return None

    def _become_4000(self, right_handed):
        self.right_handed = right_handed
        if not self.advanced:
            self.advanced = True
            name, buttons, devtype = proto.SB4000
            self.identity.name, self.identity.buttons, self.identity.devtype = name, buttons, devtype
            log.info("%s: %s (12 buttons, from its first '.' packet)", self.identity.path, name)

    def _announced(self, text):
        if text.startswith("@1"):
            log.warning("%s: the Spaceball reset itself; initialising it again", self.identity.path)
            self.link.write(proto.START)
        elif text.startswith("@2") and not self.advanced:
            name, buttons, devtype = proto.model_from_firmware(text)
            self.identity.name, self.identity.buttons, self.identity.devtype = name, buttons, devtype

@hookimpl
def trackcore_devices():
    return [Spaceball]
