"""Serial ports as the user names them (``PORT[:spaceball|magellan]``): they are never guessed."""

import os

from trackcore.device import DeviceSpec
from trackcore.errors import DeviceError

PROTOCOLS = ("spaceball", "magellan")


def parse_serial_spec(text):
    """``PORT[:spaceball|magellan]`` -> (port, protocol or None)."""
    port, sep, protocol = text.rpartition(":")
    if sep and protocol in PROTOCOLS:
        return port, protocol
    if sep and protocol and "/" not in protocol:
        raise DeviceError(f"serial port {text!r}: unknown protocol {protocol!r}; use spaceball or magellan")
    return text, None


def present_ports(kind, config, protocols, name=""):
    """Specs of ``kind`` for the configured ports that exist and name one of ``protocols`` (None: not said)."""
    found = []
    for text in config.serial:
        port, protocol = parse_serial_spec(text)
        if protocol in protocols and os.path.exists(port):
            device_id = serial_device_id(protocol, port) if protocol else None
            found.append(DeviceSpec(kind, port, name, device_id, protocol))
    return found


def serial_device_id(kind, path):
    """``spaceball-ttyS0``: the kind and the port's file name."""
    return f"{kind}-{os.path.basename(path)}"
