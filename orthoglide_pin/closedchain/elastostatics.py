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

``H`` is the spring stiffness; the curvature of the constraints weighted by the
multipliers and that of the loads (geometric stiffness, of relative size
:math:`|\\lambda| / (K \\ell)`) is left out. The residuals are exact, so the fixed point is
the exact equilibrium; without preload or load Newton converges quadratically, with them
linearly at a rate of that relative size (1e-5 to 1e-3 for a machine tool). The same
matrix gives the Cartesian compliance of any frame (:meth:`ElastostaticSolver.compliance`).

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
from scipy.linalg.lapack import dgesv as _dgesv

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
        self.data = model.createData()
        self.springs = tuple(springs)
        self.max_iterations = max_iterations
        self.loops = LoopClosureSolver(chain, angle_weight=1.0)
        self.free = np.asarray(chain.passive_v, dtype=int)
        self.n_free = self.free.size
        self.n_rows = self.loops.n_rows
        K = np.zeros((model.nv, model.nv))
        for spring in self.springs:
            k = np.asarray(spring.stiffness, dtype=float)
            if k.shape != (spring.v.size, spring.v.size) or not np.all(np.isfinite(k)):
                raise ElastostaticError(f"spring {spring.name}: stiffness must be a finite {spring.v.size}x{spring.v.size} matrix")
            if not np.allclose(k, k.T, rtol=1e-12, atol=0.0) or np.linalg.eigvalsh(k).min() <= 0.0:
                raise ElastostaticError(f"spring {spring.name}: stiffness must be symmetric positive definite")
            if set(spring.v.tolist()) - set(self.free.tolist()):
                raise ElastostaticError(f"spring {spring.name} uses a held (actuated) joint")
            K[np.ix_(spring.v, spring.v)] += k
        self.K = K
        self._K_free = K[np.ix_(self.free, self.free)]
        self._rotation_v = np.array(
            [j.idx_v for j in model.joints[1:] if j.shortname() in ("JointModelRX", "JointModelRY", "JointModelRZ")], dtype=int
        )
        self._spring_rotations = np.array(
            sorted(set(self._rotation_v.tolist()) & set(np.flatnonzero(np.any(K, axis=0)).tolist())), dtype=int
        )
        self._kkt = np.zeros((self.n_free + self.n_rows, self.n_free + self.n_rows))
        self._kkt[: self.n_free, : self.n_free] = self._K_free
        self._pairs = [(c, c.createData()) for c in chain.constraints]
        self._A = np.zeros((self.n_rows, model.nv))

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
    def solve(self, q0: np.ndarray, loads: Loads = NO_LOAD) -> Equilibrium:
        """Equilibrium from the initial guess ``q0`` (which holds the actuated joints).

        Raises:
            ElastostaticError: singular KKT system (a singular posture), a spring
                deflection beyond the small-deflection range (buckling, or a load far
                too large), or no convergence within the iteration cap.
        """
        q = np.array(q0, dtype=float)
        if q.shape != (self.model.nq,) or not np.all(np.isfinite(q)):
            raise ElastostaticError(f"the initial configuration must be {self.model.nq} finite numbers")
        free, nf = self.free, self.n_free
        loaded = not loads.is_zero
        rhs = np.empty(nf + self.n_rows)
        lam = np.zeros(self.n_rows)
        previous = math.inf
        for iteration in range(self.max_iterations + 1):
            c, A = self._constraints(q)
            gradient = self.K @ q
            if loaded:
                gradient -= self.load_torque(q, loads)
            Af = A[:, free]
            kkt = self._kkt
            kkt[:nf, nf:] = Af.T
            kkt[nf:, :nf] = Af
            rhs[:nf] = -gradient[free]
            rhs[nf:] = -c
            _, _, solution, info = _dgesv(kkt, rhs)
            if info != 0 or not np.all(np.isfinite(solution)):
                raise ElastostaticError("singular KKT system: a singular posture (the stiffness matrix loses rank)")
            step, lam = solution[:nf], solution[nf:]
            q[free] += step
            largest = float(np.max(np.abs(step))) if nf else 0.0
            # Linear convergence (the neglected geometric stiffness): at the observed rate
            # the error left after this step is about step * rate / (1 - rate).
            rate = largest / previous
            previous = largest
            settled = rate < 0.5 and largest * rate / (1.0 - rate) < STEP_TOLERANCE
            if self._spring_rotations.size and float(np.max(np.abs(q[self._spring_rotations]))) > MAX_SPRING_ROTATION:
                raise ElastostaticError(
                    f"a spring rotates beyond {MAX_SPRING_ROTATION} rad: the load is too large for the small-deflection "
                    "model (or the mechanism buckles)"
                )
            if (settled or largest < STEP_TOLERANCE) and float(np.max(np.abs(c), initial=0.0)) < 1e3 * CLOSURE_TOLERANCE:
                return self._equilibrium(q, lam, loads, iteration + 1)
        raise ElastostaticError(f"the elastostatic Newton iteration did not converge in {self.max_iterations} iterations")

    def _constraints(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Loop residuals (point offsets, ``log6`` of the welds) and Newton's constraint matrix.

        The matrix is Pinocchio's constraint Jacobian (for a weld, the relative twist);
        it is the exact derivative of the residual wherever the loops are closed (the
        ``Jlog6`` factor of the weld residual is the identity there), so the equilibrium
        and its linearisation are exact, and away from closure Newton's step is only
        slightly inexact.
        """
        if self.n_rows == 0:  # a tree: nothing to close
            return np.zeros(0), self._A
        model, data = self.model, self.data
        pin.forwardKinematics(model, data, q)
        for cm, cd in self._pairs:
            cm.calc(model, data, cd)
        c = np.concatenate([cd.constraint_position_error for _, cd in self._pairs])
        pin.computeJointJacobians(model, data, q)
        A = self._A
        for (cm, cd), rows in zip(self._pairs, self.loops.slices):
            A[rows] = np.reshape(cm.jacobian(model, data, cd), (rows.stop - rows.start, model.nv))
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
            float(np.max(np.abs(c), initial=0.0)),
            float(np.max(np.abs(stationarity), initial=0.0)),
            iterations,
        )

    # ---- linearisation ------------------------------------------------------------
    def compliance(self, q: np.ndarray, frame: str) -> np.ndarray:
        """Cartesian compliance of a frame at the equilibrium ``q`` (6x6).

        The linearised response of the frame's twist (origin velocity and angular
        velocity, world axes) to a wrench added at its origin (force and moment, world
        axes), the actuators held: :math:`C = J_f S J_f^T` with ``S`` the top-left block
        of the inverse KKT matrix (springs only, see the module docstring) [m/N, 1/N, rad/(N m)].

        Raises:
            ElastostaticError: the KKT matrix or the compliance is singular.
        """
        model, data = self.model, self.data
        _, A = self._constraints(q)
        free, nf = self.free, self.n_free
        kkt = self._kkt
        kkt[:nf, nf:] = A[:, free].T
        kkt[nf:, :nf] = A[:, free]
        # reshape: eigenpy returns a 6x1 matrix as a vector (a one-joint model)
        J = np.reshape(pin.computeFrameJacobian(model, data, q, self.chain.frame_id(frame), pin.LOCAL_WORLD_ALIGNED), (6, model.nv))[
            :, free
        ]
        rhs = np.zeros((nf + self.n_rows, 6))
        rhs[:nf] = J.T
        _, _, solution, info = _dgesv(kkt, rhs)
        if info != 0 or not np.all(np.isfinite(solution)):
            raise ElastostaticError("singular KKT system: a singular posture (the stiffness matrix loses rank)")
        response = solution[:nf]
        C = J @ response
        return 0.5 * (C + C.T)

    def cut_wrenches(self, equilibrium: Equilibrium) -> list[tuple[str, np.ndarray, np.ndarray]]:
        """Per loop: its name, the wrench the cut exerts on the second frame's body.

        Returns:
            ``(name, wrench_local, wrench_world)`` per loop: force (and, for welds,
            moment) at the second frame's origin, in its axes and in world axes [N, N m].
        """
        model, data = self.model, self.data
        pin.framesForwardKinematics(model, data, equilibrium.q)
        out = []
        for loop, rows in zip(self.chain.loops, self.loops.slices):
            local = -np.asarray(equilibrium.multipliers[rows])
            R = data.oMf[self.chain.frame_id(loop.frame2)].rotation
            world = np.concatenate([R @ local[:3], R @ local[3:]]) if local.size == 6 else R @ local
            out.append((loop.name, local, world))
        return out


def deflection_twist(before: pin.SE3, after: pin.SE3) -> np.ndarray:
    """Small displacement from ``before`` to ``after``: origin shift and rotation vector, world axes [m, rad]."""
    rotation = pin.log3(after.rotation @ before.rotation.T)
    return np.concatenate([after.translation - before.translation, rotation])
