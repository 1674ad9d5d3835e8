"""The broker: libzmq's steerable XSUB/XPUB proxy, plus replay of the last definitions.

The proxy moves every message in C, in its own thread. Beside it, on inproc
endpoints of the same two sockets, two small sockets keep the newest ``skeleton/*``
and ``meshdef/*`` message of each topic, with the heartbeats that say whose are still
alive (a SUB on the XPUB side, subscribed before any client can connect; see
:mod:`trackcore.bus.cache`), and replay them when a replay subscription
``replay/<token>/<prefix>`` arrives (an XPUB on the XSUB side, which the proxy
forwards every subscription to because the public XPUB is verbose). A replay goes out
under ``replay/<token>/``, which only the subscriber that asked has subscribed to.
"""

import os
import threading
import time
import uuid

import zmq

from trackcore.bus import messages, security, wire
from trackcore.bus.cache import LastValues
from trackcore.bus.errors import BusError

WATCHED = (*wire.DEFINITIONS, "heartbeat/")
NODE = "bus"
_REPLAY = b"\x01" + wire.REPLAY.encode() + b"/"


class Broker:
    """A running broker; :meth:`run` serves until :meth:`stop` (safe from a signal handler)."""

    def __init__(self, config):
        self.config = config
        self.cached = LastValues(config.cache)
        self.dropped = 0
        self._stopping = threading.Event()
        self._context = zmq.Context()
        inner = uuid.uuid4().hex
        self._inproc_in, self._inproc_out = f"inproc://in-{inner}", f"inproc://out-{inner}"
        self._frontend = self._context.socket(zmq.XSUB)
        self._backend = self._context.socket(zmq.XPUB)
        self._backend.setsockopt(zmq.XPUB_VERBOSE, 1)
        self._backend.setsockopt(zmq.SNDHWM, config.broker_hwm)
        self._frontend.setsockopt(zmq.RCVHWM, config.broker_hwm)
        self._frontend.setsockopt(zmq.MAXMSGSIZE, wire.TRANSPORT_LIMIT)
        for socket in (self._frontend, self._backend):
            socket.setsockopt(zmq.LINGER, 0)
        try:
            self._authenticator = security.server(
                self._context, (self._frontend, self._backend), (config.pub, config.sub), config.keys)
            self._frontend.bind(config.pub)
            self._backend.bind(config.sub)
        except zmq.ZMQError as error:
            self._close()
            raise BusError(f"cannot bind the bus ({config.pub}, {config.sub}): {error}") from None
        except BaseException:
            self._close()
            raise
        self._frontend.bind(self._inproc_in)
        self._backend.bind(self._inproc_out)
        self._cache = self._context.socket(zmq.SUB)
        self._cache.setsockopt(zmq.LINGER, 0)
        for head in WATCHED:
            self._cache.setsockopt(zmq.SUBSCRIBE, head.encode())
        self._cache.connect(self._inproc_out)
        for _ in WATCHED:
            self._frontend.send(self._backend.recv())

    def run(self):
        """Serve until stopped; return 0."""
        control = self._context.socket(zmq.PAIR)
        control.bind(f"inproc://control-{id(self)}")
        steer = self._context.socket(zmq.PAIR)
        steer.connect(f"inproc://control-{id(self)}")
        proxy = threading.Thread(target=self._proxy, args=(steer,), name="bus-proxy", daemon=True)
        proxy.start()
        cache = self._cache
        replay = self._context.socket(zmq.XPUB)
        for socket in (replay, control):
            socket.setsockopt(zmq.LINGER, 0)
        replay.setsockopt(zmq.XPUB_VERBOSE, 1)
        replay.connect(self._inproc_in)
        poller = zmq.Poller()
        poller.register(cache, zmq.POLLIN)
        poller.register(replay, zmq.POLLIN)
        started, next_beat, seq = time.monotonic(), 0.0, 0
        try:
            while not self._stopping.is_set():
                poller.poll(100)
                while cache.getsockopt(zmq.EVENTS) & zmq.POLLIN:
                    self._keep(cache.recv())
                while replay.getsockopt(zmq.EVENTS) & zmq.POLLIN:
                    self._replay(replay, replay.recv())
                self.cached.expire()
                if time.monotonic() >= next_beat:
                    next_beat = time.monotonic() + 1.0
                    beat = messages.heartbeat(NODE, os.getpid(), time.monotonic() - started, "running", {
                        "cached": len(self.cached), "cached_bytes": self.cached.size,
                        "evicted": self.cached.evicted, "expired": self.cached.expired, "dropped": self.dropped})
                    replay.send(wire.encode(f"heartbeat/{NODE}", {
                        "v": wire.VERSION, "src": NODE, "seq": seq, "stamp": time.time_ns(), **beat}))
                    seq += 1
        finally:
            control.send(b"TERMINATE")
            proxy.join(5)
            for socket in (replay, control, steer):
                socket.close()
            self._close()
        return 0

    def stop(self):
        self._stopping.set()

    def _proxy(self, steer):
        zmq.proxy_steerable(self._frontend, self._backend, None, steer)

    def _keep(self, frame):
        try:
            message = wire.decode(frame)
        except wire.WireError:
            self.dropped += 1
            return
        if message.kind == "heartbeat":
            self.cached.beat(message)
        else:
            self.cached.keep(message)

    def _replay(self, replay, subscription):
        """Answer ``replay/<token>/<prefix>``: the cached frames under that prefix, to that token alone."""
        if not subscription.startswith(_REPLAY):
            return
        token, _, wanted = subscription[len(_REPLAY):].partition(b"/")
        for frame in self.cached.matching(wanted):
            replay.send(wire.replayed(token.decode(errors="replace"), frame))

    def _close(self):
        if getattr(self, "_authenticator", None):
            self._authenticator.stop()
        for socket in (self._frontend, self._backend, getattr(self, "_cache", None)):
            if socket is not None:
                socket.close()
        self._context.term()
