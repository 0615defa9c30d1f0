"""The physical links of the URDF: one primitive shape each, its visual, collision and inertia.

Every moving link of the Orthoglide is drawn as one primitive (a box or a cylinder). The
same primitive is its ``<collision>`` element, and its ``<inertial>`` is that primitive's
mass and inertia tensor for a uniform density (:mod:`orthoglide_pin.machine.sections`):

* the parallelogram bars are straight bars of the elastostatic model's cross-section
  (``geometry.stiffness.bar_section``, a round tube by default) and material density,
  so their mass is ``rho A L`` and their inertia ``m L^2 / 12 + rho L I`` across the bar;
  their drawn cylinder keeps the visual radius :data:`~orthoglide_pin.machine.urdf.BAR_RADIUS`
  (the gauges touch that surface), which is not the section's outer radius;
* carriages, short sides, revolute hubs and the platform are solid blocks of the same
  material (boxes, or a cylinder for the hub).

Assumptions (the reference gives no masses): solid aluminium blocks of the drawn sizes;
a real carriage with its slider and motor coupling is heavier.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
import pinocchio as pin

from .sections import CircularSection, RigidBodyInertia, Section, box_inertia, prismatic_bar_inertia


def _num(v: float) -> str:
    # Shortest text that reads back to the same double: the file is exact.
    return "0" if v == 0.0 else repr(float(v))


def _vec(v) -> str:
    return " ".join(_num(float(x)) for x in v)


def _origin(xyz, R: np.ndarray) -> str:
    return f'<origin xyz="{_vec(xyz)}" rpy="{_vec(pin.rpy.matrixToRpy(R))}"/>'


#: Rotation taking a URDF cylinder's axis (z) onto x.
ALONG_X = pin.rpy.rpyToMatrix(0.0, np.pi / 2, 0.0)


@dataclass(frozen=True)
class Shape:
    """One primitive of a link, placed in the link frame.

    Attributes:
        kind: ``"box"`` or ``"cylinder"``.
        size: Box sides (x, y, z) or cylinder (radius, length) [m].
        xyz: Centre of the shape in the link frame [m].
        R: Rotation of the shape in the link frame (a cylinder's axis is its z).
        material: Name of the URDF material.
    """

    kind: str
    size: tuple[float, ...]
    xyz: tuple[float, float, float] = (0.0, 0.0, 0.0)
    R: np.ndarray = field(default_factory=lambda: np.eye(3))
    material: str = "grey"

    def geometry_xml(self) -> str:
        """The ``<origin>`` and ``<geometry>`` shared by the visual and collision elements."""
        if self.kind == "box":
            body = f'<box size="{_vec(self.size)}"/>'
        else:
            radius, length = self.size
            body = f'<cylinder radius="{_num(radius)}" length="{_num(length)}"/>'
        return f"{_origin(self.xyz, self.R)}<geometry>{body}</geometry>"

    def visual_and_collision_xml(self) -> str:
        """``<visual>`` and ``<collision>`` of this shape."""
        geometry = self.geometry_xml()
        return f'<visual>{geometry}<material name="{self.material}"/></visual><collision>{geometry}</collision>'


class PhysicalLink(NamedTuple):
    """A link's primitive and its mass properties.

    Attributes:
        shape: The primitive (visual and collision).
        inertia: Its mass and centroidal inertia in the link's axes, centroid at
            ``shape.xyz``; None for a link fixed to the ground (it never moves).
    """

    shape: Shape
    inertia: RigidBodyInertia | None

    def pinocchio_inertia(self) -> pin.Inertia:
        """The spatial inertia in the link frame (as Pinocchio's URDF parser builds it)."""
        if self.inertia is None:
            return pin.Inertia.Zero()
        return pin.Inertia(self.inertia.mass_kg, np.array(self.shape.xyz, dtype=float), np.array(self.inertia.inertia_kg_m2))


def solid_inertia(shape: Shape, density_kg_per_m3: float) -> RigidBodyInertia:
    """Mass and centroidal inertia (in the link's axes) of a solid primitive."""
    if shape.kind == "box":
        own = box_inertia(shape.size, density_kg_per_m3)  # in the box's axes
        return _rotated(own, shape.R)
    radius, length = shape.size
    own = prismatic_bar_inertia(CircularSection(2.0 * radius), length, density_kg_per_m3)  # axis along x
    return _rotated(own, shape.R @ ALONG_X.T)


def bar_inertia(section: Section, length_m: float, density_kg_per_m3: float) -> RigidBodyInertia:
    """Mass and centroidal inertia of a bar along the link's x axis (the section's own axes)."""
    return prismatic_bar_inertia(section, length_m, density_kg_per_m3)


def _rotated(inertia: RigidBodyInertia, R: np.ndarray) -> RigidBodyInertia:
    tensor = R @ inertia.inertia_kg_m2 @ R.T
    tensor = 0.5 * (tensor + tensor.T)
    tensor[np.abs(tensor) < 1e-15 * np.max(np.abs(tensor))] = 0.0  # exact zeros for axis-aligned shapes
    tensor.setflags(write=False)
    return RigidBodyInertia(inertia.mass_kg, tensor)


def inertial_xml(inertia: RigidBodyInertia, centre) -> str:
    """``<inertial>`` of a body whose centroid is at ``centre`` (link frame, axes of the link)."""
    I = inertia.inertia_kg_m2  # noqa: E741 - the usual name of an inertia tensor
    return (
        f'<inertial><origin xyz="{_vec(centre)}" rpy="0 0 0"/><mass value="{_num(inertia.mass_kg)}"/>'
        f'<inertia ixx="{_num(I[0, 0])}" iyy="{_num(I[1, 1])}" izz="{_num(I[2, 2])}" '
        f'ixy="{_num(I[0, 1])}" ixz="{_num(I[0, 2])}" iyz="{_num(I[1, 2])}"/></inertial>'
    )


def link_xml(name: str, link: PhysicalLink | None = None) -> str:
    """A ``<link>``: its shape's visual and collision and its inertial; a bare frame link if None."""
    if link is None:
        return f'  <link name="{name}"></link>\n'
    inertial = inertial_xml(link.inertia, link.shape.xyz) if link.inertia is not None else ""
    return f'  <link name="{name}">{inertial}{link.shape.visual_and_collision_xml()}</link>\n'


__all__ = ["ALONG_X", "PhysicalLink", "Shape", "bar_inertia", "inertial_xml", "link_xml", "solid_inertia"]
