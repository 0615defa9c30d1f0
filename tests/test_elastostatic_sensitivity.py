"""Sensitivity of an elastostatic equilibrium (implicit function theorem through the KKT
conditions) against central differences of full equilibrium solves."""

import math

import numpy as np
import pinocchio as pin
import pytest

from orthoglide_pin import PROTOTYPE
from orthoglide_pin.closedchain.elastostatics import FrameLoad, Loads
from orthoglide_pin.errors import ElastostaticError
from orthoglide_pin.machine.elastostatics import ElastostaticModel, make_loads

RHO = np.array([PROTOTYPE.L + 0.010, PROTOTYPE.L - 0.020, PROTOTYPE.L + 0.005])
#: An actuator axis tilted out of its leg's plane: the loops cannot close rigidly, the
#: springs are preloaded (multipliers up to 20 N with no load).
TILTED = PROTOTYPE.with_parameter("axis_tilt_x_a", math.radians(0.1))
WRENCH = (30.0, -20.0, 50.0, 1.0, -2.0, 0.5)
CASES = {
    "closing, unloaded": (PROTOTYPE, {}),
    "closing, TCP wrench": (PROTOTYPE, {"tcp_wrench": WRENCH}),
    "preloaded, unloaded": (TILTED, {}),
    "preloaded, wrench and gravity": (TILTED, {"tcp_wrench": WRENCH, "gravity": (0.0, 0.0, -9.81)}),
}
#: Step of the finite differences in rho [m]: their truncation error (h^2) and the
#: solver's 1e-14 m noise divided by h both stay near 1e-9 of the derivatives.
STEP = 1e-5


def _solve(model, rho, loads, q0):
    eq = model.solve(rho, loads, q0=q0).equilibrium
    return np.asarray(eq.q), np.asarray(eq.multipliers)


def _actuator_differences(model, loads, base):
    dq, dlam = np.empty((model.model.nv, 3)), np.empty((model.solver.n_rows, 3))
    for i in range(3):
        e = np.zeros(3)
        e[i] = STEP
        (qp, lp), (qm, lm) = _solve(model, RHO + e, loads, base.q), _solve(model, RHO - e, loads, base.q)
        dq[:, i], dlam[:, i] = (qp - qm) / (2 * STEP), (lp - lm) / (2 * STEP)
    return dq, dlam


@pytest.fixture(scope="module", params=sorted(CASES))
def case(request):
    geometry, load_args = CASES[request.param]
    model = ElastostaticModel(geometry)
    loads = make_loads(**load_args)
    base = model.solve(RHO, loads)
    return request.param, model, loads, base, _actuator_differences(model, loads, base)


def test_actuator_sensitivity_is_the_derivative_of_the_equilibrium(case):
    name, model, loads, base, (fd_q, fd_lam) = case
    dq, dlam = model.solver.sensitivity(base.equilibrium, loads)
    assert dq.shape == (model.model.nv, 3) and dlam.shape == (model.solver.n_rows, 3)
    np.testing.assert_array_equal(dq[model.vjm.chain.actuated_v], np.eye(3))  # held rows: the directions
    # measured: 7e-10 to 1.5e-9 of max|dq| (about 3), 1e-8 to 5e-8 of max|dlam| (130 to 260 N/m)
    assert np.max(np.abs(dq - fd_q)) < 1e-8 * np.max(np.abs(fd_q))
    assert np.max(np.abs(dlam - fd_lam)) < 1e-6 * max(np.max(np.abs(fd_lam)), 1.0)


def test_the_spring_only_hessian_misses_preload_and_load(case):
    # H = K (the geometric stiffness left out) is off by 1e-4 to 1e-3 of max|dq| and by
    # 50-100 % of dlam once anything is loaded: the exact Hessian is what passes above.
    name, model, loads, base, (fd_q, fd_lam) = case
    dq, dlam = model.solver.sensitivity(base.equilibrium, loads, exact=False)
    if name == "closing, unloaded":  # no multipliers, no load: K is the whole Hessian
        assert np.max(np.abs(dq - fd_q)) < 1e-8 * np.max(np.abs(fd_q))
    else:
        assert np.max(np.abs(dq - fd_q)) > 1e-5 * np.max(np.abs(fd_q))
        assert np.max(np.abs(dlam - fd_lam)) > 0.1 * np.max(np.abs(fd_lam))


