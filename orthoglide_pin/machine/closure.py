"""The Orthoglide's closure solver: the generic solver plus the PSS warm start.

:class:`~orthoglide_pin.closedchain.closure.LoopClosureSolver` does the Gauss-Newton
closure of any chain (over-constrained included); this layer turns actuator values in
the paper's coordinates into a configuration, warm-started from the PSS solution so that
it stays on the prototype's assembly mode, and checks the actuator range.

Residual rows are metres: the rotational rows of the platform welds are multiplied by
``angle_weight`` (default: the parallelogram width ``d``), so a misalignment is
counted as the displacement it causes across a short side.

When the geometry breaks the paper's assumptions the loops may not close exactly;
the solver then stops at the least-squares closure (zero gradient) and says so in the
result (``exact`` is False), or raises when ``strict``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import pinocchio as pin

from ..closedchain.closure import EXACT_TOLERANCE, STEP_TOLERANCE, ClosureResult, LoopClosureSolver
from ..errors import ActuatorRangeError, ClosureError
from .geometry import Geometry
from .model import OrthoglideModel
from .pss import PSSModel

#: Largest joint motion from the PSS warm start [rad or m] after which the solver checks the
#: assembly mode again (the errors of interest move the joints by milliradians; the other
#: mode is tenths of a radian away).
WARM_START_RADIUS = 0.02


class AssemblyModeError(ClosureError):
    """A closure that converged to another assembly mode than the prototype's."""


