"""Tests written for the surviving mutants of ``machine/gauges.py`` (docs/mutation-testing.md).

Each compares the gauge code with a computation that shares none of it:

* a hand formula for one raw reading of the PSS model (similar triangles): the midline from
  the carriage point ``a_i e_i`` to the TCP ``p`` meets the gauge plane ``x_i = g`` where its
  ``j`` coordinate is ``p_j (g - a_i) / (p_i - a_i)``; the gauge plane lies a fraction ``f``
  of the way from ``a_i^0`` to ``p_i^0`` at Zero;
* central finite differences of the full model's readings;
* bisection on the distance of a point to a line; eq. (14) from the reading names.
"""

import numpy as np
import pytest

from orthoglide_pin import PROTOTYPE, ClosureSolver, OrthoglideModel, PSSModel
from orthoglide_pin.machine.gauges import (
    READINGS,
    ZERO,
    ExperimentDesign,
    bar_contact,
    full_model_midlines,
    full_model_readings,
    gauge_reading,
    paper_design,
    pss_midlines,
    pss_readings,
    reading_axes,
    relative_reading,
    stroke_design,
    two_gauge_design,
)
from orthoglide_pin.machine.postures import frame_position
from orthoglide_pin.study.sensitivity import ReadingSensitivity

from .utils import random_six_parameters


def hand_crossing(geometry, leg: int, direction: int, target, fraction: float) -> float:
    """Raw reading [m] of the gauge at ``fraction`` of leg ``leg`` (placed at Zero), along
    ``direction``, at the posture commanded to the TCP ``target`` [m]: PSS model, by hand."""
    pss = PSSModel.from_geometry(geometry)
    nominal = PSSModel.from_geometry(geometry.nominal())
    zero_rho, rho = nominal.inverse_kinematics(np.zeros(3)), nominal.inverse_kinematics(np.asarray(target, dtype=float))
    p0, p = pss.direct_kinematics(zero_rho), pss.direct_kinematics(rho)
    a0, a = zero_rho[leg] + geometry.drho[leg], rho[leg] + geometry.drho[leg]
    plane = a0 + fraction * (p0[leg] - a0)
    return p[direction] * (plane - a) / (p[leg] - a)


def hand_relative(geometry, leg: int, direction: int, target, fraction: float) -> float:
    """The same gauge's reading at ``target`` minus its reading at Zero [m]."""
    return hand_crossing(geometry, leg, direction, target, fraction) - hand_crossing(geometry, leg, direction, ZERO, fraction)


def along(leg: int, stroke: float) -> tuple[float, float, float]:
    """The commanded TCP [m] moved by ``stroke`` along a leg's axis (by hand, not ``stroke_tcp``)."""
    p = [0.0, 0.0, 0.0]
    p[leg] = stroke
    return tuple(p)


def hand_readings_at_half(geometry) -> np.ndarray:
    """The twelve readings of eq. (11) with the gauges at the leg's middle, by hand [m]."""
    out = []
    for name in READINGS:
        leg, direction = reading_axes(name)
        stroke = geometry.rho_max if name.endswith("+") else geometry.rho_min
        out.append(hand_relative(geometry, leg, direction, along(leg, stroke), 0.5))
    return np.array(out)


@pytest.fixture(scope="module")
def geometry():
    return random_six_parameters(np.random.default_rng(4242))


# ---- designs -------------------------------------------------------------------------------


def test_paper_design_names_and_fraction(geometry):
    design = paper_design(geometry, fraction=0.3)
    assert design.names == READINGS
    expected = []
    for name in READINGS:
        leg, direction = reading_axes(name)
        stroke = geometry.rho_max if name.endswith("+") else geometry.rho_min
        expected.append(hand_relative(geometry, leg, direction, along(leg, stroke), 0.3))
    assert np.max(np.abs(np.array(expected) - hand_readings_at_half(geometry))) > 1e-5  # 0.3 is not the middle
    np.testing.assert_allclose(pss_readings(geometry, design), expected, rtol=0, atol=1e-13)


def test_default_gauge_position_is_the_leg_middle(geometry):
    # the paper's gauge: halfway between B_i and C_i (f = 1/2) unless told otherwise
    target = (0.02, -0.03, 0.01)  # any TCP, not only a stroke along one axis
    design = ExperimentDesign(
        (
            gauge_reading("g", 0, 2, target),
            relative_reading("r", 1, 0, -0.04),
        )
    )
    expected = [hand_relative(geometry, 0, 2, target, 0.5), hand_relative(geometry, 1, 0, along(1, -0.04), 0.5)]
    np.testing.assert_allclose(pss_readings(geometry, design), expected, rtol=0, atol=1e-13)
    np.testing.assert_allclose(pss_readings(geometry, paper_design(geometry)), hand_readings_at_half(geometry), rtol=0, atol=1e-13)
    strokes = stroke_design(geometry, (0.03,))
    expected = [hand_relative(geometry, leg, d, along(leg, 0.03), 0.5) for leg in range(3) for d in range(3) if d != leg]
    np.testing.assert_allclose(pss_readings(geometry, strokes), expected, rtol=0, atol=1e-13)


