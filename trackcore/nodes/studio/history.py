"""Undo and redo as a list of immutable sequences: undo is a step back, never a reverse edit.

Each step holds the sequence after an edit, its label ("move key", "compress 1 %") and the
original samples drawn under compressed tracks. A run of edits sharing a ``merge`` key
(one mouse drag) makes a single step. Steps share the arrays of the tracks they did not
change, so a step costs what it changed; the oldest steps go when the history holds more
than its byte budget.
"""

import os
from dataclasses import dataclass, field


@dataclass(frozen=True)
class Step:
    label: str
    sequence: object
    originals: dict = field(default_factory=dict)  # track name -> (times, values) before compression
    merge: object = None


def memory_budget(share=0.25):
    """A quarter of the machine's memory (bytes), the default depth limit of a history."""
    try:
        return int(share * os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))
    except (ValueError, OSError, AttributeError):
        return 1 << 30


def _memory(step):
    """What a step holds, as (key, bytes): a Channel by identity (Channels never change, so steps share
    them whole), the other arrays by address (a view of an array is that array)."""
    arrays = [step.sequence.times, *(a for pair in step.originals.values() for a in pair)]
    for array in arrays:
        yield ("array", array.__array_interface__["data"][0], array.nbytes), array.nbytes
    for channel in step.sequence.channels.values():
        yield ("channel", id(channel)), (channel.index.nbytes + channel.values.nbytes + channel.slopes.nbytes
                                         + channel.modes.nbytes)


class History:
    """Steps, the one shown (``position``) and the one that matches the file on disk (``saved``)."""

    def __init__(self, label, sequence, budget=None):
        self.steps = []
        self.position = -1
        self.saved = 0
        self.dropped = 0
        self.budget = memory_budget() if budget is None else budget
        self._held = {}  # what steps hold (see _memory) -> [bytes, number of steps holding it]
        self._bytes = 0
        self._add(Step(label, sequence))

    @property
    def current(self):
        return self.steps[self.position]

    @property
    def sequence(self):
        return self.current.sequence

    @property
    def dirty(self):
        return self.position != self.saved

    def push(self, label, sequence, originals=None, merge=None):
        """Make ``sequence`` the current step; one with the current step's ``merge`` key replaces it."""
        originals = self.current.originals if originals is None else originals
        step = Step(label, sequence, originals, merge)
        while len(self.steps) > self.position + 1:
            self._forget(self.steps.pop())
        if self.saved > self.position:
            self.saved = -1
        if merge is not None and self.position > 0 and self.current.merge == merge:
            if self.saved == self.position:
                self.saved = -1
            self._forget(self.steps.pop())
            self.position -= 1
        self._add(step)
        while self.position > 1 and self._bytes > self.budget:
            self._forget(self.steps.pop(0))
            self.position -= 1
            self.saved -= 1
            self.dropped += 1

    def before(self, merge):
        """The sequence a run of edits with key ``merge`` started from (the current one if none runs)."""
        if merge is not None and self.position > 0 and self.current.merge == merge:
            return self.steps[self.position - 1]
        return self.current

    def undo(self):
        if self.position == 0:
            return False
        self.position -= 1
        return True

    def redo(self):
        if self.position + 1 >= len(self.steps):
            return False
        self.position += 1
        return True

    def go(self, position):
        """Show step ``position`` (undo or redo several at once); False if there is none."""
        if not 0 <= position < len(self.steps):
            return False
        self.position = position
        return True

    def mark_saved(self):
        self.saved = self.position

    def labels(self):
        return [step.label for step in self.steps]

    def nbytes(self):
        """Bytes held by all steps, each shared array counted once."""
        return self._bytes

    def _add(self, step):
        self.steps.append(step)
        self.position = len(self.steps) - 1
        for key, size in _memory(step):
            held = self._held.get(key)
            if held is None:
                held = self._held[key] = [size, 0]
                self._bytes += size
            held[1] += 1

    def _forget(self, step):
        for key, _ in _memory(step):
            held = self._held[key]
            held[1] -= 1
            if held[1] == 0:
                del self._held[key]
                self._bytes -= held[0]
