"""The elastostatic model against beam theory, the rigid model, and the physics it must obey."""

import math

import numpy as np
import pinocchio as pin
import pytest

from orthoglide_pin import PROTOTYPE, ClosureSolver, OrthoglideModel
from orthoglide_pin.closedchain.elastostatics import ElastostaticSolver, FrameLoad, Loads
from orthoglide_pin.closedchain.loader import closed_chain_from_model
from orthoglide_pin.closedchain.springs import add_six_dof_spring
from orthoglide_pin.errors import ElastostaticError
from orthoglide_pin.machine.elastostatics import ElastostaticModel, make_loads
from orthoglide_pin.machine.postures import tcp_position
from orthoglide_pin.machine.vjm import bar_stiffness

from .utils import random_six_parameters

RHO = np.array([PROTOTYPE.L + 0.010, PROTOTYPE.L - 0.020, PROTOTYPE.L + 0.005])
TILT = math.radians(0.1)
#: Over-constrained geometries: one error of each kind (0.1 mm / 0.1 deg), and a mixture.
OVER_CONSTRAINED = {
    "axis_tilt_x_a": PROTOTYPE.with_parameter("axis_tilt_x_a", TILT),
    "bar_diff_y": PROTOTYPE.with_parameter("bar_diff_y", 1e-4),
    "short_side_diff_z": PROTOTYPE.with_parameter("short_side_diff_z", 1e-4),
    "revolute_tilt_x_x": PROTOTYPE.with_parameter("revolute_tilt_x_x", TILT),
    "mixture": PROTOTYPE.with_parameter("axis_tilt_y_b", -TILT)
    .with_parameter("revolute_tilt_z_a", 0.5 * TILT)
    .with_parameter("bar_diff_x", -5e-5)
    .with_parameter("axis_offset_z_a", 1e-4)
    .with_parameter("dL_y", 2e-4),
}


def _tube_by_hand():
    """The default bar section (tube 16 x 2 mm), area and second moment written out."""
    ro, ri = 0.008, 0.006
    return math.pi * (ro**2 - ri**2), math.pi * (ro**4 - ri**4) / 4


def _clamped_bar(length: float):
    """One bar clamped at the world origin along +x, its 6-dof spring at the tip (same code as the VJM)."""
    model = pin.Model()
    tip = add_six_dof_spring(model, 0, pin.SE3(np.eye(3), np.array([length, 0.0, 0.0])), "bar")
    model.addFrame(pin.Frame("tip", tip, pin.SE3.Identity(), pin.FrameType.OP_FRAME))
    chain = closed_chain_from_model(model, {"closed_loop": [], "type": [], "name_mot": []})
    from orthoglide_pin.closedchain.elastostatics import Spring

    spring = Spring("bar", np.arange(6), bar_stiffness(PROTOTYPE, length))
    return ElastostaticSolver(chain, [spring]), model


def test_clamped_bar_end_load_deflects_by_beam_theory():
    length, force = 0.31025, 10.0
    solver, model = _clamped_bar(length)
    m = PROTOTYPE.stiffness.material
    E, G = m.young_modulus_Pa, m.shear_modulus_Pa
    area, inertia = _tube_by_hand()
    nu = E / (2 * G) - 1
    m2 = (0.006 / 0.008) ** 2
    kappa = 6 * (1 + nu) * (1 + m2) ** 2 / ((7 + 6 * nu) * (1 + m2) ** 2 + (20 + 12 * nu) * m2)  # Cowper, hollow circle
    bending = force * length**3 / (3 * E * inertia)
    shear = force * length / (kappa * G * area)
    for axis, sign in ((1, 1.0), (2, -1.0)):
        wrench = np.zeros(6)
        wrench[axis] = force
        eq = solver.solve(np.zeros(6), Loads(np.zeros(3), (FrameLoad("tip", wrench),)))
        assert eq.q[axis] == pytest.approx(bending + shear, rel=1e-9)
        # Tip slope F L^2 / (2 E I): about +z for a load along +y, about -y for one along +z.
        assert eq.q[3 + (3 - axis)] == pytest.approx(sign * force * length**2 / (2 * E * inertia), rel=1e-9)
        assert eq.elastic_energy_J == pytest.approx(0.5 * force * (bending + shear), rel=1e-9)
    axial = solver.solve(np.zeros(6), Loads(np.zeros(3), (FrameLoad("tip", np.array([force, 0, 0, 0, 0, 0])),)))
    assert axial.q[0] == pytest.approx(force * length / (E * area), rel=1e-9)
    # A tiny torque (its rotation 1e-9 rad keeps the joint parametrisation linear to 1e-9).
    torque = 1e-7
    twist = solver.solve(np.zeros(6), Loads(np.zeros(3), (FrameLoad("tip", np.array([0, 0, 0, torque, 0, 0])),)))
    assert twist.q[3] == pytest.approx(torque * length / (G * 2 * inertia), rel=1e-8)


