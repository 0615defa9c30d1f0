"""The PSS model's readings for many machines at once (stacked numpy over machines).

:func:`pss_readings_batch` evaluates the observations of a gauge design, and optionally
their Jacobian with respect to the six parameters, for ``N`` parameter vectors in one
pass: the same equations as :mod:`orthoglide_pin.machine.pss` (eqs. 4 and 5) and
:func:`~orthoglide_pin.machine.gauges.pss_readings`, with a leading machine axis instead
of a Python loop (``tests/test_batch.py`` checks them against the one-machine path).

A parameter vector is ``(drho_x, drho_y, drho_z, dL_x, dL_y, dL_z)`` [m], absolute (the
leg lengths are ``L + dL_i``); the base geometry gives ``L`` and the actuator limits, and
its nominal geometry commands the postures, as in the experiment.
"""

from __future__ import annotations

import numpy as np

from ..errors import GeometryError, UnreachableError
from .gauges import ZERO, ExperimentDesign, posture_tcp
from .geometry import Geometry
from .pss import SINGULARITY_TOLERANCE, PSSModel


def check_six_parameters(theta: np.ndarray) -> np.ndarray:
    """``theta`` as an (N, 6) float array of finite values, or a clear error."""
    theta = np.asarray(theta, dtype=float)
    if theta.ndim != 2 or theta.shape[1] != 6:
        raise GeometryError(f"six-parameter vectors must have shape (N, 6), got {theta.shape}")
    if not np.all(np.isfinite(theta)):
        rows = np.flatnonzero(~np.all(np.isfinite(theta), axis=1))
        raise GeometryError(f"non-finite six-parameter vector(s) at row(s) {', '.join(map(str, rows[:5]))}")
    return theta


def _direct_kinematics(a: np.ndarray, L2: np.ndarray) -> np.ndarray:
    # eq. (4) with the stable root, as PSSModel.direct_kinematics; a: (N, P, 3), L2: (N, 1, 3).
    a2 = a * a
    pair = np.stack([a2[..., 1] * a2[..., 2], a2[..., 2] * a2[..., 0], a2[..., 0] * a2[..., 1]], axis=-1)
    prod = a2[..., 0] * a2[..., 1] * a2[..., 2]
    A = pair.sum(axis=-1)
    B = prod - np.sum(L2 * pair, axis=-1)
    C = prod * (a2.sum(axis=-1) / 4.0 - L2.sum(axis=-1) / 2.0) + np.sum(L2 * L2 * pair, axis=-1) / 4.0
    disc = B * B - 4.0 * A * C
    if np.any(disc < 0.0):
        machine = int(np.flatnonzero(np.any(disc < 0.0, axis=1))[0])
        raise UnreachableError(f"machine {machine} of the batch has a posture with no assembly")
    sq = np.sqrt(disc)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(B < 0.0, 2.0 * C / (-B + sq), (-B - sq) / (2.0 * A))
    return a / 2.0 + (t[..., None] - L2 / 2.0) / a


def _jacobians(p: np.ndarray, a: np.ndarray, lengths: np.ndarray, L: float) -> np.ndarray:
    # eq. (5): dp/d(drho, dL), (N, P, 3, 6).
    M = np.repeat(p[..., None, :], 3, axis=-2)
    idx = np.arange(3)
    diag = p - a
    M[..., idx, idx] = diag
    if np.any(np.abs(np.linalg.det(M)) < SINGULARITY_TOLERANCE * L**3):
        raise UnreachableError("singular posture in the batch: the eq. (5) matrix is not invertible")
    rhs = np.zeros(p.shape[:-1] + (3, 6))
    rhs[..., idx, idx] = diag
    rhs[..., idx, 3 + idx] = np.broadcast_to(lengths[:, None, :], diag.shape)
    return np.linalg.solve(M, rhs)


def pss_readings_batch(
    theta: np.ndarray, base: Geometry, design: ExperimentDesign, with_jacobian: bool = False
) -> np.ndarray | tuple[np.ndarray, np.ndarray]:
    """Observations of ``design`` by the PSS models of ``N`` machines.

    Args:
        theta: Six-parameter vectors (N, 6), absolute [m].
        base: Geometry giving ``L`` and the limits (its nominal geometry commands).
        design: The gauge design.
        with_jacobian: Also return d(observations)/d(theta).

    Returns:
        Observations (N, m) [m]; with ``with_jacobian``, also the Jacobian (N, m, 6) [m/m].

    Raises:
        GeometryError: ``theta`` of the wrong shape or non-finite.
        UnreachableError: a machine with no assembly or a singular posture.
    """
    theta = check_six_parameters(theta)
    n = theta.shape[0]
    keys = design.postures
    index = {key: k for k, key in enumerate(keys)}
    nominal = PSSModel.from_geometry(base.nominal())
    rho = nominal.inverse_kinematics(np.array([posture_tcp(key) for key in keys]))  # (P, 3)
    drho, lengths = theta[:, :3], base.L + theta[:, 3:]
    a = rho[None, :, :] + drho[:, None, :]  # carriage coordinates (N, P, 3)
    if np.any(np.abs(a) < 1e-12):
        raise UnreachableError("a carriage coordinate rho_i + drho_i is zero: eq. (4) is singular there")
    p = _direct_kinematics(a, (lengths * lengths)[:, None, :])
    dp = _jacobians(p, a, lengths, base.L) if with_jacobian else None
    values = np.empty((n, len(design.crossings)))
    rows = np.empty((n, len(design.crossings), 6)) if with_jacobian else None
    zero = index[ZERO]
    for c_index, c in enumerate(design.crossings):
        k, leg, d, f = index[c.tcp], c.leg, c.direction, c.fraction
        # Midline of the PSS leg: carriage point B = a_leg e_leg, TCP C = p (see gauges.pss_midlines).
        B0_a, C0 = a[:, zero, leg], p[:, zero]
        B_a, C = a[:, k, leg], p[:, k]
        g_a = B0_a + f * (C0[:, leg] - B0_a)
        span = C[:, leg] - B_a
        mu = (g_a - B_a) / span
        values[:, c_index] = mu * C[:, d]  # B has no component along d != leg
        if with_jacobian:
            e = np.zeros(6)
            e[leg] = 1.0  # d(a_leg)/d(drho_leg)
            dC0, dC = dp[:, zero], dp[:, k]  # type: ignore[index]
            dg_a = e + f * (dC0[:, leg] - e)
            dmu = (dg_a - e - mu[:, None] * (dC[:, leg] - e)) / span[:, None]
            rows[:, c_index] = dmu * C[:, d, None] + mu[:, None] * dC[:, d]  # type: ignore[index]
    readings = values @ design.combination.T
    if not with_jacobian:
        return readings
    return readings, np.einsum("oc,nck->nok", design.combination, rows)


__all__ = ["check_six_parameters", "pss_readings_batch"]
