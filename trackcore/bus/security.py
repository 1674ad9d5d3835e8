"""CURVE encryption and authentication with :mod:`zmq.auth`; plain text only on loopback.

The broker is the CURVE server: it needs its secret key and a directory of the public
keys of the clients it admits. Clients need the broker's public key and their own
secret key. Any endpoint that is not local (see :func:`trackcore.bus.config.is_local`)
refuses to work without them. A client watches its handshakes (:class:`Handshake`), so a
refused key is said at once instead of a node running and receiving nothing.
"""

import os
from pathlib import Path

import zmq
import zmq.auth
from zmq.auth.thread import ThreadAuthenticator
from zmq.utils.monitor import recv_monitor_message

from trackcore.bus import wire
from trackcore.bus.config import is_local
from trackcore.bus.errors import BusError
from trackcore.errors import ParameterError


_CERTIFICATE = """#   ZeroMQ CURVE {kind} Certificate, made by `track keys`
#   {advice}

metadata
curve
    public-key = "{public}"
{secret}"""


def make_keypair(directory, name):
    """Write ``name.key`` (public) and ``name.key_secret`` into ``directory``; return both paths.

    Both are ZeroMQ certificate files. Each is created anew (never over an existing file), the
    secret one readable by its owner alone from its first byte.
    """
    directory = Path(directory)
    wire.checked_name(name, "--name")
    public, secret = (directory / f"{name}{ext}" for ext in (".key", ".key_secret"))
    public_key, secret_key = (key.decode() for key in zmq.curve_keypair())
    try:
        directory.mkdir(parents=True, exist_ok=True)
        _create(secret, 0o600, _CERTIFICATE.format(
            kind="**Secret**", advice="keep it private: never give this file to anyone",
            public=public_key, secret=f'    secret-key = "{secret_key}"\n'))
        try:
            _create(public, 0o644, _CERTIFICATE.format(
                kind="Public", advice="give this file to the broker (its authorized directory) or its clients",
                public=public_key, secret=""))
        except BaseException:
            secret.unlink()
            raise
    except FileExistsError as error:
        raise ParameterError(f"{error.filename} exists already; choose another --name or directory") from None
    except OSError as error:
        raise ParameterError(f"cannot write keys into {directory}: {error.strerror or error}") from None
    return public, secret


def _create(path, mode, text):
    """Write ``text`` into the new file ``path`` (O_EXCL), created with ``mode`` (less the umask)."""
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, mode)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as handle:
            handle.write(text)
            handle.flush()
            os.fsync(handle.fileno())
    except BaseException:
        path.unlink()
        raise


def _load(path, need_secret):
    if not path:
        return None
    try:
        public, secret = zmq.auth.load_certificate(path)
    except (OSError, ValueError) as error:
        raise ParameterError(f"cannot read CURVE key {path}: {error}") from None
    if need_secret and secret is None:
        raise ParameterError(f"{path} holds no secret key (use the .key_secret file)")
    return public, secret


def server(context, sockets, endpoints, keys):
    """Make ``sockets`` CURVE servers if keys are set; refuse non-local endpoints without them.

    Returns the started authenticator (stop it on exit) or None when running in plain text.
    """
    if not keys.server_secret:
        exposed = [e for e in endpoints if not is_local(e)]
        if exposed:
            raise ParameterError(
                f"refusing to bind {', '.join(exposed)} without CURVE keys: "
                "make them with `track keys`, then set --secret and --authorized")
        return None
    if not keys.authorized or not Path(keys.authorized).is_dir():
        raise ParameterError("CURVE needs a directory of authorized client public keys (--authorized)")
    public, secret = _load(keys.server_secret, need_secret=True)
    authenticator = ThreadAuthenticator(context)
    authenticator.start()
    authenticator.configure_curve(domain="*", location=keys.authorized)
    for socket in sockets:
        socket.curve_secretkey = secret
        socket.curve_publickey = public
        socket.curve_server = True
    return authenticator


