"""The Orthoglide on a free-flyer base: the closure keeps the base and moves the mechanism with it."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from orthoglide_pin import PROTOTYPE, ClosureSolver, OrthoglideError, OrthoglideModel, commanded_actuators

from .utils import random_six_parameters


def test_a_free_flyer_base_carries_the_fixed_base_closure(rng):
    geometry = random_six_parameters(rng)
    fixed = ClosureSolver(OrthoglideModel.from_geometry(geometry, visuals=False))
    floating = ClosureSolver(OrthoglideModel.from_geometry(geometry, visuals=False, free_flyer=True))
    assert floating.model.nq == fixed.model.nq + 7 and floating.model.nv == fixed.model.nv + 6
    assert list(floating.omodel.passive) == [v + 6 for v in fixed.omodel.passive]
    base = pin.SE3(pin.exp3(rng.normal(size=3)), rng.normal(size=3))
    data_fixed, data_floating = fixed.model.createData(), floating.model.createData()
    for posture in ("Zero", "XMax", "ZMin"):
        rho = commanded_actuators(geometry, posture)
        reference = fixed.solve(rho, strict=True).q
        at_identity = floating.solve(rho, strict=True).q
        np.testing.assert_allclose(at_identity[7:], reference, rtol=0, atol=1e-12)
        q0 = floating.initial_guess(rho)
        q0[:7] = pin.SE3ToXYZQUAT(base)
        q0[floating.omodel.actuated] = rho - geometry.L
        moved = floating.solve(rho, q0=q0, strict=True).q
        np.testing.assert_array_equal(moved[:7], q0[:7])  # the closure keeps the base
        np.testing.assert_allclose(moved[7:], reference, rtol=0, atol=1e-10)
        pin.framesForwardKinematics(fixed.model, data_fixed, reference)
        pin.framesForwardKinematics(floating.model, data_floating, moved)
        tcp = data_floating.oMf[floating.omodel.frame_id("tcp")]
        expected = base * data_fixed.oMf[fixed.omodel.frame_id("tcp")]
        assert tcp.isApprox(expected, 1e-10)


def test_only_a_free_flyer_root_is_accepted():
    om = OrthoglideModel.from_geometry(PROTOTYPE, visuals=False)
    sidecar = {
        "closed_loop": [[c.split("~")[0], c.split("~")[1]] for c in om.constraint_names],
        "type": om.constraint_kinds,
        "name_mot": ["x_actuator", "y_actuator", "z_actuator"],
    }
    with pytest.raises(OrthoglideError, match="root joint is not a free flyer"):
        OrthoglideModel.from_pinocchio(om.model, om.visual_model, sidecar, free_flyer=True)
