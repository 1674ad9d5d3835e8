"""USB/Bluetooth SpaceMouse plugin: hidapi (hidraw backend), reports 1/2/3/0x17, LED report 4."""

import logging

from .base import Device, DeviceError, DeviceGone
from .config import daemon_settings
from . import hid_reports
from trackcore.device import DeviceSpec, Identity
from trackcore.plugins import hookimpl

log = logging.getLogger(__name__)

LED_ON, LED_OFF = [0x04, 0x01], [0x04, 0x00]


class HidapiTransport:
    """The real HID access: the ``hid`` module (hidapi). Tests pass an object with the same two methods."""

    def enumerate(self):
        import hid

        return hid.enumerate()

    def open(self, path):
        import hid

        handle = hid.device()
        handle.open_path(path)
        return handle


def device_ids(infos):
    """``spacemouse-256f-c62e`` per product, ``-2``, ``-3`` for identical devices (by path order)."""
    ids, seen = {}, {}
    for info in sorted(infos, key=lambda i: i["path"]):
        base = f"spacemouse-{info['vendor_id']:04x}-{info['product_id']:04x}"
        seen[base] = seen.get(base, 0) + 1
        ids[info["path"]] = base if seen[base] == 1 else f"{base}-{seen[base]}"
    return ids


class SpaceMouse(Device):
    """3Dconnexion USB/Bluetooth devices (SpaceNavigator, SpaceMouse, SpacePilot...) through hidapi.

    Opened by path through ``transport`` (hidapi; tests bind a subclass to a fake); ``read`` waits at
    most ``timeout`` seconds.
    """

    name = "spacemouse"
    full_scale = (hid_reports.FULL_SCALE,) * 6
    transport = HidapiTransport()

    def __init__(self, handle, identity, model, led):
        super().__init__(identity)
        self.handle = handle
        self.model = model
        self.decoder = hid_reports.ReportDecoder(model, source=identity.path)
        self.led = led
        self.battery = None

    @classmethod
    def probe(cls, config):
        """The connected 6-DOF devices, one per HID path, each with its ``device_id`` (none when ``hid`` is off)."""
        config = daemon_settings(config)
        if not config.hid:
            return []
        found = {}
        for info in cls.transport.enumerate():
            if hid_reports.model_of(info, config.hid_ids) is not None:
                found.setdefault(info["path"], info)
        ids = device_ids(found.values())
        return [DeviceSpec(cls.name, _shown(path), info.get("product_string") or "", ids[path], info)
                for path, info in found.items()]

    @classmethod
    def open(cls, spec, config):
        """Open the device of ``spec`` (its ``details`` are hidapi's entry); the LED lights if ``led``."""
        config = daemon_settings(config)
        info = spec.details
        model = hid_reports.model_of(info, config.hid_ids)
        if model is None:
            raise DeviceError(f"{spec.path}: not a 3Dconnexion 6-DOF device")
        try:
            handle = cls.transport.open(info["path"])
        except (OSError, IOError, ValueError) as error:
            raise DeviceError(f"{spec.path}: cannot open HID device: {error}") from None
        identity = Identity(spec.device_id or device_ids([info])[info["path"]], spec.path, model.name,
                            model.button_count, model.devtype, (info["vendor_id"], info["product_id"]))
        device = cls(handle, identity, model, config.led)
        if config.led:
            device._write(LED_ON)
        return device

    def read(self, timeout=0.0):
        """Events from the reports that arrive within ``timeout`` seconds (then without waiting)."""
        events = []
        wait_ms = max(0, int(timeout * 1000))
        while True:
            try:
                report = self.handle.read(64, wait_ms)
            except (OSError, IOError, ValueError) as error:
                raise DeviceGone(f"{self.identity.path}: read error: {error}") from None
            if not report:
                return events
            wait_ms = 0
            event = self._decoded(self.decoder.decode(report))
            if event is not None:
                events.append(event)

    def _decoded(self, item):
        if isinstance(item, hid_reports.Motion):
            return self._motion(item.axes, hid_reports.to_spaceball_frame(item.axes, self.model.swap_yz))
        if isinstance(item, hid_reports.Buttons):
            return self._buttons(item.mask)
        if isinstance(item, hid_reports.Battery):
            if self.battery != item:
                log.info("%s: battery %d%%%s", self.identity.path, item.percent, " (charging)" if item.charging else "")
            self.battery = item
        elif isinstance(item, Exception):
            log.warning("%s", item)
        return None

    def _write(self, report):
        try:
            self.handle.write(report)
        except (OSError, IOError, ValueError) as error:
            log.warning("%s: cannot set the LED: %s", self.identity.path, error)

    def close(self):
        if self.led:
            self._write(LED_OFF)
        try:
            self.handle.close()
        except (OSError, IOError, ValueError):
            pass


def _shown(path):
    return path.decode(errors="replace") if isinstance(path, bytes) else str(path)


@hookimpl
def trackcore_devices():
    return [SpaceMouse]

