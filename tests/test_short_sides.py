"""Short sides as beams: beam theory, spring frames, cut invariance, added compliance, updates, files."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pinocchio as pin
import pytest
import yaml

from orthoglide_pin import PROTOTYPE, GeometryError, Machine, dump_geometry, load_geometry
from orthoglide_pin.closedchain.elastostatics import ElastostaticSolver, FrameLoad, Loads, Spring
from orthoglide_pin.closedchain.loader import closed_chain_from_model
from orthoglide_pin.closedchain.springs import add_six_dof_spring
from orthoglide_pin.machine.elastostatics import ElastostaticModel, make_loads
from orthoglide_pin.machine.geometry import LEGS, Geometry
from orthoglide_pin.machine.sections import CircularSection, RectangularSection
from orthoglide_pin.machine.vjm import build_vjm, short_side_stiffness, update_vjm, vjm_builds

from .test_vjm_update import assert_same_equilibria, assert_same_model, random_geometry

WIDTH, HEIGHT = 0.010, 0.020  # deliberately not square: the two bending planes differ
SECTION = RectangularSection(WIDTH, HEIGHT)
RHO = np.array([PROTOTYPE.L + 0.010, PROTOTYPE.L - 0.020, PROTOTYPE.L + 0.005])
LOADS = make_loads(tcp_wrench=(30.0, -20.0, 50.0, 1.0, -0.5, 0.8), gravity=(0.0, 0.0, -9.80665))


def with_beam_short_sides(geometry: Geometry, section=SECTION) -> Geometry:
    return geometry.replace(stiffness=dataclasses.replace(geometry.stiffness, short_sides=section))


BEAMS = with_beam_short_sides(PROTOTYPE)
#: Over-constrained: the loops close only by deforming.
OVER_CONSTRAINED = PROTOTYPE.with_parameter("axis_tilt_x_a", math.radians(0.1)).with_parameter("bar_diff_y", 1e-4)


def test_a_short_side_half_deflects_by_beam_theory():
    length, force = 0.5 * PROTOTYPE.d, 50.0
    model = pin.Model()
    tip = add_six_dof_spring(model, 0, pin.SE3(np.eye(3), np.array([length, 0.0, 0.0])), "half")
    model.addFrame(pin.Frame("tip", tip, pin.SE3.Identity(), pin.FrameType.OP_FRAME))
    chain = closed_chain_from_model(model, {"closed_loop": [], "type": [], "name_mot": []})
    solver = ElastostaticSolver(chain, [Spring("half", np.arange(6), short_side_stiffness(BEAMS, length))])
    m = PROTOTYPE.stiffness.material
    E, G = m.young_modulus_Pa, m.shear_modulus_Pa
    nu = E / (2 * G) - 1
    area = WIDTH * HEIGHT
    kappa = 10 * (1 + nu) / (12 + 11 * nu)  # Cowper, rectangle
    # Deflection along y bends about z: I_z = h b^3 / 12 with b the width along y.
    for axis, inertia in ((1, HEIGHT * WIDTH**3 / 12), (2, WIDTH * HEIGHT**3 / 12)):
        wrench = np.zeros(6)
        wrench[axis] = force
        eq = solver.solve(np.zeros(6), Loads(np.zeros(3), (FrameLoad("tip", wrench),)))
        expected = force * length**3 / (3 * E * inertia) + force * length / (kappa * G * area)
        assert eq.q[axis] == pytest.approx(expected, rel=1e-9)
    axial = solver.solve(np.zeros(6), Loads(np.zeros(3), (FrameLoad("tip", np.array([force, 0, 0, 0, 0, 0])),)))
    assert axial.q[0] == pytest.approx(force * length / (E * area), rel=1e-9)
    with pytest.raises(GeometryError, match="rigid"):
        short_side_stiffness(PROTOTYPE, length)


def _world(model: pin.Model, data: pin.Data, joint: str) -> pin.SE3:
    return data.oMi[model.getJointId(joint)]


@pytest.mark.parametrize("cut", ["pa4", "pa2"])
def test_short_side_springs_sit_at_the_ends_along_the_sides(cut):
    # Independent of the construction: the ends and middles from the frames B, C and the
    # bar joints; each spring at its tip end, x from the middle (the clamp) to that end,
    # y along the parallelogram's revolute axes.
    vjm = build_vjm(BEAMS.with_parameter("revolute_tilt_y_a", math.radians(1.0)), "x", cut)
    model = vjm.chain.model
    data = model.createData()
    pin.framesForwardKinematics(model, data, np.zeros(model.nq))
    for leg in LEGS:
        B, C = (data.oMf[model.getFrameId(f"{leg}_{n}")].translation for n in ("B", "C"))
        for side, middle, ends in ((1, B, ("pa1", "pa3")), (2, C, ("pa2", "pa4"))):
            for pa in ends:
                end = _world(model, data, f"{leg}_{pa}")
                half = end.translation - middle
                assert np.linalg.norm(half) == pytest.approx(0.5 * PROTOTYPE.d, rel=1e-12)
                joints = [f"{leg}_short{side}_{pa}_spring_{s}" for s in ("tx", "rz")]
                # The first joint of the spring in the tree: tx, or rz for a reversed one.
                first = min(joints, key=model.getJointId)
                spring = _world(model, data, first)
                np.testing.assert_allclose(spring.translation, end.translation, rtol=0, atol=1e-15)
                np.testing.assert_allclose(spring.rotation[:, 0], half / np.linalg.norm(half), rtol=0, atol=1e-12)
                np.testing.assert_allclose(spring.rotation[:, 1], end.rotation[:, 1], rtol=0, atol=1e-12)


def test_beam_short_sides_change_nothing_without_load_where_the_loops_close():
    rigid, beams = ElastostaticModel(PROTOTYPE).solve(RHO), ElastostaticModel(BEAMS).solve(RHO)
    np.testing.assert_allclose(beams.tcp, rigid.tcp, rtol=0, atol=1e-12)
    assert beams.elastic_energy_J < 1e-20
    short = [name for name in beams.spring_deflections if "_short" in name]
    assert len(short) == 12 and max(np.max(np.abs(beams.spring_deflections[n])) for n in short) < 1e-12
    assert not any("_short" in name for name in beams.bar_axial_forces_N)


@pytest.mark.parametrize("short_sides", ["rigid", "beams"])
def test_cut_choices_agree_under_loads_and_preload(short_sides):
    geometry = OVER_CONSTRAINED if short_sides == "rigid" else with_beam_short_sides(OVER_CONSTRAINED)
    for loads in (make_loads(), LOADS, make_loads(gravity=(0.0, 0.0, -9.80665))):
        results = [
            ElastostaticModel(geometry, on, cut).solve(RHO, loads)
            for on, cut in (("x", "pa4"), ("x", "pa2"), ("free", "pa2"), ("z", "pa4"))
        ]
        for other in results[1:]:
            np.testing.assert_allclose(other.tcp, results[0].tcp, rtol=0, atol=1e-12)
            np.testing.assert_allclose(other.platform_rotation_rad, results[0].platform_rotation_rad, rtol=0, atol=1e-12)
            assert other.elastic_energy_J == pytest.approx(results[0].elastic_energy_J, rel=1e-9, abs=1e-18)


def _compliance(geometry: Geometry) -> np.ndarray:
    model = ElastostaticModel(geometry)
    return model.stiffness(model.solve(RHO)).compliance


def test_beam_short_sides_only_add_compliance_and_less_as_they_thicken():
    rigid = _compliance(PROTOTYPE)
    added = _compliance(BEAMS) - rigid
    thick = _compliance(with_beam_short_sides(PROTOTYPE, RectangularSection(5 * WIDTH, 5 * HEIGHT))) - rigid
    scale = np.max(np.abs(rigid))
    # Springs in series: the compliance grows (positive semi-definite difference), and not trivially.
    assert np.linalg.eigvalsh(added).min() > -1e-9 * scale
    assert np.linalg.eigvalsh(added).max() > 1e-3 * np.linalg.eigvalsh(rigid).max()
    assert np.linalg.eigvalsh(thick).min() > -1e-9 * scale
    # Five times the sizes: bending 625x stiffer, axial and shear 25x.
    assert np.linalg.eigvalsh(thick).max() < np.linalg.eigvalsh(added).max() / 20


def test_beam_short_sides_update_in_place_and_switching_builds_once(rng):
    vjm = build_vjm(BEAMS, "free", "pa2")
    for _ in range(2):
        geometry = with_beam_short_sides(random_geometry(rng, mm=2.0, deg=1.0), CircularSection(rng.uniform(0.01, 0.03)))
        vjm = update_vjm(vjm, geometry)
        assert_same_model(vjm, build_vjm(geometry, "free", "pa2"))
    with pytest.raises(GeometryError, match="other joints"):
        update_vjm(vjm, PROTOTYPE)
    machine = Machine(PROTOTYPE)
    model = machine.elastostatics
    builds = vjm_builds()
    machine.set_geometry(BEAMS)  # rigid -> beams: new spring joints, one build (on the next read)
    assert machine.elastostatics is model and vjm_builds() == builds + 1
    machine.set_parameters([1e-4], names=("dL_z",))  # then in place again
    assert machine.elastostatics is model and vjm_builds() == builds + 1
    fresh = ElastostaticModel(machine.geometry)
    assert_same_model(model.vjm, fresh.vjm)
    assert_same_equilibria(model, fresh)


def test_short_side_sections_in_the_geometry_file(tmp_path):
    path = tmp_path / "g.yaml"
    path.write_text(yaml.safe_dump({"stiffness": {"short_sides": {"section": "rectangle", "width_mm": 10, "height_mm": 20}}}))
    geometry = load_geometry(path)
    assert geometry.stiffness.short_side_section == RectangularSection(0.010, 0.020)
    path.write_text(dump_geometry(geometry))
    assert load_geometry(path) == geometry
    assert PROTOTYPE.stiffness.short_side_section is None
    for bad, needle in (
        ("beam", "short_sides must be 'rigid' or a section"),
        ({"section": "rectangle", "width_mm": 10}, "needs height_mm"),
        ({"section": "tube", "outer_diameter_mm": 10, "wall_thickness_mm": -1}, "wall_thickness_mm must be positive"),
    ):
        path.write_text(yaml.safe_dump({"stiffness": {"short_sides": bad}}))
        with pytest.raises(GeometryError) as info:
            load_geometry(path)
        assert needle in str(info.value) and "\n" not in str(info.value) and str(path) in str(info.value)
