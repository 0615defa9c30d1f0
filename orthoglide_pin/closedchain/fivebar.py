"""A planar five-bar linkage written by code: the generic core's own test robot.

Two motors (revolutes about z) at ``A1 = (-a/2, 0, 0)`` and ``A2 = (a/2, 0, 0)`` drive
proximal links of length ``l1``; distal links of length ``l2`` meet at the tip. The tree
cuts the loop at the tip: the frames ``tip1`` (end of distal 1) and ``tip2`` (end of
distal 2) must coincide (``3d``; the z row is redundant, the chain is over-constrained).
At the zero configuration the linkage is assembled with the proximal links at
``theta0`` (motor 1) and ``pi - theta0`` (motor 2) from the x axis, the tip on the y axis.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class FiveBar:
    """Dimensions of the five-bar [m, rad].

    Attributes:
        a: Distance between the motor axes [m].
        l1: Proximal link length [m].
        l2: Distal link length [m].
        theta0: Angle of proximal link 1 from the x axis at zero [rad].
    """

    a: float = 0.2
    l1: float = 0.15
    l2: float = 0.2
    theta0: float = math.radians(100.0)

    def elbows(self, motors: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Elbow points (ends of the proximal links) at motor values ``motors`` [m]."""
        t1 = self.theta0 + motors[0]
        t2 = math.pi - self.theta0 + motors[1]
        b1 = np.array([-0.5 * self.a + self.l1 * math.cos(t1), self.l1 * math.sin(t1), 0.0])
        b2 = np.array([0.5 * self.a + self.l1 * math.cos(t2), self.l1 * math.sin(t2), 0.0])
        return b1, b2

    def tip(self, motors: np.ndarray) -> np.ndarray:
        """Tip of the assembly on the side of +y, by intersecting two circles [m]."""
        b1, b2 = self.elbows(np.asarray(motors, dtype=float))
        chord = b2 - b1
        half = 0.5 * float(np.linalg.norm(chord))
        if half > self.l2:
            raise ValueError("the distal links cannot reach each other")
        normal = np.array([-chord[1], chord[0], 0.0]) / (2.0 * half)
        return 0.5 * (b1 + b2) + math.sqrt(self.l2**2 - half**2) * normal

    def urdf(self) -> str:
        """URDF text of the tree (lengths in m, angles in rad)."""
        zero = np.zeros(2)
        b1, b2 = self.elbows(zero)
        p = self.tip(zero)
        t1, t2 = self.theta0, math.pi - self.theta0
        d1 = math.atan2(p[1] - b1[1], p[0] - b1[0]) - t1
        d2 = math.atan2(p[1] - b2[1], p[0] - b2[0]) - t2
        parts = ['<?xml version="1.0"?>\n<robot name="fivebar">\n  <link name="base"/>\n']
        for k, (x, t, d) in enumerate(((-0.5 * self.a, t1, d1), (0.5 * self.a, t2, d2)), start=1):
            parts.append(_link(f"proximal{k}", self.l1))
            parts.append(_joint(f"motor{k}", "base", f"proximal{k}", (x, 0.0, 0.0), t))
            parts.append(_link(f"distal{k}", self.l2))
            parts.append(_joint(f"elbow{k}", f"proximal{k}", f"distal{k}", (self.l1, 0.0, 0.0), d))
            parts.append(f'  <link name="tip{k}"/>\n')
            parts.append(
                f'  <joint name="tip{k}_fixed" type="fixed"><origin xyz="{self.l2!r} 0 0"/>'
                f'<parent link="distal{k}"/><child link="tip{k}"/></joint>\n'
            )
        parts.append("</robot>\n")
        return "".join(parts)

    def sidecar(self) -> dict:
        """The Extended-URDF sidecar mapping: one ``3d`` loop at the tip, two motors."""
        return {"closed_loop": [["tip1", "tip2"]], "type": ["3d"], "name_mot": ["motor1", "motor2"]}


def _link(name: str, length: float) -> str:
    # A thin rod along x: mass 0.1 kg, inertia of a slender bar about its centre.
    mass = 0.1
    inertia = mass * length**2 / 12.0
    return (
        f'  <link name="{name}"><inertial><origin xyz="{0.5 * length!r} 0 0"/><mass value="{mass!r}"/>'
        f'<inertia ixx="1e-6" iyy="{inertia!r}" izz="{inertia!r}" ixy="0" ixz="0" iyz="0"/></inertial></link>\n'
    )


def _joint(name: str, parent: str, child: str, xyz: tuple[float, float, float], yaw: float) -> str:
    return (
        f'  <joint name="{name}" type="revolute"><origin xyz="{xyz[0]!r} {xyz[1]!r} {xyz[2]!r}" rpy="0 0 {yaw!r}"/>'
        f'<parent link="{parent}"/><child link="{child}"/><axis xyz="0 0 1"/>'
        f'<limit lower="-3.1" upper="3.1" effort="10" velocity="10"/></joint>\n'
    )


__all__ = ["FiveBar"]
