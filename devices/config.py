"""The device daemon's TOML configuration: daemon settings and per-device pipeline settings.

``[defaults]`` applies to every device, ``[devices.<kind>]`` (spaceball, magellan,
spacemouse, trackball) to one kind, ``[devices."<device-id>"]`` to one device; later
ones override earlier ones key by key. Any mistake is a :class:`ConfigError` naming
the file, the line and the key.
"""

import dataclasses
import re
import tomllib
from dataclasses import dataclass, field

from .pipeline import ACTIONS
from .serial_probe import parse_serial_spec
from trackcore.errors import FormatError, TrackError
from trackcore.input import AXES


class ConfigError(FormatError):
    """An invalid devices.toml; the daemon keeps its previous configuration."""


@dataclass(frozen=True)
class DeviceSettings:
    """The pipeline settings of one device (device units; spacenavd's defaults)."""

    dead_zone: tuple = (2.0,) * 6
    sensitivity: float = 1.0
    axis_sensitivity: tuple = (1.0,) * 6
    axis_map: tuple = (0, 1, 2, 3, 4, 5)
    invert: tuple = (False,) * 6
    dominant_axis: bool = False
    button_map: dict = field(default_factory=dict)
    button_actions: dict = field(default_factory=dict)
    repeat_interval_ms: int = 0
    full_scale: tuple | None = None


@dataclass(frozen=True)
class DaemonSettings:
    """How the daemon finds devices and whom it serves."""

    serial: tuple = ()
    trackball: tuple = ()
    hid: bool = True
    hid_ids: tuple = ()
    led: bool = True
    scan_interval: float = 0.5
    startup_delay: float = 1.0
    spnav_socket: str = ""
    bus: bool = True


@dataclass(frozen=True)
class Config:
    daemon: DaemonSettings = DaemonSettings()
    defaults: dict = field(default_factory=dict)
    devices: dict = field(default_factory=dict)
    path: str | None = None

    def settings_for(self, device_id, kind):
        """The DeviceSettings of one device: defaults, then its kind, then its id."""
        merged = {**self.defaults, **self.devices.get(kind, {}), **self.devices.get(device_id, {})}
        return DeviceSettings(**merged)


DEVICE_KEYS = {f.name for f in dataclasses.fields(DeviceSettings)}
DAEMON_KEYS = {f.name for f in dataclasses.fields(DaemonSettings)}


def load(path):
    """Read and validate ``path``."""
    try:
        with open(path, "rb") as file:
            raw_bytes = file.read()
    except OSError as error:
        raise ConfigError(f"cannot read: {error.strerror}", path) from None
    text = raw_bytes.decode("utf-8", errors="replace")
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        found = re.search(r"line (\d+)", str(error))
        raise ConfigError(f"not valid TOML: {error}", path, int(found.group(1)) if found else None) from None
    return parse(data, path, text)


def parse(data, path=None, text=""):
    """Validate an already decoded TOML document."""
    checker = _Checker(path, text)
    unknown = set(data) - {"daemon", "defaults", "devices"}
    if unknown:
        checker.fail(f"unknown section [{sorted(unknown)[0]}]; expected daemon, defaults or devices", sorted(unknown)[0])
    daemon = _daemon(checker, checker.table(data, "daemon"))
    defaults = _device(checker, checker.table(data, "defaults"), "defaults")
    devices = {
        name: _device(checker, checker.table({name: table}, name, f"devices.{name}"), f"devices.{name}")
        for name, table in checker.table(data, "devices").items()
    }
    return Config(daemon, defaults, devices, None if path is None else str(path))


class _Checker:
    def __init__(self, path, text):
        self.path = path
        self.lines = text.splitlines()

    def line_of(self, key):
        pattern = re.compile(rf'^\s*"?{re.escape(key.split(".")[-1])}"?\s*=|^\s*\[.*{re.escape(key)}"?\]')
        for number, line in enumerate(self.lines, 1):
            if pattern.search(line):
                return number
        return None

    def fail(self, message, key):
        raise ConfigError(message, self.path, self.line_of(key))

    def table(self, data, key, where=None):
        value = data.get(key, {})
        if not isinstance(value, dict):
            self.fail(f"{where or key} must be a table", key)
        return value


