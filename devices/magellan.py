"""Serial Magellan / SpaceMouse plugin: 9600 8N2 RTS/CTS, ``vQ`` probe, ``m3`` and ``c3B`` start-up."""

import logging

from .base import DeviceError, Identity, SerialDevice
from .serial_port import SerialLink
from .spaceball import serial_device_id
from . import magellan_protocol as proto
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
    def probe(cls):
        """Serial ports cannot be enumerated safely; Magellans are named in the configuration."""
        return []

    @classmethod
    def open(cls, spec, *, reply_timeout=0.25, link=None):
        """Open ``spec``, ask for the version and start the device, or raise DeviceError."""
        owned = link is None
        if owned:
            link = SerialLink(spec, stopbits=2, rtscts=True)
        else:
            link.configure(stopbits=2, xonxoff=False, rtscts=True)
        parser = proto.MagellanParser(source=spec)
        versions = []

        def listen(chunk):
            versions.extend(p.text for p in parser.feed(chunk) if isinstance(p, proto.Version))
            return bool(versions)

        try:
            link.write(proto.QUERY_VERSION)
            link.read_for(reply_timeout, listen)
            if not versions:
                raise DeviceError(f"{spec}: no Magellan answered vQ within {reply_timeout:g} s")
            for command in proto.START:
                link.write(command)
        except DeviceError:
            if owned:
                link.close()
            raise
        name, buttons, devtype = proto.model_from_version(versions[0])
        identity = Identity(serial_device_id(cls.name, spec), spec, name, buttons, devtype)
        log.info("%s: %s (%d buttons): %s", spec, name, buttons, versions[0])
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