def test_stroke_design_skips_every_zero_stroke_and_accepts_the_limits(geometry):
    with_zeros = stroke_design(geometry, (0.0, 0.03, 0.0, -0.05))
    assert with_zeros.names == stroke_design(geometry, (0.03, -0.05)).names
    assert len(with_zeros.names) == 12
    limits = stroke_design(geometry, (geometry.rho_max, geometry.rho_min), fraction=0.4)
    expected = [
        hand_relative(geometry, leg, d, along(leg, s), 0.4)
        for s in (geometry.rho_max, geometry.rho_min)
        for leg in range(3)
        for d in range(3)
        if d != leg
    ]
    np.testing.assert_allclose(pss_readings(geometry, limits), expected, rtol=0, atol=1e-13)


def test_stroke_design_refuses_strokes_beyond_the_limits_in_mm():
    # the prototype's limits: -100 mm and +60 mm
    with pytest.raises(ValueError, match=r"^stroke 60\.5 mm outside \[-100, 60\] mm$"):
        stroke_design(PROTOTYPE, (0.03, 0.0605))
    with pytest.raises(ValueError, match=r"^stroke -100\.5 mm outside \[-100, 60\] mm$"):
        stroke_design(PROTOTYPE, (-0.1005,))
    with pytest.raises(ValueError, match=r"^stroke 1000 mm outside "):
        stroke_design(PROTOTYPE, (1.0,))


def test_two_gauge_design_names_and_values_by_hand(geometry):
    design = two_gauge_design(geometry)
    assert design.names == ("zx|Zero", "zx|XMax", "zx|XMin", "zy|Zero", "zy|YMax", "zy|YMin")
    other = two_gauge_design(geometry, fractions=(0.1, 0.6), legs_directions=((2, 0), (1, 0)))
    assert other.names == ("xz|Zero", "xz|ZMax", "xz|ZMin", "xy|Zero", "xy|YMax", "xy|YMin")
    for d, (f1, f2), legs in ((design, (0.25, 0.75), ((0, 2), (1, 2))), (other, (0.1, 0.6), ((2, 0), (1, 0)))):
        expected = [
            hand_crossing(geometry, leg, direction, along(leg, s), f2) - hand_crossing(geometry, leg, direction, along(leg, s), f1)
            for leg, direction in legs
            for s in (0.0, geometry.rho_max, geometry.rho_min)
        ]
        assert np.min(np.abs(expected)) > 1e-6  # each a real slope times the spacing
        np.testing.assert_allclose(pss_readings(geometry, d), expected, rtol=0, atol=1e-13)


def test_noise_covariance_defaults_to_unit_sigma_eq14():
    # eq. (14) from the names: each reading is two raw readings; the two readings of one
    # gauge (same direction and leg, + and -) share its Zero reading
    design = paper_design(PROTOTYPE)
    expected = np.array([[2.0 if a == b else 1.0 if a[:2] == b[:2] else 0.0 for b in READINGS] for a in READINGS])
    np.testing.assert_array_equal(design.noise_covariance(), expected)
    np.testing.assert_array_equal(design.noise_covariance(1e-6), 1e-12 * expected)


def test_unknown_reading_names_list_the_known_ones():
    known = "xy\\+ yx\\+ xy- yx- yz\\+ zy\\+ yz- zy- xz\\+ zx\\+ xz- zx-"
    with pytest.raises(ValueError, match=rf"^unknown reading 'xx\+'; known: {known}$"):
        reading_axes("xx+")


# ---- the crossing's derivative where the carriage point is off the axes ------------------------


def test_reading_jacobian_with_offset_actuator_axes_matches_finite_differences():
    # With offset actuator axes, B_i has components across its leg (B[d] != 0): the
    # chain rule's d(mu) * (C - B) term then needs B's own coordinate (with B[d] = 0, as
    # at every geometry within the paper's assumptions, C + B and C - B agree).
    geometry = random_six_parameters(np.random.default_rng(5))
    for name, value in (("axis_offset_x_a", 0.003), ("axis_offset_y_b", -0.002), ("axis_offset_z_a", 0.0025)):
        geometry = geometry.with_parameter(name, value)
    design = paper_design(geometry)
    solver = ClosureSolver(OrthoglideModel.from_geometry(geometry))
    midlines = full_model_midlines(geometry, design, solver)[0]
    across = [abs(midlines[key][leg][0][d]) for key in design.postures for leg in range(3) for d in range(3) if d != leg]
    assert max(across) > 1e-3  # B is off the axes by millimetres
    names = ("drho_x", "dL_y", "drho_z", "axis_offset_y_b")
    J = ReadingSensitivity(geometry).jacobian(names, design)
    cols = []
    for n in names:
        plus = full_model_readings(geometry.with_parameter(n, geometry.parameter(n) + 1e-6), design=design)
        minus = full_model_readings(geometry.with_parameter(n, geometry.parameter(n) - 1e-6), design=design)
        assert plus.exact and minus.exact  # offset axes keep the loops closable
        cols.append((plus.readings - minus.readings) / 2e-6)
    np.testing.assert_allclose(J, np.stack(cols, 1), rtol=0, atol=1e-9)


