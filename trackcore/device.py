"""The device protocol: what every input-device plugin provides, built-in or third-party, the same way.

A device class, registered through the ``trackcore_devices`` hook, has a ``name`` and two class methods:

- ``probe(config) -> list[DeviceSpec]``: what is connected now. The daemon calls it at every hotplug
  scan (twice a second), so it is quick and never waits for a device to answer;
- ``open(spec, config) -> Device``: the device found by ``probe``, opened and its handshake done, or a
  :class:`~trackcore.errors.DeviceError` saying why not.

``config`` is the daemon's settings (:class:`DeviceConfig`), or None for the plugin's defaults. The
daemon runs every open device's events through the configured pipeline (dead zone, axis map, invert,
sensitivity, dominant axis) and publishes them on ``input/<device id>``.
"""

from dataclasses import dataclass, field
from typing import Any, Protocol

from trackcore.input import InputEvent


@dataclass(frozen=True)
class DeviceSpec:
    """One device that ``probe`` found: the plugin that opens it, where it is, what is known beforehand.

    ``details`` is the plugin's own (hidapi's entry, the serial protocol named); the daemon never reads it.
    """

    kind: str
    path: str
    name: str = ""
    device_id: str | None = None
    details: Any = field(default=None, compare=False)

    @property
    def key(self) -> tuple[str, str]:
        """What tells devices apart across scans: the plugin and the path."""
        return (self.kind, self.path)


@dataclass
class Identity:
    """What an open device is: its id (the ``input/<id>`` topic), path, name, and what spacenavd clients ask."""

    device_id: str
    path: str
    name: str
    buttons: int = 0
    devtype: int = 0
    usbid: tuple[int, int] = (0, 0)


class DeviceConfig(Protocol):
    """The daemon's settings (``[daemon]`` of devices.toml) as a plugin sees them while probing and opening.

    Built-in plugins read further settings of their own from the same object.
    """

    serial: tuple[str, ...]
    """Serial ports the user named, ``PORT[:protocol]`` (serial ports are never guessed)."""
    trackball: tuple[str, ...]
    """Pointer devices to emulate a 6-DOF device with (``evdev:/dev/input/eventN``)."""
    hid: bool
    """Whether USB and Bluetooth HID devices are to be opened."""
    hid_ids: tuple[tuple[int, int], ...]
    """Extra (vendor, product) USB ids to accept."""
    led: bool
    """Whether to light a device's LED while it is open."""


class Device(Protocol):
    """An open device. A device with a file descriptor also has ``fileno()``: the daemon's select waits
    on it and reads it when it is ready; any other is read by a thread of its own."""

    name: str
    """The plugin's name: its ``[devices.<name>]`` settings apply."""
    identity: Identity
    full_scale: tuple[float, ...]
    """The device units, per axis, that map to 1.0 (optional; default 1.0)."""

    def read(self, timeout: float = 0.0) -> list[InputEvent]:
        """The events that arrived within ``timeout`` seconds; DeviceError when the device is gone."""

    def close(self) -> None:
        """Let go of the device."""


class DeviceClass(Protocol):
    """A device plugin, as the ``trackcore_devices`` hook returns it."""

    name: str

    def probe(self, config: DeviceConfig | None) -> list[DeviceSpec]:
        """The devices of this kind connected now."""

    def open(self, spec: DeviceSpec, config: DeviceConfig | None) -> Device:
        """Open ``spec`` (found by :meth:`probe`), or raise DeviceError."""


@dataclass(frozen=True)
class DaemonOptions:
    """What ``track devices`` asks of the device daemon: its flags, typed.

    ``bus`` and ``hid`` False turn off what the configuration file may have on; ``output`` is "" (events
    are not printed), "text" or "json".
    """

    config: str | None = None
    serial: tuple[str, ...] = ()
    trackball: tuple[str, ...] = ()
    spnav_socket: str | None = None
    pub: str | None = None
    bus: bool = True
    hid: bool = True
    output: str = ""
    list_only: bool = False
    quiet: bool = False
