"""A spacenavd-compatible UNIX socket server, so programs built on libspnav work unchanged.

The wire protocol (little-endian on x86, native ``int32``): a client starts in protocol 0,
where the daemon sends 8-int events and the client may send a float sensitivity; it
switches by sending ``0x7faa5500 | version``, answered with the version granted (1). In
protocol 1 requests and replies are 8 ints (type | 0x7faa0000, 6 data, status) and events
carry device notices too. Unlike spacenavd, every client gets the events of every device.
"""

import logging
import os
import socket
import struct
import time

import numpy as np

log = logging.getLogger(__name__)

PACKET = struct.Struct("=8i")
REQ_TAG = 0x7FAA0000
CHANGE_PROTO = 0x5500
MAX_PROTO = 1
UEV_MOTION, UEV_PRESS, UEV_RELEASE, UEV_DEV = 0, 1, 2, 3
EVMASK_MOTION, EVMASK_BUTTON, EVMASK_DEV = 0x01, 0x02, 0x04
DEV_ADD, DEV_REMOVE = 0, 1
CHUNK = 24
CONTINUED = 0x10000

SET_NAME, SET_SENS, GET_SENS, SET_EVMASK, GET_EVMASK = 0x1000, 0x1001, 0x1002, 0x1003, 0x1004
DEV_NAME, DEV_PATH, DEV_NAXES, DEV_NBUTTONS, DEV_USBID, DEV_TYPE = range(0x2000, 0x2006)
GCFG_SENS = 0x3001


def _float_bits(value):
    return struct.unpack("=i", struct.pack("=f", value))[0]


def _bits_float(bits):
    return struct.unpack("=f", struct.pack("=i", bits))[0]


class Client:
    def __init__(self, sock):
        self.sock = sock
        self.proto = 0
        self.sensitivity = 1.0
        self.evmask = EVMASK_MOTION | EVMASK_BUTTON
        self.pending = b""
        self.name = b""

    def send(self, *packets):
        try:
            self.sock.sendall(b"".join(packets))
            return True
        except (BlockingIOError, OSError):
            return False


