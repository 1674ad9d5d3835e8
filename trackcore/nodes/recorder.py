"""The recorder daemon: journals every frame of the figures it hears, writes takes when stopped.

Frames are told apart by figure and by source (``src``): each source's frames of a figure
are a stream of their own, so two publishers of one figure make two takes (and a warning),
never one take that jumps between them. A stream ends with its source's goodbye. One take
ends and another starts when the skeleton's layout changes, or when the time starts again
or jumps further than ``max_jump`` seconds and the next frame confirms it; a lone frame that
nothing follows is a stray, dropped and counted, so a stray time never makes a take of 1e9 s.

While recording each take is a journal (see :mod:`trackcore.nodes.journal`); when it ends it
becomes ``<journal name>.trk`` (and ``.bvh`` if asked), written atomically, and the journal
is removed. A storage error (a full disk, a directory made read-only or not writable) is
reported, the journal is kept for ``track recover``, and recording goes on: the frames that
cannot be written are counted, and a new take is tried every :data:`RETRY` seconds. Frames
lost on the wire are counted from the publishers' ``seq`` and stored as ``lost_frames``.
"""

import contextlib
import errno
import shlex
import time
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

from trackcore import formats
from trackcore.bus.messages import GOODBYE
from trackcore.errors import FormatError, TrackError
from trackcore.nodes import journal

RETRY = 1.0
MAX_JUMP = 10.0


@dataclass
class Stream:
    """What one source publishes of one figure: its take, a frame waiting for the next, errors."""

    figure: str
    src: str
    layout: str = None
    take: journal.JournalWriter = None
    last_t: float = None
    lost_before: int = 0
    pending: object = None
    strays: int = 0
    unwritten: int = 0
    blocked_until: float = None
    failures: int = 0
    topic: str = field(init=False)

    def __post_init__(self):
        self.topic = f"frame/{self.figure}"


class Recorder:
    """Records from ``subscriber`` into ``out``; ``report(fields)`` hears of takes, warnings and errors.

    ``report`` gets maps with ``event`` = ``take`` (written), ``error`` (a storage error or a
    take not written: its journal is kept), ``resumed`` (writing again) or ``warning`` (a second
    source of a figure).
    """

    def __init__(self, subscriber, out, *, bvh=False, compress=None, max_jump=MAX_JUMP, report=None):
        self.subscriber = subscriber
        self.out = Path(out)
        _check_writable(self.out)
        self.bvh = bvh
        self.compress = compress
        self.max_jump = max_jump
        self.report = report or (lambda fields: None)
        self.streams = {}
        self.dropped = Counter()
        self.count = 0
        self.kept = []

    @property
    def takes(self):
        """The streams whose take is being written."""
        return [s for s in self.streams.values() if s.take is not None]

    def handle(self, message):
        """Take in one message: a frame goes to its stream (skeletons are held by the subscriber);
        a source's goodbye ends its takes."""
        if message.kind == "heartbeat" and message["state"] == GOODBYE:
            for stream in [s for s in self.streams.values() if s.src == message["src"]]:
                self._close(stream)
                del self.streams[(stream.figure, stream.src)]
        if message.kind != "frame":
            return
        stream = self.streams.get((message.name, message["src"])) or self._new_stream(message)
        if message["layout"] != stream.layout:
            self._end(stream)
            stream.layout = message["layout"]
        t = message["t"]
        if stream.take is not None and self._follows(stream.last_t, t):
            self._drop_pending(stream)
            self._append(stream, message)
        elif stream.pending is not None and self._follows(stream.pending["t"], t):
            first, stream.pending = stream.pending, None
            self._end(stream)
            if self._open(stream, first):
                self._append(stream, first)
            self._append(stream, message)
        else:
            self._drop_pending(stream)
            stream.pending = message

    def sync(self):
        for stream in self.takes:
            try:
                stream.take.sync()
            except OSError as error:
                self._failed(stream, error)

    def finish_all(self):
        """End every stream; return the paths written."""
        return [path for stream in list(self.streams.values()) for path in self._close(stream)]

    def _close(self, stream):
        """End ``stream``: a lone first frame becomes a take of one frame; return the paths written."""
        if stream.pending is not None and stream.take is None:
            first, stream.pending = stream.pending, None
            if self._open(stream, first):
                self._append(stream, first)
        return self._end(stream)

    def _new_stream(self, message):
        stream = self.streams[(message.name, message["src"])] = Stream(message.name, message["src"])
        others = sorted(s.src for s in self.streams.values() if s.figure == message.name and s is not stream)
        if others:
            self.report({"event": "warning", "figure": message.name, "sources": others + [stream.src],
                         "message": f"figure {message.name} is published by {len(others) + 1} sources "
                                    f"({', '.join(others + [stream.src])}): recording a take of each"})
        return stream

    def _follows(self, last, t):
        return last < t <= last + self.max_jump

    def _drop_pending(self, stream):
        if stream.pending is not None:
            stream.pending = None
            stream.strays += 1
            self.dropped["stray"] += 1

    def _open(self, stream, first):
        """Start a take for ``first`` (True), unless storage is failing (False, the frame counted)."""
        now = time.monotonic()
        if stream.blocked_until is not None and now < stream.blocked_until:
            return self._unwritten(stream)
        skeleton = self.subscriber.skeleton(stream.figure, stream.layout)
        try:
            stream.take = journal.create(self.out, stream.figure, skeleton.fields, stream.src)
        except OSError as error:
            stream.blocked_until = now + RETRY
            if not stream.failures:
                self._storage_error(stream, error, None)
            stream.failures += 1
            return self._unwritten(stream)
        if stream.failures:
            self.report({"event": "resumed", "figure": stream.figure, "source": stream.src,
                         "unwritten": stream.unwritten, "journal": str(stream.take.path)})
        stream.blocked_until, stream.failures = None, 0
        self.count += 1
        stream.lost_before = self.subscriber.lost_from[(stream.src, stream.topic)]
        stream.strays = 0
        return True

    def _append(self, stream, message):
        if stream.take is None:
            return self._unwritten(stream)
        try:
            stream.take.append(message, self.subscriber.lost_from[(stream.src, stream.topic)] - stream.lost_before)
        except OSError as error:
            self._failed(stream, error)
            return self._unwritten(stream)
        stream.last_t = message["t"]
        return True

    def _unwritten(self, stream):
        stream.unwritten += 1
        self.dropped["unwritten"] += 1
        return False

    def _failed(self, stream, error):
        """A storage error while writing a take: close it, keep its journal, say so, retry later."""
        take, stream.take = stream.take, None
        with contextlib.suppress(OSError):
            take.close()
        stream.blocked_until = time.monotonic() + RETRY
        stream.failures += 1
        self._storage_error(stream, error, take.path)

    def _storage_error(self, stream, error, kept, what="stopped"):
        """Report ``error``; with ``kept`` (a journal) the take ended and that journal stays for recovery."""
        code = errno.errorcode.get(getattr(error, "errno", None), "")
        reason = (f"{error.strerror or error}" if isinstance(error, OSError) else str(error)) + (
            f" ({code})" if code else "")
        fields = {"event": "error", "figure": stream.figure, "source": stream.src, "errno": code or None,
                  "error": reason}
        if kept is None:
            fields["message"] = (f"cannot start a take of {stream.figure} in {self.out}: {reason}; its frames "
                                 f"are counted as unwritten until a take can start (tried every {RETRY:g} s)")
        else:
            self.kept.append(kept)
            recover = f"track recover {shlex.quote(str(kept))} {shlex.quote(str(kept.with_suffix('.trk')))}"
            fields.update(journal=str(kept), recover=recover, message=(
                f"take of {stream.figure} {what}: {reason}; its journal is kept: `{recover}` salvages it"))
        self.report(fields)

    def _end(self, stream):
        """End the take of ``stream`` (if any; a frame still waiting is a stray) and write it; return the paths."""
        self._drop_pending(stream)
        take, stream.take, stream.last_t = stream.take, None, None
        if take is None:
            return []
        meta = {"figure": stream.figure, "source": stream.src, "frames": take.frames, "lost": take.lost,
                "strays": stream.strays}
        try:
            take.close()
            paths, _ = write_take(take.path, take.path.with_suffix(".trk"), also_bvh=self.bvh,
                                  compress=self.compress)
        except (TrackError, OSError) as error:
            self._storage_error(stream, error, take.path, what="not written")
            return []
        take.path.unlink()
        self.report({"event": "take", "paths": [str(p) for p in paths], **meta})
        return paths


