"""Serial Spaceball 2003/3003/4000 FLX plugin: 9600 8N1 XON/XOFF, reset handshake, model detection."""

import logging

from .base import DeviceError, SerialDevice
from .config import daemon_settings
from .magellan import Magellan
from .serial_port import SerialLink
from .serial_probe import present_ports, serial_device_id
from . import spaceball_protocol as proto
from trackcore.device import Identity
from trackcore.plugins import hookimpl

log = logging.getLogger(__name__)


class Spaceball(SerialDevice):
    """Serial Spaceball 1003/2003/3003/4000 FLX (9600 8N1 XON/XOFF).

    The host waits ``startup_delay`` (some units need about a second after open), sends
    ``@RESET`` and listens up to ``spaceball_reply`` seconds for the ``@1``/``@2`` lines; an ``@1``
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
    def probe(cls, config):
        """The configured serial ports that exist and say ``:spaceball`` or no protocol."""
        return present_ports(cls.name, daemon_settings(config), ("spaceball", None), "Spaceball or Magellan")

    @classmethod
    def open(cls, spec, config):
        """Open the port and run the reset handshake; a port with no protocol named that no Spaceball
        answers is tried as a Magellan (spacenavd's order). DeviceError when neither answers."""
        config = daemon_settings(config)
        link = SerialLink(spec.path, stopbits=1, xonxoff=True)
        try:
            try:
                return cls.handshake(link, config)
            except DeviceError as spaceball_error:
                if spec.details == "spaceball":
                    raise
                try:
                    return Magellan.handshake(link, config)
                except DeviceError:
                    raise DeviceError(
                        f"{spec.path}: neither a Spaceball nor a Magellan answered ({spaceball_error})") from None
        except DeviceError:
            link.close()
            raise

    @classmethod
    def handshake(cls, link, config):
        """Wait ``startup_delay``, send @RESET, listen ``spaceball_reply`` s for @1/@2, start the device."""
        parser = proto.SpaceballParser(source=link.path)
        lines = []

        def listen(chunk):
            lines.extend(p.text for p in parser.feed(chunk) if isinstance(p, proto.Announcement))
            return any(t.startswith("@1") for t in lines) and any(t.startswith("@2") for t in lines)

        link.read_for(config.startup_delay, listen)
        link.write(proto.RESET)
        link.read_for(config.spaceball_reply, listen)
        if not any(text.startswith("@1") for text in lines):
            raise DeviceError(f"{link.path}: no Spaceball answered @RESET within {config.spaceball_reply:g} s")
        link.write(proto.START)
        name, buttons, devtype = proto.model_from_firmware("\n".join(lines))
        identity = Identity(serial_device_id(cls.name, link.path), link.path, name, buttons, devtype)
        log.info("%s: %s (%d buttons)", link.path, name, buttons)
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
