"""3Dconnexion USB/Bluetooth HID devices: which ones, and how their reports decode.

Reports are parsed by length, not by model: report 1 of 13 bytes carries six axes,
of 7 bytes the translation only (rotation follows in report 2). Every device reports
logical -350..350 through hidraw, so one full scale serves old and new devices alike
(spacenavd's evdev path gives ±350 to some and ±500 to others).
"""

from dataclasses import dataclass

from .base import ProtocolError

FULL_SCALE = 350.0
LOGITECH, THREEDCONNEXION = 0x046D, 0x256F
UNIVERSAL_RECEIVER = (THREEDCONNEXION, 0xC652)
MULTI_AXIS = (0x01, 0x08)

#: SpaceMouse Pro and Pro Wireless: report-3 bit -> button (15 buttons).
PRO_BUTTONS = {
    12: 0, 13: 1, 14: 2, 15: 3, 0: 4, 1: 5, 2: 6, 4: 7, 5: 8, 8: 9,
    26: 10, 22: 11, 23: 12, 24: 13, 25: 14,
}
#: SpaceMouse Enterprise: report-3 bit -> button (31 buttons).
ENTERPRISE_BUTTONS = {
    **{12 + i: i for i in range(10)}, 76: 10, 77: 11,
    0: 12, 1: 13, 2: 14, 4: 15, 5: 16, 8: 17,
    22: 18, 23: 19, 24: 20, 25: 21, 26: 22, 35: 23, 36: 24, 174: 25, 175: 26,
    102: 27, 103: 28, 104: 29, 10: 30,
}


@dataclass(frozen=True)
class Model:
    """A known product: name, spacenavd device type, whether its Y/Z need swapping, button table."""

    name: str
    devtype: int
    swap_yz: bool = True
    buttons: dict | None = None
    button_count: int = 2


MODELS = {
    (LOGITECH, 0xC603): Model("SpaceMouse Plus XT (USB)", 0x200, swap_yz=False, button_count=11),
    (LOGITECH, 0xC605): Model("CadMan", 0x201, button_count=4),
    (LOGITECH, 0xC606): Model("SpaceMouse Classic (USB)", 0x202, swap_yz=False, button_count=8),
    (LOGITECH, 0xC621): Model("Spaceball 5000 (USB)", 0x203, button_count=12),
    (LOGITECH, 0xC623): Model("SpaceTraveller", 0x204, button_count=8),
    (LOGITECH, 0xC625): Model("SpacePilot", 0x205, button_count=21),
    (LOGITECH, 0xC626): Model("SpaceNavigator", 0x206),
    (LOGITECH, 0xC627): Model("SpaceExplorer", 0x207, button_count=15),
    (LOGITECH, 0xC628): Model("SpaceNavigator for Notebooks", 0x208),
    (LOGITECH, 0xC629): Model("SpacePilot Pro", 0x209, button_count=31),
    (LOGITECH, 0xC62B): Model("SpaceMouse Pro", 0x20A, buttons=PRO_BUTTONS, button_count=15),
    (LOGITECH, 0xC640): Model("NuLOOQ", 0x20B, swap_yz=False, button_count=5),
    (THREEDCONNEXION, 0xC62E): Model("SpaceMouse Wireless (cabled)", 0x20C),
    (THREEDCONNEXION, 0xC62F): Model("SpaceMouse Wireless receiver", 0x20C),
    (THREEDCONNEXION, 0xC631): Model("SpaceMouse Pro Wireless (cabled)", 0x20D, buttons=PRO_BUTTONS, button_count=15),
    (THREEDCONNEXION, 0xC632): Model("SpaceMouse Pro Wireless receiver", 0x20D, buttons=PRO_BUTTONS, button_count=15),
    (THREEDCONNEXION, 0xC633): Model("SpaceMouse Enterprise", 0x20E, buttons=ENTERPRISE_BUTTONS, button_count=31),
    (THREEDCONNEXION, 0xC635): Model("SpaceMouse Compact", 0x20F),
    (THREEDCONNEXION, 0xC636): Model("SpaceMouse Module", 0x210),
    (THREEDCONNEXION, 0xC638): Model("SpaceMouse Pro Wireless BT", 0x20D, buttons=PRO_BUTTONS, button_count=15),
    (THREEDCONNEXION, 0xC63A): Model("SpaceMouse Wireless BT", 0x20C),
    UNIVERSAL_RECEIVER: Model("3Dconnexion Universal Receiver", 0x20D, button_count=15),
}
#: 0x256f products that are not 6-DOF devices: CadMouse family, keyboards, numpad, and two unknowns.
BLACKLIST = frozenset(
    (THREEDCONNEXION, pid)
    for pid in (0xC650, 0xC651, 0xC654, 0xC655, 0xC656, 0xC657, 0xC658, 0xC664, 0xC668, 0xC665, 0xC62C, 0xC641)
)