class SpnavServer:
    """Listens on ``path``; the daemon calls ``accept``/``receive`` when sockets are readable and
    ``publish(event, identity)`` for each processed event."""

    def __init__(self, path, devices):
        self.path = path
        self.devices = devices
        self.clients = {}
        self._last_motion = {}
        self._numbers = {}
        if os.path.exists(path):
            os.unlink(path)
        self.listener = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        self.listener.bind(path)
        self.listener.listen(8)
        self.listener.setblocking(False)

    def sockets(self):
        """The listening socket and every client socket, for the daemon's select."""
        return [self.listener] + [client.sock for client in self.clients.values()]

    def accept(self):
        try:
            sock, _ = self.listener.accept()
        except BlockingIOError:
            return None
        sock.setblocking(False)
        self.clients[sock.fileno()] = Client(sock)
        return sock

    def readable(self, sock):
        """Serve a readable socket: a new connection, or a client's request."""
        if sock is self.listener:
            self.accept()
        elif sock.fileno() in self.clients:
            self.receive(sock.fileno())

    def receive(self, fd):
        """Handle what a client sent; False when it hung up."""
        client = self.clients[fd]
        try:
            data = client.sock.recv(4096)
        except BlockingIOError:
            return True
        except OSError:
            data = b""
        if not data:
            self.drop(fd)
            return False
        client.pending += data
        while True:
            size = 4 if client.proto == 0 else PACKET.size
            if len(client.pending) < size:
                return True
            chunk, client.pending = client.pending[:size], client.pending[size:]
            if client.proto == 0:
                self._protocol0(client, chunk)
            else:
                self._request(client, list(PACKET.unpack(chunk)))

    def drop(self, fd):
        client = self.clients.pop(fd, None)
        if client:
            client.sock.close()

    def _protocol0(self, client, chunk):
        (word,) = struct.unpack("=i", chunk)
        if word & ~0xFF == REQ_TAG | CHANGE_PROTO:
            client.proto = min(word & 0xFF, MAX_PROTO)
            client.send(struct.pack("=i", REQ_TAG | CHANGE_PROTO | client.proto))
            if client.proto > 0:
                client.evmask = EVMASK_MOTION | EVMASK_BUTTON | EVMASK_DEV
            return
        value = _bits_float(word)
        if np.isfinite(value):
            client.sensitivity = value

    def _request(self, client, packet):
        kind, data = packet[0] & 0xFFFF, packet[1:]
        device = self.current_device()

        def reply(*values, status=0):
            out = list(values) + [0] * (6 - len(values))
            client.send(PACKET.pack(packet[0], *out[:6], status))

        if kind == SET_NAME:
            client.name += struct.pack("=6i", *data[:6])[: min(CHUNK, data[6] & 0xFFFF)]
            if (data[6] & 0xFFFF) <= CHUNK:
                log.info("spacenavd client: %s", client.name.decode(errors="replace"))
        elif kind == SET_SENS:
            value = _bits_float(data[0])
            if np.isfinite(value):
                client.sensitivity = value
                reply(*data[:6])
            else:
                reply(*data[:6], status=-1)
        elif kind == GET_SENS:
            reply(_float_bits(client.sensitivity))
        elif kind == SET_EVMASK:
            client.evmask = data[0]
            reply(data[0])
        elif kind == GET_EVMASK:
            reply(client.evmask)
        elif kind in (DEV_NAME, DEV_PATH):
            if device is None:
                reply(status=-1)
            else:
                self._send_text(client, packet[0], device.name if kind == DEV_NAME else device.path)
        elif kind in (DEV_NAXES, DEV_NBUTTONS, DEV_TYPE) and device is not None:
            reply({DEV_NAXES: 6, DEV_NBUTTONS: device.buttons, DEV_TYPE: device.devtype}[kind])
        elif kind == DEV_USBID and device is not None and all(device.usbid):
            reply(*device.usbid)
        elif kind == GCFG_SENS:
            reply(_float_bits(1.0))
        else:
            reply(*data[:6], status=-1)

    def _send_text(self, client, rtype, text):
        raw = text.encode()
        remaining = len(raw)
        first = True
        while True:
            chunk = raw[:CHUNK].ljust(CHUNK, b"\0")
            raw = raw[CHUNK:]
            status = remaining | (0 if first else CONTINUED)
            client.send(PACKET.pack(rtype, *struct.unpack("=6i", chunk), status))
            first = False
            remaining -= CHUNK
            if remaining <= 0:
                return

    def current_device(self):
        """The device spacenavd-style queries describe: the most recently active, else the first by path."""
        devices = self.devices()
        if not devices:
            return None
        active = [d for d in devices if d.device_id in self._last_motion]
        if active:
            return max(active, key=lambda d: self._last_motion[d.device_id])
        return min(devices, key=lambda d: d.path)

    def publish(self, event, identity):
        """Forward one processed event to every client, as spacenavd packets."""
        packets = []
        if event.kind == "motion":
            now = time.monotonic()
            previous = self._last_motion.get(event.device, now)
            self._last_motion[event.device] = now
            values = [int(v) for v in event.motion]
            packets = [(EVMASK_MOTION, values, int((now - previous) * 1000))]
        elif event.kind == "button":
            packets = [(EVMASK_BUTTON, [UEV_PRESS, n], None) for n in event.pressed]
            packets += [(EVMASK_BUTTON, [UEV_RELEASE, n], None) for n in event.released]
        elif event.kind in ("added", "removed") and identity is not None:
            op = DEV_ADD if event.kind == "added" else DEV_REMOVE
            number = self._numbers.setdefault(event.device, len(self._numbers))
            packets = [(EVMASK_DEV, [UEV_DEV, op, number, identity.devtype, *identity.usbid], None)]
            if event.kind == "removed":
                self._last_motion.pop(event.device, None)
        for fd, client in list(self.clients.items()):
            out = []
            for mask, values, period in packets:
                if not client.evmask & mask:
                    continue
                if period is not None:
                    sens = np.float32(client.sensitivity)
                    scaled = [int(np.float32(v) * sens) for v in values]
                    out.append(PACKET.pack(UEV_MOTION, *scaled, period))
                else:
                    out.append(PACKET.pack(*(values + [0] * (8 - len(values)))))
            if out and not client.send(*out):
                self.drop(fd)

    def close(self):
        for fd in list(self.clients):
            self.drop(fd)
        self.listener.close()
        try:
            os.unlink(self.path)
        except OSError:
            pass
