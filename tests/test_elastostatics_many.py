"""The stacked elastostatic solve (``ElastostaticSolver.solve_many``) against one fresh, cold ``solve`` per row."""

from __future__ import annotations

import math

import numpy as np
import pytest

from orthoglide_pin import PROTOTYPE
from orthoglide_pin.closedchain.elastostatics import ElastostaticSolver
from orthoglide_pin.errors import ElastostaticError
from orthoglide_pin.machine.elastostatics import ElastostaticModel, make_loads
from orthoglide_pin.machine.geometry import PARAMETERS, parameter_unit
from orthoglide_pin.machine.pss import PSSModel
from orthoglide_pin.machine.vjm import initial_guess

TOLERANCE_M = 1e-12  # on configurations [m, rad]


def _random_over_constrained(rng: np.random.Generator):
    """The prototype with every error parameter drawn in +-0.3 mm / +-0.1 deg (tilted, offset: the rigid loops miss)."""
    g = PROTOTYPE
    for name in PARAMETERS:
        scale = 0.3e-3 if parameter_unit(name) == "mm" else math.radians(0.1)
        g = g.with_parameter(name, g.parameter(name) + rng.uniform(-1.0, 1.0) * scale)
    return g


def _starts(model: ElastostaticModel, rng: np.random.Generator, n: int) -> np.ndarray:
    g = model.geometry
    tcps = rng.uniform(0.7 * g.rho_min, 0.7 * g.rho_max, (n, 3))
    rhos = PSSModel.from_geometry(g.nominal()).inverse_kinematics(tcps)
    return np.array([initial_guess(model.vjm, rho) for rho in rhos])


def _one_at_a_time(model: ElastostaticModel, starts: np.ndarray, loads):
    """The reference: a freshly built solver (no state from any earlier solve), one cold solve per row."""
    solver = ElastostaticSolver(model.vjm.chain, model.vjm.springs)
    return [solver.solve(q, loads) for q in starts]


def _assert_same(many, one):
    assert len(many) == len(one)
    for a, b in zip(many, one):
        np.testing.assert_allclose(a.q, b.q, rtol=0, atol=TOLERANCE_M)
        np.testing.assert_allclose(a.multipliers, b.multipliers, rtol=1e-9, atol=1e-9)  # [N, N m]
        assert a.iterations == b.iterations
        assert a.constraint_residual < 1e-13 and a.stationarity_residual < 1e-6
        assert abs(a.elastic_energy_J - b.elastic_energy_J) <= 1e-12 * b.elastic_energy_J + 1e-18
        assert not a.q.flags.writeable and not a.multipliers.flags.writeable


@pytest.mark.parametrize("which", ["prototype tilted", "random over-constrained"])
def test_stacked_equilibria_are_one_cold_solve_each(rng, which):
    geometry = (
        PROTOTYPE.with_parameter("axis_tilt_x_a", math.radians(0.1)) if which == "prototype tilted" else _random_over_constrained(rng)
    )
    model = ElastostaticModel(geometry)
    starts = _starts(model, rng, 12)
    for loads in (make_loads(), make_loads(gravity=(0.0, 0.0, -9.80665), tcp_wrench=(20.0, -10.0, 30.0, 0.5, 0.0, -0.5))):
        _assert_same(model.solver.solve_many(starts, loads), _one_at_a_time(model, starts, loads))


def test_stacked_equilibria_follow_a_geometry_change(rng):
    """One solver moved to another geometry (new springs, new placements): its stacked
    solves are those of a solver built for that geometry."""
    model = ElastostaticModel(PROTOTYPE.with_parameter("bar_diff_x", 1e-4))
    starts = _starts(model, rng, 6)
    model.solver.solve_many(starts)
    moved = _random_over_constrained(rng).with_parameter("bar_diff_y", 2e-4)
    model.set_geometry(moved)
    starts = _starts(model, rng, 6)
    _assert_same(model.solver.solve_many(starts), _one_at_a_time(ElastostaticModel(moved), starts, make_loads()))


def test_rows_of_one_and_warm_starts(rng):
    model = ElastostaticModel(_random_over_constrained(rng))
    starts = _starts(model, rng, 5)
    one = _one_at_a_time(model, starts, make_loads())
    _assert_same(model.solver.solve_many(starts[:1]), one[:1])
    near = np.array([eq.q for eq in one])
    near[:, model.solver.free] += 1e-7  # the actuators stay where they are held
    warm = model.solver.solve_many(near)
    for a, b in zip(warm, one):
        np.testing.assert_allclose(a.q, b.q, rtol=0, atol=TOLERANCE_M)


def test_stacked_errors_are_solves_errors(rng):
    model = ElastostaticModel(PROTOTYPE)
    starts = _starts(model, rng, 3)
    crushing = make_loads(tcp_wrench=(0, 0, -5e6, 0, 0, 0))
    with pytest.raises(ElastostaticError) as single:
        model.solver.solve(starts[1], crushing)
    with pytest.raises(ElastostaticError) as stacked:
        model.solver.solve_many(starts, crushing)
    assert str(stacked.value) == str(single.value)
    with pytest.raises(ElastostaticError, match="N x"):
        model.solver.solve_many(starts[:, :5])
    bad = starts.copy()
    bad[1, 3] = np.nan
    with pytest.raises(ElastostaticError, match="finite"):
        model.solver.solve_many(bad)


def test_model_results_stacked_are_solves_results(rng):
    """ElastostaticModel.solve_many: the results of solve (TCP, internal forces, cut wrenches), cold or warm-started
    (from other springs' equilibria at other actuator values: the actuators are those of ``rhos``)."""
    model = ElastostaticModel(_random_over_constrained(rng))
    g = model.geometry
    rhos = PSSModel.from_geometry(g.nominal()).inverse_kinematics(rng.uniform(0.7 * g.rho_min, 0.7 * g.rho_max, (5, 3)))
    loads = make_loads(gravity=(0.0, 0.0, -9.80665))
    one = [ElastostaticModel(g).solve(rho, loads) for rho in rhos]
    other_springs = ElastostaticModel(g, factors=model.factors._replace(bar_bending=10.0)).solve_many(rhos, loads)
    for many in (model.solve_many(rhos, loads), model.solve_many(rhos, loads, q0s=np.array([r.q for r in other_springs[::-1]]))):
        for a, b in zip(many, one):
            np.testing.assert_allclose(a.q, b.q, rtol=0, atol=TOLERANCE_M)
            np.testing.assert_allclose(a.tcp, b.tcp, rtol=0, atol=TOLERANCE_M)
            np.testing.assert_array_equal(a.rho, b.rho)
            np.testing.assert_allclose(a.actuator_forces_N, b.actuator_forces_N, rtol=1e-9, atol=1e-9)
            for wa, wb in zip(a.cut_wrenches, b.cut_wrenches):
                assert wa.name == wb.name
                np.testing.assert_allclose(wa.force_N, wb.force_N, rtol=1e-9, atol=1e-9)
    with pytest.raises(ElastostaticError, match=r"rho = \[") as info:
        model.solve_many(rhos, make_loads(tcp_wrench=(0, 0, -5e6, 0, 0, 0)))
    assert "too large" in str(info.value)
    with pytest.raises(ElastostaticError, match="q0s"):
        model.solve_many(rhos, q0s=np.zeros((2, model.model.nq)))
