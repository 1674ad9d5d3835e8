"""The studio as a bus node (`track studio --bus`).

- The play head publishes the edited motion: ``skeleton/<figure>`` (retained) and a
  ``frame/<figure>`` sampled by the core wherever the page's play head goes, so
  `track view`, `track deform` and recorders follow the editor.
- Live figures (generators on the bus) reach the page through the viewer's feed (checked,
  newest frame only) and are drawn beside the edited figure.
- Record: every frame of a figure (a deep queue, nothing conflated) from Start to Stop
  becomes keys (values and velocities) of the open sequence at the play head; Key pose keys
  its newest frame there. A joint map (``track studio --map FILE``, the verbs' ``[joints]``
  table ``name_on_the_bus = "name_in_the_open_figure"``) renames the bus figure's joints, with
  their DOFs ``<joint>.<dof>``, before its DOFs are matched with the open figure's.
- Controls: ``control/<node>`` messages to running generators, checked against the
  generator's own parameter schema first (the walking sliders, the IK chain and target).
- Ctrl-drags in the 3D view become trackball input, as in the viewer.
"""

import asyncio
import threading
import time
from collections import Counter

import numpy as np

from trackcore import edit, plugins
from trackcore.bus import Publisher, Subscriber, messages, wire
from trackcore.errors import HierarchyError, ParameterError, TrackError
from trackcore.jacobian import Chain
from trackcore.nodes.studio import operations, scoped
from trackcore.nodes.studio.operations import OperationError, number
from trackcore.nodes.viewer import pointer
from trackcore.nodes.viewer.feed import Feed
from trackcore.same_figure import check_joints, renamer
from trackcore.sequence import Sequence, dof_values

STATUS_PERIOD = 0.5
MAX_TAKE = 10 * 60 * 1000  # frames one take may hold (10 minutes at 1 kHz)
#: the walking generator's parameters shown as sliders: velocity and personification
WALKING = ("rv", "step_length")


class Take:
    """Frames of one figure read from a deep-queue subscriber in a thread, from start to stop."""

    def __init__(self, figure, config, at):
        self.figure = figure
        self.at = at  # where the take goes in the open sequence
        self.frames = []
        self.skeleton = None
        self.error = None
        self._stop = threading.Event()
        self._subscriber = Subscriber([f"frame/{figure}"], config)
        self._thread = threading.Thread(target=self._read, name=f"record {figure}", daemon=True)
        self._thread.start()

    def _read(self):
        try:
            while not self._stop.is_set():
                message = self._subscriber.recv(0.05)
                if message is None:
                    continue
                if message.kind == "skeleton" and message.name == self.figure:
                    self.skeleton = message.fields
                elif message.kind == "frame" and self.skeleton is not None \
                        and message["layout"] == self.skeleton["layout"] and len(self.frames) < MAX_TAKE:
                    self.frames.append((float(message["t"]), messages.values_of(message).copy(),
                                        None if "velocities" not in message.fields
                                        else messages.values_of(message, "velocities").copy()))
        finally:
            self._subscriber.close()

    def stop(self):
        self._stop.set()
        self._thread.join(5)
        return self

    @property
    def seconds(self):
        return self.frames[-1][0] - self.frames[0][0] if self.frames else 0.0

    def sequence(self, names, dofs):
        """The take as a Sequence from 0 of the DOFs ``names``, keyed at every frame; ``dofs`` names the
        frames' columns (the skeleton's DOFs as the open figure calls them)."""
        column = {name: k for k, name in enumerate(dofs)}
        columns = [column[n] for n in names]
        times = np.array([t for t, _, _ in self.frames]) - self.frames[0][0]
        values = np.array([v[columns] for _, v, _ in self.frames])
        known = all(r is not None for _, _, r in self.frames)
        velocities = np.array([r[columns] for _, _, r in self.frames]) if known else None
        if velocities is None and len(times) > 2:
            velocities = np.gradient(values, times, axis=0, edge_order=2)
        rate = (len(times) - 1) / times[-1] if len(times) > 1 and times[-1] > 0 else None
        return Sequence.from_frames(times, names, values, velocities, rate=rate)


