"""BVH files, read and written as ``../shared/specs/bvh.md`` lays down.

Every channel is one JOINT (one DOF, one track) named ``<joint>.<channel>`` exactly as
the file spells it; a BVH joint becomes a NEUTRAL node carrying its OFFSET (position
channels replace the OFFSET axis by axis) followed by its channels' JOINTs, translations
first, then rotations in the order listed (intrinsic). Angles are radians inside.
An End Site becomes a NEUTRAL node ``<joint>.end``.
"""

import io
import itertools
import math
import os
import re
import warnings
from bisect import bisect_right
from pathlib import Path

import numpy as np

from trackcore import collector
from trackcore.errors import FormatError, HierarchyError
from trackcore.formats import read_bytes
from trackcore.formats.atomic import atomic_writer
from trackcore.formats.budget import TRACK_BYTES, check_fits
from trackcore.hierarchy import ROTATIONAL, TRANSLATIONAL, Group, Hierarchy, Node, NodeType
from trackcore.sequence import Motion, Sequence, dof_values, frame_times

CHANNELS = {"xposition": (0, TRANSLATIONAL), "yposition": (1, TRANSLATIONAL), "zposition": (2, TRANSLATIONAL),
            "xrotation": (0, ROTATIONAL), "yrotation": (1, ROTATIONAL), "zrotation": (2, ROTATIONAL)}
_UNIT_AXES = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))
MIN_FRAME_TIME = 1e-6  # seconds: a shorter frame time is a broken file, not a motion


class _Lines:
    """Line numbers of offsets in the text."""

    def __init__(self, text):
        self.starts = [0] + [m.end() for m in re.finditer("\n", text)]

    def at(self, offset):
        return bisect_right(self.starts, offset)


def _decode(data):
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError:
        return data.decode("latin-1")


def _normalized(text):
    """The text with every line ending made ``\\n``."""
    return text.replace("\r\n", "\n").replace("\r", "\n") if "\r" in text else text


def read(path, scale=1.0):
    """Read a BVH file into a Motion; raises FormatError naming the file and line.

    A file whose MOTION rows each hold one frame of plain numbers is read as it streams
    in, block by block, so memory stays near the size of its values; any other file
    (wrapped frames, a bad number, old Mac line ends) is read whole by :func:`parse`,
    which also says what is wrong and where.
    """
    with collector.paused():
        try:
            with open(path, "rb") as handle:
                motion = _read_streaming(handle, str(path), scale)
        except (OSError, FormatError):  # parse() reads it again and names the error
            motion = None
        return motion if motion is not None else parse(_decode(read_bytes(path)), path=str(path), scale=scale)


def parse(text, path="<bvh>", scale=1.0):
    """Parse BVH text into a Motion."""
    text = _normalized(text)
    lines = _Lines(text)
    hierarchy, frames, frame_time, header = _parse_head(text, lines, path, scale)
    values = _parse_motion(text[header.end():], lines, header, frames, hierarchy, path)
    return _motion(hierarchy, _in_radians(values, hierarchy.rotational, scale), frame_time, path)


def _motion(hierarchy, values, frame_time, path):
    times = np.arange(values.shape[0]) / (1.0 / frame_time)
    sequence = Sequence.from_frames(times, hierarchy.dofs, values, rate=1.0 / frame_time)
    return Motion(hierarchy, sequence, source=path, meta={"format": "bvh", "frame_time": frame_time})


_MOTION = r"^\s*MOTION\b"
_HEADER = r"\s*Frames\s*:\s*(\S+)\s+Frame\s+Time\s*:\s*(\S+)"


def _parse_head(text, lines, path, scale):
    """(hierarchy, frames, frame time, the match of the MOTION header) of BVH text."""
    motion = re.search(_MOTION, text, re.M | re.I)
    if motion is None:
        raise FormatError("no MOTION section", path, len(lines.starts))
    joints = _parse_hierarchy(text[:motion.start()], path)
    hierarchy = _build_hierarchy(joints, path, scale)
    header = re.compile(_HEADER, re.I).match(text, motion.end())
    if header is None:
        raise FormatError("expected 'Frames:' and 'Frame Time:' after MOTION", path, lines.at(motion.end()))
    frames_text, dt_text = header.group(1), header.group(2)
    if not re.fullmatch(r"\d+", frames_text):
        raise FormatError(f"Frames: {frames_text!r} is not a whole number", path, lines.at(header.start(1)))
    try:
        frame_time = float(dt_text)
    except ValueError:
        raise FormatError(f"Frame Time: {dt_text!r} is not a number", path, lines.at(header.start(2))) from None
    if not frame_time >= MIN_FRAME_TIME or not math.isfinite(frame_time):
        raise FormatError(f"Frame Time {dt_text}: must be a finite number of seconds, at least 1 us",
                          path, lines.at(header.start(2)))
    return hierarchy, int(frames_text), frame_time, header


