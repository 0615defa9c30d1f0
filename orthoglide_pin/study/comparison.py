"""Full multibody model versus the simplified PSS model.

Two questions:

1. With only the six parameters of the paper, do the two models agree? (They must, to
   solver precision: the PSS model is exact under the paper's assumptions.)
2. With one error parameter beyond those assumptions, how far is the PSS prediction
   (which cannot see it) from the real mechanism: TCP, platform orientation, loop
   closure residual, and the twelve gauge readings?

Workspace samples: a grid of the actuator box (``grid`` values per actuator between the
limits) plus the seven calibration postures.
"""

from __future__ import annotations

import itertools
from typing import NamedTuple

import numpy as np

from ..errors import UnreachableError
from ..machine.gauges import pss_readings
from ..machine.geometry import ERROR_PARAMETERS, PARAMETERS, PROTOTYPE, Geometry, from_boundary, parameter_unit
from ..machine.machine import Machine
from ..machine.postures import POSTURES, commanded_actuators
from ..machine.pss import PSSModel
from .full_model import FullModelPoses, full_model_observations, full_model_poses

#: Default magnitudes of the error parameters, in their boundary units.
DEFAULT_MAGNITUDES = {"mm": (0.05, 0.1, 0.5), "deg": (0.05, 0.1, 0.5)}


def workspace_samples(geometry: Geometry, grid: int = 3) -> np.ndarray:
    """Actuator values [m] (N x 3): a grid of the actuator box and the seven postures."""
    if grid < 2:
        raise ValueError("grid must be at least 2")
    # Only the nominal L and limits set the samples (the postures are commanded by the
    # nominal machine): every error-parameter variant of a geometry shares them.
    key = (geometry.L, geometry.rho_min, geometry.rho_max, grid)
    samples = _WORKSPACE_SAMPLES.get(key)
    if samples is None:
        axis = geometry.L + np.linspace(geometry.rho_min, geometry.rho_max, grid)
        box = np.array(list(itertools.product(axis, axis, axis)))
        postures = np.array([commanded_actuators(geometry, name) for name in POSTURES])
        if len(_WORKSPACE_SAMPLES) > 64:
            _WORKSPACE_SAMPLES.clear()
        samples = _WORKSPACE_SAMPLES[key] = np.vstack([box, postures])
    return samples.copy()


#: :func:`workspace_samples` by (L, rho_min, rho_max, grid).
_WORKSPACE_SAMPLES: dict[tuple, np.ndarray] = {}


def reachable_samples(geometry: Geometry, grid: int = 3) -> tuple[np.ndarray, int]:
    """:func:`workspace_samples` without the grid points where the mechanism does not assemble.

    Returns:
        The samples [m] (N x 3) and how many grid points were left out (no assembly in the
        PSS model of ``geometry``: a corner of the actuator box out of reach of the legs).

    Raises:
        UnreachableError: a calibration posture does not assemble, or no grid point does.
    """
    pss = PSSModel.from_geometry(geometry)
    # The PSS model's parameters are the key: the error parameters do not change them.
    key = (pss.leg_lengths, pss.drho, geometry.L, geometry.rho_min, geometry.rho_max, grid)
    found = _REACHABLE_SAMPLES.get(key)
    if found is None:
        samples = workspace_samples(geometry, grid)
        ok = pss.assembles(samples)
        postures = ok[-len(POSTURES) :]
        if not np.all(postures):
            missing = [name for name, fine in zip(POSTURES, postures) if not fine]
            raise UnreachableError(f"calibration posture(s) {', '.join(missing)} have no assembly for this geometry")
        if not np.any(ok[: -len(POSTURES)]):
            raise UnreachableError(f"no point of the {grid}^3 grid of the actuator box assembles for this geometry")
        if len(_REACHABLE_SAMPLES) > 256:  # a long study of random geometries: start again
            _REACHABLE_SAMPLES.clear()
        found = _REACHABLE_SAMPLES[key] = (samples[ok], int(np.count_nonzero(~ok)))
    return found[0].copy(), found[1]


