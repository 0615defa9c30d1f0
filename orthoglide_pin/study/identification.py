"""Identification of geometric parameters from the twelve gauge readings.

* :func:`identify_linear`: the pseudoinverse of a reading Jacobian (eq. 11 or the full
  model's), valid for small deviations from the geometry it was computed at;
* :func:`identify_nonlinear`: a least-squares fit of the full model's (or the PSS model's)
  readings to the measured ones, with the exact Jacobian: scipy's ``least_squares``
  (MINPACK's Levenberg-Marquardt, the default) or a Gauss-Newton that evaluates fewer
  Jacobians (:mod:`~orthoglide_pin.study.gauss_newton`, ``method="gauss-newton"``); both
  start from the PSS model's fit where that is the full model's (six parameters within
  the paper's assumptions).

A parameter set the readings cannot identify raises :class:`IdentifiabilityError`
naming the unidentifiable combination, instead of returning a number.
"""

from __future__ import annotations

import math
import weakref
from collections.abc import Callable
from typing import NamedTuple

import numpy as np
import scipy.optimize

from ..errors import ActuatorRangeError, ClosureError, ElastostaticError, GeometryError, OrthoglideError, UnreachableError
from ..machine.gauges import READINGS, ExperimentDesign, pss_readings, pss_readings_jacobian
from ..machine.geometry import PROTOTYPE, SIX_PARAMETERS, Geometry
from ..machine.machine import Machine
from .gauss_newton import GaussNewtonError, gauss_newton
from .identifiability import analyse, describe_direction, scale_to_boundary_units
from .measurement_model import MeasurementModel, MeasurementModelError
from .sensitivity import resolve_parameters


class IdentifiabilityError(OrthoglideError):
    """The readings cannot identify the requested parameter set."""


class IdentificationError(OrthoglideError):
    """The fit cannot explain the readings with any valid geometry."""


class IdentificationResult(NamedTuple):
    """Identified parameters and residuals.

    Attributes:
        parameters: ``{name: value}`` in SI (m or rad), deviations from the start geometry.
        residuals_before: Readings minus the start geometry's prediction [m].
        residuals_after: Readings minus the identified geometry's prediction [m].
        geometry: The start geometry with the identified parameters.
        iterations: The model's residual evaluations (nonlinear; Gauss-Newton: from its first iterate on,
            the start's prediction aside) or 1 (linear).
        jacobian: d(observations)/d(parameters) at the estimate (nonlinear) or at the
            start (linear), SI (observations x k): what the estimate's covariance needs.
    """

    parameters: dict[str, float]
    residuals_before: np.ndarray
    residuals_after: np.ndarray
    geometry: Geometry
    iterations: int
    jacobian: np.ndarray | None = None

    @property
    def rms_before(self) -> float:
        return float(np.sqrt(np.mean(self.residuals_before**2)))

    @property
    def rms_after(self) -> float:
        return float(np.sqrt(np.mean(self.residuals_after**2)))


def check_readings(readings: np.ndarray, count: int = len(READINGS)) -> np.ndarray:
    """Readings as a float array of ``count`` finite values, or a clear error."""
    readings = np.asarray(readings, dtype=float)
    if readings.shape != (count,):
        raise OrthoglideError(f"expected {count} readings, got shape {readings.shape}")
    if not np.all(np.isfinite(readings)):
        bad = [str(k) for k, v in enumerate(readings) if not math.isfinite(v)]
        raise OrthoglideError(f"non-finite reading(s) at position(s) {', '.join(bad)}")
    return readings


def _combination(combine: np.ndarray | None, count: int = len(READINGS)) -> np.ndarray:
    return np.eye(count) if combine is None else np.asarray(combine, dtype=float)


def _count(design: ExperimentDesign | None) -> int:
    return len(READINGS) if design is None else len(design.observations)


def require_identifiable(jacobian_si: np.ndarray, names: tuple[str, ...]) -> None:
    """Raise :class:`IdentifiabilityError` if the Jacobian's columns are dependent."""
    info = analyse(scale_to_boundary_units(jacobian_si, names), names)
    if not info.identifiable:
        directions = info.unidentifiable_directions
        shown = "; ".join(_short_direction(d, names) for d in directions[:2])
        more = f" (and {len(directions) - 2} more)" if len(directions) > 2 else ""
        listed = ", ".join(names) if len(names) <= 8 else f"{', '.join(names[:4])}, ... ({len(names)} parameters)"
        raise IdentifiabilityError(
            f"the readings cannot identify {{{listed}}}: rank {info.rank} < {len(names)}; unidentifiable combination(s): {shown}{more}"
        )


