"""MJCF (MuJoCo's format) of a closed chain: the tree as nested bodies, the loops as equalities.

The file is read by MuJoCo and by Pinocchio's own MJCF parser
(``buildModelsAndConstraintsFromMJCF``), so the closure can be checked with a second
engine. What it holds:

* one root body under ``<worldbody>`` (Pinocchio parses only the first one), fixed to the
  world, carrying the ground geometry; every joint of the Pinocchio tree is a body
  nested in its parent's, placed by the joint placement (MJCF's body frame is
  Pinocchio's joint frame), with the joint's merged inertia (``fullinertia``);
* ``hinge``, ``slide``, ``ball`` joints (and ``free`` for a free-flyer root), limits
  as ranges;
* the visual primitives (boxes and cylinders) as geoms that do not collide (the
  links of a closed chain overlap at their joints), massless (the inertias are given);
* a site at every loop frame, and ``<equality>`` ``connect`` (``3d``) and ``weld``
  (``6d``) between the two sites of each loop: with sites, both engines read the
  constraint as "these two site frames coincide", whatever the configuration the
  file is written in;
* the actuated joints driven by ``<position>`` actuators (or none: ``actuators="none"``
  leaves them passive, to be held by the caller).

Lengths are metres, angles radians (``<compiler angle="radian">``).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ..errors import ModelFileError
from .loader import ClosedChain


@dataclass(frozen=True)
class PositionActuation:
    """Gains of the ``<position>`` actuators on the actuated joints.

    Attributes:
        kp: Position gain [N/m or N m/rad].
        kv: Velocity gain (damping) [N s/m or N m s/rad].
    """

    kp: float = 2.0e4
    kv: float = 4.0e2


#: Joint damping of every joint [N s/m or N m s/rad] and armature [kg or kg m^2]: they let a
#: perturbed chain settle; no effect on a static closure.
JOINT_DAMPING = 0.05
JOINT_ARMATURE = 1e-4


def _num(v: float) -> str:
    return "0" if v == 0.0 else repr(float(v))


def _vec(v) -> str:
    return " ".join(_num(float(x)) for x in v)


def _pose(element: ET.Element, placement: pin.SE3) -> None:
    if np.any(placement.translation != 0.0):
        element.set("pos", _vec(placement.translation))
    if not np.array_equal(placement.rotation, np.eye(3)):
        x, y, z, w = pin.Quaternion(placement.rotation).coeffs()
        element.set("quat", _vec((w, x, y, z)))


def chain_to_mjcf(
    chain: ClosedChain,
    name: str = "robot",
    actuation: PositionActuation | None = PositionActuation(),  # noqa: B008 - a frozen value
    extra_sites: Sequence[str] = (),
) -> str:
    """MJCF text of a closed chain (see the module docstring).

    Args:
        chain: The chain; its visual model gives the geoms (boxes and cylinders only).
        name: The model's name.
        actuation: Gains of the position actuators on the actuated joints; None for none.
        extra_sites: More frames to mark with a site (e.g. a tool point).

    Raises:
        ModelFileError: a joint or geometry type that MJCF export does not handle.
    """
    model = chain.model
    root = ET.Element("mujoco", model=name)
    ET.SubElement(root, "compiler", angle="radian", inertiafromgeom="false", autolimits="true")
    defaults = ET.SubElement(root, "default")
    ET.SubElement(defaults, "joint", damping=_num(JOINT_DAMPING), armature=_num(JOINT_ARMATURE))
    ET.SubElement(defaults, "geom", contype="0", conaffinity="0", mass="0")
    world = ET.SubElement(root, "worldbody")
    bodies = {0: ET.SubElement(world, "body", name=f"{name}_base")}
    _inertial(bodies[0], pin.Inertia.Zero())
    for j in range(1, model.njoints):
        body = ET.SubElement(bodies[model.parents[j]], "body", name=_body_name(model, j))
        _pose(body, model.jointPlacements[j])
        _inertial(body, model.inertias[j])
        _joint(body, model, j)
        bodies[j] = body
    if chain.visual_model is not None:
        for obj in chain.visual_model.geometryObjects:
            _geom(bodies[obj.parentJoint], obj)
    loop_frames = [f for loop in chain.loops for f in (loop.frame1, loop.frame2)]
    for frame_name in dict.fromkeys([*loop_frames, *extra_sites]):
        frame = model.frames[chain.frame_id(frame_name)]
        site = ET.SubElement(bodies[frame.parentJoint], "site", name=frame_name, size="0.002")
        _pose(site, frame.placement)
    if chain.loops:
        equality = ET.SubElement(root, "equality")
        for loop in chain.loops:
            kind = "connect" if loop.kind == "3d" else "weld"
            ET.SubElement(equality, kind, name=loop.name, site1=loop.frame1, site2=loop.frame2)
    if actuation is not None and chain.actuated:
        actuators = ET.SubElement(root, "actuator")
        for joint_name in chain.actuated:
            j = model.getJointId(joint_name)
            q = model.joints[j].idx_q
            ET.SubElement(
                actuators,
                "position",
                name=f"{joint_name}_position",
                joint=joint_name,
                kp=_num(actuation.kp),
                kv=_num(actuation.kv),
                ctrlrange=_vec((model.lowerPositionLimit[q], model.upperPositionLimit[q])),
            )
    ET.indent(root)
    return ET.tostring(root, encoding="unicode") + "\n"


def _body_name(model: pin.Model, j: int) -> str:
    # The link the joint moves: the first BODY frame on that joint.
    for frame in model.frames:
        if frame.type == pin.FrameType.BODY and frame.parentJoint == j:
            return frame.name
    return f"{model.names[j]}_body"


#: Mass [kg] and principal moments [kg m^2] written for a massless body (both engines need
#: one): the fixed root, and frame-only links of some robots.
PLACEHOLDER_MASS = 1e-9
PLACEHOLDER_INERTIA = 1e-12


def _inertial(body: ET.Element, inertia: pin.Inertia) -> None:
    if inertia.mass <= 0.0:
        ET.SubElement(body, "inertial", pos="0 0 0", mass=_num(PLACEHOLDER_MASS), diaginertia=_vec([PLACEHOLDER_INERTIA] * 3))
        return
    I = inertia.inertia  # noqa: E741 - about the centre of mass, in the joint frame
    ET.SubElement(
        body,
        "inertial",
        pos=_vec(inertia.lever),
        mass=_num(inertia.mass),
        fullinertia=_vec((I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2])),
    )


_AXES = {"X": (1.0, 0.0, 0.0), "Y": (0.0, 1.0, 0.0), "Z": (0.0, 0.0, 1.0)}


def _joint(body: ET.Element, model: pin.Model, j: int) -> None:
    joint = model.joints[j]
    kind = joint.shortname()
    name = model.names[j]
    if kind == "JointModelFreeFlyer":
        ET.SubElement(body, "freejoint", name=name)
        return
    if kind == "JointModelSpherical":
        ET.SubElement(body, "joint", name=name, type="ball")
        return
    if kind.startswith("JointModelR") and kind[-1] in _AXES and len(kind) == len("JointModelRX"):
        mj_type, axis = "hinge", _AXES[kind[-1]]
    elif kind.startswith("JointModelP") and kind[-1] in _AXES and len(kind) == len("JointModelPX"):
        mj_type, axis = "slide", _AXES[kind[-1]]
    elif kind in ("JointModelRevoluteUnaligned", "JointModelPrismaticUnaligned"):
        mj_type = "hinge" if "Revolute" in kind else "slide"
        axis = tuple(model.joints[j].extract().axis)
    else:
        raise ModelFileError(f"MJCF export: joint {name!r} of type {kind} is not supported (revolute, prismatic, spherical, free flyer)")
    element = ET.SubElement(body, "joint", name=name, type=mj_type, axis=_vec(axis))
    q = joint.idx_q
    lower, upper = model.lowerPositionLimit[q], model.upperPositionLimit[q]
    if np.isfinite(lower) and np.isfinite(upper) and lower < upper and max(abs(lower), abs(upper)) < 1e10:
        element.set("range", _vec((lower, upper)))


def _geom(body: ET.Element, obj: pin.GeometryObject) -> None:
    shape = obj.geometry
    kind = type(shape).__name__
    if kind == "Box":
        attributes = {"type": "box", "size": _vec(shape.halfSide)}
    elif kind == "Cylinder":
        attributes = {"type": "cylinder", "size": _vec((shape.radius, shape.halfLength))}
    elif kind == "Sphere":
        attributes = {"type": "sphere", "size": _num(shape.radius)}
    else:
        raise ModelFileError(f"MJCF export: geometry {obj.name!r} is a {kind}; only boxes, cylinders and spheres are exported")
    geom = ET.SubElement(body, "geom", name=obj.name, rgba=_vec(obj.meshColor), **attributes)
    _pose(geom, obj.placement)


__all__ = ["JOINT_ARMATURE", "JOINT_DAMPING", "PLACEHOLDER_INERTIA", "PLACEHOLDER_MASS", "PositionActuation", "chain_to_mjcf"]
