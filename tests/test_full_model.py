"""The full model at many actuator values: rigid gate and warm starts against one cold elastostatic solve per sample."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from orthoglide_pin import PROTOTYPE, Machine
from orthoglide_pin.errors import OrthoglideError
from orthoglide_pin.machine.gauges import observations_from_midlines, posture_tcp
from orthoglide_pin.machine.geometry import PARAMETERS, from_boundary, parameter_unit
from orthoglide_pin.machine.pss import PSSModel
from orthoglide_pin.report.sections.validation import _slice_map
from orthoglide_pin.study.comparison import beyond_assumptions, cyclic_twins, discrepancy, reachable_samples
from orthoglide_pin.study.full_model import full_model_observations, full_model_poses

TOLERANCE_M = 1e-12  # 1e-9 mm


def _random_machine(rng: np.random.Generator, errors: bool = True) -> Machine:
    names = tuple(PARAMETERS) if errors else ("drho_x", "drho_y", "drho_z", "dL_x", "dL_y", "dL_z")
    values = [rng.uniform(-1.0, 1.0) * (0.3e-3 if parameter_unit(n) == "mm" else math.radians(0.1)) for n in names]
    machine = Machine(PROTOTYPE)
    machine.set_parameters(values, names)
    return machine


def _random_postures(rng: np.random.Generator, machine: Machine, n: int) -> np.ndarray:
    g = machine.geometry
    tcps = rng.uniform(0.6 * g.rho_min, 0.6 * g.rho_max, (n, 3))
    return PSSModel.from_geometry(g.nominal()).inverse_kinematics(tcps)


def _one_at_a_time(machine: Machine, rhos: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    results = [machine.elastostatics.solve(rho) for rho in rhos]
    return np.array([r.tcp for r in results]), np.array([np.linalg.norm(r.platform_rotation_rad) for r in results])


@pytest.mark.parametrize("errors", [True, False])
def test_poses_equal_one_cold_elastic_solve_per_sample(rng, errors):
    for _ in range(2):
        machine = _random_machine(rng, errors)
        rhos = _random_postures(rng, machine, 6)
        tcp, angle = _one_at_a_time(machine, rhos)
        for kwargs in ({}, {"along_line": True}, {"force_elastic": True}, {"rigid_residuals": False}):
            poses = full_model_poses(machine, rhos, "elastic", **kwargs)
            np.testing.assert_allclose(poses.tcp, tcp, rtol=0, atol=TOLERANCE_M)
            np.testing.assert_allclose(poses.rotation_rad, angle, rtol=0, atol=TOLERANCE_M)
        # a warm start from a nearby geometry's deformations lands on the same equilibria
        nearby = full_model_poses(machine, rhos, "elastic", force_elastic=True).deformation
        warm = full_model_poses(machine, rhos, "elastic", deformations=1.3 * nearby)
        np.testing.assert_allclose(warm.tcp, tcp, rtol=0, atol=TOLERANCE_M)
        if not errors:  # the loops close: the rigid gate answers every sample, no Newton needed
            assert full_model_poses(machine, rhos, "elastic").elastic_solves == 0


def test_rigid_residuals_skipped_after_the_first_miss_only_on_request(rng):
    machine = _random_machine(rng)
    rhos = _random_postures(rng, machine, 4)
    full = full_model_poses(machine, rhos, "elastic")
    light = full_model_poses(machine, rhos, "elastic", rigid_residuals=False)
    assert np.all(full.rigid_residual_m > 1e-9) and full.rigid_residual_m[0] == light.rigid_residual_m[0]
    assert np.all(np.isnan(light.rigid_residual_m[1:]))
    np.testing.assert_array_equal(full_model_poses(machine, rhos, "rigid", rigid_residuals=False).rigid_residual_m, full.rigid_residual_m)


def test_rigid_poses_are_the_rigid_closure(rng):
    machine = _random_machine(rng)
    rhos = _random_postures(rng, machine, 4)
    poses = full_model_poses(machine, rhos, "rigid")
    model, data = machine.model, machine.model.createData()
    for k, rho in enumerate(rhos):
        closure = machine.solver.solve(rho)
        # the same closure, from a warm start computed for all samples at once (rounding apart)
        assert abs(poses.rigid_residual_m[k] - closure.residual_m) < 1e-15
        np.testing.assert_allclose(poses.rigid_q[k], closure.q, rtol=0, atol=TOLERANCE_M)
        pin.framesForwardKinematics(model, data, closure.q)
        np.testing.assert_allclose(poses.tcp[k], data.oMf[machine.omodel.frame_id("tcp")].translation, rtol=0, atol=TOLERANCE_M)
    assert not np.allclose(poses.tcp, _one_at_a_time(machine, rhos)[0], rtol=0, atol=1e-9)  # over-constrained: they differ


def test_beyond_assumptions_warm_starts_change_nothing():
    name = "axis_tilt_y_b"
    effects = beyond_assumptions(PROTOTYPE, parameters=(name,), grid=2, closure="elastic")
    assert [e.magnitude for e in effects] == [0.05, 0.1, 0.5]
    for effect in effects:
        geometry = PROTOTYPE.with_parameter(name, from_boundary(name, effect.magnitude))
        cold = discrepancy(geometry, 2, pss_geometry=PROTOTYPE, closure="elastic")  # no warm start
        for field in ("max_tcp_difference_m", "max_orientation_error_rad", "max_reading_difference_m", "max_closure_residual_m"):
            assert abs(getattr(effect.discrepancy, field) - getattr(cold, field)) < TOLERANCE_M, field


def test_symmetric_twins_give_the_direct_figures():
    """On a cyclically symmetric base, Y- and Z-leg errors take their X-leg twin's elastostatic
    figures: the same as computing them, to 1e-9 mm; their rigid misfits are their own."""
    names = ("axis_tilt_x_a", "axis_tilt_y_a", "axis_tilt_z_a", "bar_diff_x", "bar_diff_z")
    assert cyclic_twins(PROTOTYPE, 2)["axis_tilt_z_a"] == "axis_tilt_x_a"
    effects = beyond_assumptions(PROTOTYPE, parameters=names, magnitudes={"mm": (0.1,), "deg": (0.1,)}, grid=2, closure="elastic")
    for effect in effects:
        geometry = PROTOTYPE.with_parameter(effect.parameter, from_boundary(effect.parameter, 0.1))
        direct = discrepancy(geometry, 2, pss_geometry=PROTOTYPE, closure="elastic")
        for field in ("max_tcp_difference_m", "max_orientation_error_rad", "max_reading_difference_m", "max_closure_residual_m"):
            assert abs(getattr(effect.discrepancy, field) - getattr(direct, field)) < TOLERANCE_M, (effect.parameter, field)
        assert effect.discrepancy.postures == direct.postures
    misfits = {e.parameter: e.discrepancy.max_closure_residual_m for e in effects}
    assert abs(misfits["axis_tilt_y_a"] - misfits["axis_tilt_x_a"]) > 1e-6  # the rigid closure is not symmetric


def test_no_twins_without_symmetry():
    assert cyclic_twins(PROTOTYPE.with_parameter("drho_y", 1e-4), 2) == {}
    assert cyclic_twins(PROTOTYPE.with_parameter("axis_tilt_z_b", 1e-4), 2) == {}


def test_elastic_discrepancy_against_a_cold_solve_per_sample():
    geometry = PROTOTYPE.with_parameter("bar_diff_z", 0.1e-3)
    machine = Machine(geometry)
    samples, _ = reachable_samples(geometry, 2)
    tcp, angle = _one_at_a_time(machine, samples)
    result = discrepancy(geometry, 2, pss_geometry=PROTOTYPE, machine=machine, closure="elastic")
    pss = PSSModel.from_geometry(PROTOTYPE).direct_kinematics(samples)
    assert abs(result.max_tcp_difference_m - np.max(np.linalg.norm(tcp - pss, axis=1))) < TOLERANCE_M
    assert abs(result.max_orientation_error_rad - np.max(angle)) < TOLERANCE_M
    assert result.max_closure_residual_m > 1e-7  # the rigid loops miss: the elastic closure deformed them


def test_elastic_slice_map_against_a_cold_solve_per_point():
    tilted = PROTOTYPE.with_parameter("axis_tilt_x_a", math.radians(0.1))
    machine = Machine(tilted)
    xs = np.linspace(PROTOTYPE.rho_min, PROTOTYPE.rho_max, 4)
    values = _slice_map(PROTOTYPE, tilted, xs, 0.0, machine, "elastic")
    nominal, pss = PSSModel.from_geometry(PROTOTYPE), PSSModel.from_geometry(PROTOTYPE)
    for i, y in enumerate(xs):
        for j, x in enumerate(xs):
            try:
                rho = nominal.inverse_kinematics(np.array([x, y, 0.0]))
            except OrthoglideError:
                assert np.isnan(values[i, j])
                continue
            expected = np.linalg.norm(machine.elastostatics.solve(rho).tcp - pss.direct_kinematics(rho)) * 1e3
            assert abs(values[i, j] - expected) < 1e-9  # mm


def test_elastic_observations_from_the_equilibria(rng):
    machine = _random_machine(rng)
    design = machine.design
    nominal = PSSModel.from_geometry(machine.geometry.nominal())
    model = machine.elastostatics
    midlines = {}
    for key in design.postures:
        result = model.solve(nominal.inverse_kinematics(posture_tcp(key)))
        pin.framesForwardKinematics(model.model, model.data, result.q)
        ends = [model.data.oMf[model.frame_id(f"{leg}_{end}")].translation.copy() for leg in "xyz" for end in "BC"]
        midlines[key] = {i: (ends[2 * i], ends[2 * i + 1]) for i in range(3)}
    expected = observations_from_midlines(design, midlines)
    np.testing.assert_allclose(full_model_observations(machine, closure="elastic"), expected, rtol=0, atol=TOLERANCE_M)
    rigid = full_model_observations(machine, closure="rigid")
    np.testing.assert_array_equal(rigid, machine.readings().readings)
    assert np.max(np.abs(rigid - expected)) > 1e-9  # over-constrained: the closures differ


def test_unknown_closure_is_one_clear_error():
    with pytest.raises(OrthoglideError, match="closure must be one of elastic, rigid"):
        full_model_poses(Machine(PROTOTYPE), np.zeros((1, 3)), "soft")


FIELDS = ("max_tcp_difference_m", "max_orientation_error_rad", "max_reading_difference_m", "max_closure_residual_m")


@pytest.mark.parametrize("tilted_base", [False, True])
def test_beyond_assumptions_equals_one_cold_discrepancy_per_geometry(rng, tilted_base):
    """The report's path (warm starts from the previous magnitude, rigid and elastic; the
    twins' rigid misfits on a second machine; the postures' readings from the samples'
    closures; cached samples) against one cold :func:`discrepancy` per geometry on a fresh
    machine, on the prototype (twins) and on a random tilted base (no twins)."""
    base = PROTOTYPE
    if tilted_base:
        base = PROTOTYPE.replace(
            drho=tuple(rng.uniform(-1e-3, 1e-3, 3)), axis_tilt=tuple(tuple(np.radians(rng.uniform(-0.1, 0.1, 2))) for _ in range(3))
        )
    names = ("axis_tilt_x_a", "axis_tilt_y_a", "axis_offset_z_b", "revolute_tilt_z_x", "bar_diff_x", "bar_diff_y")
    machine, rigid = Machine(base), Machine(base)
    effects = beyond_assumptions(base, parameters=names, grid=2, machine=machine, closure="elastic", rigid_machine=rigid)
    assert len(effects) == 3 * len(names)
    assert (not tilted_base) == bool(cyclic_twins(base, 2))
    for effect in effects:
        name = effect.parameter
        geometry = base.with_parameter(name, base.parameter(name) + from_boundary(name, effect.magnitude))
        cold = discrepancy(geometry, 2, pss_geometry=base, closure="elastic")
        for field in FIELDS:
            assert abs(getattr(effect.discrepancy, field) - getattr(cold, field)) < TOLERANCE_M, (effect.parameter, effect.magnitude, field)
        assert (effect.discrepancy.postures, effect.discrepancy.unreachable) == (cold.postures, cold.unreachable)
    assert rigid._elastostatics is None  # the rigid machine never needed its elastostatic model


def test_observations_from_known_poses_equal_new_closures(rng):
    """Readings from the configurations of full_model_poses equal those of new closures,
    where the rigid loops close (rigid rows) and where they miss (elastic rows); rigid
    least-squares poses are not taken for the elastic closure."""
    for errors in (False, True):
        machine = _random_machine(rng, errors)
        nominal = PSSModel.from_geometry(machine.geometry.nominal())
        rhos = np.array([nominal.inverse_kinematics(posture_tcp(k)) for k in machine.design.postures])
        rhos = np.vstack([_random_postures(rng, machine, 3), rhos])
        fresh = full_model_observations(machine, closure="elastic")
        for closure in ("elastic", "rigid"):
            poses = full_model_poses(machine, rhos, closure)
            known = full_model_observations(machine, closure="elastic", known=(rhos, poses))
            np.testing.assert_allclose(known, fresh, rtol=0, atol=TOLERANCE_M)