def _parse_hierarchy(text, path):
    """Joints as dicts (name, parent, offset, channels, line, ends) in file order."""
    tokens = [(word, line) for line, row in enumerate(text.split("\n"), 1) for word in row.split()]
    joints, stack = [], []
    pending = None  # a joint or end site whose '{' is expected next
    if not tokens or tokens[0][0].upper() != "HIERARCHY":
        raise FormatError("expected HIERARCHY", path, tokens[0][1] if tokens else 1)
    i = 1
    while i < len(tokens):
        word, line = tokens[i]
        upper = word.upper()
        if upper in ("ROOT", "JOINT"):
            if upper == "ROOT" and (stack or joints):
                raise FormatError("a second ROOT", path, line)
            if upper == "JOINT" and not stack:
                raise FormatError("JOINT outside any ROOT", path, line)
            names = []
            i += 1
            while i < len(tokens) and tokens[i][1] == line and tokens[i][0] != "{":
                names.append(tokens[i][0])
                i += 1
            if not names:
                raise FormatError(f"{upper} without a name", path, line)
            pending = {"name": " ".join(names), "parent": stack[-1]["name"] if stack else None,
                       "offset": None, "channels": [], "line": line, "ends": [], "end": False}
        elif upper == "END":
            if not stack or i + 1 >= len(tokens) or tokens[i + 1][0].upper() != "SITE":
                raise FormatError("expected 'End Site' inside a joint", path, line)
            pending = {"end": True, "offset": None, "line": line, "owner": stack[-1]}
            i += 2
        elif word == "{":
            if pending is None:
                raise FormatError("'{' without a joint", path, line)
            if not pending["end"]:
                joints.append(pending)
            stack.append(pending)
            pending = None
            i += 1
        elif word == "}":
            if not stack:
                raise FormatError("unbalanced '}'", path, line)
            node = stack.pop()
            if node["offset"] is None:
                raise FormatError("joint without OFFSET", path, node["line"])
            if node["end"]:
                node["owner"]["ends"].append(node["offset"])
            i += 1
        elif pending is not None:
            what = "End Site" if pending["end"] else repr(pending["name"])
            raise FormatError(f"expected '{{' after {what}, found {word!r}", path, line)
        elif not stack:
            raise FormatError(f"unexpected {word!r} outside any joint", path, line)
        elif upper == "OFFSET":
            if i + 3 >= len(tokens):
                raise FormatError("file ends inside OFFSET", path, line)
            stack[-1]["offset"] = tuple(_number(tokens[i + k], path) for k in (1, 2, 3))
            i += 4
        elif upper == "CHANNELS":
            stack[-1]["channels"] = _channel_list(tokens, i, stack[-1], path)
            i += 2 + len(stack[-1]["channels"])
        else:
            raise FormatError(f"unexpected {word!r} in the hierarchy", path, line)
    if stack or pending is not None:
        opened = (stack[-1] if stack else pending)["line"]
        raise FormatError("unbalanced braces: the '{' of the joint declared here is never closed", path, opened)
    if not joints:
        raise FormatError("no ROOT joint", path, 1)
    return joints


def _channel_list(tokens, i, joint, path):
    line = tokens[i][1]
    if joint["end"]:
        raise FormatError("an End Site has no channels", path, line)
    count_text = tokens[i + 1][0] if i + 1 < len(tokens) else ""
    if not count_text.isdigit():
        raise FormatError(f"channel count {count_text!r} is not a whole number", path, line)
    count = int(count_text)
    names = tokens[i + 2:i + 2 + count]
    for k, (name, where) in enumerate(names):
        if name.lower() not in CHANNELS:
            if where != line:
                raise FormatError(f"CHANNELS declares {count} channels but lists {k}", path, line)
            raise FormatError(f"unknown channel {name!r}", path, where)
    if len(names) < count:
        raise FormatError(f"CHANNELS declares {count} channels but lists {len(names)}", path, line)
    return [name for name, _ in names]