def model_of(info, extra_ids=()):
    """The Model for a hidapi ``enumerate()`` entry, or None when it is not a 6-DOF device.

    Accepted: the products above, any other 0x256f product not blacklisted, a product
    string naming 3Dconnexion, or an id listed in ``extra_ids``; interfaces whose usage
    is known and is not Multi-axis Controller (a receiver's mouse or keyboard) are skipped.
    """
    key = (info.get("vendor_id", 0), info.get("product_id", 0))
    product = info.get("product_string") or ""
    if key in BLACKLIST:
        return None
    page, usage = info.get("usage_page", 0), info.get("usage", 0)
    if page and (page, usage) != MULTI_AXIS:
        return None
    if key == UNIVERSAL_RECEIVER and "Universal Receiver Mouse" in product:
        return None
    if key in MODELS:
        return MODELS[key]
    if key[0] == THREEDCONNEXION or "3Dconnexion" in product or key in extra_ids:
        return Model(product or f"3Dconnexion {key[0]:04x}:{key[1]:04x}", 0)
    return None


def to_spaceball_frame(axes, swap_yz):
    """HID +Y points at the user and +Z down; swap and negate them so +Y is up, +Z away."""
    if not swap_yz:
        return tuple(axes)
    x, y, z, rx, ry, rz = axes
    return (x, -z, -y, rx, -rz, -ry)


def _s16(report, at):
    return int.from_bytes(bytes(report[at:at + 2]), "little", signed=True)


@dataclass(frozen=True)
class Motion:
    """Six axes in HID order and signs."""

    axes: tuple


@dataclass(frozen=True)
class Buttons:
    mask: int


@dataclass(frozen=True)
class Battery:
    percent: int
    charging: bool


class ReportDecoder:
    """Decodes input reports (byte 0 = report id) of one device, keeping the last value of every axis."""

    def __init__(self, model, source=None):
        self.model = model
        self.source = source
        self.axes = [0] * 6
        self._reports = 0

    def decode(self, report):
        """A Motion, Buttons, Battery, None (nothing to report) or a ProtocolError."""
        self._reports += 1
        if not report:
            return None
        rid, length = report[0], len(report)
        if rid == 1:
            if length >= 13:
                self.axes = [_s16(report, 1 + 2 * i) for i in range(6)]
                return Motion(tuple(self.axes))
            if length >= 7:
                self.axes[0:3] = [_s16(report, 1 + 2 * i) for i in range(3)]
                return None
            return self._error(f"report 1 of {length} bytes, expected 7 or 13")
        if rid == 2:
            if length >= 7:
                self.axes[3:6] = [_s16(report, 1 + 2 * i) for i in range(3)]
                return Motion(tuple(self.axes))
            return self._error(f"report 2 of {length} bytes, expected 7")
        if rid == 3:
            bits = int.from_bytes(bytes(report[1:]), "little")
            return Buttons(self._map_buttons(bits, length))
        if rid == 0x17:
            if length >= 3:
                return Battery(report[1], bool(report[2] & 1))
            return self._error(f"battery report of {length} bytes, expected 3")
        return None

    def _map_buttons(self, bits, length):
        table = self.model.buttons
        if table is None and self.model is MODELS[UNIVERSAL_RECEIVER] and length >= 7:
            table = PRO_BUTTONS
        if table is None:
            return bits
        mask = 0
        for bit, button in table.items():
            if bits >> bit & 1:
                mask |= 1 << button
        return mask

    def _error(self, message):
        return ProtocolError(f"{message} (report {self._reports})", self.source)
