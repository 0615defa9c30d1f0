"""The gauge-force bias: compliance at points along the bars, against beam theory and finite loads."""

import math

import numpy as np
import pinocchio as pin
import pytest

from orthoglide_pin import PROTOTYPE
from orthoglide_pin.machine.elastostatics import ElastostaticModel, make_loads
from orthoglide_pin.machine.postures import commanded_actuators
from orthoglide_pin.study.gauge_force import contact_fractions, gauge_force_bias


def _pinned_pinned(fraction: float) -> float:
    """Timoshenko beam on two pins, point load at ``fraction`` of its length: deflection there per N."""
    m = PROTOTYPE.stiffness.material
    s = PROTOTYPE.stiffness.bar_section
    length, a = PROTOTYPE.L, fraction * PROTOTYPE.L
    b = length - a
    bending = a**2 * b**2 / (3 * m.young_modulus_Pa * s.second_moment_y_m4 * length)
    shear = a * b / (length * s.shear_coefficient(m.poisson_ratio) * m.shear_modulus_Pa * s.area_m2)
    return bending + shear


def test_bending_about_the_revolute_axes_is_that_of_a_pinned_beam():
    # In the parallelogram's plane the bars turn freely at their revolutes, so a gauge
    # pushing along the leg's b axis (world x for the Y leg) bends a bar like a beam on
    # two pins; the rest of the mechanism (actuator, other bar, legs) adds under 1 %.
    rows = {r.reading: r for r in gauge_force_bias(PROTOTYPE, force_N=1.0)}
    fractions = contact_fractions(PROTOTYPE)
    xy_plus, xy_minus = rows["xy+"], rows["xy-"]
    for value in xy_plus.yield_at_zero_m:
        assert value == pytest.approx(_pinned_pinned(fractions["Zero"]), rel=1e-2)
    for value in xy_plus.yield_at_posture_m:
        assert value == pytest.approx(_pinned_pinned(fractions["Max"]), rel=1e-2)
    for value in xy_minus.yield_at_posture_m:
        assert value == pytest.approx(_pinned_pinned(fractions["Min"]), rel=1e-2)
    assert xy_minus.bias_m[0] == pytest.approx(xy_minus.yield_at_posture_m[0] - xy_minus.yield_at_zero_m[0], rel=1e-12)


def test_compliance_at_a_bar_point_is_the_response_to_a_point_force():
    model = ElastostaticModel(PROTOTYPE, bar_nodes=(0.3, 0.5))
    rho = commanded_actuators(PROTOTYPE, "YMax")
    base = model.solve(rho)
    frame = "y_bar2_node1"
    C = model.solver.compliance(np.asarray(base.q), frame)
    data = model.model.createData()
    step = 0.5  # N
    for axis in range(3):
        force = np.zeros(3)
        force[axis] = step
        moved = []
        for sign in (1.0, -1.0):
            r = model.solve(rho, make_loads(point_forces=[(frame, sign * force)]), q0=base.q)
            pin.framesForwardKinematics(model.model, data, r.q)
            moved.append(data.oMf[model.frame_id(frame)].translation.copy())
        np.testing.assert_allclose((moved[0] - moved[1]) / (2 * step), C[:3, axis], rtol=0, atol=1e-7 * np.max(np.abs(C[:3, :3])))


def test_gauge_force_scales_and_the_paper_design_is_covered():
    one, two = gauge_force_bias(PROTOTYPE, 1.0), gauge_force_bias(PROTOTYPE, 2.0)
    assert [r.reading for r in one] == ["xy+", "yx+", "xy-", "yx-", "yz+", "zy+", "yz-", "zy-", "xz+", "zx+", "xz-", "zx-"]
    for a, b in zip(one, two):
        np.testing.assert_allclose(b.bias_m, 2 * np.asarray(a.bias_m), rtol=1e-12)
    assert all(math.isfinite(v) and v > 0 for r in one for v in r.yield_at_zero_m)
