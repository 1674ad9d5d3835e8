"""Write a file so that a crash never leaves it half written: a temporary file, then a rename."""

import contextlib
import os
import tempfile
from pathlib import Path

from trackcore.errors import FormatError


@contextlib.contextmanager
def atomic_writer(path, mode="wb"):
    """Open a temporary file beside ``path``; on success fsync it and rename it over ``path``."""
    with atomic_path(path, ".tmp") as temporary:
        with open(temporary, mode, **({} if "b" in mode else {"encoding": "utf-8", "newline": "\n"})) as handle:
            yield handle


@contextlib.contextmanager
def atomic_path(path, suffix=None):
    """A temporary path beside ``path`` (ending in ``suffix``, default the file's own, for a library that
    picks the format by name); on success the file is synced and renamed over ``path``."""
    path = Path(path)
    directory = path.parent if str(path.parent) else Path(".")
    try:
        fd, temporary = tempfile.mkstemp(prefix=f".{path.name}.", suffix=suffix or path.suffix or ".tmp", dir=directory)
    except OSError as error:
        raise FormatError(f"cannot write here: {error.strerror or error}", path) from None
    os.close(fd)
    try:
        yield temporary
        os.chmod(temporary, _mode_for(path))
        with open(temporary, "rb") as handle:
            os.fsync(handle.fileno())
        os.replace(temporary, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(temporary)
        raise


def _mode_for(path):
    """The permissions the file would get from a plain open(): the old file's, or 0666 less the umask."""
    try:
        return os.stat(path).st_mode & 0o7777
    except OSError:
        umask = os.umask(0)
        os.umask(umask)
        return 0o666 & ~umask
