"""The twelve readings against computations that share none of the gauge-crossing code.

* eq. (11) of the reference (a hand derivation) predicts the readings to first order;
* a hand formula from the PSS model's points: the midline from the carriage point
  ``a_i e_i`` to the TCP ``p`` meets the gauge plane ``x_i = g`` where, by similar
  triangles, its ``j`` coordinate is ``p_j (g - a_i) / (p_i - a_i)``; the gauge plane is
  the leg's middle at Zero, ``g = (a_i^0 + p_i^0) / 2``, where it reads ``p_j^0 / 2``.
"""

import numpy as np
import pytest

from orthoglide_pin import PROTOTYPE, PSSModel
from orthoglide_pin.machine.gauges import READINGS, full_model_readings, pss_readings, reading_axes, stroke_design
from orthoglide_pin.machine.geometry import SIX_PARAMETERS
from orthoglide_pin.study.sensitivity import analytic_jacobian

from .utils import random_six_parameters


def hand_reading(geometry, leg: int, direction: int, stroke: float, fraction: float = 0.5) -> float:
    """A gauge at ``fraction`` of the leg at Zero, read at ``stroke`` minus at Zero [m]."""
    pss = PSSModel.from_geometry(geometry)
    nominal = PSSModel.from_geometry(geometry.nominal())
    target = np.zeros(3)
    target[leg] = stroke
    zero_rho, rho = nominal.inverse_kinematics(np.zeros(3)), nominal.inverse_kinematics(target)
    p0, p = pss.direct_kinematics(zero_rho), pss.direct_kinematics(rho)
    a0, a = zero_rho[leg] + geometry.drho[leg], rho[leg] + geometry.drho[leg]
    plane = a0 + fraction * (p0[leg] - a0)
    return p[direction] * (plane - a) / (p[leg] - a) - fraction * p0[direction]


def hand_readings(geometry) -> np.ndarray:
    out = []
    for name in READINGS:
        leg, direction = reading_axes(name)
        out.append(hand_reading(geometry, leg, direction, geometry.rho_max if name.endswith("+") else geometry.rho_min))
    return np.array(out)


@pytest.mark.parametrize("draw", range(3))
def test_readings_equal_the_hand_formula(draw):
    geometry = random_six_parameters(np.random.default_rng(300 + draw))
    expected = hand_readings(geometry)
    assert np.max(np.abs(expected)) > 1e-4  # > 0.1 mm: the draw moves the readings
    np.testing.assert_allclose(full_model_readings(geometry).readings, expected, rtol=0, atol=1e-12)
    np.testing.assert_allclose(pss_readings(geometry), expected, rtol=0, atol=1e-13)


def test_stroke_design_at_another_fraction_equals_the_hand_formula():
    geometry = random_six_parameters(np.random.default_rng(310))
    strokes, fraction = (0.03, -0.05), 0.3
    design = stroke_design(geometry, strokes, fraction)
    expected = [
        hand_reading(geometry, leg, direction, stroke, fraction)
        for stroke in strokes
        for leg in range(3)
        for direction in range(3)
        if direction != leg
    ]
    assert design.names[:2] == ("yx@+30", "zx@+30")  # the order of the loops above
    np.testing.assert_allclose(full_model_readings(geometry, design=design).readings, expected, rtol=0, atol=1e-12)
    np.testing.assert_allclose(pss_readings(geometry, design), expected, rtol=0, atol=1e-13)


def test_readings_follow_eq11_to_first_order(rng):
    J = analytic_jacobian(PROTOTYPE)
    theta = rng.uniform(-1.0, 1.0, 6)
    values = []
    for scale in (1e-6, 2e-6):  # 1 and 2 um
        geometry = PROTOTYPE
        for name, value in zip(SIX_PARAMETERS, scale * theta):
            geometry = geometry.with_parameter(name, value)
        readings = full_model_readings(geometry).readings
        # second-order terms ~ |theta|^2 / L = 3e-12 m at 1 um
        np.testing.assert_allclose(readings, J @ (scale * theta), rtol=0, atol=3e-11)
        values.append(readings)
    assert np.max(np.abs(values[0])) > 1e-7
