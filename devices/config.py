"""The device daemon's TOML configuration: daemon settings and per-device pipeline settings.

The defaults ship in this package (``defaults.toml``, read once with importlib.resources); a
settings file such as a copy of ``configs/devices.toml`` overrides them. ``[defaults]`` applies to
every device, ``[devices.<kind>]`` (spaceball, magellan, spacemouse, trackball, or a third-party
plugin's name) to one kind, ``[devices."<device-id>"]`` to one device; later ones override earlier
ones key by key, and whatever the file says overrides the package's defaults. Any mistake is a
:class:`ConfigError` naming the file, the line and the key.
"""

import dataclasses
import functools
import re
import tomllib
from dataclasses import dataclass
from importlib.resources import files

from .pipeline import ACTIONS
from .serial_probe import parse_serial_spec
from trackcore.errors import FormatError, TrackError
from trackcore.input import AXES

DEFAULTS = files(__package__) / "defaults.toml"


class ConfigError(FormatError):
    """An invalid devices.toml; the daemon keeps its previous configuration."""


@dataclass(frozen=True)
class DeviceSettings:
    """The pipeline settings of one device, in device units; ``full_scale`` None keeps the device's own."""

    dead_zone: tuple
    sensitivity: float
    axis_sensitivity: tuple
    axis_map: tuple
    invert: tuple
    dominant_axis: bool
    button_map: dict
    button_actions: dict
    repeat_interval_ms: int
    full_scale: tuple | None = None


@dataclass(frozen=True)
class DaemonSettings:
    """How the daemon finds devices and whom it serves; device plugins get it as their ``config``
    (a :class:`trackcore.device.DeviceConfig`)."""

    serial: tuple
    trackball: tuple
    hid: bool
    hid_ids: tuple
    led: bool
    scan_interval: float
    startup_delay: float
    spaceball_reply: float
    magellan_reply: float
    spnav_socket: str
    bus: bool


@dataclass(frozen=True)
class Layer:
    """The device settings one file gives: ``[defaults]`` and ``[devices.*]`` tables, validated."""

    defaults: dict
    devices: dict


@dataclass(frozen=True)
class Config:
    """The daemon's settings and the layers of device settings, the package's first."""

    daemon: DaemonSettings
    layers: tuple
    path: str | None = None

    def settings_for(self, device_id, kind):
        """The DeviceSettings of one device: in each layer its defaults, then its kind, then its id."""
        merged = {}
        for layer in self.layers:
            merged.update(layer.defaults)
            merged.update(layer.devices.get(kind, {}))
            merged.update(layer.devices.get(device_id, {}))
        return DeviceSettings(**merged)

    def with_daemon(self, **changes):
        """The same configuration with some daemon settings changed (the command line's)."""
        return dataclasses.replace(self, daemon=dataclasses.replace(self.daemon, **changes))


_NOTHING = Config(None, ())  # what the package's defaults are read over

DEVICE_KEYS = {f.name for f in dataclasses.fields(DeviceSettings)}
DAEMON_KEYS = {f.name for f in dataclasses.fields(DaemonSettings)}


def load(path):
    """Read and validate ``path``, over the package's defaults."""
    try:
        with open(path, "rb") as file:
            raw_bytes = file.read()
    except OSError as error:
        raise ConfigError(f"cannot read: {error.strerror}", path) from None
    return parse_text(raw_bytes.decode("utf-8", errors="replace"), path)


def parse_text(text, path=None, base=None):
    """Validate a TOML text over ``base`` (default: the package's defaults)."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        found = re.search(r"line (\d+)", str(error))
        raise ConfigError(f"not valid TOML: {error}", path, int(found.group(1)) if found else None) from None
    return parse(data, path, text, base)


@functools.cache
def builtin():
    """The package's defaults (``defaults.toml``), read once."""
    return parse_text(DEFAULTS.read_text(encoding="utf-8"), f"{__package__}/defaults.toml", base=_NOTHING)


def daemon_settings(config):
    """A plugin's ``config`` as given, or the package's default daemon settings for None."""
    return builtin().daemon if config is None else config


def parse(data, path=None, text="", base=None):
    """Validate an already decoded TOML document, over ``base`` (default: the package's defaults)."""
    base = builtin() if base is None else base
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
    settings = dataclasses.replace(base.daemon, **daemon) if base.daemon else DaemonSettings(**daemon)
    return Config(settings, (*base.layers, Layer(defaults, devices)), None if path is None else str(path))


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
    return values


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
