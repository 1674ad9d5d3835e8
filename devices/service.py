"""``track devices``: the daemon as a command, with its sinks (bus, printed lines) and ``--list``.

This module is the daemon's own plugin (entry point ``device_daemon``): it answers the hook
``trackcore_device_daemon``, so ``trackcore`` reaches the daemon without importing this package,
and the daemon itself knows the devices only through ``plugins.devices()``.
"""

import json
import logging
import os
import signal
import sys

from .config import builtin, load
from .serial_probe import parse_serial_spec
from trackcore import plugins
from trackcore.plugins import hookimpl

ENVIRONMENT = "TRACK_DEVICES_CONFIG"

log = logging.getLogger("devices")


@hookimpl
def trackcore_device_daemon():
    """``serve``, for ``track devices``."""
    return serve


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


def configuration(options):
    """The settings in force: the package's defaults, the settings file (``--config``, else
    ``$TRACK_DEVICES_CONFIG``), then the flags of ``options`` (a :class:`trackcore.device.DaemonOptions`)."""
    path = options.config or os.environ.get(ENVIRONMENT)
    config = load(path) if path else builtin()
    for text in options.serial:
        parse_serial_spec(text)
    changes = {"serial": (*config.daemon.serial, *options.serial),
               "trackball": (*config.daemon.trackball, *options.trackball)}
    if not options.hid:
        changes["hid"] = False
    if not options.bus:
        changes["bus"] = False
    if options.spnav_socket is not None:
        changes["spnav_socket"] = options.spnav_socket
    return config.with_daemon(**changes)


def listing(config, classes):
    """What every device plugin finds connected now, then the configured serial ports none found."""
    from .daemon import probed

    found = []
    for kind, cls in sorted(classes.items()):
        try:
            specs = probed(cls, config.daemon).values()
        except Exception as error:  # a plugin's probe failing is said, and the others are listed
            log.warning("%s: probe failed: %s: %s", kind, type(error).__name__, error)
            continue
        found += [{"device": spec.device_id, "kind": spec.kind, "path": spec.path, "name": spec.name,
                   "connected": True} for spec in specs]
    seen = {entry["path"] for entry in found}
    for text in config.daemon.serial:
        port, protocol = parse_serial_spec(text)
        if port not in seen:
            found.append({"device": None, "kind": protocol or "serial", "path": port, "name": "",
                          "connected": False})
    return found


def serve(options):
    """Run the daemon as ``options`` (a :class:`trackcore.device.DaemonOptions`) ask; the exit code."""
    from .daemon import Daemon

    logging.basicConfig(format="track devices: %(message)s", level=logging.WARNING if options.quiet else logging.INFO)
    config = configuration(options)
    classes = plugins.devices()
    if options.list_only:
        for entry in listing(config, classes):
            state = "found" if entry["connected"] else "missing"
            print(json.dumps(entry) if options.output == "json"
                  else f"{entry['kind']:<11} {entry['path']:<24} {state:<8} {entry['name']}".rstrip())
        return 0
    sinks = [printer(options.output == "json")] if options.output else []
    bus = None
    if config.daemon.bus:
        from trackcore.bus import config as bus_config
        from .bus_sink import BusSink

        bus = bus_config.load(options.pub, None)
        sinks.append(BusSink(config=bus))
    try:
        daemon = Daemon(config, sinks=sinks, classes=classes, reread=lambda: configuration(options))
    except Exception:
        for sink in sinks:
            getattr(sink, "close", lambda: None)()
        raise
    pointer = None
    if bus is not None:
        from .bus_pointer import ViewerPointer

        pointer = ViewerPointer(daemon.mailbox, bus)
    signal.signal(signal.SIGINT, lambda *_: daemon.stop())
    log.info("running %s (SIGHUP reloads %s; Ctrl-C stops)", ", ".join(sorted(classes)) or "no device plugin",
             config.path or "the settings")
    try:
        daemon.run()
    finally:
        if pointer is not None:
            pointer.close()
        for sink in sinks:
            getattr(sink, "close", lambda: None)()
    sys.stdout.flush()
    return 0
