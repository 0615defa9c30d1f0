"""In-place updates of the VJM model against VJM models built afresh for the same geometry."""

from __future__ import annotations

import math

import numpy as np
import pytest

from orthoglide_pin import PROTOTYPE, GeometryError, Machine
from orthoglide_pin.closedchain.elastostatics import ElastostaticSolver
from orthoglide_pin.machine import elastostatics as elastostatics_module
from orthoglide_pin.machine import vjm as vjm_module
from orthoglide_pin.machine.elastostatics import ElastostaticModel, make_loads
from orthoglide_pin.machine.geometry import PARAMETERS, Geometry, parameter_unit
from orthoglide_pin.machine.vjm import SpringFactors, build_vjm, update_vjm, vjm_builds

NAMES = tuple(PARAMETERS)
TOLERANCE = 1e-12
RHO = np.array([PROTOTYPE.L + 0.010, PROTOTYPE.L - 0.020, PROTOTYPE.L + 0.005])
#: A TCP wrench (N, N m) and gravity along -z (m/s^2).
LOADS = make_loads(tcp_wrench=(30.0, -20.0, 50.0, 1.0, -0.5, 0.8), gravity=(0.0, 0.0, -9.80665))
#: Cut choices: the platform on a leg or free, either parallelogram cut, with and without bar nodes.
VARIANTS = (("x", "pa4", ()), ("free", "pa2", (0.3, 0.5)), ("z", "pa2", ()))


def random_geometry(rng: np.random.Generator, mm: float, deg: float, base: Geometry = PROTOTYPE) -> Geometry:
    """Every parameter of PARAMETERS (the six and every error parameter) uniform in +-mm / +-deg."""
    geometry = base
    for name in NAMES:
        scale = mm * 1e-3 if parameter_unit(name) == "mm" else math.radians(deg)
        geometry = geometry.with_parameter(name, rng.uniform(-1.0, 1.0) * scale)
    return geometry


def differences(updated, fresh) -> dict[str, float]:
    """Largest difference per kind of model data between two VJM models [m, rad, kg, kg m^2, N/m, ...]."""
    a, b = updated.chain.model, fresh.chain.model
    assert list(a.names) == list(b.names) and [f.name for f in a.frames] == [f.name for f in b.frames]
    assert [s.name for s in updated.springs] == [s.name for s in fresh.springs]
    return {
        "joint placements": max(np.max(np.abs(x.homogeneous - y.homogeneous)) for x, y in zip(a.jointPlacements, b.jointPlacements)),
        "frame placements": max(np.max(np.abs(x.placement.homogeneous - y.placement.homogeneous)) for x, y in zip(a.frames, b.frames)),
        "inertias": max(np.max(np.abs(x.matrix() - y.matrix())) for x, y in zip(a.inertias, b.inertias)),
        "limits": float(
            max(np.max(np.abs(a.lowerPositionLimit - b.lowerPositionLimit)), np.max(np.abs(a.upperPositionLimit - b.upperPositionLimit)))
        ),
        "anchors": max(
            np.max(np.abs(getattr(x, attr).homogeneous - getattr(y, attr).homogeneous))
            for x, y in zip(updated.chain.constraints, fresh.chain.constraints)
            for attr in ("joint1_placement", "joint2_placement")
        ),
        # relative: the bar springs are about 1e7 N/m
        "springs": max(
            np.max(np.abs(x.stiffness - y.stiffness)) / np.max(np.abs(y.stiffness)) for x, y in zip(updated.springs, fresh.springs)
        ),
    }


def assert_same_model(updated, fresh) -> None:
    gaps = differences(updated, fresh)
    assert all(gap < TOLERANCE for gap in gaps.values()), gaps
    assert updated.geometry == fresh.geometry and updated.factors == fresh.factors


def assert_same_equilibria(model: ElastostaticModel, fresh: ElastostaticModel) -> None:
    for loads in (make_loads(), LOADS):
        mine, theirs = model.solve(RHO, loads), fresh.solve(RHO, loads)
        np.testing.assert_allclose(mine.q, theirs.q, rtol=0, atol=TOLERANCE)
        np.testing.assert_allclose(mine.tcp, theirs.tcp, rtol=0, atol=TOLERANCE)
        assert mine.elastic_energy_J == pytest.approx(theirs.elastic_energy_J, rel=1e-9, abs=1e-15)


