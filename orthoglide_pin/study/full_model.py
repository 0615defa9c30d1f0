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
closure is not exact, warm-started from a predicted deformation (the previous sample's
along a line of samples, or one given per sample). ``tests/test_full_model.py`` checks
the result against one cold elastostatic solve per sample.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import pinocchio as pin

from ..errors import ElastostaticError, OrthoglideError
from ..machine.gauges import ExperimentDesign, observations_from_midlines, posture_tcp
from ..machine.machine import Machine
from ..machine.pss import PSSModel
from ..machine.vjm import initial_guess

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
            model; zero rows where the rigid closure is exact or with the rigid closure):
            a warm start for a nearby geometry at the same actuator values.
        elastic_solves: How many samples needed the elastostatic Newton iteration.
    """

    tcp: np.ndarray
    rotation_rad: np.ndarray
    rigid_residual_m: np.ndarray
    deformation: np.ndarray | None
    elastic_solves: int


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
) -> FullModelPoses:
    """TCP and platform rotation of the full model at each row of ``rhos`` [m].

    Args:
        machine: The machine (at the geometry to evaluate).
        rhos: Actuator values, N x 3 [m] (paper coordinates).
        closure: ``"elastic"`` or ``"rigid"``.
        deformations: Elastic closure: predicted deformation per sample (N x nq of the
            VJM model), e.g. the :attr:`FullModelPoses.deformation` of a nearby
            geometry; default: zero (the PSS guess).
        along_line: Elastic closure without ``deformations``: the samples follow a line
            (a grid row); each warm start extrapolates the two previous deformations.
        force_elastic: Elastic closure: solve the elastostatic equilibrium at every
            sample, even where the rigid closure is exact (the reference path of the tests).
        rigid_residuals: Elastic closure: solve the rigid closure at every sample (its
            residual is a result). With False, once a rigid closure misses, the later
            samples go straight to the elastostatic equilibrium (the same answer, without
            the rigid solve) and their ``rigid_residual_m`` is NaN.

    Raises:
        ActuatorRangeError, UnreachableError, ClosureError, ElastostaticError: as the
            closures raise them.
    """
    check_closure(closure)
    rhos = np.atleast_2d(np.asarray(rhos, dtype=float))
    n = len(rhos)
    solver = machine.solver
    model, data = solver.model, solver.model.createData()
    tcp_id = solver.omodel.frame_id("tcp")
    tcp, angle, residual = np.zeros((n, 3)), np.zeros(n), np.zeros(n)
    elastic = closure == "elastic"
    model_e = machine.elastostatics if elastic else None
    deformation = np.zeros((n, model_e.model.nq)) if model_e is not None else None
    tcp_e = model_e.frame_id("tcp") if model_e is not None else 0
    solves = 0
    skip_rigid = False  # elastic, rigid_residuals=False, after the first rigid miss
    for k, rho in enumerate(rhos):
        if skip_rigid:
            residual[k] = np.nan
        else:
            rigid = solver.solve(rho)
            residual[k] = rigid.residual_m
            if model_e is None or (rigid.exact and not force_elastic):
                pin.forwardKinematics(model, data, rigid.q)
                placement = pin.updateFramePlacement(model, data, tcp_id)
                tcp[k], angle[k] = placement.translation, np.linalg.norm(pin.log3(placement.rotation))
                continue
            skip_rigid = not rigid_residuals and not rigid.exact
        guess = initial_guess(model_e.vjm, rho)  # holds the actuators; deformations leave them at zero
        if deformations is not None:
            start = guess + deformations[k]
        elif along_line and k >= 2 and solves >= 2:
            start = guess + 2.0 * deformation[k - 1] - deformation[k - 2]  # type: ignore[index]
        elif along_line and k >= 1 and solves >= 1:
            start = guess + deformation[k - 1]  # type: ignore[index]
        else:
            start = guess
        # The equilibrium only (ElastostaticModel.solve also derives the internal forces).
        try:
            q = model_e.solver.solve(start).q
        except ElastostaticError as exc:
            raise ElastostaticError(f"rho = {np.round(rho * 1e3, 6).tolist()} mm: {exc}") from None
        solves += 1
        deformation[k] = q - guess  # type: ignore[index]
        pin.forwardKinematics(model_e.model, model_e.data, q)
        placement = pin.updateFramePlacement(model_e.model, model_e.data, tcp_e)
        tcp[k], angle[k] = placement.translation, np.linalg.norm(pin.log3(placement.rotation))
    return FullModelPoses(tcp, angle, residual, deformation, solves)


def full_model_observations(machine: Machine, design: ExperimentDesign | None = None, closure: str = "elastic") -> np.ndarray:
    """The observations of ``design`` (default: the paper's twelve readings) by the full model [m].

    Rigid: :meth:`Machine.readings`. Elastic: the midline ends of the elastostatic
    equilibrium at the design's postures (the rigid ones where the rigid loops close).
    """
    check_closure(closure)
    design = design or machine.design
    if closure == "rigid":
        return machine.readings(design).readings
    nominal = PSSModel.from_geometry(machine.geometry.nominal())
    solver = machine.solver
    model_e = machine.elastostatics
    midlines = {}
    frames = [f"{leg}_{end}" for leg in "xyz" for end in "BC"]
    for key in design.postures:
        rho = nominal.inverse_kinematics(posture_tcp(key))
        rigid = solver.solve(rho)
        if rigid.exact:
            model, data = solver.model, solver.model.createData()
            pin.framesForwardKinematics(model, data, rigid.q)
            ends = [data.oMf[solver.omodel.frame_id(f)].translation.copy() for f in frames]
        else:
            result = model_e.solve(rho)
            model, data = model_e.model, model_e.data
            pin.framesForwardKinematics(model, data, result.q)
            ends = [data.oMf[model_e.frame_id(f)].translation.copy() for f in frames]
        midlines[key] = {i: (ends[2 * i], ends[2 * i + 1]) for i in range(3)}
    return observations_from_midlines(design, midlines)


__all__ = ["CLOSURES", "FullModelPoses", "check_closure", "full_model_observations", "full_model_poses"]