def test_a_load_parameter_through_the_residual_derivative():
    # theta: a force added along y at the TCP. d(kkt_residual)/d(theta) at fixed (q, lam)
    # by central differences of kkt_residual itself (linear in the load: exact).
    model, wrench = ElastostaticModel(TILTED), np.array(WRENCH)
    solver = model.solver
    base = model.solve(RHO, make_loads(tcp_wrench=wrench))
    q, lam = np.asarray(base.q), np.asarray(base.equilibrium.multipliers)
    # 1 N steps: measured 1.3e-9. (Newton's stop once trusted a single step ratio: solves
    # warm-started 1 N away stopped after two steps, 1e-13 m short, and these differences
    # were off by 3.7e-7.)
    e, h = np.array([0.0, 1.0, 0.0, 0.0, 0.0, 0.0]), 1.0  # N
    plus, minus = make_loads(tcp_wrench=wrench + h * e), make_loads(tcp_wrench=wrench - h * e)
    residual = (solver.kkt_residual(q, lam, plus) - solver.kkt_residual(q, lam, minus)) / (2 * h)
    dq, dlam = solver.sensitivity(base.equilibrium, make_loads(tcp_wrench=wrench), residual_derivative=residual)
    assert dq.shape == (model.model.nv, 1)
    fd = (_solve(model, RHO, plus, base.q)[0] - _solve(model, RHO, minus, base.q)[0]) / (2 * h)
    assert np.max(np.abs(fd)) > 1e-8  # m/N: the load does move the mechanism
    assert np.max(np.abs(dq[:, 0] - fd)) < 1e-8 * np.max(np.abs(fd))


def test_a_geometric_parameter_through_the_residual_derivative():
    # The way a caller differentiates a geometric parameter: kkt_residual of models built
    # at p +- h, at the same (q, lam); against full solves of those models.
    parameter, p, h = "axis_tilt_x_a", math.radians(0.1), 1e-6
    model = ElastostaticModel(TILTED)
    base = model.solve(RHO)
    q, lam = np.asarray(base.q), np.asarray(base.equilibrium.multipliers)
    plus, minus = (ElastostaticModel(PROTOTYPE.with_parameter(parameter, p + s * h)) for s in (1.0, -1.0))
    residual = (plus.solver.kkt_residual(q, lam) - minus.solver.kkt_residual(q, lam)) / (2 * h)
    dq, dlam = model.solver.sensitivity(base.equilibrium, residual_derivative=residual)
    (qp, lp), (qm, lm) = _solve(plus, RHO, make_loads(), base.q), _solve(minus, RHO, make_loads(), base.q)
    fd_q, fd_lam = (qp - qm) / (2 * h), (lp - lm) / (2 * h)
    assert np.max(np.abs(fd_lam)) > 1e3  # N/rad: the tilt preloads the springs
    # measured: 3.5e-10 and 3.0e-10 of the largest component
    assert np.max(np.abs(dq[:, 0] - fd_q)) < 1e-8 * np.max(np.abs(fd_q))
    assert np.max(np.abs(dlam[:, 0] - fd_lam)) < 1e-8 * np.max(np.abs(fd_lam))


def test_kkt_residual_vanishes_at_the_equilibrium_only():
    model = ElastostaticModel(TILTED)
    loads = make_loads(tcp_wrench=WRENCH)
    eq = model.solve(RHO, loads).equilibrium
    r = model.solver.kkt_residual(np.asarray(eq.q), np.asarray(eq.multipliers), loads)
    assert r.shape == (model.solver.n_free + model.solver.n_rows,)
    assert np.max(np.abs(r)) < 1e-8  # N and m
    assert np.max(np.abs(model.solver.kkt_residual(np.asarray(eq.q), np.asarray(eq.multipliers)))) > 1.0  # without the load: off by it


