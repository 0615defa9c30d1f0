"""In-place URDF kinematics: the sensitivity model moved to new geometries against models parsed anew."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from orthoglide_pin import PROTOTYPE, Machine
from orthoglide_pin.closedchain.urdf_update import UrdfKinematicsUpdate, rotation_between
from orthoglide_pin.errors import ModelFileError
from orthoglide_pin.machine.geometry import PARAMETERS, parameter_unit
from orthoglide_pin.machine.urdf import generate_urdf
from orthoglide_pin.study.sensitivity import ReadingSensitivity, reading_sensitivity

from .utils import frames_and_jacobians

NAMES = tuple(PARAMETERS)


def _random_geometry(rng: np.random.Generator, mm: float = 1.0, deg: float = 0.5):
    machine = Machine(PROTOTYPE)
    values = [rng.uniform(-1.0, 1.0) * (mm * 1e-3 if parameter_unit(n) == "mm" else math.radians(deg)) for n in NAMES]
    machine.set_parameters(values)
    return machine.geometry


def test_written_sensitivity_model_equals_the_parsed_one(rng):
    base = generate_urdf(PROTOTYPE, sensitivity=True)
    model = pin.buildModelFromXML(base)
    update = UrdfKinematicsUpdate(model, base)
    for _ in range(3):  # successive moves, each from the previous geometry
        text = generate_urdf(_random_geometry(rng), sensitivity=True)
        update.write(text)
        parsed = pin.buildModelFromXML(text)
        assert [f.name for f in model.frames] == [f.name for f in parsed.frames]
        q = rng.uniform(-0.3, 0.3, model.nq)
        (p1, j1), (p2, j2) = frames_and_jacobians(model, q), frames_and_jacobians(parsed, q)
        np.testing.assert_allclose(p1, p2, rtol=0, atol=1e-12)
        np.testing.assert_allclose(j1, j2, rtol=0, atol=1e-12)
        np.testing.assert_array_equal(model.lowerPositionLimit, parsed.lowerPositionLimit)
        np.testing.assert_array_equal(model.upperPositionLimit, parsed.upperPositionLimit)


def test_moved_reading_sensitivity_equals_a_fresh_one(rng):
    machine = Machine(PROTOTYPE)
    first = reading_sensitivity(machine)
    for _ in range(3):
        machine.set_geometry(_random_geometry(rng))
        moved = reading_sensitivity(machine)
        assert moved is first  # one sensitivity model per machine
        fresh = ReadingSensitivity(machine.geometry)
        np.testing.assert_allclose(moved.jacobian(NAMES), fresh.jacobian(NAMES), rtol=0, atol=1e-10)
        rho = machine.nominal_pss.inverse_kinematics(np.array([0.01, -0.02, 0.03]))
        np.testing.assert_allclose(moved.tcp_jacobian(NAMES, rho), fresh.tcp_jacobian(NAMES, rho), rtol=0, atol=1e-10)


def test_rotation_between_takes_one_axis_to_the_other(rng):
    for a, b in [(rng.normal(size=3), rng.normal(size=3)), (np.eye(3)[1], -np.eye(3)[1]), (np.eye(3)[2], np.eye(3)[2])]:
        a, b = a / np.linalg.norm(a), b / np.linalg.norm(b)
        R = rotation_between(a, b)
        np.testing.assert_allclose(R @ a, b, atol=1e-14)
        np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-14)
        assert np.linalg.det(R) == pytest.approx(1.0)


def test_another_tree_is_refused():
    base = generate_urdf(PROTOTYPE, sensitivity=True)
    update = UrdfKinematicsUpdate(pin.buildModelFromXML(base), base)
    with pytest.raises(ModelFileError, match="joints"):
        update.write(generate_urdf(PROTOTYPE))
    with pytest.raises(ModelFileError, match="not a URDF"):
        update.write("<robot")