def connect(socket, endpoint, keys):
    """Connect ``socket`` to the broker, as a CURVE client if keys are set (required if remote)."""
    if not (keys.server_public and keys.client_secret):
        if not is_local(endpoint):
            raise ParameterError(
                f"refusing to connect to {endpoint} without CURVE keys "
                "(set TRACK_BUS_SERVER_PUBLIC and TRACK_BUS_CLIENT_SECRET)")
    else:
        server_public, _ = _load(keys.server_public, need_secret=False)
        public, secret = _load(keys.client_secret, need_secret=True)
        socket.curve_serverkey = server_public
        socket.curve_publickey = public
        socket.curve_secretkey = secret
    try:
        socket.connect(endpoint)
    except zmq.ZMQError as error:
        raise BusError(f"cannot connect to {endpoint}: {error}") from None


_EVENTS, _POLLIN = int(zmq.EVENTS), int(zmq.POLLIN)  # plain ints: pyzmq's flag enums cost a microsecond a test


def readable(socket):
    """True if ``socket`` holds a message to read now (no system call; asked before every send)."""
    return bool(socket.getsockopt(_EVENTS) & _POLLIN)


_WATCHED = zmq.EVENT_HANDSHAKE_SUCCEEDED | zmq.EVENT_HANDSHAKE_FAILED_NO_DETAIL \
    | zmq.EVENT_HANDSHAKE_FAILED_PROTOCOL | zmq.EVENT_HANDSHAKE_FAILED_AUTH


#: CURVE handshakes cut short in a row, without a reason given, that mean a wrong broker key
#: (one alone may be a connection lost at the wrong moment, as when a broker restarts)
CUT_SHORT = 3


class Handshake:
    """The handshakes of a client socket with the broker, read from its zmq socket monitor.

    Make it before connecting. :meth:`check` counts the successful handshakes (one per
    (re)connection) and raises :class:`BusError` when the broker refused one, saying why.
    """

    def __init__(self, socket, endpoint, keys):
        self.endpoint = endpoint
        self.curve = bool(keys.server_public and keys.client_secret)
        self.succeeded = 0
        self._cut_short = 0
        self._socket = socket
        self.monitor = socket.get_monitor_socket(_WATCHED)

    def pending(self):
        """True if the monitor holds events not read yet (cheap: no system call)."""
        return readable(self.monitor)

    def check(self):
        """Read the monitor's events; return the handshakes that succeeded so far, or raise BusError."""
        while self.pending():
            event = recv_monitor_message(self.monitor)
            if event["event"] == zmq.EVENT_HANDSHAKE_SUCCEEDED:
                self.succeeded += 1
                self._cut_short = 0
            elif event["event"] != zmq.EVENT_HANDSHAKE_FAILED_NO_DETAIL:
                raise BusError(self._explain(event["event"], event["value"]))
            elif self.curve:
                self._cut_short += 1
                if self._cut_short >= CUT_SHORT:
                    raise BusError(self._explain(event["event"], event["value"]))
        return self.succeeded

    def _explain(self, event, value):
        where = f"the broker at {self.endpoint}"
        if event == zmq.EVENT_HANDSHAKE_FAILED_AUTH:
            return (f"{where} refused this node's CURVE key (status {value}): add its public key "
                    "to the broker's authorized directory")
        if value == zmq.PROTOCOL_ERROR_ZMTP_MECHANISM_MISMATCH:
            if self.curve:
                return f"{where} does not use CURVE, but this node has keys: unset TRACK_BUS_CLIENT_SECRET"
            return (f"{where} requires CURVE: set TRACK_BUS_SERVER_PUBLIC (its .key file) and "
                    "TRACK_BUS_CLIENT_SECRET (this node's .key_secret)")
        return (f"the CURVE handshake with {where} failed: is TRACK_BUS_SERVER_PUBLIC "
                "the broker's own public key?")

    def close(self):
        self._socket.disable_monitor()
        self.monitor.close(linger=0)
