import math

import numpy as np
import pinocchio as pin
import pytest

from orthoglide_pin import (
    POSTURES,
    PROTOTYPE,
    ActuatorRangeError,
    ClosureError,
    ClosureSolver,
    OrthoglideModel,
    UnreachableError,
    commanded_actuators,
    solve_postures,
)
from orthoglide_pin.machine.postures import frame_position, tcp_position

from .utils import finite_difference, random_six_parameters


def leg_equation_residuals(geometry, rho, p):
    """|p - a_i e_i| - L_i per leg, eq. (2) written as a distance [m]."""
    out = []
    for i in range(3):
        a = rho[i] + geometry.drho[i]
        out.append(np.linalg.norm(p - a * np.eye(3)[i]) - geometry.leg_length(i))
    return np.array(out)


def test_nominal_zero_posture_has_tcp_at_origin(prototype_solver):
    result = prototype_solver.solve(np.full(3, PROTOTYPE.L), strict=True)
    data = prototype_solver.omodel.model.createData()
    tcp = tcp_position(prototype_solver.omodel, data, result.q)
    assert np.max(np.abs(tcp)) < 1e-12  # 1e-9 mm
    assert result.exact and result.residual_m < 1e-12


def test_postures_are_commanded_by_the_nominal_geometry():
    L = PROTOTYPE.L
    alpha = math.asin(0.060 / L)
    np.testing.assert_allclose(commanded_actuators(PROTOTYPE, "XMax"), [L + L * math.sin(alpha), L * math.cos(alpha), L * math.cos(alpha)])
    alpha = math.asin(-0.100 / L)
    np.testing.assert_allclose(commanded_actuators(PROTOTYPE, "ZMin"), [L * math.cos(alpha), L * math.cos(alpha), L + L * math.sin(alpha)])
    # A calibrated machine is still commanded with the nominal values.
    g = PROTOTYPE.replace(drho=(0.004, 0.0, 0.0))
    np.testing.assert_allclose(commanded_actuators(g, "YMax"), commanded_actuators(PROTOTYPE, "YMax"))


@pytest.mark.parametrize("draw", range(8))
def test_six_parameter_geometries_close_exactly_and_satisfy_eq2(draw, rng):
    rng = np.random.default_rng(draw)
    geometry = random_six_parameters(rng)
    solutions = solve_postures(geometry, strict=True)
    assert [s.name for s in solutions] == list(POSTURES)
    for sol in solutions:
        assert sol.closure.exact and sol.closure.residual_m < 1e-12
        assert np.max(np.abs(leg_equation_residuals(geometry, sol.rho, sol.tcp))) < 1e-12


def test_closure_from_a_poor_start_reaches_the_same_assembly(rng):
    geometry = random_six_parameters(rng)
    solver = ClosureSolver(OrthoglideModel.from_geometry(geometry))
    data = solver.omodel.model.createData()
    for name in POSTURES:
        rho = commanded_actuators(geometry, name)
        warm = solver.initial_guess(rho)
        start = warm + rng.normal(0.0, 0.05, warm.size)  # ~3 deg on every joint
        result = solver.solve(rho, q0=start, strict=True)
        assert result.iterations > 1  # it really had to work
        tcp = tcp_position(solver.omodel, data, result.q)
        assert np.max(np.abs(leg_equation_residuals(geometry, rho, tcp))) < 1e-12
        np.testing.assert_allclose(result.q, warm, atol=1e-9)


