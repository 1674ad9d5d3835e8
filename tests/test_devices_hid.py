"""HID reports decoded by the SpaceMouse plugin, replayed through a fake hidapi (spec section 3)."""

import pytest
from hypothesis import given, settings, strategies as st

from trackcore_devices import hid_reports
from trackcore_devices.base import DeviceGone, ProtocolError
from trackcore_devices.hid_reports import MODELS, ReportDecoder, model_of, to_spaceball_frame
from trackcore_devices.spacemouse import LED_OFF, LED_ON, SpaceMouse
from devices_helpers.emulators import FakeHid

NAVIGATOR = MODELS[(0x046D, 0xC626)]
PRO = MODELS[(0x046D, 0xC62B)]


def info(vid, pid, product="", page=1, usage=8):
    return {"path": b"/dev/hidraw0", "vendor_id": vid, "product_id": pid, "product_string": product,
            "usage_page": page, "usage": usage}


def test_matching_rules():
    assert model_of(info(0x046D, 0xC626)).name == "SpaceNavigator"
    assert model_of(info(0x256F, 0xC6FF)) is not None  # any unlisted 0x256f product
    assert model_of(info(0x256F, 0xC652, "Universal Receiver Mouse")) is None
    assert model_of(info(0x256F, 0xC652, "Universal Receiver")) is not None
    assert model_of(info(0x1234, 0x0001, "3Dconnexion Thing")) is not None
    assert model_of(info(0x1234, 0x0001), extra_ids={(0x1234, 0x0001)}) is not None
    assert model_of(info(0x046D, 0xC077, "Logitech mouse")) is None  # never all of 0x046d
    assert model_of(info(0x256F, 0xC62E, page=1, usage=2)) is None  # not the multi-axis interface
    assert model_of(info(0x256F, 0xC62E, page=0, usage=0)) is not None  # usage unknown: accepted


@pytest.mark.parametrize("pid", [0xC650, 0xC651, 0xC654, 0xC655, 0xC656, 0xC657, 0xC658, 0xC664, 0xC668, 0xC665, 0xC62C, 0xC641])
def test_blacklist(pid):
    assert model_of(info(0x256F, pid, "3Dconnexion CadMouse")) is None


def test_split_device_reports_and_the_spaceball_frame():
    decoder = ReportDecoder(NAVIGATOR)
    assert decoder.decode(bytes.fromhex("01 76 00 00 00 FA FF")) is None  # waits for report 2
    motion = decoder.decode(bytes.fromhex("02 00 00 E2 FF 00 00"))
    assert motion.axes == (118, 0, -6, 0, -30, 0)
    assert to_spaceball_frame(motion.axes, swap_yz=True) == (118, 6, 0, 0, 0, 30)


def test_report_2_without_report_1():
    assert ReportDecoder(NAVIGATOR).decode(bytes.fromhex("02 01 00 02 00 03 00")).axes == (0, 0, 0, 1, 2, 3)


def test_single_report_device():
    decoder = ReportDecoder(MODELS[(0x256F, 0xC62E)])
    motion = decoder.decode(bytes.fromhex("01 2C 01 00 00 A2 FE 00 00 00 00 5E 01"))
    assert motion.axes == (300, 0, -350, 0, 0, 350)


def test_buttons_simple_pro_and_unknown_bits():
    decoder = ReportDecoder(NAVIGATOR)
    assert decoder.decode(bytes.fromhex("03 01 00")).mask == 1
    assert decoder.decode(bytes.fromhex("03 03 00")).mask == 3
    assert decoder.decode(bytes.fromhex("03 00 00")).mask == 0
    pro = ReportDecoder(PRO)
    assert pro.decode(bytes.fromhex("03 00 10 40 00 00 00")).mask == (1 << 0) | (1 << 11)
    assert pro.decode(bytes.fromhex("03 08 00 00 80 00 00")).mask == 0  # bits 3 and 31: not buttons


