"""Edges of the PSS model that mutation testing found untested: batched inverse
kinematics, the wording of the range and assembly errors, shape errors that name the
argument, and the other assembly mode outside the actuator limits.

Every expected number is computed here from the geometry by hand (limits, excesses in
mm), not read back from the code under test.
"""

from __future__ import annotations

import numpy as np
import pytest

from orthoglide_pin import PROTOTYPE
from orthoglide_pin.errors import ActuatorRangeError, UnreachableError
from orthoglide_pin.machine.pss import PSSModel

from .utils import assert_legs_have_their_lengths

PSS = PSSModel.from_geometry(PROTOTYPE.replace(drho=(1e-3, -2e-3, 0.5e-3), dL=(1e-3, 0.0, -1e-3)))
LO, HI = PROTOTYPE.L + PROTOTYPE.rho_min, PROTOTYPE.L + PROTOTYPE.rho_max  # absolute limits [m]


def test_batched_inverse_kinematics_equals_point_by_point(rng):
    p = rng.uniform(-0.05, 0.05, (6, 3))
    batch = PSS.inverse_kinematics(p)
    for k in range(6):
        one = PSS.inverse_kinematics(p[k])
        np.testing.assert_allclose(batch[k], one, rtol=0, atol=1e-15)
        assert_legs_have_their_lengths(PSS, one, (p[k],))


def test_out_of_range_error_names_each_value_its_limit_the_excess_and_the_posture():
    rho = np.full((4, 3), PROTOTYPE.L)
    rho[1, 1] = HI + 1e-3  # posture 2: y 1 mm above the upper limit
    rho[1, 0] = LO - 2e-3  # and x 2 mm below the lower one
    rho[2, 2] = HI + 5e-3  # posture 3 is bad too, but the first bad posture is named
    with pytest.raises(ActuatorRangeError) as info:
        PSS.check_actuators(rho)
    msg = str(info.value)
    x_low = f"rho_x = {(LO - 2e-3) * 1e3:.6f} mm is below the lower limit {LO * 1e3:.6f} mm by 2 mm"
    y_high = f"rho_y = {(HI + 1e-3) * 1e3:.6f} mm is above the upper limit {HI * 1e3:.6f} mm by 1 mm"
    assert msg.startswith(f"{x_low}; {y_high} (outside the limits")
    assert "rho_z" not in msg  # z of posture 2 is in range
    assert f"[{LO * 1e3:.3f}, {HI * 1e3:.3f}] mm" in msg
    assert f"L {PROTOTYPE.rho_min * 1e3:+.1f} / {PROTOTYPE.rho_max * 1e3:+.1f} mm" in msg
    assert msg.endswith("; posture 2 of 4)")
    assert info.value.rho_m is not None and np.array_equal(info.value.rho_m, rho)


def test_a_single_out_of_range_posture_is_not_numbered():
    rho = np.array([PROTOTYPE.L, PROTOTYPE.L, HI + 1e-3])
    with pytest.raises(ActuatorRangeError) as info:
        PSS.check_actuators(rho)
    msg = str(info.value)
    assert msg.startswith(f"rho_z = {(HI + 1e-3) * 1e3:.6f} mm is above the upper limit")
    assert "posture" not in msg and msg.endswith("mm)")


def test_non_finite_actuator_values_are_named_with_their_array():
    rho = np.array([PROTOTYPE.L, np.nan, PROTOTYPE.L])
    for call in (PSS.check_actuators, lambda r: PSS.direct_kinematics(r, check_limits=False)):
        with pytest.raises(ActuatorRangeError, match=r"^actuator values must be finite, got \[") as info:
            call(rho)
        assert np.array_equal(info.value.rho_m, rho, equal_nan=True)


def test_an_unassembled_batch_names_its_first_bad_posture_and_how_many():
    # All carriages at 2 L: the spheres of radius L about them are 2.8 L apart, no assembly.
    far = np.full(3, 2.0 * PROTOTYPE.L)
    rho = np.stack([np.full(3, PROTOTYPE.L), far, far + 1e-3])
    with pytest.raises(UnreachableError) as info:
        PSS.direct_kinematics(rho, check_limits=False)
    msg = str(info.value)
    assert msg == f"actuator values with no assembly: {np.round(far * 1e3, 6).tolist()} mm (posture 2 of 3; 2 unassembled)"


