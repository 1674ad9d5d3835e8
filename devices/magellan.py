"""Serial Magellan / SpaceMouse plugin: 9600 8N2 RTS/CTS, ``vQ`` probe, ``m3`` and ``c3B`` start-up."""

import logging

from .base import DeviceError, SerialDevice
from .config import daemon_settings
from .serial_port import SerialLink
from .serial_probe import present_ports, serial_device_id
from . import magellan_protocol as proto
from trackcore.device import Identity
from trackcore.plugins import hookimpl

log = logging.getLogger(__name__)


def to_spaceball_frame(axes):
    """Magellan Z and C point the other way: negate them (as spacenavd does)."""
    x, y, z, a, b, c = axes
    return (x, y, -z, a, b, -c)


class Magellan(SerialDevice):
    """Serial Magellan protocol: SpaceMouse Classic/Plus/XT, serial Spaceball 5000, CadMan (9600 8N2 RTS/CTS)."""

    name = "magellan"
    #: Device units mapped to 1.0; the real range follows the device's own ``q`` sensitivity.
    full_scale = (1000.0,) * 6

    @classmethod
    def probe(cls, config):
        """The configured serial ports that exist and say ``:magellan``."""
        return present_ports(cls.name, daemon_settings(config), ("magellan",))

    @classmethod
    def open(cls, spec, config):
        """Open the port, ask for the version and start the device, or raise DeviceError."""
        link = SerialLink(spec.path, stopbits=2, rtscts=True)
        try:
            return cls.handshake(link, daemon_settings(config))
        except DeviceError:
            link.close()
            raise

    @classmethod
    def handshake(cls, link, config):
        """Switch the link to 8N2 RTS/CTS, send vQ, wait ``magellan_reply`` s for the version, start up."""
        link.configure(stopbits=2, xonxoff=False, rtscts=True)
        parser = proto.MagellanParser(source=link.path)
        versions = []

        def listen(chunk):
            versions.extend(p.text for p in parser.feed(chunk) if isinstance(p, proto.Version))
            return bool(versions)

        link.write(proto.QUERY_VERSION)
        link.read_for(config.magellan_reply, listen)
        if not versions:
            raise DeviceError(f"{link.path}: no Magellan answered vQ within {config.magellan_reply:g} s")
        for command in proto.START:
            link.write(command)
        name, buttons, devtype = proto.model_from_version(versions[0])
        identity = Identity(serial_device_id(cls.name, link.path), link.path, name, buttons, devtype)
        log.info("%s: %s (%d buttons): %s", link.path, name, buttons, versions[0])
        return cls(link, identity, parser)

    def _handle(self, packet):
        if isinstance(packet, proto.Motion):
            return self._motion(packet.axes, to_spaceball_frame(packet.axes))
        if isinstance(packet, proto.Keys):
            return self._buttons(packet.mask)
        if isinstance(packet, proto.Fault):
            log.warning("%s: device reports: %s", self.identity.path, packet.problem)
        elif isinstance(packet, Exception):
            log.warning("%s", packet)
        return None


@hookimpl
def trackcore_devices():
    return [Magellan]