def _rigid(geometry, rho):
    omodel = OrthoglideModel.from_geometry(geometry)
    closure = ClosureSolver(omodel).solve(rho)
    data = omodel.model.createData()
    pin.framesForwardKinematics(omodel.model, data, closure.q)
    return closure, data.oMf[omodel.frame_id("tcp")]


def test_exactly_closing_geometries_without_load_are_the_rigid_closure(rng):
    for trial in range(4):
        geometry = PROTOTYPE if trial == 0 else random_six_parameters(rng, 0.002)
        model = ElastostaticModel(geometry)
        for rho in (RHO, geometry.L + rng.uniform(-0.05, 0.04, 3)):
            closure, tcp = _rigid(geometry, rho)
            assert closure.exact
            result = model.solve(rho)
            assert np.max(np.abs(result.tcp - tcp.translation)) < 1e-12
            assert np.max(np.abs(pin.log3(result.platform_rotation @ tcp.rotation.T))) < 1e-12
            assert result.elastic_energy_J < 1e-20
            assert np.max(np.abs(result.equilibrium.multipliers)) < 1e-9
            assert max(np.max(np.abs(d)) for d in result.spring_deflections.values()) < 1e-12


@pytest.mark.parametrize("name", sorted(OVER_CONSTRAINED))
def test_cut_choices_give_the_same_equilibrium(name):
    geometry = OVER_CONSTRAINED[name]
    results = [ElastostaticModel(geometry, on, cut).solve(RHO) for on, cut in (("x", "pa4"), ("y", "pa2"), ("free", "pa4"), ("z", "pa2"))]
    reference = results[0]
    assert reference.elastic_energy_J > 1e-9  # the assembly really is preloaded
    for other in results[1:]:
        assert np.max(np.abs(other.tcp - reference.tcp)) < 1e-9
        assert np.max(np.abs(other.platform_rotation_rad - reference.platform_rotation_rad)) < 1e-9
        assert other.elastic_energy_J == pytest.approx(reference.elastic_energy_J, rel=1e-9)
        for spring, theta in reference.spring_deflections.items():
            assert np.max(np.abs(other.spring_deflections[spring] - theta)) < 1e-12


def test_a_loaded_equilibrium_is_converged_not_one_linear_step():
    # From the unloaded closure, one Newton step with H = K is the linear response; the
    # loads' geometric stiffness needs more (that one step left 1.7e-3 N in the KKT rows).
    model = ElastostaticModel(PROTOTYPE)
    loads = make_loads(tcp_wrench=(30.0, -20.0, 50.0, 1.0, -2.0, 0.5))
    eq = model.solve(np.full(3, PROTOTYPE.L), loads).equilibrium
    r = model.solver.kkt_residual(np.asarray(eq.q), np.asarray(eq.multipliers), loads)
    assert eq.iterations > 1 and np.max(np.abs(r)) < 1e-9