def test_enterprise_high_bits():
    decoder = ReportDecoder(MODELS[(0x256F, 0xC633)])
    bits = (1 << 76) | (1 << 104) | (1 << 175)
    report = bytes([3]) + bits.to_bytes(23, "little")
    assert decoder.decode(report).mask == (1 << 10) | (1 << 29) | (1 << 26)


def test_battery_unknown_and_empty_reports():
    decoder = ReportDecoder(NAVIGATOR)
    assert decoder.decode(bytes.fromhex("17 64 01")) == hid_reports.Battery(100, True)
    assert decoder.decode(bytes.fromhex("05 01 02")) is None
    assert decoder.decode(b"") is None


def test_short_reports_are_errors():
    error = ReportDecoder(NAVIGATOR, source="/dev/hidraw3").decode(bytes.fromhex("01 76 00"))
    assert isinstance(error, ProtocolError) and "report 1 of 3 bytes" in str(error) and "hidraw3" in str(error)


@settings(max_examples=300, deadline=None)
@given(st.lists(st.binary(max_size=70), max_size=20))
def test_random_reports_only_give_defined_results(reports):
    decoder = ReportDecoder(PRO)
    for report in reports:
        result = decoder.decode(report)
        assert result is None or isinstance(result, (hid_reports.Motion, hid_reports.Buttons, hid_reports.Battery, ProtocolError))


def open_fake(pid=0xC626, vid=0x046D):
    hub = FakeHid()
    hub.plug(b"/dev/hidraw0", vid, pid, "SpaceNavigator")
    plugin = hub.spacemouse()
    (spec,) = plugin.probe(None)
    return hub, plugin.open(spec, None)


def test_device_through_fake_transport_gives_one_scale_for_old_and_new_devices():
    hub, old = open_fake()
    hub.send(b"/dev/hidraw0", bytes.fromhex("01 5E 01 00 00 00 00"), bytes.fromhex("02 00 00 00 00 00 00"))
    (motion,) = old.read(0.5)
    hub2, new = open_fake(pid=0xC62E, vid=0x256F)
    hub2.send(b"/dev/hidraw0", bytes.fromhex("01 5E 01 00 00 00 00 00 00 00 00 00 00"))
    (motion_new,) = new.read(0.5)
    assert motion.axes[0] == motion_new.axes[0] == 1.0  # 350 is full scale on both
    assert old.device_id == "spacemouse-046d-c626"
    assert old.identity.devtype == 0x206 and old.identity.usbid == (0x046D, 0xC626)


def test_buttons_led_and_read_error():
    hub, device = open_fake()
    assert hub.handles[b"/dev/hidraw0"].written == [LED_ON]
    hub.send(b"/dev/hidraw0", bytes.fromhex("03 01 00"), bytes.fromhex("03 02 00"))
    first, second = device.read(0.5)
    assert (first.pressed, first.released, first.buttons) == ((0,), (), 1)
    assert (second.pressed, second.released, second.buttons) == ((1,), (0,), 2)
    hub.unplug(b"/dev/hidraw0")
    with pytest.raises(DeviceGone):
        device.read(0.5)
    device.close()
    assert hub.handles[b"/dev/hidraw0"].written[-1] == LED_OFF


def test_identical_devices_get_distinct_ids():
    hub = FakeHid()
    hub.plug(b"/dev/hidraw1", 0x256F, 0xC635)
    hub.plug(b"/dev/hidraw0", 0x256F, 0xC635)
    hub.plug(b"/dev/hidraw2", 0x256F, 0xC650)  # CadMouse: blacklisted
    ids = sorted(spec.device_id for spec in hub.spacemouse().probe(None))
    assert ids == ["spacemouse-256f-c635", "spacemouse-256f-c635-2"]


def test_the_real_hidapi_module_is_the_default_transport():
    from trackcore_devices.spacemouse import HidapiTransport

    assert isinstance(SpaceMouse.transport, HidapiTransport)
    assert isinstance(SpaceMouse.probe(None), list)  # enumerates through hidapi; none may be plugged in