@pytest.mark.parametrize("platform_on, cut, nodes", VARIANTS)
def test_successive_updates_equal_fresh_builds(rng, platform_on, cut, nodes):
    vjm = build_vjm(PROTOTYPE, platform_on, cut, bar_nodes=nodes)
    for _ in range(3):  # each update starts from the previous one
        geometry = random_geometry(rng, mm=2.0, deg=1.0)
        vjm = update_vjm(vjm, geometry)
        assert_same_model(vjm, build_vjm(geometry, platform_on, cut, bar_nodes=nodes))


def test_the_base_dimensions_and_limits_change_in_place_too():
    geometry = PROTOTYPE.replace(L=0.3, d=0.07, r=0.025, rho_min=-0.09, rho_max=0.05)
    vjm = update_vjm(build_vjm(PROTOTYPE), geometry)
    assert_same_model(vjm, build_vjm(geometry))
    fresh = differences(build_vjm(PROTOTYPE), build_vjm(geometry))
    assert all(gap > 1e-4 for name, gap in fresh.items()), fresh  # every kind of data does change


def test_spring_factors_change_in_place():
    factors = SpringFactors(bar_axial=3.0, bar_bending=0.5, bar_torsion=2.0, actuator=0.1)
    vjm = update_vjm(build_vjm(PROTOTYPE), PROTOTYPE, factors)
    assert_same_model(vjm, build_vjm(PROTOTYPE, factors=factors))
    with pytest.raises(GeometryError, match="positive and finite"):
        update_vjm(vjm, PROTOTYPE, SpringFactors(actuator=0.0))


def test_elastostatic_model_updates_equal_fresh_models_with_and_without_loads(rng):
    model = ElastostaticModel(PROTOTYPE, "y", "pa2")
    solver = model.solver
    for _ in range(3):
        # Small errors: the over-constrained assembly closes by deforming within the small-deflection range.
        geometry = random_geometry(rng, mm=0.2, deg=0.1)
        model.set_geometry(geometry)
        fresh = ElastostaticModel(geometry, "y", "pa2")
        assert model.solver is solver and model.geometry == geometry
        assert_same_model(model.vjm, fresh.vjm)
        assert_same_equilibria(model, fresh)
        assert_same_solver_state(model.solver, fresh.solver)


def assert_same_solver_state(solver: ElastostaticSolver, fresh: ElastostaticSolver) -> None:
    """Every array, spring and number the solver holds equals a freshly constructed solver's."""
    for name, value in vars(fresh).items():
        mine = getattr(solver, name)
        if isinstance(value, np.ndarray):
            np.testing.assert_allclose(mine, value, rtol=1e-14, atol=0, err_msg=name)
        elif name == "springs":
            for x, y in zip(mine, value):
                assert x.name == y.name and np.array_equal(x.v, y.v)
                np.testing.assert_allclose(x.stiffness, y.stiffness, rtol=1e-14, atol=0, err_msg=x.name)
        elif isinstance(value, (int, float, str, bool)):
            assert mine == value, name


@pytest.mark.parametrize("omission", ["anchors", "inertias", "springs", "solver springs", "limits"])
def test_a_planted_omission_is_caught(monkeypatch, omission):
    geometry = PROTOTYPE.with_parameter("axis_tilt_x_a", math.radians(0.1)).replace(L=0.3, d=0.07, r=0.025, rho_min=-0.09, rho_max=0.05)
    model = ElastostaticModel(PROTOTYPE)
    built = model.vjm
    if omission == "anchors":
        monkeypatch.setattr(vjm_module, "_write_anchors", lambda chain: None)
    elif omission == "inertias":
        monkeypatch.setattr(vjm_module._ModelWriter, "appendBodyToJoint", lambda self, joint, inertia, placement: None)
    elif omission == "springs":
        monkeypatch.setattr(vjm_module, "_springs", lambda model, g, factors, nodes: built.springs)
    elif omission == "solver springs":
        monkeypatch.setattr(elastostatics_module, "_write_springs", lambda solver, springs: None)
    else:
        monkeypatch.setattr(vjm_module._ModelWriter, "__init__", _writer_without_limits(vjm_module._ModelWriter.__init__))
    model.set_geometry(geometry)
    monkeypatch.undo()
    fresh = ElastostaticModel(geometry)
    gaps = differences(model.vjm, fresh.vjm)
    if omission == "solver springs":  # the model is right, the solver's matrices are not
        assert all(gap < TOLERANCE for gap in gaps.values()), gaps
        with pytest.raises(AssertionError):
            assert_same_equilibria(model, fresh)
    else:  # the omitted kind, and only it, differs
        assert gaps[omission] > 1e-6 and all(gap < TOLERANCE for name, gap in gaps.items() if name != omission), gaps