# ---- what the full model's experiment reports --------------------------------------------------


def test_full_model_experiment_reports_each_posture_closure(geometry):
    experiment = full_model_readings(geometry)
    assert experiment.exact and experiment.closure_residual_m < 1e-12
    pss, nominal = PSSModel.from_geometry(geometry), PSSModel.from_geometry(geometry.nominal())
    omodel = OrthoglideModel.from_geometry(geometry)
    data = omodel.model.createData()
    assert set(experiment.tcp) == set(paper_design(geometry).postures) == set(experiment.configurations)
    for key, tcp in experiment.tcp.items():
        rho = nominal.inverse_kinematics(np.array(key))
        np.testing.assert_allclose(tcp, pss.direct_kinematics(rho), rtol=0, atol=1e-12)  # eq. (4), independent
        q = experiment.configurations[key]
        np.testing.assert_allclose(frame_position(omodel, data, q, "tcp"), tcp, rtol=0, atol=1e-15)
        np.testing.assert_allclose(q[omodel.actuated], rho - geometry.L, rtol=0, atol=1e-15)


def test_full_model_experiment_is_inexact_when_a_posture_misses():
    # a tilted platform revolute: the rigid loops cannot all close (least squares)
    geometry = PROTOTYPE.with_parameter("revolute_tilt_x_x", 0.01)
    solver = ClosureSolver(OrthoglideModel.from_geometry(geometry))
    nominal = PSSModel.from_geometry(geometry.nominal())
    results = [solver.solve(nominal.inverse_kinematics(np.array(key))) for key in paper_design(geometry).postures]
    experiment = full_model_readings(geometry, solver)
    assert not all(r.exact for r in results)
    assert experiment.exact is False
    assert experiment.closure_residual_m == pytest.approx(max(r.residual_m for r in results), rel=1e-12, abs=0.0)
    assert experiment.closure_residual_m > 1e-6


def test_pss_midlines_default_to_the_paper_postures(geometry):
    midlines = pss_midlines(geometry)
    assert tuple(midlines) == paper_design(geometry).postures
    pss, nominal = PSSModel.from_geometry(geometry), PSSModel.from_geometry(geometry.nominal())
    for key, ends in midlines.items():
        rho = nominal.inverse_kinematics(np.array(key))
        for i in range(3):
            B, C = ends[i]
            np.testing.assert_allclose(B, (rho[i] + geometry.drho[i]) * np.eye(3)[i], rtol=0, atol=1e-15)
            np.testing.assert_allclose(C, pss.direct_kinematics(rho), rtol=0, atol=1e-15)


# ---- gauges on the bar's surface ----------------------------------------------------------------


def distance_to_axis(x, point, u) -> float:
    w = x - point
    return float(np.linalg.norm(w - (w @ u) * u))


def test_bar_contact_along_oblique_lines_by_bisection():
    # directions not square to the bar: the quadratic's leading coefficient is 1 - (e.u)^2 < 1
    rng = np.random.default_rng(17)
    radius = 0.006
    for _ in range(20):
        point, axis = rng.normal(size=3) * 0.01, rng.normal(size=3)
        u = axis / np.linalg.norm(axis)
        direction = rng.normal(size=3)
        e = direction / np.linalg.norm(direction)
        if abs(e @ u) > 0.9:
            continue
        assert abs(e @ u) > 1e-3
        gauge = point + 0.002 * rng.normal(size=3)
        t = bar_contact(gauge, 3.0 * direction, point, 2.0 * axis, radius)
        hi, lo = 1.0, t - 1e-3
        assert distance_to_axis(gauge + hi * e, point, u) > radius > distance_to_axis(gauge + lo * e, point, u)
        for _ in range(80):
            mid = 0.5 * (hi + lo)
            hi, lo = (mid, lo) if distance_to_axis(gauge + mid * e, point, u) > radius else (hi, mid)
        assert t == pytest.approx(hi, abs=1e-12)


def test_bar_contact_misses_and_grazes():
    x, z = np.array([1.0, 0.0, 0.0]), np.array([0.0, 0.0, 1.0])
    # a line along z at 0.5 from the x axis grazes a bar of radius 0.5 at t = 0
    assert bar_contact(np.array([0.0, 0.5, 0.0]), z, np.zeros(3), x, 0.5) == 0.0
    for gauge, direction in (
        (np.array([0.0, 0.75, 0.0]), z),  # passes 0.75 from the axis: misses
        (np.array([0.0, 0.1, 0.0]), x),  # parallel to the bar: never touches it
    ):
        with pytest.raises(ValueError, match="^the gauge's line misses the bar$"):
            bar_contact(gauge, direction, np.zeros(3), x, 0.5)
