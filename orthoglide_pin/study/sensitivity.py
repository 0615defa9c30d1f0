"""Sensitivity of the twelve gauge readings to the geometric parameters.

Two Jacobians of the readings (12 rows, one column per parameter):

* :func:`analytic_jacobian`: eq. (11) of the reference, for the six parameters, the
  linearisation at the nominal geometry;
* :class:`ReadingSensitivity`: the exact Jacobian of the *full* model at any geometry and
  for any parameter, by the implicit function theorem through the loop closures.

How the exact one works: the sensitivity URDF (:func:`~orthoglide_pin.machine.urdf.generate_urdf`
with ``sensitivity=True``) carries a zero-valued *virtual joint* wherever a parameter
enters a placement, its axis the derivative of that placement. Pinocchio then gives the
constraint Jacobian ``J_c = [J_p  J_v]`` (passive and virtual columns) and the frame
Jacobians of the midline ends. With ``c`` the virtual-joint coefficients of a parameter,
closure ``r(q_p, theta) = 0`` gives

.. math::

    \\frac{\\partial q_p}{\\partial \\theta} = -J_p^{+} J_v c, \\qquad
    \\frac{\\partial B}{\\partial \\theta} = J_{B,p} \\frac{\\partial q_p}{\\partial \\theta} + J_{B,v} c,

and the readings follow by the chain rule through the gauge-plane crossing. For an
over-constrained geometry that closes only in the least-squares sense, the same formula
is the first-order (Gauss-Newton) sensitivity: it neglects the residual times the
constraints' curvature, of the order of the closure residual.
"""

from __future__ import annotations

import math
import weakref

import numpy as np

from ..closedchain.implicit import frame_sensitivity
from ..closedchain.urdf_update import UrdfKinematicsUpdate
from ..machine.closure import ClosureSolver
from ..machine.gauges import READINGS, ExperimentDesign, observations_jacobian_from_midlines, paper_design, posture_tcp, reading_axes
from ..machine.geometry import SIX_PARAMETERS, Geometry
from ..machine.machine import Machine
from ..machine.model import OrthoglideModel
from ..machine.placements import sensitivity_placements
from ..machine.postures import posture_angle
from ..machine.pss import PSSModel
from ..machine.urdf import generate_urdf, sidecar_data, virtual_joint_coefficients
from .parameter_sets import resolve_parameters


def analytic_jacobian(geometry: Geometry) -> np.ndarray:
    """Eq. (11): the 12 x 6 calibration Jacobian, columns ``drho_x..z, dL_x..z``.

    ``a = sin(alpha)``, ``b = (0.5 + sin(alpha)) tan(alpha)``,
    ``c = (0.5 + sin(alpha)) / cos(alpha) - 0.5`` with ``alpha_1 = asin(rho_max / L)``
    and ``alpha_2 = asin(rho_min / L)``.
    """

    def abc(alpha: float) -> tuple[float, float, float]:
        s = math.sin(alpha)
        return s, (0.5 + s) * math.tan(alpha), (0.5 + s) / math.cos(alpha) - 0.5

    (a1, b1, c1), (a2, b2, c2) = abc(posture_angle(geometry, "XMax")), abc(posture_angle(geometry, "XMin"))
    # Reading "<measured><leg><sign>": a on drho_measured, b on drho_leg,
    # -c on dL_measured, -b on dL_leg (rows of eq. 11, in READINGS order).
    out = np.zeros((12, 6))
    for k, name in enumerate(READINGS):
        leg, measured = reading_axes(name)
        a, b, c = (a1, b1, c1) if name.endswith("+") else (a2, b2, c2)
        out[k, measured] = a
        out[k, leg] = b
        out[k, 3 + measured] = -c
        out[k, 3 + leg] = -b
    return out


