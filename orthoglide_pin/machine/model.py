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

from ..closedchain.loader import ClosedChain, build_constraint, closed_chain_from_model, parse_sidecar
from ..errors import OrthoglideError
from .geometry import LEGS, PROTOTYPE, Geometry
from .urdf import generate_urdf, sidecar_data


@dataclass
class OrthoglideModel:
    """A Pinocchio tree model with its loop-closure constraints.

    Attributes:
        geometry: The geometry the URDF was generated from (None if loaded from files).
        model: Pinocchio model of the tree (all joints 1-DOF, but an optional free-flyer root).
        visual_model: Visual geometry from the URDF.
        constraints: Constraint models, in sidecar order.
        constraint_kinds: ``"3d"`` or ``"6d"`` per constraint.
        constraint_names: ``"frame1~frame2"`` per constraint.
        actuated: q indices of the actuated joints (x, y, z).
        passive: Velocity indices of every other joint but a free-flyer root, ascending
            (the q indices too when there is no free flyer).
        frame_ids: Frame index by name.
        chain: The generic closed chain this model wraps.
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
    chain: ClosedChain | None = None

    @classmethod
    def from_geometry(cls, geometry: Geometry = PROTOTYPE, visuals: bool = True, free_flyer: bool = False) -> OrthoglideModel:
        """Generate the URDF and sidecar for ``geometry`` in memory and load them.

        Args:
            geometry: The geometry.
            visuals: Also build the visual geometry (only a viewer needs it); without,
                ``visual_model`` is empty.
            free_flyer: Put the base on a free-flyer root joint (``q[:7]``: position and
                quaternion of the base), which the closure keeps where it is given.
        """
        return cls._load(generate_urdf(geometry), sidecar_data(), geometry, visuals, free_flyer)

    @classmethod
    def from_files(cls, urdf_path: str | Path, sidecar_path: str | Path) -> OrthoglideModel:
        """Load a URDF and its Extended-URDF sidecar YAML."""
        import yaml  # only for a file (the built-in model takes sidecar_data())

        urdf_text = Path(urdf_path).read_text()
        sidecar = yaml.safe_load(Path(sidecar_path).read_text())
        return cls._load(urdf_text, sidecar, None)

    @classmethod
    def _load(
        cls, urdf_text: str, sidecar: dict, geometry: Geometry | None, visuals: bool = True, free_flyer: bool = False
    ) -> OrthoglideModel:
        model = pin.buildModelFromXML(urdf_text, pin.JointModelFreeFlyer()) if free_flyer else pin.buildModelFromXML(urdf_text)
        visual_model = pin.buildGeomFromUrdfString(model, urdf_text, pin.GeometryType.VISUAL) if visuals else pin.GeometryModel()
        return cls.from_pinocchio(model, visual_model, sidecar, geometry, free_flyer)

    @classmethod
    def from_pinocchio(
        cls, model: pin.Model, visual_model: pin.GeometryModel, sidecar: dict, geometry: Geometry | None = None, free_flyer: bool = False
    ) -> OrthoglideModel:
        """Wrap a Pinocchio model with loops given as a sidecar mapping (generic core).

        ``sidecar`` follows the Extended-URDF convention: ``closed_loop`` (frame pairs),
        ``type`` (``3d``/``6d`` each) and ``name_mot`` (actuated joint names); see
        :mod:`orthoglide_pin.closedchain.loader`. With ``free_flyer`` the root joint is a
        free flyer (kept fixed by the closure); every other joint has one degree of freedom.
        """
        first = 2 if free_flyer else 1
        if free_flyer and (model.njoints < 2 or model.joints[1].shortname() != "JointModelFreeFlyer"):
            raise OrthoglideError("free_flyer: the model's root joint is not a free flyer")
        if any(model.joints[j].nq != 1 or model.joints[j].nv != 1 for j in range(first, model.njoints)):
            raise OrthoglideError("expected a model of 1-DOF joints only (nq == nv), apart from a free-flyer root (free_flyer=True)")
        chain = closed_chain_from_model(model, sidecar, visual_model, free_flyer=free_flyer)
        return cls.from_chain(chain, geometry)

    @classmethod
    def from_chain(cls, chain: ClosedChain, geometry: Geometry | None = None) -> OrthoglideModel:
        """Wrap a generic closed chain (built by :mod:`orthoglide_pin.closedchain.loader`)."""
        model = chain.model
        kinds = [loop.kind for loop in chain.loops]
        names = [loop.name for loop in chain.loops]
        frame_ids = {f.name: i for i, f in enumerate(model.frames)}
        actuated = np.array(chain.actuated_q, dtype=int)
        passive = np.array(chain.passive_v, dtype=int)
        return cls(geometry, model, chain.visual_model, list(chain.constraints), kinds, names, actuated, passive, frame_ids, chain)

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
    loops = parse_sidecar({"name_mot": [], **sidecar}).loops
    return [build_constraint(model, loop) for loop in loops], [loop.kind for loop in loops], [loop.name for loop in loops]


__all__ = ["OrthoglideModel", "build_constraints", "LEGS"]
