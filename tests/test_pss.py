import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from orthoglide_pin import PROTOTYPE, ActuatorRangeError, PSSModel, UnreachableError
from orthoglide_pin.machine.postures import POSTURES, commanded_actuators, nominal_tcp, posture_angle

from .utils import finite_difference

L = PROTOTYPE.L
NOMINAL = PSSModel.from_geometry(PROTOTYPE)

mm = st.floats(-5e-3, 5e-3)
stroke = st.floats(PROTOTYPE.rho_min, PROTOTYPE.rho_max)


def model(drho, dL) -> PSSModel:
    return PSSModel.from_geometry(PROTOTYPE.replace(drho=tuple(drho), dL=tuple(dL)))


@settings(max_examples=300, deadline=None)
@given(st.tuples(stroke, stroke, stroke), st.tuples(mm, mm, mm), st.tuples(mm, mm, mm))
def test_direct_then_inverse_kinematics_round_trip_over_the_actuator_box(rho_rel, drho, dL):
    pss = model(drho, dL)
    rho = L + np.array(rho_rel)
    p = pss.direct_kinematics(rho)
    back = pss.inverse_kinematics(p, check_limits=False)
    assert np.max(np.abs(back - rho)) < 1e-12  # 1e-9 mm


@settings(max_examples=300, deadline=None)
@given(st.tuples(*[st.floats(-0.09, 0.05)] * 3), st.tuples(mm, mm, mm), st.tuples(mm, mm, mm))
def test_inverse_then_direct_kinematics_round_trip_over_the_workspace(p, drho, dL):
    pss = model(drho, dL)
    p = np.array(p)
    rho = pss.inverse_kinematics(p, check_limits=False)
    assert np.max(np.abs(pss.direct_kinematics(rho, check_limits=False) - p)) < 1e-12


def test_vectorised_calls_match_single_calls(rng):
    pss = model(rng.uniform(-5e-3, 5e-3, 3), rng.uniform(-5e-3, 5e-3, 3))
    rho = L + rng.uniform(PROTOTYPE.rho_min, PROTOTYPE.rho_max, (50, 3))
    p = pss.direct_kinematics(rho)
    assert p.shape == (50, 3)
    for k in (0, 17, 49):
        np.testing.assert_allclose(p[k], pss.direct_kinematics(rho[k]), rtol=0, atol=1e-16)
    J_rho, J_L = pss.jacobians(p, rho)
    assert J_rho.shape == J_L.shape == (50, 3, 3)
    for k in (0, 17, 49):
        single_rho, single_L = pss.jacobians(p[k], rho[k])
        np.testing.assert_allclose(J_rho[k], single_rho, rtol=0, atol=1e-15)
        np.testing.assert_allclose(J_L[k], single_L, rtol=0, atol=1e-15)
    assert np.max(np.abs(J_rho[:, 0, 1:])) > 0.01  # off-diagonal terms away from Zero


def test_the_printed_root_of_eq4_is_the_other_assembly_mode():
    # At the nominal Zero posture: A = 3L^4, B = -2L^6, C = 0.
    A, B, C = 3 * L**4, -2 * L**6, 0.0
    printed = (-B + math.sqrt(B * B - 4 * A * C)) / (2 * A)
    assert printed == pytest.approx(2 * L**2 / 3)
    assert np.allclose(NOMINAL.direct_kinematics(np.full(3, L)), 0.0, atol=1e-15)


def test_jacobians_match_finite_differences(rng):
    for _ in range(20):
        drho = rng.uniform(-5e-3, 5e-3, 3)
        dL = rng.uniform(-5e-3, 5e-3, 3)
        rho = L + rng.uniform(PROTOTYPE.rho_min, PROTOTYPE.rho_max, 3)
        pss = model(drho, dL)
        p = pss.direct_kinematics(rho)
        J_rho, J_L = pss.jacobians(p, rho)
        fd_rho = finite_difference(lambda x, dL=dL, rho=rho: model(x, dL).direct_kinematics(rho), drho, 1e-6)
        fd_L = finite_difference(lambda x, drho=drho, rho=rho: model(drho, x).direct_kinematics(rho), dL, 1e-6)
        np.testing.assert_allclose(J_rho, fd_rho, atol=1e-8)
        np.testing.assert_allclose(J_L, fd_L, atol=1e-8)


def test_eq6_at_zero():
    J_rho, J_L = NOMINAL.jacobians(np.zeros(3), np.full(3, L))
    np.testing.assert_allclose(np.hstack([J_rho, J_L]), np.hstack([np.eye(3), -np.eye(3)]), atol=1e-15)


@pytest.mark.parametrize("name", POSTURES[1:])
def test_eq8_eq9_at_every_max_and_min_posture(name):
    alpha = posture_angle(PROTOTYPE, name)
    T, invC = math.tan(alpha), 1 / math.cos(alpha)
    i = "XYZ".index(name[0])
    J_rho, J_L = NOMINAL.jacobians(nominal_tcp(PROTOTYPE, name), commanded_actuators(PROTOTYPE, name))
    expected_rho = np.eye(3)
    expected_L = -np.eye(3)
    for j in range(3):
        if j != i:
            expected_rho[j, i] = T
            expected_L[j, i] = -T
            expected_L[j, j] = -invC
    np.testing.assert_allclose(J_rho, expected_rho, atol=1e-14)
    np.testing.assert_allclose(J_L, expected_L, atol=1e-14)


def test_posture_angles_differ_slightly_from_the_printed_ones():
    # Section 3.4 prints 11.0 deg and -18.7 deg; asin(60/310.25), asin(-100/310.25) give:
    assert math.degrees(posture_angle(PROTOTYPE, "XMax")) == pytest.approx(11.150, abs=1e-3)
    assert math.degrees(posture_angle(PROTOTYPE, "XMin")) == pytest.approx(-18.803, abs=1e-3)


def test_workspace_errors():
    with pytest.raises(ActuatorRangeError, match="outside the limits"):
        NOMINAL.direct_kinematics(np.array([L + 0.07, L, L]))
    with pytest.raises(ActuatorRangeError, match="finite"):
        NOMINAL.direct_kinematics(np.array([np.nan, L, L]))
    with pytest.raises(UnreachableError, match="no assembly"):
        NOMINAL.direct_kinematics(np.array([2.0, 0.05, 0.05]), check_limits=False)
    with pytest.raises(UnreachableError, match="out of reach"):
        NOMINAL.inverse_kinematics(np.array([0.0, 0.3, 0.3]))
    with pytest.raises(ActuatorRangeError):
        NOMINAL.inverse_kinematics(np.array([0.08, 0.0, 0.0]))
    with pytest.raises(UnreachableError, match="finite"):
        NOMINAL.inverse_kinematics(np.array([0.0, np.inf, 0.0]))
    # det(1 p^T - diag(a)) = -prod(a) (1 - sum p_i / a_i): singular where sum p_i / a_i = 1,
    # e.g. a_i = L sqrt(3/2), p_i = a_i / 3, which satisfies eq. (2) (a parallel singularity).
    a = L * math.sqrt(1.5)
    p_sing = np.full(3, a / 3)
    rho_sing = NOMINAL.inverse_kinematics(p_sing, check_limits=False)
    np.testing.assert_allclose(rho_sing, a)
    with pytest.raises(UnreachableError, match="singular"):
        NOMINAL.jacobians(p_sing, rho_sing)
    with pytest.raises(ValueError, match="shape"):
        NOMINAL.inverse_kinematics(np.zeros(4))
