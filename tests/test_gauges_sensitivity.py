import numpy as np
import pytest

from orthoglide_pin import PROTOTYPE
from orthoglide_pin.machine.gauges import (
    READINGS,
    full_model_readings,
    pss_readings,
    pss_readings_jacobian,
    reading_axes,
    reading_posture,
)
from orthoglide_pin.machine.geometry import PARAMETERS, SIX_PARAMETERS, GeometryError, parameter_unit
from orthoglide_pin.study.sensitivity import ReadingSensitivity, analytic_jacobian, resolve_parameters

from .utils import random_six_parameters


def test_reading_names_follow_eq11():
    assert READINGS == ("xy+", "yx+", "xy-", "yx-", "yz+", "zy+", "yz-", "zy-", "xz+", "zx+", "xz-", "zx-")
    assert reading_posture("xy+") == "YMax" and reading_posture("zx-") == "XMin"
    assert reading_axes("xy+") == (1, 0)  # Y leg, measured along x
    with pytest.raises(ValueError):
        reading_posture("xx+")


def test_nominal_machine_reads_zero():
    experiment = full_model_readings(PROTOTYPE)
    assert np.max(np.abs(experiment.readings)) < 1e-15
    assert experiment.exact


@pytest.mark.parametrize("draw", range(5))
def test_full_model_readings_equal_pss_readings_for_six_parameters(draw):
    geometry = random_six_parameters(np.random.default_rng(100 + draw))
    full = full_model_readings(geometry)
    pss = pss_readings(geometry)
    assert np.max(np.abs(pss)) > 1e-4  # the draw really moves the readings (> 0.1 mm)
    assert np.max(np.abs(full.readings - pss)) < 1e-12  # 1e-9 mm


def test_eq11_equals_the_full_model_jacobian_at_the_nominal_geometry():
    J_full = ReadingSensitivity(PROTOTYPE).jacobian(SIX_PARAMETERS)
    np.testing.assert_allclose(J_full, analytic_jacobian(PROTOTYPE), rtol=0, atol=1e-13)


def test_eq11_structure_by_hand_at_xmax():
    # Delta y_x^+ = (0.5 + S) T drho_x + S drho_y - (0.5 + S) T dL_x - ((0.5 + S)/C - 0.5) dL_y
    import math

    alpha = math.asin(PROTOTYPE.rho_max / PROTOTYPE.L)
    S, C, T = math.sin(alpha), math.cos(alpha), math.tan(alpha)
    row = analytic_jacobian(PROTOTYPE)[READINGS.index("yx+")]
    np.testing.assert_allclose(row, [(0.5 + S) * T, S, 0, -(0.5 + S) * T, -((0.5 + S) / C - 0.5), 0], atol=1e-15)


def fd_reading_jacobian(geometry, names, eps=1e-6):
    cols = []
    for name in names:
        plus = full_model_readings(geometry.with_parameter(name, geometry.parameter(name) + eps)).readings
        minus = full_model_readings(geometry.with_parameter(name, geometry.parameter(name) - eps)).readings
        cols.append((plus - minus) / (2 * eps))
    return np.stack(cols, axis=1)


def test_exact_jacobian_matches_finite_differences_of_closed_chain_solves_for_every_parameter(rng):
    geometry = random_six_parameters(rng)
    names = tuple(PARAMETERS)
    J = ReadingSensitivity(geometry).jacobian(names)
    J_fd = fd_reading_jacobian(geometry, names)
    # FD error: truncation ~eps^2 * 1e2, rounding ~1e-16 / eps; both below 1e-9
    np.testing.assert_allclose(J, J_fd, rtol=0, atol=1e-9)
    assert np.all(np.max(np.abs(J), axis=0) > 1e-4)  # every parameter moves some reading


def test_pss_chain_rule_jacobian_matches_the_full_model_away_from_nominal(rng):
    geometry = random_six_parameters(rng)
    np.testing.assert_allclose(ReadingSensitivity(geometry).jacobian(SIX_PARAMETERS), pss_readings_jacobian(geometry), atol=1e-13)


def test_parameter_sets():
    assert resolve_parameters("all") == SIX_PARAMETERS
    assert resolve_parameters("rho") == ("drho_x", "drho_y", "drho_z")
    assert resolve_parameters("L") == ("dL_x", "dL_y", "dL_z")
    assert resolve_parameters("extended") == tuple(PARAMETERS)
    assert resolve_parameters("drho_x, axis_tilt_y_b") == ("drho_x", "axis_tilt_y_b")
    with pytest.raises(GeometryError, match="unknown"):
        resolve_parameters("drho_x,foo")
    with pytest.raises(GeometryError, match="twice"):
        resolve_parameters("drho_x,drho_x")
    assert {parameter_unit(n) for n in PARAMETERS} == {"mm", "deg"}