class ClosureSolver(LoopClosureSolver):
    """Solves the loop closures of an :class:`OrthoglideModel` at actuator values.

    Args:
        omodel: The closed-chain model.
        tolerance: Residual norm that counts as closed [m].
        max_iterations: Iteration cap; reaching it without convergence raises.
        angle_weight: Length that turns weld rotation errors into metres [m]
            (default: the parallelogram width ``d``, 0.08 m without a geometry).
    """

    def __init__(
        self,
        omodel: OrthoglideModel,
        tolerance: float = EXACT_TOLERANCE,
        max_iterations: int = 50,
        angle_weight: float | None = None,
    ) -> None:
        geometry = omodel.geometry
        weight = angle_weight if angle_weight is not None else (geometry.d if geometry else 0.08)
        super().__init__(omodel.chain, tolerance, max_iterations, weight)
        self.omodel = omodel
        self._given_angle_weight = angle_weight
        self._guess = pin.neutral(self.model)  # zeros, and an identity free-flyer root
        self._leg_base = [int(k) for k in omodel.actuated]
        self._tcp_frame = omodel.frame_id("tcp") if omodel.geometry is not None else None
        self.geometry_changed()

    def geometry_changed(self) -> None:
        """Re-read the model's geometry: PSS warm start, angle weight and row weights.

        Call after the model's geometry changed in place (see
        :class:`~orthoglide_pin.machine.machine.Machine`); the constraint models must
        already hold the new placements.
        """
        geometry = self.omodel.geometry
        given = self._given_angle_weight
        self.set_angle_weight(given if given is not None else (geometry.d if geometry else 0.08))
        self.pss = PSSModel.from_geometry(geometry) if geometry is not None else None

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
            theta, phi = leg_angles(p, float(rho[i]) + geometry.drho[i], i)
            base = self._leg_base[i]
            # Joint order of one leg in the tree: actuator, carriage revolute, pa1, pa2,
            # platform revolute, pa3 (depth-first order of the URDF).
            q[base : base + 6] = (float(rho[i]) - geometry.L, theta, phi, -phi, -theta, phi)
        q = q.copy()
        return q

    def initial_guesses(self, rhos: np.ndarray) -> np.ndarray:
        """:meth:`initial_guess` at each row of ``rhos`` (N x 3) [m], in one vectorised step (N x nq).

        The formulas of :func:`leg_angles` on arrays: the PSS solution of every row at once
        (a Python :meth:`initial_guess` per row costs tens of microseconds, as much as the
        closure of a posture where the loops close). It stays a twin of the scalar
        formulas: through numpy one row costs five times :meth:`initial_guess` (96 against
        19 us here), and :meth:`solve` takes one row at a time.

        Raises:
            UnreachableError: a row has no assembly.
        """
        if self.pss is None:
            raise ClosureError("a warm start needs the geometry (or pass q0)", math.nan, self.tolerance)
        geometry: Geometry = self.omodel.geometry  # type: ignore[assignment]
        rhos = _rows_of_three(rhos)
        p = self.pss.direct_kinematics(rhos, check_limits=False)
        q = np.tile(self._guess, (len(rhos), 1))
        for i in range(3):
            a = rhos[:, i] + geometry.drho[i]
            vx, va, vb = p[:, i] - a, p[:, (i + 1) % 3], p[:, (i + 2) % 3]
            phi = np.arcsin(np.clip(vb / np.sqrt(vx * vx + va * va + vb * vb), -1.0, 1.0))
            theta = np.arctan2(-va, -vx)
            base = self._leg_base[i]
            q[:, base : base + 6] = np.column_stack((rhos[:, i] - geometry.L, theta, phi, -phi, -theta, phi))
        return q

    # ---- solve ---------------------------------------------------------------
    def solve(
        self,
        rho: np.ndarray,
        q0: np.ndarray | None = None,
        strict: bool = False,
        allow_out_of_range: bool = False,
        guess: np.ndarray | None = None,
    ) -> ClosureResult:
        """Close all loops for actuator values ``rho`` (paper coordinates, m).

        Args:
            rho: Actuator values (x, y, z) [m]; the actuator joints are set to rho - L.
            q0: Warm start (full configuration); default: from the PSS solution.
            strict: Raise :class:`ClosureError` unless the closure is exact.
            allow_out_of_range: Accept actuator values outside the limits.
            guess: The PSS warm start of ``rho`` (:meth:`initial_guess`), if the caller
                has it already (:meth:`initial_guesses` of many postures); the start when
                ``q0`` is None. With ``q0`` and ``guess`` both given, the assembly mode is
                checked only if the closure ends farther than :data:`WARM_START_RADIUS`
                from ``guess``.

        For a model without geometry (loaded from files), ``rho`` is written to the
        actuated joints as is.

        Raises:
            ActuatorRangeError: non-finite values, or values outside the limits.
            UnreachableError: values with no assembly (from the PSS warm start).
            ClosureError: no convergence within the iteration cap, or (strict) an
                inexact least-squares closure; carries the residual.
            AssemblyModeError: the closure (from ``q0``) is in another assembly mode
                than the prototype's.
        """
        rho = checked_actuators(rho, None if allow_out_of_range else self.pss)
        if q0 is None and guess is None:
            guess = self.initial_guess(rho)
        q = np.array(guess if q0 is None else q0, dtype=float)
        q[self.omodel.actuated] = rho - self.omodel.geometry.L if self.omodel.geometry is not None else rho
        start = q if guess is None else guess
        result = self.solve_configuration(q, strict=strict)
        # From the PSS warm start (the prototype's mode by construction), a closure that
        # stayed within WARM_START_RADIUS of it cannot be the other mode, hundreds of mm away:
        # the check is needed only after a start of unknown mode or a long way from the warm start.
        moved = float(np.max(np.abs(result.q - start)))
        if self.pss is not None and ((q0 is not None and guess is None) or moved > WARM_START_RADIUS):
            self._check_assembly_mode(rho, result)
        return result

    def solve_many(
        self, rhos: np.ndarray, q0s: np.ndarray | None = None, strict: bool = False, allow_out_of_range: bool = False
    ) -> list[ClosureResult]:
        """:meth:`solve` at each row of ``rhos`` (N x 3) [m], all rows at once.

        The PSS warm starts of all rows in one vectorised step, and the closures side by
        side (:meth:`~orthoglide_pin.closedchain.closure.LoopClosureSolver.close_many`).

        Args:
            rhos: Actuator values, N x 3 [m].
            q0s: Warm starts (N x nq, e.g. the closures of a nearby geometry; NaN rows: the
                PSS warm start); default: the PSS warm starts. Either way a closure that
                ends farther than :data:`WARM_START_RADIUS` from its PSS warm start has its
                assembly mode checked.
            strict: As in :meth:`solve`.
            allow_out_of_range: As in :meth:`solve`: accept actuator values outside the
                limits (non-finite ones still raise).

        Raises:
            As :meth:`solve`: the range errors of all rows first, then the closures'.
        """
        rhos = _rows_of_three(rhos)
        if self.pss is None:  # no geometry: no warm start to vectorise
            starts = [None] * len(rhos) if q0s is None else q0s
            return [self.solve(rho, q0, strict=strict, allow_out_of_range=allow_out_of_range) for rho, q0 in zip(rhos, starts)]
        if not allow_out_of_range:
            self.pss.check_actuators(rhos)  # all rows at once: non-finite or out of range
        elif not np.all(np.isfinite(rhos)):
            bad = rhos[~np.all(np.isfinite(rhos), axis=1)][0]
            raise ActuatorRangeError(f"actuator values must be finite, got {bad.tolist()} m", bad)
        guesses = self.initial_guesses(rhos)
        starts = guesses.copy()
        if q0s is not None:
            given = np.all(np.isfinite(q0s), axis=1)
            starts[given] = np.asarray(q0s, dtype=float)[given]
            starts[:, self.omodel.actuated] = rhos - self.omodel.geometry.L
        results = self.close_many(starts, strict=strict)
        # as in solve(): within WARM_START_RADIUS of the PSS start, the prototype's mode (all
        # rows' distances in one step)
        moved = np.max(np.abs(np.array([result.q for result in results]) - guesses), axis=1) if results else np.zeros(0)
        for k in np.flatnonzero(moved > WARM_START_RADIUS).tolist():
            self._check_assembly_mode(rhos[k], results[k])
        return results

    def _check_assembly_mode(self, rho: np.ndarray, result: ClosureResult) -> None:
        """Raise :class:`AssemblyModeError` if the closure is nearer the PSS model's other mode."""
        pin.forwardKinematics(self.model, self.data, result.q)
        tcp = pin.updateFramePlacement(self.model, self.data, self._tcp_frame).translation
        check_assembly_mode(self.pss, rho, tcp, "the closure", result.residual_m, self.tolerance)

    def solve_configuration(self, q0: np.ndarray, strict: bool = False) -> ClosureResult:
        """Close all loops, keeping the actuated joints of ``q0`` and moving the others.

        The generic entry point (:meth:`LoopClosureSolver.close`): ``q0`` holds the
        actuated joint values and the warm start of the passive ones.

        Raises:
            ClosureError: no convergence within the iteration cap, or (strict) an
                inexact least-squares closure; carries the residual.
        """
        return self.close(q0, strict=strict)


