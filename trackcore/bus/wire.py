"""The wire format: one ZeroMQ frame = topic (UTF-8) + NUL + msgpack map (docs/wire-format.md).

Decoding applies hard size limits before and while unpacking, checks the topic's name
(a figure's name becomes part of file names, so its characters are few) and every field
a message type requires, so a hostile or broken peer can only produce a
:class:`WireError`, which subscribers count by its ``reason`` and drop. A replayed
message (sent to one subscriber only) is the same frame under ``replay/<token>/``.
"""

import functools
import math
import re
import struct

import msgpack

from trackcore.errors import ParameterError, WireError

VERSION = 1
KINDS = ("skeleton", "frame", "input", "meshdef", "mesh", "control", "heartbeat")
MAX_MESSAGE = 16 * 1024 * 1024
# beyond this libzmq itself cuts the sender's connection (ZMQ_MAXMSGSIZE), before any Python sees it
TRANSPORT_LIMIT = 4 * MAX_MESSAGE
MAX_TOPIC = 255
MAX_NAME = 64
MAX_TARGETS = 16  # the targets one frame may carry
NAME_RULE = f"1 to {MAX_NAME} characters of A-Z a-z 0-9 _ - . starting with a letter, digit or _"
_NAME = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_.-]*")
REPLAY = "replay"
#: the kinds kept by the broker and re-sent to late subscribers: what frames and meshes need to be read
DEFINITIONS = ("skeleton/", "meshdef/")
# the kinds whose name is a figure's, carried again in their `figure` field
_FIGURES = frozenset(("skeleton", "frame", "meshdef", "mesh"))
LIMITS = dict(
    max_str_len=64 * 1024,
    max_bin_len=MAX_MESSAGE,
    max_array_len=64 * 1024,
    max_map_len=4096,
    max_ext_len=0,
)

_unpack = functools.partial(msgpack.unpackb, raw=False, strict_map_key=True, **LIMITS)
_KNOWN = frozenset(KINDS)
# exact Python types of what msgpack decodes (bool is its own type, so never an int here)
_NUMBER = (int, float)
_COMMON = {"v": int, "src": str, "seq": int, "stamp": int}
_FIELDS = {
    "skeleton": {"figure": str, "dofs": list, "layout": str, "hierarchy": dict, "rate": _NUMBER},
    "frame": {"figure": str, "layout": str, "n": int, "t": _NUMBER, "values": bytes},
    "input": {"device": str, "kind": str, "axes": list, "raw": list,
              "buttons": int, "pressed": list, "released": list},
    "meshdef": {"figure": str, "layout": str, "vertices": bytes, "faces": bytes},
    "mesh": {"figure": str, "n": int, "t": _NUMBER, "vertices": bytes},
    "control": {"set": dict},
    "heartbeat": {"node": str, "pid": int, "uptime": _NUMBER, "state": str},
}
_OPTIONAL = {"frame": {"velocities": bytes, "keyed": bytes, "targets": dict}, "heartbeat": {"stats": dict},
             "input": {"motion": list, "info": dict}}


class _Absent:
    """The type of a missing field, allowed for optional ones."""


_ABSENT = _Absent()


def _types(kinds, optional=False):
    kinds = set(kinds) if isinstance(kinds, tuple) else {kinds}
    return frozenset(kinds | {_Absent}) if optional else frozenset(kinds)


_CHECKS = {kind: tuple((key, _types(t)) for key, t in {**_COMMON, **table}.items())
           + tuple((key, _types(t, optional=True)) for key, t in _OPTIONAL.get(kind, {}).items())
           for kind, table in _FIELDS.items()}


class Message:
    """A decoded message: ``topic`` is ``kind/name``, ``fields`` the msgpack map, ``raw`` the frame.

    ``replay`` is the token of the subscriber a replayed message was sent to (None: sent to all);
    ``raw`` is then the frame without its ``replay/<token>/`` envelope.
    """

    __slots__ = ("topic", "kind", "name", "fields", "raw", "replay")

    def __init__(self, topic, kind, name, fields, raw, replay=None):
        self.topic, self.kind, self.name, self.fields, self.raw = topic, kind, name, fields, raw
        self.replay = replay

    def __repr__(self):
        return f"Message({self.topic!r}, {self.fields!r})"

    def __getitem__(self, key):
        return self.fields[key]

    def get(self, key, default=None):
        return self.fields.get(key, default)


@functools.lru_cache(maxsize=4096)
def valid_name(name):
    """True if ``name`` may name a figure, node or device on the bus (see :data:`NAME_RULE`)."""
    return len(name) <= MAX_NAME and _NAME.fullmatch(name) is not None


def checked_name(name, what):
    """``name`` if it is a valid name, else a ParameterError saying ``what`` it is (an option) and the rule."""
    if not valid_name(name):
        raise ParameterError(f"{what} {name!r}: a name on the bus is {NAME_RULE}")
    return name


def safe_name(text, default="figure"):
    """``text`` made a valid name: other characters become ``_``, leading dots and dashes go, cut to the length."""
    name = re.sub(r"[^A-Za-z0-9_.-]", "_", text).lstrip(".-")[:MAX_NAME]
    return name or default


def replay_subscription(token, subscription):
    """The subscription bytes asking for the replay of what ``subscription`` covers, to ``token`` alone."""
    return f"{REPLAY}/{token}/".encode() + subscription