class ReadingSensitivity:
    """Exact Jacobian of the full model's twelve readings w.r.t. geometric parameters.

    Args:
        geometry: The geometry at which to differentiate.
        solver: A closure solver of ``geometry``'s regular model to reuse (for example a
            :class:`~orthoglide_pin.machine.machine.Machine`'s; see :func:`reading_sensitivity`);
            default: one is built.
    """

    def __init__(self, geometry: Geometry, solver: ClosureSolver | None = None) -> None:
        self.geometry = geometry
        self.solver = solver if solver is not None else ClosureSolver(OrthoglideModel.from_geometry(geometry, visuals=False))
        urdf_text = generate_urdf(geometry, sensitivity=True)
        sens = OrthoglideModel._load(urdf_text, sidecar_data(), geometry, visuals=False)
        self.sens = sens
        self._update = UrdfKinematicsUpdate(sens.model, urdf_text)
        self._anchors = [name.split("~") for name in sens.constraint_names]
        self.sens_evaluator = ClosureSolver(sens)
        names = list(sens.model.names)
        self.virtual = np.array([sens.model.joints[j].idx_v for j, n in enumerate(names) if "_v_" in n], dtype=int)
        virtual_set = set(self.virtual.tolist())
        self.passive = np.array([k for k in sens.passive if k not in virtual_set], dtype=int)
        self._virtual_column = {names[j]: sens.model.joints[j].idx_v for j, n in enumerate(names) if "_v_" in n}
        # Map each joint of the regular model into the sensitivity model's q.
        regular = self.solver.model
        self._map = np.array(
            [sens.model.joints[sens.model.getJointId(regular.names[j])].idx_q for j in range(1, regular.njoints)],
            dtype=int,
        )
        self._regular_q = np.array([regular.joints[j].idx_q for j in range(1, regular.njoints)], dtype=int)

    def set_geometry(self, geometry: Geometry) -> None:
        """Move the sensitivity model to ``geometry`` in place (no URDF text, no parsing).

        The joint origins, virtual-joint axes and actuator limits of the sensitivity URDF of
        ``geometry`` (:func:`~orthoglide_pin.machine.placements.sensitivity_placements`, the
        URDF's numbers without its text) are written into the existing model
        (:meth:`~orthoglide_pin.closedchain.urdf_update.UrdfKinematicsUpdate.write_kinematics`).
        The closure solver of the regular model must be at ``geometry`` too (a machine's
        solver is, once the machine was moved there).
        """
        if geometry == self.geometry:
            return
        sens = self.sens
        placements = sensitivity_placements(geometry)
        self._update.write_kinematics(placements.origins, placements.axes, placements.limits, sens.constraints, self._anchors)
        self.geometry = sens.geometry = geometry
        self.sens_evaluator.geometry_changed()

    def coefficients(self, names: tuple[str, ...]) -> np.ndarray:
        """Virtual-joint coefficient matrix (nv_sens x len(names))."""
        C = np.zeros((self.sens.model.nv, len(names)))
        for k, name in enumerate(names):
            for joint, coefficient in virtual_joint_coefficients(name):
                C[self._virtual_column[joint], k] += coefficient
        return C

    def to_sensitivity_q(self, q: np.ndarray) -> np.ndarray:
        """Regular-model configuration -> sensitivity-model configuration (virtuals 0)."""
        out = np.zeros(self.sens.model.nq)
        out[self._map] = np.asarray(q)[self._regular_q]
        return out

    def frame_jacobians(self, q: np.ndarray, C: np.ndarray, frames: tuple[str, ...]) -> list[tuple[np.ndarray, np.ndarray]]:
        """Per frame: position [m] and its 3 x k derivative w.r.t. the parameters at a closed ``q``
        (actuators held fixed, the passive joints following the closure)."""
        # The generic implicit-function sensitivity; it leaves the frame placements at q.
        S = frame_sensitivity(self.sens_evaluator, self.to_sensitivity_q(q), list(frames), C, free_v=self.passive)
        data = self.sens_evaluator.data
        out = []
        for k, frame in enumerate(frames):
            out.append((data.oMf[self.sens.frame_id(frame)].translation.copy(), S[k, :3]))
        return out

    def midline_jacobians(self, q: np.ndarray, C: np.ndarray) -> dict[int, tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]]:
        """Per leg axis: B, dB, C, dC (positions and their 3 x k derivatives) at a closed ``q``."""
        ends = self.frame_jacobians(q, C, tuple(f"{leg}_{end}" for leg in "xyz" for end in "BC"))
        return {i: (*ends[2 * i], *ends[2 * i + 1]) for i in range(3)}

    def tcp_jacobian(self, names: tuple[str, ...] | str, rho: np.ndarray) -> np.ndarray:
        """d(TCP)/d(parameters) (3 x len(names), SI) at actuator values ``rho`` [m] held fixed."""
        names = resolve_parameters(names)
        q = self.solver.solve(np.asarray(rho, dtype=float)).q
        return self.frame_jacobians(q, self.coefficients(names), ("tcp",))[0][1]

    def jacobian(self, names: tuple[str, ...] | str = SIX_PARAMETERS, design: ExperimentDesign | None = None) -> np.ndarray:
        """d(observations)/d(parameters): (observations x len(names)), SI (m/m, m/rad).

        ``design`` defaults to the paper's twelve readings.
        """
        names = resolve_parameters(names)
        design = design or paper_design(self.geometry)
        C = self.coefficients(names)
        nominal = PSSModel.from_geometry(self.geometry.nominal())
        mid = {}
        for key in design.postures:
            q = self.solver.solve(nominal.inverse_kinematics(posture_tcp(key))).q
            mid[key] = self.midline_jacobians(q, C)
        return observations_jacobian_from_midlines(design, mid)


#: One reading sensitivity per machine, moved with it (kept beyond the machine's memo,
#: which a geometry change drops).
_SENSITIVITIES: weakref.WeakKeyDictionary[Machine, ReadingSensitivity] = weakref.WeakKeyDictionary()


def reading_sensitivity(machine: Machine) -> ReadingSensitivity:
    """The reading sensitivity at a machine's current geometry: one per machine, built once.

    It reuses the machine's closure solver. When the machine has moved to another
    geometry, the same object is moved there in place
    (:meth:`ReadingSensitivity.set_geometry`): one sensitivity model per machine,
    whatever the number of geometries it visits.
    """

    def follow() -> ReadingSensitivity:
        sensitivity = _SENSITIVITIES.get(machine)
        if sensitivity is None:
            sensitivity = _SENSITIVITIES[machine] = ReadingSensitivity(machine.geometry, solver=machine.solver)
        else:
            sensitivity.set_geometry(machine.geometry)
        return sensitivity

    return machine.memo("reading_sensitivity", follow)


__all__ = ["analytic_jacobian", "resolve_parameters", "reading_sensitivity", "ReadingSensitivity"]
