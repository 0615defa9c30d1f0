"""Gauge readings of the elastostatic model and their exact Jacobian w.r.t. geometric parameters.

The readings come from the elastostatic equilibria (:mod:`orthoglide_pin.machine.elastostatics`)
at the design's postures: the legs' midline ends are the frames ``<leg>_B`` and ``<leg>_C``
of the VJM model, and the observations follow from them as for the rigid model
(:func:`~orthoglide_pin.machine.gauges.observations_from_midlines`).

**Gauge force.** With a gauge force ``F`` each raw reading is taken with its gauge pressing
on bar 1 of its leg along the gauge's +axis (one gauge at a time, the convention of
:func:`orthoglide_pin.study.gauge_force.reading_bias`): the reading is the unloaded midline
reading plus the yield of the touched point, ``e_d . (x(loaded) - x(unloaded))``, both
equilibria solved in full (not linearised). The touched point is a bar node at the fraction
``1/2 + s / L`` of the bar (``s`` the posture's stroke along the leg's axis, see
:func:`~orthoglide_pin.study.gauge_force.contact_fractions`).

**Jacobian.** An equilibrium solves the KKT conditions :math:`F(q, \\lambda; p) = 0`
(:meth:`~orthoglide_pin.closedchain.elastostatics.ElastostaticSolver.kkt_residual`). By the
implicit function theorem

.. math::

    \\begin{pmatrix} H & A_f^T \\\\ A_f & 0 \\end{pmatrix}
    \\begin{pmatrix} \\partial q_f / \\partial p \\\\ \\partial \\lambda / \\partial p \\end{pmatrix}
    = - \\frac{\\partial F}{\\partial p}\\Big|_{q, \\lambda}, \\qquad
    \\frac{\\mathrm d x}{\\mathrm d p} = J_x \\frac{\\partial q}{\\partial p} + \\frac{\\partial x}{\\partial p}\\Big|_q

(:meth:`~orthoglide_pin.closedchain.elastostatics.ElastostaticSolver.sensitivity` solves the
KKT matrix for all columns, with the exact Hessian of the Lagrangian). The partials at fixed
``(q, lambda)`` -- of the KKT residual and of the frames' positions -- are central differences on
the equilibrium's own VJM model (a machine's, with :func:`elastic_reading_sensitivity`), moved in place
to ``p + h`` then ``p - h`` (:data:`PARAMETER_STEP`) and moved back at the end: a smooth closed-form
map of ``p`` (joint placements, anchors, spring stiffnesses; no solve inside), so the
difference's error is its truncation (order ``h^2``) plus rounding (order ``eps |F| / h``).
Measured on the prototype and on a tilted actuator axis: steps of 1e-4 and 1e-5 give Jacobians
within 2e-12 m/m of each other (1e-3: 1.5e-11; 1e-6 and 1e-7: 2e-11 and 3e-10, rounding), for
entries of 0.05 to 0.3 m/m.
"""

from __future__ import annotations

import weakref
from collections.abc import Callable, Iterator, Sequence
from contextlib import ExitStack, contextmanager
from typing import NamedTuple

import numpy as np
import pinocchio as pin

from ..closedchain.elastostatics import NO_LOAD, Loads
from ..errors import OrthoglideError
from ..machine.elastostatics import ElastostaticModel, ElastostaticResult, make_loads
from ..machine.gauges import (
    ZERO,
    Crossing,
    ExperimentDesign,
    Midlines,
    observations_from_midlines,
    observations_jacobian_from_midlines,
    paper_design,
    posture_tcp,
)
from ..machine.geometry import SIX_PARAMETERS, Geometry
from ..machine.machine import Machine
from ..machine.pss import PSSModel
from ..machine.vjm import UNIT_FACTORS, SpringFactors
from .gauge_force import contact_fractions, gauge_node_model
from .measurement_model import MeasurementModel, MeasurementModelError
from .sensitivity import resolve_parameters