def _writer_without_limits(init):
    def planted(self, model):
        init(self, model)
        self.lowerPositionLimit = model.lowerPositionLimit.copy()
        self.upperPositionLimit = model.upperPositionLimit.copy()

    return planted


def test_the_machine_builds_its_elastostatic_model_once(rng):
    machine = Machine(PROTOTYPE)
    model = machine.elastostatics
    builds = vjm_builds()
    for _ in range(3):
        before = model.geometry
        machine.set_geometry(random_geometry(rng, mm=0.2, deg=0.1))
        assert model.geometry == before  # not written on the geometry change: on the next read
        assert machine.elastostatics is model and model.geometry == machine.geometry
    assert vjm_builds() == builds
    fresh = ElastostaticModel(machine.geometry)
    assert vjm_builds() == builds + 1  # the counter does count builds
    assert_same_model(model.vjm, fresh.vjm)
    assert_same_equilibria(model, fresh)


# ---- stiffness parameters through the machine ------------------------------------------


def random_stiffness(rng: np.random.Generator) -> dict[str, float]:
    """A plausible random material, tube and actuator (SI)."""
    young, poisson = rng.uniform(50e9, 250e9), rng.uniform(0.25, 0.35)
    diameter = rng.uniform(0.008, 0.030)
    return {
        "young_modulus_Pa": young,
        "shear_modulus_Pa": young / (2.0 * (1.0 + poisson)),
        "density_kg_per_m3": rng.uniform(1500.0, 8000.0),
        "bar_outer_diameter_m": diameter,
        "bar_wall_thickness_m": rng.uniform(0.05, 0.5) * diameter,
        "actuator_stiffness_N_per_m": rng.uniform(1e7, 3e8),
    }


def test_stiffness_parameters_update_the_elastostatic_model_in_place(rng):
    machine = Machine(PROTOTYPE.with_parameter("axis_tilt_y_b", math.radians(0.05)))
    model = machine.elastostatics
    for _ in range(3):
        values = random_stiffness(rng)
        builds = vjm_builds()
        machine.set_stiffness(**values)
        assert machine.elastostatics is model and vjm_builds() == builds
        np.testing.assert_allclose(machine.parameter_vector(tuple(values)), list(values.values()), rtol=1e-15)
        fresh = ElastostaticModel(machine.geometry)
        assert_same_model(model.vjm, fresh.vjm)
        assert_same_equilibria(model, fresh)


def test_stiffness_and_geometric_parameters_mix_in_one_vector(rng):
    machine = Machine(PROTOTYPE)
    model = machine.elastostatics
    stiffness = random_stiffness(rng)
    names = ("dL_x", "bar_diff_z", *stiffness)
    machine.set_parameters([1e-4, -5e-5, *stiffness.values()], names)
    assert machine.geometry.dL[0] == 1e-4 and machine.geometry.bar_length_diff[2] == -5e-5
    assert machine.geometry.stiffness.material.young_modulus_Pa == stiffness["young_modulus_Pa"]
    assert machine.elastostatics is model
    assert_same_model(model.vjm, ElastostaticModel(machine.geometry).vjm)