def test_passive_joints_agree_with_the_leg_geometry(rng):
    geometry = random_six_parameters(rng)
    solver = ClosureSolver(OrthoglideModel.from_geometry(geometry))
    om = solver.omodel
    data = om.model.createData()
    names = list(om.model.names)
    for name in ("XMax", "YMin", "ZMax"):
        rho = commanded_actuators(geometry, name)
        q = solver.solve(rho, strict=True).q
        value = {n: q[om.model.joints[om.model.getJointId(n)].idx_q] for n in names[1:]}
        for i, leg in enumerate("xyz"):
            # The parallelogram stays a parallelogram, the platform keeps its orientation.
            assert value[f"{leg}_pa2"] == pytest.approx(-value[f"{leg}_pa1"], abs=1e-12)
            assert value[f"{leg}_pa3"] == pytest.approx(value[f"{leg}_pa1"], abs=1e-12)
            assert value[f"{leg}_platform_revolute"] == pytest.approx(-value[f"{leg}_carriage_revolute"], abs=1e-12)
            assert value[f"{leg}_actuator"] == pytest.approx(rho[i] - geometry.L, abs=1e-15)
            # Bars are parallel to the midline B -> C, whose length is L_i.
            B = frame_position(om, data, q, f"{leg}_B")
            C = frame_position(om, data, q, f"{leg}_C")
            mid1 = frame_position(om, data, q, f"{leg}_bar1_mid")
            mid2 = frame_position(om, data, q, f"{leg}_bar2_mid")
            assert np.linalg.norm(C - B) == pytest.approx(geometry.leg_length(i), abs=1e-13)
            np.testing.assert_allclose(0.5 * (mid1 + mid2), 0.5 * (B + C), atol=1e-13)
            # carriage point on the actuator axis at rho_i + drho_i + r
            np.testing.assert_allclose(B, (rho[i] + geometry.drho[i] + geometry.r) * np.eye(3)[i], atol=1e-13)
        platform = data.oMf[om.frame_id("tcp")].rotation
        np.testing.assert_allclose(platform, np.eye(3), atol=1e-12)


def test_weld_and_point_jacobians_are_derivatives_of_the_residual(rng):
    geometry = PROTOTYPE.replace(axis_tilt=((0.01, -0.02), (0.0, 0.01), (0.02, 0.0)))
    solver = ClosureSolver(OrthoglideModel.from_geometry(geometry))
    q = solver.initial_guess(commanded_actuators(geometry, "XMax")) + rng.normal(0, 0.05, 18)
    _, J = solver.evaluate(q)
    J = J.copy()
    J_fd = finite_difference(lambda x: solver.evaluate(x)[0].copy(), q, 1e-7)
    # central differences: truncation ~eps^2, rounding ~1e-16/eps = 1e-9
    np.testing.assert_allclose(J, J_fd, rtol=0, atol=1e-8)
    assert np.max(np.abs(J)) > 0.1


def test_over_constrained_geometry_gives_a_flagged_least_squares_closure():
    tilt = math.radians(0.1)
    geometry = PROTOTYPE.replace(revolute_tilt=((tilt, 0.0), (0.0, 0.0), (0.0, 0.0)))
    solver = ClosureSolver(OrthoglideModel.from_geometry(geometry))
    # At XMax the X leg's revolutes do not turn, so its tilt shows only elsewhere.
    assert solver.solve(commanded_actuators(geometry, "XMax")).exact
    rho = commanded_actuators(geometry, "YMax")
    result = solver.solve(rho)
    assert not result.exact
    assert result.residual_m > 1e-7  # a real defect, not rounding
    # least squares: the gradient of the residual vanishes at the answer
    r, J = solver.evaluate(result.q)
    assert np.linalg.norm(J[:, solver.omodel.passive].T @ r) < 1e-12
    with pytest.raises(ClosureError, match="do not close exactly") as info:
        solver.solve(rho, strict=True)
    assert info.value.residual_m == pytest.approx(result.residual_m)


def test_redundant_rows_make_the_jacobian_row_rank_deficient(prototype_solver):
    rho = commanded_actuators(PROTOTYPE, "YMax")
    q = prototype_solver.solve(rho).q
    _, J = prototype_solver.evaluate(q)
    Jp = J[:, prototype_solver.omodel.passive]
    assert Jp.shape == (21, 15)
    assert np.linalg.matrix_rank(Jp, tol=1e-9) == 15  # 6 of 21 rows redundant


def test_non_convergence_raises_with_the_residual(rng):
    solver = ClosureSolver(OrthoglideModel.from_geometry(PROTOTYPE), max_iterations=1)
    rho = commanded_actuators(PROTOTYPE, "XMin")
    start = solver.initial_guess(rho) + rng.normal(0, 0.2, 18)
    with pytest.raises(ClosureError, match="did not converge") as info:
        solver.solve(rho, q0=start)
    assert info.value.residual_m > 1e-6