def replayed(token, frame):
    """``frame`` in the envelope that reaches only the subscriber of :func:`replay_subscription`."""
    return f"{REPLAY}/{token}/".encode() + frame


def topic_of(kind, name):
    """The topic string ``kind/name``, checked."""
    topic = f"{kind}/{name}"
    _check_topic(topic)
    return topic


def prefix(topic):
    """The subscription bytes matching exactly ``topic`` (its name is not a prefix of another's)."""
    return topic.encode() + b"\0"


def encode(topic, fields):
    """One frame for ``topic`` and the map ``fields`` (common fields included by the caller)."""
    frame = _head(topic) + msgpack.packb(fields, use_bin_type=True)
    if len(frame) > MAX_MESSAGE:
        raise WireError("oversized", f"{len(frame)} bytes > {MAX_MESSAGE}")
    return frame


@functools.lru_cache(maxsize=4096)
def _head(topic):
    _check_topic(topic)
    return topic.encode() + b"\0"


def split(frame):
    """The topic of a raw frame and the offset of its body, without unpacking the body."""
    if len(frame) > MAX_MESSAGE:
        raise WireError("oversized", f"{len(frame)} bytes > {MAX_MESSAGE}")
    end = frame.find(b"\0", 0, MAX_TOPIC + 1)
    if end == 0:
        raise WireError("bad_topic", "empty topic")
    if end < 0:
        raise WireError("no_topic", "no NUL within the first 256 bytes")
    try:
        topic = bytes(frame[:end]).decode()
    except UnicodeDecodeError as error:
        raise WireError("bad_topic", str(error)) from None
    return topic, end + 1


def decode(frame):
    """A :class:`Message` from one raw frame (bytes or memoryview), or :class:`WireError`."""
    frame = bytes(frame)
    topic, start = split(frame)
    kind, _, name = topic.partition("/")
    token = None
    if kind == REPLAY:
        token, _, topic = name.partition("/")
        if not valid_name(token):
            raise WireError("bad_topic", f"replay envelope {token!r}")
        frame = frame[len(REPLAY) + len(token) + 2:]
        start = len(topic.encode()) + 1
        kind, _, name = topic.partition("/")
    if kind not in _KNOWN:
        raise WireError("foreign", f"unknown topic {topic!r}")
    if not name:
        raise WireError("bad_topic", f"topic {topic!r} has no name")
    if not valid_name(name):
        raise WireError("bad_name", f"{name!r} in {topic!r} is not {NAME_RULE}")
    try:
        fields = _unpack(frame[start:])
    except (ValueError, TypeError, msgpack.UnpackException) as error:
        raise WireError("bad_msgpack", f"{type(error).__name__}: {error}") from None
    if not isinstance(fields, dict):
        raise WireError("not_map", type(fields).__name__)
    if fields.get("v") != VERSION:
        raise WireError("version", f"v={fields.get('v')!r}")
    _check_fields(kind, fields)
    if kind in _FIGURES and fields["figure"] != name:
        raise WireError("bad_field", f"{topic}: figure {fields['figure']!r}")
    return Message(topic, kind, name, fields, frame, token)


def _check_topic(topic):
    data = topic.encode()
    if not 0 < len(data) <= MAX_TOPIC or b"\0" in data:
        raise WireError("bad_topic", repr(topic))
    kind, _, name = topic.partition("/")
    if not kind or not valid_name(name):
        raise WireError("bad_name", f"{name!r} in {topic!r} is not {NAME_RULE}")


def _check_targets(targets):
    """A frame's ``targets``: at most MAX_TARGETS names, each a 4x4 transform of finite float64 (128 bytes)."""
    if len(targets) > MAX_TARGETS:
        raise WireError("bad_field", f"frame.targets holds {len(targets)} targets (at most {MAX_TARGETS})")
    for name, matrix in targets.items():
        if not isinstance(name, str) or not valid_name(name) or type(matrix) is not bytes:
            raise WireError("bad_field", f"frame.targets[{str(name)[:40]!r}]")
        if len(matrix) != 128:
            raise WireError("bad_length", f"frame.targets[{name!r}] is not 16 float64")
        if not all(map(math.isfinite, struct.unpack("<16d", matrix))):
            raise WireError("non_finite", f"frame.targets[{name!r}]")


def _check_fields(kind, fields):
    get = fields.get
    for key, types in _CHECKS[kind]:
        value = get(key, _ABSENT)
        if type(value) not in types:
            if value is _ABSENT:
                raise WireError("missing_field", f"{kind} message without {key!r}")
            raise WireError("bad_field", f"{kind}.{key} is {type(value).__name__}")
    if fields["seq"] < 0:
        raise WireError("bad_field", "seq < 0")
    if kind == "frame":
        count = len(fields["values"])
        if count % 8 or ("velocities" in fields and len(fields["velocities"]) != count):
            raise WireError("bad_length", "values/velocities not float64 of one length")
        if not math.isfinite(fields["t"]):
            raise WireError("non_finite", f"frame time {fields['t']!r}")
        if "targets" in fields:
            _check_targets(fields["targets"])
    if kind == "mesh" and len(fields["vertices"]) % 12:
        raise WireError("bad_length", "vertices not float32 triples")
