"""Publishing to the broker: common fields, per-topic ``seq``, retained messages, heartbeats.

The socket is an XPUB connected to the broker's XSUB, so the publisher sees the
subscriptions the broker forwards. A retained message (a skeleton, a mesh definition)
is sent again in answer to a replay subscription that covers it, to that subscriber
alone (see :mod:`trackcore.bus.wire`), and to everyone at the first heartbeat after each
(re)connection to a broker, so a broker that restarts gets every skeleton back from its
publishers without asking. Closing says goodbye (a last heartbeat in state ``gone``), so
the broker forgets this node's retained messages. Sending never blocks: a full queue
drops the message and counts it in ``dropped``. A broker that refuses this node's CURVE
key raises :class:`~trackcore.bus.errors.BusError` from :meth:`beat` and :meth:`serve`.
"""

import contextlib
import os
import time

import zmq

from trackcore.bus import config as bus_config
from trackcore.bus import messages, security, wire
from trackcore.bus.errors import BusError

HEARTBEAT_PERIOD = 1.0
_REPLAY = wire.REPLAY.encode() + b"/"


class Publisher:
    """One node's publishing socket; ``src`` is the node id carried by every message."""

    def __init__(self, node, config=None, *, context=None, linger=1.0):
        config = config or bus_config.load()
        self.src = wire.checked_name(node, "node name")
        self.endpoint = config.pub
        self.sent = 0
        self.dropped = 0
        self._seq = {}
        self._retained = {}
        self._subscriptions = set()
        self._started = time.monotonic()
        self._next_beat = self._started
        self._socket = (context or zmq.Context.instance()).socket(zmq.XPUB)
        self._socket.setsockopt(zmq.SNDHWM, config.publisher_hwm)
        self._socket.setsockopt(zmq.XPUB_NODROP, 1)
        self._socket.setsockopt(zmq.IMMEDIATE, 1)
        self._socket.setsockopt(zmq.LINGER, int(linger * 1000))
        self._handshake = security.Handshake(self._socket, config.pub, config.keys)
        self._connections = 0
        try:
            security.connect(self._socket, config.pub, config.keys)
        except BaseException:
            self.close()
            raise

    def send(self, topic, fields, retain=False):
        """Publish ``fields`` on ``topic``; True if queued, False if dropped (queue full).

        ``stamp`` is the sending time unless ``fields`` has one (the time an event was read).
        """
        seq = self._seq.get(topic, 0)
        self._seq[topic] = seq + 1
        message = {"stamp": time.time_ns(), **fields, "v": wire.VERSION, "src": self.src, "seq": seq}
        frame = wire.encode(topic, message)
        if retain:
            self._retained[topic] = frame
        self.serve()
        return self._send(frame)

    def serve(self):
        """Take in the subscriptions that arrived; answer the replay subscriptions; check the handshakes.

        Every :meth:`send` does this first: asking the socket also makes libzmq apply the
        subscriptions that just arrived, so a frame sent right after a subscriber joined
        reaches it. A node that sends nothing for a while calls :meth:`beat`.
        """
        while security.readable(self._socket):
            subscription = self._socket.recv()
            wanted = subscription[1:]
            if subscription[:1] == b"\x00":
                self._subscriptions.discard(wanted)
            elif wanted.startswith(_REPLAY):
                token, _, covered = wanted[len(_REPLAY):].partition(b"/")
                for frame in self._retained.values():
                    if frame.startswith(covered):
                        self._send(_REPLAY + token + b"/" + frame)
            elif subscription[:1] == b"\x01":
                self._subscriptions.add(wanted)
        if self._handshake.pending():
            self._handshake.check()

    def wanted(self, topic):
        """True if some subscriber, through the broker, subscribes to ``topic`` now."""
        self.serve()
        head = wire.prefix(topic)
        return any(head.startswith(s) for s in self._subscriptions)

    def wait_for_subscriber(self, topic, timeout):
        """Wait up to ``timeout`` seconds until :meth:`wanted` is true; return whether it is."""
        deadline = time.monotonic() + timeout
        while not self.wanted(topic):
            if time.monotonic() >= deadline:
                return False
            self._socket.poll(10)
        return True

    def beat(self, state="running", **stats):
        """Send ``heartbeat/<src>`` if a second has passed since the last one; serve subscriptions."""
        now = time.monotonic()
        if now < self._next_beat:
            self.serve()
            return
        self._next_beat = now + HEARTBEAT_PERIOD
        if self._handshake.check() > self._connections:
            self._resend_after_connecting()
        stats = {"sent": self.sent, "dropped": self.dropped, **stats}
        self.send(f"heartbeat/{self.src}",
                  messages.heartbeat(self.src, os.getpid(), now - self._started, state, stats))

    def _resend_after_connecting(self):
        """Send the retained messages again: a new broker's cache needs them, and libzmq may not
        report the subscriptions a broker hands over when the connection is made."""
        self._connections = self._handshake.succeeded
        for frame in self._retained.values():
            self._send(frame)

    def _send(self, frame):
        try:
            self._socket.send(frame, zmq.NOBLOCK)
        except zmq.Again:
            self.dropped += 1
            return False
        self.sent += 1
        return True

    def close(self):
        """Say goodbye and close the socket, giving queued messages up to ``linger`` seconds to leave."""
        with contextlib.suppress(BusError):
            self.send(f"heartbeat/{self.src}",
                      messages.heartbeat(self.src, os.getpid(), time.monotonic() - self._started, messages.GOODBYE))
        self._handshake.close()
        self._socket.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

