"""The over-constrained comparison, redone with the elastostatic model.

For each error parameter beyond the paper's assumptions (at 0.1 mm or 0.1 deg by
default), the PSS model's TCP prediction is compared with the full model's TCP over the
workspace samples of :mod:`orthoglide_pin.study.comparison` (where the legs assemble), twice: the rigid
least-squares closure (today's full model) and the elastostatic equilibrium (the
mechanism closes by deforming). The elastostatic figure is repeated for several
stiffness-ratio variations (bars stiffer in bending or axially, actuators softer or
stiffer): a conclusion that survives them does not hang on the assumed stiffness data.
The preload each error causes (no external load) is the largest internal force: cut
forces, actuator and bar axial forces.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ..machine.elastostatics import ElastostaticModel
from ..machine.geometry import ERROR_PARAMETERS, PROTOTYPE, Geometry, from_boundary, parameter_unit
from ..machine.machine import Machine
from ..machine.pss import PSSModel
from ..machine.vjm import SpringFactors
from .comparison import discrepancy, reachable_samples

#: Stiffness-ratio variations: name -> factors on the default springs.
VARIATIONS: tuple[tuple[str, SpringFactors], ...] = (
    ("default", SpringFactors()),
    ("bars 10x stiffer in bending", SpringFactors(bar_bending=10.0)),
    ("bars 10x stiffer axially", SpringFactors(bar_axial=10.0)),
    ("actuators 10x softer", SpringFactors(actuator=0.1)),
    ("actuators 10x stiffer", SpringFactors(actuator=10.0)),
)


class ElasticEffect(NamedTuple):
    """One error parameter: rigid and elastostatic TCP discrepancies, preload (SI).

    Attributes:
        parameter: Error parameter name.
        magnitude: Its value, boundary units.
        unit: ``mm`` or ``deg``.
        rigid_tcp_m: Largest TCP distance, rigid least-squares closure vs PSS [m].
        elastic_tcp_m: The same with the elastostatic closure, per variation [m].
        elastic_orientation_rad: Largest platform rotation, elastostatic, default stiffness [rad].
        preload_N: Largest internal force with no load (cuts, actuators, bars), default stiffness [N].
        preload_energy_J: Largest elastic energy with no load, default stiffness [J].
    """

    parameter: str
    magnitude: float
    unit: str
    rigid_tcp_m: float
    elastic_tcp_m: dict[str, float]
    elastic_orientation_rad: float
    preload_N: float
    preload_energy_J: float

    def to_boundary(self) -> dict:
        """One JSON-ready row (mm, mrad, N, J)."""
        values = list(self.elastic_tcp_m.values())
        return {
            "parameter": self.parameter,
            "magnitude": self.magnitude,
            "unit": self.unit,
            "rigid_tcp_mm": self.rigid_tcp_m * 1e3,
            "elastic_tcp_mm": {k: v * 1e3 for k, v in self.elastic_tcp_m.items()},
            "elastic_tcp_spread_mm": [min(values) * 1e3, max(values) * 1e3],
            "elastic_orientation_mrad": self.elastic_orientation_rad * 1e3,
            "preload_N": self.preload_N,
            "preload_energy_J": self.preload_energy_J,
        }


def _elastic_discrepancy(model: ElastostaticModel, samples: np.ndarray, predicted: np.ndarray) -> tuple[float, float, float, float]:
    """The figures of one variation over the samples (their equilibria solved side by side, from the PSS warm starts)."""
    tcp = angle = force = energy = 0.0
    for r, p_pss in zip(model.solve_many(samples), predicted):
        tcp = max(tcp, float(np.linalg.norm(r.tcp - p_pss)))
        angle = max(angle, float(np.linalg.norm(r.platform_rotation_rad)))
        forces = [np.linalg.norm(c.force_N) for c in r.cut_wrenches] + [abs(f) for f in r.actuator_forces_N]
        forces += [abs(f) for f in r.bar_axial_forces_N.values()]
        force = max(force, max(forces))
        energy = max(energy, r.elastic_energy_J)
    return tcp, angle, force, energy


def elastostatic_comparison(
    base: Geometry = PROTOTYPE,
    parameters: tuple[str, ...] = ERROR_PARAMETERS,
    magnitudes: dict[str, float] | None = None,
    grid: int = 3,
    variations: tuple[tuple[str, SpringFactors], ...] = VARIATIONS,
    machine: Machine | None = None,
) -> list[ElasticEffect]:
    """Rigid and elastostatic discrepancies of each error parameter, with the stiffness variations.

    ``machine``: a machine to move (in place) through the error geometries, its rigid
    closure for the rigid figures and its elastostatic model (spring factors changed in
    place, and set back at the end) for the elastostatic ones; default: one built here.
    """
    magnitudes = magnitudes or {"mm": 0.1, "deg": 0.1}
    pss = PSSModel.from_geometry(base)
    machine = machine or Machine(base)  # one rigid model and one VJM model, moved in place to each geometry
    model = machine.elastostatics
    factors_before = model.factors
    out = []
    try:
        for name in parameters:
            out.append(_effect(base, name, magnitudes[parameter_unit(name)], grid, variations, pss, machine))
    finally:
        model.set_geometry(model.geometry, factors_before)
    return out


def _effect(
    base: Geometry,
    name: str,
    value: float,
    grid: int,
    variations: tuple[tuple[str, SpringFactors], ...],
    pss: PSSModel,
    machine: Machine,
) -> ElasticEffect:
    """One error parameter at ``value`` (boundary units): the machine moved to its geometry, each variation's factors."""
    geometry = base.with_parameter(name, base.parameter(name) + from_boundary(name, value))
    samples, _ = reachable_samples(geometry, grid)  # the rigid figure's samples: where the legs assemble
    predicted = pss.direct_kinematics(samples)
    rigid = discrepancy(geometry, grid, pss_geometry=base, machine=machine).max_tcp_difference_m
    model = machine.elastostatics
    elastic, angle, preload, energy = {}, 0.0, 0.0, 0.0
    for label, factors in variations:
        model.set_geometry(geometry, factors)
        tcp, a, f, e = _elastic_discrepancy(model, samples, predicted)
        elastic[label] = tcp
        if label == variations[0][0]:
            angle, preload, energy = a, f, e
    return ElasticEffect(name, value, parameter_unit(name), rigid, elastic, angle, preload, energy)