#: Step of the central differences in the geometric parameters at fixed (q, lambda) [m or rad].
PARAMETER_STEP = 1e-5
#: Multipliers below which an unloaded equilibrium's geometric stiffness is left out [N, N m]:
#: it is ``|lambda|`` times the constraints' curvature (about 1/(0.01 m) at most), under 1e-7 N/m
#: next to spring stiffnesses above 1e3 N/m.
NEGLIGIBLE_MULTIPLIER_N = 1e-9
_MIDLINE_FRAMES = tuple(f"{leg}_{end}" for leg in "xyz" for end in "BC")


class GaugeForceError(OrthoglideError, ValueError):
    """A gauge force that the elastostatic readings cannot model (negative, or a reading off a leg's axis)."""


class _Models:
    """The VJM model of a sensitivity's geometry: a machine's own, or one built here on first use.

    The partials at fixed ``(q, lambda)`` need the model at ``p +- h``: it is this same model,
    moved there in place and moved back (:meth:`perturbed`), not a spare model.
    """

    def __init__(
        self, geometry: Geometry, factors: SpringFactors, bar_nodes: tuple[float, ...], model: ElastostaticModel | None = None
    ) -> None:
        self.geometry = geometry
        self.factors = factors
        self.bar_nodes = bar_nodes
        self._model = model

    @property
    def base(self) -> ElastostaticModel:
        """The model of the geometry."""
        if self._model is None:
            self._model = ElastostaticModel(self.geometry, factors=self.factors, bar_nodes=self.bar_nodes)
        return self._model

    def set_geometry(self, geometry: Geometry) -> None:
        self.geometry = geometry
        if self._model is not None:
            self._model.set_geometry(geometry)

    @contextmanager
    def perturbed(self) -> Iterator[Callable[[Geometry], ElastostaticModel]]:
        """``move(geometry)`` moves the model in place; on leaving, the model is moved back to the geometry.

        The move back replays the construction code on the model's own geometry: it is again
        that model, placements, anchors and springs bit for bit (a model as built may change in
        the last bit of a merged inertia; ``tests/test_one_vjm_per_machine.py``).
        """
        model = self.base
        original = model.geometry

        def move(geometry: Geometry) -> ElastostaticModel:
            model.set_geometry(geometry)
            return model

        try:
            yield move
        finally:
            model.set_geometry(original)


class _Posture(NamedTuple):
    """An equilibrium, its loads and the models it belongs to (for the sensitivity)."""

    result: ElastostaticResult
    loads: Loads
    models: _Models