def test_rigid_least_squares_depends_on_the_cut_weight_but_elastostatics_does_not():
    # The motivating defect of the issue: the rigid answer moves with the rotation weight.
    geometry = OVER_CONSTRAINED["axis_tilt_x_a"]
    omodel = OrthoglideModel.from_geometry(geometry)
    tcps = []
    for weight in (0.008, 0.8):
        q = ClosureSolver(omodel, angle_weight=weight).solve(RHO).q
        tcps.append(tcp_position(omodel, omodel.model.createData(), q))
    assert np.max(np.abs(tcps[0] - tcps[1])) > 1e-7


@pytest.mark.parametrize("parameter", ["axis_tilt_{}_a", "revolute_tilt_{}_x", "bar_diff_{}", "axis_offset_{}_b"])
def test_cyclic_symmetry_of_one_error_on_each_leg(parameter):
    value = TILT if "tilt" in parameter else 1e-4
    rho = RHO.copy()
    results = []
    for k, leg in enumerate("xyz"):
        geometry = PROTOTYPE.with_parameter(parameter.format(leg), value)
        results.append(ElastostaticModel(geometry).solve(np.roll(rho, k)))
    for k in (1, 2):
        assert np.max(np.abs(results[k].tcp - np.roll(results[0].tcp, k))) < 1e-9
        assert np.max(np.abs(results[k].platform_rotation_rad - np.roll(results[0].platform_rotation_rad, k))) < 1e-9
        assert results[k].elastic_energy_J == pytest.approx(results[0].elastic_energy_J, rel=1e-9)
        np.testing.assert_allclose(results[k].actuator_forces_N, np.roll(results[0].actuator_forces_N, k), rtol=0, atol=1e-9)


def test_scaling_every_stiffness_by_k():
    k = 7.0
    geometry = OVER_CONSTRAINED["mixture"]
    soft, stiff = ElastostaticModel(geometry), ElastostaticModel(geometry.replace(stiffness=geometry.stiffness.scaled(k)))
    a, b = soft.solve(RHO), stiff.solve(RHO)
    assert np.max(np.abs(a.tcp - b.tcp)) < 1e-12  # the preloaded assembly does not move
    assert b.elastic_energy_J == pytest.approx(k * a.elastic_energy_J, rel=1e-9)
    np.testing.assert_allclose(b.equilibrium.multipliers, k * np.asarray(a.equilibrium.multipliers), rtol=0, atol=1e-9 * k)
    loads = make_loads(tcp_wrench=(1.0, -2.0, 0.5, 0.01, 0.0, -0.02))
    da, db = soft.solve(RHO, loads).tcp - a.tcp, stiff.solve(RHO, loads).tcp - b.tcp
    assert np.linalg.norm(da) > 1e-8
    np.testing.assert_allclose(db * k, da, rtol=1e-6, atol=0)


def _pose_change(model, rho, wrench, base):
    r = model.solve(rho, make_loads(tcp_wrench=wrench), q0=base.q)
    return np.concatenate([r.tcp - base.tcp, pin.log3(r.platform_rotation @ base.platform_rotation.T)])


@pytest.mark.parametrize("rho", [RHO, np.full(3, PROTOTYPE.L), np.array([PROTOTYPE.L + 0.05, PROTOTYPE.L - 0.08, PROTOTYPE.L - 0.03])])
def test_cartesian_stiffness_is_the_load_deflection_derivative(rho):
    model = ElastostaticModel(PROTOTYPE)
    base = model.solve(rho)
    stiffness = model.stiffness(base)
    steps = np.array([1.0, 1.0, 1.0, 0.05, 0.05, 0.05])  # N and N m: deflections of about 1 um
    fd = np.empty((6, 6))
    for j in range(6):
        e = np.zeros(6)
        e[j] = steps[j]
        fd[:, j] = (_pose_change(model, rho, e, base) - _pose_change(model, rho, -e, base)) / (2 * steps[j])
    np.testing.assert_allclose(stiffness.compliance, fd, rtol=0, atol=1e-7 * np.max(np.abs(fd)))
    np.testing.assert_allclose(fd, fd.T, rtol=0, atol=1e-7 * np.max(np.abs(fd)))  # Maxwell-Betti, measured
    np.testing.assert_allclose(stiffness.matrix @ stiffness.compliance, np.eye(6), atol=1e-9)
    assert stiffness.translational_eigenvalues[0] > 0


