"""What one page has still to be sent: one slot per topic, so a slow page gets the newest, never a backlog."""

import asyncio


class Outbox:
    """Latest-only mailbox: putting a message on a topic replaces the unsent one of that topic.

    A replaced message moves to the end, so a figure's new skeleton still goes before the
    frames that follow it. ``replaced`` counts messages superseded before being sent.
    """

    def __init__(self):
        self._slots = {}
        self._ready = asyncio.Event()
        self.replaced = 0

    def put(self, topic, payload):
        """Queue ``payload`` (bytes: a bus frame; str: a relay JSON message) for ``topic``."""
        if self._slots.pop(topic, None) is not None:
            self.replaced += 1
        self._slots[topic] = payload
        self._ready.set()

    async def take(self):
        """Wait for at least one message; return every queued payload, oldest topic first."""
        await self._ready.wait()
        self._ready.clear()
        slots, self._slots = self._slots, {}
        return list(slots.values())
