"""`track plugins`: every registered generator, device, device daemon and format, where it comes from, its
parameters."""

VERB = "plugins"
HELP = ("list the registered generators, devices, device daemons and file formats with their modules and "
        "parameters; plugins that failed to load are listed with their errors")
EXAMPLE = "track plugins --json"


def add_arguments(parser):
    parser.add_argument("--json", action="store_true", help="machine-readable output")


def inventory():
    """The JSON contract of `track plugins --json`."""
    from trackcore import plugins
    from trackcore.generator import describe

    return {
        "generators": [describe(cls) for _, cls in sorted(plugins.generators().items())],
        "devices": [_device(name, cls) for name, cls in sorted(plugins.devices().items())],
        "device_daemons": [{"name": d.name, "module": d.module, "in_use": d.in_use} for d in plugins.device_daemons()],
        "formats": [{"name": name, "module": plugins.plugin_of(cls), "extensions": list(cls.extensions),
                     "read": hasattr(cls, "read"), "write": hasattr(cls, "write")}
                    for name, cls in sorted(plugins.formats().items())],
        "failed": [{"name": f.name, "module": f.module, "error": f.error} for f in plugins.failures()],
    }


def _device(name, cls):
    """A device's entry: its own parameter schema if it has one, and its full scale (device units -> 1.0)."""
    from trackcore import plugins

    schema = getattr(cls, "params", None)
    entry = {"name": name, "module": plugins.plugin_of(cls), "summary": (cls.__doc__ or "").strip().split("\n")[0],
             "params": schema.describe() if hasattr(schema, "describe") else []}
    if getattr(cls, "full_scale", None) is not None:
        entry["full_scale"] = [float(x) for x in cls.full_scale]
    return entry


def _param_line(p):
    default = "none" if p["default"] is None else p["default"]
    extras = ", ".join(x for x in (p["type"], p["range"], p["unit"]) if x)
    return f"      {p['name']} = {default} ({extras}){': ' + p['help'] if p['help'] else ''}"


def run(args):
    from trackcore.commands._common import print_json

    found = inventory()
    if args.json:
        print_json(found)
        return 0
    print("generators:")
    for g in found["generators"]:
        print(f"  {g['name']}  ({g['module']})  {g['summary']}")
        for p in g["params"]:
            print(_param_line(p))
    print("devices:")
    for d in found["devices"]:
        print(f"  {d['name']}  ({d['module']})  {d['summary']}")
        if "full_scale" in d:
            print(f"      full scale: {', '.join(f'{x:g}' for x in d['full_scale'])} (tx ty tz rx ry rz)")
        for p in d["params"]:
            print(_param_line(p))
    print("device daemons:")
    for d in found["device_daemons"]:
        use = "runs `track devices`" if d["in_use"] else "not used: another daemon plugin answers first"
        print(f"  {d['name']}  ({d['module']})  {use}")
    print("formats:")
    for f in found["formats"]:
        modes = "/".join(m for m in ("read", "write") if f[m])
        print(f"  {f['name']}  ({f['module']})  {' '.join(f['extensions'])}  {modes}")
    if found["failed"]:
        print("failed to load:")
        for f in found["failed"]:
            print(f"  {f['name']}  ({f['module']})  {f['error']}")
    return 0
