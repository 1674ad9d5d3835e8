"""Bus settings: flags over environment (``TRACK_BUS_*``) over a settings file over the package's defaults.

The defaults are ``trackcore/data/bus.toml``; a settings file (``--config`` or ``TRACK_BUS_CONFIG``,
for example a copy of ``configs/bus.toml``) overrides them setting by setting. Every setting has a variable:
``TRACK_BUS_PUB``, ``TRACK_BUS_SUB`` for the endpoints, ``TRACK_BUS_SERVER_SECRET``,
``TRACK_BUS_AUTHORIZED``, ``TRACK_BUS_SERVER_PUBLIC``, ``TRACK_BUS_CLIENT_SECRET`` for keys.
"""

import ipaddress
import os
from dataclasses import dataclass, replace
from importlib.resources import files
from pathlib import Path

from trackcore.errors import ParameterError
from trackcore.params import read_values

DEFAULTS = files("trackcore.data") / "bus.toml"


@dataclass(frozen=True)
class Keys:
    """CURVE key files (made by `track keys`); empty strings where none is set."""

    server_secret: str = ""
    authorized: str = ""
    server_public: str = ""
    client_secret: str = ""


@dataclass(frozen=True)
class Cache:
    """Bounds of the broker's last-value cache, and how long it keeps a silent publisher's entries."""

    max_entries: int
    max_bytes: int
    expire_after: float


@dataclass(frozen=True)
class BusConfig:
    """Where the broker's two sockets are, queue depths, the broker's cache, and keys."""

    pub: str
    sub: str
    broker_hwm: int
    publisher_hwm: int
    deep_hwm: int
    keys: Keys
    cache: Cache


def load(pub=None, sub=None, path=None):
    """The bus settings in force, with ``pub``/``sub`` flags (None: not given) on top."""
    table = read_values(DEFAULTS)
    path = path or os.environ.get("TRACK_BUS_CONFIG")
    path = Path(path) if path else None
    if path is not None:
        if not path.is_file():
            raise ParameterError(f"{path}: no such bus settings file")
        for section, values in read_values(path).items():
            if section not in table or not isinstance(values, dict):
                raise ParameterError(f"{path}: unknown section [{section}]")
            for key, value in values.items():
                if key not in table[section] or not _fits(value, table[section][key]):
                    raise ParameterError(f"{path}: bad setting {section}.{key} = {value!r}")
                table[section][key] = value
    for section in ("endpoints", "security"):
        for key in table[section]:
            table[section][key] = os.environ.get(f"TRACK_BUS_{key.upper()}", table[section][key])
    base = path.parent if path is not None else Path.cwd()
    keys = {k: _resolve(v, base) for k, v in table["security"].items()}
    config = BusConfig(**table["endpoints"], **table["queues"], keys=Keys(**keys), cache=Cache(**table["cache"]))
    config = replace(config, pub=pub or config.pub, sub=sub or config.sub)
    for role, endpoint in (("publishers' endpoint", config.pub), ("subscribers' endpoint", config.sub)):
        _check_endpoint(role, endpoint)
    return config


def _check_endpoint(role, endpoint):
    """Refuse what libzmq would misread (it takes tcp port 99999 as 34463) or cannot use."""
    scheme, _, rest = endpoint.partition("://")
    if scheme in ("ipc", "inproc") and rest:
        return
    host, _, port = rest.rpartition(":")
    if scheme == "tcp" and host and (port == "*" or (port.isdigit() and int(port) <= 65535)):
        return
    raise ParameterError(f"{role} {endpoint!r}: expected tcp://HOST:PORT (PORT 0 to 65535 or *), "
                         "ipc://PATH or inproc://NAME")


def _fits(value, default):
    """A setting of the default's type (an integer where a number is expected), and numbers above zero."""
    if isinstance(default, float):
        return type(value) in (int, float) and value > 0 and value != float("inf")
    if isinstance(default, int):
        return type(value) is int and value > 0
    return type(value) is type(default)


def _resolve(value, base):
    return str(base / value) if value and not os.path.isabs(value) else value


def is_local(endpoint):
    """True for ``ipc://``, ``inproc://`` and TCP on a loopback address; False for anything else."""
    scheme, _, rest = endpoint.partition("://")
    if scheme in ("ipc", "inproc"):
        return True
    if scheme != "tcp":
        return False
    host = rest.rpartition(":")[0].strip("[]")
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False
