"""Closed-chain solver: given the actuator values, find every passive joint.

Gauss-Newton on the passive joints, with Pinocchio's constraint residuals and
Jacobians; the step is the minimum-norm least-squares solution (SVD), which copes with
the redundant rows of the over-constrained 3-PRPaR chain. Warm-started from the PSS
solution (or a given configuration), it stays on the prototype's assembly mode.

Residual rows are metres: the rotational rows of the platform welds are multiplied by
``angle_weight`` (default: the parallelogram width ``d``), so a misalignment is
counted as the displacement it causes across a short side.

When the geometry breaks the paper's assumptions the loops may not close exactly;
the solver then stops at the least-squares closure (zero gradient) and says so in the
result (``exact`` is False), or raises when ``strict``.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
import pinocchio as pin
from scipy.linalg.lapack import dposv as _dposv

from ..errors import ActuatorRangeError, ClosureError
from .geometry import Geometry
from .model import OrthoglideModel
from .pss import PSSModel

#: Residual norm below which a closure counts as exact [m].
EXACT_TOLERANCE = 1e-12
#: A least-squares closure is final when the error left in the passive joints is
#: estimated below this [m or rad] (1e-11 rad moves a point of the 0.3 m legs by 3e-12 m).
STEP_TOLERANCE = 1e-11


class ClosureResult(NamedTuple):
    """Outcome of one closure solve.

    Attributes:
        q: Full configuration (read-only), joint order of the Pinocchio model [m, rad].
        residual_m: Norm of the weighted closure residual at ``q`` [m].
        max_point_error_m: Largest translation error among all cuts [m].
        max_angle_error_rad: Largest rotation error among the platform welds [rad].
        iterations: Gauss-Newton iterations taken.
        exact: True when ``residual_m`` is below the exact tolerance; False for a
            least-squares closure of an over-constrained geometry.
    """

    q: np.ndarray
    residual_m: float
    max_point_error_m: float
    max_angle_error_rad: float
    iterations: int
    exact: bool


class ClosureSolver:
    """Solves the loop closures of an :class:`OrthoglideModel`.

    Args:
        omodel: The closed-chain model.
        tolerance: Residual norm that counts as closed [m].
        max_iterations: Iteration cap; reaching it without convergence raises.
        angle_weight: Length that turns weld rotation errors into metres [m].
    """

    def __init__(
        self,
        omodel: OrthoglideModel,
        tolerance: float = EXACT_TOLERANCE,
        max_iterations: int = 50,
        angle_weight: float | None = None,
    ) -> None:
        self.omodel = omodel
        self.model = omodel.model
        self.data = self.model.createData()
        self.tolerance = tolerance
        self.max_iterations = max_iterations
        self._given_angle_weight = angle_weight
        self.cdatas = [c.createData() for c in omodel.constraints]
        sizes = [c.residualSize() for c in omodel.constraints]
        self.slices = []
        start = 0
        for size in sizes:
            self.slices.append(slice(start, start + size))
            start += size
        self.n_rows = start
        self._weld = [k == "6d" for k in omodel.constraint_kinds]
        self._guess = np.zeros(self.model.nq)
        self._leg_base = [int(k) for k in omodel.actuated]
        self._pairs = list(zip(omodel.constraints, self.cdatas))
        self.geometry_changed()

    def geometry_changed(self) -> None:
        """Re-read the model's geometry: PSS warm start, angle weight and row weights.

        Call after the model's geometry changed in place (see
        :class:`~orthoglide_pin.machine.machine.Machine`); the constraint models must
        already hold the new placements.
        """
        geometry = self.omodel.geometry
        given = self._given_angle_weight
        self.angle_weight = given if given is not None else (geometry.d if geometry else 0.08)
        self.pss = PSSModel.from_geometry(geometry) if geometry is not None else None
        # Rows in metres: the weld rotation rows are multiplied by the angle weight.
        self._row_weights = np.ones(self.n_rows)
        for rows, weld in zip(self.slices, self._weld):
            if weld:
                self._row_weights[rows.start + 3 : rows.stop] = self.angle_weight

    # ---- evaluation --------------------------------------------------------
    def residual(self, q: np.ndarray) -> np.ndarray:
        """Weighted closure residual (rows, m) at ``q``; leaves the constraint data at ``q``."""
        model, data = self.model, self.data
        pin.forwardKinematics(model, data, q)
        for cm, cd in self._pairs:
            cm.calc(model, data, cd)
        r = np.concatenate([cd.constraint_position_error for cd in self.cdatas])
        r *= self._row_weights
        return r

    def _jacobian_at_last_residual(self, q: np.ndarray) -> np.ndarray:
        # Same q as the last residual() call: its constraint data are current.
        model, data = self.model, self.data
        pin.computeJointJacobians(model, data, q)
        blocks = []
        for (cm, cd), weld in zip(self._pairs, self._weld):
            if weld:
                c1Mc2 = cd.c1Mc2
                blocks.append(pin.Jlog6(c1Mc2) @ c1Mc2.toActionMatrixInverse() @ cm.jacobian(model, data, cd))
            else:
                blocks.append(cm.jacobian(model, data, cd))
        J = np.vstack(blocks)
        J *= self._row_weights[:, None]
        return J

    def evaluate(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Weighted residual (rows) and its exact Jacobian w.r.t. all joints at ``q``.

        Pinocchio's weld Jacobian is the relative twist expressed in the first frame;
        mapped into the second frame and multiplied by ``Jlog6`` of the relative
        placement it becomes the derivative of the ``log6`` residual itself (checked
        against finite differences in the tests).
        """
        r = self.residual(q)
        return r, self._jacobian_at_last_residual(q)

    def _split_errors(self, r: np.ndarray) -> tuple[float, float]:
        point, angle = 0.0, 0.0
        values = r.tolist()
        for rows, weld in zip(self.slices, self._weld):
            point = max(point, math.hypot(*values[rows.start : rows.start + 3]))
            if weld:
                angle = max(angle, math.hypot(*values[rows.start + 3 : rows.stop]) / self.angle_weight)
        return point, angle

    # ---- warm start ---------------------------------------------------------
    def initial_guess(self, rho: np.ndarray) -> np.ndarray:
        """Configuration from the PSS solution: each leg's angles from its direction.

        A leg's midline direction from B_i to C_i, in its leg frame, is
        ``Rz(theta) Ry(phi) (-x)``; the parallelogram then gives
        ``pa1 = pa3 = phi``, ``pa2 = -phi`` and the platform revolute ``-theta``.
        """
        if self.pss is None:
            raise ClosureError("a warm start needs the geometry (or pass q0)", math.nan, self.tolerance)
        geometry: Geometry = self.omodel.geometry  # type: ignore[assignment]
        p = self.pss.direct_kinematics(rho, check_limits=False).tolist()
        q = self._guess
        for i in range(3):
            a = float(rho[i]) + geometry.drho[i]
            # Leg direction p - a e_i in the leg frame (x, a, b) = world (i, i+1, i+2).
            vx, va, vb = p[i] - a, p[(i + 1) % 3], p[(i + 2) % 3]
            phi = math.asin(max(-1.0, min(1.0, vb / math.sqrt(vx * vx + va * va + vb * vb))))
            theta = math.atan2(-va, -vx)
            base = self._leg_base[i]
            # Joint order of one leg in the tree: actuator, carriage revolute, pa1, pa2,
            # platform revolute, pa3 (depth-first order of the URDF).
            q[base : base + 6] = (float(rho[i]) - geometry.L, theta, phi, -phi, -theta, phi)
        q = q.copy()
        return q

    # ---- solve ---------------------------------------------------------------
    def solve(
        self,
        rho: np.ndarray,
        q0: np.ndarray | None = None,
        strict: bool = False,
        allow_out_of_range: bool = False,
    ) -> ClosureResult:
        """Close all loops for actuator values ``rho`` (paper coordinates, m).

        Args:
            rho: Actuator values (x, y, z) [m]; the actuator joints are set to rho - L.
            q0: Warm start (full configuration); default: from the PSS solution.
            strict: Raise :class:`ClosureError` unless the closure is exact.
            allow_out_of_range: Accept actuator values outside the limits.

        For a model without geometry (loaded from files), ``rho`` is written to the
        actuated joints as is.

        Raises:
            ActuatorRangeError: non-finite values, or values outside the limits.
            UnreachableError: values with no assembly (from the PSS warm start).
            ClosureError: no convergence within the iteration cap, or (strict) an
                inexact least-squares closure; carries the residual.
        """
        rho = np.asarray(rho, dtype=float)
        if rho.shape != (3,):
            raise ValueError(f"rho must have shape (3,), got {rho.shape}")
        if not np.all(np.isfinite(rho)):
            raise ActuatorRangeError(f"actuator values must be finite, got {rho.tolist()} m", rho)
        if self.pss is not None and not allow_out_of_range:
            self.pss.check_actuators(rho)
        q = self.initial_guess(rho) if q0 is None else np.array(q0, dtype=float)
        q[self.omodel.actuated] = rho - self.omodel.geometry.L if self.omodel.geometry is not None else rho
        return self.solve_configuration(q, strict=strict)

    def solve_configuration(self, q0: np.ndarray, strict: bool = False) -> ClosureResult:
        """Close all loops, keeping the actuated joints of ``q0`` and moving the others.

        This is the generic entry point (any model with constraints): ``q0`` holds the
        actuated joint values and the warm start of the passive ones.

        Raises:
            ClosureError: no convergence within the iteration cap, or (strict) an
                inexact least-squares closure; carries the residual.
        """
        q = np.array(q0, dtype=float)
        passive = self.omodel.passive
        residual, previous_step, settled = math.inf, math.inf, False
        for iteration in range(self.max_iterations + 1):
            r = self.residual(q)
            residual = math.sqrt(float(r @ r))
            if not math.isfinite(residual):
                break
            if residual < self.tolerance:
                return self._result(q, r, residual, iteration, True)
            if settled:
                return self._least_squares(q, r, residual, iteration, strict)
            if iteration == self.max_iterations:
                break
            Jp = self._jacobian_at_last_residual(q)[:, passive]
            # Normal equations (Cholesky), the diagonal raised by a relative 1e-12
            # (Levenberg): redundant rows do not matter to them; if they are not positive
            # definite (a singular posture), the minimum-norm SVD step is taken instead.
            H = Jp.T @ Jp
            gradient = Jp.T @ r
            H.flat[:: H.shape[0] + 1] *= 1.0 + 1e-12
            _, step, info = _dposv(H, gradient)
            if info != 0:  # not positive definite: fall back on the SVD
                step = np.linalg.lstsq(Jp, r, rcond=1e-10)[0]
            step = -step
            step_norm = math.sqrt(float(step @ step))
            # Stationary least-squares closure: the gradient vanishes (to rounding).
            if math.sqrt(float(gradient @ gradient)) <= 1e-13 * (1.0 + residual) or step_norm < STEP_TOLERANCE:
                return self._least_squares(q, r, residual, iteration, strict)
            q[passive] += step
            # Gauss-Newton on a non-zero residual converges linearly: at the observed rate,
            # the error left after this step is about step * rate / (1 - rate). Once that
            # is below the step tolerance, the next residual is the answer (no Jacobian).
            rate = step_norm / previous_step  # 0 after the first step: no rate observed yet
            settled = 0.0 < rate < 0.5 and step_norm * rate / (1.0 - rate) < STEP_TOLERANCE
            previous_step = step_norm
        raise ClosureError(
            f"closure did not converge in {self.max_iterations} iterations: residual {residual * 1e3:.3g} mm",
            residual,
            self.tolerance,
        )

    def _least_squares(self, q: np.ndarray, r: np.ndarray, residual: float, iterations: int, strict: bool) -> ClosureResult:
        if strict:
            raise ClosureError(
                f"the loops do not close exactly: least-squares residual {residual * 1e3:.3g} mm > tolerance {self.tolerance * 1e3:.3g} mm",
                residual,
                self.tolerance,
            )
        return self._result(q, r, residual, iterations, False)

    def _result(self, q: np.ndarray, r: np.ndarray, residual: float, iterations: int, exact: bool) -> ClosureResult:
        point, angle = self._split_errors(r)
        q = q.copy()
        q.setflags(write=False)
        return ClosureResult(q, residual, point, angle, iterations, exact)
