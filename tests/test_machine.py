"""The Machine object: in-place geometry updates against models rebuilt from the URDF."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from orthoglide_pin import PROTOTYPE, GeometryError, Machine, OrthoglideModel
from orthoglide_pin.machine.gauges import full_model_readings
from orthoglide_pin.machine.geometry import PARAMETERS, parameter_unit
from orthoglide_pin.machine.postures import POSTURES, commanded_actuators, solve_postures

NAMES = tuple(PARAMETERS)


def random_parameters(rng: np.random.Generator, mm: float = 2.0, deg: float = 1.0) -> np.ndarray:
    """Every parameter (the six and every error parameter) drawn uniform in +-mm / +-deg."""
    return np.array([rng.uniform(-1.0, 1.0) * (mm * 1e-3 if parameter_unit(n) == "mm" else math.radians(deg)) for n in NAMES])


def _largest_placement_difference(a: pin.Model, b: pin.Model) -> float:
    joints = max(np.max(np.abs(x.homogeneous - y.homogeneous)) for x, y in zip(a.jointPlacements, b.jointPlacements))
    frames = max(np.max(np.abs(x.placement.homogeneous - y.placement.homogeneous)) for x, y in zip(a.frames, b.frames))
    return max(joints, frames)


def _assert_same_as_rebuilt(machine: Machine) -> None:
    rebuilt = OrthoglideModel.from_geometry(machine.geometry)
    a, b = machine.model, rebuilt.model
    assert [f.name for f in a.frames] == [f.name for f in b.frames]
    assert _largest_placement_difference(a, b) < 1e-12
    for x, y in zip(a.inertias, b.inertias):
        np.testing.assert_allclose(x.matrix(), y.matrix(), rtol=0, atol=1e-12)
    np.testing.assert_array_equal(a.lowerPositionLimit, b.lowerPositionLimit)
    np.testing.assert_array_equal(a.upperPositionLimit, b.upperPositionLimit)
    for cm, cr in zip(machine.omodel.constraints, rebuilt.constraints):
        for attr in ("joint1_placement", "joint2_placement"):
            np.testing.assert_allclose(getattr(cm, attr).homogeneous, getattr(cr, attr).homogeneous, rtol=0, atol=1e-12)
    # Closed postures: the machine's solver against a fresh solver on the rebuilt model.
    fresh = solve_postures(machine.geometry)
    mine = machine.postures()
    for s, r in zip(mine, fresh):
        assert s.name == r.name
        np.testing.assert_allclose(s.closure.q, r.closure.q, rtol=0, atol=1e-12)
        np.testing.assert_allclose(s.tcp, r.tcp, rtol=0, atol=1e-12)
        assert s.closure.exact == r.closure.exact


def test_parameter_updates_equal_rebuilt_models(rng):
    machine = Machine(PROTOTYPE)
    for _ in range(4):  # successive updates: each starts from the previous machine
        machine.set_parameters(random_parameters(rng))
        assert machine.parameter_vector().shape == (len(NAMES),)
        _assert_same_as_rebuilt(machine)


def test_each_error_parameter_alone_moves_the_model_as_the_urdf_does(rng):
    machine = Machine(PROTOTYPE)
    reference = OrthoglideModel.from_geometry(PROTOTYPE).model
    for k, name in enumerate(NAMES):
        values = np.zeros(len(NAMES))
        values[k] = 1e-3 if parameter_unit(name) == "mm" else math.radians(0.5)
        machine.set_parameters(values)
        rebuilt = OrthoglideModel.from_geometry(machine.geometry).model
        assert _largest_placement_difference(machine.model, rebuilt) < 1e-12, name
        # The parameter does move something (the comparison above is not vacuous).
        assert _largest_placement_difference(machine.model, reference) > 1e-4, name


def test_back_to_the_first_geometry_restores_the_model(rng):
    machine = Machine(PROTOTYPE)
    reference = OrthoglideModel.from_geometry(PROTOTYPE)
    machine.set_parameters(random_parameters(rng))
    machine.set_geometry(PROTOTYPE)
    assert _largest_placement_difference(machine.model, reference.model) < 1e-15


def test_the_base_dimensions_change_in_place_too():
    machine = Machine(PROTOTYPE)
    machine.set_geometry(PROTOTYPE.replace(L=0.3, d=0.07, r=0.025, rho_min=-0.09, rho_max=0.05, drho=(1e-3, 0.0, -1e-3)))
    _assert_same_as_rebuilt(machine)
    assert machine.solver.angle_weight == 0.07


def test_updates_do_not_parse_a_urdf(monkeypatch, rng):
    machine = Machine(PROTOTYPE)
    calls = []
    original = pin.buildModelFromXML
    monkeypatch.setattr(pin, "buildModelFromXML", lambda *a, **k: calls.append(1) or original(*a, **k))
    machine.set_parameters(random_parameters(rng))
    machine.postures()
    machine.readings()
    assert calls == []


def test_caches_follow_the_geometry(rng):
    machine = Machine(PROTOTYPE)
    before = machine.readings().readings.copy()
    assert machine.readings() is machine.readings()  # cached
    machine.set_parameters(random_parameters(rng))
    after = machine.readings()
    np.testing.assert_allclose(after.readings, full_model_readings(machine.geometry).readings, rtol=0, atol=1e-13)
    assert np.max(np.abs(after.readings - before)) > 1e-5
    np.testing.assert_allclose(machine.nominal_pss.inverse_kinematics(np.zeros(3)), commanded_actuators(machine.geometry, POSTURES[0]))
    built = []
    assert machine.memo("thing", lambda: built.append(1) or "value") == "value"
    assert machine.memo("thing", lambda: built.append(1) or "other") == "value"
    machine.set_parameters(random_parameters(rng))
    assert machine.memo("thing", lambda: built.append(1) or "other") == "other"
    assert built == [1, 1]


@pytest.mark.parametrize(
    "values, message",
    [
        (np.full(len(NAMES) - 1, 0.0), "30 values"),
        (np.zeros((len(NAMES), 1)), "30 values"),
        (np.where(np.arange(len(NAMES)) == 4, np.nan, 0.0), "dL_y"),
        (np.where(np.arange(len(NAMES)) == 0, np.inf, 0.0), "drho_x"),
        (["a"] * len(NAMES), "numbers"),
    ],
)
def test_bad_parameter_vectors_are_refused_at_the_machine(values, message):
    machine = Machine(PROTOTYPE)
    with pytest.raises(GeometryError, match=message):
        machine.set_parameters(values)
    assert machine.geometry == PROTOTYPE
    _assert_same_as_rebuilt(machine)


def test_unknown_names_and_non_geometries_are_refused():
    machine = Machine(PROTOTYPE)
    with pytest.raises(GeometryError, match="unknown parameter"):
        machine.set_parameters([0.0], names=("no_such",))
    with pytest.raises(GeometryError, match="Geometry"):
        machine.set_geometry({"L_mm": 300})  # type: ignore[arg-type]
    with pytest.raises(GeometryError, match="bar_length_diff_x leaves a bar"):
        machine.set_parameters([1.0], names=("bar_diff_x",))
    assert machine.geometry == PROTOTYPE


def test_visual_model_is_built_on_request_for_the_current_geometry(rng):
    machine = Machine(PROTOTYPE)
    assert machine.omodel.visual_model.ngeoms == 0
    machine.set_parameters(random_parameters(rng))
    visual = machine.visual_model()
    reference = OrthoglideModel.from_geometry(machine.geometry).visual_model
    assert visual.ngeoms == reference.ngeoms > 0
    for a, b in zip(visual.geometryObjects, reference.geometryObjects):
        assert a.name == b.name
        np.testing.assert_allclose(a.placement.homogeneous, b.placement.homogeneous, rtol=0, atol=1e-12)


def test_every_reader_of_a_moved_machines_elastostatic_model_sees_the_current_geometry(rng):
    # The machine writes a geometry change into its elastostatic model when the model is next
    # read (Machine.elastostatics), not in set_geometry: every study path that reads it after a
    # move must get the model of the machine's geometry, against models built for it afresh.
    from orthoglide_pin.machine.elastic_closure import closure_solver
    from orthoglide_pin.machine.elastostatics import ElastostaticModel
    from orthoglide_pin.study.elastic_sensitivity import ElasticReadingSensitivity, elastic_reading_sensitivity
    from orthoglide_pin.study.full_model import full_model_poses

    rho = commanded_actuators(PROTOTYPE, "XMax")
    machine = Machine(PROTOTYPE)
    held = machine.elastostatics  # a reference kept across the moves
    closure_solver(machine, "elastic").solve(rho)
    elastic_reading_sensitivity(machine).readings()
    for _ in range(2):
        machine.set_parameters(random_parameters(rng, mm=0.2, deg=0.1))
        geometry = machine.geometry
        fresh = ElastostaticModel(geometry)
        expected = fresh.solve(rho)
        # the full model's poses (the elastostatic equilibria read through the property)
        poses = full_model_poses(machine, rho[None, :], "elastic", force_elastic=True)
        np.testing.assert_allclose(poses.tcp[0], expected.tcp, rtol=0, atol=1e-12)
        # the elastic closure solver (rebuilt per geometry, from the property)
        np.testing.assert_allclose(closure_solver(machine, "elastic").solve(rho).q, expected.q, rtol=0, atol=1e-12)
        # the elastic reading sensitivity kept with the machine
        np.testing.assert_allclose(
            elastic_reading_sensitivity(machine).readings(), ElasticReadingSensitivity(geometry).readings(), rtol=0, atol=1e-12
        )
        # the property itself, and the reference kept across the move once it was read again
        assert machine.elastostatics is held and held.geometry == geometry
        np.testing.assert_allclose(held.solve(rho).tcp, expected.tcp, rtol=0, atol=1e-12)
