"""One Orthoglide: the object that owns its models, built once from a geometry.

A :class:`Machine` owns the closed-chain Pinocchio model (built once, from the URDF of
its first geometry, without visual geometry), the closure solver, the PSS models of the
actual and of the nominal geometry, and the gauge design of the paper; it caches the
solved postures and the simulated readings.

Changing the geometry (:meth:`Machine.set_geometry`, :meth:`Machine.set_parameters`)
does not parse a URDF again: the new joint placements, fixed-frame placements, merged
link inertias, actuator limits and constraint anchors are written into the existing
``pin.Model`` (see :mod:`orthoglide_pin.machine.placements`), and every cache is
dropped. ``tests/test_machine.py`` checks the updated model against one parsed from the
regenerated URDF. The elastostatic (VJM) model, once built (:attr:`Machine.elastostatics`),
is updated in place too, when it is next read after a geometry change (a fit or a rigid
study that moves the machine through many geometries and never reads it does not pay for
it): the same object, brought to the current geometry by the property. A reference kept
across a geometry change is the model of the geometry it was read at until it is read
again through :attr:`Machine.elastostatics` (``tests/test_vjm_update.py`` checks it
against fresh builds, ``tests/test_machine.py`` that each reader sees the current one).

Study code keeps what it derives from the machine in :meth:`Machine.memo` (for example
the reading sensitivity), which is dropped with the other caches when the geometry
changes.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from ..errors import GeometryError, OrthoglideError
from .closure import ClosureSolver
from .gauges import ExperimentDesign, GaugeExperiment, full_model_readings, paper_design
from .geometry import PARAMETERS, PROTOTYPE, Geometry
from .model import OrthoglideModel
from .placements import tree_placements
from .postures import POSTURES, PostureSolution, solve_postures
from .pss import PSSModel
from .stiffness_parameters import STIFFNESS_PARAMETERS, is_stiffness_parameter, stiffness_parameter, with_stiffness_parameters
from .urdf import actuated_joints, generate_urdf, physical_links, sidecar_data

if TYPE_CHECKING:
    from .elastostatics import ElastostaticModel


class Machine:
    """An Orthoglide built once from a geometry; its geometry can change in place.

    Args:
        geometry: The geometry (SI units).

    Attributes:
        omodel: The closed-chain model (its ``visual_model`` is empty: see
            :meth:`visual_model`).
        model: The Pinocchio model (``omodel.model``).
        solver: The closure solver of ``omodel``.
    """

    def __init__(self, geometry: Geometry = PROTOTYPE) -> None:
        if not isinstance(geometry, Geometry):
            raise GeometryError(f"a Machine is built from a Geometry, got {type(geometry).__name__}")
        urdf_text = generate_urdf(geometry)
        self.omodel = OrthoglideModel._load(urdf_text, sidecar_data(), geometry, visuals=False)
        self.model = self.omodel.model
        self.solver = ClosureSolver(self.omodel)
        self._link_inertias = _link_inertias(urdf_text)
        self._actuator_q = [self.model.joints[self.model.getJointId(n)].idx_q for n in actuated_joints()]
        self._geometry = geometry
        self._memo: dict[Any, Any] = {}
        self._elastostatics: ElastostaticModel | None = None
        self._check_placements_cover_model()
        self._frame_steps = _frame_steps(self.model)
        self._anchor_frames = [tuple(self.omodel.frame_id(n) for n in name.split("~")) for name in self.omodel.constraint_names]

    # ---- geometry ----------------------------------------------------------
    @property
    def geometry(self) -> Geometry:
        """The current geometry."""
        return self._geometry

    def set_geometry(self, geometry: Geometry) -> None:
        """Make this machine the machine of ``geometry``, in place (no URDF parsing).

        Raises:
            GeometryError: ``geometry`` is not a :class:`Geometry`.
        """
        if not isinstance(geometry, Geometry):
            raise GeometryError(f"expected a Geometry, got {type(geometry).__name__}")
        if geometry == self._geometry:
            return
        self._link_inertias = {
            name: link.pinocchio_inertia() for name, link in physical_links(geometry).items() if link.inertia is not None
        }
        self._write_placements(geometry)
        self._geometry = geometry
        self.omodel.geometry = geometry
        self.solver.geometry_changed()
        self._memo.clear()
        # The elastostatic model follows on its next read (:attr:`elastostatics`), not here.

    def parameter_vector(self, names: Sequence[str] = tuple(PARAMETERS)) -> np.ndarray:
        """Values of named parameters of the current geometry (SI: m, rad; stiffness ones as named)."""
        check_parameter_vector(np.zeros(len(names)), names)
        stiffness = self._geometry.stiffness
        return np.array([stiffness_parameter(stiffness, n) if is_stiffness_parameter(n) else self._geometry.parameter(n) for n in names])

    def set_parameters(self, values: Sequence[float] | np.ndarray, names: Sequence[str] = tuple(PARAMETERS)) -> None:
        """Set named parameters (absolute values, SI) and update in place.

        Args:
            values: One finite value per name.
            names: Parameter names: geometric ones of
                :data:`~orthoglide_pin.machine.geometry.PARAMETERS` (m, rad; the default
                is all of them, in that order) and stiffness ones of
                :data:`~orthoglide_pin.machine.stiffness_parameters.STIFFNESS_PARAMETERS`
                (SI unit in the name), in any mix.

        Raises:
            GeometryError: wrong length, non-finite values, unknown names, or a
                geometry or stiffness model that the values make invalid (the machine
                is then unchanged).
        """
        values = check_parameter_vector(values, names)
        stiffness, geometric = {}, {}
        for name, value in zip(names, values.tolist()):
            (stiffness if is_stiffness_parameter(name) else geometric)[name] = value
        geometry = self._geometry.with_parameters(geometric)
        if stiffness:
            geometry = geometry.replace(stiffness=with_stiffness_parameters(geometry.stiffness, stiffness))
        self.set_geometry(geometry)

    def set_stiffness(self, **values: float) -> None:
        """Set stiffness parameters by name (SI, e.g. ``young_modulus_Pa=70e9``) and update in place.

        The elastostatic model's springs and masses follow (the rigid model has none).

        Raises:
            GeometryError: unknown names, or values that are not positive finite numbers
                or make an invalid material or section (the machine is then unchanged).
        """
        self.set_parameters(list(values.values()), tuple(values))

    # ---- derived objects, built on first use ----------------------------------
    def memo(self, key: Any, build: Callable[[], Any]) -> Any:
        """``build()`` once per geometry: cached under ``key`` until the geometry changes."""
        try:
            return self._memo[key]
        except KeyError:
            value = self._memo[key] = build()
            return value

    @property
    def pss(self) -> PSSModel:
        """The PSS model of the current geometry (its six parameters)."""
        return self.solver.pss  # type: ignore[return-value]

    @property
    def elastostatics(self) -> ElastostaticModel:
        """The elastostatic (VJM) model of the current geometry, built on first use, once per machine.

        Its own Pinocchio model with the virtual springs of ``geometry.stiffness``
        (:mod:`orthoglide_pin.machine.elastostatics`). After a geometry change, reading it
        writes the new geometry into it in place (the same object, its spring factors
        kept): read it again after moving the machine rather than keeping it across the move.
        """
        if self._elastostatics is None:
            from .elastostatics import ElastostaticModel

            self._elastostatics = ElastostaticModel(self._geometry)
        else:  # a no-op at its geometry (ElastostaticModel.set_geometry compares first)
            self._elastostatics.set_geometry(self._geometry)
        return self._elastostatics

    @property
    def nominal_pss(self) -> PSSModel:
        """The PSS model of the nominal geometry: what the control software commands with."""
        return self.memo("nominal_pss", lambda: PSSModel.from_geometry(self._geometry.nominal()))

    @property
    def design(self) -> ExperimentDesign:
        """The paper's twelve readings for this geometry's actuator limits."""
        return self.memo("design", lambda: paper_design(self._geometry))

    def visual_model(self) -> pin.GeometryModel:
        """Visual geometry of the current geometry, for a viewer (built on first call)."""
        return self.memo(
            "visual_model", lambda: pin.buildGeomFromUrdfString(self.model, generate_urdf(self._geometry), pin.GeometryType.VISUAL)
        )

    def postures(self, names: tuple[str, ...] = POSTURES) -> list[PostureSolution]:
        """The calibration postures solved with the full model (cached)."""
        return self.memo(("postures", names), lambda: solve_postures(self._geometry, names, self.solver))

    def readings(self, design: ExperimentDesign | None = None) -> GaugeExperiment:
        """Observations of a design (default: the paper's twelve) by the full model (cached)."""
        design = design or self.design
        return self.memo(("readings", design), lambda: full_model_readings(self._geometry, self.solver, design))

    # ---- in-place update ---------------------------------------------------------
    def _write_placements(self, geometry: Geometry) -> None:
        model = self.model
        placements = tree_placements(geometry)
        for name, placement in placements.joints.items():
            model.jointPlacements[model.getJointId(name)] = placement
        # Frames come after their parent frame: compose fixed-joint origins in order.
        frames = model.frames
        for k, parent, fixed_joint in self._frame_steps:
            frame = frames[k]
            origin = frames[parent].placement
            frame.placement = origin * placements.fixed[frame.name] if fixed_joint else origin
            frames[k] = frame
        self._write_inertias()
        for q in self._actuator_q:
            model.lowerPositionLimit[q] = geometry.rho_min
            model.upperPositionLimit[q] = geometry.rho_max
        for cm, (first, second) in zip(self.omodel.constraints, self._anchor_frames):
            cm.joint1_placement = frames[first].placement
            cm.joint2_placement = frames[second].placement

    def _write_inertias(self) -> None:
        # A link on a fixed joint is merged into its parent joint's body at the frame's
        # placement, as Pinocchio's URDF parser does.
        model = self.model
        totals = [pin.Inertia.Zero() for _ in range(model.njoints)]
        for frame in model.frames:
            if frame.type == pin.FrameType.BODY and frame.name in self._link_inertias:
                totals[frame.parentJoint] += frame.placement.act(self._link_inertias[frame.name])
        for j in range(1, model.njoints):
            model.inertias[j] = totals[j]

    def _check_placements_cover_model(self) -> None:
        placements = tree_placements(self._geometry)
        model = self.model
        moving = {model.names[j] for j in range(1, model.njoints)}
        fixed = {f.name for f in model.frames[1:] if f.type == pin.FrameType.FIXED_JOINT}
        if moving != set(placements.joints) or fixed != set(placements.fixed):
            missing = sorted((moving - set(placements.joints)) | (fixed - set(placements.fixed)))
            raise OrthoglideError(f"machine placements and URDF disagree on the joints: {', '.join(missing) or 'extra placements'}")


def _frame_steps(model: pin.Model) -> list[tuple[int, int, bool]]:
    """The frames a geometry change writes, in order: ``(frame, parent frame, is a fixed joint)``.

    A fixed joint's frame is its parent frame composed with its origin; the body frame of a
    link on a fixed joint is that joint's frame. Joint frames and the bodies of moving
    joints sit at their joint's origin, whatever the geometry. The tree's structure: found once.
    """
    steps = []
    for k in range(1, len(model.frames)):
        frame = model.frames[k]
        parent = model.frames[frame.parentFrame]
        if frame.type == pin.FrameType.FIXED_JOINT:
            steps.append((k, frame.parentFrame, True))
        elif frame.type == pin.FrameType.BODY and parent.type == pin.FrameType.FIXED_JOINT:
            steps.append((k, frame.parentFrame, False))
    return steps


def check_parameter_vector(values: Sequence[float] | np.ndarray, names: Sequence[str]) -> np.ndarray:
    """A parameter vector as a float array of one finite value per name, or a clear error.

    Names: geometric (:data:`~orthoglide_pin.machine.geometry.PARAMETERS`) or stiffness
    (:data:`~orthoglide_pin.machine.stiffness_parameters.STIFFNESS_PARAMETERS`) parameters.

    Raises:
        GeometryError: unknown names, wrong length or shape, non-numeric or non-finite values.
    """
    unknown = [n for n in names if n not in PARAMETERS and not is_stiffness_parameter(n)]
    if unknown:
        raise GeometryError(
            f"unknown parameter(s) {', '.join(unknown)}; known: {', '.join(PARAMETERS)}; stiffness: {', '.join(STIFFNESS_PARAMETERS)}"
        )
    try:
        array = np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        raise GeometryError("a parameter vector must hold numbers") from None
    if array.shape != (len(names),):
        raise GeometryError(f"a parameter vector of {len(names)} values (one per name) was expected, got shape {array.shape}")
    bad = [n for n, v in zip(names, array.tolist()) if not math.isfinite(v)]
    if bad:
        raise GeometryError(f"non-finite value(s) for parameter(s) {', '.join(bad)}")
    return array


def _link_inertias(urdf_text: str) -> dict[str, pin.Inertia]:
    """Inertia of every link with an ``<inertial>``, in the link's frame (as Pinocchio reads it)."""
    out = {}
    for link in ET.fromstring(urdf_text).iter("link"):
        inertial = link.find("inertial")
        if inertial is None:
            continue
        mass = float(inertial.find("mass").get("value"))  # type: ignore[union-attr]
        origin = inertial.find("origin")
        xyz = np.zeros(3) if origin is None else np.array([float(v) for v in origin.get("xyz", "0 0 0").split()])
        rpy = np.zeros(3) if origin is None else np.array([float(v) for v in origin.get("rpy", "0 0 0").split()])
        t = inertial.find("inertia")
        value = {k: float(t.get(k, 0.0)) for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")}  # type: ignore[union-attr]
        tensor = np.array(
            [
                [value["ixx"], value["ixy"], value["ixz"]],
                [value["ixy"], value["iyy"], value["iyz"]],
                [value["ixz"], value["iyz"], value["izz"]],
            ]
        )
        placement = pin.SE3(pin.rpy.rpyToMatrix(rpy), xyz)
        out[link.get("name")] = placement.act(pin.Inertia(mass, np.zeros(3), tensor))
    return out


__all__ = ["Machine", "check_parameter_vector"]