def test_bad_sensitivity_arguments_are_one_line_errors():
    model = ElastostaticModel(PROTOTYPE)
    eq = model.solve(RHO).equilibrium
    nv = model.model.nv
    with pytest.raises(ElastostaticError, match="directions must be a finite"):
        model.solver.sensitivity(eq, directions=np.zeros((nv - 1, 1)))
    moved_free = np.zeros((nv, 1))
    moved_free[model.solver.free[0]] = 1.0
    with pytest.raises(ElastostaticError, match="held"):
        model.solver.sensitivity(eq, directions=moved_free)
    rows = model.solver.n_free + model.solver.n_rows
    with pytest.raises(ElastostaticError, match="columns"):
        model.solver.sensitivity(eq, directions=np.zeros((nv, 2)), residual_derivative=np.zeros((rows, 3)))


def _twist(model, rho, loads, base):
    r = model.solve(rho, loads, q0=base.q)
    return np.concatenate([r.tcp - base.tcp, pin.log3(r.platform_rotation @ base.platform_rotation.T)])


@pytest.mark.parametrize("name", ["preloaded, unloaded", "preloaded, wrench and gravity", "closing, TCP wrench"])
def test_compliance_under_preload_and_load_is_the_load_deflection_derivative(name):
    geometry, load_args = CASES[name]
    model = ElastostaticModel(geometry)
    wrench = np.array(load_args.get("tcp_wrench", np.zeros(6)))
    gravity = load_args.get("gravity")
    base = model.solve(RHO, make_loads(tcp_wrench=wrench, gravity=gravity))
    loads = make_loads(tcp_wrench=wrench, gravity=gravity)
    C = model.solver.compliance(np.asarray(base.q), "tcp", base.equilibrium.multipliers, loads)
    # 10 N and 0.5 N m: deflections of about 0.5 um and 50 urad, far above the solver's
    # 1e-13 m; the cubic term of the response stays below 1e-7 of it.
    steps = np.array([10.0, 10.0, 10.0, 0.5, 0.5, 0.5])
    fd = np.empty((6, 6))
    for j in range(6):
        e = np.zeros(6)
        e[j] = steps[j]
        plus, minus = (_twist(model, RHO, make_loads(tcp_wrench=wrench + s * e, gravity=gravity), base) for s in (1.0, -1.0))
        fd[:, j] = (plus - minus) / (2 * steps[j])
    scale = np.max(np.abs(fd))
    assert np.max(np.abs(C - fd)) < 1e-8 * scale  # measured 1.6e-10 to 1.7e-10
    # The springs alone (the geometric stiffness of preload and load left out): 3e-5 to 6.5e-5.
    springs_only = model.solver.compliance(np.asarray(base.q), "tcp")
    assert np.max(np.abs(springs_only - fd)) > 1e-5 * scale


def test_newton_with_the_exact_hessian_converges_quadratically():
    geometry, load_args = CASES["preloaded, wrench and gravity"]
    model, loads = ElastostaticModel(geometry), make_loads(**load_args)
    q0 = model.solve(RHO).q  # the unloaded equilibrium: the load's response is what is left
    springs = model.solver.solve(np.asarray(q0), loads)
    exact = model.solver.solve(np.asarray(q0), loads, exact_hessian=True)
    assert np.max(np.abs(np.asarray(exact.q) - springs.q)) < 1e-11  # the same equilibrium
    # measured: 3 iterations (residual 3.6e-14) against 6 (residual 1.6e-12) for H = K
    assert exact.iterations < springs.iterations
    r = model.solver.kkt_residual(np.asarray(exact.q), np.asarray(exact.multipliers), loads)
    assert np.max(np.abs(r)) < 1e-12