def test_shape_errors_name_the_argument():
    with pytest.raises(ValueError, match=r"^rho must have shape \(3,\) or \(N, 3\), got \(4,\)"):
        PSS.direct_kinematics(np.zeros(4))
    with pytest.raises(ValueError, match=r"^p must have shape \(3,\) or \(N, 3\), got \(2, 2, 3\)"):
        PSS.inverse_kinematics(np.zeros((2, 2, 3)))
    with pytest.raises(ValueError, match=r"^rho must have shape"):
        PSS.jacobians(np.zeros(3), np.zeros(2))


def test_the_other_assembly_mode_is_found_outside_the_actuator_limits():
    rho = np.full(3, LO - 0.01)  # 10 mm below the lower limit, still assembling
    ours, other = PSS.assembly_modes(rho)  # does not check the limits
    assert_legs_have_their_lengths(PSS, rho, (ours, other))
    assert np.linalg.norm(other - ours) > 0.1


def test_an_unreachable_tcp_in_a_batch_is_named_in_mm():
    bad = np.array([1.234567e-4, 0.0, 0.5])  # 500 mm up: beyond the x and y legs
    with pytest.raises(UnreachableError) as info:
        PSS.inverse_kinematics(np.stack([np.zeros(3), bad, np.zeros(3)]))
    assert str(info.value) == "TCP position(s) out of reach of a leg: [0.123457, 0.0, 500.0] mm"


def test_a_zero_carriage_coordinate_is_refused_by_name_in_both_paths():
    rho = np.array([PROTOTYPE.L, -PSS.drho[1], PROTOTYPE.L])  # rho_y + drho_y = 0
    message = "a carriage coordinate rho_i + drho_i is zero: eq. (4) is singular there"
    for value in (rho, np.stack([np.full(3, PROTOTYPE.L), rho])):
        with pytest.raises(UnreachableError) as info:
            PSS.direct_kinematics(value, check_limits=False)
        assert str(info.value) == message


def test_a_single_unassembled_posture_names_its_carriage_coordinates_in_mm():
    rho = np.full(3, 2.0 * PROTOTYPE.L)
    a_mm = [round((2.0 * PROTOTYPE.L + d) * 1e3, 6) for d in PSS.drho]
    with pytest.raises(UnreachableError) as info:
        PSS.direct_kinematics(rho, check_limits=False)
    assert str(info.value) == f"actuator values with no assembly: {a_mm} mm (with offsets)"


def test_assembles_flags_each_posture_of_a_mixed_batch():
    rows = np.stack(
        [
            np.full(3, PROTOTYPE.L),  # Zero: assembles
            [PROTOTYPE.L, np.nan, PROTOTYPE.L],  # not finite
            [PROTOTYPE.L, PROTOTYPE.L, -PSS.drho[2]],  # carriage z at zero (with the offset)
            np.full(3, 2.0 * PROTOTYPE.L),  # spheres apart: no assembly
            np.full(3, LO - 0.01),  # below the limits, but assembles (limits not checked)
        ]
    )
    assert PSS.assembles(rows).tolist() == [True, False, False, False, True]
    assert PSS.assembles(rows[1]).shape == () and not PSS.assembles(rows[1])
    with pytest.raises(ValueError, match=r"^rho must have shape"):
        PSS.assembles(np.zeros(2))


def test_the_singularity_guard_of_eq_5_scales_with_L_cubed():
    # p = 0 and carriage coordinates (L, L, eps): the eq. (5) matrix is diag(-a), det = -L^2 eps.
    L = PROTOTYPE.L
    for ratio, singular in ((2e-9, False), (0.5e-9, True)):  # |det| / L^3 against 1e-9
        a = np.array([L, L, ratio * L])
        rho = a - np.asarray(PSS.drho)
        if singular:
            with pytest.raises(UnreachableError, match="^singular posture: the eq. \\(5\\) matrix is not invertible$"):
                PSS.jacobians(np.zeros(3), rho)
        else:
            J_rho, _ = PSS.jacobians(np.zeros(3), rho)
            np.testing.assert_allclose(J_rho, np.eye(3), rtol=1e-12)  # M = diag(-a): J_rho = M^-1 diag(-a)
    with pytest.raises(ValueError, match=r"^p must have shape"):
        PSS.jacobians(np.zeros(2), np.zeros(3))