def test_designs_beyond_the_paper_full_equals_pss_and_ift_matches_fd(rng):
    from orthoglide_pin.machine.gauges import ExperimentDesign, paper_design, stroke_design, two_gauge_design

    geometry = random_six_parameters(rng)
    design = paper_design(geometry, fraction=0.3) + stroke_design(geometry, (0.03, -0.05)) + two_gauge_design(geometry)
    assert len(design.names) == 12 + 12 + 6
    full = full_model_readings(geometry, design=design).readings
    np.testing.assert_allclose(full, pss_readings(geometry, design), atol=1e-12)
    np.testing.assert_allclose(pss_readings_jacobian(geometry, design), ReadingSensitivity(geometry).jacobian("all", design), atol=1e-12)
    names = ("axis_tilt_x_a", "bar_diff_y", "drho_z")
    J = ReadingSensitivity(geometry).jacobian(names, design)
    cols = []
    for n in names:
        plus = full_model_readings(geometry.with_parameter(n, geometry.parameter(n) + 1e-6), design=design).readings
        minus = full_model_readings(geometry.with_parameter(n, geometry.parameter(n) - 1e-6), design=design).readings
        cols.append((plus - minus) / 2e-6)
    np.testing.assert_allclose(J, np.stack(cols, 1), atol=1e-9)
    # the two-gauge observations are absolute: the nominal machine reads zero, and no
    # Zero reading is shared, so their noise is independent (2 sigma^2 each)
    two = two_gauge_design(geometry)
    np.testing.assert_array_equal(two.noise_covariance(1.0), 2 * np.eye(6))
    assert isinstance(design, ExperimentDesign)


def test_bar_contact_by_bisection():
    from orthoglide_pin.machine.gauges import bar_contact

    rng = np.random.default_rng(3)
    for _ in range(20):
        point, axis = rng.normal(size=3) * 0.01, rng.normal(size=3)
        direction = np.cross(axis, rng.normal(size=3))
        gauge = point + 0.002 * rng.normal(size=3)
        radius = 0.006
        t = bar_contact(gauge, direction, point, axis, radius)
        u, e = axis / np.linalg.norm(axis), direction / np.linalg.norm(direction)

        def distance(s, gauge=gauge, e=e, point=point, u=u):
            w = gauge + s * e - point
            return np.linalg.norm(w - (w @ u) * u)

        # independent: bisection from far out on the + side down to the first contact
        hi, lo = 1.0, t - 1e-3
        assert distance(hi) > radius and distance(lo) < radius
        for _ in range(80):
            mid = 0.5 * (hi + lo)
            hi, lo = (mid, lo) if distance(mid) > radius else (hi, mid)
        assert t == pytest.approx(hi, abs=1e-12)


def test_bar_surface_readings_follow_the_midline_to_first_order(rng):
    from orthoglide_pin.machine.gauges import bar_surface_readings
    from orthoglide_pin.machine.urdf import BAR_RADIUS

    assert np.max(np.abs(bar_surface_readings(PROTOTYPE, BAR_RADIUS))) < 1e-15
    geometry = random_six_parameters(rng, 0.002)
    surface = bar_surface_readings(geometry, BAR_RADIUS)
    midline = full_model_readings(geometry).readings
    # A point tip on a round bar that has also moved sideways by s (the other gauge's
    # reading of the same leg and posture) touches off-centre: it reads s^2 / 2R less.
    value = dict(zip(READINGS, midline))
    sideways = np.array([value[next(o for o in READINGS if o[1:] == n[1:] and o != n)] for n in READINGS])
    predicted = -(sideways**2) / (2 * BAR_RADIUS)
    difference = surface - midline
    assert np.max(np.abs(difference)) > 1e-6  # a real effect (> 1e-3 mm) ...
    assert np.max(np.abs(difference - predicted)) < 0.02 * np.max(np.abs(difference))  # ... explained to 2 %


def test_analytic_jacobian_is_eq11_as_printed():
    import math

    def abc(alpha):
        s = math.sin(alpha)
        return s, (0.5 + s) * math.tan(alpha), (0.5 + s) / math.cos(alpha) - 0.5

    (a1, b1, c1) = abc(math.asin(PROTOTYPE.rho_max / PROTOTYPE.L))
    (a2, b2, c2) = abc(math.asin(PROTOTYPE.rho_min / PROTOTYPE.L))
    printed = np.array(  # the matrix of eq. (11), row by row
        [
            [a1, b1, 0, -c1, -b1, 0],
            [b1, a1, 0, -b1, -c1, 0],
            [a2, b2, 0, -c2, -b2, 0],
            [b2, a2, 0, -b2, -c2, 0],
            [0, a1, b1, 0, -c1, -b1],
            [0, b1, a1, 0, -b1, -c1],
            [0, a2, b2, 0, -c2, -b2],
            [0, b2, a2, 0, -b2, -c2],
            [a1, 0, b1, -c1, 0, -b1],
            [b1, 0, a1, -b1, 0, -c1],
            [a2, 0, b2, -c2, 0, -b2],
            [b2, 0, a2, -b2, 0, -c2],
        ]
    )
    np.testing.assert_array_equal(analytic_jacobian(PROTOTYPE), printed)


def test_unknown_names_are_refused_with_the_known_ones():
    from orthoglide_pin.machine.postures import posture_angle

    for name in ("xmin", "XMIN", "XMinimum"):  # no silent fallback to the Min posture
        with pytest.raises(ValueError, match=f"unknown posture '{name}'; known: Zero, XMax, XMin"):
            posture_angle(PROTOTYPE, name)
    sets = r"all, six, rho, L, tilts, offsets, extended \(joined by \+ or ,\)"
    with pytest.raises(GeometryError, match=rf"^unknown parameter\(s\) foo, bar; use {sets} or names from: drho_x, "):
        resolve_parameters("drho_x,foo,bar")
    with pytest.raises(GeometryError, match=r"^unknown parameter\(s\) \(none given\); "):
        resolve_parameters(" , ")
    with pytest.raises(GeometryError, match=r"^parameter listed twice in drho_x, dL_y, drho_x$"):
        resolve_parameters("drho_x,dL_y,drho_x")
