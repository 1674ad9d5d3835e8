"""`track devices`: the input-device daemon, reached through the plugin manager (trackcore never imports devices)."""

VERB = "devices"
HELP = ("run the input-device daemon: every registered device plugin (Spaceball and Magellan on serial ports, "
        "SpaceMouse over USB/Bluetooth, trackball emulation, third-party ones) publishes input/<device-id> on "
        "the bus; hotplug; SIGHUP reloads the settings")
EXAMPLE = ("track devices --config configs/devices.toml --serial /dev/ttyS0:spaceball --spnav-socket /tmp/spnav.sock "
           "--print")


def add_arguments(parser):
    parser.add_argument("--config", help="device settings (TOML) over the package's defaults "
                                         "(default: $TRACK_DEVICES_CONFIG when set; configs/devices.toml is an example)")
    parser.add_argument("--serial", action="append", default=[], metavar="PORT[:spaceball|magellan]",
                        help="a serial port with a Spaceball or a Magellan (protocol probed when not given); repeatable")
    parser.add_argument("--trackball", action="append", default=[], metavar="evdev:/dev/input/eventN",
                        help="a pointer device to emulate a 6-DOF device with (needs the evdev package); repeatable")
    parser.add_argument("--spnav-socket", metavar="PATH",
                        help="also serve libspnav programs on this UNIX socket (spacenavd protocol; default off)")
    parser.add_argument("--pub", help="bus endpoint to publish to (default: $TRACK_BUS_PUB, then the bus settings)")
    parser.add_argument("--no-bus", action="store_true", help="do not publish on the bus")
    parser.add_argument("--no-hid", action="store_true", help="do not open USB/Bluetooth devices")
    parser.add_argument("--print", action="store_true", help="print one line per event on stdout")
    parser.add_argument("--json", action="store_true", help="print events (or --list entries) as JSON lines")
    parser.add_argument("--list", action="store_true", help="list the devices found and the ports configured, then exit")
    parser.add_argument("--quiet", action="store_true", help="report only problems on stderr")


def options(args):
    """The daemon's typed options from the parsed flags."""
    from trackcore.device import DaemonOptions

    return DaemonOptions(
        config=args.config, serial=tuple(args.serial), trackball=tuple(args.trackball),
        spnav_socket=args.spnav_socket, pub=args.pub, bus=not args.no_bus, hid=not args.no_hid,
        output="json" if args.json else "text" if args.print else "", list_only=args.list, quiet=args.quiet)


def run(args):
    from trackcore import plugins
    from trackcore.errors import TrackError

    serve = plugins.manager().hook.trackcore_device_daemon()
    if serve is None:
        failed = ", ".join(f"{f.name} ({f.error})" for f in plugins.failures() if f.module.startswith("trackcore_devices"))
        hint = failed or "an editable install made before the daemon had its entry point needs `pip install -e .` again"
        raise TrackError(f"no device daemon plugin is installed ({hint})")
    return serve(options(args))
