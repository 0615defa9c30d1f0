"""The least-squares closure, checked against constraint errors computed from frame placements.

The solver stacks Pinocchio's constraint residuals and multiplies the weld rotation rows
by the parallelogram width ``d``. Here the same errors are recomputed independently of
the solver's row bookkeeping: from the placements of the two frames of every loop cut
(``pin.log6`` of their relative placement for a weld, the distance for a point cut).
"""

import math

import numpy as np
import pinocchio as pin
import pytest

from orthoglide_pin import PROTOTYPE, ClosureSolver, OrthoglideModel, commanded_actuators

#: Over-constrained: tilted platform revolutes and actuator axes (the loops close only
#: in the least-squares sense at the Max/Min postures).
TILTED = PROTOTYPE.replace(
    revolute_tilt=((math.radians(0.1), 0.0), (0.0, math.radians(-0.1)), (0.0, 0.0)),
    axis_tilt=((0.002, 0.0), (0.0, 0.0), (0.0, 0.003)),
)


def cut_errors(omodel, q, angle_weight):
    """Per cut: point error [m], weld angle [rad]; and the d-weighted residual rows [m]."""
    model = omodel.model
    data = model.createData()
    pin.framesForwardKinematics(model, data, q)
    points, angles, rows = [], [], []
    for name, kind in zip(omodel.constraint_names, omodel.constraint_kinds):
        first, second = (data.oMf[model.getFrameId(frame)] for frame in name.split("~"))
        if kind == "3d":
            error = second.translation - first.translation
            points.append(np.linalg.norm(error))
            rows.append(error)
        else:
            twist = pin.log6(first.inverse() * second)
            points.append(np.linalg.norm(twist.linear))
            angles.append(np.linalg.norm(twist.angular))
            rows += [twist.linear, angle_weight * twist.angular]
    return max(points), max(angles), np.concatenate(rows)


@pytest.fixture(scope="module")
def tilted_solver():
    return ClosureSolver(OrthoglideModel.from_geometry(TILTED))


@pytest.mark.parametrize("posture", ["YMax", "ZMin"])
def test_least_squares_closure_minimises_the_d_weighted_cut_errors(tilted_solver, posture):
    result = tilted_solver.solve(commanded_actuators(TILTED, posture))
    assert not result.exact and result.residual_m > 1e-6  # a real least-squares case
    q = np.array(result.q)
    point, angle, rows = cut_errors(tilted_solver.omodel, q, TILTED.d)
    # the reported numbers are the independently computed ones, in their own units
    assert result.residual_m == pytest.approx(np.linalg.norm(rows), rel=1e-9)
    assert result.max_point_error_m == pytest.approx(point, rel=1e-9)
    assert result.max_angle_error_rad == pytest.approx(angle, rel=1e-9)

    # and q minimises the d-weighted sum of squares over the passive joints
    # (central differences of an independent cost; a weight of 1 moves the minimum)
    def cost(x):
        return 0.5 * float(np.sum(cut_errors(tilted_solver.omodel, x, TILTED.d)[2] ** 2))

    eps = 1e-6
    gradient = []
    for k in tilted_solver.omodel.passive:
        step = np.zeros_like(q)
        step[k] = eps
        gradient.append((cost(q + step) - cost(q - step)) / (2 * eps))
    # scale: cost / (1 rad) ~ 5e-9; a stationary point leaves rounding only (~1e-15)
    assert np.max(np.abs(gradient)) < 1e-6 * cost(q)