class ElasticReadingSensitivity:
    """Readings of the elastostatic model at a geometry and their exact parameter Jacobian.

    The midlines come from the VJM model of the geometry; with a gauge force, the yields come
    from a second VJM model with bar nodes where the gauges touch (unloaded and pressed
    equilibria in that model).

    Args:
        geometry: The geometry (its ``stiffness`` section gives the springs).
        gauge_force_N: Force of each gauge on bar 1 of its leg [N] (0: weightless gauges).
        factors: Factors on the springs (stiffness-ratio studies; with a ``machine``, its
            elastostatic model's).
        step: Step of the central differences of the partials at fixed ``(q, lambda)`` [m or rad].
        machine: A machine at ``geometry`` whose VJM models to use (its elastostatic model,
            and :func:`~orthoglide_pin.study.gauge_force.gauge_node_model` for a gauge force)
            instead of building them; the partials move them in place and back. Move the
            machine, not the sensitivity (see :func:`elastic_reading_sensitivity`).

    Raises:
        GaugeForceError: a negative or non-finite gauge force.
        OrthoglideError: a machine at another geometry.
    """

    def __init__(
        self,
        geometry: Geometry,
        gauge_force_N: float = 0.0,
        factors: SpringFactors = UNIT_FACTORS,
        step: float = PARAMETER_STEP,
        machine: Machine | None = None,
    ) -> None:
        force = float(gauge_force_N)
        if not (np.isfinite(force) and force >= 0.0):
            raise GaugeForceError(f"the gauge force must be a finite, non-negative force [N], got {gauge_force_N}")
        # weak: the sensitivity is kept with its machine (a WeakKeyDictionary whose values must not hold their key)
        self._machine = None if machine is None else weakref.ref(machine)
        self._check_machine(geometry)
        own = None if machine is None else machine.elastostatics
        self.gauge_force_N = force
        self.factors = factors if own is None else own.factors
        self.step = float(step)
        self._midline_models = _Models(geometry, self.factors, (), own)
        self._node_models: _Models | None = None
        self._adopt(geometry)

    def _check_machine(self, geometry: Geometry) -> None:
        machine = None if self._machine is None else self._machine()
        if machine is not None and machine.geometry != geometry:
            raise OrthoglideError("a machine's elastic reading sensitivity follows the machine: move the machine (set_geometry)")

    def _adopt(self, geometry: Geometry) -> None:
        self.geometry = geometry
        self._fractions = contact_fractions(geometry) if self.gauge_force_N else {}
        self.bar_nodes = tuple(sorted(set(self._fractions.values())))
        self._nominal = PSSModel.from_geometry(geometry.nominal())
        self._postures: dict[tuple[float, float, float], _Posture] = {}
        self._node_postures: dict[tuple[float, float, float], _Posture] = {}
        self._pressed: dict[Crossing, _Posture] = {}

    def set_geometry(self, geometry: Geometry) -> None:
        """Move to another geometry: the VJM models are updated in place (no build), the equilibria dropped.

        A geometry whose gauge contact points differ (other ``L`` or actuator limits, with a
        gauge force) gets a new bar-node model.
        """
        if geometry == self.geometry:
            return
        self._check_machine(geometry)
        nodes = self.bar_nodes
        self._adopt(geometry)
        self._midline_models.set_geometry(geometry)
        if self._node_models is not None:
            if self.bar_nodes != nodes:
                self._node_models = None
            else:
                self._node_models.set_geometry(geometry)

    @property
    def model(self) -> ElastostaticModel:
        """The VJM model of the geometry (midline ends ``<leg>_B``, ``<leg>_C``)."""
        return self._midline_models.base

    @property
    def node_models(self) -> _Models:
        """The VJM models with bar nodes where the gauges touch (a gauge force only)."""
        if self._node_models is None:
            machine = None if self._machine is None else self._machine()
            own = None if machine is None else gauge_node_model(machine)
            self._node_models = _Models(self.geometry, self.factors, self.bar_nodes, own)
        return self._node_models

    # ---- equilibria -------------------------------------------------------------
    def posture(self, key: tuple[float, float, float]) -> ElastostaticResult:
        """The unloaded equilibrium at the posture of commanded TCP ``key`` [m] (cached)."""
        return self._posture(key).result

    def _posture(self, key: tuple[float, float, float], nodes: bool = False) -> _Posture:
        cache, models = (self._node_postures, self.node_models) if nodes else (self._postures, self._midline_models)
        if key not in cache:
            rho = self._nominal.inverse_kinematics(posture_tcp(key))
            cache[key] = _Posture(models.base.solve(rho, posture=_label(key)), NO_LOAD, models)
        return cache[key]

    def _contact_frame(self, crossing: Crossing) -> str:
        """Bar-1 node the gauge of ``crossing`` touches (its leg slid by the posture's stroke)."""
        stroke = crossing.tcp[crossing.leg]
        if any(v != 0.0 for k, v in enumerate(crossing.tcp) if k != crossing.leg) or crossing.fraction != 0.5:
            raise GaugeForceError(
                "the gauge force is modelled for gauges at the leg's middle and postures along the leg's axis only "
                f"(reading at TCP {np.round(np.array(crossing.tcp) * 1e3, 6).tolist()} mm, fraction {crossing.fraction:g})"
            )
        where = 0.5 + stroke / self.geometry.L
        nodes = [j for j, f in enumerate(self.bar_nodes) if abs(f - where) < 1e-12]
        if not nodes:
            raise GaugeForceError(f"a stroke of {stroke * 1e3:g} mm is not a Max/Min posture of the geometry: no bar node there")
        return f"{'xyz'[crossing.leg]}_bar1_node{nodes[0] + 1}"

    def _pressed_equilibrium(self, crossing: Crossing) -> _Posture:
        """Equilibrium at the crossing's posture with its gauge pressing on bar 1 (bar-node model)."""
        if crossing not in self._pressed:
            force = np.zeros(3)
            force[crossing.direction] = self.gauge_force_N
            loads = make_loads(point_forces=[(self._contact_frame(crossing), force)])
            free = self._posture(crossing.tcp, nodes=True)
            result = free.models.base.solve(free.result.rho, loads, q0=np.asarray(free.result.q), posture=_label(crossing.tcp))
            self._pressed[crossing] = _Posture(result, loads, free.models)
        return self._pressed[crossing]

    # ---- readings -------------------------------------------------------------------
    def midlines(self, design: ExperimentDesign) -> Midlines:
        """Midline ends ``{posture key: {leg axis: (B, C)}}`` of the unloaded equilibria [m]."""
        out: Midlines = {}
        for key in design.postures:
            ends = _positions(self.model, self.posture(key).q, _MIDLINE_FRAMES)
            out[key] = {i: (ends[2 * i], ends[2 * i + 1]) for i in range(3)}
        return out

    def gauge_yields(self, design: ExperimentDesign) -> np.ndarray:
        """Per raw reading of the design, the touched point's yield along the gauge's axis [m]."""
        if not self.gauge_force_N:
            return np.zeros(len(design.crossings))
        model = self.node_models.base
        out = []
        for c in design.crossings:
            frame = (self._contact_frame(c),)
            pressed = _positions(model, self._pressed_equilibrium(c).result.q, frame)[0]
            free = _positions(model, self._posture(c.tcp, nodes=True).result.q, frame)[0]
            out.append(pressed[c.direction] - free[c.direction])
        return np.array(out)

    def readings(self, design: ExperimentDesign | None = None) -> np.ndarray:
        """Observations of ``design`` (default: the paper's twelve readings) [m]."""
        design = design or paper_design(self.geometry)
        if self.gauge_force_N:
            for c in design.crossings:
                self._contact_frame(c)  # refuse a gauge the force cannot be modelled for before solving
        return observations_from_midlines(design, self.midlines(design)) + design.combination @ self.gauge_yields(design)

    # ---- Jacobian -----------------------------------------------------------------------
    def jacobian(
        self,
        names: Sequence[str] | str = SIX_PARAMETERS,
        design: ExperimentDesign | None = None,
        exact_yields: bool = True,
        exact: bool = True,
    ) -> np.ndarray:
        """d(observations)/d(parameters), (observations x len(names)), SI (m/m, m/rad).

        Args:
            names: Parameter names (or a set name, see :func:`~orthoglide_pin.study.sensitivity.resolve_parameters`).
            design: The observations (default: the paper's twelve readings).
            exact_yields: With a gauge force, the yields' part with the exact Hessian of the
                Lagrangian (else ``H = K`` for the pressed equilibria: about 1e-7 m/m off at
                1 N, measured, of a part of 3e-5 m/m; ten times faster, for a fit's iterations).
            exact: False: ``H = K`` everywhere (the springs' stiffness alone, the old
                approximation; for comparison only: 3.5e-6 m/m off on a 0.1 deg axis tilt).
        """
        names = resolve_parameters(names if isinstance(names, str) else tuple(names))
        design = design or paper_design(self.geometry)
        cases = [(self._posture(key), _MIDLINE_FRAMES) for key in design.postures]
        if self.gauge_force_N:
            for c in design.crossings:
                frame = (self._contact_frame(c),)
                cases += [(self._pressed_equilibrium(c), frame), (self._posture(c.tcp, nodes=True), frame)]
        hessian = [exact] * len(design.postures) + [exact and exact_yields] * (len(cases) - len(design.postures))
        derivatives = self.frame_jacobians(cases, names, hessian)
        mid: Midlines = {}
        for key, ends in zip(design.postures, derivatives):
            mid[key] = {i: (ends[2 * i][0], ends[2 * i][1], ends[2 * i + 1][0], ends[2 * i + 1][1]) for i in range(3)}
        J = observations_jacobian_from_midlines(design, mid)
        if self.gauge_force_N:
            pairs = derivatives[len(design.postures) :]
            rows = [
                pressed[0][1][c.direction] - free[0][1][c.direction] for c, pressed, free in zip(design.crossings, pairs[::2], pairs[1::2])
            ]
            J = J + design.combination @ np.array(rows)
        return J

    def tcp_jacobian(self, names: Sequence[str] | str, key: tuple[float, float, float] = ZERO) -> np.ndarray:
        """d(TCP)/d(parameters) (3 x len(names), SI) at the unloaded posture of commanded TCP ``key``."""
        names = resolve_parameters(names if isinstance(names, str) else tuple(names))
        return self.frame_jacobians([(self._posture(key), ("tcp",))], names)[0][0][1]

    def frame_jacobians(
        self, cases: Sequence[tuple[_Posture, Sequence[str]]], names: tuple[str, ...], exact: Sequence[bool] | None = None
    ) -> list[list[tuple[np.ndarray, np.ndarray]]]:
        """Per case (an equilibrium and some frames), per frame: position [m] and its 3 x k
        derivative w.r.t. the parameters, the actuators held.

        ``exact`` (per case, default all): the sensitivity with the exact Hessian of the
        Lagrangian; it is ``K`` anyway at an unloaded equilibrium whose multipliers are below
        :data:`NEGLIGIBLE_MULTIPLIER_N` (the geometric stiffness, ``|lambda|`` times the
        constraints' curvature, is then below 1e-10 of the springs').

        Each model set's own model is moved in place to ``p + h``, then ``p - h``, one
        parameter after the other, and moved back at the end (:meth:`_Models.perturbed`).
        """
        dF, dx_fixed = self._fixed_partials(cases, names)
        out = []
        for (posture, frames), F, x, full in zip(cases, dF, dx_fixed, exact or [True] * len(cases)):
            base = posture.models.base
            model, data = base.model, base.data
            eq = posture.result.equilibrium
            q = np.asarray(eq.q)
            full = full and (not posture.loads.is_zero or float(np.max(np.abs(eq.multipliers), initial=0.0)) > NEGLIGIBLE_MULTIPLIER_N)
            dq, _ = base.solver.sensitivity(eq, posture.loads, residual_derivative=F, exact=full)
            pin.computeJointJacobians(model, data, q)
            pin.updateFramePlacements(model, data)
            ends = []
            for frame, fixed in zip(frames, x):
                fid = base.frame_id(frame)
                J = np.reshape(pin.getFrameJacobian(model, data, fid, pin.LOCAL_WORLD_ALIGNED), (6, model.nv))[:3]
                ends.append((data.oMf[fid].translation.copy(), J @ dq + fixed))
            out.append(ends)
        return out

    def _fixed_partials(
        self, cases: Sequence[tuple[_Posture, Sequence[str]]], names: tuple[str, ...]
    ) -> tuple[list[np.ndarray], list[np.ndarray]]:
        """Per case, ``d kkt_residual / dp`` and ``d(frame positions) / dp`` at fixed ``(q, lambda)``
        (central differences on the cases' own models, moved in place and moved back)."""
        k = len(names)
        dF = [np.empty((c.models.base.solver.n_free + c.models.base.solver.n_rows, k)) for c, _ in cases]
        dx_fixed = [np.empty((len(frames), 3, k)) for _, frames in cases]
        groups = list({id(c.models): c.models for c, _ in cases}.values())
        with ExitStack() as stack:
            movers = {id(m): stack.enter_context(m.perturbed()) for m in groups}
            for j, name in enumerate(names):
                value = self.geometry.parameter(name)
                for sign in (1.0, -1.0):
                    perturbed = self.geometry.with_parameter(name, value + sign * self.step)
                    moved = {key: move(perturbed) for key, move in movers.items()}
                    weight = sign / (2.0 * self.step)
                    for (posture, frames), F, x in zip(cases, dF, dx_fixed):
                        model = moved[id(posture.models)]
                        eq = posture.result.equilibrium
                        q = np.asarray(eq.q)
                        contribution_F = weight * model.solver.kkt_residual(q, eq.multipliers, posture.loads)
                        contribution_x = weight * _positions(model, q, frames)
                        if sign > 0.0:
                            F[:, j], x[:, :, j] = contribution_F, contribution_x
                        else:
                            F[:, j] += contribution_F
                            x[:, :, j] += contribution_x
        return dF, dx_fixed


