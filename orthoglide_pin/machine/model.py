"""The closed-chain Pinocchio model: tree from the URDF, loops from the sidecar.

Constraint choice: pin 4.x's ``PointAnchorConstraintModel`` (3 rows) for the
parallelogram cuts and ``FrameAnchorConstraintModel`` (6 rows) for the platform welds.
They are the 4.x kinematic constraint classes; their residual
(``constraint_position_error``) and ``jacobian`` are what the closure solver needs, and
the point-anchor Jacobian is exactly the derivative of its residual. The legacy
``RigidConstraintModel`` would work too but uses the opposite sign convention and is
kept in 4.x for compatibility only.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin
import yaml

from ..errors import OrthoglideError
from .geometry import LEGS, PROTOTYPE, Geometry
from .urdf import generate_sidecar, generate_urdf


@dataclass
class OrthoglideModel:
    """A Pinocchio tree model with its loop-closure constraints.

    Attributes:
        geometry: The geometry the URDF was generated from (None if loaded from files).
        model: Pinocchio model of the tree (all joints 1-DOF, so nq == nv).
        visual_model: Visual geometry from the URDF.
        constraints: Constraint models, in sidecar order.
        constraint_kinds: ``"3d"`` or ``"6d"`` per constraint.
        constraint_names: ``"frame1~frame2"`` per constraint.
        actuated: q indices of the actuated joints (x, y, z).
        passive: q indices of every other joint, ascending.
    """

    geometry: Geometry | None
    model: pin.Model
    visual_model: pin.GeometryModel
    constraints: list
    constraint_kinds: list[str]
    constraint_names: list[str]
    actuated: np.ndarray
    passive: np.ndarray
    frame_ids: dict[str, int] = field(default_factory=dict)

    @classmethod
    def from_geometry(cls, geometry: Geometry = PROTOTYPE, visuals: bool = True) -> OrthoglideModel:
        """Generate the URDF and sidecar for ``geometry`` in memory and load them.

        Args:
            geometry: The geometry.
            visuals: Also build the visual geometry (only a viewer needs it); without,
                ``visual_model`` is empty.
        """
        return cls._load(generate_urdf(geometry), yaml.safe_load(generate_sidecar()), geometry, visuals)

    @classmethod
    def from_files(cls, urdf_path: str | Path, sidecar_path: str | Path) -> OrthoglideModel:
        """Load a URDF and its Extended-URDF sidecar YAML."""
        urdf_text = Path(urdf_path).read_text()
        sidecar = yaml.safe_load(Path(sidecar_path).read_text())
        return cls._load(urdf_text, sidecar, None)

    @classmethod
    def _load(cls, urdf_text: str, sidecar: dict, geometry: Geometry | None, visuals: bool = True) -> OrthoglideModel:
        model = pin.buildModelFromXML(urdf_text)
        visual_model = pin.buildGeomFromUrdfString(model, urdf_text, pin.GeometryType.VISUAL) if visuals else pin.GeometryModel()
        return cls.from_pinocchio(model, visual_model, sidecar, geometry)

    @classmethod
    def from_pinocchio(
        cls, model: pin.Model, visual_model: pin.GeometryModel, sidecar: dict, geometry: Geometry | None = None
    ) -> OrthoglideModel:
        """Wrap any Pinocchio model of 1-DOF joints with loops given as a sidecar mapping.

        ``sidecar`` follows the Extended-URDF convention: ``closed_loop`` (frame pairs),
        ``type`` (``3d``/``6d`` each) and ``name_mot`` (actuated joint names).
        """
        if model.nq != model.nv:
            raise OrthoglideError("expected a model of 1-DOF joints only (nq == nv)")
        constraints, kinds, names = build_constraints(model, sidecar)
        missing = [n for n in sidecar.get("name_mot", []) if not model.existJointName(n)]
        if missing:
            raise OrthoglideError(f"sidecar names actuated joint(s) the model lacks: {', '.join(missing)}")
        actuated = np.array([model.joints[model.getJointId(n)].idx_q for n in sidecar["name_mot"]], dtype=int)
        passive = np.array(sorted(set(range(model.nq)) - set(actuated.tolist())), dtype=int)
        frame_ids = {f.name: i for i, f in enumerate(model.frames)}
        return cls(geometry, model, visual_model, constraints, kinds, names, actuated, passive, frame_ids)

    def frame_id(self, name: str) -> int:
        """Index of a named frame (e.g. ``"tcp"``, ``"x_B"``, ``"y_bar1_mid"``)."""
        try:
            return self.frame_ids[name]
        except KeyError:
            raise OrthoglideError(f"no frame named {name!r} in the model") from None

    def leg_frames(self, leg: str) -> list[str]:
        """Named frames of a leg: midline ends, bar midpoints, cut frames."""
        return [f"{leg}_{n}" for n in ("B", "C", "bar1_mid", "bar2_mid", "bar2_end", "pa4")]


def build_constraints(model: pin.Model, sidecar: dict) -> tuple[list, list[str], list[str]]:
    """Constraint models from an Extended-URDF sidecar (frame pairs and their type)."""
    try:
        pairs = sidecar["closed_loop"]
        kinds = [str(k).lower() for k in sidecar["type"]]
    except (KeyError, TypeError):
        raise OrthoglideError("sidecar must define 'closed_loop' and 'type'") from None
    if len(pairs) != len(kinds):
        raise OrthoglideError("sidecar: 'closed_loop' and 'type' differ in length")
    constraints, names = [], []
    for (name1, name2), kind in zip(pairs, kinds):
        f1, f2 = (model.frames[_frame_id(model, n)] for n in (name1, name2))
        args = (model, f1.parentJoint, f1.placement, f2.parentJoint, f2.placement)
        if kind == "3d":
            constraints.append(pin.PointAnchorConstraintModel(*args))
        elif kind == "6d":
            constraints.append(pin.FrameAnchorConstraintModel(*args))
        else:
            raise OrthoglideError(f"sidecar: constraint type {kind!r} is neither 3d nor 6d")
        names.append(f"{name1}~{name2}")
    return constraints, kinds, names


def _frame_id(model: pin.Model, name: str) -> int:
    if not model.existFrame(name):
        raise OrthoglideError(f"sidecar names frame {name!r}, which the URDF lacks")
    return model.getFrameId(name)


__all__ = ["OrthoglideModel", "build_constraints", "LEGS"]
