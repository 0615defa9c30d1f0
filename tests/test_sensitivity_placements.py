"""The sensitivity model moved without URDF text: its numbers against the URDF's, the moved
model and its reading Jacobians against a sensitivity built afresh for the geometry."""

from __future__ import annotations

import math

import numpy as np
import pytest

from orthoglide_pin import PROTOTYPE, Machine
from orthoglide_pin.closedchain.urdf_update import MOVING_TYPES, parse_urdf_joints
from orthoglide_pin.errors import ModelFileError
from orthoglide_pin.machine.geometry import PARAMETERS, parameter_unit
from orthoglide_pin.machine.placements import sensitivity_placements
from orthoglide_pin.machine.urdf import generate_urdf
from orthoglide_pin.study.sensitivity import ReadingSensitivity, reading_sensitivity

from .utils import frames_and_jacobians

NAMES = tuple(PARAMETERS)
#: Every error parameter's step [mm or deg]: far beyond the paper's assumptions, within what the loops assemble.
MM, DEG = 1.0, 0.5


def _step(name: str, rng: np.random.Generator) -> float:
    return rng.uniform(-1.0, 1.0) * (MM * 1e-3 if parameter_unit(name) == "mm" else math.radians(DEG))


def _random_geometry(rng: np.random.Generator, names: tuple[str, ...] = NAMES):
    geometry = PROTOTYPE
    for name in names:
        geometry = geometry.with_parameter(name, geometry.parameter(name) + _step(name, rng))
    return geometry


def _assert_same_model(moved: ReadingSensitivity, fresh: ReadingSensitivity, rng: np.random.Generator) -> None:
    a, b = moved.sens.model, fresh.sens.model
    assert [f.name for f in a.frames] == [f.name for f in b.frames]
    for q in (np.zeros(a.nq), rng.uniform(-0.3, 0.3, a.nq)):
        (pa, ja), (pb, jb) = frames_and_jacobians(a, q), frames_and_jacobians(b, q)
        np.testing.assert_allclose(pa, pb, rtol=0, atol=1e-12)
        np.testing.assert_allclose(ja, jb, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(a.lowerPositionLimit, b.lowerPositionLimit)
    np.testing.assert_array_equal(a.upperPositionLimit, b.upperPositionLimit)
    for cm, cf in zip(moved.sens.constraints, fresh.sens.constraints):
        for attr in ("joint1_placement", "joint2_placement"):
            np.testing.assert_allclose(getattr(cm, attr).homogeneous, getattr(cf, attr).homogeneous, rtol=0, atol=1e-12)


#: Other base dimensions (L, d, r) and actuator limits [m], beside the prototype's.
BASE = {"L": 0.3, "d": 0.07, "r": 0.025, "rho_min": -0.09, "rho_max": 0.05}


@pytest.mark.parametrize("alone", [None, "base", *NAMES])
def test_the_placements_are_the_sensitivity_urdfs_numbers(alone, rng):
    # Every parameter at once, and each alone: a number that does not follow its
    # parameter cannot hide behind another one's change; "base": the base dimensions.
    if alone == "base":
        geometry = _random_geometry(rng).replace(**BASE)
    else:
        geometry = _random_geometry(rng, NAMES if alone is None else (alone,))
    joints = parse_urdf_joints(generate_urdf(geometry, sensitivity=True))
    prototype = parse_urdf_joints(generate_urdf(PROTOTYPE, sensitivity=True))
    placements = sensitivity_placements(geometry)
    assert set(placements.origins) == set(joints)
    assert set(placements.axes) == {n for n, j in joints.items() if j.kind in MOVING_TYPES}
    for name, joint in joints.items():
        np.testing.assert_array_equal(placements.origins[name].homogeneous, joint.origin.homogeneous, err_msg=name)
        if name in placements.axes:
            np.testing.assert_array_equal(placements.axes[name], joint.axis, err_msg=name)
        if name in placements.limits:
            assert placements.limits[name] == joint.limits, name
        elif joint.limits is not None:  # the limits left out do not depend on the geometry
            assert joint.limits == prototype[name].limits, name


def test_each_parameter_moves_the_sensitivity_model_as_a_fresh_build(rng):
    moved = ReadingSensitivity(PROTOTYPE)
    for name in (*NAMES, "base"):
        geometry = PROTOTYPE.replace(**BASE) if name == "base" else _random_geometry(rng, (name,))
        moved.set_geometry(geometry)
        _assert_same_model(moved, ReadingSensitivity(geometry, solver=moved.solver), rng)


def test_a_moved_machines_reading_sensitivity_equals_a_fresh_one(rng):
    machine = Machine(PROTOTYPE)
    first = reading_sensitivity(machine)
    first.jacobian(NAMES)
    for _ in range(3):  # successive moves, each from the previous geometry
        machine.set_geometry(_random_geometry(rng))
        moved = reading_sensitivity(machine)
        assert moved is first  # one sensitivity model per machine
        fresh = ReadingSensitivity(machine.geometry)
        _assert_same_model(moved, fresh, rng)
        np.testing.assert_allclose(moved.jacobian(NAMES), fresh.jacobian(NAMES), rtol=0, atol=1e-12)
        rho = machine.nominal_pss.inverse_kinematics(np.array([0.01, -0.02, 0.03]))
        np.testing.assert_allclose(moved.tcp_jacobian(NAMES, rho), fresh.tcp_jacobian(NAMES, rho), rtol=0, atol=1e-12)


def test_incomplete_placements_are_refused(rng):
    sensitivity = ReadingSensitivity(PROTOTYPE)
    placements = sensitivity_placements(_random_geometry(rng))
    origins = dict(placements.origins)
    origins.pop("x_v_bar2")
    with pytest.raises(ModelFileError, match="joints"):
        sensitivity._update.write_kinematics(origins, placements.axes, placements.limits)
    axes = dict(placements.axes)
    axes.pop("y_v_tilt_b")
    with pytest.raises(ModelFileError, match="joints"):
        sensitivity._update.write_kinematics(placements.origins, axes, placements.limits)
