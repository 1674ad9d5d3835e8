"""The built-in file formats, registered through the ``trackcore_formats`` hook like any plugin's."""

from trackcore.formats import bvh, csv, gltf, gltf_read, native, usd
from trackcore.plugins import hookimpl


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
    read = staticmethod(gltf_read.read)
    write = staticmethod(gltf.write)


class USDFormat:
    name = "usd"
    extensions = (".usd", ".usda", ".usdc")
    holds = frozenset({"start"})  # the figure's transforms at every frame from the start time code, one take
    write = staticmethod(usd.write)


@hookimpl
def trackcore_formats():
    return [BVHFormat, NativeFormat, CSVFormat, GLTFFormat, USDFormat]
