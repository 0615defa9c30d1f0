"""The physical URDF: collisions match visuals, inertias recomputed by hand from the shapes."""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin
import pytest

from orthoglide_pin import PROTOTYPE
from orthoglide_pin.machine.urdf import ACTUATOR_EFFORT_N, actuated_joints, generate_urdf

DENSITY = PROTOTYPE.stiffness.material.density_kg_per_m3
SECTION = PROTOTYPE.stiffness.bar_section


def links(text: str) -> dict[str, ET.Element]:
    return {link.get("name"): link for link in ET.fromstring(text).iter("link")}


def floats(text: str) -> np.ndarray:
    return np.array([float(v) for v in text.split()])


def rotation(origin: ET.Element) -> np.ndarray:
    return pin.rpy.rpyToMatrix(*floats(origin.get("rpy", "0 0 0")))


def expected_inertia(link: ET.Element, name: str) -> tuple[float, np.ndarray]:
    """Mass and tensor (link axes) from textbook formulas of the link's collision primitive."""
    collision = link.find("collision")
    shape = collision.find("geometry")[0]
    R = rotation(collision.find("origin"))
    if "_bar" in name:  # a round tube of the stiffness section along the cylinder's axis
        length = float(shape.get("length"))
        ro = SECTION.outer_diameter_m / 2
        ri = ro - SECTION.wall_thickness_m
        m = DENSITY * math.pi * (ro**2 - ri**2) * length
        own = np.diag([m * (3 * (ro**2 + ri**2) + length**2) / 12] * 2 + [m * (ro**2 + ri**2) / 2])
    elif shape.tag == "cylinder":  # solid cylinder along its z
        r, h = float(shape.get("radius")), float(shape.get("length"))
        m = DENSITY * math.pi * r**2 * h
        own = np.diag([m * (3 * r**2 + h**2) / 12] * 2 + [m * r**2 / 2])
    else:
        a, b, c = floats(shape.get("size"))
        m = DENSITY * a * b * c
        own = m / 12 * np.diag([b**2 + c**2, a**2 + c**2, a**2 + b**2])
    return m, R @ own @ R.T


def test_every_moving_link_has_a_collision_equal_to_its_visual_and_its_inertia_by_hand():
    checked = 0
    for name, link in links(generate_urdf(PROTOTYPE)).items():
        visual, collision, inertial = link.find("visual"), link.find("collision"), link.find("inertial")
        assert (visual is None) == (collision is None), name
        if visual is None:
            assert inertial is None, f"{name}: a massless frame link"
            continue
        assert ET.tostring(visual.find("origin")) == ET.tostring(collision.find("origin")), name
        assert ET.tostring(visual.find("geometry")) == ET.tostring(collision.find("geometry")), name
        if name.endswith("_rail"):
            assert inertial is None  # fixed to the ground
            continue
        mass, tensor = expected_inertia(link, name)
        assert float(inertial.find("mass").get("value")) == pytest.approx(mass, rel=1e-12)
        t = inertial.find("inertia")
        got = np.array([[float(t.get(f"i{a}{b}" if f"i{a}{b}" in t.attrib else f"i{b}{a}")) for b in "xyz"] for a in "xyz"])
        # off-diagonal rounding of the rotated expectation is ~1e-16 of the largest moment
        np.testing.assert_allclose(got, tensor, rtol=1e-12, atol=1e-12 * np.max(np.abs(tensor)))
        # the centroid is the primitive's centre
        np.testing.assert_array_equal(floats(inertial.find("origin").get("xyz")), floats(collision.find("origin").get("xyz")))
        checked += 1
    assert checked == 3 * 6 + 1  # per leg carriage, proximal, 2 bars, distal, hub; the platform


def test_a_bar_is_no_longer_a_placeholder():
    # The example: a 0.31 m bar had 1e-5 kg m^2 where m L^2 / 12 is ~8e-4 for 0.1 kg.
    bar = links(generate_urdf(PROTOTYPE))["x_bar1"]
    mass = float(bar.find("inertial/mass").get("value"))
    iyy = float(bar.find("inertial/inertia").get("iyy"))
    length = PROTOTYPE.bar_lengths(0)[0]
    assert iyy > mass * length**2 / 12  # plus the section's own term
    assert 0.05 < mass < 0.1  # an aluminium tube 16 x 2 mm, 0.31 m long: 74 g


def test_pinocchio_total_mass_is_the_sum_of_the_shapes():
    text = generate_urdf(PROTOTYPE)
    model = pin.buildModelFromXML(text)
    expected = sum(expected_inertia(link, name)[0] for name, link in links(text).items() if link.find("inertial") is not None)
    assert sum(model.inertias[j].mass for j in range(1, model.njoints)) == pytest.approx(expected, rel=1e-12)
    collisions = pin.buildGeomFromUrdfString(model, text, pin.GeometryType.COLLISION)
    assert collisions.ngeoms == 3 * 7 + 1  # rails too


def test_effort_limits_are_the_documented_assumptions():
    root = ET.fromstring(generate_urdf(PROTOTYPE))
    for joint in root.iter("joint"):
        limit = joint.find("limit")
        if limit is None:
            continue
        effort = float(limit.get("effort"))
        assert effort == (ACTUATOR_EFFORT_N if joint.get("name") in actuated_joints() else 0.0)
