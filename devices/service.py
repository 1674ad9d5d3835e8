"""``track devices``: the daemon as a command, with its sinks (bus, printed lines) and ``--list``."""

import dataclasses
import json
import logging
import os
import signal
import sys
from pathlib import Path

from .base import DeviceError
from .config import Config, load
from .daemon import Daemon
from .serial_probe import parse_serial_spec
from .spacemouse import SpaceMouse

DEFAULT_CONFIG = Path("configs") / "devices.toml"


def printer(as_json):
    """A sink printing one line per event on stdout."""

    def show(event):
        if as_json:
            line = json.dumps(event.message(), separators=(",", ":"))
        elif event.kind in ("added", "removed"):
            line = f"{event.device} {event.kind}: {event.info['name']} on {event.info['path']} {event.info['reason']}".rstrip()
        elif event.kind == "motion":
            line = f"{event.device} motion " + " ".join(f"{v:+.3f}" for v in event.axes)
        else:
            line = f"{event.device} buttons 0x{event.buttons:x} pressed {list(event.pressed)} released {list(event.released)}"
        print(line, flush=True)

    return show


def configuration(path):
    if path:
        return load(path), str(path)
    if DEFAULT_CONFIG.exists():
        return load(DEFAULT_CONFIG), str(DEFAULT_CONFIG)
    return Config(), None


def listing(config, serial):
    """What is connected now: HID devices found, serial ports configured (present or not)."""
    found = []
    if config.daemon.hid:
        for info in SpaceMouse.probe(extra_ids=config.daemon.hid_ids):
            path = info["path"].decode(errors="replace") if isinstance(info["path"], bytes) else info["path"]
            found.append({"device": info["device_id"], "kind": "spacemouse", "path": path,
                          "name": info.get("product_string") or ""})
    for text in (*config.daemon.serial, *serial):
        port, protocol = parse_serial_spec(text)
        found.append({"device": None, "kind": protocol or "serial", "path": port,
                      "name": "present" if os.path.exists(port) else "missing"})
    return found


def serve(options):
    """Run the daemon as asked by the ``track devices`` options; returns the exit code."""
    logging.basicConfig(format="track devices: %(message)s", level=logging.WARNING if options.quiet else logging.INFO)
    config, config_path = configuration(options.config)
    for text in options.serial:
        parse_serial_spec(text)
    if options.no_hid:
        config = dataclasses.replace(config, daemon=dataclasses.replace(config.daemon, hid=False))
    if options.list:
        for entry in listing(config, options.serial):
            print(json.dumps(entry) if options.json else f"{entry['kind']:<11} {entry['path']:<24} {entry['name']}")
        return 0
    sinks = []
    if options.print or options.json:
        sinks.append(printer(options.json))
    bus = None
    if config.daemon.bus and not options.no_bus:
        from trackcore.bus import config as bus_config
        from .bus_sink import BusSink

        bus = bus_config.load(options.pub, None)
        sinks.append(BusSink(config=bus))
    try:
        daemon = Daemon(config, serial=options.serial, trackball=options.trackball, sinks=sinks,
                        config_path=config_path, spnav_socket=options.spnav_socket)
    except DeviceError:
        for sink in sinks:
            getattr(sink, "close", lambda: None)()
        raise
    pointer = None
    if bus is not None:
        from .bus_pointer import ViewerPointer

        pointer = ViewerPointer(daemon.mailbox, bus)
    signal.signal(signal.SIGINT, lambda *_: daemon.stop())
    logging.getLogger("devices").info("running (SIGHUP reloads %s; Ctrl-C stops)", config_path or "the built-in defaults")
    try:
        daemon.run()
    finally:
        if pointer is not None:
            pointer.close()
        for sink in sinks:
            getattr(sink, "close", lambda: None)()
    sys.stdout.flush()
    return 0
