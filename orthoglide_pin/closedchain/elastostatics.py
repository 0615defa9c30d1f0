"""Elastostatic equilibrium of a closed chain with virtual springs (generic, any robot).

Given a :class:`~orthoglide_pin.closedchain.loader.ClosedChain` whose tree carries
virtual spring joints (:mod:`orthoglide_pin.closedchain.springs`), the actuated joints
held at their commands, and loads (gravity, wrenches at frames), the equilibrium is the
configuration of minimum potential energy on which every loop closes exactly:

.. math::

    \\min_{q_f} \\; \\Pi(q) = \\tfrac12 \\theta^T K \\theta + V_g(q) - W(q)
    \\quad \\text{s.t.} \\quad c(q) = 0

(``theta`` the spring joints, ``V_g`` the gravity potential, ``W`` the work of the frame
wrenches, ``c`` the stacked loop residuals: point offsets and ``log6`` of the welds).
Its KKT conditions :math:`\\nabla \\Pi + A^T \\lambda = 0,\\; c = 0` (``A`` the exact
constraint Jacobian of Pinocchio, ``lambda`` the multipliers) are solved by Newton's
method on the KKT system

.. math::

    \\begin{pmatrix} H & A^T \\\\ A & 0 \\end{pmatrix}
    \\begin{pmatrix} \\delta q_f \\\\ \\lambda^+ \\end{pmatrix}
    = - \\begin{pmatrix} \\nabla \\Pi \\\\ c \\end{pmatrix}, \\qquad H = K .

By default ``H`` is the spring stiffness; the curvature of the constraints weighted by
the multipliers and that of the loads (geometric stiffness, of relative size
:math:`|\\lambda| / (K \\ell)`) is left out. The residuals are exact, so the fixed point is
the exact equilibrium; without preload or load Newton converges quadratically, with them
linearly at a rate of that relative size (1e-4 to 1e-2 here). With ``exact_hessian``,
``H`` is the exact Hessian of the Lagrangian (:meth:`ElastostaticSolver.lagrangian_hessian`)
and the convergence quadratic. The sensitivity of an equilibrium
(:meth:`ElastostaticSolver.sensitivity`) and the Cartesian compliance of a frame
(:meth:`ElastostaticSolver.compliance`) solve the same KKT matrix with the exact Hessian.

Sign of the multipliers: the cut exerts the wrench ``-lambda`` on the body of the second
frame (in that frame's axes, at its origin: force then moment) and ``+lambda`` on the
first.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
import pinocchio as pin

from ..errors import ElastostaticError
from .closure import LoopClosureSolver
from .loader import ClosedChain

#: Constraint residual below which the loops count as closed [m, rad].
CLOSURE_TOLERANCE = 1e-13
#: Newton stops once the error left in the joints is estimated below this [m, rad].
STEP_TOLERANCE = 1e-14
#: Largest spring rotation accepted [rad]: beyond it the small-deflection model is void
#: (a load that makes the mechanism buckle or Newton diverge ends here).
MAX_SPRING_ROTATION = 0.05
#: Step of the central differences of the exact first derivatives that give the
#: geometric stiffness [m, rad].
HESSIAN_STEP = 1e-5
#: Newton's ``H = K`` steps refactor their matrix in the first iterations only (chord steps after).
FROZEN_AFTER = 1


class Spring(NamedTuple):
    """A virtual spring: some joints and their stiffness matrix (zero rest value).

    Attributes:
        name: Name of the spring (e.g. the link it stands for).
        v: Velocity indices of its joints.
        stiffness: Symmetric positive definite stiffness matrix [N/m, N, N m/rad].
    """

    name: str
    v: np.ndarray
    stiffness: np.ndarray


class FrameLoad(NamedTuple):
    """A wrench applied at a frame's origin.

    Attributes:
        frame: Frame name.
        wrench: ``(fx, fy, fz, mx, my, mz)`` in world axes [N, N m] (dead load).
    """

    frame: str
    wrench: np.ndarray


class Loads(NamedTuple):
    """External loads.

    Attributes:
        gravity: Gravity acceleration vector in world axes [m/s^2].
        frames: Wrenches at frames.
    """

    gravity: np.ndarray = np.zeros(3)
    frames: tuple[FrameLoad, ...] = ()

    @property
    def is_zero(self) -> bool:
        """True when there is no load at all."""
        return not np.any(self.gravity) and not any(np.any(f.wrench) for f in self.frames)


NO_LOAD = Loads()


class Equilibrium(NamedTuple):
    """An elastostatic equilibrium.

    Attributes:
        q: Configuration (read-only) [m, rad].
        multipliers: Loop multipliers, stacked like the loop residuals (read-only)
            [N for point rows and weld force rows, N m for weld moment rows].
        elastic_energy_J: Energy stored in the springs [J].
        constraint_residual: Largest loop residual component at ``q`` [m or rad].
        stationarity_residual: Largest component of the KKT stationarity residual
            [N or N m].
        iterations: Newton iterations taken.
    """

    q: np.ndarray
    multipliers: np.ndarray
    elastic_energy_J: float
    constraint_residual: float
    stationarity_residual: float
    iterations: int


class ElastostaticSolver:
    """Minimum-energy closure of a chain with virtual springs.

    Args:
        chain: The closed chain (its actuated joints are held; every other joint moves).
        springs: The springs (their joints must be passive).
        max_iterations: Newton iteration cap.
    """

    def __init__(self, chain: ClosedChain, springs: Sequence[Spring], max_iterations: int = 60) -> None:
        model = chain.model
        if model.nq != model.nv:
            raise ElastostaticError("the elastostatic solver needs a model of 1-dof joints (nq == nv)")
        self.chain = chain
        self.model = model
        # pin.Data(model), not model.createData(): the binding returns createData's Data by
        # value, a second allocation and a copy (0.20 vs 0.09-0.14 s CPU for the 168-dof gauge
        # node model, whose Data holds nv^3 tensors)
        self.data = pin.Data(model)
        self.springs = tuple(springs)
        self.max_iterations = max_iterations
        self.loops = LoopClosureSolver(chain, angle_weight=1.0, data=self.data)  # one Data: see LoopClosureSolver
        self.free = np.asarray(chain.passive_v, dtype=int)
        self.n_free = self.free.size
        self.n_rows = self.loops.n_rows
        self._rotation_v = np.array(
            [j.idx_v for j in model.joints[1:] if j.shortname() in ("JointModelRX", "JointModelRY", "JointModelRZ")], dtype=int
        )
        self._pairs = [(c, c.createData()) for c in chain.constraints]
        self._work = _Workspace()  # scratch arrays of the iterations, not state
        self._work.A = np.zeros((self.n_rows, model.nv))
        self._vector_jacobians = model.nv == 1  # eigenpy returns a 6x1 matrix as a vector
        self._cuts = [(loop.name, chain.frame_id(loop.frame2), rows) for loop, rows in zip(chain.loops, self.loops.slices)]
        self._ancestors, self._support = _tree_relations(model)
        self._all_welds = all(type(cm).__name__ == "FrameAnchorConstraintModel" for cm, _ in self._pairs)
        self._weld_masks = [_weld_mask(self._ancestors, self._support, cm) for cm, _ in self._pairs] if self._all_welds else []
        self.set_springs(springs)

    def set_springs(self, springs: Sequence[Spring]) -> None:
        """Use these springs (e.g. new stiffness matrices after a geometry change).

        Raises:
            ElastostaticError: a stiffness matrix that is not finite, symmetric positive
                definite and of its joints' size, or a spring on a held joint.
        """
        model = self.model
        springs = tuple(springs)
        K = np.zeros((model.nv, model.nv))
        for spring in springs:
            k = np.asarray(spring.stiffness, dtype=float)
            if k.shape != (spring.v.size, spring.v.size) or not np.all(np.isfinite(k)):
                raise ElastostaticError(f"spring {spring.name}: stiffness must be a finite {spring.v.size}x{spring.v.size} matrix")
            if not np.allclose(k, k.T, rtol=1e-12, atol=0.0) or np.linalg.eigvalsh(k).min() <= 0.0:
                raise ElastostaticError(f"spring {spring.name}: stiffness must be symmetric positive definite")
            if set(spring.v.tolist()) - set(self.free.tolist()):
                raise ElastostaticError(f"spring {spring.name} uses a held (actuated) joint")
            K[np.ix_(spring.v, spring.v)] += k
        self.springs = springs
        self.K = K
        self._K_free = K[np.ix_(self.free, self.free)]
        sprung = np.any(K, axis=0)
        self._spring_rotations = np.array(sorted(set(self._rotation_v.tolist()) & set(np.flatnonzero(sprung).tolist())), dtype=int)
        self._kkt = np.zeros((self.n_free + self.n_rows, self.n_free + self.n_rows))
        self._kkt[: self.n_free, : self.n_free] = self._K_free
        # Newton's H = K step by the Schur complement on the sprung joints (K_ss is positive
        # definite; the rigid passive joints have no stiffness): a KKT system of the loop
        # rows and the rigid joints only.
        self._sprung_in_free = np.flatnonzero(sprung[self.free])
        self._rigid_in_free = np.flatnonzero(~sprung[self.free])
        self._sprung_v = self.free[self._sprung_in_free]
        self._rigid_v = self.free[self._rigid_in_free]
        self._spring_compliance = np.linalg.inv(K[np.ix_(self._sprung_v, self._sprung_v)]) if self._sprung_v.size else np.zeros((0, 0))
        n = self.n_rows + self._rigid_v.size
        self._work.reduced = np.zeros((n, n))
        self._work.reduced_rhs = np.empty(n)

    # ---- energy and loads ----------------------------------------------------
    def elastic_energy(self, q: np.ndarray) -> float:
        """Energy stored in the springs at ``q`` [J]."""
        return 0.5 * float(q @ self.K @ q)

    def load_torque(self, q: np.ndarray, loads: Loads) -> np.ndarray:
        """Generalized force of the loads at ``q`` (gravity and frame wrenches) [N, N m]."""
        model, data = self.model, self.data
        tau = np.zeros(model.nv)
        if np.any(loads.gravity):
            model.gravity.linear = np.asarray(loads.gravity, dtype=float)
            tau -= pin.computeGeneralizedGravity(model, data, q)
        if loads.frames:
            pin.computeJointJacobians(model, data, q)
            pin.updateFramePlacements(model, data)
            for load in loads.frames:
                fid = self.chain.frame_id(load.frame)
                J = np.reshape(pin.getFrameJacobian(model, data, fid, pin.LOCAL_WORLD_ALIGNED), (6, model.nv))
                tau += J.T @ np.asarray(load.wrench, dtype=float)
        return tau

    # ---- equilibrium -----------------------------------------------------------
    def solve(self, q0: np.ndarray, loads: Loads = NO_LOAD, exact_hessian: bool = False) -> Equilibrium:
        """Equilibrium from the initial guess ``q0`` (which holds the actuated joints).

        ``exact_hessian``: Newton's matrix holds the exact Hessian of the Lagrangian
        (:meth:`lagrangian_hessian`, quadratic convergence, but each iteration then costs
        ``2 nv`` more constraint evaluations); by default the springs' ``K`` (linear
        convergence at the ratio of geometric to elastic stiffness; cheaper here).

        Raises:
            ElastostaticError: singular KKT system (a singular posture), a spring
                deflection beyond the small-deflection range (buckling, or a load far
                too large), or no convergence within the iteration cap.
        """
        q = np.array(q0, dtype=float)
        if q.shape != (self.model.nq,) or not np.all(np.isfinite(q)):
            raise ElastostaticError(f"the initial configuration must be {self.model.nq} finite numbers")
        loaded = not loads.is_zero
        lam = np.zeros(self.n_rows)
        previous, last_ratio = math.inf, 1.0
        for iteration in range(self.max_iterations + 1):
            c, A = self._constraints(q)
            gradient = self.K @ q
            if loaded:
                gradient -= self.load_torque(q, loads)
            if exact_hessian:
                step, lam = self._exact_step(q, c, A, gradient, lam, loads)
            else:
                step, lam = self._spring_step(c, A, gradient, lam, refactor=iteration < FROZEN_AFTER)
            q[self.free] += step
            largest = _largest(step)
            # Linear convergence (the neglected geometric stiffness): at the observed rate
            # the error left after this step is about step * rate / (1 - rate). The rate is
            # the larger of the last two step ratios: one ratio underrates a slow mode that
            # a large first step hid (warm starts near a loaded equilibrium stopped 1e-13 m
            # short); before the third step nothing is settled.
            ratio = largest / previous if math.isfinite(previous) else 1.0
            rate, last_ratio = max(ratio, last_ratio), ratio
            previous = largest
            settled = rate < 0.5 and largest * rate / (1.0 - rate) < STEP_TOLERANCE
            if _largest(q[self._spring_rotations]) > MAX_SPRING_ROTATION:
                raise ElastostaticError(
                    f"a spring rotates beyond {MAX_SPRING_ROTATION} rad: the load is too large for the small-deflection "
                    "model (or the mechanism buckles)"
                )
            if (settled or largest < STEP_TOLERANCE) and _largest(c) < 1e3 * CLOSURE_TOLERANCE:
                return self._equilibrium(q, lam, loads, iteration + 1)
        raise ElastostaticError(f"the elastostatic Newton iteration did not converge in {self.max_iterations} iterations")

    def solve_many(self, q0s: np.ndarray, loads: Loads = NO_LOAD) -> list[Equilibrium]:
        """:meth:`solve` (``H = K``) from each row of ``q0s`` (N x nq), the N iterations side by side.

        Each row takes the steps of :meth:`solve`, with the same tests in the same order;
        the residuals and Jacobians are still Pinocchio's, one configuration at a time, but
        the linear algebra of an iteration (the chords, the steps, the norms and tests) is
        stacked over the unfinished rows: most of a solve's cost is the Python around a few
        small products. The chord is the reduced matrix of :meth:`_spring_step` inverted by
        blocks (:meth:`_block_chords`: about half the arithmetic of its inverse); the
        residuals are exact, so each row converges to :meth:`solve`'s equilibrium (to
        rounding, ``tests/test_elastostatics_many.py``).

        Raises:
            ElastostaticError: as :meth:`solve`, for the first row (in row order) that
                fails: on any failure the rows are solved again one at a time.
        """
        Q0 = np.array(q0s, dtype=float)
        nq = self.model.nq
        if Q0.ndim != 2 or Q0.shape[1] != nq or not np.all(np.isfinite(Q0)):
            raise ElastostaticError(f"the initial configurations must be an N x {nq} array of finite numbers")
        if self.n_rows == 0 or self._rigid_v.size == 0 or self._sprung_v.size == 0:
            return [self.solve(q, loads) for q in Q0]  # no blocks to invert: the plain path
        try:
            return self._stacked(Q0.copy(), loads)
        except ElastostaticError:
            return [self.solve(q, loads) for q in Q0]  # solve()'s error for the first failing row

    def _stacked(self, Q: np.ndarray, loads: Loads) -> list[Equilibrium]:
        """The iterations of :meth:`solve_many` (``Q`` is moved in place); the arrays hold the unfinished rows only."""
        n, nr, free = len(Q), self.n_rows, self.free
        loaded = not loads.is_zero
        lam = np.zeros((n, nr))
        previous, last_ratio = np.full(n, math.inf), np.ones(n)
        chords: list[np.ndarray] = []  # per row, from its first iteration: see _block_chords
        results: list[Equilibrium | None] = [None] * n
        rows = np.arange(n)  # which row of q0s each unfinished row is
        for iteration in range(self.max_iterations + 1):
            c, A = self._stacked_constraints(Q)
            gradient = Q @ self.K  # K symmetric: the rows of K q
            if loaded:
                gradient -= np.array([self.load_torque(q, loads) for q in Q])
            if iteration < FROZEN_AFTER:
                chords = self._block_chords(A)
            steps, lam = self._chord_steps(c, A, gradient, lam, chords)
            Q[:, free] += steps
            largest = np.abs(steps).max(axis=1)
            ratio = np.divide(largest, previous, out=np.ones_like(largest), where=np.isfinite(previous))
            rate = np.maximum(ratio, last_ratio)
            last_ratio, previous = ratio, largest
            settled = rate < 0.5
            settled[settled] = largest[settled] * rate[settled] / (1.0 - rate[settled]) < STEP_TOLERANCE
            if np.any(np.abs(Q[:, self._spring_rotations]).max(axis=1, initial=0.0) > MAX_SPRING_ROTATION):
                raise ElastostaticError("a spring rotates beyond the small-deflection range")  # solve() says more
            done = (settled | (largest < STEP_TOLERANCE)) & (np.abs(c).max(axis=1) < 1e3 * CLOSURE_TOLERANCE)
            if np.any(done):
                for k, eq in zip(rows[done], self._equilibria(Q[done], lam[done], loads, iteration + 1)):
                    results[k] = eq
                keep = ~done
                Q, lam, previous, last_ratio, rows = Q[keep], lam[keep], previous[keep], last_ratio[keep], rows[keep]
                chords = [chord[keep] for chord in chords]
            if rows.size == 0:
                return results  # type: ignore[return-value]
        raise ElastostaticError("no convergence")  # solve() says more

    def _stacked_constraints(self, Q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`_constraints` at each row of ``Q``: ``(N, n_rows)`` residuals and ``(N, n_rows, nv)`` matrices."""
        c = np.empty((len(Q), self.n_rows))
        A = np.empty((len(Q), self.n_rows, self.model.nv))
        for i, q in enumerate(Q):
            c[i], A[i] = self._constraints(q)
        return c, A

    def _block_chords(self, A: np.ndarray) -> list[np.ndarray]:
        """The chord of :meth:`_spring_step` for a stack of constraint matrices, by blocks.

        The reduced matrix ``[[-S, A_r], [A_r^T, 0]]`` (``S = A_s C A_s^T``, positive
        definite when the springs move every loop row) is inverted through ``S^-1``,
        ``G = S^-1 A_r`` and ``T^-1 = (A_r^T G)^-1``: a 30 and an 18 instead of a 48 for
        the Orthoglide.

        Returns:
            ``[S^-1, G, T^-1, C A_s^T]``, each stacked over the rows.

        Raises:
            ElastostaticError: a block that is singular or not finite.
        """
        As = A[:, :, self._sprung_v]
        CAt = (As @ self._spring_compliance).transpose(0, 2, 1)  # C symmetric: (A_s C)^T
        Ar = A[:, :, self._rigid_v]
        try:
            Si = np.linalg.inv(As @ CAt)
            G = Si @ Ar
            Ti = np.linalg.inv(Ar.transpose(0, 2, 1) @ G)
        except np.linalg.LinAlgError:
            raise ElastostaticError("singular block") from None
        if not (np.all(np.isfinite(Si)) and np.all(np.isfinite(Ti))):
            raise ElastostaticError("singular block")
        return [Si, G, Ti, CAt]

    def _chord_steps(
        self, c: np.ndarray, A: np.ndarray, gradient: np.ndarray, lam: np.ndarray, chords: list[np.ndarray]
    ) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`_spring_step` for a stack of rows, each with its chord (:meth:`_block_chords`): steps and new multipliers.

        The reduced system ``[[-S, A_r], [A_r^T, 0]] [dlam; dq_r] = [a; b]`` by its blocks:
        ``dq_r = T^-1 (b + G^T a)``, ``dlam = G dq_r - S^-1 a``.
        """
        Si, G, Ti, CAt = chords
        R = gradient[:, self.free] + (lam[:, None, :] @ A[:, :, self.free])[:, 0]
        Rs, Rr = R[:, self._sprung_in_free], R[:, self._rigid_in_free]
        a = (Rs[:, None, :] @ CAt)[:, 0] - c
        dq_r = (Ti @ (((a[:, None, :] @ G)[:, 0] - Rr)[:, :, None]))[:, :, 0]
        dlam = (G @ dq_r[:, :, None])[:, :, 0] - (Si @ a[:, :, None])[:, :, 0]
        step = np.empty((len(c), self.n_free))
        step[:, self._sprung_in_free] = -(Rs @ self._spring_compliance + (CAt @ dlam[:, :, None])[:, :, 0])
        step[:, self._rigid_in_free] = dq_r
        return step, lam + dlam

    def _equilibria(self, Q: np.ndarray, lam: np.ndarray, loads: Loads, iterations: int) -> list[Equilibrium]:
        """:meth:`_equilibrium` of each row of ``Q`` (with its multipliers), the evidence stacked."""
        c, A = self._stacked_constraints(Q)
        gradient = Q @ self.K
        if not loads.is_zero:
            gradient -= np.array([self.load_torque(q, loads) for q in Q])
        stationarity = gradient[:, self.free] + (lam[:, None, :] @ A[:, :, self.free])[:, 0]
        energies = 0.5 * np.einsum("ki,ki->k", gradient if loads.is_zero else Q @ self.K, Q)
        out = []
        closure, balance = np.abs(c).max(axis=1).tolist(), np.abs(stationarity).max(axis=1).tolist()
        for q, m, energy, ck, sk in zip(Q, lam, energies.tolist(), closure, balance):
            q, m = q.copy(), m.copy()
            q.setflags(write=False)
            m.setflags(write=False)
            out.append(Equilibrium(q, m, energy, ck, sk, iterations))
        return out

    def _spring_step(
        self, c: np.ndarray, A: np.ndarray, gradient: np.ndarray, lam: np.ndarray, refactor: bool
    ) -> tuple[np.ndarray, np.ndarray]:
        """Newton step with ``H = K`` (free-joint order) and the new multipliers.

        With ``s`` the sprung joints, ``r`` the rigid passive ones, ``C = K_ss^-1`` and the
        residual ``R = gradient + A^T lam`` (exact, at the current ``q``):
        ``dq_s = -C (R_s + A_s^T dlam)``, and ``dlam, dq_r`` from
        ``[[-A_s C A_s^T, A_r], [A_r^T, 0]] [dlam; dq_r] = [-c + A_s C R_s; -R_r]``: the
        KKT system of the loop rows and the rigid joints alone (48 unknowns for the
        Orthoglide instead of 87). Its inverse is kept from the last ``refactor`` (a
        chord step: the matrix's ``A`` lags by the steps since the first iteration, which
        costs 0.17 iterations per solve on the benchmark); the residuals are always
        exact, so the fixed point is too.
        """
        nr = self.n_rows
        sv, rv = self._sprung_v, self._rigid_v
        if refactor:
            As = A[:, sv]
            CAt = self._spring_compliance @ As.T
            reduced = self._work.reduced
            reduced[:nr, :nr] = -(As @ CAt)
            reduced[:nr, nr:] = A[:, rv]
            reduced[nr:, :nr] = reduced[:nr, nr:].T
            if reduced.size:
                # The inverse, not LU factors: numpy has no LU solve, and scipy.linalg would
                # double the start-up of the default `orthoglide postures` (0.14 s of imports).
                inverse = _solve(reduced, None)
                self._work.factors = inverse
            self._work.CAt = CAt
        CAt = self._work.CAt
        R = gradient[self.free] + A[:, self.free].T @ lam if nr else gradient[self.free]
        Rs, Rr = R[self._sprung_in_free], R[self._rigid_in_free]
        CR = self._spring_compliance @ Rs
        rhs = self._work.reduced_rhs
        rhs[:nr] = CAt.T @ Rs - c
        rhs[nr:] = -Rr
        # (a tree of springs alone, no loops and no rigid joints, has nothing left to solve)
        solution = self._work.factors @ rhs if rhs.size else rhs
        step = np.empty(self.n_free)
        dlam = solution[:nr]
        step[self._sprung_in_free] = -(CR + CAt @ dlam)
        step[self._rigid_in_free] = solution[nr:]
        return step, lam + dlam

    def _exact_step(
        self, q: np.ndarray, c: np.ndarray, A: np.ndarray, gradient: np.ndarray, lam: np.ndarray, loads: Loads
    ) -> tuple[np.ndarray, np.ndarray]:
        """Newton step with the exact Hessian at ``(q, lam)`` (free-joint order) and the new multipliers."""
        free, nf = self.free, self.n_free
        kkt = self._kkt.copy()
        kkt[:nf, nf:] = A[:, free].T
        kkt[nf:, :nf] = A[:, free]
        kkt[:nf, :nf] += self.geometric_stiffness(q, lam, loads)[:, free]  # (overwrites A: _constraints' buffer)
        rhs = np.concatenate([-gradient[free], -c])
        solution = _solve(kkt, rhs)
        return solution[:nf], solution[nf:]

    def _constraints(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Loop residuals (point offsets, ``log6`` of the welds) and Newton's constraint matrix.

        The matrix is Pinocchio's constraint Jacobian (for a weld, the relative twist);
        it is the exact derivative of the residual wherever the loops are closed (the
        ``Jlog6`` factor of the weld residual is the identity there), so the equilibrium
        and its linearisation are exact, and away from closure Newton's step is only
        slightly inexact.
        """
        if self.n_rows == 0:  # a tree: nothing to close
            return np.zeros(0), self._work.A
        model, data = self.model, self.data
        pin.computeJointJacobians(model, data, q)  # also the placements the constraints need
        pairs = self._pairs
        for cm, cd in pairs:
            cm.calc(model, data, cd)
        c = np.concatenate([cd.constraint_position_error for _, cd in pairs])
        A = self._work.A
        if self._vector_jacobians:
            for (cm, cd), rows in zip(pairs, self.loops.slices):
                A[rows] = np.reshape(cm.jacobian(model, data, cd), (rows.stop - rows.start, model.nv))
        else:
            for (cm, cd), rows in zip(pairs, self.loops.slices):
                A[rows] = cm.jacobian(model, data, cd)
        return c, A

    def _equilibrium(self, q: np.ndarray, lam: np.ndarray, loads: Loads, iterations: int) -> Equilibrium:
        c, A = self._constraints(q)
        gradient = self.K @ q - (self.load_torque(q, loads) if not loads.is_zero else 0.0)
        stationarity = gradient[self.free] + A[:, self.free].T @ lam
        q = q.copy()
        q.setflags(write=False)
        lam = lam.copy()
        lam.setflags(write=False)
        return Equilibrium(
            q,
            lam,
            self.elastic_energy(q),
            _largest(c),
            _largest(stationarity),
            iterations,
        )

    # ---- linearisation ------------------------------------------------------------
    def compliance(self, q: np.ndarray, frame: str, multipliers: np.ndarray | None = None, loads: Loads = NO_LOAD) -> np.ndarray:
        """Cartesian compliance of a frame at the equilibrium ``q`` (6x6).

        The linearised response of the frame's twist (origin velocity and angular
        velocity, world axes) to a wrench added at its origin (force and moment, world
        axes, a dead load), the actuators held: :math:`C = J_f S J_f^T` with ``S`` the
        top-left block of the inverse KKT matrix [m/N, 1/N, rad/(N m)]. The KKT matrix
        holds the exact Hessian of the Lagrangian at ``(q, multipliers)`` under
        ``loads`` (:meth:`lagrangian_hessian`): give the equilibrium's multipliers and
        loads to include the geometric stiffness of the preload and the loads; without
        them the springs alone (exact where nothing is loaded).

        Raises:
            ElastostaticError: the KKT matrix or the compliance is singular.
        """
        return self.compliances(q, (frame,), multipliers, loads)[0]

    def compliances(
        self, q: np.ndarray, frames: Sequence[str], multipliers: np.ndarray | None = None, loads: Loads = NO_LOAD
    ) -> list[np.ndarray]:
        """:meth:`compliance` of several frames at one equilibrium (6x6 each, same units).

        One KKT matrix and one solve for all the frames' columns (a frame at a time builds
        and factorises it again for each).

        Raises:
            ElastostaticError: the KKT matrix is singular.
        """
        model, data = self.model, self.data
        q = np.asarray(q, dtype=float)
        lam = np.zeros(self.n_rows) if multipliers is None else np.asarray(multipliers, dtype=float)
        # reshape: eigenpy returns a 6x1 matrix as a vector (a one-joint model)
        J = np.vstack(
            [
                np.reshape(pin.computeFrameJacobian(model, data, q, self.chain.frame_id(f), pin.LOCAL_WORLD_ALIGNED), (6, model.nv))
                for f in frames
            ]
        )
        residual = np.zeros((self.n_free + self.n_rows, J.shape[0]))
        residual[: self.n_free] = -J[:, self.free].T  # an added wrench w: d(stationarity)/dw = -J_f^T
        dq, _ = self._linearised(q, lam, loads, np.zeros((model.nv, J.shape[0])), residual, exact=True)
        out = []
        for k in range(len(frames)):
            C = J[6 * k : 6 * k + 6] @ dq[:, 6 * k : 6 * k + 6]
            if multipliers is None and loads.is_zero:
                C = 0.5 * (C + C.T)  # symmetric to rounding: K and the Jacobians only
            out.append(C)
        return out

    def _linearised(
        self, q: np.ndarray, lam: np.ndarray, loads: Loads, D: np.ndarray, R: np.ndarray, exact: bool
    ) -> tuple[np.ndarray, np.ndarray]:
        """Solve the linearised KKT system for the columns of held motions ``D`` and residual derivatives ``R``."""
        nf, nr = self.n_free, self.n_rows
        H = self.lagrangian_hessian(q, lam, loads, exact)
        _, A = self._constraints(q)
        rhs = R.copy()
        rhs[:nf] += H @ D
        rhs[nf:] += A @ D
        kkt = np.empty((nf + nr, nf + nr))
        kkt[:nf, :nf] = H[:, self.free]
        kkt[:nf, nf:] = A[:, self.free].T
        kkt[nf:, :nf] = A[:, self.free]
        kkt[nf:, nf:] = 0.0
        solution = _solve(kkt, -rhs)
        dq = D.copy()
        dq[self.free] += solution[:nf]
        return dq, solution[nf:]

    # ---- sensitivity (implicit function theorem through the KKT conditions) ---------
    def kkt_residual(self, q: np.ndarray, lam: np.ndarray, loads: Loads = NO_LOAD) -> np.ndarray:
        """KKT residual ``[grad Pi_free + A_f^T lam ; c(q)]`` at ``(q, lam)`` (``n_free + n_rows``).

        ``A`` is Pinocchio's constraint Jacobian (the one Newton uses). Its zero set is the
        equilibrium: where the loops close, ``A`` is the exact derivative of ``c``.

        Args:
            q: Configuration [m, rad].
            lam: Loop multipliers [N, N m].
            loads: The loads.

        Returns:
            Stationarity rows [N or N m] then loop residual rows [m or rad].
        """
        q = np.asarray(q, dtype=float)
        lam = np.asarray(lam, dtype=float)
        if q.shape != (self.model.nq,) or lam.shape != (self.n_rows,):
            raise ElastostaticError(f"kkt_residual needs q of {self.model.nq} and lam of {self.n_rows} values")
        c, A = self._constraints(q)
        out = np.empty(self.n_free + self.n_rows)
        out[: self.n_free] = self._stationarity(q, lam, A, loads, spring=True)
        out[self.n_free :] = c
        return out

    def _stationarity(self, q: np.ndarray, lam: np.ndarray, A: np.ndarray, loads: Loads, spring: bool) -> np.ndarray:
        """``(K q)_free`` (if ``spring``) ``- tau_load,free + A_f^T lam`` [N, N m]."""
        g = A[:, self.free].T @ lam
        if spring:
            g += (self.K @ q)[self.free]
        if not loads.is_zero:
            g -= self.load_torque(q, loads)[self.free]
        return g

    def geometric_stiffness(self, q: np.ndarray, lam: np.ndarray, loads: Loads = NO_LOAD) -> np.ndarray:
        """``d/dq (A_f^T lam - tau_load,free)`` at fixed ``lam``: ``(n_free, nv)`` [N/m, N, N m/rad].

        The part of the Lagrangian's Hessian that the springs do not give: the curvature
        of the constraints weighted by the multipliers and that of the loads (gravity,
        dead wrenches). Analytic where every loop is a weld (:func:`_weld_curvature`,
        gravity by ``computeGeneralizedGravityDerivatives``); otherwise by
        :meth:`geometric_stiffness_by_differences`.
        """
        if not self._all_welds:
            return self.geometric_stiffness_by_differences(q, lam, loads)
        q = np.asarray(q, dtype=float)
        lam = np.asarray(lam, dtype=float)
        model, data = self.model, self.data
        G = np.zeros((model.nv, model.nv))
        if not np.any(lam) and loads.is_zero:
            return G[self.free]
        pin.computeJointJacobians(model, data, q)
        S = np.array(data.J)  # world-frame motion axes of every joint (a copy: products with the view are 10x slower)
        for (cm, _), rows, mask in zip(self._pairs, self.loops.slices, self._weld_masks):
            placement = data.oMi[cm.joint1_id] * cm.joint1_placement
            w = placement.act(pin.Force(lam[rows])).vector  # the multiplier as a world wrench
            G += mask * _cross_form(S, w)
        if loads.frames:
            pin.updateFramePlacements(model, data)
            for load in loads.frames:
                G -= self._dead_wrench_curvature(S, load)
        if np.any(loads.gravity):
            G += self._gravity_curvature(q, loads.gravity)
        return G[self.free]

    def _gravity_curvature(self, q: np.ndarray, gravity: np.ndarray) -> np.ndarray:
        """``d/dq g(q)`` (``g`` the generalized gravity) by central differences of Pinocchio's exact ``g``.

        Not ``computeGeneralizedGravityDerivatives``: Pinocchio's derivative algorithms
        assume that every subtree's velocity indices follow its root's, which a tree built
        leg by leg with the platform added last does not satisfy (measured: 5 % wrong).
        """
        model, data = self.model, self.data
        model.gravity.linear = np.asarray(gravity, dtype=float)
        q = np.array(q, dtype=float)
        out = np.empty((model.nv, model.nv))
        h = HESSIAN_STEP
        for j in range(model.nv):
            x = q[j]
            q[j] = x + h
            plus = pin.computeGeneralizedGravity(model, data, q).copy()
            q[j] = x - h
            out[:, j] = (plus - pin.computeGeneralizedGravity(model, data, q)) / (2.0 * h)
            q[j] = x
        return out

    def _dead_wrench_curvature(self, S: np.ndarray, load: FrameLoad) -> np.ndarray:
        """``d/dq (J_f^T w)`` for a wrench ``w`` fixed in world axes at a frame's origin."""
        model, data = self.model, self.data
        fid = self.chain.frame_id(load.frame)
        origin = data.oMf[fid].translation
        f, m = np.asarray(load.wrench[:3], dtype=float), np.asarray(load.wrench[3:], dtype=float)
        w = np.concatenate([f, m + np.cross(origin, f)])  # the same wrench about the world origin
        support = self._support[model.frames[fid].parentJoint]
        above = self._ancestors.T & support[:, None]  # [j, k]: j supports the frame, k strictly above j
        # the columns of S: their change with the ancestors' motion; the moment about the
        # world origin: its change as the point of application moves
        point_velocity = S[:3] + np.cross(S[3:].T, origin).T
        moving_moment = -(S[3:].T @ _skew(f) @ point_velocity) * (support[:, None] & support[None, :])
        return above * _cross_form(S, w) + moving_moment

    def geometric_stiffness_by_differences(self, q: np.ndarray, lam: np.ndarray, loads: Loads = NO_LOAD) -> np.ndarray:
        """:meth:`geometric_stiffness` by central differences (step :data:`HESSIAN_STEP`) of
        Pinocchio's exact first derivatives ``A^T lam`` and ``tau_load``: a second
        derivative by differences of an exact first one (``2 nv`` constraint evaluations)."""
        q = np.array(q, dtype=float)
        lam = np.asarray(lam, dtype=float)
        out = np.empty((self.n_free, self.model.nv))
        if not np.any(lam) and loads.is_zero:
            out[:] = 0.0
            return out
        h = HESSIAN_STEP
        for j in range(self.model.nv):
            x = q[j]
            q[j] = x + h
            plus = self._stationarity(q, lam, self._constraints(q)[1], loads, spring=False)
            q[j] = x - h
            minus = self._stationarity(q, lam, self._constraints(q)[1], loads, spring=False)
            q[j] = x
            out[:, j] = (plus - minus) / (2.0 * h)
        return out

    def lagrangian_hessian(self, q: np.ndarray, lam: np.ndarray, loads: Loads = NO_LOAD, exact: bool = True) -> np.ndarray:
        """Hessian of the Lagrangian, rows of the free joints, every column: ``(n_free, nv)``.

        ``K + d/dq (A^T lam) - d/dq tau_load`` (``exact``), or the springs' ``K`` alone.
        """
        H = self.K[self.free].copy()
        if exact:
            H += self.geometric_stiffness(q, lam, loads)
        return H

    def sensitivity(
        self,
        equilibrium: Equilibrium,
        loads: Loads = NO_LOAD,
        directions: np.ndarray | None = None,
        residual_derivative: np.ndarray | None = None,
        exact: bool = True,
    ) -> tuple[np.ndarray, np.ndarray]:
        """First-order change of an equilibrium with parameters (implicit function theorem).

        Differentiating ``kkt_residual(q(theta), lam(theta); theta) = 0``:

        .. math::

            \\begin{pmatrix} H_{ff} & A_f^T \\\\ A_f & 0 \\end{pmatrix}
            \\begin{pmatrix} \\partial q_f \\\\ \\partial \\lambda \\end{pmatrix}
            = - \\begin{pmatrix} H_{fh} D_h \\\\ A_h D_h \\end{pmatrix} - \\partial_\\theta r ,

        one factorisation for all columns. ``H`` the Lagrangian's Hessian
        (:meth:`lagrangian_hessian`; ``exact=False``: ``K`` alone, the old approximation).

        Args:
            equilibrium: The equilibrium (from :meth:`solve` with the same ``loads``).
            loads: The loads it was solved under.
            directions: ``(nv, k)`` motions of held (actuated) joints per parameter
                (rows of free joints must be zero). Default, when ``residual_derivative``
                is also None: one unit column per actuated joint.
            residual_derivative: ``(n_free + n_rows, k)``, ``d kkt_residual / d theta`` at
                fixed ``(q, lam)`` (e.g. for a geometric parameter, central differences of
                :meth:`kkt_residual` on models built at ``p +- h``).
            exact: Use the exact Hessian (else ``H = K``).

        Returns:
            ``(dq, dlam)``: ``(nv, k)`` [m or rad per unit; held rows equal the
            directions] and ``(n_rows, k)`` [N or N m per unit].

        Raises:
            ElastostaticError: shapes that do not fit, a direction on a free joint, or a
                singular KKT system.
        """
        nv, nf, nr = self.model.nv, self.n_free, self.n_rows
        if directions is None and residual_derivative is None:
            directions = np.zeros((nv, len(self.chain.actuated_v)))
            directions[self.chain.actuated_v, np.arange(directions.shape[1])] = 1.0
        D = _columns(directions, nv, "directions")
        R = _columns(residual_derivative, nf + nr, "residual_derivative")
        if D is None:
            D = np.zeros((nv, R.shape[1]))
        if R is None:
            R = np.zeros((nf + nr, D.shape[1]))
        if D.shape[1] != R.shape[1]:
            raise ElastostaticError(f"directions has {D.shape[1]} columns but residual_derivative {R.shape[1]}")
        if np.any(D[self.free]):
            raise ElastostaticError("directions may move held (actuated) joints only; their rows of free joints must be zero")
        q, lam = np.asarray(equilibrium.q, dtype=float), np.asarray(equilibrium.multipliers, dtype=float)
        return self._linearised(q, lam, loads, D, R, exact)

    def cut_wrenches(self, equilibrium: Equilibrium) -> list[tuple[str, np.ndarray, np.ndarray]]:
        """Per loop: its name, the wrench the cut exerts on the second frame's body.

        Returns:
            ``(name, wrench_local, wrench_world)`` per loop: force (and, for welds,
            moment) at the second frame's origin, in its axes and in world axes [N, N m].
        """
        model, data = self.model, self.data
        pin.forwardKinematics(model, data, equilibrium.q)
        wrenches = -np.asarray(equilibrium.multipliers)
        out = []
        for name, frame, rows in self._cuts:
            local = wrenches[rows]
            R = pin.updateFramePlacement(model, data, frame).rotation
            out.append((name, local, (R @ local.reshape(-1, 3).T).T.ravel()))  # force (and moment) turned to world axes
        return out


