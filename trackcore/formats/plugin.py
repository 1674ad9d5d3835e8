"""The built-in file formats, registered through the ``trackcore_formats`` hook like any plugin's.

glTF and USD go through scipy's rotations: their modules are imported when such a file is read or
written, so that a verb on BVH or .trk files never imports scipy.
"""

import importlib

from trackcore.formats import bvh, csv, native
from trackcore.plugins import hookimpl


def _deferred(module, function):
    """``function`` of ``trackcore.formats.<module>``, imported on its first call."""
    def call(*args, **options):
        return getattr(importlib.import_module(f"trackcore.formats.{module}"), function)(*args, **options)
    call.__name__ = call.__qualname__ = f"{module}.{function}"
    return staticmethod(call)


class BVHFormat:
    name = "bvh"
    extensions = (".bvh",)
    holds = frozenset()  # the figure's channels at a fixed rate from 0 s, one take
    text = True
    read = staticmethod(bvh.read)
    write = staticmethod(bvh.write)


class NativeFormat:
    name = "trk"
    extensions = (".trk",)
    holds = frozenset({"keys", "start", "scalars", "takes"})
    read = staticmethod(native.read)
    write = staticmethod(native.write)


class CSVFormat:
    name = "csv"
    extensions = (".csv",)
    holds = frozenset({"start", "scalars"})  # a time column, frames at a fixed rate, one take
    text = True
    write = staticmethod(csv.write)


class GLTFFormat:
    name = "gltf"
    extensions = (".glb", ".gltf")
    holds = frozenset({"start", "takes"})  # the figure's nodes; rotations at every frame, translations keyed
    read = _deferred("gltf_read", "read")
    write = _deferred("gltf", "write")


class USDFormat:
    name = "usd"
    extensions = (".usd", ".usda", ".usdc")
    holds = frozenset({"start"})  # the figure's transforms at every frame from the start time code, one take
    write = _deferred("usd", "write")


@hookimpl
def trackcore_formats():
    return [BVHFormat, NativeFormat, CSVFormat, GLTFFormat, USDFormat]