def _short_direction(direction: np.ndarray, names: tuple[str, ...], terms: int = 6) -> str:
    """:func:`describe_direction` of the ``terms`` largest components (``...`` for the rest)."""
    v = np.asarray(direction, dtype=float)
    keep = np.sort(np.argsort(-np.abs(v))[:terms])
    text = describe_direction(v[keep], tuple(names[k] for k in keep))
    return text + (" + ..." if np.count_nonzero(np.abs(v) > 1e-3) > terms else "")


def _with_parameters(geometry: Geometry, names: tuple[str, ...], values: np.ndarray) -> Geometry:
    """``geometry`` with ``values`` added to the named parameters (one new geometry per fit evaluation)."""
    changed: dict[str, float] = {}
    for name, value in zip(names, np.asarray(values, dtype=float).tolist()):
        changed[name] = changed.get(name, geometry.parameter(name)) + value
    return geometry.with_parameters(changed)


def identify_linear(
    readings: np.ndarray,
    jacobian_si: np.ndarray,
    names: tuple[str, ...] | str = SIX_PARAMETERS,
    start: Geometry | None = None,
    predicted: np.ndarray | None = None,
    combine: np.ndarray | None = None,
    design: ExperimentDesign | None = None,
) -> IdentificationResult:
    """Pseudoinverse of the Jacobian: ``theta = J^+ (readings - predicted)``.

    Args:
        readings: The observations [m]: the twelve readings in :data:`READINGS` order,
            or ``combine @ readings`` when ``combine`` is given.
        jacobian_si: Reading Jacobian (12 x k) for the parameter names, SI.
        names: Parameter names (columns of the Jacobian).
        start: Geometry the Jacobian belongs to (default: the prototype).
        predicted: Twelve readings of ``start`` (default: zero, as for a nominal geometry).
        combine: Optional (m x 12) matrix of observed combinations of readings (e.g. the
            differences of Table 1).
        design: The readings' experiment design (default: the paper's twelve); the
            Jacobian and ``predicted`` then have one row per observation of it.
    """
    names = resolve_parameters(names)
    count = _count(design)
    S = _combination(combine, count)
    readings = check_readings(readings, S.shape[0])
    J = np.asarray(jacobian_si)
    if J.shape != (count, len(names)):
        raise ValueError(f"the Jacobian must be {count} x {len(names)} (one column per parameter), got {J.shape}")
    J = S @ J
    require_identifiable(J, names)
    before = readings - (np.zeros(S.shape[0]) if predicted is None else S @ predicted)
    theta = np.linalg.lstsq(J, before, rcond=None)[0]
    after = before - J @ theta
    start = start or PROTOTYPE
    return IdentificationResult(dict(zip(names, map(float, theta))), before, after, _with_parameters(start, names, theta), 1, J)


#: The fit's methods: Gauss-Newton (:func:`~orthoglide_pin.study.gauss_newton.gauss_newton`) and
#: scipy's MINPACK Levenberg-Marquardt (``least_squares(method="lm")``).
METHODS = ("gauss-newton", "lm")
#: Fit failures that mean the iterates left the machines the model describes.
_OFF_MODEL = (GeometryError, ActuatorRangeError, UnreachableError, ClosureError, ElastostaticError)


class _Model(NamedTuple):
    """What a fit evaluates: predicted observations (before ``combine``) and their Jacobian.

    ``final``: the Jacobian reported at the estimate when the iterations use another one.
    ``key``: what the predictions depend on beside the geometry (None: not cached).
    """

    predict: Callable[[Geometry], np.ndarray]
    derivative: Callable[[Geometry, tuple[str, ...]], np.ndarray]
    final: Callable[[Geometry, tuple[str, ...]], np.ndarray] | None
    key: tuple | None


def _fit_model(model: str, closure: str, names: tuple[str, ...], measurement: MeasurementModel, machine: Machine | None) -> _Model:
    if model == "pss":
        extra = [n for n in names if n not in SIX_PARAMETERS]
        if extra:
            raise OrthoglideError(f"the PSS model has only the six parameters; not {', '.join(extra)}")
        if measurement.gauge_model != "midline":
            raise MeasurementModelError(f"the PSS model has no bar surface: it cannot fit {measurement.gauge_model} readings")

        def pss_derivative(g: Geometry, names: tuple[str, ...]) -> np.ndarray:
            return pss_readings_jacobian(g, measurement.design(g))[:, [SIX_PARAMETERS.index(n) for n in names]]

        return _Model(lambda g: pss_readings(g, measurement.design(g)), pss_derivative, None, None)
    if model == "full" and closure == "elastic":
        from . import elastic_sensitivity

        # The iterations' Jacobian leaves the gauge-force yields' geometric stiffness out (1e-7 m/m
        # at 1 N); the reported one (for the covariance) is exact.
        return _Model(
            lambda g: elastic_sensitivity.measurement_readings(measurement, g, machine),
            lambda g, names: elastic_sensitivity.measurement_jacobian(measurement, g, names, machine, exact_yields=False),
            lambda g, names: elastic_sensitivity.measurement_jacobian(measurement, g, names, machine),
            None,
        )
    if model == "full" and closure == "rigid":
        return _Model(
            lambda g: measurement.readings(g, machine),
            lambda g, names: measurement.jacobian(g, names, machine),
            None,
            ("full", "rigid", measurement),
        )
    if model == "full":
        raise OrthoglideError(f"closure must be 'elastic' or 'rigid', got {closure!r}")
    raise OrthoglideError(f"model must be 'full' or 'pss', got {model!r}")


