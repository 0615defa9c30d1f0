"""Write the kinematics of a URDF into an existing Pinocchio model of the same tree.

A family of URDFs that differ only in numbers (joint origins, joint axes, limits) gives
Pinocchio models of one structure. :class:`UrdfKinematicsUpdate` is built once from a
model and the URDF text it was parsed from; :meth:`UrdfKinematicsUpdate.write` then
makes the model the one of another URDF of the family, in place, without parsing it with
Pinocchio: joint placements, fixed-frame and body-frame placements, position, velocity
and effort limits, and the anchors of constraint models built on named frames.

A joint axis that differs from the one the model was parsed with keeps its Pinocchio
joint type (a ``JointModelRY`` stays one): the rotation ``R`` that takes the parsed axis
to the new one goes into the joint placement, and its inverse into every placement
expressed in the joint's frame (its child link's body frame, the frames and joints
attached to that link). Frames and joints then sit exactly where the new URDF puts
them; only the joint's own frame is turned about the axis line.

Not written: inertias (the parser merges those of fixed-joint links into their
parent body) and visual or collision geometry; the model is meant for kinematics.
``tests/test_urdf_update.py`` checks the result against a model parsed from the new URDF.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Iterable, Mapping
from typing import NamedTuple

import numpy as np
import pinocchio as pin

from ..errors import ModelFileError

#: URDF joint types that Pinocchio turns into a one-degree-of-freedom joint.
MOVING_TYPES = ("revolute", "prismatic", "continuous")


class UrdfJoint(NamedTuple):
    """One joint of a URDF, as its text gives it.

    Attributes:
        kind: URDF type (``revolute``, ``prismatic``, ``fixed``, ...).
        parent: Parent link name.
        child: Child link name.
        origin: Placement of the joint frame in the parent link's frame (SE3, m).
        axis: Unit axis in the joint frame.
        limits: ``(lower, upper, velocity, effort)`` or None (SI).
    """

    kind: str
    parent: str
    child: str
    origin: pin.SE3
    axis: np.ndarray
    limits: tuple[float, float, float, float] | None


def _floats(text: str | None, default: str) -> np.ndarray:
    return np.array([float(v) for v in (text or default).split()])


def parse_urdf_joints(urdf_text: str) -> dict[str, UrdfJoint]:
    """Every joint of a URDF text, by name (origins as Pinocchio reads them: rpy fixed axes).

    Raises:
        ModelFileError: the text is not a URDF.
    """
    try:
        root = ET.fromstring(urdf_text)
    except ET.ParseError as exc:
        raise ModelFileError(f"not a URDF: {exc}") from None
    joints = {}
    for element in root.iter("joint"):
        origin = element.find("origin")
        xyz = _floats(None if origin is None else origin.get("xyz"), "0 0 0")
        rpy = _floats(None if origin is None else origin.get("rpy"), "0 0 0")
        axis_element = element.find("axis")
        axis = _floats(None if axis_element is None else axis_element.get("xyz"), "1 0 0")
        limit = element.find("limit")
        limits = None
        if limit is not None:
            limits = tuple(float(limit.get(k, "0")) for k in ("lower", "upper", "velocity", "effort"))
        joints[element.get("name")] = UrdfJoint(
            element.get("type"),
            element.find("parent").get("link"),  # type: ignore[union-attr]
            element.find("child").get("link"),  # type: ignore[union-attr]
            pin.SE3(pin.rpy.rpyToMatrix(rpy), xyz),
            axis / np.linalg.norm(axis),
            limits,  # type: ignore[arg-type]
        )
    return joints


def rotation_between(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The smallest rotation taking unit vector ``a`` to unit vector ``b``."""
    if np.array_equal(a, b):
        return np.eye(3)
    ax, ay, az = a.tolist()
    bx, by, bz = b.tolist()
    v = np.array([ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx])
    c = ax * bx + ay * by + az * bz
    if c < -1.0 + 1e-12:  # opposite: half a turn about any axis normal to a
        normal = np.cross(a, np.eye(3)[int(np.argmin(np.abs(a)))])
        normal /= np.linalg.norm(normal)
        return 2.0 * np.outer(normal, normal) - np.eye(3)
    K = pin.skew(v)
    return np.eye(3) + K + K @ K / (1.0 + c)


#: Steps of a write, one per frame of the model (after the universe): what its placement is made of.
_JOINT, _FIXED, _ROOT_BODY, _TURNED_BODY, _FIXED_BODY = range(5)


