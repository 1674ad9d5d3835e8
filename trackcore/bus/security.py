"""CURVE encryption and authentication with :mod:`zmq.auth`; plain text only on loopback.

The broker is the CURVE server: it needs its secret key and a directory of the public
keys of the clients it admits. Clients need the broker's public key and their own
secret key. Any endpoint that is not local (see :func:`trackcore.bus.config.is_local`)
refuses to work without them.
"""

from pathlib import Path

import zmq
import zmq.auth
from zmq.auth.thread import ThreadAuthenticator

from trackcore.bus.config import is_local
from trackcore.bus.errors import BusError
from trackcore.errors import ParameterError


def make_keypair(directory, name):
    """Write ``name.key`` (public) and ``name.key_secret`` into ``directory``; return both paths."""
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    public, secret = (directory / f"{name}{ext}" for ext in (".key", ".key_secret"))
    if public.exists() or secret.exists():
        raise ParameterError(f"{public} or {secret} exists already; choose another name")
    made = zmq.auth.create_certificates(str(directory), name)
    Path(made[1]).chmod(0o600)
    return tuple(Path(p) for p in made)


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
