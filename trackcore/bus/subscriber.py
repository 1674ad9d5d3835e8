"""Subscribing through the broker: decoding with limits, skeletons by figure, counted drops and gaps.

A topic ending in ``/`` (or empty) is a prefix: ``"frame/"`` is every figure's frames.
Any other topic is exact. Subscribing to ``frame/<figure>`` or ``mesh/<figure>`` also
subscribes to the matching ``skeleton/`` or ``meshdef/`` topic, since frames cannot be
read without them, and asks for the replay of those definitions, to this subscriber
alone (under a token of its own). With ``latest=True`` (viewers, deformers) each stream
topic gets its own ZMQ_CONFLATE socket, so only the newest frame waits; the rest share
one deep queue, where ``seq`` gaps are counted as lost messages. Frames with a value
that is not finite are dropped (``non_finite``). A broker that refuses this node's CURVE
key raises :class:`~trackcore.bus.errors.BusError` from :meth:`Subscriber.recv`.
"""

import secrets
import time
from collections import Counter, OrderedDict

import numpy as np
import zmq

from trackcore.bus import config as bus_config
from trackcore.bus import security, wire

STREAMS = ("frame/", "mesh/")
_NEEDS = {"frame/": "skeleton/", "mesh/": "meshdef/"}
#: skeletons held per subscriber (figure and layout); the oldest goes first past this
LAYOUTS_KEPT = 1024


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


def _finite(data):
    """True if the little-endian float64 bytes ``data`` hold no NaN and no infinity.

    A scan of the high bytes first (a byte 0x7f or 0xff there means a magnitude of at least
    2**1008, which NaN and infinities have): only then does numpy need to look.
    """
    high = data[7::8]
    if b"\x7f" not in high and b"\xff" not in high:
        return True
    return bool(np.isfinite(np.frombuffer(data, "<f8")).all())


def _replays(topics, token):
    """Replay subscriptions for the topics that cover definitions (the broker and publishers answer them)."""
    return [wire.replay_subscription(token, _subscription(t)) for t in topics
            if t == "" or t.startswith(wire.DEFINITIONS)]


class Subscriber:
    """Receives decoded, checked :class:`~trackcore.bus.wire.Message` objects.

    ``dropped`` counts unusable messages by reason, ``lost`` counts ``seq`` gaps by
    topic and ``lost_from`` by (``src``, topic) (deep queue only), ``skeletons`` holds
    the newest skeleton of each figure and :meth:`skeleton` any recent one by layout.
    """

    def __init__(self, topics, config=None, *, latest=False, context=None):
        config = config or bus_config.load()
        context = context or zmq.Context.instance()
        self.endpoint = config.sub
        self.token = secrets.token_hex(8)
        self.received = 0
        self.dropped = Counter()
        self.lost = Counter()
        self.lost_from = Counter()
        self.skeletons = {}
        self._layouts = OrderedDict()
        self._last_seq = {}
        topics = _with_definitions(topics)
        streams = [t for t in topics if latest and t.startswith(STREAMS)]
        queued = [t for t in topics if t not in streams]
        self._sockets, self._handshakes = [], []
        try:
            if queued:
                self._open(context, config, [_subscription(t) for t in queued] + _replays(queued, self.token))
            for topic in streams:
                self._open(context, config, [_subscription(topic)], conflate=True)
        except BaseException:
            self.close()
            raise
        self._conflated = set(self._sockets[1:] if queued else self._sockets)
        self._poller = zmq.Poller()
        for socket in self._sockets:
            self._poller.register(socket, zmq.POLLIN)
        for handshake in self._handshakes:
            self._poller.register(handshake.monitor, zmq.POLLIN)

    def _open(self, context, config, subscriptions, conflate=False):
        socket = context.socket(zmq.SUB)
        self._sockets.append(socket)
        socket.setsockopt(zmq.LINGER, 0)
        socket.setsockopt(zmq.MAXMSGSIZE, wire.TRANSPORT_LIMIT)
        if conflate:
            socket.setsockopt(zmq.CONFLATE, 1)
        else:
            socket.setsockopt(zmq.RCVHWM, config.deep_hwm)
        for subscription in subscriptions:
            socket.setsockopt(zmq.SUBSCRIBE, subscription)
        self._handshakes.append(security.Handshake(socket, config.sub, config.keys))
        security.connect(socket, config.sub, config.keys)

    def skeleton(self, figure, layout):
        """The skeleton message of ``figure`` with ``layout`` if this subscriber holds it, else None."""
        return self._layouts.get((figure, layout))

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
                for handshake in self._handshakes:
                    handshake.check()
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
        if message.replay not in (None, self.token):
            return None
        if counts_gaps:
            self._count_gap(message)
        if message.kind == "skeleton":
            return self._accept_skeleton(message)
        if message.kind == "frame" and not self._usable_frame(message):
            return None
        self.received += 1
        return message

    def _usable_frame(self, message):
        fields = message.fields
        skeleton = self._layouts.get((message.name, fields["layout"]))
        if skeleton is None:
            self.dropped["no_skeleton"] += 1
            return False
        dofs, values, velocities = len(skeleton.fields["dofs"]), fields["values"], fields.get("velocities")
        if len(values) != 8 * dofs or len(fields.get("keyed", b"\0" * dofs)) != dofs:
            self.dropped["bad_length"] += 1
            return False
        if not _finite(values) or (velocities is not None and not _finite(velocities)):
            self.dropped["non_finite"] += 1
            return False
        return True

    def _accept_skeleton(self, message):
        if not all(isinstance(d, str) for d in message["dofs"]):
            self.dropped["bad_field"] += 1
            return None
        key = (message.name, message["layout"])
        if key in self._layouts:
            return None
        self._layouts[key] = message
        if len(self._layouts) > LAYOUTS_KEPT:
            self._layouts.popitem(last=False)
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
            self.lost_from[key] += seq - last - 1
        self._last_seq[key] = seq

    def close(self):
        for handshake in self._handshakes:
            handshake.close()
        for socket in self._sockets:
            socket.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