class UrdfKinematicsUpdate:
    """Writes the kinematics of URDFs of one tree into a model parsed from one of them.

    Args:
        model: The Pinocchio model, as ``pin.buildModelFromXML(urdf_text)`` returned it
            (no root joint added).
        urdf_text: The URDF it was parsed from.

    Raises:
        ModelFileError: the model's joints or frames are not those of the URDF.
    """

    def __init__(self, model: pin.Model, urdf_text: str) -> None:
        self.model = model
        joints = parse_urdf_joints(urdf_text)
        self._names = frozenset(joints)
        self._parsed_axes = {name: joint.axis for name, joint in joints.items() if joint.kind in MOVING_TYPES}
        self._moving = frozenset(self._parsed_axes)
        moving = {model.names[j] for j in range(1, model.njoints)}
        if moving != self._moving:
            raise ModelFileError("the model's joints are not the URDF's moving joints")
        self._joint_of_link = {joint.child: name for name, joint in joints.items()}
        self._plan = self._frame_plan(joints)
        self._frame_ids: dict[str, int] = {}

    def _frame_plan(self, joints: dict[str, UrdfJoint]) -> list[tuple]:
        """Per frame, the step that writes its placement: the tree's structure, the same for every URDF of it."""
        model = self.model
        plan: list[tuple] = []
        for k in range(1, len(model.frames)):  # frame 0 is the universe
            frame = model.frames[k]
            if frame.type == pin.FrameType.JOINT:
                joint = joints[frame.name]
                j = frame.parentJoint
                plan.append((_JOINT, k, frame.name, joint.parent, j, model.joints[j].idx_q, model.joints[j].idx_v, joint.kind))
            elif frame.type == pin.FrameType.FIXED_JOINT:
                plan.append((_FIXED, k, frame.name, joints[frame.name].parent))
            elif frame.type == pin.FrameType.BODY:
                by = self._joint_of_link.get(frame.name)
                if by is None:  # the root link
                    plan.append((_ROOT_BODY, k, frame.name))
                elif joints[by].kind in MOVING_TYPES:
                    plan.append((_TURNED_BODY, k, frame.name, by))
                else:
                    plan.append((_FIXED_BODY, k, frame.name, frame.parentFrame))
        return plan

    def write(self, urdf_text: str, constraints: Iterable = (), anchors: Iterable[tuple[str, str]] = ()) -> None:
        """Make the model that of ``urdf_text`` (same tree), in place.

        Args:
            urdf_text: A URDF of the same joints, links and joint types.
            constraints: Constraint models of the model (e.g. ``PointAnchorConstraintModel``)
                whose anchors are frames; their ``joint1_placement`` / ``joint2_placement``
                are rewritten from the frames named in ``anchors``.
            anchors: Per constraint model, the names of its two frames.

        Raises:
            ModelFileError: the URDF's joints are not the model's.
        """
        joints = parse_urdf_joints(urdf_text)
        if set(joints) != self._names:
            raise ModelFileError("the URDF's joints are not those of the model")
        self.write_kinematics(
            {name: joint.origin for name, joint in joints.items()},
            {name: joints[name].axis for name in self._moving},
            {name: joint.limits for name, joint in joints.items() if joint.limits is not None},
            constraints,
            anchors,
        )

    def write_kinematics(
        self,
        origins: Mapping[str, pin.SE3],
        axes: Mapping[str, np.ndarray],
        limits: Mapping[str, tuple[float, float, float, float]] | None = None,
        constraints: Iterable = (),
        anchors: Iterable[tuple[str, str]] = (),
    ) -> None:
        """Make the model that of a URDF of the same tree given by its numbers, in place (no text).

        Args:
            origins: Every joint's origin in its parent link's frame (SE3, m), by URDF name.
            axes: Every moving joint's unit axis in its joint frame.
            limits: ``(lower, upper, velocity, effort)`` (SI) of the joints whose limits to
                write; the others keep theirs (continuous joints: velocity and effort only).
            constraints, anchors: As in :meth:`write`.

        Raises:
            ModelFileError: ``origins`` is not every joint, or ``axes`` not every moving joint.
        """
        if origins.keys() != self._names or axes.keys() != self._moving:
            raise ModelFileError("the placements' joints are not those of the model")
        model = self.model
        # A turned axis keeps its joint type: the turn goes into the joint placement, its
        # inverse into the child link's frame (None: the axis is the parsed one).
        turn = {}
        for name, parsed in self._parsed_axes.items():
            axis = axes[name]
            turn[name] = None if parsed.tolist() == axis.tolist() else rotation_between(parsed, axis)  # lists: cheaper than numpy here
        limits = limits or {}
        frames = model.frames
        link_placement: dict[str, pin.SE3] = {}  # link frame in its Pinocchio joint's frame
        identity = pin.SE3.Identity()
        for step in self._plan:
            kind, k, name = step[0], step[1], step[2]
            if kind == _JOINT:
                _, _, _, parent, j, q, v, urdf_kind = step
                placement = link_placement.get(parent, identity) * origins[name]
                if turn[name] is not None:
                    placement = placement * pin.SE3(turn[name], np.zeros(3))
                model.jointPlacements[j] = placement
                if name in limits:
                    lower, upper, velocity, effort = limits[name]
                    if urdf_kind != "continuous":
                        model.lowerPositionLimit[q], model.upperPositionLimit[q] = lower, upper
                    model.velocityLimit[v], model.effortLimit[v] = velocity, effort
                continue
            frame = frames[k]
            if kind == _FIXED:
                frame.placement = link_placement.get(step[3], identity) * origins[name]
            elif kind == _ROOT_BODY:
                frame.placement = identity
            elif kind == _TURNED_BODY:
                R = turn[step[3]]
                frame.placement = identity if R is None else pin.SE3(R.T, np.zeros(3))
            else:
                frame.placement = frames[step[3]].placement
            if kind != _FIXED:
                link_placement[name] = frame.placement
            frames[k] = frame
        for cm, (first, second) in zip(constraints, anchors):
            cm.joint1_placement = frames[self._frame_id(first)].placement
            cm.joint2_placement = frames[self._frame_id(second)].placement

    def _frame_id(self, name: str) -> int:
        try:
            return self._frame_ids[name]
        except KeyError:
            frame_id = self._frame_ids[name] = self.model.getFrameId(name)
            return frame_id


__all__ = ["UrdfJoint", "UrdfKinematicsUpdate", "parse_urdf_joints", "rotation_between"]