def test_stiffness_is_positive_definite_over_the_workspace(rng):
    model = ElastostaticModel(PROTOTYPE)
    for _ in range(12):
        rho = PROTOTYPE.L + rng.uniform(PROTOTYPE.rho_min, PROTOTYPE.rho_max, 3)
        K = model.stiffness(model.solve(rho)).matrix
        assert np.all(np.linalg.eigvalsh(K) > 0.0)
        assert np.max(np.abs(K - K.T)) <= 1e-12 * np.max(np.abs(K))


def test_cut_forces_balance_the_platform():
    # Free platform: welded to all three legs, so the cut wrenches are all that hold it.
    geometry = OVER_CONSTRAINED["mixture"]
    model = ElastostaticModel(geometry, platform_on="free")
    wrench = np.array([30.0, -20.0, 50.0, 1.0, -2.0, 0.5])
    gravity = np.array([0.0, 0.0, -9.81])
    result = model.solve(RHO, make_loads(tcp_wrench=wrench, gravity=gravity))
    data = model.data
    pin.framesForwardKinematics(model.model, data, result.q)
    force, moment = wrench[:3].copy(), wrench[3:].copy()
    welds = [cut for cut in result.cut_wrenches if cut.name.split("~")[1].startswith("platform_mount_")]
    for cut in welds:
        origin = data.oMf[model.frame_id(cut.name.split("~")[1])].translation
        force += cut.force_N
        moment += cut.moment_Nm + np.cross(origin - result.tcp, cut.force_N)
    platform = model.model.inertias[model.model.getJointId("platform_rz")]
    weight = platform.mass * gravity
    centre = data.oMi[model.model.getJointId("platform_rz")].act(platform.lever)
    force += weight
    moment += np.cross(centre - result.tcp, weight)
    assert len(welds) == 3 and np.linalg.norm(force) < 1e-9 and np.linalg.norm(moment) < 1e-9


def test_bad_loads_and_buckling_give_one_line_errors():
    model = ElastostaticModel(PROTOTYPE)
    with pytest.raises(ElastostaticError, match="6 components"):
        make_loads(tcp_wrench=(1.0, 2.0, 3.0))
    with pytest.raises(ElastostaticError, match="finite"):
        make_loads(gravity=(0.0, float("nan"), 0.0))
    with pytest.raises(ElastostaticError, match="XMax.*too large") as info:
        model.solve(RHO, make_loads(tcp_wrench=(0, 0, -5e6, 0, 0, 0)), posture="XMax")
    assert "\n" not in str(info.value)


def test_stiffness_at_zero_is_actuator_in_series_with_two_bars():
    # At Zero each leg lies along its actuator axis: a force along x loads the X actuator
    # and the X leg's two bars axially, in series (hand derivation).
    model = ElastostaticModel(PROTOTYPE)
    stiffness = model.stiffness(model.solve(np.full(3, PROTOTYPE.L)))
    area, _ = _tube_by_hand()
    bars = 2 * PROTOTYPE.stiffness.material.young_modulus_Pa * area / PROTOTYPE.L
    expected = 1 / (1 / PROTOTYPE.stiffness.actuator_stiffness_N_per_m + 1 / bars)
    np.testing.assert_allclose(stiffness.translational_eigenvalues, [expected] * 3, rtol=1e-12)