#: Per machine: the start points of the rigid full-model fits it ran, ``(key, start) ->
#: (predicted observations, {name: Jacobian column})``. Fits from one start (the nominal
#: geometry of the report's examples, for several parameter sets and readings) share
#: their first prediction and Jacobian, which depend on the start alone.
_STARTS: weakref.WeakKeyDictionary[Machine, dict] = weakref.WeakKeyDictionary()
#: Start points kept per machine (the oldest is dropped first).
_STARTS_KEPT = 4


def _start_point(fit: _Model, start: Geometry, names: tuple[str, ...], machine: Machine | None) -> tuple[np.ndarray, np.ndarray]:
    """The prediction and the Jacobian at ``start`` (observations before ``combine``)."""
    key = None if fit.key is None or machine is None else (fit.key, start)
    try:
        hash(key)
    except TypeError:  # e.g. a measurement protocol: not cached
        key = None
    if key is None:
        return fit.predict(start), fit.derivative(start, names)
    starts = _STARTS.setdefault(machine, {})
    predicted, columns = starts.pop(key, None) or (fit.predict(start), {})
    missing = tuple(n for n in names if n not in columns)
    if missing:
        columns.update(zip(missing, fit.derivative(start, missing).T))
    starts[key] = (predicted, columns)  # the most recent last
    while len(starts) > _STARTS_KEPT:
        del starts[next(iter(starts))]
    return predicted.copy(), np.column_stack([columns[n] for n in names])


def identify_nonlinear(
    readings: np.ndarray,
    names: tuple[str, ...] | str = SIX_PARAMETERS,
    start: Geometry | None = None,
    model: str = "full",
    tolerance: float = 1e-15,
    combine: np.ndarray | None = None,
    measurement: MeasurementModel | None = None,
    machine: Machine | None = None,
    closure: str = "rigid",
    method: str = "lm",
) -> IdentificationResult:
    """Fit the full (or PSS) model's readings to ``readings``: nonlinear least squares, exact Jacobian.

    Args:
        readings: The readings [m] (the twelve of the paper, or those of the measurement's protocol).
        names: Parameters to identify (the others stay at ``start``'s values).
        start: Start geometry (default: the prototype).
        model: ``"full"`` (closed-chain Pinocchio model) or ``"pss"`` (six parameters only).
        tolerance: Gauss-Newton's step test (scipy's ``xtol``), or ``xtol``/``ftol``/``gtol``
            of least_squares.
        combine: Optional (m x 12) matrix of observed combinations of readings.
        measurement: How the readings were measured (gauge model, gauge position,
            strokes); default: midline gauges at the leg's middle, at the start
            geometry's actuator limits.
        machine: For the full model: a machine to move (in place) through the fit's
            geometries instead of building a model per evaluation; it is left at the
            last geometry evaluated. It also keeps the rigid fits' start points (the
            prediction and Jacobian at ``start``) for the next fit from the same start.
        closure: For the full model: ``"rigid"`` (the rigid closure, least squares where the
            loops cannot close; a gauge force is not modelled) or ``"elastic"`` (the
            elastostatic equilibria, :mod:`~orthoglide_pin.study.elastic_sensitivity`, with the
            measurement's gauge force as loads).
        method: ``"lm"`` (scipy's ``least_squares``, MINPACK, the default; its relative-cost
            stopping test leaves up to 3e-9 m in the paper's fits, far below a printed digit)
            or ``"gauss-newton"`` (:func:`~orthoglide_pin.study.gauss_newton.gauss_newton`:
            fewer Jacobians, ends on a step at the estimate below the tolerance; the tests'
            second formulation of the same fit).

    Raises:
        MeasurementModelError: the PSS model asked to fit bar-surface gauges, or the
            readings' strokes are not the start geometry's postures.
    """
    names = resolve_parameters(names)
    start = start or PROTOTYPE
    if method not in METHODS:
        raise OrthoglideError(f"method must be one of {', '.join(METHODS)}, got {method!r}")
    measurement = measurement or MeasurementModel()
    measurement.check_geometry(start)
    S = _combination(combine, _count(measurement.design(start)))
    readings = check_readings(readings, S.shape[0])
    fit = _fit_model(model, closure, names, measurement, machine)
    predicted, J0 = _start_point(fit, start, names, machine)
    J0 = S @ J0
    require_identifiable(J0, names)
    before = readings - S @ predicted

    def residual(theta: np.ndarray) -> np.ndarray:
        return S @ fit.predict(_with_parameters(start, names, theta)) - readings

    def jac(theta: np.ndarray) -> np.ndarray:
        return S @ fit.derivative(_with_parameters(start, names, theta), names)

    try:
        warm = _pss_warm_start(readings, names, start, model, closure, tolerance, combine, measurement)
        if method == "gauss-newton":
            if warm is None:
                x0, r0, J = np.zeros(len(names)), -before, J0
            else:
                x0, J = warm
                r0 = residual(x0)
            x, after, jacobian, evaluations = _gauss_newton(residual, jac, x0, r0, J, tolerance)
        else:
            x0 = np.zeros(len(names)) if warm is None else warm[0]
            x, after, jacobian, evaluations = _least_squares(residual, jac, x0, tolerance)
    except _OFF_MODEL as exc:
        raise IdentificationError(
            f"the fit left the machines the model can describe ({exc}): the readings are far from what the start "
            f"geometry predicts (largest |reading - prediction| {np.max(np.abs(before)) * 1e3:.3g} mm); "
            "check that the readings are differences in mm with the Zero posture, and their signs"
        ) from None
    geometry = _with_parameters(start, names, x)
    if fit.final is not None:
        jacobian = S @ fit.final(geometry, names)
    return IdentificationResult(dict(zip(names, map(float, x))), before, -after, geometry, evaluations, jacobian)


