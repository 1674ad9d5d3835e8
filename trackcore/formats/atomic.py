"""Write a file so that a crash never leaves it half written: a temporary file, then a rename.

A path that is a symbolic link is written through to its target, as open() would; a
folder is refused; a failure of the system (disk full, read-only file system, no
permission) is a FormatError naming the path, and the previous file is left as it was.
"""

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
    shown = path
    path = Path(os.path.realpath(path))
    if path.is_dir():
        raise FormatError("is a folder; give a file name to write", shown)
    try:
        fd, temporary = tempfile.mkstemp(prefix=f".{path.name}.", suffix=suffix or path.suffix or ".tmp",
                                         dir=path.parent)
    except OSError as error:
        raise FormatError(f"cannot write here: {error.strerror or error}", shown) from None
    os.close(fd)
    try:
        yield temporary
        os.chmod(temporary, _mode_for(path))
        with open(temporary, "rb") as handle:
            os.fsync(handle.fileno())
        os.replace(temporary, path)
    except OSError as error:
        with contextlib.suppress(OSError):
            os.unlink(temporary)
        raise FormatError(f"cannot write: {error.strerror or error} (nothing was changed)", shown) from None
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