#: :func:`reachable_samples` by the PSS model's parameters and the grid.
_REACHABLE_SAMPLES: dict[tuple, tuple[np.ndarray, int]] = {}


class Discrepancy(NamedTuple):
    """Full model minus PSS prediction over a set of postures (SI units).

    Attributes:
        max_tcp_difference_m: Largest TCP distance between the two models [m].
        max_orientation_error_rad: Largest platform rotation angle [rad].
        max_closure_residual_m: Largest closure residual of the full model [m].
        max_reading_difference_m: Largest change of a gauge reading [m].
        postures: Number of postures compared.
        unreachable: Grid points left out because the mechanism does not assemble there.
    """

    max_tcp_difference_m: float
    max_orientation_error_rad: float
    max_closure_residual_m: float
    max_reading_difference_m: float
    postures: int
    unreachable: int = 0

    def to_mm(self) -> dict:
        """The figures in boundary units (mm, mrad), as written by the CLI and the report."""
        return {
            "max_tcp_difference_mm": self.max_tcp_difference_m * 1e3,
            "max_orientation_error_mrad": self.max_orientation_error_rad * 1e3,
            "max_closure_residual_mm": self.max_closure_residual_m * 1e3,
            "max_reading_difference_mm": self.max_reading_difference_m * 1e3,
            "postures": self.postures,
            "unreachable_grid_points": self.unreachable,
        }


def discrepancy(
    geometry: Geometry,
    grid: int = 3,
    pss_geometry: Geometry | None = None,
    machine: Machine | None = None,
    closure: str = "rigid",
) -> Discrepancy:
    """Full model of ``geometry`` against the PSS model of ``pss_geometry``'s six parameters.

    ``pss_geometry`` defaults to ``geometry`` (the PSS model ignores what it cannot see).
    ``machine``: a machine to move to ``geometry`` (in place) instead of building one.
    ``closure``: the full model's closure, ``"rigid"`` (least squares) or ``"elastic"``
    (elastostatic equilibrium; see :mod:`orthoglide_pin.study.full_model`). Either way
    :attr:`Discrepancy.max_closure_residual_m` is the rigid closure's residual: how far
    the rigid loops are from closing (the elastic closure closes them by deforming).
    """
    return _discrepancy(geometry, grid, pss_geometry, machine, closure)[0]


def _discrepancy(
    geometry: Geometry,
    grid: int,
    pss_geometry: Geometry | None,
    machine: Machine | None,
    closure: str,
    deformations: np.ndarray | None = None,
    rigid_starts: np.ndarray | None = None,
    reference: tuple[PSSModel, np.ndarray] | None = None,
    elastic_machine: Machine | None = None,
) -> tuple[Discrepancy, FullModelPoses]:
    # reference: the PSS model of pss_geometry and its readings, if the caller has them
    pss_geometry = pss_geometry or geometry
    pss, pss_values = reference or _pss_reference(pss_geometry)
    if machine is None:
        machine = Machine(geometry)
    machine.set_geometry(geometry)
    samples, unreachable = reachable_samples(geometry, grid)
    if deformations is not None and len(deformations) != len(samples):
        deformations = None
    if rigid_starts is not None and len(rigid_starts) != len(samples):
        rigid_starts = None
    poses = full_model_poses(
        machine, samples, closure, deformations=deformations, rigid_starts=rigid_starts, elastic_machine=elastic_machine
    )
    tcp_diff = float(np.max(np.linalg.norm(poses.tcp - pss.direct_kinematics(samples), axis=1)))
    # the seven postures are among the samples: their closures are not solved again
    readings = full_model_observations(machine, closure=closure, known=(samples, poses), elastic_machine=elastic_machine)
    reading_diff = float(np.max(np.abs(readings - pss_values)))
    result = Discrepancy(
        tcp_diff, float(np.max(poses.rotation_rad)), float(np.max(poses.rigid_residual_m)), reading_diff, len(samples), unreachable
    )
    return result, poses


def _pss_reference(pss_geometry: Geometry) -> tuple[PSSModel, np.ndarray]:
    """The PSS model of ``pss_geometry`` and its twelve readings [m]: what the full model is compared with."""
    return PSSModel.from_geometry(pss_geometry), pss_readings(pss_geometry)


