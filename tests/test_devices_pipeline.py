"""The processing chain step by step, then as one ordered chain, and the TOML that configures it."""

import dataclasses

import pytest

from trackcore_devices.config import DEVICE_KEYS, ConfigError, builtin, load, parse
from trackcore_devices.pipeline import (
    Pipeline, dead_zone, dominant, invert, map_axes, remap_buttons, scale,
)
from trackcore.input import InputEvent

SCALE = (100.0,) * 6


def settings(**changes):
    """The package's default pipeline settings with ``changes``."""
    return dataclasses.replace(builtin().settings_for("d", "any"), **changes)


def motion(*values):
    return InputEvent(device="d", kind="motion", motion=tuple(float(v) for v in values))


def buttons(mask, pressed=(), released=()):
    return InputEvent(device="d", kind="button", buttons=mask, pressed=pressed, released=released)


def test_dead_zone_per_axis():
    assert dead_zone([1, -2, 3, 4, -5, 6], [2, 2, 4, 4, 6, 6]) == [0, -2, 0, 4, 0, 6]


def test_axis_map_moves_and_drops():
    assert map_axes([1, 2, 3, 4, 5, 6], [0, 2, 1, 3, -1, 4]) == [1, 3, 2, 4, 6, 0]


def test_invert():
    assert invert([1, 2, 3, 4, 5, 6], [False, True, False, False, False, True]) == [1, -2, 3, 4, 5, -6]


def test_scale_is_single_precision_like_spacenavd():
    assert scale([100, 10, 0, 0, 0, 0], 1.1, [1, 0.5, 1, 1, 1, 1])[:2] == [pytest.approx(110.0), pytest.approx(5.5)]
    # (int)((float)90 * 0.7f) is 63 in C, where double precision gives 62; likewise 50 * 2.3f.
    assert int(scale([90], 0.7, [1])[0]) == 63 and int(scale([50], 2.3, [1])[0]) == 115


def test_dominant_axis_compares_relative_to_full_scale():
    assert dominant([50, 0, 0, 0, 20, 0], (1000, 1000, 1000, 100, 100, 100)) == [0, 0, 0, 0, 20, 0]


def test_the_chain_runs_in_order_dead_zone_map_invert_sensitivity_dominant():
    chosen = settings(
        dead_zone=(5,) * 6, axis_map=(1, 0, 2, 3, 4, 5), invert=(True,) + (False,) * 5,
        sensitivity=2.0, axis_sensitivity=(1, 3, 1, 1, 1, 1), dominant_axis=True,
    )
    out = Pipeline(chosen, SCALE).process(motion(4, 10, 6, 0, 0, 0))
    # dead zone drops 4 from tx; ty=10 moves to tx and is inverted; tz=6 stays;
    # sensitivity: tx -20, tz 12; dominant keeps tx.
    assert out.motion == (-20.0, 0, 0, 0, 0, 0)
    assert out.axes == (-0.2, 0, 0, 0, 0, 0)


def test_axes_are_clipped_to_one():
    out = Pipeline(settings(dead_zone=(0,) * 6), SCALE).process(motion(250, -250, 0, 0, 0, 0))
    assert out.axes[:2] == (1.0, -1.0) and out.motion[:2] == (250.0, -250.0)


def test_button_map_and_actions():
    chosen = settings(
        dead_zone=(0,) * 6, button_map={0: 3},
        button_actions={1: "sensitivity-up", 2: "toggle-rotation"},
    )
    pipeline = Pipeline(chosen, SCALE)
    out = pipeline.process(buttons(0b1, pressed=(0,)))
    assert (out.buttons, out.pressed) == (0b1000, (3,))
    assert pipeline.process(buttons(0b11, pressed=(1,))) is None  # an action button is consumed
    assert pipeline.sensitivity == pytest.approx(1.1)
    pipeline.process(buttons(0b101, pressed=(2,), released=(1,)))
    assert pipeline.process(motion(10, 0, 0, 10, 0, 0)).motion == (pytest.approx(11.0), 0, 0, 0, 0, 0)
    assert remap_buttons(0b110, {1: 0}) == 0b101


def test_toggle_translation_turns_rotation_back_on():
    chosen = settings(dead_zone=(0,) * 6, button_actions={0: "toggle-rotation", 1: "toggle-translation"})
    pipeline = Pipeline(chosen, SCALE)
    pipeline.process(buttons(1, pressed=(0,)))
    pipeline.process(buttons(0, released=(0,)))
    pipeline.process(buttons(2, pressed=(1,)))
    assert (pipeline.rotation, pipeline.translation) == (True, False)
    assert pipeline.process(motion(10, 0, 0, 10, 0, 0)).motion == (0, 0, 0, 10.0, 0, 0)