@pytest.mark.parametrize(
    "rho_rel_mm, error",
    [
        ((61.0, 0.0, 0.0), ActuatorRangeError),
        ((0.0, -101.0, 0.0), ActuatorRangeError),
        ((float("nan"), 0.0, 0.0), ActuatorRangeError),
        ((0.0, 0.0, float("inf")), ActuatorRangeError),
    ],
)
def test_bad_actuator_values_raise(prototype_solver, rho_rel_mm, error):
    rho = PROTOTYPE.L + np.array(rho_rel_mm) * 1e-3
    with pytest.raises(error):
        prototype_solver.solve(rho)


def test_out_of_range_is_allowed_on_request_and_no_assembly_raises(prototype_solver):
    rho = PROTOTYPE.L + np.array([0.065, 0.0, 0.0])
    assert prototype_solver.solve(rho, allow_out_of_range=True).exact
    with pytest.raises(UnreachableError, match="no assembly"):
        prototype_solver.solve(np.array([1.5, 0.05, 0.05]), allow_out_of_range=True)


def test_result_configuration_is_read_only(prototype_solver):
    q = prototype_solver.solve(np.full(3, PROTOTYPE.L)).q
    with pytest.raises(ValueError):
        q[0] = 1.0


def test_previous_posture_warm_start_follows_a_path(rng):
    geometry = random_six_parameters(rng)
    solver = ClosureSolver(OrthoglideModel.from_geometry(geometry))
    data = solver.omodel.model.createData()
    q = None
    for s in np.linspace(0.0, 1.0, 11):
        rho = (1 - s) * commanded_actuators(geometry, "Zero") + s * commanded_actuators(geometry, "XMin")
        result = solver.solve(rho, q0=q, strict=True)
        q = result.q
        tcp = tcp_position(solver.omodel, data, q)
        assert np.max(np.abs(leg_equation_residuals(geometry, rho, tcp))) < 1e-12
    assert pin.__version__.startswith("4.")


def test_least_squares_closure_is_final_within_the_step_tolerance(rng):
    # The solver stops once its convergence-rate estimate says the error left is below
    # STEP_TOLERANCE; restarting from its answer must not move it by more than that.
    from orthoglide_pin.machine.closure import STEP_TOLERANCE

    geometry = PROTOTYPE.replace(
        axis_tilt=tuple(tuple(np.radians(rng.uniform(-0.3, 0.3, 2))) for _ in range(3)),
        bar_length_diff=tuple(rng.uniform(-2e-4, 2e-4, 3)),
    )
    solver = ClosureSolver(OrthoglideModel.from_geometry(geometry))
    for name in POSTURES:
        first = solver.solve(commanded_actuators(geometry, name))
        assert not first.exact and first.iterations >= 2
        again = solver.solve_configuration(first.q)
        assert np.linalg.norm(again.q - first.q) < 2 * STEP_TOLERANCE
        assert again.residual_m == pytest.approx(first.residual_m, rel=1e-9)


@pytest.mark.parametrize("tilted", [False, True])
def test_many_postures_at_once_equal_one_solve_each(rng, tilted):
    """solve_many (the PSS warm starts of all postures in one vectorised step, or given warm
    starts) gives the closures of one solve per posture: exact and least-squares ones."""
    geometry = random_six_parameters(rng)
    if tilted:
        geometry = geometry.replace(axis_tilt=tuple(tuple(np.radians(rng.uniform(-0.3, 0.3, 2))) for _ in range(3)))
    solver = ClosureSolver(OrthoglideModel.from_geometry(geometry))
    rhos = np.array([commanded_actuators(geometry, name) for name in POSTURES])
    rhos = np.vstack([rhos, rhos[0] + rng.uniform(-0.02, 0.02, (5, 3))])
    one = [solver.solve(rho) for rho in rhos]
    np.testing.assert_allclose(solver.initial_guesses(rhos), [solver.initial_guess(rho) for rho in rhos], rtol=0, atol=1e-15)
    many = solver.solve_many(rhos)
    # from the closures themselves (a warm start a step tolerance away), and from a poor one
    again = solver.solve_many(rhos, q0s=np.array([r.q for r in one]))
    poor = solver.solve_many(rhos, q0s=np.array([r.q for r in one]) + rng.uniform(-1e-3, 1e-3, (len(rhos), solver.model.nq)))
    for results in (many, again, poor):
        for a, b in zip(one, results):
            assert a.exact == b.exact == (not tilted)
            if not a.exact:  # least squares: the same stationary residual
                assert abs(a.residual_m - b.residual_m) < 1e-15
            # the same start (rounding apart) gives the same closure; another start one
            # within the tolerances (1e-12 m of residual, 1e-11 of step)
            np.testing.assert_allclose(a.q, b.q, rtol=0, atol=1e-12 if results is many else 1e-10)
    with pytest.raises(ActuatorRangeError):
        solver.solve_many(np.vstack([rhos, [[geometry.L + 1.0, geometry.L, geometry.L]]]))


