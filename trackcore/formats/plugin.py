"""The built-in file formats, registered through the ``trackcore_formats`` hook like any plugin's."""

from trackcore.formats import bvh, csv, native
from trackcore.plugins import hookimpl


class BVHFormat:
    name = "bvh"
    extensions = (".bvh",)
    read = staticmethod(bvh.read)
    write = staticmethod(bvh.write)


class NativeFormat:
    name = "trk"
    extensions = (".trk",)
    read = staticmethod(native.read)
    write = staticmethod(native.write)


class CSVFormat:
    name = "csv"
    extensions = (".csv",)
    write = staticmethod(csv.write)


@hookimpl
def trackcore_formats():
    return [BVHFormat, NativeFormat, CSVFormat]
