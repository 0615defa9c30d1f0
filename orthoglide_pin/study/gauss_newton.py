"""Gauss-Newton for small least-squares fits whose Jacobian costs several residuals.

The identification's residual is the full model's twelve readings at a geometry (seven
loop closures, about 6 ms); its exact Jacobian moves a sensitivity model to the geometry
first (about three residuals). Scipy's MINPACK Levenberg-Marquardt asks for a Jacobian at
nearly every iterate and stops on a relative decrease of the cost, which leaves up to
2e-10 m in the estimates of the paper's fits (a Gauss-Newton step from its answer is that
long). :func:`gauss_newton` instead

* starts from a Jacobian the caller already has (the identifiability check's, at the start);
* reuses the Jacobian while the steps it gives contract fast (each step at most
  :data:`CONTRACTION` times the one before: the chord method, linear at a fast rate) and
  evaluates it again at the iterate when they do not, or once they are below
  :data:`STALE` times the distance from where it was evaluated (a stale Jacobian's
  iterates converge to a point off the optimum by up to about a tenth of that distance
  on the paper's data, whose residuals are large: stepping on is wasted there);
* ends only on a step, computed with the Jacobian *at* the iterate, below ``tolerance *
  (tolerance + |x|)`` (scipy's ``xtol`` test) or below :data:`STEP_FLOOR`, or at the
  rounding floor (steps that no longer shrink, :data:`ROUNDING_STEPS`): the answer is
  stationary for the exact problem (``J(x)^T r(x) = 0`` to rounding), not for a stale
  linearisation, and the Jacobian returned is the one at the answer.

A step that raises the cost (beyond its rounding, :data:`COST_ROUNDING`) is retried with
the Jacobian at the iterate, then halved (a backtracking line search); if no halving of the
exact step lowers it, the fit fails (:class:`GaussNewtonError`) rather than return a point
that is not a minimum.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import NamedTuple

import numpy as np

#: A stale Jacobian is kept while each step is at most this fraction of the one before.
CONTRACTION = 0.1
#: A stale Jacobian is evaluated again once a step is below this fraction of the distance
#: from where it was evaluated.
STALE = 1e-3
#: Steps below this length [m or rad] end the fit: the rounding floor of the readings'
#: least-squares problem (see :mod:`~orthoglide_pin.study.batch_identification`).
STEP_FLOOR = 1e-13
#: Steps up to this many :data:`STEP_FLOOR` that no longer shrink (to half the step before)
#: with the exact Jacobian are rounding (5e-13 m seen for a PSS fit from a start 3 mm off
#: nominal): the fit ends there.
ROUNDING_STEPS = 1000
#: Halvings of an exact step that raises the cost before the fit gives up.
HALVINGS = 30
#: Relative rise of the cost that counts as rounding: near the optimum the decrease a step
#: brings (``|J step|^2``, 1e-24 m^2 for a 1e-11 m step) is far below the cost's last digit.
COST_ROUNDING = 1e-12


class GaussNewtonResult(NamedTuple):
    """The least-squares solution and the evidence for it.

    Attributes:
        x: The solution (parameter units).
        residual: The residual at ``x``.
        jacobian: The Jacobian at ``x`` (the one its last step was computed with).
        evaluations: Residual evaluations (the caller's ``r0`` counts as one).
        jacobians: Jacobian evaluations (the caller's ``J0`` counts as one).
        last_step: Length of the final Gauss-Newton step, computed at ``x`` (an estimate of
            the distance to the exact optimum).
    """

    x: np.ndarray
    residual: np.ndarray
    jacobian: np.ndarray
    evaluations: int
    jacobians: int
    last_step: float


class GaussNewtonError(RuntimeError):
    """No convergence within the evaluation cap."""


def gauss_newton(
    residual: Callable[[np.ndarray], np.ndarray],
    jacobian: Callable[[np.ndarray], np.ndarray],
    x0: np.ndarray,
    r0: np.ndarray,
    J0: np.ndarray,
    tolerance: float = 1e-15,
    max_evaluations: int = 100,
) -> GaussNewtonResult:
    """Minimise ``|residual(x)|^2`` from ``x0``, with ``r0 = residual(x0)`` and ``J0 = jacobian(x0)``.

    Args:
        residual: ``x -> r`` (m residuals).
        jacobian: ``x -> dr/dx`` (m x n), exact.
        x0: Start (n,).
        r0: The residual at ``x0``.
        J0: The Jacobian at ``x0``.
        tolerance: Step test relative to ``|x|`` (scipy's ``xtol``).
        max_evaluations: Cap on residual plus Jacobian evaluations.

    Raises:
        GaussNewtonError: the cap was reached.
    """
    x, r, J = np.array(x0, dtype=float), np.asarray(r0, dtype=float), np.asarray(J0, dtype=float)
    cost, fresh, anchor = float(r @ r), True, x  # fresh: J is the Jacobian at x; anchor: where it was evaluated
    evaluations, jacobians, previous = 1, 1, math.inf
    while evaluations + jacobians < max_evaluations:
        step = -np.linalg.lstsq(J, r, rcond=None)[0]
        size = float(np.linalg.norm(step))
        converged = size <= max(tolerance * (tolerance + float(np.linalg.norm(x))), STEP_FLOOR)
        # Rounding: with the exact Jacobian the steps stop shrinking, a few STEP_FLOORs long.
        rounding = size >= 0.5 * previous and size <= ROUNDING_STEPS * STEP_FLOOR
        if converged or (fresh and rounding):
            if fresh:
                return GaussNewtonResult(x, r, J, evaluations, jacobians, size)
            J, fresh, jacobians, anchor = jacobian(x), True, jacobians + 1, x  # confirm with the Jacobian at x
            continue
        trial, r_trial, evaluations = _descend(residual, x, step, cost, fresh, evaluations)
        if trial is None:
            if fresh:
                raise GaussNewtonError(f"no step along the Gauss-Newton direction lowers the cost (step {size:.3g}, cost {cost:.3g})")
            J, fresh, jacobians, anchor = jacobian(x), True, jacobians + 1, x  # a stale Jacobian's step: retry with the exact one
            continue
        stale = size < STALE * float(np.linalg.norm(trial - anchor))
        x, r, cost = trial, r_trial, float(r_trial @ r_trial)
        slow = size > CONTRACTION * previous
        previous = size
        if slow or stale:
            J, fresh, jacobians, anchor = jacobian(x), True, jacobians + 1, x
        else:
            fresh = False
    raise GaussNewtonError(f"Gauss-Newton did not converge in {max_evaluations} evaluations (last step {size:.3g})")


def _descend(residual, x: np.ndarray, step: np.ndarray, cost: float, fresh: bool, evaluations: int):
    """``(x + t step, its residual, evaluations)`` for the first ``t`` in 1, 1/2, ... that does not
    raise the cost beyond rounding; ``(None, None, evaluations)`` if there is none (a stale
    Jacobian's step gets one try)."""
    for _ in range(HALVINGS if fresh else 1):
        trial = x + step
        r = np.asarray(residual(trial), dtype=float)
        evaluations += 1
        if float(r @ r) <= cost * (1.0 + COST_ROUNDING):
            return trial, r, evaluations
        step = 0.5 * step
    return None, None, evaluations


__all__ = ["CONTRACTION", "COST_ROUNDING", "ROUNDING_STEPS", "STALE", "STEP_FLOOR", "GaussNewtonError", "GaussNewtonResult", "gauss_newton"]