class Live:
    """The bus side of one studio: a publisher, the feed of live figures, takes and controls."""

    def __init__(self, studio, config, node, daemon=None, joint_map=None):
        self.studio = studio
        self.config = config
        self.node = node
        self.daemon = daemon
        self.joint_map = dict(joint_map or {})
        self.publisher = Publisher(node, config, linger=0.5)
        self.feed = Feed(config, self._deliver)
        self.latest = {}
        self.take = None
        self.published = 0
        self.playhead_time = None
        self.trackball = daemon is not None or pointer.available()
        self.requests = {"playhead": self.playhead, "record": self.record, "key_pose": self.key_pose,
                         "control": self.control}
        self.session_changed()

    # -- what the page is told ---------------------------------------------------------------------
    def describe(self):
        return {"node": self.node, "figure": self.studio.figure, "trackball": self.trackball,
                "controls": {"walking": _sliders("walking", WALKING)}}

    def status(self):
        now = time.monotonic()
        take = self.take
        return {"bus": self.feed.bus_alive(), "published": self.published,
                "nodes": {name: {"state": beat.get("state"), "age": round(now - at, 2)}
                          for name, (beat, at) in self.feed.nodes.items()},
                "recording": None if take is None else {"figure": take.figure, "frames": len(take.frames)}}

    def jobs(self):
        return [self.feed.run(), self._tick()]

    async def _tick(self):
        while True:
            status = self.status()
            for page in self.studio.pages:
                page.send("live", status)
            self.publisher.beat("recording" if self.take else "editing", published=self.published)
            await asyncio.sleep(STATUS_PERIOD)

    def joined(self, page):
        """A new page: the live figures' skeletons and newest frames first."""
        for topic, frame in sorted(self.latest.items(), key=lambda item: not item[0].startswith("skeleton/")):
            page.outbox.put(topic, frame)
        page.pointer = self._drags()

    def _deliver(self, topic, frame):
        if topic.partition("/")[2] == self.studio.figure:
            return  # the studio's own frames come back from the bus: the page has them already
        self.latest[topic] = frame
        for page in self.studio.pages:
            page.outbox.put(topic, frame)

    # -- the play head ---------------------------------------------------------------------------
    def session_changed(self):
        hierarchy = self.studio.session.hierarchy
        self.skeleton = messages.skeleton(self.studio.figure, hierarchy, self.studio.session.sequence.rate or 0.0)
        self.publisher.send(wire.topic_of("skeleton", self.studio.figure), self.skeleton, retain=True)
        self.sequence_changed()

    def sequence_changed(self):
        """The sequence changed: publish the pose at the play head again, so followers see the edit."""
        if self.playhead_time is not None:
            self._publish(self.playhead_time)

    async def playhead(self, page, message):
        self.playhead_time = number(message, "t")
        self._publish(self.playhead_time)

    def _publish(self, t):
        session = self.studio.session
        values = dof_values(session.hierarchy, session.sequence, [t])[0]
        rates = dof_values(session.hierarchy, session.sequence, [t], derivative=True)[0]
        fields = messages.frame(self.studio.figure, self.skeleton["layout"], self.published, t, values, rates)
        self.publisher.send(wire.topic_of("frame", self.studio.figure), fields)
        self.published += 1

    # -- record and key ------------------------------------------------------------------------------
    def _figure(self, message):
        figure = message.get("figure")
        if not isinstance(figure, str) or figure not in self.feed.skeletons:
            raise OperationError(f"no figure named {repr(figure)[:60]} on the bus")
        return figure

    def _dofs(self, figure, skeleton):
        return renamed_dofs(figure, skeleton, self.joint_map)

    def _recordable(self, figure, dofs):
        return recordable(figure, dofs, self.studio.figure, self.studio.session.hierarchy.dofs,
                          mapped=bool(self.joint_map))

    async def record(self, page, message):
        """``action: start`` (``figure``, ``at``) or ``stop``: the take becomes keys at ``at``."""
        action = operations.choice(message, "action", ("start", "stop"))
        if action == "start":
            if self.take is not None:
                raise OperationError(f"already recording {self.take.figure}")
            figure = self._figure(message)
            names, left_out = self._recordable(figure, self._dofs(figure, self.feed.skeletons[figure]))
            self.take = Take(figure, self.config, number(message, "at", 0.0))
            page.send("recorded", {"reply": message.get("id"), "recording": figure, "dofs": len(names),
                                   "left_out": left_out})
            return
        if self.take is None:
            raise OperationError("not recording")
        take, self.take = self.take, None
        await asyncio.get_running_loop().run_in_executor(None, take.stop)
        if len(take.frames) < 2:
            raise OperationError(f"recorded {len(take.frames)} frame(s) of {take.figure}: nothing to key")
        dofs = self._dofs(take.figure, take.skeleton)
        sequence = take.sequence(self._recordable(take.figure, dofs)[0], dofs)
        await self.studio.commit(page, message.get("id"), f"record {take.figure} {take.seconds:.1f} s",
                                 lambda base: operations.splice_take(base, sequence, take.at))

    async def key_pose(self, page, message):
        """Key the newest frame of ``figure`` at ``at`` on ``dofs`` (default: every DOF it has)."""
        figure = self._figure(message)
        raw = self.latest.get(f"frame/{figure}")
        if raw is None:
            raise OperationError(f"no frame of {figure} yet")
        dofs = self._dofs(figure, self.feed.skeletons[figure])
        values = dict(zip(dofs, messages.values_of(wire.decode(raw))))
        names = self._recordable(figure, dofs)[0]
        if message.get("dofs") is not None:
            names = [n for n in operations.names_in(message, "dofs", set(names), "track of that figure")]
        at = number(message, "at")
        pose = {n: float(values[n]) for n in names}
        await self.studio.commit(page, message.get("id"), f"key pose of {figure}", lambda base: _key(base, at, pose))

    # -- controls ------------------------------------------------------------------------------------
    async def control(self, page, message):
        """``node, generator, set``: parameters checked by the generator's schema, sent as control/<node>."""
        node = message.get("node")
        generator = message.get("generator")
        found = plugins.generators()
        if not isinstance(generator, str) or generator not in found:
            raise OperationError(f"no generator named {repr(generator)[:40]}")
        changes = message.get("set")
        if not isinstance(changes, dict) or not changes:
            raise OperationError("set: expected a map of parameters")
        if not isinstance(node, str) or not 0 < len(node) <= 64 or "/" in node or "\0" in node:
            raise OperationError(f"not a node name: {repr(node)[:40]}")
        topic = wire.topic_of("control", node)
        checked = found[generator].params.changes(changes)
        reply = {"reply": message.get("id"), "node": node, "set": checked}
        if {"root", "end"} <= checked.keys():
            reply["dofs"] = _chain_dofs(self.studio.session.hierarchy, checked["root"], checked["end"])
        self.publisher.send(topic, messages.control(**checked))
        page.send("controlled", reply)

    def pointer(self, page, message):
        if page.pointer is not None:
            page.pointer.event(message)

    def _drags(self):
        if self.daemon is not None:
            return pointer.DaemonPointer(self.publisher, self.daemon)
        return pointer.PointerInput(self.publisher) if self.trackball else None

    def close(self):
        if self.take is not None:
            self.take.stop()
        self.publisher.close()