class _Workspace:
    """Scratch arrays an iteration reuses (Jacobian buffer, reduced KKT matrix, its factors)."""

    A: np.ndarray
    reduced: np.ndarray
    reduced_rhs: np.ndarray
    factors: tuple
    CAt: np.ndarray


def _largest(x: np.ndarray) -> float:
    """Largest absolute component (0 for an empty array); NaN propagates."""
    return float(np.abs(x).max()) if x.size else 0.0


def _skew(v: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def _cross_basis() -> np.ndarray:
    """``E[d]``: the 6x6 matrix ``Q`` of :func:`_cross_form` for the unit wrench along ``d``."""
    E = np.zeros((6, 6, 6))
    for d in range(3):
        F = _skew(np.eye(3)[d])
        E[d, :3, 3:] = -F
        E[d, 3:, :3] = -F
        E[3 + d, 3:, 3:] = -F
    return E


_CROSS_BASIS = _cross_basis().reshape(6, 36)


def _cross_form(S: np.ndarray, w: np.ndarray) -> np.ndarray:
    """``B[j, k] = w . (S_k x S_j)`` (spatial motion cross product, world axes): ``(nv, nv)``.

    With ``a = (v_a, w_a)``, ``b = (v_b, w_b)``, ``w = (f, tau)``:
    ``w . (a x b) = a^T Q b``, ``Q = [[0, -[f]x], [-[f]x, -[tau]x]]``.
    """
    Q = (w @ _CROSS_BASIS).reshape(6, 6)
    return S.T @ Q.T @ S


def _tree_relations(model: pin.Model) -> tuple[np.ndarray, np.ndarray]:
    """Tree relations at the velocity level.

    Returns:
        ``ancestors[k, j]``: the joint of velocity ``k`` is strictly above that of ``j``;
        ``support[joint]``: the velocity indices of that joint and of its ancestors.
    """
    nv = model.nv
    support = np.zeros((model.njoints, nv), dtype=bool)
    for joint in range(1, model.njoints):
        support[joint] = support[model.parents[joint]]
        support[joint, model.joints[joint].idx_v : model.joints[joint].idx_v + model.joints[joint].nv] = True
    ancestors = np.zeros((nv, nv), dtype=bool)
    for joint in range(1, model.njoints):
        jm = model.joints[joint]
        above = support[model.parents[joint]]
        ancestors[above, jm.idx_v : jm.idx_v + jm.nv] = True
    return ancestors, support


def _weld_mask(ancestors: np.ndarray, support: np.ndarray, cm) -> np.ndarray:
    """Where ``d/dq (A^T lam)`` of a weld takes the cross form (see ``_cross_form``), with its sign.

    ``A^T lam = (J_2 - J_1)^T w``, world Jacobians of the two bodies and ``w`` the
    multiplier as a world wrench fixed in the first frame. Column ``j`` of a body's
    Jacobian turns with the joints above ``j`` (``dS_j/dq_k = S_k x S_j``), and ``w``
    moves with the first body (``dw/dq_k = S_k x* w``, ``S_j . (S_k x* w) = -w . (S_k x S_j)``).
    """
    s1, s2 = support[cm.joint1_id], support[cm.joint2_id]
    above = ancestors.T  # above[j, k]: k strictly above j
    return (s2[:, None] & above).astype(float) - (s1[:, None] & above) - (s2[:, None] & s1[None, :]) + (s1[:, None] & s1[None, :])


def _solve(matrix: np.ndarray, rhs: np.ndarray | None) -> np.ndarray:
    """``matrix^-1 rhs`` (LAPACK gesv through numpy), or the inverse when ``rhs`` is None.

    Raises:
        ElastostaticError: a singular or non-finite result (a singular posture).
    """
    try:
        out = np.linalg.inv(matrix) if rhs is None else np.linalg.solve(matrix, rhs)
    except np.linalg.LinAlgError:
        out = None
    if out is None or not np.all(np.isfinite(out)):
        raise ElastostaticError("singular KKT system: a singular posture (the stiffness matrix loses rank)")
    return out


def _columns(matrix: np.ndarray | None, rows: int, what: str) -> np.ndarray | None:
    if matrix is None:
        return None
    m = np.asarray(matrix, dtype=float)
    if m.ndim == 1:
        m = m[:, None]
    if m.ndim != 2 or m.shape[0] != rows or not np.all(np.isfinite(m)):
        raise ElastostaticError(f"{what} must be a finite ({rows}, k) matrix, got shape {m.shape}")
    return m


def deflection_twist(before: pin.SE3, after: pin.SE3) -> np.ndarray:
    """Small displacement from ``before`` to ``after``: origin shift and rotation vector, world axes [m, rad]."""
    rotation = pin.log3(after.rotation @ before.rotation.T)
    return np.concatenate([after.translation - before.translation, rotation])