def _number(token, path):
    text, line = token
    try:
        value = float(text)
    except ValueError:
        raise FormatError(f"expected a number, found {text!r}", path, line) from None
    if not math.isfinite(value):
        raise FormatError(f"{text!r} is not a finite number", path, line)
    return value


def _build_hierarchy(joints, path, scale):
    nodes, groups, dofs = [], [], []
    frame_of = {}
    seen = set()
    parents = {joint["parent"] for joint in joints}
    for joint in joints:
        name = joint["name"]
        if name in seen:
            raise FormatError(f"duplicate joint name {name!r}", path, joint["line"])
        seen.add(name)
        offset = [float(x * scale) for x in joint["offset"]]
        placed = list(offset)
        translations, rotations = [], []
        channels = joint["channels"]
        for channel in channels:
            axis, kind = CHANNELS[channel.lower()]
            if kind == TRANSLATIONAL:
                placed[axis] = 0.0
                translations.append((channel, axis, kind))
            else:
                rotations.append((channel, axis, kind))
        if len(set(c.lower() for c in channels)) != len(channels):
            raise FormatError(f"joint {name!r} repeats a channel", path, joint["line"])
        parent = frame_of.get(joint["parent"])
        first = len(nodes)
        nodes.append(Node(name, NodeType.NEUTRAL, None if parent is None else nodes[parent].name, tuple(placed)))
        for channel, axis, kind in translations + rotations:
            nodes.append(Node(f"{name}.{channel}", NodeType.JOINT, nodes[-1].name, axis=_UNIT_AXES[axis],
                              kind=kind))
        dofs.extend(f"{name}.{channel}" for channel in channels)
        frame_of[name] = len(nodes) - 1
        if parent is not None and _is_site(joint, parents):
            continue
        groups.append(Group(name, range(first, len(nodes)), len(nodes) - 1,
                            {"offset": offset, "channels": list(channels)}))
        for k, end in enumerate(joint["ends"]):
            nodes.append(Node(end_site_name(name, k), NodeType.NEUTRAL, nodes[frame_of[name]].name,
                              tuple(float(x * scale) for x in end)))
    try:
        return Hierarchy(nodes, groups, dofs=dofs, name=Path(path).stem, units="",
                         meta={"format": "bvh", "scale": scale})
    except HierarchyError as error:
        raise FormatError(str(error), path) from None


def end_site_name(joint, k=0):
    """The site name of a joint's ``k``-th End Site: ``<joint>.end``, then ``.end2``, ``.end3``..."""
    return f"{joint}.end" if k == 0 else f"{joint}.end{k + 1}"


def _is_site(joint, parents):
    """A JOINT without channels, End Site or child joint is a named site."""
    return not joint["channels"] and not joint["ends"] and joint["name"] not in parents


def _parse_motion(body, lines, header, frames, hierarchy, path):
    """The MOTION values (frames, channels) of ``body`` (the text after the header), as the file writes them."""
    channels = len(hierarchy.dofs)
    first_line = lines.at(header.end())
    numbers = _numbers(body)
    if numbers is None or not np.all(np.isfinite(numbers)):
        _raise_bad_number(body, first_line, path)
    if numbers.size != frames * channels:
        rows = sum(1 for row in body.split("\n") if row.strip())
        raise FormatError(f"Frames: {frames} x {channels} channels = {frames * channels} values declared, "
                          f"but {numbers.size} follow (in {rows} rows)", path, lines.at(header.start(1)))
    if channels:
        _check_rows(body, channels, first_line, path)
    else:
        check_fits(frames, 8, f"{path}: Frames: {frames}")
    return numbers.reshape(frames, channels)


def _in_radians(values, rotational, scale, out=None):
    """``values`` with the angle columns turned from degrees to radians and lengths scaled, in place (or
    into ``out``).

    One product per value: ``d * (pi / 180)`` is exactly ``np.radians(d)``, which the writer inverts.
    """
    return np.multiply(values, np.where(rotational, np.pi / 180.0, scale), out=values if out is None else out)


