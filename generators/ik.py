"""Interactive posture design: a chain's end follows a target moved by a 6-axis device.

Pick a root joint and an end node; the target (a rigid transform, like a FREE node)
starts on the end node and is moved by the device's axes: translations at ``speed``
(units per second at full deflection), rotations at ``turn_speed``. Every step the chain
takes one minimum-norm pseudo-inverse step toward it (norm-limited, within joint
limits), so the posture changes incrementally as in the paper's posture editor. From
Python, move the target with :meth:`PostureIK.move` or set :attr:`PostureIK.target`.
"""

import numpy as np
from scipy.spatial.transform import Rotation

from trackcore.errors import HierarchyError, ParameterError
from trackcore.generator import Generator
from trackcore.hierarchy import NodeType
from trackcore.ik import Damping, clip_norm, limited_step, orientation_error
from trackcore.jacobian import Chain
from trackcore.kinematics import forward, forward_transforms
from trackcore.params import Param, Schema
from trackcore.plugins import hookimpl


class PostureIK(Generator):
    """One IK step per frame toward a device-driven target."""

    name = "ik"
    summary = "interactive posture design: a chain's end node follows a target moved by a 6-axis device"
    params = Schema(
        Param("root", str, "r_shoulder", help="the chain's first node (a joint)"),
        Param("end", str, "r_hand", help="the end node that follows the target"),
        Param("target", str, "", help="a FREE node whose rest transform is the first target (default: the end node)"),
        Param("device", str, "", help="the input device to follow (default: any)"),
        Param("speed", float, 0.5, low=0, unit="units/s", help="target speed at full deflection"),
        Param("turn_speed", float, 1.0, low=0, unit="rad/s", help="target turn rate at full deflection"),
        Param("orientation", bool, False, help="reach the target's orientation too"),
        Param("max_step", float, 0.05, low=0, low_open=True, unit="rad", help="largest joint step per frame"),
        Param("goal", tuple, None, length=3, help="while running: move the target to this world point"),
    )

    def start(self):
        self._build(np.array(self.hierarchy.rest_pose, dtype=float))

    def set(self, **params):
        """Change parameters while running; a new ``root``, ``end`` or ``target`` makes a new chain from the
        posture reached so far (refused whole if there is no such chain), ``goal`` places the target."""
        before = dict(self.values)
        try:
            super().set(**params)
        except ParameterError:
            self.values = before
            raise

    def changed(self, changes):
        if changes.keys() & {"root", "end", "target"}:
            posture = self.pose.copy()
            posture[self.chain.dofs] = self.theta
            self._build(posture)
        if changes.get("goal") is not None:
            self.target[:3, 3] = changes["goal"]

    def _build(self, posture):
        h, v = self.hierarchy, self.values
        try:
            chain = Chain(h, v["root"], [v["end"]])
        except HierarchyError as error:
            raise ParameterError(f"ik: {error}") from None
        self.chain = chain
        self.pose = posture
        self.dofs = [h.dofs[d] for d in self.chain.dofs]
        rotations, translations = forward_transforms(h, self.pose[None])
        self.base = (rotations[0, self.chain.base], translations[0, self.chain.base]) if self.chain.base >= 0 \
            else (None, None)
        self.theta = self.pose[self.chain.dofs].copy()
        self.target = self._first_target()

    def _first_target(self):
        h, name = self.hierarchy, self.values["target"]
        if name:
            node = h.index(name)
            if h.type[node] != int(NodeType.FREE):
                raise ParameterError(f"ik: target {name!r} is not a FREE node")
            return forward(h, self.pose[None])[0, node].copy()
        pose = self.chain.pose(self.theta, *self.base)
        target = np.eye(4)
        target[:3, :3] = self.chain.effector_rotations(pose)[0]
        target[:3, 3] = self.chain.effector_positions(pose)[0]
        return target

    def move(self, translation=(0.0, 0.0, 0.0), rotation=(0.0, 0.0, 0.0)):
        """Move the target by a world translation and a world rotation vector."""
        self.target[:3, 3] += np.asarray(translation, dtype=float)
        turn = Rotation.from_rotvec(np.asarray(rotation, dtype=float)).as_matrix()
        self.target[:3, :3] = turn @ self.target[:3, :3]

    def _device_motion(self, inputs):
        wanted = self.values["device"]
        for device, event in inputs.items():
            if (not wanted or device == wanted) and getattr(event, "kind", None) == "motion":
                return np.asarray(event.axes, dtype=float)
        return np.zeros(6)

    def step(self, t, dt, inputs):
        axes = self._device_motion(inputs)
        if dt > 0 and axes.any():
            self.move(axes[:3] * self.values["speed"] * dt, axes[3:] * self.values["turn_speed"] * dt)
        before = self.theta.copy()
        pose = self.chain.pose(self.theta, *self.base)
        linear = self.chain.jacobian(pose, orientation=self.values["orientation"])
        rows, task = [], []
        if self.values["orientation"]:
            linear, angular = linear
            rows.append(angular[0])
            task.append(orientation_error(self.target[:3, :3], self.chain.effector_rotations(pose)[0]))
        rows.insert(0, linear[0])
        task.insert(0, self.target[:3, 3] - self.chain.effector_positions(pose)[0])
        step = limited_step(np.vstack(rows), np.concatenate(task), None, self.theta, self.chain.limits, Damping())
        self.theta = self.theta + clip_norm(step, self.values["max_step"])
        velocities = (self.theta - before) / dt if dt > 0 else np.zeros_like(self.theta)
        return self.theta.copy(), velocities

    def targets(self):
        """What the runner publishes with each frame: the target (a 4x4 world transform) by name."""
        return {"target": self.target}

    def error(self):
        """The distance from the end node to the target, now."""
        pose = self.chain.pose(self.theta, *self.base)
        return float(np.linalg.norm(self.target[:3, 3] - self.chain.effector_positions(pose)[0]))


@hookimpl
def trackcore_generators():
    return [PostureIK]
