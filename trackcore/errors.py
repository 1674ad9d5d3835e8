"""The one hierarchy of exceptions: every error trackcore raises on purpose is a TrackError.

One class per kind of failure, and a check raises the same class wherever it is made:

- :class:`FormatError`: a file that cannot be read or written as its format says (names the file and line);
- :class:`WireError`: a bus message that cannot be used (counted by its ``reason`` and dropped);
- :class:`EditError`: an edit, or a sequence or track being built, that would break an invariant (keys
  that are not numbers, key times out of order, a key outside its neighbours, a track without keys,
  metadata that is not plain data wherever it is held), or a track the sequence does not have;
- :class:`ParameterError`: a parameter outside its schema: an unknown name or choice, a number out of
  its range (a rate, a duration, a tolerance, a tension, a height), a value of the wrong type or shape
  (times to evaluate at, DOF values);
- :class:`HierarchyError`: an ill-formed hierarchy, or a node, DOF or joint it does not have;
- :class:`DeviceError`: an input device that cannot be opened, does not answer, or fails while read, and
  :class:`ProtocolError`, one whose bytes break its protocol (names the source and the byte).

The bus's :class:`~trackcore.bus.errors.BusError` (a socket that cannot bind or connect) is one more.
"""

from os import PathLike


class TrackError(Exception):
    """Base of every deliberate trackcore error; the CLI prints it as one line."""


class FormatError(TrackError):
    """A file that cannot be read or written: names where (file and line) and what."""

    def __init__(self, message: str, path: str | PathLike | None = None, line: int | None = None):
        self.path = None if path is None else str(path)
        self.line = line
        where = self.path or ""
        if line is not None:
            where = f"{where}:{line}" if where else f"line {line}"
        super().__init__(f"{where}: {message}" if where else message)
        self.reason = message


class WireError(TrackError):
    """A bus message that cannot be used; ``reason`` is the short name it is counted under."""

    def __init__(self, reason: str, detail: str = ""):
        super().__init__(f"{reason}: {detail}" if detail else reason)
        self.reason = reason


class EditError(TrackError):
    """An edit that would break an invariant; the object edited is left as it was."""


class ParameterError(TrackError):
    """A parameter outside its schema (type, range, unknown name or choice)."""


class HierarchyError(TrackError):
    """An ill-formed hierarchy (duplicate name, bad axis, cycle), or a node, DOF or joint it does not have."""


class DeviceError(TrackError):
    """An input device that cannot be opened, does not answer, or fails while read."""


class ProtocolError(DeviceError):
    """Bytes that break a device protocol (a device failing, not a file): names what was wrong and where in
    the stream, ``source`` (the device's path) and byte ``offset``."""

    def __init__(self, message: str, source: str | PathLike | None = None, offset: int | None = None):
        self.source, self.offset, self.reason = source, offset, message
        where = [str(source)] if source is not None else []
        where += [f"byte {offset}"] if offset is not None else []
        super().__init__(": ".join([*where, message]))