@pytest.mark.parametrize("platform_on", ["x", "free"])
def test_analytic_geometric_stiffness_equals_differences_of_pinocchio_first_derivatives(platform_on, rng):
    # Away from any equilibrium (random configuration and multipliers), so that no term
    # vanishes by accident; each load alone, then all together.
    model = ElastostaticModel(TILTED, platform_on=platform_on)
    solver = model.solver
    q = np.asarray(model.solve(RHO).q) + rng.normal(0.0, 1e-2, model.model.nv)
    lam = rng.normal(0.0, 30.0, solver.n_rows)
    zero = np.zeros(solver.n_rows)
    cases = [
        (lam, make_loads()),
        (zero, make_loads(tcp_wrench=WRENCH)),
        (zero, make_loads(point_forces=[("y_bar1_mid", (1.0, 2.0, 3.0))])),
        (zero, make_loads(gravity=(0.0, 0.0, -9.81))),
        (lam, make_loads(tcp_wrench=WRENCH, gravity=(0.0, 0.0, -9.81), point_forces=[("z_bar2_mid", (-2.0, 0.5, 1.0))])),
    ]
    for multipliers, loads in cases:
        analytic = solver.geometric_stiffness(q, multipliers, loads)
        differences = solver.geometric_stiffness_by_differences(q, multipliers, loads)
        assert np.max(np.abs(differences)) > 0.1  # N/m, N, N m/rad: every term is there
        # measured 1.4e-11 to 2.2e-11 of the largest entry (the differences' own error)
        assert np.max(np.abs(analytic - differences)) < 1e-9 * np.max(np.abs(differences))


def _bar_pushed_by_an_arm(offset: float):
    """A bar clamped at the world origin along +x (a 6-dof spring at its tip, a rigid lever
    beyond) and a rigid arm on a motor (a revolute about z) whose end must meet the lever's end
    (a ``3d`` loop). The arm is ``offset`` longer than the gap: the assembly is preloaded."""
    from orthoglide_pin.closedchain.elastostatics import ElastostaticSolver, Spring
    from orthoglide_pin.closedchain.loader import closed_chain_from_model
    from orthoglide_pin.closedchain.springs import add_six_dof_spring, spring_velocity_indices
    from orthoglide_pin.machine.vjm import bar_stiffness

    length, arm, lever = 0.3, 0.1, 0.05
    model = pin.Model()
    tip = add_six_dof_spring(model, 0, pin.SE3(np.eye(3), np.array([length, 0.0, 0.0])), "bar")
    # the loop point a lever beyond the spring: its rotations move it, and the loop force has a moment
    model.addFrame(pin.Frame("tip", tip, pin.SE3(np.eye(3), np.array([lever, 0.0, 0.0])), pin.FrameType.OP_FRAME))
    motor = model.addJoint(0, pin.JointModelRZ(), pin.SE3(np.eye(3), np.array([length + lever, -arm, 0.0])), "motor")
    model.addFrame(pin.Frame("arm_end", motor, pin.SE3(np.eye(3), np.array([0.0, arm + offset, 0.0])), pin.FrameType.OP_FRAME))
    chain = closed_chain_from_model(model, {"closed_loop": [["tip", "arm_end"]], "type": ["3d"], "name_mot": ["motor"]})
    spring = Spring("bar", spring_velocity_indices(model, "bar"), bar_stiffness(PROTOTYPE, length))
    return ElastostaticSolver(chain, [spring])


def test_sensitivity_of_a_point_loop_uses_the_differences_and_matches_full_solves():
    # A 3d (point) loop: no analytic curvature, the central differences of Pinocchio's A^T lam.
    solver = _bar_pushed_by_an_arm(offset=2e-4)
    loads = Loads(np.zeros(3), (FrameLoad("tip", np.array([0.0, 0.0, -20.0, 0.0, 0.0, 0.0])),))
    motor = solver.chain.actuated_q[0]
    theta, h = 0.01, 1e-6

    def solve(angle):
        q0 = np.zeros(solver.model.nq)
        q0[motor] = angle
        return solver.solve(q0, loads)

    base = solve(theta)
    assert np.max(np.abs(base.multipliers)) > 10.0  # N: preloaded and loaded
    fd = (np.asarray(solve(theta + h).q) - solve(theta - h).q) / (2 * h)
    dq, _ = solver.sensitivity(base, loads)
    springs_only, _ = solver.sensitivity(base, loads, exact=False)
    # measured: 8e-11 of the largest component; the springs alone 1.6e-2
    assert np.max(np.abs(dq[:, 0] - fd)) < 1e-8 * np.max(np.abs(fd))
    assert np.max(np.abs(springs_only[:, 0] - fd)) > 1e-3 * np.max(np.abs(fd))
