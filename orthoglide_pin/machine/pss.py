"""The simplified PSS model of the paper (eqs. 2-9), vectorised over postures.

Each leg is a rigid link of length ``L_i`` between a point on its actuator axis and the
TCP. With ``a_i = rho_i + drho_i`` (the true carriage coordinate) eq. (2) reads

.. math::

    (p_i - a_i)^2 + p_j^2 + p_k^2 = L_i^2 .

Arrays of postures have shape ``(N, 3)``; a single posture may be given as ``(3,)``.
All values are SI (m).

Where this module departs from the printed reference (each checked numerically in
``tests/test_pss.py``):

* eq. (4): the auxiliary variable is ``t = |p|^2 / 2``, and the prototype's assembly
  mode is the root ``t = (-B - sqrt(B^2 - 4AC)) / 2A``; the printed ``+`` root gives, at
  the Zero posture, ``t = 2L^2/3`` (the other assembly mode) instead of ``t = 0``.
  The sums in ``A`` run over unordered pairs.
* eq. (5): the Jacobians use ``rho_i + drho_i`` where the printed formula has
  ``rho_i``; the two agree for zero offsets, where the paper evaluates them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import ActuatorRangeError, UnreachableError
from .geometry import Geometry

#: Smallest accepted |det| of the eq. (5) matrix, relative to L^3 (singularity guard).
SINGULARITY_TOLERANCE = 1e-9


@dataclass(frozen=True)
class PSSModel:
    """Six-parameter simplified model.

    Attributes:
        leg_lengths: (L_x, L_y, L_z) [m].
        drho: Encoder offsets (x, y, z) [m].
        L: Nominal leg length [m] (zero of the actuator limits).
        rho_min: Lower actuator limit relative to Zero [m].
        rho_max: Upper actuator limit relative to Zero [m].
    """

    leg_lengths: tuple[float, float, float]
    drho: tuple[float, float, float]
    L: float
    rho_min: float
    rho_max: float

    @classmethod
    def from_geometry(cls, geometry: Geometry) -> PSSModel:
        """The PSS model with the six parameters of ``geometry`` (others ignored)."""
        lengths = tuple(geometry.leg_length(i) for i in range(3))
        return cls(lengths, geometry.drho, geometry.L, geometry.rho_min, geometry.rho_max)  # type: ignore[arg-type]

    def check_actuators(self, rho: np.ndarray) -> np.ndarray:
        """Return ``rho`` as float array; raise if non-finite or outside the limits.

        Raises:
            ActuatorRangeError: naming the offending values (in mm).
        """
        rho = np.asarray(rho, dtype=float)
        lo, hi = self.L + self.rho_min - 1e-12, self.L + self.rho_max + 1e-12
        if rho.ndim == 1:  # one posture (the closure solver's case): plain floats are faster
            values = rho.tolist()
            if all(lo <= v <= hi for v in values):  # False for NaN too
                return rho
        if not np.all(np.isfinite(rho)):
            raise ActuatorRangeError(f"actuator values must be finite, got {rho.tolist()} m", rho)
        bad = (rho < lo) | (rho > hi)
        if np.any(bad):
            rows, flags = np.atleast_2d(rho), np.atleast_2d(bad)
            k = int(np.flatnonzero(flags.any(axis=-1))[0])
            raise ActuatorRangeError(
                f"{'; '.join(self._out_of_range(rows[k], flags[k]))} "
                f"(outside the limits [{(self.L + self.rho_min) * 1e3:.3f}, {(self.L + self.rho_max) * 1e3:.3f}] mm = "
                f"L {self.rho_min * 1e3:+.1f} / {self.rho_max * 1e3:+.1f} mm"
                f"{'' if rows.shape[0] == 1 else f'; posture {k + 1} of {rows.shape[0]}'})",
                rho,
            )
        return rho

    def _out_of_range(self, rho: np.ndarray, bad: np.ndarray) -> list[str]:
        """One phrase per actuator value outside the limits, with the excess (mm)."""
        lo, hi = self.L + self.rho_min, self.L + self.rho_max
        out = []
        for leg, value, flagged in zip("xyz", rho.tolist(), bad.tolist()):
            if flagged:
                side, limit = ("above the upper", hi) if value > hi else ("below the lower", lo)
                out.append(f"rho_{leg} = {value * 1e3:.6f} mm is {side} limit {limit * 1e3:.6f} mm by {abs(value - limit) * 1e3:.3g} mm")
        return out

    def inverse_kinematics(self, p: np.ndarray, signs=(1, 1, 1), check_limits: bool = True) -> np.ndarray:
        """Eq. (3): actuator values ``rho`` for TCP positions ``p``.

        Args:
            p: TCP positions, shape (N, 3) or (3,) [m].
            signs: Configuration indices s_i (the prototype uses +1, +1, +1).
            check_limits: Raise if a result lies outside the actuator limits.

        Returns:
            Actuator values, same shape as ``p`` [m].

        Raises:
            UnreachableError: a leg cannot reach ``p`` (negative square root).
        """
        p = _as_points(p, "p")
        L2 = np.square(self.leg_lengths)
        total = np.sum(p * p, axis=-1, keepdims=True)
        radicand = L2 - (total - p * p)
        if np.any(radicand < 0.0):
            raise UnreachableError(f"TCP position(s) out of reach of a leg: {_first_bad(p, radicand < 0.0)} mm")
        rho = p + np.asarray(signs, dtype=float) * np.sqrt(radicand) - np.asarray(self.drho)
        if check_limits:
            self.check_actuators(rho)
        return rho

    def direct_kinematics(self, rho: np.ndarray, check_limits: bool = True) -> np.ndarray:
        """Eq. (4): TCP positions for actuator values, in the prototype's assembly mode.

        Args:
            rho: Actuator values, shape (N, 3) or (3,) [m].
            check_limits: Raise if ``rho`` lies outside the actuator limits.

        Returns:
            TCP positions, same shape as ``rho`` [m].

        Raises:
            ActuatorRangeError: non-finite or out-of-range actuator values.
            UnreachableError: no assembly (negative discriminant) or a zero carriage
                coordinate.
        """
        rho = _as_points(rho, "rho", check_finite=False)
        if check_limits:
            self.check_actuators(rho)
        elif not np.all(np.isfinite(rho)):
            raise ActuatorRangeError(f"actuator values must be finite, got {rho.tolist()} m", rho)
        if rho.ndim == 1:
            a = [v + d for v, d in zip(rho.tolist(), self.drho)]
            if min(abs(v) for v in a) < 1e-12:
                raise UnreachableError("a carriage coordinate rho_i + drho_i is zero: eq. (4) is singular there")
            return np.array(self._direct_kinematics_one(*a))
        a = rho + np.asarray(self.drho)
        if np.any(np.abs(a) < 1e-12):
            raise UnreachableError("a carriage coordinate rho_i + drho_i is zero: eq. (4) is singular there")
        A, B, C, disc = self._quadratic(a)
        if np.any(disc < 0.0):
            bad = disc < 0.0  # (one posture returned above: rho holds N postures here)
            where = f"posture {int(np.flatnonzero(bad)[0]) + 1} of {len(rho)}; {int(bad.sum())} unassembled"
            raise UnreachableError(f"actuator values with no assembly: {_first_bad(rho, bad)} mm ({where})")
        # Stable form of the (-B - sqrt(disc)) / 2A root: t = 2C / (-B + sqrt(disc)).
        sq = np.sqrt(disc)
        t = np.where(B < 0.0, 2.0 * C / (-B + sq), (-B - sq) / (2.0 * A))
        return a / 2.0 + (t[..., None] - np.square(self.leg_lengths) / 2.0) / a

    def _quadratic(self, a: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Coefficients A, B, C of eq. (4)'s quadratic in t at carriage coordinates ``a``, and its discriminant."""
        L2 = np.square(self.leg_lengths)
        a2 = a * a
        pair = np.stack([a2[..., 1] * a2[..., 2], a2[..., 2] * a2[..., 0], a2[..., 0] * a2[..., 1]], axis=-1)
        prod = a2[..., 0] * a2[..., 1] * a2[..., 2]
        A = pair.sum(axis=-1)
        B = prod - np.sum(L2 * pair, axis=-1)
        C = prod * (a2.sum(axis=-1) / 4.0 - L2.sum() / 2.0) + np.sum(L2 * L2 * pair, axis=-1) / 4.0
        return A, B, C, B * B - 4.0 * A * C

    def assembly_modes(self, rho: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The two TCP positions of eq. (4) at one posture: the prototype's mode, then the other.

        The roots of the quadratic in ``t`` add up to ``-B / A``: the other mode's ``t``
        is ``-B / A - t`` (at Zero its TCP is ``(2L/3, 2L/3, 2L/3)``).

        Args:
            rho: Actuator values (3,) [m] (limits not checked).

        Raises:
            UnreachableError: no assembly at ``rho``.
        """
        ours = self.direct_kinematics(rho, check_limits=False)
        a = np.asarray(rho, dtype=float) + np.asarray(self.drho)
        A, B, _, _ = self._quadratic(a)
        t_other = float(-B / A) - float(ours @ ours) / 2.0
        return ours, a / 2.0 + (t_other - np.square(self.leg_lengths) / 2.0) / a

    def assembles(self, rho: np.ndarray) -> np.ndarray:
        """Whether the mechanism assembles at each posture (eq. 4 has a real root).

        Args:
            rho: Actuator values, shape (N, 3) or (3,) [m] (limits not checked).

        Returns:
            Booleans, shape (N,) or (): False where the discriminant is negative, a
            carriage coordinate is zero, or a value is not finite.
        """
        rho = _as_points(rho, "rho", check_finite=False)
        a = rho + np.asarray(self.drho)
        finite = np.all(np.isfinite(a), axis=-1)
        a = np.where(finite[..., None], a, 1.0)
        with np.errstate(invalid="ignore", over="ignore"):
            disc = self._quadratic(a)[3]
        return finite & (disc >= 0.0) & np.all(np.abs(a) >= 1e-12, axis=-1)

    def _direct_kinematics_one(self, ax: float, ay: float, az: float) -> tuple[float, float, float]:
        # The same computation as the vectorised path, on Python floats: a single
        # posture (the closure solver's warm start) costs microseconds instead of tens.
        Lx2, Ly2, Lz2 = (v * v for v in self.leg_lengths)
        x2, y2, z2 = ax * ax, ay * ay, az * az
        pyz, pzx, pxy = y2 * z2, z2 * x2, x2 * y2
        prod = x2 * y2 * z2
        A = pyz + pzx + pxy
        B = prod - (Lx2 * pyz + Ly2 * pzx + Lz2 * pxy)
        C = prod * ((x2 + y2 + z2) / 4.0 - (Lx2 + Ly2 + Lz2) / 2.0) + (Lx2 * Lx2 * pyz + Ly2 * Ly2 * pzx + Lz2 * Lz2 * pxy) / 4.0
        disc = B * B - 4.0 * A * C
        if disc < 0.0:
            raise UnreachableError(f"actuator values with no assembly: {[round(v * 1e3, 6) for v in (ax, ay, az)]} mm (with offsets)")
        sq = math.sqrt(disc)
        t = 2.0 * C / (-B + sq) if B < 0.0 else (-B - sq) / (2.0 * A)
        return tuple(a / 2.0 + (t - L2 / 2.0) / a for a, L2 in ((ax, Lx2), (ay, Ly2), (az, Lz2)))  # type: ignore[return-value]

    def jacobians(self, p: np.ndarray, rho: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Eq. (5): ``dp/d(drho)`` and ``dp/dL`` at consistent (p, rho).

        Args:
            p: TCP positions, shape (N, 3) or (3,) [m].
            rho: Matching actuator values, same shape [m].

        Returns:
            (J_rho, J_L), each of shape (N, 3, 3) or (3, 3) [m/m].

        Raises:
            UnreachableError: at a singular posture (a leg orthogonal to its axis, ...).
        """
        p = _as_points(p, "p")
        rho = _as_points(rho, "rho")
        a = rho + np.asarray(self.drho)
        M = np.repeat(p[..., None, :], 3, axis=-2)
        diag = p - a
        idx = np.arange(3)
        M[..., idx, idx] = diag
        det = np.linalg.det(M)
        if np.any(np.abs(det) < SINGULARITY_TOLERANCE * self.L**3):
            raise UnreachableError("singular posture: the eq. (5) matrix is not invertible")
        J_rho = np.linalg.solve(M, _diag(diag))
        J_L = np.linalg.solve(M, _diag(np.broadcast_to(np.asarray(self.leg_lengths), diag.shape)))
        return J_rho, J_L


def _diag(v: np.ndarray) -> np.ndarray:
    out = np.zeros(v.shape + (3,))
    idx = np.arange(3)
    out[..., idx, idx] = v
    return out


def _as_points(x, name: str, check_finite: bool = True) -> np.ndarray:
    x = np.asarray(x, dtype=float)
    if x.shape[-1:] != (3,) or x.ndim > 2:
        raise ValueError(f"{name} must have shape (3,) or (N, 3), got {x.shape}")
    if check_finite and not np.all(np.isfinite(x)):
        raise UnreachableError(f"{name} must be finite, got {x.tolist()}")
    return x


def _first_bad(x: np.ndarray, bad: np.ndarray) -> list[float]:
    """The first row of ``x`` (one posture, or N x 3) flagged by ``bad``, in mm.

    ``bad`` is one flag per posture (shape (N,) or ()) or one per coordinate (like ``x``).
    """
    rows = np.atleast_2d(x)
    flags = np.asarray(bad, dtype=bool)
    if flags.shape == np.shape(x):  # one flag per coordinate
        flags = np.atleast_2d(flags).any(axis=-1)
    flags = np.atleast_1d(flags)
    return np.round(rows[int(np.flatnonzero(flags)[0])] * 1e3, 6).tolist()