def renamed_dofs(figure, skeleton, joint_map):
    """The DOFs of ``skeleton`` (bus figure ``figure``) in its frames' order, renamed by ``joint_map``
    (``{joint on the bus: joint of the open figure}``); an error naming a joint the figure has not."""
    if not joint_map:
        return list(skeleton["dofs"])
    check_joints(joint_map, [group["name"] for group in skeleton["hierarchy"]["groups"]], figure)
    rename = renamer(joint_map)
    dofs = [rename(name) for name in skeleton["dofs"]]
    twice = sorted(name for name, count in Counter(dofs).items() if count > 1)
    if twice:
        raise ParameterError(f"joint map: {figure!r} would have two DOFs named {', '.join(map(repr, twice))}")
    return dofs


def recordable(figure, dofs, into, open_dofs, mapped=False):
    """``(names, left_out)``: the DOFs of bus figure ``figure`` (its skeleton's ``dofs``, renamed by the joint
    map if ``mapped``) the open figure ``into`` has too, matched by name, and those it has not; an error naming
    both figures when none match."""
    mine = set(open_dofs)
    names = [n for n in dofs if n in mine]
    if not names:
        hint = "" if mapped else " or rename its joints with `track studio --map FILE`"
        raise OperationError(f"cannot record {figure} into {into}: no DOF of one is a DOF of the other "
                             f"({figure}: {_few(dofs)}; {into}: {_few(open_dofs)}); record into a motion of "
                             f"{figure}'s figure (`track studio` without FILE edits the humanoid, as `track run` does)"
                             f"{hint}")
    return names, [n for n in dofs if n not in mine]


def _few(names, count=3):
    shown = ", ".join(list(names)[:count])
    return f"{shown}, ... ({len(names)} DOFs)" if len(names) > count else shown or "no DOFs"


def _sliders(name, wanted):
    """The numeric parameters ``wanted`` of generator ``name`` with both bounds, for sliders."""
    found = plugins.generators().get(name)
    if found is None:
        return []
    out = []
    for param in found.params:
        if param.type is float and param.low is not None and param.high is not None and (
                param.name in wanted or param.name.endswith(("_gain", "_offset"))):
            out.append({"name": param.name, "low": param.low, "high": param.high,
                        "default": param.default if param.default is not None else param.low,
                        "unit": param.unit, "help": param.help})
    return out


def _chain_dofs(hierarchy, root, end):
    try:
        chain = Chain(hierarchy, root, [end])
    except (HierarchyError, TrackError) as error:
        raise ParameterError(f"no chain from {root!r} to {end!r}: {error}") from None
    return [hierarchy.dofs[d] for d in chain.dofs]


def _key(sequence, at, pose):
    """``pose`` (name -> value) as keys at ``at``: set where a track has a key there, inserted elsewhere."""
    keyed = [n for n in pose if n in sequence.channels and edit.keys_of(sequence, n).find(at) is not None]
    if keyed:
        sequence = scoped.on_tracks(sequence, keyed, edit.set_value, at, {n: pose[n] for n in keyed})
    rest = [n for n in pose if n not in keyed]
    present = [n for n in rest if n in sequence.channels]
    if present:
        sequence = scoped.on_tracks(sequence, present, edit.insert_key, at, value={n: pose[n] for n in present})
    return operations.add_tracks(sequence, at, {n: pose[n] for n in rest if n not in sequence.channels})
