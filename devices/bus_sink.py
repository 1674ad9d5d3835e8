"""Publishes the daemon's events on the bus: ``input/<device-id>``, plus ``heartbeat/<node>``."""

from trackcore.bus import Publisher
from trackcore.bus.wire import topic_of


class BusSink:
    """A daemon sink: each event becomes one ``input/<device-id>`` message (fields of
    :meth:`trackcore.input.InputEvent.message`); ``tick()`` keeps the heartbeat going."""

    def __init__(self, node="devices", config=None, publisher=None):
        self.publisher = publisher or Publisher(node, config)
        self.devices = set()

    def __call__(self, event):
        if event.kind == "added":
            self.devices.add(event.device)
        elif event.kind == "removed":
            self.devices.discard(event.device)
        self.publisher.send(topic_of("input", event.device), event.message())

    def tick(self):
        self.publisher.beat(devices=sorted(self.devices))

    def close(self):
        self.publisher.close()
