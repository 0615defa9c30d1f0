"""A closed kinematic chain from a URDF (the tree) and its Extended-URDF sidecar (the loops).

The sidecar convention is that of Gepetto's example-parallel-robots, a YAML mapping:

* ``closed_loop``: frame pairs to close, ``[[frame_a, frame_b], ...]``;
* ``type``: per pair, ``3d`` (the two frame origins coincide) or ``6d`` (the frames weld);
* ``name_mot``: the actuated joints (1-DOF), in the order motor values are given;
* ``joint_name`` / ``joint_type`` (optional): joints of the URDF to replace, because URDF
  cannot say them: ``SPHERICAL`` (a ball joint at the joint's placement), ``CARDAN`` or
  ``UJOINT`` (a universal joint: a revolute about the joint frame's x named ``<name>_X``,
  then one about its y named ``<name>_Y``), ``FIXED`` (the joint is locked at its zero).

Loops become Pinocchio 4 kinematic constraints: ``PointAnchorConstraintModel`` for
``3d`` and ``FrameAnchorConstraintModel`` for ``6d``. Meshes named ``package://...`` are
looked up in ``package_dirs``. The root is fixed, or a free flyer on request.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin

from ..errors import ModelFileError

#: Constraint types of the sidecar and the Pinocchio class of each.
CONSTRAINT_TYPES = {"3d": pin.PointAnchorConstraintModel, "6d": pin.FrameAnchorConstraintModel}
#: Joint replacements of the sidecar's ``joint_type`` (``UJOINT`` is a synonym of ``CARDAN``).
JOINT_TYPES = ("SPHERICAL", "CARDAN", "UJOINT", "FIXED")


@dataclass(frozen=True)
class Loop:
    """One loop cut: two frames that must coincide (``3d``) or be welded (``6d``).

    Attributes:
        frame1: Name of the first frame (the residual is expressed in it).
        frame2: Name of the second frame.
        kind: ``"3d"`` or ``"6d"``.
    """

    frame1: str
    frame2: str
    kind: str

    @property
    def name(self) -> str:
        """``"frame1~frame2"``."""
        return f"{self.frame1}~{self.frame2}"


@dataclass(frozen=True)
class Sidecar:
    """The parsed Extended-URDF sidecar.

    Attributes:
        loops: The loop cuts, in the order their residuals are stacked.
        actuated: Names of the actuated joints.
        replacements: ``(joint name, joint type)`` pairs to apply to the URDF tree.
    """

    loops: tuple[Loop, ...]
    actuated: tuple[str, ...]
    replacements: tuple[tuple[str, str], ...] = ()


@dataclass(frozen=True)
class ClosedChain:
    """A Pinocchio tree, its loop-closure constraints and which joints are driven.

    Attributes:
        model: The tree (joints may have ``nq != nv``, e.g. spherical or a free flyer).
        visual_model: Visual geometry (None if not loaded).
        collision_model: Collision geometry (None if not loaded).
        loops: The loop cuts, in sidecar order.
        constraints: One Pinocchio constraint model per loop.
        actuated: Names of the actuated joints.
        actuated_q: Configuration index of each actuated joint (read-only).
        actuated_v: Velocity index of each actuated joint (read-only).
        fixed_v: Velocity indices the closure keeps: the actuated joints and the
            free-flyer root, ascending (read-only).
        passive_v: Every other velocity index, ascending (read-only).
        free_flyer: True when the root joint is a free flyer.
    """

    model: pin.Model
    visual_model: pin.GeometryModel | None
    collision_model: pin.GeometryModel | None
    loops: tuple[Loop, ...]
    constraints: tuple
    actuated: tuple[str, ...]
    actuated_q: np.ndarray
    actuated_v: np.ndarray
    fixed_v: np.ndarray
    passive_v: np.ndarray
    free_flyer: bool

    def frame_id(self, name: str) -> int:
        """Index of a named frame; raises :class:`ModelFileError` if there is none."""
        return _frame_id(self.model, name, "the model")

    def with_motor_values(self, q: np.ndarray, values: Sequence[float]) -> np.ndarray:
        """A copy of ``q`` with the actuated joints set to ``values`` (order of ``actuated``) [m, rad]."""
        values = np.asarray(values, dtype=float)
        if values.shape != self.actuated_q.shape:
            raise ModelFileError(f"expected {self.actuated_q.size} motor values ({', '.join(self.actuated)}), got {values.size}")
        out = np.array(q, dtype=float)
        out[self.actuated_q] = values
        return out


def read_sidecar(path: str | Path) -> dict:
    """The sidecar YAML as a mapping; a clear error if it cannot be read or parsed."""
    import yaml  # only for a file: a generated sidecar is handed over as a mapping

    try:
        data = yaml.safe_load(Path(path).read_text())
    except OSError as exc:
        raise ModelFileError(f"cannot read sidecar {path}: {exc.strerror}") from None
    except yaml.YAMLError as exc:
        raise ModelFileError(f"sidecar {path} is not valid YAML: {str(exc).splitlines()[0]}") from None
    if not isinstance(data, Mapping):
        raise ModelFileError(f"sidecar {path} must be a YAML mapping (closed_loop, type, name_mot)")
    return dict(data)


def parse_sidecar(sidecar: Mapping) -> Sidecar:
    """Check the structure of a sidecar mapping (names are checked against the model later)."""
    try:
        pairs, kinds = sidecar["closed_loop"], sidecar["type"]
    except (KeyError, TypeError):
        raise ModelFileError("sidecar must define 'closed_loop' and 'type'") from None
    if not isinstance(pairs, list) or not isinstance(kinds, list) or len(pairs) != len(kinds):
        raise ModelFileError("sidecar: 'closed_loop' and 'type' must be lists of the same length")
    loops = []
    for pair, kind in zip(pairs, kinds):
        if not (isinstance(pair, (list, tuple)) and len(pair) == 2):
            raise ModelFileError(f"sidecar: a closed_loop entry must be a pair of frame names, got {pair!r}")
        kind = str(kind).lower()
        if kind not in CONSTRAINT_TYPES:
            raise ModelFileError(f"sidecar: constraint type {kind!r} is neither 3d nor 6d")
        loops.append(Loop(str(pair[0]), str(pair[1]), kind))
    actuated = sidecar.get("name_mot", [])
    if not isinstance(actuated, list):
        raise ModelFileError("sidecar: 'name_mot' must be a list of joint names")
    names, types = sidecar.get("joint_name", []) or [], sidecar.get("joint_type", []) or []
    if not isinstance(names, list) or not isinstance(types, list) or len(names) != len(types):
        raise ModelFileError("sidecar: 'joint_name' and 'joint_type' must be lists of the same length")
    replacements = []
    for name, kind in zip(names, types):
        kind = str(kind).upper()
        if kind not in JOINT_TYPES:
            raise ModelFileError(f"sidecar: joint type {kind!r} of joint {name!r} is not one of {', '.join(JOINT_TYPES)}")
        replacements.append((str(name), kind))
    return Sidecar(tuple(loops), tuple(str(n) for n in actuated), tuple(replacements))


def load_closed_chain(
    urdf_path: str | Path,
    sidecar: str | Path | Mapping | None = None,
    package_dirs: Sequence[str | Path] | None = None,
    free_flyer: bool = False,
    geometry: bool = True,
) -> ClosedChain:
    """Load a URDF and its sidecar (default: the ``.yaml`` beside the URDF).

    Args:
        urdf_path: The URDF file.
        sidecar: The sidecar file or an already-read mapping.
        package_dirs: Folders where ``package://`` meshes are looked up (default: the
            URDF's folder).
        free_flyer: Put a free-flyer joint at the root (kept fixed by the closure).
        geometry: Also build the visual and collision models (reads the meshes).

    Raises:
        ModelFileError: unreadable files, a sidecar naming a frame or joint the URDF
            lacks, an unknown constraint or joint type, a mesh that cannot be found.
    """
    urdf_path = Path(urdf_path)
    try:
        urdf_text = urdf_path.read_text()
    except OSError as exc:
        raise ModelFileError(f"cannot read URDF {urdf_path}: {exc.strerror}") from None
    if sidecar is None:
        sidecar = urdf_path.with_suffix(".yaml")
    if not isinstance(sidecar, Mapping):
        sidecar = read_sidecar(sidecar)
    dirs = [urdf_path.parent] if package_dirs is None else list(package_dirs)
    return closed_chain_from_urdf(urdf_text, sidecar, dirs, free_flyer, geometry)


def closed_chain_from_urdf(
    urdf_text: str,
    sidecar: Mapping,
    package_dirs: Sequence[str | Path] = (),
    free_flyer: bool = False,
    geometry: bool = True,
) -> ClosedChain:
    """:func:`load_closed_chain` from URDF text and a sidecar mapping."""
    parsed = parse_sidecar(sidecar)
    try:
        model = pin.buildModelFromXML(urdf_text, pin.JointModelFreeFlyer()) if free_flyer else pin.buildModelFromXML(urdf_text)
    except (ValueError, RuntimeError) as exc:
        raise ModelFileError(f"the URDF cannot be parsed: {str(exc).strip().splitlines()[0]}") from None
    visual = collision = None
    if geometry:
        visual, collision = (
            _geometry_model(model, urdf_text, kind, package_dirs) for kind in (pin.GeometryType.VISUAL, pin.GeometryType.COLLISION)
        )
    return closed_chain_from_model(model, parsed, visual, collision, free_flyer)


def closed_chain_from_model(
    model: pin.Model,
    sidecar: Sidecar | Mapping,
    visual_model: pin.GeometryModel | None = None,
    collision_model: pin.GeometryModel | None = None,
    free_flyer: bool = False,
) -> ClosedChain:
    """Apply a sidecar (joint replacements, loops, motors) to a Pinocchio tree."""
    parsed = sidecar if isinstance(sidecar, Sidecar) else parse_sidecar(sidecar)
    if parsed.replacements:
        model, visual_model, collision_model = replace_joints(model, parsed.replacements, visual_model, collision_model)
    constraints = tuple(build_constraint(model, loop) for loop in parsed.loops)
    missing = [n for n in parsed.actuated if not model.existJointName(n)]
    if missing:
        raise ModelFileError(f"sidecar names actuated joint(s) the model lacks: {_with_suggestions(missing, list(model.names))}")
    joints = [model.joints[model.getJointId(n)] for n in parsed.actuated]
    multi = [n for n, j in zip(parsed.actuated, joints) if j.nv != 1 or j.nq != 1]
    if multi:
        raise ModelFileError(f"actuated joint(s) {', '.join(multi)} must have one degree of freedom")
    actuated_v = [j.idx_v for j in joints]
    root_v = list(range(model.joints[1].nv)) if free_flyer else []
    fixed_v = sorted(set(actuated_v) | set(root_v))
    passive_v = sorted(set(range(model.nv)) - set(fixed_v))
    return ClosedChain(
        model,
        visual_model,
        collision_model,
        parsed.loops,
        constraints,
        parsed.actuated,
        _read_only([j.idx_q for j in joints]),
        _read_only(actuated_v),
        _read_only(fixed_v),
        _read_only(passive_v),
        free_flyer,
    )


def build_constraint(model: pin.Model, loop: Loop):
    """The Pinocchio constraint model of one loop cut."""
    f1, f2 = (model.frames[_frame_id(model, name, "the URDF")] for name in (loop.frame1, loop.frame2))
    try:
        cls = CONSTRAINT_TYPES[loop.kind]
    except KeyError:
        raise ModelFileError(f"sidecar: constraint type {loop.kind!r} is neither 3d nor 6d") from None
    return cls(model, f1.parentJoint, f1.placement, f2.parentJoint, f2.placement)


def replace_joints(
    model: pin.Model,
    replacements: Sequence[tuple[str, str]],
    visual_model: pin.GeometryModel | None = None,
    collision_model: pin.GeometryModel | None = None,
) -> tuple[pin.Model, pin.GeometryModel | None, pin.GeometryModel | None]:
    """The tree with the named joints replaced (see the module docstring for the types).

    Joint placements, bodies and frames are kept; a replaced joint's limits are
    Pinocchio's defaults (URDF gives none for the new type).
    """
    kinds = dict(replacements)
    missing = [n for n in kinds if not model.existJointName(n)]
    if missing:
        raise ModelFileError(f"sidecar joint_name names joint(s) the URDF lacks: {_with_suggestions(missing, list(model.names))}")
    new = pin.Model()
    new.name = model.name
    new.gravity = model.gravity
    renamed = {}  # old joint name -> new joint id carrying its body
    to_lock = []
    for jid in range(1, model.njoints):
        name = model.names[jid]
        parent = renamed[model.names[model.parents[jid]]] if model.parents[jid] > 0 else 0
        placement = model.jointPlacements[jid]
        kind = kinds.get(name)
        if kind == "SPHERICAL":
            nid = new.addJoint(parent, pin.JointModelSpherical(), placement, name)
        elif kind in ("CARDAN", "UJOINT"):
            first = new.addJoint(parent, pin.JointModelRX(), placement, f"{name}_X")
            nid = new.addJoint(first, pin.JointModelRY(), pin.SE3.Identity(), f"{name}_Y")
        else:
            nid = _copy_joint(model, new, jid, parent)
            if kind == "FIXED":
                to_lock.append(nid)
        new.appendBodyToJoint(nid, model.inertias[jid], pin.SE3.Identity())
        renamed[name] = nid
    for frame in list(model.frames)[1:]:
        parent = renamed[model.names[frame.parentJoint]] if frame.parentJoint > 0 else 0
        new.addFrame(pin.Frame(frame.name, parent, frame.parentFrame, frame.placement, frame.type, frame.inertia), False)
    geometries = [_reparented(g, model, new, renamed) if g is not None else None for g in (visual_model, collision_model)]
    if to_lock:
        present = [g for g in geometries if g is not None]
        new, reduced = (
            pin.buildReducedModel(new, present, to_lock, pin.neutral(new))
            if present
            else (pin.buildReducedModel(new, to_lock, pin.neutral(new)), [])
        )
        reduced = list(reduced)
        geometries = [reduced.pop(0) if g is not None else None for g in geometries]
    return new, geometries[0], geometries[1]


def _copy_joint(model: pin.Model, new: pin.Model, jid: int, parent: int) -> int:
    joint = model.joints[jid]
    q, v = slice(joint.idx_q, joint.idx_q + joint.nq), slice(joint.idx_v, joint.idx_v + joint.nv)
    return new.addJoint(
        parent,
        joint,
        model.jointPlacements[jid],
        model.names[jid],
        model.effortLimit[v],
        model.velocityLimit[v],
        model.lowerPositionLimit[q],
        model.upperPositionLimit[q],
    )


def _reparented(geometry_model: pin.GeometryModel, old: pin.Model, new: pin.Model, renamed: dict) -> pin.GeometryModel:
    out = geometry_model.copy()
    for obj in out.geometryObjects:
        obj.parentJoint = renamed[old.names[obj.parentJoint]] if obj.parentJoint > 0 else 0
        obj.parentFrame = new.getFrameId(old.frames[obj.parentFrame].name)
    return out


def _geometry_model(model: pin.Model, urdf_text: str, kind: pin.GeometryType, package_dirs: Sequence[str | Path]) -> pin.GeometryModel:
    dirs = [str(d) for d in package_dirs]
    try:
        return pin.buildGeomFromUrdfString(model, urdf_text, kind, package_dirs=dirs)
    except ValueError as exc:
        text = str(exc)
        if "could not be found" not in text:
            raise ModelFileError(f"the URDF's geometry cannot be read: {text.strip().splitlines()[0]}") from None
        mesh = text.split("Mesh ", 1)[-1].split(" could not be found", 1)[0]
        link = _link_of_mesh(urdf_text, mesh)
        where = ", ".join(dirs) if dirs else "(no package_dirs given)"
        raise ModelFileError(
            f"mesh {mesh} of link {link!r} not found: looked under {where} (package:// paths are relative to each)"
        ) from None


def _link_of_mesh(urdf_text: str, filename: str) -> str:
    import xml.etree.ElementTree as ET  # only for this error message; Pinocchio parses the URDF

    root = ET.fromstring(urdf_text)
    for link in root.iter("link"):
        for mesh in link.iter("mesh"):
            if mesh.get("filename") == filename:
                return link.get("name", "?")
    return "?"


def _frame_id(model: pin.Model, name: str, where: str) -> int:
    if not model.existFrame(name):
        raise ModelFileError(f"sidecar names frame {_with_suggestions([name], [f.name for f in model.frames])}, which {where} lacks")
    return model.getFrameId(name)


def _with_suggestions(names: Sequence[str], known: Sequence[str]) -> str:
    """``'a' (did you mean 'b'?), 'c'``: each missing name with the closest known one."""
    import difflib  # only on the way to an error

    parts = []
    for name in names:
        close = difflib.get_close_matches(name, known, n=1, cutoff=0.8)
        parts.append(f"{name!r} (did you mean {close[0]!r}?)" if close else repr(name))
    return ", ".join(parts)


def _read_only(values) -> np.ndarray:
    out = np.array(values, dtype=int)
    out.setflags(write=False)
    return out


__all__ = [
    "CONSTRAINT_TYPES",
    "JOINT_TYPES",
    "ClosedChain",
    "Loop",
    "Sidecar",
    "build_constraint",
    "closed_chain_from_model",
    "closed_chain_from_urdf",
    "load_closed_chain",
    "parse_sidecar",
    "read_sidecar",
    "replace_joints",
]