def random_six_parameter_geometry(rng: np.random.Generator, base: Geometry = PROTOTYPE, scale_m: float = 0.005) -> Geometry:
    """``base`` with encoder offsets and leg-length deviations uniform in +-scale."""
    return base.replace(drho=tuple(rng.uniform(-scale_m, scale_m, 3)), dL=tuple(rng.uniform(-scale_m, scale_m, 3)))


def six_parameter_agreement(
    base: Geometry = PROTOTYPE, samples: int = 20, seed: int = 0, grid: int = 3, machine: Machine | None = None, closure: str = "rigid"
) -> Discrepancy:
    """Worst full-vs-PSS discrepancy over ``base`` and ``samples`` random six-parameter draws.

    One machine (``machine``, or one built here) is moved through the geometries;
    ``closure`` as in :func:`discrepancy`.
    """
    base = base.nominal_with(drho=base.drho, dL=base.dL)
    rng = np.random.default_rng(seed)
    geometries = [base] + [random_six_parameter_geometry(rng, base) for _ in range(samples)]
    machine = machine or Machine(base)
    results = [discrepancy(g, grid, machine=machine, closure=closure) for g in geometries]
    return Discrepancy(
        max(r.max_tcp_difference_m for r in results),
        max(r.max_orientation_error_rad for r in results),
        max(r.max_closure_residual_m for r in results),
        max(r.max_reading_difference_m for r in results),
        sum(r.postures for r in results),
        sum(r.unreachable for r in results),
    )


class ErrorEffect(NamedTuple):
    """Effect of one error parameter at one magnitude (boundary units in ``unit``)."""

    parameter: str
    magnitude: float
    unit: str
    discrepancy: Discrepancy

    def to_mm(self) -> dict:
        """One row of the ``beyond_assumptions`` table (mm, mrad)."""
        d = self.discrepancy
        return {
            "parameter": self.parameter,
            "magnitude": self.magnitude,
            "unit": self.unit,
            "max_tcp_difference_mm": d.max_tcp_difference_m * 1e3,
            "max_orientation_error_mrad": d.max_orientation_error_rad * 1e3,
            "closure_residual_mm": d.max_closure_residual_m * 1e3,
            "unreachable_grid_points": d.unreachable,
            "max_reading_change_mm": d.max_reading_difference_m * 1e3,
        }


def beyond_assumptions(
    base: Geometry = PROTOTYPE,
    parameters: tuple[str, ...] = ERROR_PARAMETERS,
    magnitudes: dict[str, tuple[float, ...]] | None = None,
    grid: int = 3,
    progress=None,
    machine: Machine | None = None,
    closure: str = "rigid",
    rigid_machine: Machine | None = None,
) -> list[ErrorEffect]:
    """Discrepancy caused by each error parameter alone, at each magnitude.

    One machine (``machine``, or one built here) is moved through the geometries;
    ``closure`` as in :func:`discrepancy`. Each magnitude's closures start from the
    previous magnitude's, their offsets from the PSS warm start scaled to the new
    magnitude (the offsets are nearly proportional to a small error): the rigid closures
    and, with the elastic closure, the elastostatic deformations. On a cyclically
    symmetric ``base`` with the elastic closure, an error on the Y or Z leg takes the
    elastostatic figures of its X-leg twin (:func:`cyclic_twins`) and solves only its
    rigid closure residual. ``rigid_machine``: if given, every rigid closure is solved on
    it and ``machine`` is moved only to the geometries whose rigid loops miss, for their
    elastostatic equilibria. The report no longer needs it: a machine's elastostatic model
    follows a geometry change only when it is next read (``Machine.elastostatics``).
    """
    magnitudes = magnitudes or DEFAULT_MAGNITUDES
    machine = machine or Machine(base)
    twins = cyclic_twins(base, grid) if closure == "elastic" else {}
    rigid_machine = rigid_machine or machine
    elastic = machine if rigid_machine is not machine else None  # the elastostatic equilibria's machine
    reference = _pss_reference(base)  # every geometry here is compared with the PSS model of base
    done: dict[tuple[str, float], Discrepancy] = {}
    out = []
    for name in parameters:
        unit = parameter_unit(name)
        previous: tuple[float, FullModelPoses] | None = None  # this parameter's last magnitude
        for value in magnitudes[unit]:
            geometry = base.with_parameter(name, base.parameter(name) + from_boundary(name, value))
            ratio = value / previous[0] if previous is not None and previous[0] != 0.0 else None
            twin = done.get((twins.get(name, ""), value))
            starts = _scaled_rigid(rigid_machine, geometry, grid, previous, ratio)
            if twin is not None:
                effect, poses = _with_rigid_misfit(twin, geometry, grid, rigid_machine, starts)
            else:
                guess = None
                if ratio is not None and previous[1].deformation is not None:  # type: ignore[index]
                    guess = previous[1].deformation * ratio  # type: ignore[index]
                effect, poses = _discrepancy(geometry, grid, base, rigid_machine, closure, guess, starts, reference, elastic)
            done[(name, value)] = effect
            previous = (value, poses)
            out.append(ErrorEffect(name, value, unit, effect))
            if progress is not None:
                progress()
    return out