#: Per machine, its elastic reading sensitivities by gauge force (models kept across geometries).
_BY_MACHINE: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def elastic_reading_sensitivity(machine: Machine, gauge_force_N: float = 0.0) -> ElasticReadingSensitivity:
    """The elastic reading sensitivity at a machine's current geometry.

    Kept with the machine (one per gauge force) and moved in place to the machine's geometry
    on each call. It uses the machine's own VJM models (its elastostatic model, and its gauge
    node model with a gauge force), so that a fit through many geometries builds none.
    """
    force = float(gauge_force_N)
    kept = _BY_MACHINE.setdefault(machine, {})
    sensitivity = kept.get(force)
    if sensitivity is None:
        sensitivity = kept[force] = ElasticReadingSensitivity(machine.geometry, force, machine=machine)
    else:
        sensitivity.set_geometry(machine.geometry)
    return sensitivity


def _elastic_measurement(measurement: MeasurementModel, geometry: Geometry, machine: Machine | None) -> ElasticReadingSensitivity:
    if measurement.gauge_model != "midline":
        raise MeasurementModelError(
            f"the elastic closure models midline gauges only, not {measurement.gauge_model}: use --closure rigid for these readings"
        )
    measurement.check_geometry(geometry)
    if machine is None:
        return ElasticReadingSensitivity(geometry, measurement.gauge_force)
    machine.set_geometry(geometry)
    return elastic_reading_sensitivity(machine, measurement.gauge_force)