def test_many_postures_out_of_range_on_request_equal_one_solve_each(prototype_solver):
    """solve_many(allow_out_of_range=True) as solve(allow_out_of_range=True); non-finite
    values still raise, and without the flag the range is checked."""
    rhos = PROTOTYPE.L + np.array([[0.065, 0.0, 0.0], [0.0, -0.02, 0.063], [0.01, 0.02, 0.03]])
    one = [prototype_solver.solve(rho, allow_out_of_range=True) for rho in rhos]
    many = prototype_solver.solve_many(rhos, allow_out_of_range=True)
    for a, b in zip(one, many):
        assert a.exact and b.exact and a.iterations == b.iterations
        np.testing.assert_allclose(a.q, b.q, rtol=0, atol=1e-12)
    with pytest.raises(ActuatorRangeError):
        prototype_solver.solve_many(rhos)
    with pytest.raises(ActuatorRangeError, match="finite"):
        prototype_solver.solve_many(np.vstack([rhos, [[PROTOTYPE.L, math.nan, PROTOTYPE.L]]]), allow_out_of_range=True)


@pytest.mark.parametrize("platform_on", ["x", "free"])
def test_rigid_and_vjm_warm_starts_share_the_leg_angles(rng, platform_on):
    """The rigid closure's and the VJM model's PSS warm starts take their leg angles from one
    function: the same values bit for bit, and Rz(theta) Ry(phi) (-x) is the leg's midline
    direction p - a e_i in its leg frame (x, a, b) = world (i, i+1, i+2)."""
    from orthoglide_pin.machine.geometry import LEGS
    from orthoglide_pin.machine.vjm import build_vjm, initial_guess

    geometry = random_six_parameters(rng)
    solver = ClosureSolver(OrthoglideModel.from_geometry(geometry))
    vjm = build_vjm(geometry, platform_on=platform_on)
    rhos = [commanded_actuators(geometry, name) for name in POSTURES] + list(geometry.L + rng.uniform(-0.05, 0.05, (4, 3)))
    for rho in rhos:
        rigid, elastic = solver.initial_guess(rho), initial_guess(vjm, rho)
        p = solver.pss.direct_kinematics(rho, check_limits=False)
        for i, leg in enumerate(LEGS):
            base = int(solver.omodel.actuated[i])
            theta, phi = rigid[base + 1], rigid[base + 2]
            assert rigid[base : base + 6].tolist() == [rho[i] - geometry.L, theta, phi, -phi, -theta, phi]
            values = [elastic[vjm.v(f"{leg}_{joint}")] for joint in ("actuator", "carriage_revolute", "pa1", "pa3", "pa2", "pa4")]
            assert values == [rho[i] - geometry.L, theta, phi, phi, -phi, -phi]
            assert elastic[vjm.v(f"{leg}_platform_revolute")] == -theta
            midline = np.roll(p - (rho[i] + geometry.drho[i]) * np.eye(3)[i], -i)
            direction = pin.rpy.rpyToMatrix(0.0, 0.0, theta) @ pin.rpy.rpyToMatrix(0.0, phi, 0.0) @ [-1.0, 0.0, 0.0]
            np.testing.assert_allclose(direction, midline / np.linalg.norm(midline), rtol=0, atol=1e-15)