def test_springs_and_masses_scale_as_beam_theory_says():
    # Independent of the build code: every bar spring is linear in E and G at a fixed
    # Poisson ratio; every mass and inertia is linear in the density.
    machine = Machine(PROTOTYPE)
    model = machine.elastostatics
    before_springs = [s.stiffness.copy() for s in model.vjm.springs]
    before_inertias = [y.matrix().copy() for y in model.model.inertias]
    m = PROTOTYPE.stiffness.material
    machine.set_stiffness(
        young_modulus_Pa=3.0 * m.young_modulus_Pa,
        shear_modulus_Pa=3.0 * m.shear_modulus_Pa,
        density_kg_per_m3=0.5 * m.density_kg_per_m3,
        actuator_stiffness_N_per_m=0.25 * PROTOTYPE.stiffness.actuator_stiffness_N_per_m,
    )
    assert machine.elastostatics is model  # the read that writes the new springs and masses
    for spring, before in zip(model.vjm.springs, before_springs):
        factor = 0.25 if spring.name.endswith("_actuator_spring") else 3.0
        np.testing.assert_allclose(spring.stiffness, factor * before, rtol=1e-12, atol=0, err_msg=spring.name)
    for inertia, before in zip(model.model.inertias, before_inertias):
        np.testing.assert_allclose(inertia.matrix(), 0.5 * before, rtol=1e-12, atol=1e-18)


def test_rectangular_bar_sections_through_the_machine():
    from orthoglide_pin.machine.sections import RectangularSection

    geometry = PROTOTYPE.replace(stiffness=PROTOTYPE.stiffness.__class__(bar_section=RectangularSection(0.010, 0.020)))
    machine = Machine(geometry)
    model = machine.elastostatics
    machine.set_stiffness(bar_width_m=0.012, bar_height_m=0.025)
    assert machine.geometry.stiffness.bar_section == RectangularSection(0.012, 0.025)
    assert machine.elastostatics is model
    assert_same_model(model.vjm, ElastostaticModel(machine.geometry).vjm)
    with pytest.raises(GeometryError, match="bar_outer_diameter_m does not apply to the bars' section"):
        machine.set_stiffness(bar_outer_diameter_m=0.02)


@pytest.mark.parametrize(
    "values, message",
    [
        ({"young_modulus_Pa": -70e9}, "young_modulus_Pa must be a positive finite number"),
        ({"actuator_stiffness_N_per_m": 0.0}, "actuator_stiffness_N_per_m must be a positive finite number"),
        ({"density_kg_per_m3": math.nan}, "non-finite value"),
        ({"shear_modulus_Pa": 1e9}, "Poisson ratio"),
        ({"bar_wall_thickness_m": 0.02}, "wall thickness"),
        ({"bar_width_m": 0.01}, "bar_width_m does not apply"),
        ({"young_modulus_GPa": 70.0}, "unknown parameter"),
    ],
)
def test_bad_stiffness_values_are_refused_at_the_machine(values, message):
    machine = Machine(PROTOTYPE)
    model = machine.elastostatics
    with pytest.raises(GeometryError, match=message) as error:
        machine.set_stiffness(**values)
    assert "\n" not in str(error.value)
    assert machine.geometry == PROTOTYPE and model.geometry == PROTOTYPE
    assert_same_model(model.vjm, build_vjm(PROTOTYPE))


def test_the_elastic_comparison_moves_one_model_through_geometries_and_factors():
    from orthoglide_pin.machine.pss import PSSModel
    from orthoglide_pin.study import elastic_comparison as ec

    variations = (("default", SpringFactors()), ("actuators 10x softer", SpringFactors(actuator=0.1)))
    builds = vjm_builds()
    effects = ec.elastostatic_comparison(parameters=("axis_tilt_x_a", "bar_diff_y"), grid=2, variations=variations)
    assert vjm_builds() == builds + 1
    pss = PSSModel.from_geometry(PROTOTYPE)
    for effect in effects:  # against a fresh model per geometry and factors
        geometry = PROTOTYPE.with_parameter(effect.parameter, ec.from_boundary(effect.parameter, effect.magnitude))
        samples, _ = ec.reachable_samples(geometry, 2)
        for label, factors in variations:
            fresh = ec._elastic_discrepancy(ElastostaticModel(geometry, factors=factors), samples, pss.direct_kinematics(samples))
            assert effect.elastic_tcp_m[label] == pytest.approx(fresh[0], rel=1e-12, abs=1e-18)