def _daemon(checker, table):
    for key in table:
        if key not in DAEMON_KEYS:
            checker.fail(f"daemon.{key}: unknown setting; known: {', '.join(sorted(DAEMON_KEYS))}", key)
    values = {}
    for key, value in table.items():
        where = f"daemon.{key}"
        if key in ("serial", "trackball", "hid_ids"):
            if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
                checker.fail(f"{where} must be a list of strings", key)
            if key == "serial":
                for text in value:
                    _serial(checker, text, key)
            values[key] = tuple(_usb_id(checker, v, key) for v in value) if key == "hid_ids" else tuple(value)
        elif key in ("hid", "led", "bus"):
            values[key] = _bool(checker, value, where, key)
        elif key == "spnav_socket":
            if not isinstance(value, str):
                checker.fail(f"{where} must be a path (\"\" turns the server off)", key)
            values[key] = value
        else:
            values[key] = _number(checker, value, where, key, low=0.0)
    return DaemonSettings(**values)


def _device(checker, table, section):
    values = {}
    for key, value in table.items():
        where = f"{section}.{key}"
        if key not in DEVICE_KEYS:
            checker.fail(f"{where}: unknown setting; known: {', '.join(sorted(DEVICE_KEYS))}", key)
        if key in ("dead_zone", "axis_sensitivity", "full_scale"):
            low = 1e-9 if key == "full_scale" else (0.0 if key == "dead_zone" else None)
            if isinstance(value, (int, float)) and not isinstance(value, bool):
                value = [value] * 6
            values[key] = tuple(_number(checker, v, where, key, low) for v in _six(checker, value, where, key))
        elif key == "sensitivity":
            values[key] = _number(checker, value, where, key)
        elif key == "repeat_interval_ms":
            values[key] = int(_number(checker, value, where, key, low=0.0))
        elif key == "dominant_axis":
            values[key] = _bool(checker, value, where, key)
        elif key == "axis_map":
            values[key] = tuple(_axis(checker, v, where, key) for v in _six(checker, value, where, key))
        elif key == "invert":
            values[key] = _invert(checker, value, where, key)
        elif key == "button_map":
            values[key] = {_button(checker, k, where, key): _button(checker, v, where, key) for k, v in _items(checker, value, where, key)}
        elif key == "button_actions":
            values[key] = {_button(checker, k, where, key): _action(checker, v, where, key) for k, v in _items(checker, value, where, key)}
    return values


def _six(checker, value, where, key):
    if not isinstance(value, list) or len(value) != 6:
        checker.fail(f"{where} must be one number or a list of 6 (tx ty tz rx ry rz)", key)
    return value


def _number(checker, value, where, key, low=None):
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        checker.fail(f"{where} must be a number, not {value!r}", key)
    if low is not None and value < low:
        checker.fail(f"{where} must be at least {low:g}, not {value!r}", key)
    return float(value)


def _bool(checker, value, where, key):
    if not isinstance(value, bool):
        checker.fail(f"{where} must be true or false, not {value!r}", key)
    return value


def _axis(checker, value, where, key):
    if value in AXES:
        return AXES.index(value)
    if value == "none":
        return -1
    if isinstance(value, int) and not isinstance(value, bool) and -1 <= value <= 5:
        return value
    checker.fail(f"{where}: {value!r} is not an axis (0-5, -1, {', '.join(AXES)} or none)", key)


def _invert(checker, value, where, key):
    if isinstance(value, list) and all(v in AXES for v in value):
        return tuple(axis in value for axis in AXES)
    if isinstance(value, list) and len(value) == 6 and all(isinstance(v, bool) for v in value):
        return tuple(value)
    checker.fail(f"{where} must list axis names (e.g. [\"ty\", \"rz\"]) or 6 booleans", key)


def _items(checker, value, where, key):
    if not isinstance(value, dict):
        checker.fail(f"{where} must be a table like {{ \"0\" = 1 }}", key)
    return value.items()


def _button(checker, value, where, key):
    try:
        number = int(value)
    except (TypeError, ValueError):
        number = -1
    if isinstance(value, bool) or not 0 <= number < 64:
        checker.fail(f"{where}: {value!r} is not a button number (0-63)", key)
    return number


def _action(checker, value, where, key):
    if value not in ACTIONS:
        checker.fail(f"{where}: unknown action {value!r}; known: {', '.join(ACTIONS)}", key)
    return value


def _serial(checker, text, key):
    try:
        parse_serial_spec(text)
    except TrackError as error:
        checker.fail(f"daemon.{key}: {error}", key)


def _usb_id(checker, value, key):
    found = re.fullmatch(r"([0-9a-fA-F]{4}):([0-9a-fA-F]{4})", value)
    if not found:
        checker.fail(f"daemon.{key}: {value!r} is not a USB id like 256f:c62e", key)
    return (int(found.group(1), 16), int(found.group(2), 16))
