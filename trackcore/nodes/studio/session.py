"""What the studio has open: a figure, a file (or none yet), and the history of its sequence.

Files are read and written by the core formats (writers are atomic). The file that was
opened is only replaced by an explicit save onto it; Save As to an existing other file
needs ``overwrite``. Without a file the studio starts an empty sequence on the humanoid.
"""

from pathlib import Path

import numpy as np

from trackcore import formats
from trackcore.errors import FormatError
from trackcore.nodes.studio.history import History
from trackcore.sequence import Motion, Sequence

EMPTY_RATE = 100.0


def _known_extension(path, writable):
    from trackcore import plugins

    suffix = Path(path).suffix.lower()
    for fmt in plugins.formats().values():
        if suffix in fmt.extensions and hasattr(fmt, "write" if writable else "read"):
            return True
    return False


def motion_path(text, must_exist=True, writable=False):
    """A path typed in the page, checked: a non-empty string naming a motion file by extension."""
    if isinstance(text, Path):
        text = str(text)
    if not isinstance(text, str) or not text.strip() or "\0" in text:
        raise FormatError("give a file name")
    path = Path(text.strip()).expanduser()
    if not _known_extension(path, writable):
        raise FormatError(f"not a motion file type the studio can {'write' if writable else 'read'}", path)
    if must_exist and not path.is_file():
        raise FormatError("No such file" if not path.exists() else "not a file", path)
    return path


class Session:
    """The open motion: ``hierarchy``, ``path`` (None: never saved), ``history`` of sequences."""

    def __init__(self, motion, path=None, budget=None):
        self.opened = motion
        self.hierarchy = motion.hierarchy
        self.path = None if path is None else Path(path)
        self.history = History("open" if path else "new", motion.sequence, budget)
        self.rotational = {name: not self.hierarchy.translational[self.hierarchy.node_of_dof[i]]
                           for i, name in enumerate(self.hierarchy.dofs)}

    @classmethod
    def open(cls, path, budget=None):
        path = motion_path(str(path))
        return cls(formats.read(path), path, budget)

    @classmethod
    def empty(cls, hierarchy, budget=None):
        """No keys yet on ``hierarchy`` (the figure holds its rest pose)."""
        sequence = Sequence(np.zeros(0), {}, EMPTY_RATE)
        return cls(Motion(hierarchy, sequence), None, budget)

    @property
    def sequence(self):
        return self.history.sequence

    @property
    def dirty(self):
        return self.history.dirty

    def motion(self):
        return self.motion_of(self.sequence)

    def motion_of(self, sequence):
        """``sequence`` as the Motion that was opened (its metadata and further takes carried along)."""
        return self.opened.replace(sequence=sequence)

    def save(self, path=None, overwrite=False):
        """Write the current sequence to ``path`` (default: the opened file); return the path written."""
        if path is None:
            if self.path is None:
                raise FormatError("the motion has no file yet: use Save As")
            target = self.path
        else:
            target = motion_path(path, must_exist=False, writable=True)
            same = self.path is not None and target.resolve() == self.path.resolve()
            if target.exists() and not same and not overwrite:
                raise FormatError("exists already (confirm to replace it)", target)
        formats.write(target, self.motion())
        if _known_extension(target, writable=False):  # an export (.csv) leaves the open file as it is
            self.path = target
            self.history.mark_saved()
        return target


def recover(session):
    """Keep unsaved changes when the studio stops: ``<name>.unsaved-<time>.trk`` beside the file (or here)."""
    import time

    stem = session.path.stem if session.path is not None else "studio"
    folder = session.path.parent if session.path is not None else Path(".")
    path = folder / f"{stem}.unsaved-{time.strftime('%Y%m%d-%H%M%S')}.trk"
    try:
        formats.write(path, session.motion())
    except (OSError, FormatError):
        return None
    return path
