"""The viewer's side of the bus: definitions on one ordinary socket, each figure's streams conflated.

Skeletons, mesh definitions and heartbeats arrive on one SUB socket with a deep queue
(conflation would lose them). Once a figure's skeleton is known, its ``frame/<figure>``
(and, with a mesh definition, ``mesh/<figure>``) topic gets a SUB socket of its own with
ZMQ_CONFLATE, so whatever the relay has not read yet is only ever the newest message of
that figure. Every message is checked here, so the page only gets frames it can draw.
"""

import asyncio
import secrets
import time
from collections import Counter

import numpy as np
import zmq
import zmq.asyncio

from trackcore.bus import security, wire
from trackcore.errors import HierarchyError
from trackcore.hierarchy import Hierarchy

DEFINITIONS = ("skeleton/", "meshdef/", "heartbeat/")
BROKER_NODE = "bus"
#: the broker beats once a second; this long without a beat means the bus is down
BUS_SILENCE = 2.5


class Feed:
    """Checked bus messages handed to ``deliver(topic, raw_frame)``; :meth:`run` reads until cancelled.

    ``skeletons`` and ``meshdefs`` hold the newest usable definition of each figure (decoded
    messages), ``nodes`` the last heartbeat of each node with its arrival time, ``received``
    and ``dropped`` count messages by kind and by reason, ``skipped`` the frames of each
    figure that never reached the relay (gaps in ``n``: conflated or lost on the way).
    """

    def __init__(self, config, deliver):
        self.config = config
        self.deliver = deliver
        self.skeletons = {}
        self.meshdefs = {}
        self.nodes = {}
        self.received = Counter()
        self.dropped = Counter()
        self.skipped = Counter()
        self._last_n = {}
        self._context = zmq.asyncio.Context()
        self._sockets = {}
        self._readers = set()
        definitions = [t.encode() for t in DEFINITIONS]
        replays = [wire.replay_subscription(secrets.token_hex(8), t) for t in definitions]
        self._open("definitions", definitions + replays, conflate=False)

    def bus_alive(self):
        """True when the broker's heartbeat arrived within the last :data:`BUS_SILENCE` seconds."""
        beat = self.nodes.get(BROKER_NODE)
        return beat is not None and time.monotonic() - beat[1] < BUS_SILENCE

    async def run(self):
        """Read every socket (streams are added as figures appear) until cancelled."""
        try:
            await asyncio.Event().wait()
        finally:
            for reader in self._readers:
                reader.cancel()
            await asyncio.gather(*self._readers, return_exceptions=True)
            for socket in self._sockets.values():
                socket.close(linger=0)
            self._context.term()

    def _open(self, name, subscriptions, conflate):
        socket = self._context.socket(zmq.SUB)
        socket.setsockopt(zmq.LINGER, 0)
        socket.setsockopt(zmq.MAXMSGSIZE, wire.TRANSPORT_LIMIT)
        if conflate:
            socket.setsockopt(zmq.CONFLATE, 1)
        else:
            socket.setsockopt(zmq.RCVHWM, self.config.deep_hwm)
        for subscription in subscriptions:
            socket.setsockopt(zmq.SUBSCRIBE, subscription)
        security.connect(socket, self.config.sub, self.config.keys)
        self._sockets[name] = socket
        reader = asyncio.get_running_loop().create_task(self._read(socket))
        self._readers.add(reader)

    def _stream(self, topic):
        if topic not in self._sockets:
            self._open(topic, [wire.prefix(topic)], conflate=True)

    async def _read(self, socket):
        while True:
            frame = await socket.recv(copy=True)
            try:
                message = wire.decode(frame)
                self._accept(message)
            except wire.WireError as error:
                self.dropped[error.reason] += 1

    def _accept(self, message):
        check = getattr(self, f"_check_{message.kind}", None)
        if check is None:
            raise wire.WireError("foreign", f"{message.topic} is not for the viewer")
        if check(message) is False:
            return
        self.received[message.kind] += 1
        self.deliver(message.topic, message.raw)

    def _check_skeleton(self, message):
        held = self.skeletons.get(message.name)
        if held is not None and held["layout"] == message["layout"]:
            return False
        dofs = message["dofs"]
        if message["figure"] != message.name or not all(isinstance(d, str) for d in dofs):
            raise wire.WireError("bad_field", f"{message.topic}: figure or dofs")
        try:
            hierarchy = Hierarchy.from_dict(message["hierarchy"])
        except (HierarchyError, KeyError, TypeError, ValueError) as error:
            raise wire.WireError("bad_field", f"{message.topic}: hierarchy: {error}") from None
        if list(hierarchy.dofs) != list(dofs):
            raise wire.WireError("bad_field", f"{message.topic}: hierarchy DOFs differ from dofs")
        self.skeletons[message.name] = message
        self._stream(f"frame/{message.name}")

    def _check_frame(self, message):
        skeleton = self.skeletons.get(message.name)
        if skeleton is None or skeleton["layout"] != message["layout"]:
            raise wire.WireError("no_skeleton", message.topic)
        if len(message["values"]) != 8 * len(skeleton["dofs"]):
            raise wire.WireError("bad_length", message.topic)
        keyed = message.get("keyed")
        if keyed is not None and (not isinstance(keyed, bytes) or len(keyed) != len(skeleton["dofs"])):
            raise wire.WireError("bad_field", f"{message.topic}: keyed is not one byte per DOF")
        last = self._last_n.get(message.name)
        if last is not None and message["n"] > last + 1:
            self.skipped[message.name] += message["n"] - last - 1
        self._last_n[message.name] = message["n"]

    def _check_meshdef(self, message):
        held = self.meshdefs.get(message.name)
        if held is not None and held.raw == message.raw:
            return False
        vertices, faces = message["vertices"], message["faces"]
        if message["figure"] != message.name or len(vertices) % 12 or len(faces) % 12:
            raise wire.WireError("bad_length", f"{message.topic}: not float32 / uint32 triples")
        if faces and int(np.frombuffer(faces, "<u4").max()) >= len(vertices) // 12:
            raise wire.WireError("bad_field", f"{message.topic}: a face names a missing vertex")
        self.meshdefs[message.name] = message
        self._stream(f"mesh/{message.name}")

    def _check_mesh(self, message):
        meshdef = self.meshdefs.get(message.name)
        if meshdef is None:
            raise wire.WireError("no_skeleton", f"{message.topic}: no mesh definition")
        if len(message["vertices"]) != len(meshdef["vertices"]):
            raise wire.WireError("bad_length", f"{message.topic}: vertex count differs from meshdef")

    def _check_heartbeat(self, message):
        self.nodes[message["node"]] = (message.fields, time.monotonic())
