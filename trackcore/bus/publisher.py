"""Publishing to the broker: common fields, per-topic ``seq``, retained messages, heartbeats.

The socket is an XPUB connected to the broker's XSUB, so the publisher sees the
subscriptions the broker forwards: whenever one arrives that covers a retained
message (a skeleton, a mesh definition), that message is sent again, and so it is at
the first heartbeat after each (re)connection. A broker that restarts thus gets every
skeleton back from its publishers without asking. Sending
never blocks: a full queue drops the message and counts it in ``dropped``.
"""

import os
import time

import zmq

from trackcore.bus import config as bus_config
from trackcore.bus import messages, security, wire

HEARTBEAT_PERIOD = 1.0


class Publisher:
    """One node's publishing socket; ``src`` is the node id carried by every message."""

    def __init__(self, node, config=None, *, context=None, linger=1.0):
        config = config or bus_config.load()
        self.src = node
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
        self._connections = self._socket.get_monitor_socket(zmq.EVENT_HANDSHAKE_SUCCEEDED)
        security.connect(self._socket, config.pub, config.keys)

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
        """Take in the subscriptions that arrived; resend the retained messages new ones cover.

        Every :meth:`send` does this first: asking the socket also makes libzmq apply the
        subscriptions that just arrived, so a frame sent right after a subscriber joined
        reaches it. A node that sends nothing for a while calls :meth:`beat`.
        """
        while self._socket.getsockopt(zmq.EVENTS) & zmq.POLLIN:
            subscription = self._socket.recv()
            wanted = subscription[1:]
            if subscription[:1] == b"\x00":
                self._subscriptions.discard(wanted)
            elif subscription[:1] == b"\x01":
                self._subscriptions.add(wanted)
                for frame in self._retained.values():
                    if frame.startswith(wanted):
                        self._send(frame)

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
        if self._connections.poll(0):
            self._resend_after_connecting()
        stats = {"sent": self.sent, "dropped": self.dropped, **stats}
        self.send(f"heartbeat/{self.src}",
                  messages.heartbeat(self.src, os.getpid(), now - self._started, state, stats))

    def _resend_after_connecting(self):
        """Send the retained messages again: libzmq may not report the subscriptions a broker
        hands over when the connection is made, so a new broker could otherwise miss them."""
        while self._connections.poll(0):
            self._connections.recv_multipart()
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
        """Close the socket, giving queued messages up to ``linger`` seconds to leave."""
        self._socket.disable_monitor()
        self._connections.close(linger=0)
        self._socket.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