def _scaled_rigid(
    machine: Machine, geometry: Geometry, grid: int, previous: tuple[float, FullModelPoses] | None, ratio: float | None
) -> np.ndarray | None:
    """Warm starts of ``geometry``'s rigid closures: the previous magnitude's offsets from the PSS start times ``ratio``."""
    if previous is None or ratio is None or previous[1].rigid_q is None:
        return None
    machine.set_geometry(geometry)
    samples, _ = reachable_samples(geometry, grid)
    if len(samples) != len(previous[1].rigid_q):
        return None
    guesses = machine.solver.initial_guesses(samples)  # the same PSS model: the error parameters are not its six
    return guesses + (previous[1].rigid_q - guesses) * ratio


def cyclic_twins(geometry: Geometry, grid: int) -> dict[str, str]:
    """For a cyclically symmetric geometry: each Y- and Z-leg parameter's X-leg twin; else ``{}``.

    Symmetric means every parameter has the same value on the three legs (the stiffness
    model is the same for every leg) and the workspace samples of ``grid`` map onto
    themselves under the cyclic permutation of the axes. Then an error on the Y or Z leg
    gives the elastostatic model the discrepancy maxima of the same error on the X leg:
    the mechanism is the same, turned about the (1, 1, 1) axis (``tests/test_elastostatics.py``
    checks the equilibria's symmetry). The rigid least-squares closure hangs the platform
    on the X leg and has no such symmetry.
    """
    legs: dict[tuple, dict[int, str]] = {}
    for name, (field, leg, comp, _unit) in PARAMETERS.items():
        legs.setdefault((field, comp), {})[leg] = name
    for names in legs.values():
        if len({geometry.parameter(names[leg]) for leg in range(3)}) != 1:
            return {}
    samples, _ = reachable_samples(geometry, grid)
    turned = samples[:, [2, 0, 1]]
    distance = np.min(np.linalg.norm(turned[:, None, :] - samples[None, :, :], axis=2), axis=1)
    if np.max(distance) > 1e-12:
        return {}
    return {names[leg]: names[0] for names in legs.values() for leg in (1, 2)}


def _with_rigid_misfit(
    twin: Discrepancy, geometry: Geometry, grid: int, machine: Machine, rigid_starts: np.ndarray | None = None
) -> tuple[Discrepancy, FullModelPoses]:
    """``twin``'s elastostatic figures with ``geometry``'s own rigid closure residual (not symmetric), and those rigid poses."""
    machine.set_geometry(geometry)
    samples, unreachable = reachable_samples(geometry, grid)
    poses = full_model_poses(machine, samples, "rigid", rigid_starts=rigid_starts)
    residual = float(np.max(poses.rigid_residual_m))
    return twin._replace(max_closure_residual_m=residual, postures=len(samples), unreachable=unreachable), poses
