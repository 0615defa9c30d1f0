"""The sensitivity URDF's virtual joints, checked away from the nominal geometry.

A virtual joint stands where a parameter enters a placement; its axis must be the
derivative of that placement. Independent check, with no closure involved: at an
arbitrary configuration of the open tree, every frame's velocity along the virtual
joints (``J_frame @ c``) must equal the central difference of that frame's placement
between the models generated with the parameter moved by +-eps. The geometry has every
error parameter non-zero, tilts included, since some axes depend on the tilts.
"""

import math

import numpy as np
import pinocchio as pin
import pytest

from orthoglide_pin import PROTOTYPE, OrthoglideModel
from orthoglide_pin.machine.geometry import PARAMETERS, parameter_unit
from orthoglide_pin.study.sensitivity import ReadingSensitivity

#: Frames that are visuals only (fixed to the world, or bar midpoints): no virtual joint moves them.
VISUAL_ONLY = ("_rail", "_bar1_mid", "_bar2_mid")


def everything_perturbed(rng):
    geometry = PROTOTYPE
    for name in PARAMETERS:
        value = math.radians(rng.uniform(-0.5, 0.5)) if parameter_unit(name) == "deg" else rng.uniform(-1e-3, 1e-3)
        geometry = geometry.with_parameter(name, geometry.parameter(name) + value)
    return geometry


def frame_placements(geometry, q):
    model = OrthoglideModel.from_geometry(geometry).model
    data = model.createData()
    pin.framesForwardKinematics(model, data, q)
    return {model.frames[k].name: data.oMf[k].copy() for k in range(model.nframes)}


@pytest.fixture(scope="module")
def perturbed():
    rng = np.random.default_rng(7)
    geometry = everything_perturbed(rng)
    sensitivity = ReadingSensitivity(geometry)
    q = rng.uniform(-0.3, 0.3, sensitivity.solver.model.nq)  # any configuration: no closure
    return geometry, sensitivity, q


@pytest.mark.parametrize("name", PARAMETERS)
def test_virtual_joints_move_every_frame_like_the_parameter(perturbed, name):
    geometry, sensitivity, q = perturbed
    model = sensitivity.sens.model
    data = model.createData()
    pin.computeJointJacobians(model, data, sensitivity.to_sensitivity_q(q))
    pin.updateFramePlacements(model, data)
    c = sensitivity.coefficients((name,))[:, 0]
    eps = 1e-6
    plus = frame_placements(geometry.with_parameter(name, geometry.parameter(name) + eps), q)
    minus = frame_placements(geometry.with_parameter(name, geometry.parameter(name) - eps), q)
    placements = frame_placements(geometry, q)
    checked, moved = 0, 0.0
    for frame, placement in placements.items():
        if not model.existFrame(frame) or any(s in frame for s in VISUAL_ONLY):
            continue
        fid = model.getFrameId(frame)
        # same configuration, same placement: the virtual joints sit at zero
        np.testing.assert_allclose(data.oMf[fid].translation, placement.translation, atol=1e-12)
        twist = pin.getFrameJacobian(model, data, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED) @ c
        velocity = (plus[frame].translation - minus[frame].translation) / (2 * eps)
        rotation = pin.log3(plus[frame].rotation @ minus[frame].rotation.T) / (2 * eps)
        # central differences: truncation ~eps^2 = 1e-12, rounding ~1e-16 / eps = 1e-10
        np.testing.assert_allclose(twist[:3], velocity, atol=1e-8, err_msg=f"{name}: velocity of {frame}")
        np.testing.assert_allclose(twist[3:], rotation, atol=1e-8, err_msg=f"{name}: rotation of {frame}")
        checked += 1
        moved = max(moved, np.max(np.abs(velocity)), np.max(np.abs(rotation)))
    assert checked > 50  # every leg's chain and the platform
    assert moved > 0.1  # the parameter moves some frame (else the comparison proves nothing)
