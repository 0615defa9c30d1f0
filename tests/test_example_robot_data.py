"""The closed-chain solver is generic: a four-bar made from example-robot-data's double pendulum."""

import importlib.metadata
import math

import numpy as np
import pinocchio as pin
import pytest

from orthoglide_pin import ClosureSolver, OrthoglideModel

CRANK, COUPLER, ROCKER = 0.1, 0.2, 0.2  # link lengths of the double pendulum, and our rocker [m]
GROUND = np.array([0.2, 0.0])  # rocker pivot in the pendulum's (y, z) plane [m]


def double_pendulum_urdf() -> str:
    try:
        dist = importlib.metadata.distribution("example-robot-data")
    except importlib.metadata.PackageNotFoundError:
        pytest.skip("example-robot-data is not installed (pip install -e '.[test]')")
    path = dist.locate_file("cmeel.prefix/share/example-robot-data/robots/double_pendulum_description/urdf/double_pendulum_simple.urdf")
    return str(path)


def four_bar() -> OrthoglideModel:
    model = pin.buildModelFromUrdf(double_pendulum_urdf())
    visual = pin.GeometryModel()
    # The pendulum swings about x in the (y, z) plane; its tip frame is 'link3'.
    tip = model.frames[model.getFrameId("link3")]
    assert np.allclose(tip.placement.translation, [0, 0, COUPLER])
    jid = model.addJoint(0, pin.JointModelRX(), pin.SE3(np.eye(3), np.array([0.0375, *GROUND])), "rocker_joint")
    model.appendBodyToJoint(jid, pin.Inertia.FromCylinder(0.1, 0.005, ROCKER), pin.SE3.Identity())
    model.addFrame(pin.Frame("rocker_tip", jid, pin.SE3(np.eye(3), np.array([0, 0, ROCKER])), pin.FrameType.OP_FRAME))
    sidecar = {"closed_loop": [["link3", "rocker_tip"]], "type": ["3d"], "name_mot": ["joint1"]}
    return OrthoglideModel.from_pinocchio(model, visual, sidecar)


def coupler_point(crank_angle: float) -> np.ndarray:
    """Analytic four-bar: the coupler/rocker joint by circle intersection (y, z)."""
    B = CRANK * np.array([-math.sin(crank_angle), math.cos(crank_angle)])  # RX rotates +z towards -y
    d = np.linalg.norm(GROUND - B)
    a = (COUPLER**2 - ROCKER**2 + d**2) / (2 * d)
    h = math.sqrt(COUPLER**2 - a**2)
    u = (GROUND - B) / d
    n = np.array([-u[1], u[0]])
    return B + a * u + h * n  # the branch with the joint above the ground line


def test_four_bar_from_example_robot_data_closes_and_matches_the_analytic_solution():
    om = four_bar()
    assert list(om.actuated) == [0] and list(om.passive) == [1, 2]
    solver = ClosureSolver(om)
    data = om.model.createData()
    # start on the upper branch: coupler tilted towards the rocker pivot
    q = np.array([0.0, -2.0, 0.5])
    for crank in np.linspace(0.0, 0.6, 7):
        q = q.copy()
        q[0] = crank
        result = solver.solve_configuration(q, strict=True)
        assert result.residual_m < 1e-12
        q = np.array(result.q)
        pin.framesForwardKinematics(om.model, data, q)
        tip = data.oMf[om.frame_id("link3")].translation
        np.testing.assert_allclose(tip[1:], coupler_point(crank), atol=1e-12)
        assert result.q[0] == crank  # the actuated joint was not moved