def _check_writable(out):
    """Make ``out`` and check a file can be made in it now, so a recorder never starts where it cannot write."""
    try:
        out.mkdir(parents=True, exist_ok=True)
        probe = out / f".record-probe-{time.time_ns()}"
        probe.touch(exist_ok=False)
        probe.unlink()
    except OSError as error:
        raise FormatError(f"cannot record here: {error.strerror or error}", out) from None


def take_of(journal_path):
    """The take a journal holds, as a Motion whose meta says ``journal_clean`` and ``corrupt_records``
    (skipped: checksum failed); a FormatError when it holds no complete frame."""
    read = journal.read(journal_path)
    if not read.frames:
        raise FormatError("the journal holds no complete frame", journal_path)
    return journal.motion(read, {"journal_clean": read.clean, "corrupt_records": read.corrupt})


def write_take(journal_path, out, also_bvh=False, compress=None):
    """Turn a journal into a motion file ``out`` (any writable format), plus a .bvh if asked.

    ``compress`` (Motion -> Motion) is applied first. Returns the paths written and the motion
    (:func:`take_of`).
    """
    motion = take_of(journal_path)
    if compress is not None:
        motion = compress(motion)
    out = Path(out)
    formats.write(out, motion)
    paths = [out]
    if also_bvh and out.suffix != ".bvh":
        formats.write(out.with_suffix(".bvh"), motion)
        paths.append(out.with_suffix(".bvh"))
    return paths, motion


#: when stopped, the recorder still takes in what arrives until its queue has been empty for
#: DRAIN seconds, or for DRAIN_LIMIT seconds in all (a source that never pauses)
DRAIN, DRAIN_LIMIT = 0.05, 0.5


def record(subscriber, recorder, publisher, stopped):
    """The daemon's loop: receive, journal, sync twice a second, beat; when stopped, take in what has
    arrived, then finish all takes."""
    try:
        while not stopped():
            message = subscriber.recv(0.1)
            if message is not None:
                recorder.handle(message)
            recorder.sync()
            publisher.beat("recording" if recorder.takes else "waiting", takes=len(recorder.takes),
                           skeletons=len(subscriber.skeletons), lost=sum(subscriber.lost.values()),
                           dropped=dict(subscriber.dropped + recorder.dropped))
        deadline = time.monotonic() + DRAIN_LIMIT
        while time.monotonic() < deadline and (message := subscriber.recv(DRAIN)) is not None:
            recorder.handle(message)
    finally:
        recorder.finish_all()
