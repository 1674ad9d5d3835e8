"""trackcore: design and correct the motion of articulated figures (after the TRACK system, 1994).

The public API is importable from here, for scripts and for generator and device plugins:

    import trackcore

    motion = trackcore.read("walk.bvh")                        # any registered format, by extension
    fewer = trackcore.compress.compress(motion.sequence, 0.01)  # fewer keys, each track within 0.01
    trackcore.write("walk.trk", trackcore.Motion(motion.hierarchy, fewer))

Every name is imported on first use (PEP 562), so ``import trackcore`` costs next to nothing and a
script pays only for what it touches. ``docs/api.md`` documents each name.
"""

from importlib import import_module

TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing (checkers know the name)
__version__ = "0.1.0"

#: Where each name of the public API is defined.
_DEFINED_IN = {
    "trackcore.formats": ("read", "write"),
    "trackcore.hierarchy": ("Hierarchy", "Node", "NodeType", "ROTATIONAL", "TRANSLATIONAL"),
    "trackcore.track": ("Track", "SlopeMode"),
    "trackcore.sequence": ("Sequence", "Motion", "record"),
    "trackcore.kinematics": ("positions",),
    "trackcore.figure": ("humanoid", "load_figure"),
    "trackcore.generator": ("Generator",),
    "trackcore.params": ("Param", "Schema"),
    "trackcore.plugins": ("hookimpl",),
    "trackcore.input": ("InputEvent",),
    "trackcore.device": ("DeviceSpec", "Identity", "DeviceConfig", "Device", "DeviceClass"),
    "trackcore.errors": ("TrackError", "FormatError", "EditError", "ParameterError", "HierarchyError",
                         "DeviceError"),
}
#: The tools and the plugin registry, as modules: ``trackcore.edit.move_key(...)``.
_MODULES = ("edit", "compress", "compose", "correct", "euler", "trim", "diff", "mirror", "reorient", "render",
            "plugins")
_SOURCE = {name: module for module, names in _DEFINED_IN.items() for name in names}

__all__ = [*_SOURCE, *_MODULES]


def __getattr__(name: str) -> object:
    """Import a name of the public API when it is first used."""
    if name in _MODULES:
        return import_module(f"{__name__}.{name}")
    if name not in _SOURCE:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(import_module(_SOURCE[name]), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *__all__})


if TYPE_CHECKING:  # what static checkers and editors see; tests/test_api.py keeps it equal to _DEFINED_IN
    from trackcore import compose, compress, correct, diff, edit, euler, mirror, plugins, render, reorient, trim
    from trackcore.device import Device, DeviceClass, DeviceConfig, DeviceSpec, Identity
    from trackcore.errors import DeviceError, EditError, FormatError, HierarchyError, ParameterError, TrackError
    from trackcore.figure import humanoid, load_figure
    from trackcore.formats import read, write
    from trackcore.generator import Generator
    from trackcore.hierarchy import ROTATIONAL, TRANSLATIONAL, Hierarchy, Node, NodeType
    from trackcore.input import InputEvent
    from trackcore.kinematics import positions
    from trackcore.params import Param, Schema
    from trackcore.plugins import hookimpl
    from trackcore.sequence import Motion, Sequence, record
    from trackcore.track import SlopeMode, Track
