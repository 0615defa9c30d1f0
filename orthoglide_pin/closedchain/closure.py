"""Loop closure of a :class:`~orthoglide_pin.closedchain.loader.ClosedChain`.

Gauss-Newton on the passive joints, with Pinocchio's constraint residuals and
Jacobians. The step solves the normal equations (Cholesky, the diagonal raised by a
relative 1e-12) and falls back on the minimum-norm least-squares solution (SVD) at a
singular posture, so the redundant rows of an over-constrained chain do not matter. The
caller gives the initial guess (which also holds the actuated joints and the root): the
solver stays on the assembly branch of that guess.

Residual rows are metres: the rotational rows of the ``6d`` welds are multiplied by
``angle_weight``, so a misalignment is counted as the displacement it causes at that
distance.

When the loops cannot close exactly (an over-constrained chain with inconsistent
geometry, or motor values out of reach) the solver stops at the least-squares closure
(zero gradient) and says so (``exact`` is False), or raises when ``strict``, naming the
worst loop and the fixed joint whose motion would shrink the residual most.
"""

from __future__ import annotations

import dataclasses
import math
from typing import NamedTuple

import numpy as np
import pinocchio as pin

from ..errors import ClosureError
from .loader import ClosedChain


def _dposv(H: np.ndarray, b: np.ndarray):
    """LAPACK's Cholesky solve of ``H x = b``; scipy is imported by the first closure that iterates."""
    global _lapack_dposv
    if _lapack_dposv is None:
        from scipy.linalg.lapack import dposv

        _lapack_dposv = dposv
    return _lapack_dposv(H, b)


_lapack_dposv = None


#: Residual norm below which a closure counts as exact [m].
EXACT_TOLERANCE = 1e-12
#: A least-squares closure is final when the error left in the passive joints is
#: estimated below this [m or rad] (1e-11 rad moves a point 0.3 m away by 3e-12 m).
STEP_TOLERANCE = 1e-11


class ClosureResult(NamedTuple):
    """Outcome of one closure solve.

    Attributes:
        q: Full configuration (read-only), joint order of the Pinocchio model [m, rad].
        residual_m: Norm of the weighted closure residual at ``q`` [m].
        max_point_error_m: Largest translation error among all cuts [m].
        max_angle_error_rad: Largest rotation error among the welds [rad].
        iterations: Gauss-Newton iterations taken.
        exact: True when ``residual_m`` is below the exact tolerance; False for a
            least-squares closure.
    """

    q: np.ndarray
    residual_m: float
    max_point_error_m: float
    max_angle_error_rad: float
    iterations: int
    exact: bool


class LoopError(NamedTuple):
    """The closure error of one loop.

    Attributes:
        name: ``"frame1~frame2"``.
        point_m: Distance between the two frame origins [m].
        angle_rad: Rotation between the two frames (``6d`` loops; 0 for ``3d``) [rad].
    """

    name: str
    point_m: float
    angle_rad: float