def measurement_readings(measurement: MeasurementModel, geometry: Geometry, machine: Machine | None = None) -> np.ndarray:
    """The readings [m] a measurement gives on ``geometry`` by the elastostatic model, its gauge force included.

    ``machine``: a machine to move to ``geometry`` (in place) and keep the sensitivity in.

    Raises:
        MeasurementModelError: bar-surface gauges (the elastic readings are midline ones), or
            readings taken at other strokes than the geometry's postures.
    """
    return _elastic_measurement(measurement, geometry, machine).readings(measurement.design(geometry))


def measurement_jacobian(
    measurement: MeasurementModel,
    geometry: Geometry,
    names: Sequence[str] | str,
    machine: Machine | None = None,
    exact_yields: bool = True,
) -> np.ndarray:
    """d(readings)/d(parameters) of :func:`measurement_readings`, SI (observations x k);
    ``exact_yields``: see :meth:`ElasticReadingSensitivity.jacobian`."""
    return _elastic_measurement(measurement, geometry, machine).jacobian(names, measurement.design(geometry), exact_yields)


def _positions(model: ElastostaticModel, q: np.ndarray, frames: Sequence[str]) -> np.ndarray:
    pin.framesForwardKinematics(model.model, model.data, q)
    return np.array([model.data.oMf[model.frame_id(f)].translation for f in frames])


def _label(key: tuple[float, float, float]) -> str:
    return f"posture at commanded TCP {np.round(np.array(key) * 1e3, 6).tolist()} mm"


__all__ = [
    "ElasticReadingSensitivity",
    "GaugeForceError",
    "PARAMETER_STEP",
    "elastic_reading_sensitivity",
    "measurement_jacobian",
    "measurement_readings",
]