def leg_angles(p: Sequence[float], a: float, i: int) -> tuple[float, float]:
    """Leg ``i``'s angles ``(theta, phi)`` [rad] at the PSS solution: TCP ``p`` [m], carriage coordinate ``a`` [m].

    The leg's midline direction from B_i to C_i, ``p - a e_i`` in the leg frame
    ``(x, a, b)`` = world ``(i, i+1, i+2)``, is ``Rz(theta) Ry(phi) (-x)``. The warm start of
    the rigid closure (:meth:`ClosureSolver.initial_guess`) and of the VJM model
    (:func:`orthoglide_pin.machine.vjm.initial_guess`) both take their leg angles from here;
    :meth:`ClosureSolver.initial_guesses` is the array twin.
    """
    vx, va, vb = p[i] - a, p[(i + 1) % 3], p[(i + 2) % 3]
    phi = math.asin(max(-1.0, min(1.0, vb / math.sqrt(vx * vx + va * va + vb * vb))))
    return math.atan2(-va, -vx), phi


def _rows_of_three(rhos: np.ndarray) -> np.ndarray:
    """``rhos`` as an N x 3 float array (one row for a single posture), or a clear error."""
    rhos = np.asarray(rhos, dtype=float)
    rhos = rhos[None, :] if rhos.ndim == 1 else rhos
    if rhos.ndim != 2 or rhos.shape[1] != 3:
        raise ValueError(f"rhos must have shape (N, 3), got {np.shape(rhos)}")
    return rhos


def checked_actuators(rho: np.ndarray, pss: PSSModel | None) -> np.ndarray:
    """``rho`` as three finite floats [m], inside ``pss``'s actuator limits unless ``pss`` is None.

    Raises:
        ValueError: not three values.
        ActuatorRangeError: non-finite values, or values outside the limits.
    """
    rho = np.asarray(rho, dtype=float)
    if rho.shape != (3,):
        raise ValueError(f"rho must have shape (3,), got {rho.shape}")
    if not np.all(np.isfinite(rho)):
        raise ActuatorRangeError(f"actuator values must be finite, got {rho.tolist()} m", rho)
    if pss is not None:
        pss.check_actuators(rho)
    return rho


def check_assembly_mode(pss: PSSModel, rho: np.ndarray, tcp: np.ndarray, what: str, residual_m: float, tolerance: float) -> None:
    """Raise :class:`AssemblyModeError` if ``tcp`` [m] is nearer the PSS model's other mode at ``rho``.

    The error parameters move the TCP by millimetres; the other assembly mode is hundreds
    of millimetres away, so the nearer of the two PSS roots tells the mode.
    """
    ours, other = pss.assembly_modes(rho)
    to_ours, to_other = float(np.linalg.norm(tcp - ours)), float(np.linalg.norm(tcp - other))
    if to_other < to_ours:
        raise AssemblyModeError(
            f"{what} converged to the other assembly mode (TCP {to_ours * 1e3:.3g} mm from the prototype's mode, "
            f"{to_other * 1e3:.3g} mm from the other): start nearer, or leave out q0 for the PSS warm start",
            residual_m,
            tolerance,
        )


__all__ = ["EXACT_TOLERANCE", "STEP_TOLERANCE", "AssemblyModeError", "ClosureResult", "ClosureSolver", "leg_angles"]