# -- reading as the file streams in ------------------------------------------------------

_BLOCK_VALUES = 1 << 19  # MOTION values parsed at a time (some 4 MiB of text)
_HEAD_START = 1 << 16  # bytes first read for the header, doubled until it is whole
_HEAD_OVERLAP = 1 << 12  # bytes before a new read where a header across it may begin
_HEAD_BYTES = re.compile((_MOTION + _HEADER).encode(), re.M | re.I)


def _read_streaming(handle, path, scale):
    """The Motion of an open BVH file whose rows are one frame each; None for any other file."""
    head = _read_head(handle)
    if head is None:
        return None
    text = _normalized(_decode(head))
    hierarchy, frames, frame_time, header = _parse_head(text, _Lines(text), path, scale)
    if header.end() != len(text):
        return None
    channels = len(hierarchy.dofs)
    if not frames or not channels or 2 * frames * channels > os.fstat(handle.fileno()).st_size - len(head) + 1:
        return None  # each value takes 2 bytes or more: parse() says how many follow
    check_fits(frames, 8 * channels, f"{path}: Frames: {frames}")
    handle.seek(len(head))
    lines = io.TextIOWrapper(handle, encoding="ascii")  # universal newlines, as parse() reads them
    columns = np.empty((channels, frames))  # one row per channel: the Sequence keeps it as its tracks' values
    filled = 0
    try:
        for block in iter(lambda: list(itertools.islice(lines, max(1, _BLOCK_VALUES // channels))), []):
            rows = _block_rows(block, channels)
            if rows is None or filled + rows.shape[0] > frames:
                return None
            _in_radians(rows, hierarchy.rotational, scale, out=columns[:, filled:filled + rows.shape[0]].T)
            filled += rows.shape[0]
    except UnicodeDecodeError:
        return None
    if filled != frames:
        return None
    columns.flags.writeable = False
    return _motion(hierarchy, columns.T, frame_time, path)


def _read_head(handle):
    """The bytes up to the end of the ``Frame Time`` value, or None when there is no such header.

    Each read doubles what is held and the header is looked for in what is new (and the last
    :data:`_HEAD_OVERLAP` bytes before it), so a wide figure's hierarchy is searched once, not once per
    read; a header spread over more than that (whitespace) is left to :func:`parse`.
    """
    data = handle.read(_HEAD_START)
    start = 0
    while True:
        found = _HEAD_BYTES.search(data, start)
        if found is not None and found.end() < len(data):
            return data[:found.end()]
        more = handle.read(max(len(data), _HEAD_START))
        if not more:
            return None if found is None else data[:found.end()]
        start = found.start() if found is not None else max(0, len(data) - _HEAD_OVERLAP)
        data += more


def _block_rows(lines, channels):
    """The rows of MOTION lines when each is ``channels`` finite numbers, else None."""
    if not any(line.strip() for line in lines):
        return np.empty((0, channels))
    try:
        rows = np.loadtxt(lines, comments=None, ndmin=2)
    except ValueError:
        return None
    return rows if rows.shape[1] == channels and np.isfinite(rows).all() else None


def _check_rows(body, channels, first_line, path):
    """Every frame is one row of ``channels`` values, or rows that add up to exactly one (a wrapped frame)."""
    data = np.frombuffer(body.encode("utf-8", "replace"), dtype=np.uint8)
    newline = data == 10
    blank = newline | (data == 32) | (data == 9) | (data == 13) | (data == 11) | (data == 12)
    starts = ~blank & np.concatenate(([True], blank[:-1]))
    counts = np.bincount(np.cumsum(newline)[starts], minlength=int(newline.sum()) + 1)
    rows = np.flatnonzero(counts)
    if np.all(counts[rows] == channels):
        return
    filled = 0
    for row in rows:
        filled += int(counts[row])
        if filled > channels:
            raise FormatError(f"this MOTION row holds {counts[row]} values where a frame has {channels} "
                              f"(or a frame's rest after a wrapped line)", path, first_line + int(row))
        filled %= channels


def _numbers(body):
    """All numbers of the motion block, or None when a token is not a number."""
    if not body.strip():
        return np.zeros(0)
    with warnings.catch_warnings():
        warnings.simplefilter("error", DeprecationWarning)
        try:
            return np.fromstring(body, dtype=float, sep=" ")
        except (ValueError, DeprecationWarning):
            return None


def _raise_bad_number(body, first_line, path):
    for k, row in enumerate(body.split("\n")):
        for token in row.split():
            try:
                value = float(token)
            except ValueError:
                raise FormatError(f"expected a number, found {token!r}", path, first_line + k) from None
            if not math.isfinite(value):
                raise FormatError(f"{token!r} is not a finite number", path, first_line + k)
    raise FormatError("unreadable motion data", path, first_line)


# -- writing ----------------------------------------------------------------------------

def _group_channels(hierarchy, group):
    """(channel names, dof names, signs, bases) of a group, from its file or its JOINT axes.

    A position channel holds the translation itself: its DOF value plus the offset of
    the group's fixed nodes along that axis (its base).
    """
    fixed = sum((hierarchy.offset[i] for i in group.nodes if hierarchy.type[i] != NodeType.JOINT), np.zeros(3))
    dof_nodes = [i for i in group.nodes if hierarchy.type[i] == NodeType.JOINT]
    if "channels" in group.meta:
        channels = list(group.meta["channels"])
        dofs = [f"{group.name}.{c}" for c in channels]
    else:
        channels, dofs = _derived_channels(hierarchy, dof_nodes)
    signs, bases = [], []
    for channel, dof in zip(channels, dofs):
        node = hierarchy.index(dof)
        axis, kind = CHANNELS[channel.lower()]
        signs.append(float(np.sign(hierarchy.axis[node][axis])))
        bases.append(float(fixed[axis]) if kind == TRANSLATIONAL else 0.0)
    return channels, dofs, signs, bases


def _derived_channels(hierarchy, dof_nodes):
    channels, dofs = [], []
    for i in sorted(dof_nodes, key=lambda i: not hierarchy.translational[i]):
        if not hierarchy.cardinal[i]:
            raise FormatError(f"joint {hierarchy.nodes[i].name!r}: BVH needs an X, Y or Z axis")
        channels.append("XYZ"[hierarchy.axis_index[i]] + ("position" if hierarchy.translational[i] else "rotation"))
        dofs.append(hierarchy.nodes[i].name)
    return channels, dofs


def _group_offset(hierarchy, group):
    if "offset" in group.meta:
        return np.array(group.meta["offset"], dtype=float)
    offset = np.zeros(3)
    for i in group.nodes:
        if hierarchy.type[i] != NodeType.JOINT:
            offset += hierarchy.offset[i]
        elif np.any(hierarchy.offset[i]):
            raise FormatError(f"joint {hierarchy.nodes[i].name!r}: BVH cannot hold an offset between DOFs")
    return offset


def write(path, motion, rate=None, precision=None):
    """Write a Motion as BVH at ``rate`` (default: the sequence's nominal rate), atomically.

    Numbers are the shortest text that reads back the same double (angles: the same
    radians), or ``precision`` digits after the point. Sites are written as End Sites
    (``<joint>.end``) or as joints without channels (any other name).
    """
    hierarchy, sequence = motion.hierarchy, motion.sequence
    rate = rate or sequence.rate
    if not rate:
        raise FormatError("BVH holds frames at a fixed rate, and this motion has none: give a rate", path)
    frame_time = motion.meta.get("frame_time") if rate == sequence.rate else None
    frame_time = frame_time or 1.0 / rate
    number = number_format(precision)
    group_of_first = {g.nodes[0]: g for g in hierarchy.groups}
    sites = _sites_by_frame(hierarchy, path)
    columns, signs, bases = [], [], []
    out = ["HIERARCHY"]

    def emit(group, depth):
        pad = "\t" * depth
        channels, dofs, group_signs, group_bases = _group_channels(hierarchy, group)
        out.extend([f"{pad}{'ROOT' if depth == 0 else 'JOINT'} {group.name}", f"{pad}{{",
                    f"{pad}\tOFFSET {number(_group_offset(hierarchy, group))}",
                    f"{pad}\tCHANNELS {len(channels)} {' '.join(channels)}".rstrip()])
        columns.extend(dofs)
        signs.extend(group_signs)
        bases.extend(group_bases)
        ends = {end_site_name(group.name, k) for k in range(len(sites.get(group.frame, ())))}
        for child in hierarchy.children[group.frame]:
            if child in group_of_first:
                emit(group_of_first[child], depth + 1)
            elif child in sites.get(group.frame, ()):
                offset = number(hierarchy.offset[child])
                if hierarchy.nodes[child].name in ends:
                    out.extend([f"{pad}\tEnd Site", f"{pad}\t{{", f"{pad}\t\tOFFSET {offset}", f"{pad}\t}}"])
                else:
                    out.extend([f"{pad}\tJOINT {hierarchy.nodes[child].name}", f"{pad}\t{{",
                                f"{pad}\t\tOFFSET {offset}", f"{pad}\t\tCHANNELS 0", f"{pad}\t}}"])
        out.append(f"{pad}}}")

    emit(_root_group(hierarchy, path), 0)
    times = frame_times(sequence.start, sequence.duration, rate, "--rate") if sequence.times.size else np.zeros(0)
    check_fits(times.size, TRACK_BYTES * len(columns), f"{path}: {rate:g} Hz")
    written = hierarchy.dof_index(columns)
    values = dof_values(hierarchy, sequence, times)[:, written] * np.array(signs) + np.array(bases)
    rot = hierarchy.rotational[written]
    if precision is None:
        values[:, rot] = _exact_degrees(values[:, rot])
    else:
        values[:, rot] = np.degrees(values[:, rot])
    out += ["MOTION", f"Frames: {times.size}", f"Frame Time: {_shortest(frame_time)}"]
    with atomic_writer(path, "w") as handle:
        handle.write("\n".join(out) + "\n")
        for row in values.tolist():
            handle.write(number(row) + "\n")


def _root_group(hierarchy, path):
    frames = {g.frame for g in hierarchy.groups}
    roots = [g for g in hierarchy.groups if hierarchy.parent[g.nodes[0]] not in frames]
    if len(roots) != 1:
        raise FormatError(f"BVH holds one root joint; this figure has {len(roots)}", path)
    return roots[0]


def _sites_by_frame(hierarchy, path):
    """Site node indices by the joint frame they hang from; a site BVH cannot place is refused."""
    in_group = {i for g in hierarchy.groups for i in g.nodes}
    frames = {g.frame for g in hierarchy.groups}
    found = {}
    for i, node in enumerate(hierarchy.nodes):
        if i in in_group or hierarchy.type[i] != NodeType.NEUTRAL:
            continue
        if hierarchy.children[i] or hierarchy.parent[i] not in frames:
            raise FormatError(f"node {node.name!r}: BVH holds a site only as a leaf at the end of a joint", path)
        found.setdefault(int(hierarchy.parent[i]), []).append(i)
    return found


def _exact_degrees(radians):
    """Degrees whose shortest text reads back (through :func:`parse`) as exactly these radians.

    ``degrees(radians(d))`` is an ulp away from ``d`` for about one value in eight, and
    neighbouring degrees can share their radians; of a double and its two neighbours,
    the shortest text that converts back exactly is kept, so a value read from a BVH
    file is written as the text it was read from.
    """
    degrees = np.degrees(radians).reshape(-1)
    target = np.asarray(radians).reshape(-1)
    exact = np.radians(degrees) == target
    for direction in (-np.inf, np.inf):
        other = np.nextafter(degrees, direction)
        for k in np.flatnonzero(np.radians(other) == target):
            if not exact[k] or len(_shortest(other[k])) < len(_shortest(degrees[k])):
                degrees[k], exact[k] = other[k], True
    return degrees.reshape(np.shape(radians))


def _shortest(value):
    """The shortest text that reads back as ``value`` (``repr``), without a trailing ``.0``."""
    text = repr(float(value))
    return text[:-2] if text.endswith(".0") else text


def number_format(precision, separator=" "):
    """A function writing a row of numbers as text: shortest exact, or ``precision`` digits after the point."""
    if precision is None:
        return lambda numbers: separator.join(map(_shortest, numbers))
    if not isinstance(precision, int) or not 0 <= precision <= 17:
        raise FormatError(f"precision {precision!r}: expected a whole number of digits from 0 to 17")
    text = f"%.{precision}f"
    return lambda numbers: separator.join(text % x for x in numbers)
