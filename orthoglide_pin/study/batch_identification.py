"""Identification of the six parameters for many experiments at once (stacked Gauss-Newton).

:func:`identify_pss_batch` fits the PSS model's readings to ``N`` sets of readings in
one stacked Gauss-Newton iteration: every trial's residual and Jacobian come from
:func:`~orthoglide_pin.machine.pss_batch.pss_readings_batch`, and every trial's step
from a batched QR factorisation. It solves the same problem as ``N`` calls of
:func:`~orthoglide_pin.study.identification.identify_nonlinear` with ``model="pss"``
(``tests/test_batch.py`` compares them on random machines to 1e-9 mm), without one
Python object per trial.

Each trial stops on its own, when its step is below ``tolerance * (tolerance +
|theta|)`` (scipy's ``xtol`` test) or below :data:`STEP_FLOOR`: its iterates do not
depend on the other trials of the batch, so chunking the trials (or running them on
several processes) gives the same numbers. The floor is needed because rounding leaves
steps of about 1e-15 m at the optimum (the residual of a noisy fit, 1e-5 m, through a
Jacobian whose smallest singular value is 0.016): a relative test alone can sit below
it for parameters of a millimetre. Gauss-Newton converges linearly here (the same
small singular value), several times faster than the rate 1/2, so a trial stopped at
the floor is within about 1e-13 m (1e-10 mm) of its optimum.

For a start geometry that satisfies the paper's assumptions, the full model restricted
to the six parameters *is* the PSS model (to closure precision: the model validation of
the report measures the difference), so this also fits the full model restricted to the
six.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ..errors import OrthoglideError
from ..machine.gauges import ExperimentDesign, paper_design
from ..machine.geometry import PROTOTYPE, SIX_PARAMETERS, Geometry
from ..machine.pss_batch import pss_readings_batch
from .identification import require_identifiable
from .sensitivity import resolve_parameters

#: Steps below this length [m] end a trial: the rounding floor (see the module docstring).
STEP_FLOOR = 1e-13


class BatchIdentification(NamedTuple):
    """Identified parameters of ``N`` experiments.

    Attributes:
        names: Identified parameters (columns of ``parameters``).
        parameters: Deviations from the start geometry (N x k) [m].
        residuals_after: Observations minus the identified models' prediction (N x m) [m].
        iterations: Gauss-Newton iterations per trial (N,).
    """

    names: tuple[str, ...]
    parameters: np.ndarray
    residuals_after: np.ndarray
    iterations: np.ndarray


def identify_pss_batch(
    readings: np.ndarray,
    names: tuple[str, ...] | str = SIX_PARAMETERS,
    start: Geometry | None = None,
    design: ExperimentDesign | None = None,
    combine: np.ndarray | None = None,
    tolerance: float = 1e-15,
    max_iterations: int = 50,
) -> BatchIdentification:
    """Fit the PSS model's observations to each row of ``readings`` (Gauss-Newton).

    Args:
        readings: Observations (N x m) [m]: the design's, or ``combine @`` them.
        names: Parameters among the six to identify (the others stay at ``start``'s).
        start: Start geometry (default: the prototype); only its six parameters,
            ``L`` and limits matter.
        design: The gauge design (default: the paper's twelve readings).
        combine: Optional (m x design size) matrix of observed combinations.
        tolerance: Step test, relative to the parameters' norm (scipy's ``xtol``); steps
            below :data:`STEP_FLOOR` also end a trial.
        max_iterations: Iteration cap.

    Raises:
        OrthoglideError: readings of the wrong shape or non-finite, parameters outside
            the six, or a trial that does not converge within the cap.
        IdentifiabilityError: the observations cannot identify ``names``.
    """
    names = resolve_parameters(names)
    extra = [n for n in names if n not in SIX_PARAMETERS]
    if extra:
        raise OrthoglideError(f"the PSS model has only the six parameters; not {', '.join(extra)}")
    start = start or PROTOTYPE
    design = design or paper_design(start)
    S = np.eye(len(design.observations)) if combine is None else np.asarray(combine, dtype=float)
    readings = np.asarray(readings, dtype=float)
    if readings.ndim != 2 or readings.shape[1] != S.shape[0]:
        raise OrthoglideError(f"expected readings of shape (N, {S.shape[0]}), got {readings.shape}")
    if not np.all(np.isfinite(readings)):
        raise OrthoglideError(f"non-finite reading(s) in trial(s) {np.flatnonzero(~np.all(np.isfinite(readings), axis=1))[:5].tolist()}")
    columns = [SIX_PARAMETERS.index(n) for n in names]
    base = np.array([*start.drho, *start.dL])
    _, J0 = pss_readings_batch(base[None, :], start, design, with_jacobian=True)
    require_identifiable(S @ J0[0][:, columns], names)

    n, k = readings.shape[0], len(columns)
    theta = np.zeros((n, k))
    iterations = np.zeros(n, dtype=int)
    active = np.arange(n)
    for _ in range(max_iterations + 1):
        if active.size == 0:
            break
        full = np.repeat(base[None, :], active.size, axis=0)
        full[:, columns] += theta[active]
        predicted, J = pss_readings_batch(full, start, design, with_jacobian=True)
        r = predicted @ S.T - readings[active]
        Jk = np.einsum("om,nmk->nok", S, J[:, :, columns])
        Q, R = np.linalg.qr(Jk)
        step = -np.linalg.solve(R, np.einsum("nok,no->nk", Q, r)[..., None])[..., 0]
        theta[active] += step
        iterations[active] += 1
        done = np.linalg.norm(step, axis=1) <= np.maximum(tolerance * (tolerance + np.linalg.norm(theta[active], axis=1)), STEP_FLOOR)
        active = active[~done]
    if active.size:
        raise OrthoglideError(f"batched identification did not converge in {max_iterations} iterations for {active.size} trial(s)")
    full = np.repeat(base[None, :], n, axis=0)
    full[:, columns] += theta
    after = readings - pss_readings_batch(full, start, design) @ S.T
    return BatchIdentification(names, theta, after, iterations)


__all__ = ["BatchIdentification", "identify_pss_batch"]
