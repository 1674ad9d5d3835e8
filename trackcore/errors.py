"""The one hierarchy of exceptions: every error trackcore raises on purpose is a TrackError."""


class TrackError(Exception):
    """Base of every deliberate trackcore error; the CLI prints it as one line."""


class FormatError(TrackError):
    """A file or message that cannot be read: names where (file and line) and what."""

    def __init__(self, message, path=None, line=None):
        self.path = None if path is None else str(path)
        self.line = line
        where = self.path or ""
        if line is not None:
            where = f"{where}:{line}" if where else f"line {line}"
        super().__init__(f"{where}: {message}" if where else message)
        self.reason = message


class EditError(TrackError):
    """An edit that would break an invariant; the object edited is left as it was."""


class ParameterError(TrackError):
    """A parameter outside its schema (type, range, unknown name)."""


class HierarchyError(TrackError):
    """An ill-formed hierarchy: unknown node, duplicate name, bad axis, cycle."""


class DeviceError(TrackError):
    """An input device that cannot be opened, does not answer, or fails while read."""
