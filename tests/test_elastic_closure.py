"""The elastostatic closure behind the rigid solver's interface (machine/elastic_closure.py)."""

import math

import numpy as np
import pinocchio as pin
import pytest

from orthoglide_pin.errors import ActuatorRangeError, OrthoglideError, UnreachableError
from orthoglide_pin.machine.elastic_closure import ElasticClosureSolver, closure_solver
from orthoglide_pin.machine.gauges import bar_surface_readings, full_model_readings
from orthoglide_pin.machine.geometry import PROTOTYPE
from orthoglide_pin.machine.machine import Machine
from orthoglide_pin.machine.postures import POSTURES, commanded_actuators, solve_postures

TILTED = PROTOTYPE.with_parameter("axis_tilt_x_a", math.radians(0.1))


@pytest.fixture(scope="module")
def prototype():
    return Machine(PROTOTYPE)


@pytest.fixture(scope="module")
def tilted():
    return Machine(TILTED)


def test_closure_solver_by_name(prototype):
    assert closure_solver(prototype, "rigid") is prototype.solver
    elastic = closure_solver(prototype, "elastic")
    assert isinstance(elastic, ElasticClosureSolver)
    assert closure_solver(prototype) is elastic  # built once per geometry
    with pytest.raises(OrthoglideError, match="unknown closure 'soft'"):
        closure_solver(prototype, "soft")


def test_prototype_readings_and_tcps_equal_the_rigid_ones(prototype):
    elastic, rigid = closure_solver(prototype, "elastic"), prototype.solver
    e, r = full_model_readings(PROTOTYPE, elastic), full_model_readings(PROTOTYPE, rigid)
    assert e.exact and r.exact and e.closure_residual_m < 1e-12
    assert np.max(np.abs(e.readings - r.readings)) < 1e-12
    assert max(float(np.linalg.norm(e.tcp[k] - r.tcp[k])) for k in r.tcp) < 1e-12
    for a, b in zip(solve_postures(PROTOTYPE, solver=elastic), solve_postures(PROTOTYPE, solver=rigid), strict=True):
        assert a.name == b.name and np.linalg.norm(a.tcp - b.tcp) < 1e-12
    surface_e = bar_surface_readings(PROTOTYPE, 0.005, elastic)
    surface_r = bar_surface_readings(PROTOTYPE, 0.005, rigid)
    assert np.max(np.abs(surface_e - surface_r)) < 1e-12


def _weld_error(model, data, first: str, second: str) -> float:
    """Largest component of log6 between two frames that a loop welds (independent of the solvers)."""
    a, b = data.oMf[model.getFrameId(first)], data.oMf[model.getFrameId(second)]
    return float(np.max(np.abs(pin.log6(a.inverse() * b).vector)))


def test_over_constrained_loops_close_elastically_and_readings_differ(tilted):
    elastic, rigid = closure_solver(tilted, "elastic"), tilted.solver
    model = elastic.model
    data = model.createData()
    for name in POSTURES:
        result = elastic.solve(commanded_actuators(TILTED, name))
        assert result.exact and result.residual_m < 1e-12
        pin.framesForwardKinematics(model, data, np.asarray(result.q))
        for loop in elastic.elastostatics.vjm.chain.loops:
            assert _weld_error(model, data, loop.frame1, loop.frame2) < 1e-12
        assert elastic.last.elastic_energy_J > 0.0  # closed by deforming
        assert not rigid.solve(commanded_actuators(TILTED, name)).exact
    e, r = full_model_readings(TILTED, elastic), full_model_readings(TILTED, rigid)
    assert e.exact and not r.exact
    assert np.max(np.abs(e.readings - r.readings)) > 1e-6  # measured 1.1e-5 m
    surface = bar_surface_readings(TILTED, 0.005, elastic) - bar_surface_readings(TILTED, 0.005, rigid)
    assert np.max(np.abs(surface)) > 1e-6


def test_result_is_the_elastostatic_equilibrium(tilted):
    elastic = closure_solver(tilted, "elastic")
    rho = commanded_actuators(TILTED, "YMax")
    direct = tilted.elastostatics.solve(rho)
    result = elastic.solve(rho)
    np.testing.assert_array_equal(result.q, direct.q)
    # warm-started from it, the same equilibrium
    again = elastic.solve(rho, q0=np.asarray(direct.q))
    assert np.max(np.abs(np.asarray(again.q) - np.asarray(direct.q))) < 1e-12


def test_the_rigid_solvers_errors(prototype):
    elastic = closure_solver(prototype, "elastic")
    L, top = PROTOTYPE.L, PROTOTYPE.rho_max
    with pytest.raises(ActuatorRangeError):
        elastic.solve(np.array([L + top + 0.01, L, L]))
    with pytest.raises(ActuatorRangeError, match="finite"):
        elastic.solve(np.array([math.nan, L, L]))
    with pytest.raises(UnreachableError):
        elastic.solve(np.array([L + 3.0, L, L]), allow_out_of_range=True)
    with pytest.raises(ValueError, match="shape"):
        elastic.solve(np.array([L, L]))
    beyond = elastic.solve(np.array([L + top + 0.001, L, L]), allow_out_of_range=True)
    rigid = prototype.solver.solve(np.array([L + top + 0.001, L, L]), allow_out_of_range=True)
    assert beyond.exact and np.max(np.abs(_tcp(elastic, beyond.q) - _tcp(prototype.solver, rigid.q))) < 1e-12


def _tcp(solver, q):
    data = solver.omodel.model.createData()
    pin.framesForwardKinematics(solver.omodel.model, data, np.asarray(q))
    return data.oMf[solver.omodel.frame_id("tcp")].translation


def _guess_at(model, geometry, rho, p):
    """A VJM configuration (springs at zero) whose legs point at the TCP ``p``: the warm-start
    formulas of the PSS solution (machine/vjm.initial_guess) for any TCP, e.g. the other assembly mode's."""
    vjm = model.vjm
    q = np.zeros(model.model.nq)
    for i, leg in enumerate("xyz"):
        a = float(rho[i]) + geometry.drho[i]
        vx, va, vb = p[i] - a, p[(i + 1) % 3], p[(i + 2) % 3]
        phi = math.asin(vb / math.sqrt(vx * vx + va * va + vb * vb))
        theta = math.atan2(-va, -vx)
        values = {"actuator": float(rho[i]) - geometry.L, "carriage_revolute": theta, "pa1": phi, "pa3": phi, "pa2": -phi, "pa4": -phi}
        values["platform_revolute"] = -theta
        for joint, value in values.items():
            q[vjm.v(f"{leg}_{joint}")] = value
    return q


def test_a_start_in_the_other_assembly_mode_is_refused(prototype):
    from orthoglide_pin.machine.closure import AssemblyModeError
    from orthoglide_pin.machine.pss import PSSModel

    elastic = closure_solver(prototype, "elastic")
    rho = commanded_actuators(PROTOTYPE, "XMax")
    ours, other = PSSModel.from_geometry(PROTOTYPE).assembly_modes(rho)
    model = prototype.elastostatics
    near = elastic.solve(rho, q0=_guess_at(model, PROTOTYPE, rho, ours))  # our mode: accepted
    assert near.exact and np.linalg.norm(_tcp(elastic, near.q) - ours) < 1e-12
    with pytest.raises(AssemblyModeError, match="other assembly mode"):
        elastic.solve(rho, q0=_guess_at(model, PROTOTYPE, rho, other))
