"""Subscribing through the broker: decoding with limits, skeletons by figure, counted drops and gaps.

A topic ending in ``/`` (or empty) is a prefix: ``"frame/"`` is every figure's frames.
Any other topic is exact. Subscribing to ``frame/<figure>`` or ``mesh/<figure>`` also
subscribes to the matching ``skeleton/`` or ``meshdef/`` topic, since frames cannot be
read without them. With ``latest=True`` (viewers, deformers) each stream topic gets
its own ZMQ_CONFLATE socket, so only the newest frame waits; the rest share one deep
queue, where ``seq`` gaps are counted as lost messages.
"""

import time
from collections import Counter

import zmq

from trackcore.bus import config as bus_config
from trackcore.bus import security, wire

STREAMS = ("frame/", "mesh/")
_NEEDS = {"frame/": "skeleton/", "mesh/": "meshdef/"}


def _subscription(topic):
    return topic.encode() if topic == "" or topic.endswith("/") else wire.prefix(topic)


def _with_definitions(topics):
    topics = list(dict.fromkeys(topics))
    for topic in list(topics):
        for stream, definition in _NEEDS.items():
            if topic.startswith(stream):
                needed = definition + topic[len(stream):]
                if needed not in topics and "" not in topics:
                    topics.append(needed)
    return topics


class Subscriber:
    """Receives decoded, checked :class:`~trackcore.bus.wire.Message` objects.

    ``dropped`` counts unusable messages by reason, ``lost`` counts ``seq`` gaps by
    topic (deep queue only), ``skeletons`` holds the newest skeleton of each figure.
    """

    def __init__(self, topics, config=None, *, latest=False, context=None):
        config = config or bus_config.load()
        context = context or zmq.Context.instance()
        self.endpoint = config.sub
        self.received = 0
        self.dropped = Counter()
        self.lost = Counter()
        self.skeletons = {}
        self._layouts = {}
        self._last_seq = {}
        topics = _with_definitions(topics)
        streams = [t for t in topics if latest and t.startswith(STREAMS)]
        queued = [t for t in topics if t not in streams]
        self._sockets = []
        if queued:
            self._sockets.append(self._open(context, config, queued, conflate=False))
        for topic in streams:
            self._sockets.append(self._open(context, config, [topic], conflate=True))
        self._conflated = set(self._sockets[1:] if queued else self._sockets)
        self._poller = zmq.Poller()
        for socket in self._sockets:
            self._poller.register(socket, zmq.POLLIN)

    def _open(self, context, config, topics, conflate):
        socket = context.socket(zmq.SUB)
        socket.setsockopt(zmq.LINGER, 0)
        socket.setsockopt(zmq.MAXMSGSIZE, wire.TRANSPORT_LIMIT)
        if conflate:
            socket.setsockopt(zmq.CONFLATE, 1)
        else:
            socket.setsockopt(zmq.RCVHWM, config.deep_hwm)
        for topic in topics:
            socket.setsockopt(zmq.SUBSCRIBE, _subscription(topic))
        security.connect(socket, config.sub, config.keys)
        return socket

    def recv(self, timeout=None):
        """The next usable message, or None after ``timeout`` seconds (None: wait for ever)."""
        deadline = None if timeout is None else time.monotonic() + timeout
        while True:
            for socket in self._sockets:
                try:
                    frame = socket.recv(zmq.NOBLOCK)
                except zmq.Again:
                    continue
                message = self._accept(frame, counts_gaps=socket not in self._conflated)
                if message is not None:
                    return message
                break
            else:
                left = None if deadline is None else deadline - time.monotonic()
                if left is not None and left <= 0:
                    return None
                self._poller.poll(None if left is None else max(1, int(left * 1000)))

    def messages(self, duration):
        """Every usable message that arrives within ``duration`` seconds."""
        deadline = time.monotonic() + duration
        while (left := deadline - time.monotonic()) > 0:
            message = self.recv(left)
            if message is not None:
                yield message

    def _accept(self, frame, counts_gaps):
        try:
            message = wire.decode(frame)
        except wire.WireError as error:
            self.dropped[error.reason] += 1
            return None
        if counts_gaps:
            self._count_gap(message)
        if message.kind == "skeleton":
            return self._accept_skeleton(message)
        if message.kind == "frame":
            dofs = self._layouts.get((message.name, message["layout"]))
            if dofs is None:
                self.dropped["no_skeleton"] += 1
                return None
            if len(message["values"]) != 8 * dofs or len(message.get("keyed", b"\0" * dofs)) != dofs:
                self.dropped["bad_length"] += 1
                return None
        self.received += 1
        return message

    def _accept_skeleton(self, message):
        dofs = message["dofs"]
        if message["figure"] != message.name or not all(isinstance(d, str) for d in dofs):
            self.dropped["bad_field"] += 1
            return None
        key = (message.name, message["layout"])
        if key in self._layouts:
            return None
        self._layouts[key] = len(dofs)
        self.skeletons[message.name] = message
        self.received += 1
        return message

    def _count_gap(self, message):
        key = (message["src"], message.topic)
        seq, last = message["seq"], self._last_seq.get(key)
        if last is not None and seq == last:
            return
        if last is not None and seq > last + 1:
            self.lost[message.topic] += seq - last - 1
        self._last_seq[key] = seq

    def close(self):
        for socket in self._sockets:
            socket.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

