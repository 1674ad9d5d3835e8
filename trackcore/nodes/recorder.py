"""The recorder daemon: journals every frame of the figures it hears, writes takes when stopped.

One take per figure, skeleton and stream: a new layout for a figure, or frames whose
time starts again, close its take and start another. While recording, each take is a journal (see :mod:`trackcore.nodes.journal`);
on stop it becomes ``<figure>-<stamp>-<k>.trk`` (and ``.bvh`` if asked), written
atomically, and the journal is removed. Frames lost on the wire are counted from the
publishers' ``seq`` and stored in the take's metadata as ``lost_frames``.
"""

import time
from dataclasses import dataclass
from pathlib import Path

from trackcore import formats
from trackcore.errors import FormatError, TrackError
from trackcore.nodes import journal


@dataclass
class Take:
    writer: journal.JournalWriter
    topic: str
    lost_before: int


class Recorder:
    """Records from ``subscriber`` into ``out``; ``on_take(path, take_meta)`` hears of each take."""

    def __init__(self, subscriber, out, *, bvh=False, compress=None, on_take=None):
        self.subscriber = subscriber
        self.out = Path(out)
        try:
            self.out.mkdir(parents=True, exist_ok=True)
        except OSError as error:
            raise FormatError(f"cannot record here: {error.strerror or error}", out) from None
        self.bvh = bvh
        self.compress = compress
        self.on_take = on_take or (lambda path, meta: None)
        self.takes = {}
        self.count = 0

    def handle(self, message):
        """Journal one message: a skeleton opens a take, a frame is appended to its figure's take.

        A frame whose time does not follow the take's last one starts a new stream (a
        restarted player, a reset generator): the take is closed and a new one opened.
        """
        if message.kind == "skeleton":
            self._open(message.name, message.fields)
        elif message.kind == "frame" and message.name in self.takes:
            take = self.takes[message.name]
            if message["layout"] != take.writer.skeleton["layout"]:
                return
            if not take.writer.append(message, self.subscriber.lost[take.topic] - take.lost_before):
                take = self._open(message.name, take.writer.skeleton)
                take.writer.append(message, 0)

    def _open(self, figure, skeleton):
        self.finish(figure)
        self.count += 1
        path = self.out / f"{figure}-{time.strftime('%Y%m%d-%H%M%S')}-{self.count}.journal"
        topic = f"frame/{figure}"
        take = self.takes[figure] = Take(journal.JournalWriter(path, skeleton), topic, self.subscriber.lost[topic])
        return take

    def sync(self):
        for take in self.takes.values():
            take.writer.sync()

    def finish(self, figure):
        """Close the take of ``figure`` (if any) and write it; return the paths written.

        A take that cannot be written (a skeleton whose hierarchy is ill-formed) is reported
        to ``on_take`` with its ``error``, and its journal is kept.
        """
        take = self.takes.pop(figure, None)
        if take is None:
            return []
        take.writer.close()
        if not take.writer.frames:
            take.writer.path.unlink()
            return []
        meta = {"figure": figure, "frames": take.writer.frames, "lost": take.writer.lost}
        try:
            paths, _ = write_take(take.writer.path, take.writer.path.with_suffix(".trk"),
                                  also_bvh=self.bvh, compress=self.compress)
        except TrackError as error:
            self.on_take([], {**meta, "error": str(error), "journal": str(take.writer.path)})
            return []
        take.writer.path.unlink()
        self.on_take(paths, meta)
        return paths

    def finish_all(self):
        return [path for figure in list(self.takes) for path in self.finish(figure)]


def write_take(journal_path, out, also_bvh=False, compress=None):
    """Turn a journal into a motion file ``out`` (any writable format), plus a .bvh if asked.

    ``compress`` (Motion -> Motion) is applied first. Returns the paths written and the motion.
    """
    skeleton, frames, clean = journal.read(journal_path)
    motion = journal.motion(skeleton, frames, {"journal_clean": clean})
    if compress is not None:
        motion = compress(motion)
    out = Path(out)
    formats.write(out, motion)
    paths = [out]
    if also_bvh and out.suffix != ".bvh":
        formats.write(out.with_suffix(".bvh"), motion)
        paths.append(out.with_suffix(".bvh"))
    return paths, motion


def record(subscriber, recorder, publisher, stopped):
    """The daemon's loop: receive, journal, sync twice a second, beat; finish all takes at the end."""
    try:
        while not stopped():
            message = subscriber.recv(0.1)
            if message is not None:
                recorder.handle(message)
            recorder.sync()
            publisher.beat("recording" if recorder.takes else "waiting",
                           takes=len(recorder.takes), lost=sum(subscriber.lost.values()))
    finally:
        recorder.finish_all()