class LoopClosureSolver:
    """Closes the loops of a :class:`ClosedChain` by moving its passive joints.

    Args:
        chain: The closed chain.
        tolerance: Residual norm that counts as closed [m].
        max_iterations: Iteration cap; reaching it without convergence raises.
        angle_weight: Length that turns weld rotation errors into metres [m].
        data: A ``pin.Data`` of the chain's model to work in (default: a new one). Share
            one between the solvers of a model: a Data holds nv^3 derivative tensors
            (about 30 MB at nv = 96).
    """

    def __init__(
        self,
        chain: ClosedChain,
        tolerance: float = EXACT_TOLERANCE,
        max_iterations: int = 50,
        angle_weight: float = 1.0,
        data: pin.Data | None = None,
    ) -> None:
        self.chain = chain
        self.model = chain.model
        self.data = self.model.createData() if data is None else data
        self.tolerance = tolerance
        self.max_iterations = max_iterations
        self.cdatas = [c.createData() for c in chain.constraints]
        self.slices = []
        start = 0
        for c in chain.constraints:
            self.slices.append(slice(start, start + c.residualSize()))
            start += c.residualSize()
        self.n_rows = start
        self._weld = [loop.kind == "6d" for loop in chain.loops]
        self._pairs = list(zip(chain.constraints, self.cdatas))
        self._jacobian = np.zeros((self.n_rows, self.model.nv))  # filled in place by each Jacobian
        self._passive = np.asarray(chain.passive_v)
        self._euclidean = self.model.nq == self.model.nv  # then q + v is the joint integration
        self.set_angle_weight(angle_weight)

    def set_angle_weight(self, angle_weight: float) -> None:
        """Set the length that turns weld rotation errors into metres [m]."""
        if not angle_weight > 0.0:
            raise ValueError(f"angle_weight must be positive, got {angle_weight} m")
        self.angle_weight = angle_weight
        # Rows in metres: the weld rotation rows are multiplied by the angle weight.
        self._row_weights = np.ones(self.n_rows)
        for rows, weld in zip(self.slices, self._weld):
            if weld:
                self._row_weights[rows.start + 3 : rows.stop] = angle_weight
        # Per loop: its model, data, rows and, for a weld, the row weights (6 x 1) that scale
        # its log6 Jacobian's rows (a point anchor's rows are metres already: None).
        weld_rows = np.array([1.0, 1.0, 1.0, angle_weight, angle_weight, angle_weight])[:, None]
        self._blocks = [(cm, cd, rows, weld_rows if weld else None) for (cm, cd), rows, weld in zip(self._pairs, self.slices, self._weld)]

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
        # Same q as the last residual() call: its constraint data are current. The answer is
        # the solver's own buffer, overwritten by the next call (close takes a copy of the
        # passive columns; evaluate hands out a copy).
        model, data = self.model, self.data
        pin.computeJointJacobians(model, data, q)
        J = self._jacobian
        for cm, cd, rows, weights in self._blocks:
            if weights is None:
                J[rows] = cm.jacobian(model, data, cd)
            else:
                # The twist in frame 1 mapped into frame 2, times Jlog6 of c1Mc2, is Jlog6 of its
                # inverse times the twist (the left Jacobian of log6): one 6 x 6 product saved.
                J[rows] = (weights * pin.Jlog6(cd.c1Mc2.inverse())) @ cm.jacobian(model, data, cd)
        return J

    def evaluate(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Weighted residual (rows) and its exact Jacobian w.r.t. all velocity directions at ``q``.

        Pinocchio's weld Jacobian is the relative twist expressed in the first frame;
        mapped into the second frame and multiplied by ``Jlog6`` of the relative
        placement it becomes the derivative of the ``log6`` residual itself.
        """
        r = self.residual(q)
        return r, self._jacobian_at_last_residual(q).copy()

    def loop_errors(self, q: np.ndarray) -> list[LoopError]:
        """Per loop, the distance of the frame origins [m] and the weld angle [rad] at ``q``."""
        return self._loop_errors(self.residual(q))

    def _loop_errors(self, r: np.ndarray) -> list[LoopError]:
        out = []
        values = r.tolist()
        for loop, rows, weld in zip(self.chain.loops, self.slices, self._weld):
            point = math.hypot(*values[rows.start : rows.start + 3])
            angle = math.hypot(*values[rows.start + 3 : rows.stop]) / self.angle_weight if weld else 0.0
            out.append(LoopError(loop.name, point, angle))
        return out

    def _split_errors(self, r: np.ndarray) -> tuple[float, float]:
        # _loop_errors without its records: this runs once per closure (a third of an exact one)
        values = r.tolist()
        point = angle = 0.0
        for rows, weld in zip(self.slices, self._weld):
            start = rows.start
            point = max(point, math.hypot(values[start], values[start + 1], values[start + 2]))
            if weld:
                angle = max(angle, math.hypot(values[start + 3], values[start + 4], values[start + 5]))
        return point, angle / self.angle_weight

    # ---- solve ---------------------------------------------------------------
    def close(self, q0: np.ndarray, strict: bool = False) -> ClosureResult:
        """Close all loops, keeping the actuated joints (and free-flyer root) of ``q0``.

        Args:
            q0: Initial guess, full configuration [m, rad]: holds the motor values and
                the warm start of the passive joints.
            strict: Raise unless the closure is exact.

        Raises:
            ClosureError: no convergence within the iteration cap, or (strict) an
                inexact least-squares closure; carries the residual.
        """
        q = np.array(q0, dtype=float)
        if q.shape != (self.model.nq,):
            raise ValueError(f"q0 must have shape ({self.model.nq},), got {q.shape}")
        passive = self._passive
        previous_step, settled = math.inf, False
        r = self.residual(q)
        residual = math.sqrt(float(r @ r))
        for iteration in range(self.max_iterations + 1):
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
            H.reshape(-1)[:: H.shape[0] + 1] *= 1.0 + 1e-12
            # H is symmetric (numpy's A.T @ A is a syrk): its transpose is the Fortran-ordered
            # H that LAPACK takes without a transposing copy.
            _, step, info = _dposv(H.T, gradient)
            if info != 0:  # not positive definite: fall back on the SVD
                step = np.linalg.lstsq(Jp, r, rcond=1e-10)[0]
            step = -step
            step_norm = math.sqrt(float(step @ step))
            # Stationary least-squares closure: the gradient vanishes (to rounding). The
            # last, tiny step is tried first: an exact closure one rounding step away is
            # exact (a least-squares closure stays where it stopped).
            if math.sqrt(float(gradient @ gradient)) <= 1e-13 * (1.0 + residual) or step_norm < STEP_TOLERANCE:
                exact = self._exact_after(q, step)
                if exact is not None:
                    return self._result(*exact, iteration + 1, True)
                return self._least_squares(q, r, residual, iteration, strict)
            q, r, residual, step_norm = self._line_search(q, residual, step, step_norm)
            # Gauss-Newton on a non-zero residual converges linearly: at the observed rate,
            # the error left after this step is about step * rate / (1 - rate). Once that
            # is below the step tolerance, the next residual is the answer (no Jacobian).
            rate = step_norm / previous_step  # 0 after the first step: no rate observed yet
            settled = 0.0 < rate < 0.5 and step_norm * rate / (1.0 - rate) < STEP_TOLERANCE
            previous_step = step_norm
        raise self._not_converged(q, residual)

    def close_many(self, q0s: np.ndarray, strict: bool = False) -> list[ClosureResult]:
        """:meth:`close` from each row of ``q0s`` (N x nq), the N iterations run side by side.

        Each row takes the steps of :meth:`close`, with the same tests in the same order;
        the residuals and Jacobians are still Pinocchio's, one configuration at a time,
        but the linear algebra of an iteration (normal equations, their solves, the norms)
        is done for all unfinished rows at once: most of a closure's cost is the Python
        around a few microseconds of Pinocchio. A row's Jacobian is taken right after its
        residual, while the constraint data are at its configuration, if the row is to
        step again. The answers equal :meth:`close`'s to rounding
        (``tests/test_closedchain.py``).

        Raises:
            ClosureError: as :meth:`close`, for the first row (in row order) that fails
                in the first iteration where one does.
        """
        Q = np.array(q0s, dtype=float)
        if Q.ndim != 2 or Q.shape[1] != self.model.nq:
            raise ValueError(f"q0s must have shape (N, {self.model.nq}), got {Q.shape}")
        n, passive = len(Q), self._passive
        R = np.empty((n, self.n_rows))
        jacobians = np.empty((n, self.n_rows, passive.size))  # row k's, at Q[k], when it steps next
        # per-row scalars in lists: Python floats and bools are read and written faster than
        # numpy scalars (this bookkeeping is most of close_many's own time)
        first_step = self.max_iterations > 0
        residual = [self._row_at(Q[k], R, jacobians, k, first_step) for k in range(n)]
        previous_step, settled = [math.inf] * n, [False] * n
        results: list[ClosureResult | None] = [None] * n
        active = list(range(n))
        for iteration in range(self.max_iterations + 1):
            stepping = []
            for k in active:  # close()'s tests, row by row, in its order
                if not math.isfinite(residual[k]):
                    raise self._not_converged(Q[k], residual[k])
                if residual[k] < self.tolerance:
                    results[k] = self._result(Q[k], R[k], residual[k], iteration, True)
                elif settled[k]:
                    results[k] = self._least_squares(Q[k], R[k], residual[k], iteration, strict)
                elif iteration == self.max_iterations:
                    raise self._not_converged(Q[k], residual[k])
                else:
                    stepping.append(k)
            if not stepping:
                break
            Jp = jacobians[stepping]
            Jt = Jp.transpose(0, 2, 1)
            H = Jt @ Jp
            gradient = (Jt @ R[stepping][:, :, None])[:, :, 0]
            diagonal = np.arange(H.shape[1])
            H[:, diagonal, diagonal] *= 1.0 + 1e-12
            steps = -self._normal_steps(H, gradient, Jp, R[stepping])
            step_norms = np.sqrt(np.einsum("ij,ij->i", steps, steps))
            gradient_norms = np.sqrt(np.einsum("ij,ij->i", gradient, gradient))
            next_step = iteration + 1 < self.max_iterations  # else the next iteration only tests
            active = []
            for k, step, step_norm, gradient_norm in zip(stepping, steps, step_norms.tolist(), gradient_norms.tolist()):
                if gradient_norm <= 1e-13 * (1.0 + residual[k]) or step_norm < STEP_TOLERANCE:
                    exact = self._exact_after(Q[k], step)
                    if exact is not None:
                        results[k] = self._result(*exact, iteration + 1, True)
                    else:
                        results[k] = self._least_squares(Q[k], R[k], residual[k], iteration, strict)
                    continue
                Q[k], R[k], residual[k], step_norm = self._line_search(Q[k], residual[k], step, step_norm)
                rate = step_norm / previous_step[k]
                settled[k] = 0.0 < rate < 0.5 and step_norm * rate / (1.0 - rate) < STEP_TOLERANCE
                previous_step[k] = step_norm
                if next_step and not settled[k] and residual[k] >= self.tolerance and math.isfinite(residual[k]):
                    # the line search left the constraint data at Q[k]
                    jacobians[k] = self._jacobian_at_last_residual(Q[k])[:, passive]
                active.append(k)
        return results  # type: ignore[return-value]

    def _row_at(self, q: np.ndarray, R: np.ndarray, jacobians: np.ndarray, k: int, steps: bool) -> float:
        # close_many's start of row k: its residual rows into R[k], their norm, and (if it
        # is to step: not closed, finite, ``steps``) its passive Jacobian into jacobians[k].
        r = R[k] = self.residual(q)
        norm = math.sqrt(float(r @ r))
        if steps and norm >= self.tolerance and math.isfinite(norm):
            jacobians[k] = self._jacobian_at_last_residual(q)[:, self._passive]
        return norm

    def _normal_steps(self, H: np.ndarray, gradient: np.ndarray, Jp: np.ndarray, r: np.ndarray) -> np.ndarray:
        # close()'s step for stacked normal equations: positive definite (the Cholesky
        # factorisation succeeds for every row) -> one batched solve; else row by row with
        # close()'s Cholesky and its SVD fall-back.
        try:
            np.linalg.cholesky(H)
        except np.linalg.LinAlgError:
            steps = []
            for h, g, j, rows in zip(H, gradient, Jp, r):
                _, step, info = _dposv(h, g)
                steps.append(step if info == 0 else np.linalg.lstsq(j, rows, rcond=1e-10)[0])
            return np.array(steps)
        return np.linalg.solve(H, gradient[:, :, None])[:, :, 0]

    def _not_converged(self, q: np.ndarray, residual: float) -> ClosureError:
        diagnosis = f"; {self.diagnosis(q)}" if math.isfinite(residual) else ""
        return ClosureError(
            f"closure did not converge in {self.max_iterations} iterations: residual {residual * 1e3:.3g} mm{diagnosis}",
            residual,
            self.tolerance,
        )

    def _exact_after(self, q: np.ndarray, step: np.ndarray) -> tuple[np.ndarray, np.ndarray, float] | None:
        # (q + step, its residual rows and norm) if that closes exactly, else None; the
        # constraint data are left at the returned configuration (q when None).
        trial = self._moved(q.copy(), step)
        r = self.residual(trial)
        residual = math.sqrt(float(r @ r))
        if residual < self.tolerance:
            return trial, r, residual
        self.residual(q)
        return None

    def _line_search(
        self, q: np.ndarray, residual: float, step: np.ndarray, step_norm: float
    ) -> tuple[np.ndarray, np.ndarray, float, float]:
        # The full Gauss-Newton step, halved while it clearly increases the residual (far
        # from closure, or motor values out of reach); leaves the constraint data at the
        # returned q. Near a solution the full step is always taken.
        for _ in range(30):
            trial = self._moved(q.copy(), step)
            r = self.residual(trial)
            trial_residual = math.sqrt(float(r @ r))
            if trial_residual <= residual * (1.0 + 1e-6):
                break
            step = 0.5 * step
            step_norm *= 0.5
        return trial, r, trial_residual, step_norm

    def _moved(self, q: np.ndarray, step: np.ndarray) -> np.ndarray:
        if self._euclidean:
            q[self._passive] += step
            return q
        dv = np.zeros(self.model.nv)
        dv[self._passive] = step
        return pin.integrate(self.model, q, dv)

    def _least_squares(self, q: np.ndarray, r: np.ndarray, residual: float, iterations: int, strict: bool) -> ClosureResult:
        if strict:
            raise ClosureError(
                f"the loops do not close exactly: least-squares residual {residual * 1e3:.3g} mm > tolerance "
                f"{self.tolerance * 1e3:.3g} mm; {self.diagnosis(q)}",
                residual,
                self.tolerance,
            )
        return self._result(q, r, residual, iterations, False)

    def diagnosis(self, q: np.ndarray) -> str:
        """Where a closure at ``q`` fails: the worst loop and the limiting fixed joint.

        The limiting joint is the fixed (actuated or root) joint whose motion would
        shrink the residual fastest: the largest entry of the residual's gradient
        ``J_fixed^T r`` with respect to the fixed velocity directions.
        """
        r, J = self.evaluate(q)
        worst = max(self._loop_errors(r), key=lambda e: e.point_m + e.angle_rad * self.angle_weight)
        text = f"worst loop {worst.name}: {worst.point_m * 1e3:.3g} mm"
        if worst.angle_rad:
            text += f", {math.degrees(worst.angle_rad):.3g} deg"
        fixed = np.asarray(self.chain.fixed_v)
        if fixed.size:
            gradient = np.abs(J[:, fixed].T @ r)
            text += f"; the joint limiting it is {self._joint_of_v(int(fixed[int(np.argmax(gradient))]))!r}"
        return text

    def _joint_of_v(self, v: int) -> str:
        for jid in range(1, self.model.njoints):
            joint = self.model.joints[jid]
            if joint.idx_v <= v < joint.idx_v + joint.nv:
                return self.model.names[jid]
        return f"v[{v}]"

    def _result(self, q: np.ndarray, r: np.ndarray, residual: float, iterations: int, exact: bool) -> ClosureResult:
        point, angle = self._split_errors(r)
        q = q.copy()
        q.setflags(write=False)
        return ClosureResult(q, residual, point, angle, iterations, exact)


def assemble(chain: ClosedChain, q0: np.ndarray, angle_weight: float = 1.0, max_iterations: int = 200) -> ClosureResult:
    """Close the loops with the motors free too (only a free-flyer root is kept).

    For a chain whose zero (or given) configuration is not assembled: the answer is an
    assembled configuration near ``q0`` from which motor values can then be varied.

    Raises:
        ClosureError: no assembly found within the iteration cap.
    """
    root = np.arange(chain.model.joints[1].nv if chain.free_flyer else 0)
    free = np.array(sorted(set(range(chain.model.nv)) - set(root.tolist())), dtype=int)
    unlocked = dataclasses.replace(chain, fixed_v=root, passive_v=free)
    return LoopClosureSolver(unlocked, max_iterations=max_iterations, angle_weight=angle_weight).close(q0, strict=True)


__all__ = ["EXACT_TOLERANCE", "STEP_TOLERANCE", "ClosureResult", "LoopClosureSolver", "LoopError", "assemble"]
