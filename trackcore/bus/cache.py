"""The broker's last-value cache: the newest definition of each topic, bounded, expiring with its publisher.

An entry is the newest ``skeleton/*`` or ``meshdef/*`` frame of its topic. The cache holds
at most ``max_entries`` entries and ``max_bytes`` bytes of frames, dropping the least
recently updated first; a frame larger than ``max_bytes`` is not kept. A publisher that
heartbeats is alive while its beats come: ``expire_after`` seconds without one, or its
goodbye (a last heartbeat with state ``gone``), and its entries go. A publisher that never
beats cannot be seen leaving, so its entries stay until the bounds push them out.
"""

import time
from collections import OrderedDict
from dataclasses import dataclass

from trackcore.bus.messages import GOODBYE


@dataclass
class Entry:
    frame: bytes
    src: str


class LastValues:
    """Newest frame per topic within the bounds of a :class:`~trackcore.bus.config.Cache`."""

    def __init__(self, limits, clock=time.monotonic):
        self.limits = limits
        self.entries = OrderedDict()
        self.size = 0
        self.evicted = 0
        self.expired = 0
        self._clock = clock
        self._beats = {}

    def keep(self, message):
        """Hold ``message`` (a decoded definition) as the newest of its topic."""
        frame = message.raw
        self._drop(message.topic)
        if len(frame) > self.limits.max_bytes:
            self.evicted += 1
            return
        self.entries[message.topic] = Entry(frame, message["src"])
        self.size += len(frame)
        while len(self.entries) > self.limits.max_entries or self.size > self.limits.max_bytes:
            self._drop(next(iter(self.entries)))
            self.evicted += 1

    def beat(self, message):
        """A heartbeat: its sender is alive, or gone if the beat says goodbye."""
        src = message["src"]
        if message["state"] == GOODBYE:
            self._beats.pop(src, None)
            self._forget(src)
        else:
            self._beats[src] = self._clock()

    def expire(self):
        """Drop the entries of publishers silent for longer than ``expire_after``."""
        limit = self._clock() - self.limits.expire_after
        for src in [s for s, at in self._beats.items() if at < limit]:
            del self._beats[src]
            self._forget(src)

    def matching(self, prefix):
        """The frames whose bytes start with the subscription ``prefix``."""
        return [entry.frame for entry in self.entries.values() if entry.frame.startswith(prefix)]

    def __len__(self):
        return len(self.entries)

    def __iter__(self):
        return iter(self.entries)

    def _forget(self, src):
        for topic in [t for t, entry in self.entries.items() if entry.src == src]:
            self._drop(topic)
            self.expired += 1

    def _drop(self, topic):
        entry = self.entries.pop(topic, None)
        if entry is not None:
            self.size -= len(entry.frame)