def _pss_warm_start(readings, names, start, model, closure, tolerance, combine, measurement) -> tuple[np.ndarray, np.ndarray] | None:
    """The PSS model's fit and its Jacobian there, where the PSS model is the full rigid model
    (the full fit's first iterate and Jacobian), or None.

    With only the six parameters of the paper, from a start that satisfies its assumptions,
    every iterate does too, and there the full model's readings *are* the PSS model's
    (eqs. 2-5), and so are their Jacobians: to 1e-17 m and 1e-15 m/m
    (``tests/test_gauss_newton.py``, the report's model validation). The PSS fit (the
    stacked Gauss-Newton of :mod:`~orthoglide_pin.study.batch_identification`, closed form)
    then leaves the full model a step of rounding size. The full model's readings and
    Jacobian still decide where the fit ends (scipy evaluates both at its start; the
    Gauss-Newton ends on the full model's step).
    """
    pss = model == "full" and closure == "rigid" and measurement.gauge_model == "midline"
    if not (pss and start.satisfies_paper_assumptions and all(n in SIX_PARAMETERS for n in names)):
        return None
    from .batch_identification import identify_pss_batch  # it imports this module

    design = measurement.design(start)
    x = identify_pss_batch(readings[None, :], names, start, design, combine, tolerance).parameters[0]
    S = _combination(combine, len(design.observations))
    J = pss_readings_jacobian(_with_parameters(start, names, x), design)[:, [SIX_PARAMETERS.index(n) for n in names]]
    return x, S @ J


def _gauss_newton(residual, jac, x0: np.ndarray, r0: np.ndarray, J0: np.ndarray, tolerance: float):
    """Gauss-Newton from ``x0``: ``(x, residual, Jacobian at x, residual evaluations)``."""
    try:
        result = gauss_newton(residual, jac, x0, r0, J0, tolerance)
    except GaussNewtonError as exc:
        raise OrthoglideError(f"nonlinear identification failed: {exc}") from None
    return result.x, result.residual, result.jacobian, result.evaluations


def _least_squares(residual, jac, x0: np.ndarray, tolerance: float):
    """Scipy's MINPACK Levenberg-Marquardt from ``x0``: ``(x, residual, Jacobian at x, evaluations)``.

    The Jacobian is scipy's ``fit.jac``: ``jac(fit.x)``, which least_squares evaluates
    itself after MINPACK returns (its own cache at that point, not asked for again here).
    """
    fit = scipy.optimize.least_squares(residual, x0, jac=jac, method="lm", xtol=tolerance, ftol=tolerance, gtol=tolerance)
    if not fit.success:
        raise OrthoglideError(f"nonlinear identification failed: {fit.message}")
    return fit.x, fit.fun, np.asarray(fit.jac, dtype=float), int(fit.nfev)
