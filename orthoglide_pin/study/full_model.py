"""The full model's answer at many actuator values: rigid or elastostatic closure.

Two closures of the full multibody model (issue 9):

* ``"elastic"``: the unloaded elastostatic equilibrium of the VJM model
  (:attr:`Machine.elastostatics <orthoglide_pin.machine.machine.Machine.elastostatics>`):
  where the rigid loops cannot close, the mechanism closes by deforming, the physical
  answer;
* ``"rigid"``: the least-squares rigid closure of the machine's tree model.

Where the rigid loops close exactly and no load is applied, the elastostatic
equilibrium *is* the rigid closure with every spring at zero (``tests/test_elastostatics.py``
checks it to 1e-12 m). :func:`full_model_poses` uses that: it solves the rigid closure
first (about ten times cheaper) and the elastostatic equilibrium only where the rigid
closure is not exact, warm-started from a predicted deformation (one given per sample,
e.g. a nearby geometry's or the grid row before's, or the previous samples' along a line);
those equilibria are solved side by side (``ElastostaticSolver.solve_many``), except along
a line. ``tests/test_full_model.py`` checks the result against one cold elastostatic solve
per sample.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, NamedTuple

import numpy as np
import pinocchio as pin

from ..closedchain.closure import EXACT_TOLERANCE
from ..errors import ElastostaticError, OrthoglideError
from ..machine.closure import ClosureResult, ClosureSolver
from ..machine.gauges import ExperimentDesign, observations_from_midlines, posture_tcp
from ..machine.machine import Machine
from ..machine.vjm import guess_indices, initial_guess

if TYPE_CHECKING:
    from ..machine.elastostatics import ElastostaticModel

#: The closures of the full model; the first is the default of the report.
CLOSURES = ("elastic", "rigid")


class FullModelPoses(NamedTuple):
    """The full model at N actuator values (SI).

    Attributes:
        tcp: TCP positions (N x 3) [m].
        rotation_rad: Platform rotation angle |log3(R)| (N) [rad].
        rigid_residual_m: Residual of the rigid closure (N) [m]: zero where the rigid
            loops close, the misfit the elastic closure absorbs by deforming elsewhere.
        deformation: Elastostatic configuration minus its PSS guess (N x nq of the VJM
            model; zero rows where the rigid closure is exact; None with the rigid closure
            or where no sample needed the elastostatic equilibrium): a warm start for a
            nearby geometry at the same actuator values.
        elastic_solves: How many samples needed the elastostatic Newton iteration.
        rigid_q: Rigid closures (N x nq of the tree model) [m, rad], NaN rows where the
            rigid closure was not solved: a warm start for a nearby geometry's closures.
        elastic_q: Elastostatic equilibria (N x nq of the VJM model) [m, rad], NaN rows
            where the rigid closure answered; None with the rigid closure. The pose of a
            sample is that of its ``elastic_q`` row where it is finite, else of ``rigid_q``.
    """

    tcp: np.ndarray
    rotation_rad: np.ndarray
    rigid_residual_m: np.ndarray
    deformation: np.ndarray | None
    elastic_solves: int
    rigid_q: np.ndarray | None = None
    elastic_q: np.ndarray | None = None


def check_closure(closure: str) -> str:
    """``closure`` if it is one of :data:`CLOSURES`, else a clear error."""
    if closure not in CLOSURES:
        raise OrthoglideError(f"closure must be one of {', '.join(CLOSURES)}, got {closure!r}")
    return closure


def full_model_poses(
    machine: Machine,
    rhos: np.ndarray,
    closure: str = "elastic",
    deformations: np.ndarray | None = None,
    along_line: bool = False,
    force_elastic: bool = False,
    rigid_residuals: bool = True,
    rigid_starts: np.ndarray | None = None,
    elastic_machine: Machine | None = None,
) -> FullModelPoses:
    """TCP and platform rotation of the full model at each row of ``rhos`` [m].

    Args:
        machine: The machine (at the geometry to evaluate). Its elastostatic model is
            used (and built) only if a rigid closure misses.
        rhos: Actuator values, N x 3 [m] (paper coordinates).
        closure: ``"elastic"`` or ``"rigid"``.
        deformations: Elastic closure: predicted deformation per sample (N x nq of the
            VJM model), e.g. the :attr:`FullModelPoses.deformation` of a nearby
            geometry; default: zero (the PSS guess). The samples' equilibria are solved
            side by side (``ElastostaticSolver.solve_many``).
        along_line: Elastic closure without ``deformations``: the samples follow a line
            (a grid row); each warm start extrapolates the two previous deformations
            (so one solve at a time).
        force_elastic: Elastic closure: solve the elastostatic equilibrium at every
            sample, even where the rigid closure is exact (the reference path of the tests).
        rigid_residuals: Elastic closure: solve the rigid closure at every sample (its
            residual is a result). With False, once a rigid closure misses, the later
            samples go straight to the elastostatic equilibrium (the same answer, without
            the rigid solve) and their ``rigid_residual_m`` is NaN.
        rigid_starts: Warm starts of the rigid closures (N x nq of the tree model, e.g.
            the :attr:`FullModelPoses.rigid_q` of a nearby geometry, NaN rows for none);
            default: the PSS warm start.
        elastic_machine: The machine whose elastostatic model closes the samples the
            rigid loops miss, moved to ``machine``'s geometry at the first miss (a
            study can move a rigid-only ``machine`` through many geometries and this one
            only through those that need it); default: ``machine``.

    Raises:
        ActuatorRangeError, UnreachableError, ClosureError, ElastostaticError: as the
            closures raise them.
    """
    check_closure(closure)
    rhos = np.atleast_2d(np.asarray(rhos, dtype=float))
    n = len(rhos)
    elastic = closure == "elastic"
    solver = machine.solver
    rigid_results = _rigid_closures(solver, rhos, rigid_starts, elastic and not rigid_residuals)
    model, data = solver.model, solver.data
    tcp_id = solver.omodel.frame_id("tcp")
    tcp, angle, residual = np.zeros((n, 3)), np.zeros(n), np.full(n, np.nan)
    rigid_q = np.full((n, model.nq), np.nan)
    need = []  # the samples that need the elastostatic equilibrium
    for k in range(n):
        rigid = rigid_results[k]
        if rigid is not None:
            residual[k], rigid_q[k] = rigid.residual_m, rigid.q
            if not elastic or (rigid.exact and not force_elastic):
                pin.forwardKinematics(model, data, rigid.q)
                placement = pin.updateFramePlacement(model, data, tcp_id)
                tcp[k], angle[k] = placement.translation, math.hypot(*pin.log3(placement.rotation))
                continue
        need.append(k)
    deformation = elastic_q = None
    if need:
        model_e = _elastostatics(machine, elastic_machine)
        deformation, elastic_q = np.zeros((n, model_e.model.nq)), np.full((n, model_e.model.nq), np.nan)
        indices = guess_indices(model_e.vjm)
        guesses = np.array([initial_guess(model_e.vjm, rhos[k], indices) for k in need])  # hold the actuators
        if along_line and deformations is None:
            elastic_q[need] = _along_line(model_e, rhos[need], guesses)
        else:
            starts = guesses if deformations is None else guesses + deformations[need]
            elastic_q[need] = _equilibria(model_e, rhos[need], starts)
        deformation[need] = elastic_q[need] - guesses
        tcp_e = model_e.frame_id("tcp")
        for k in need:
            pin.forwardKinematics(model_e.model, model_e.data, elastic_q[k])
            placement = pin.updateFramePlacement(model_e.model, model_e.data, tcp_e)
            tcp[k], angle[k] = placement.translation, math.hypot(*pin.log3(placement.rotation))
    solves = len(need)
    return FullModelPoses(tcp, angle, residual, deformation, solves, rigid_q, elastic_q)


def _elastostatics(machine: Machine, elastic_machine: Machine | None) -> ElastostaticModel:
    """The elastostatic model of ``machine``'s geometry: ``elastic_machine``'s (moved there) if given."""
    if elastic_machine is None:
        return machine.elastostatics
    elastic_machine.set_geometry(machine.geometry)
    return elastic_machine.elastostatics


def _rigid_closures(solver: ClosureSolver, rhos: np.ndarray, starts: np.ndarray | None, until_a_miss: bool) -> list[ClosureResult | None]:
    """The rigid closures of all samples at once; ``until_a_miss``: None after the first inexact one."""
    if not until_a_miss:
        return solver.solve_many(rhos, starts)  # type: ignore[return-value]
    first = solver.solve_many(rhos[:1], None if starts is None else starts[:1])
    if not first[0].exact or len(rhos) == 1:
        return first + [None] * (len(rhos) - 1)
    results: list[ClosureResult | None] = first + solver.solve_many(rhos[1:], None if starts is None else starts[1:])
    misses = [k for k, result in enumerate(results) if not result.exact]  # type: ignore[union-attr]
    if misses:
        results[misses[0] + 1 :] = [None] * (len(results) - misses[0] - 1)
    return results


def _equilibria(model_e: ElastostaticModel, rhos: np.ndarray, starts: np.ndarray) -> np.ndarray:
    """The unloaded equilibria at ``rhos`` from ``starts``, their Newton iterations side by side
    (:meth:`~orthoglide_pin.closedchain.elastostatics.ElastostaticSolver.solve_many`)."""
    try:
        return np.array([eq.q for eq in model_e.solver.solve_many(starts)])
    except ElastostaticError:  # name the sample that fails: one at a time
        return np.array([_equilibrium(model_e, rho, start) for rho, start in zip(rhos, starts)])


def _along_line(model_e: ElastostaticModel, rhos: np.ndarray, guesses: np.ndarray) -> np.ndarray:
    """The unloaded equilibria along a line of samples, each warm-started by extrapolating the two previous deformations."""
    out = np.empty_like(guesses)
    for k, (rho, guess) in enumerate(zip(rhos, guesses)):
        start = guess
        if k >= 2:
            start = guess + 2.0 * (out[k - 1] - guesses[k - 1]) - (out[k - 2] - guesses[k - 2])
        elif k == 1:
            start = guess + (out[0] - guesses[0])
        out[k] = _equilibrium(model_e, rho, start)
    return out


def _equilibrium(model_e: ElastostaticModel, rho: np.ndarray, start: np.ndarray) -> np.ndarray:
    """The unloaded equilibrium at ``rho`` from ``start`` (the equilibrium only: ElastostaticModel.solve also derives forces)."""
    try:
        return model_e.solver.solve(start).q
    except ElastostaticError as exc:
        raise ElastostaticError(f"rho = {np.round(rho * 1e3, 6).tolist()} mm: {exc}") from None


def full_model_observations(
    machine: Machine,
    design: ExperimentDesign | None = None,
    closure: str = "elastic",
    known: tuple[np.ndarray, FullModelPoses] | None = None,
    elastic_machine: Machine | None = None,
) -> np.ndarray:
    """The observations of ``design`` (default: the paper's twelve readings) by the full model [m].

    Rigid: :meth:`Machine.readings`. Elastic: the midline ends of the elastostatic
    equilibrium at the design's postures (the rigid ones where the rigid loops close).
    ``known``: actuator values (N x 3) [m] and their :func:`full_model_poses` (elastic, on
    this machine at its current geometry): a design posture commanded at one of those
    values takes its configuration from there instead of closing the loops again.
    ``elastic_machine``: as in :func:`full_model_poses`.
    """
    check_closure(closure)
    design = design or machine.design
    if closure == "rigid":
        return machine.readings(design).readings
    nominal = machine.nominal_pss
    solver = machine.solver
    midlines = {}
    frames = [f"{leg}_{end}" for leg in "xyz" for end in "BC"]
    for key in design.postures:
        rho = nominal.inverse_kinematics(posture_tcp(key))
        q_rigid, q_elastic = _known_configuration(known, rho)
        if q_rigid is None and q_elastic is None:
            rigid = solver.solve(rho)
            if rigid.exact:
                q_rigid = rigid.q
            else:
                q_elastic = _elastostatics(machine, elastic_machine).solve(rho).q
        if q_elastic is None:
            model, data, frame_id = solver.model, solver.data, solver.omodel.frame_id
            q = q_rigid
        else:
            model_e = _elastostatics(machine, elastic_machine)
            model, data, frame_id = model_e.model, model_e.data, model_e.frame_id
            q = q_elastic
        pin.framesForwardKinematics(model, data, q)
        ends = [data.oMf[frame_id(f)].translation.copy() for f in frames]
        midlines[key] = {i: (ends[2 * i], ends[2 * i + 1]) for i in range(3)}
    return observations_from_midlines(design, midlines)


def _known_configuration(known: tuple[np.ndarray, FullModelPoses] | None, rho: np.ndarray) -> tuple[np.ndarray | None, np.ndarray | None]:
    """(rigid closure, elastostatic equilibrium) of ``known`` at exactly ``rho``, the one that gave the pose; (None, None) if unknown."""
    if known is None or known[1].rigid_q is None:
        return None, None
    rhos, poses = known
    rows = np.flatnonzero(np.all(rhos == rho, axis=1))
    if rows.size == 0:
        return None, None
    k = int(rows[0])
    if poses.elastic_q is not None and np.isfinite(poses.elastic_q[k, 0]):
        return None, poses.elastic_q[k]
    exact = poses.rigid_residual_m[k] < EXACT_TOLERANCE  # False for NaN (not solved)
    return (poses.rigid_q[k], None) if exact else (None, None)


__all__ = ["CLOSURES", "FullModelPoses", "check_closure", "full_model_observations", "full_model_poses"]
