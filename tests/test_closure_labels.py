"""Issue 11 item 16: a closure is labelled exact when it is, and never in the wrong assembly mode.

The checks are independent of the solver: the PSS model (eq. 4, a second formulation)
gives the TCP of an exact six-parameter closure, and eq. (2) checks both of its roots.
"""

from __future__ import annotations

import numpy as np

from orthoglide_pin import POSTURES, PROTOTYPE, ClosureSolver, OrthoglideModel, PSSModel, commanded_actuators
from orthoglide_pin.errors import ClosureError
from orthoglide_pin.machine.closure import AssemblyModeError
from orthoglide_pin.machine.postures import tcp_position

from .utils import assert_legs_have_their_lengths


def test_a_start_a_rounding_step_away_closes_exactly(prototype_solver, rng):
    """Was: 33-49 of 200 such solves labelled least squares (the last small step not taken)."""
    solver = prototype_solver
    rho = commanded_actuators(PROTOTYPE, "XMax")
    expected_tcp = PSSModel.from_geometry(PROTOTYPE).direct_kinematics(rho)
    data = solver.omodel.model.createData()
    start = solver.initial_guess(rho)
    passive = solver.omodel.passive
    for _ in range(200):
        q0 = start.copy()
        q0[passive] += rng.normal(0.0, 1e-6, len(passive))
        result = solver.solve(rho, q0=q0, strict=True)  # strict: raises unless exact
        assert result.exact and result.residual_m < 1e-12
        np.testing.assert_allclose(tcp_position(solver.omodel, data, result.q), expected_tcp, atol=1e-12)


def test_tilts_about_b_offsets_and_the_six_parameters_close_exactly(rng):
    """Tilting an actuator axis about b or shifting it keeps each leg a parallelogram: exact."""
    for _ in range(3):
        geometry = PROTOTYPE.replace(
            drho=tuple(rng.uniform(-1e-3, 1e-3, 3)),
            dL=tuple(rng.uniform(-1e-3, 1e-3, 3)),
            axis_tilt=tuple((0.0, float(rng.uniform(-0.01, 0.01))) for _ in range(3)),
            axis_offset=tuple(tuple(rng.uniform(-1e-3, 1e-3, 2)) for _ in range(3)),
        )
        solver = ClosureSolver(OrthoglideModel.from_geometry(geometry))
        for name in POSTURES:
            result = solver.solve(commanded_actuators(geometry, name), strict=True)
            assert result.exact and result.residual_m < 1e-12, name


def test_both_roots_of_eq_4_satisfy_eq_2(rng):
    pss = PSSModel.from_geometry(PROTOTYPE.replace(drho=(1e-3, -2e-3, 0.5e-3), dL=(1e-3, 0.0, -1e-3)))
    for _ in range(20):
        rho = PROTOTYPE.L + rng.uniform(PROTOTYPE.rho_min, PROTOTYPE.rho_max, 3)
        ours, other = pss.assembly_modes(rho)
        assert_legs_have_their_lengths(pss, rho, (ours, other))
        assert np.linalg.norm(other - ours) > 0.2  # the modes are far apart
    # at Zero, by hand: t = 0 (TCP at the origin) and t = 2 L^2 / 3, TCP (2L/3, 2L/3, 2L/3)
    ours, other = PSSModel.from_geometry(PROTOTYPE).assembly_modes(np.full(3, PROTOTYPE.L))
    np.testing.assert_allclose(ours, 0.0, atol=1e-15)
    np.testing.assert_allclose(other, np.full(3, 2 * PROTOTYPE.L / 3), rtol=1e-14)


def test_a_far_start_never_reports_another_assembly_mode_as_the_machine(prototype_solver):
    """Was: 0.2 rad of noise on the start converged to the other mode, reported as exact."""
    solver = prototype_solver
    rng = np.random.default_rng(3)
    data = solver.omodel.model.createData()
    passive = solver.omodel.passive
    other_mode = 0
    for name in ("XMax", "Zero"):
        rho = commanded_actuators(PROTOTYPE, name)
        expected_tcp = PSSModel.from_geometry(PROTOTYPE).direct_kinematics(rho)
        start = solver.initial_guess(rho)
        for _ in range(40):
            q0 = start.copy()
            q0[passive] += rng.normal(0.0, 0.5, len(passive))
            try:
                result = solver.solve(rho, q0=q0)
            except AssemblyModeError as exc:
                other_mode += 1
                assert "other assembly mode" in str(exc)
                continue
            except ClosureError:
                continue
            if result.exact:
                np.testing.assert_allclose(tcp_position(solver.omodel, data, result.q), expected_tcp, atol=1e-9)
    assert other_mode > 0  # the draw does reach the other mode: the check is exercised