def test_repeat_only_while_off_centre():
    pipeline = Pipeline(settings(dead_zone=(0,) * 6), SCALE)
    assert pipeline.repeated() is None
    pipeline.process(motion(5, 0, 0, 0, 0, 0))
    assert pipeline.repeated().motion[0] == 5.0
    pipeline.process(motion(0, 0, 0, 0, 0, 0))
    assert pipeline.repeated() is None


GOOD = """
[daemon]
serial = ["/dev/ttyS0:spaceball"]
spnav_socket = "/tmp/spnav.sock"

[defaults]
dead_zone = 3
sensitivity = 0.5

[devices.spaceball]
axis_map = ["tx", "tz", "ty", "rx", "rz", "ry"]
invert = ["ty"]
button_actions = { "0" = "sensitivity-down" }

[devices."spaceball-ttyS0"]
dead_zone = [1, 2, 3, 4, 5, 6]
repeat_interval_ms = 250
"""


def test_config_layers_defaults_kind_and_id(tmp_path):
    path = tmp_path / "devices.toml"
    path.write_text(GOOD)
    config = load(path)
    assert config.daemon.serial == ("/dev/ttyS0:spaceball",)
    settings = config.settings_for("spaceball-ttyS0", "spaceball")
    assert settings.dead_zone == (1, 2, 3, 4, 5, 6)
    assert settings.sensitivity == 0.5
    assert settings.axis_map == (0, 2, 1, 3, 5, 4)
    assert settings.invert == (False, True, False, False, False, False)
    assert settings.button_actions == {0: "sensitivity-down"}
    assert settings.repeat_interval_ms == 250
    other = config.settings_for("spacemouse-256f-c62e", "spacemouse")
    assert other.dead_zone == (3,) * 6 and other.axis_map == (0, 1, 2, 3, 4, 5)


@pytest.mark.parametrize("text, words, line", [
    ("[defaults]\ndead_zone = [1, 2]\n", "list of 6", 2),
    ("[defaults]\nsensitivity = \"high\"\n", "must be a number", 2),
    ("[defaults]\n\naxis_map = [0, 1, 2, 3, 4, 9]\n", "not an axis", 3),
    ("[defaults]\nbutton_actions = { \"0\" = \"explode\" }\n", "unknown action 'explode'", 2),
    ("[daemon]\nscan_interval = -1\n", "at least 0", 2),
    ("[daemon]\nhid_ids = [\"xyz\"]\n", "not a USB id", 2),
    ("[daemon]\nserial = [\"/dev/ttyS0:mouse\"]\n", "unknown protocol 'mouse'", 2),
    ("[defaults]\ndeadzone = 3\n", "unknown setting", 2),
    ("[nonsense]\n", "unknown section", 1),
    ("[defaults\n", "not valid TOML", 1),
])
def test_config_errors_name_file_line_and_key(tmp_path, text, words, line):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(ConfigError) as caught:
        load(path)
    message = str(caught.value)
    assert words in message and f"bad.toml:{line}:" in message


def test_missing_file_is_a_config_error(tmp_path):
    with pytest.raises(ConfigError, match="cannot read"):
        load(tmp_path / "none.toml")


def test_the_package_defaults_give_every_setting_once_and_the_example_overrides_them():
    from pathlib import Path

    defaults = builtin()
    assert set(defaults.layers[0].defaults) == DEVICE_KEYS - {"full_scale"}
    assert defaults.settings_for("spaceball-ttyS0", "spaceball").dead_zone == (40.0,) * 6
    assert defaults.settings_for("spacemouse-256f-c62e", "spacemouse").dead_zone == (2.0,) * 6
    assert defaults.daemon.spnav_socket == "" and defaults.daemon.hid is True
    assert parse({}).daemon == defaults.daemon
    example = load(Path(__file__).resolve().parent.parent / "configs" / "devices.toml")
    assert example.daemon.serial == ("/dev/ttyS0:spaceball",) and example.daemon.scan_interval == 0.5
    assert example.settings_for("spacemouse-256f-c62e", "spacemouse").sensitivity == 0.8
    assert example.settings_for("spaceball-ttyS0", "spaceball").invert[5] is True


def test_a_files_defaults_override_the_packages_settings_per_kind(tmp_path):
    path = tmp_path / "devices.toml"
    path.write_text("[defaults]\ndead_zone = 0\n")
    assert load(path).settings_for("spaceball-ttyS0", "spaceball").dead_zone == (0.0,) * 6
