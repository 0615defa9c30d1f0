"""The Orthoglide's elastostatic model: equilibrium under loads, internal forces, stiffness.

:class:`ElastostaticModel` owns the VJM model of a geometry (:mod:`.vjm`) and the
generic minimum-energy closure (:mod:`orthoglide_pin.closedchain.elastostatics`). Given
actuator values (paper coordinates ``rho``, m) and optional loads (a wrench at the TCP,
gravity, point forces on named frames), it returns the equilibrium: configuration, TCP
and platform orientation, elastic energy, each spring's deflection, the wrench at every
cut (the loop multipliers as forces and moments), the axial force of each actuator and
bar. :meth:`ElastostaticModel.stiffness` gives the 6x6 Cartesian stiffness of the
platform at the TCP.

Where the rigid loops close exactly and no load is applied, the equilibrium is the
rigid closure with every spring at zero; where they cannot close (assembly errors), the
mechanism closes by deforming, and the answer no longer depends on weights or cut
choices (``tests/test_elastostatics.py``).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
import pinocchio as pin

from ..closedchain.elastostatics import NO_LOAD, ElastostaticSolver, Equilibrium, FrameLoad, Loads, Spring
from ..errors import ElastostaticError
from .geometry import LEGS, Geometry
from .vjm import UNIT_FACTORS, SpringFactors, VJMModel, build_vjm, guess_indices, initial_guess, same_joints, update_vjm

#: Standard gravity [m/s^2]; the default direction is -z of the world frame.
STANDARD_GRAVITY = 9.80665


class CutWrench(NamedTuple):
    """The wrench a loop cut transmits to the body of its second frame.

    Attributes:
        name: ``"frame1~frame2"``.
        force_N: Force, world axes [N].
        moment_Nm: Moment about the second frame's origin, world axes [N m].
    """

    name: str
    force_N: np.ndarray
    moment_Nm: np.ndarray


class ElastostaticResult(NamedTuple):
    """An equilibrium of the Orthoglide.

    Attributes:
        rho: Actuator values [m].
        q: Configuration of the VJM model (read-only) [m, rad].
        tcp: TCP position, world [m].
        platform_rotation: Platform orientation (3x3, world from platform).
        platform_rotation_rad: Rotation vector of the platform, ``log3`` of its orientation [rad].
        elastic_energy_J: Energy stored in the springs [J].
        spring_deflections: Spring name -> its joint values (``tx, ty, tz`` [m],
            ``rx, ry, rz`` [rad] in the spring frame; actuators: the axial deflection [m]).
        actuator_forces_N: Per leg, the actuator spring force on its carriage along the
            actuator axis (positive in the direction of increasing rho) [N].
        bar_axial_forces_N: Bar spring name -> axial force (tension positive) [N].
        cut_wrenches: The wrench at every loop cut.
        equilibrium: The generic solver's result (multipliers, residuals, iterations).
        loads: The loads it was solved under.
    """

    rho: np.ndarray
    q: np.ndarray
    tcp: np.ndarray
    platform_rotation: np.ndarray
    platform_rotation_rad: np.ndarray
    elastic_energy_J: float
    spring_deflections: dict[str, np.ndarray]
    actuator_forces_N: np.ndarray
    bar_axial_forces_N: dict[str, float]
    cut_wrenches: tuple[CutWrench, ...]
    equilibrium: Equilibrium
    loads: Loads = NO_LOAD


class CartesianStiffness(NamedTuple):
    """Stiffness of the platform at the TCP (world axes, actuators held).

    Attributes:
        matrix: 6x6 stiffness (force, moment) per (translation, rotation) [N/m, N/rad, N m/m, N m/rad].
        compliance: Its inverse [m/N, ...].
        translational: 3x3 force-to-translation stiffness with no moment applied,
            the inverse of the translational compliance block [N/m].
        translational_eigenvalues: Its eigenvalues, ascending [N/m].
        translational_directions: Unit eigenvectors (columns) [-].
    """

    matrix: np.ndarray
    compliance: np.ndarray
    translational: np.ndarray
    translational_eigenvalues: np.ndarray
    translational_directions: np.ndarray


def make_loads(
    tcp_wrench: Sequence[float] | None = None,
    gravity: Sequence[float] | None = None,
    point_forces: Sequence[tuple[str, Sequence[float]]] = (),
) -> Loads:
    """Loads from a TCP wrench (FX, FY, FZ [N], MX, MY, MZ [N m], world), a gravity vector [m/s^2]
    and point forces ``(frame name, (fx, fy, fz) [N])``.

    Raises:
        ElastostaticError: wrong number of components or non-finite values.
    """
    frames = []
    if tcp_wrench is not None:
        frames.append(FrameLoad("tcp", _vector(tcp_wrench, 6, "the TCP wrench (FX,FY,FZ,MX,MY,MZ)")))
    for frame, force in point_forces:
        frames.append(FrameLoad(frame, np.concatenate([_vector(force, 3, f"the force on {frame}"), np.zeros(3)])))
    g = np.zeros(3) if gravity is None else _vector(gravity, 3, "gravity")
    return Loads(g, tuple(frames))


def _vector(values: Sequence[float], n: int, what: str) -> np.ndarray:
    v = np.asarray(values, dtype=float)
    if v.shape != (n,):
        raise ElastostaticError(f"{what} needs {n} components, got {v.size}")
    if not np.all(np.isfinite(v)):
        raise ElastostaticError(f"{what} must be finite, got {v.tolist()}")
    return v


class ElastostaticModel:
    """Elastostatic equilibria and stiffness of one Orthoglide.

    Args:
        geometry: The geometry (its ``stiffness`` gives the springs).
        platform_on: Where the VJM tree hangs the platform (``x``, ``y``, ``z``, ``free``).
        parallelogram_cut: Where each parallelogram loop is cut (``pa4`` or ``pa2``).
        factors: Factors on the springs (stiffness-ratio studies).
        bar_nodes: Fractions along each bar (from its carriage-side end) where a spring
            and a frame ``<leg>_bar<k>_node<j>`` sit besides the platform-side end: loads
            there (a gauge's force) bend the bar as beam theory says.
    """

    def __init__(
        self,
        geometry: Geometry,
        platform_on: str = "x",
        parallelogram_cut: str = "pa4",
        factors: SpringFactors = UNIT_FACTORS,
        bar_nodes: tuple[float, ...] = (),
    ) -> None:
        self._build(geometry, platform_on, parallelogram_cut, factors, bar_nodes)

    def _build(
        self, geometry: Geometry, platform_on: str, parallelogram_cut: str, factors: SpringFactors, bar_nodes: tuple[float, ...]
    ) -> None:
        self.geometry = geometry
        self.vjm: VJMModel = build_vjm(geometry, platform_on, parallelogram_cut, factors, bar_nodes)
        self.solver = ElastostaticSolver(self.vjm.chain, self.vjm.springs)
        self.model = self.vjm.chain.model
        self.data = self.solver.data  # one pin.Data per model (each holds nv^3 tensors)
        self._tcp = self.vjm.chain.frame_id("tcp")
        self._actuators = self.vjm.chain.actuated_q
        self._guess_indices = guess_indices(self.vjm)  # the joints do not change with the geometry

    @property
    def factors(self) -> SpringFactors:
        """The factors on the springs."""
        return self.vjm.factors

    def set_geometry(self, geometry: Geometry, factors: SpringFactors | None = None) -> None:
        """Make this the model of ``geometry`` (and of new spring ``factors``), in place.

        No model is built: :func:`~orthoglide_pin.machine.vjm.update_vjm` writes the
        placements, inertias, limits, anchors and springs into the existing Pinocchio
        model and constraints, and the new stiffness matrices go into the solver. Only
        a change between rigid and compliant short sides, which adds or removes spring
        joints, builds the model again.

        Raises:
            GeometryError: non-positive or non-finite factors (the model is unchanged).
        """
        if geometry == self.geometry and (factors is None or factors == self.vjm.factors):
            return
        if not same_joints(self.vjm, geometry):
            v = self.vjm
            self._build(geometry, v.platform_on, v.parallelogram_cut, v.factors if factors is None else factors, v.bar_nodes)
            return
        self.vjm = update_vjm(self.vjm, geometry, factors)
        self.geometry = geometry
        _write_springs(self.solver, self.vjm.springs)

    def frame_id(self, name: str) -> int:
        """Index of a frame of the VJM model (``tcp``, ``x_B``, ``y_bar1_mid``, ...)."""
        return self.vjm.chain.frame_id(name)

    def solve(self, rho: Sequence[float], loads: Loads = NO_LOAD, q0: np.ndarray | None = None, posture: str = "") -> ElastostaticResult:
        """Equilibrium at actuator values ``rho`` [m] under ``loads``.

        Args:
            rho: Actuator values (x, y, z), paper coordinates [m].
            loads: The loads (default none).
            q0: Warm start (e.g. a nearby equilibrium; its actuators are replaced);
                default: the PSS solution with the springs at zero.
            posture: Name used in error messages.

        Raises:
            ActuatorRangeError, UnreachableError: from the PSS warm start.
            ElastostaticError: singular posture, buckling or divergence (the message
                names the posture).
        """
        rho = np.asarray(rho, dtype=float)
        if rho.shape != (3,) or not np.all(np.isfinite(rho)):
            raise ElastostaticError(f"rho must be three finite actuator values, got {np.ravel(rho).tolist()}")
        if q0 is None:
            q0 = initial_guess(self.vjm, rho, self._guess_indices)
        else:
            q0 = np.array(q0, dtype=float)
            q0[self._actuators] = rho - self.geometry.L
        try:
            eq = self.solver.solve(q0, loads)
        except ElastostaticError as exc:
            where = posture or f"rho = {np.round(rho * 1e3, 6).tolist()} mm"
            raise ElastostaticError(f"{where}: {exc}") from None
        return self._result(rho, eq, loads)

    def solve_many(self, rhos: np.ndarray, loads: Loads = NO_LOAD, q0s: np.ndarray | None = None) -> list[ElastostaticResult]:
        """:meth:`solve` at each row of ``rhos`` (N x 3) [m], the Newton iterations side by side
        (:meth:`~orthoglide_pin.closedchain.elastostatics.ElastostaticSolver.solve_many`).

        Args:
            rhos: Actuator values, N x 3, paper coordinates [m].
            loads: The loads (the same for every row).
            q0s: Warm starts (N x nq, e.g. nearby equilibria; their actuators are
                replaced); default: the PSS solutions with the springs at zero.

        Raises:
            ActuatorRangeError, UnreachableError, ElastostaticError: as :meth:`solve`, for
                the first row that fails (its actuator values in the message).
        """
        rhos = np.atleast_2d(np.asarray(rhos, dtype=float))
        if rhos.ndim != 2 or rhos.shape[1] != 3 or not np.all(np.isfinite(rhos)):
            raise ElastostaticError(f"rhos must be N x 3 finite actuator values, got shape {rhos.shape}")
        if q0s is None:
            starts = np.array([initial_guess(self.vjm, rho, self._guess_indices) for rho in rhos]).reshape(len(rhos), -1)
        else:
            starts = np.array(q0s, dtype=float)
            if starts.shape != (len(rhos), self.model.nq):
                raise ElastostaticError(f"q0s must be {len(rhos)} x {self.model.nq}, got shape {starts.shape}")
            starts[:, self._actuators] = rhos - self.geometry.L
        try:
            equilibria = self.solver.solve_many(starts, loads)
        except ElastostaticError:  # the failing row, named: one at a time
            equilibria = [self.solve(rho, loads, q0).equilibrium for rho, q0 in zip(rhos, starts)]
        return [self._result(rho, eq, loads) for rho, eq in zip(rhos, equilibria)]

    def _result(self, rho: np.ndarray, eq: Equilibrium, loads: Loads = NO_LOAD) -> ElastostaticResult:
        model, data = self.model, self.data
        pin.framesForwardKinematics(model, data, eq.q)
        placement = data.oMf[self._tcp]
        deflections, bar_forces = {}, {}
        actuator_forces = np.zeros(3)
        for spring in self.vjm.springs:
            theta = np.array(eq.q[spring.v])
            deflections[spring.name] = theta
            wrench = spring.stiffness @ theta
            if spring.name.endswith("_actuator_spring"):
                actuator_forces[LEGS.index(spring.name[0])] = -float(wrench[0])
            elif "_bar" in spring.name:
                bar_forces[spring.name] = float(wrench[0])
        cuts = tuple(CutWrench(name, world[:3], world[3:]) for name, _, world in self.solver.cut_wrenches(eq))
        rotation = placement.rotation.copy()
        return ElastostaticResult(
            rho,
            eq.q,
            placement.translation.copy(),
            rotation,
            pin.log3(rotation),
            eq.elastic_energy_J,
            deflections,
            actuator_forces,
            bar_forces,
            cuts,
            eq,
            loads,
        )

    def stiffness(self, result: ElastostaticResult) -> CartesianStiffness:
        """Cartesian stiffness of the platform at the TCP, at an equilibrium.

        The tangent stiffness: the springs plus the geometric stiffness of the preload
        (the equilibrium's multipliers) and of the loads it was solved under. A dead
        moment in world axes is not conservative: the tangent stiffness is then not
        quite symmetric (3e-5 relative for 1-2 N m at the TCP); ``matrix`` is its
        symmetric part.

        Raises:
            ElastostaticError: the posture is singular (the compliance loses rank).
        """
        C = self.solver.compliance(np.asarray(result.q), "tcp", result.equilibrium.multipliers, result.loads)
        eigenvalues = np.linalg.eigvalsh(C)
        if eigenvalues[0] <= 1e-12 * eigenvalues[-1]:
            raise ElastostaticError("singular compliance: the posture is singular")
        K = np.linalg.inv(C)
        K = 0.5 * (K + K.T)
        Kt = np.linalg.inv(C[:3, :3])
        Kt = 0.5 * (Kt + Kt.T)
        values, vectors = np.linalg.eigh(Kt)
        if values[0] <= 0.0:
            raise ElastostaticError("the translational stiffness is not positive definite: a singular posture")
        return CartesianStiffness(K, C, Kt, values, vectors)


def _write_springs(solver: ElastostaticSolver, springs: Sequence[Spring]) -> None:
    """Put new stiffness matrices of the same spring joints into a solver, as its constructor does.

    The generic solver assembles ``K`` once in its constructor; building a new solver
    would also create three ``pin.Data`` (most of its cost). ``tests/test_vjm_update.py``
    compares every attribute of the updated solver with a freshly constructed one.
    """
    if [s.name for s in springs] != [s.name for s in solver.springs] or any(
        not np.array_equal(a.v, b.v) for a, b in zip(springs, solver.springs)
    ):
        raise ElastostaticError("new springs must act on the same joints as the old ones")
    if all(np.array_equal(a.stiffness, b.stiffness) for a, b in zip(springs, solver.springs)):
        return  # most geometric parameters leave the springs as they are: nothing to assemble (1.8 ms)
    solver.set_springs(springs)