def test_two_segment_bar_gives_beam_theory_at_both_nodes():
    # The same builder as the VJM's bars (two rigid segments, a spring after each),
    # clamped at the world origin and lying along -x.
    from orthoglide_pin.closedchain.elastostatics import Spring
    from orthoglide_pin.closedchain.springs import spring_velocity_indices
    from orthoglide_pin.machine.vjm import _bar

    # 0.01 N: the mid node turns by 3e-6 rad, so the chain is linear to 1e-11.
    length, force = 0.31025, 0.01
    model = pin.Model()
    tip = _bar(model, PROTOTYPE, 0, length, "bar", (0.5,))
    model.addFrame(pin.Frame("tip", tip, pin.SE3.Identity(), pin.FrameType.OP_FRAME))
    chain = closed_chain_from_model(model, {"closed_loop": [], "type": [], "name_mot": []})
    springs = [
        Spring(n, spring_velocity_indices(model, n), bar_stiffness(PROTOTYPE, length / 2)) for n in ("bar_node1_spring", "bar_spring")
    ]
    solver = ElastostaticSolver(chain, springs)
    data = model.createData()
    m = PROTOTYPE.stiffness.material
    E, G = m.young_modulus_Pa, m.shear_modulus_Pa
    area, inertia = _tube_by_hand()
    shear_rigidity = PROTOTYPE.stiffness.bar_section.shear_coefficient(m.poisson_ratio) * G * area
    load = np.array([0.0, 0.0, force, 0.0, 0.0, 0.0])  # across the bar
    for frame, expected_mid in (
        ("tip", force * (5 * length**3) / (48 * E * inertia) + force * length / (2 * shear_rigidity)),
        ("bar_mid", force * (length / 2) ** 3 / (3 * E * inertia) + force * (length / 2) / shear_rigidity),
    ):
        eq = solver.solve(np.zeros(model.nq), Loads(np.zeros(3), (FrameLoad(frame, load),)))
        pin.framesForwardKinematics(model, data, eq.q)
        mid = data.oMf[model.getFrameId("bar_mid")].translation[2]
        end = data.oMf[model.getFrameId("tip")].translation[2]
        if frame == "tip":  # cantilever with an end load: mid deflection 5 F L^3 / (48 E I) + shear
            assert end == pytest.approx(force * length**3 / (3 * E * inertia) + force * length / shear_rigidity, rel=1e-9)
            assert mid == pytest.approx(expected_mid, rel=1e-9)
        else:  # load at mid span: the outer half follows rigidly
            assert mid == pytest.approx(expected_mid, rel=1e-9)
            slope = force * (length / 2) ** 2 / (2 * E * inertia)
            assert end == pytest.approx(expected_mid + slope * length / 2, rel=1e-9)


def test_machine_owns_its_elastostatic_model():
    from orthoglide_pin.machine.machine import Machine

    machine = Machine(PROTOTYPE)
    model = machine.elastostatics
    assert machine.elastostatics is model
    tilted = OVER_CONSTRAINED["axis_tilt_x_a"]
    machine.set_geometry(tilted)
    assert machine.elastostatics is model and model.geometry == tilted  # updated in place, not rebuilt


def test_a_mobile_mechanism_is_a_singular_kkt_system():
    # A free revolute without a spring: nothing holds it, the KKT matrix is singular.
    model = pin.Model()
    joint = model.addJoint(0, pin.JointModelRZ(), pin.SE3.Identity(), "free")
    model.addFrame(pin.Frame("end", joint, pin.SE3(np.eye(3), np.array([0.3, 0.0, 0.0])), pin.FrameType.OP_FRAME))
    chain = closed_chain_from_model(model, {"closed_loop": [], "type": [], "name_mot": []})
    solver = ElastostaticSolver(chain, [])
    with pytest.raises(ElastostaticError, match="singular"):
        solver.solve(np.zeros(1), Loads(np.zeros(3), (FrameLoad("end", np.array([0.0, 1.0, 0.0, 0.0, 0.0, 0.0])),)))
    with pytest.raises(ElastostaticError, match="singular"):
        solver.compliance(np.zeros(1), "end")
