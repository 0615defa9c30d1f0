"""Joint and fixed-frame placements of the Orthoglide's tree, computed from a geometry.

The same placements as :func:`orthoglide_pin.machine.urdf.generate_urdf` writes into
the URDF (``tests/test_machine.py`` checks them against a model parsed from the
regenerated URDF to 1e-12 m), but without URDF text: :class:`~orthoglide_pin.machine.machine.Machine`
writes them into its existing Pinocchio model when the geometry changes.

Placements are Pinocchio ``SE3`` (metres), keyed by URDF joint name: the moving joints'
placements in their parent joint's frame, and each fixed joint's origin in its parent
link's frame (Pinocchio turns fixed joints into frames).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import pinocchio as pin

from .geometry import LEGS, Geometry
from .urdf import LEG_FRAMES, actuator_tilt, revolute_tilt


class TreePlacements(NamedTuple):
    """Placements of a geometry's tree (SE3, metres).

    Attributes:
        joints: Moving joint name -> placement in the parent joint's frame.
        fixed: Fixed joint name -> origin in the parent link's frame.
    """

    joints: dict[str, pin.SE3]
    fixed: dict[str, pin.SE3]


def _se3(xyz=(0.0, 0.0, 0.0), R: np.ndarray | None = None) -> pin.SE3:
    return pin.SE3(np.eye(3) if R is None else np.asarray(R, dtype=float), np.asarray(xyz, dtype=float))


def tree_placements(g: Geometry) -> TreePlacements:
    """Every geometry-dependent placement of the (non-sensitivity) URDF of ``g``."""
    joints: dict[str, pin.SE3] = {}
    fixed: dict[str, pin.SE3] = {}
    x_hat = np.array([1.0, 0.0, 0.0])
    for i, leg in enumerate(LEGS):
        F = LEG_FRAMES[i]
        tilt = actuator_tilt(g, i)
        R_axis = F @ tilt
        oa, ob = g.axis_offset[i]
        axis_point = F @ np.array([0.0, oa, ob])
        stroke_zero = g.L + g.r + g.drho[i]
        d1, d2 = g.short_sides(i)
        l1, l2 = g.bar_lengths(i)
        T = revolute_tilt(g, i)
        rail_centre = axis_point + R_axis[:, 0] * (g.L + g.r + 0.5 * (g.rho_min + g.rho_max))
        fixed[f"{leg}_rail_fixed"] = _se3(rail_centre, R_axis)
        joints[f"{leg}_actuator"] = _se3(axis_point + R_axis[:, 0] * stroke_zero, R_axis)
        joints[f"{leg}_carriage_revolute"] = _se3()
        joints[f"{leg}_pa1"] = _se3((0.0, 0.0, 0.5 * d1))
        joints[f"{leg}_pa2"] = _se3((-l1, 0.0, 0.0))
        joints[f"{leg}_pa3"] = _se3((0.0, 0.0, -0.5 * d1))
        joints[f"{leg}_platform_revolute"] = _se3((0.0, 0.0, -0.5 * d2), T)
        fixed[f"{leg}_B_fixed"] = _se3()
        fixed[f"{leg}_C_fixed"] = _se3((0.0, 0.0, -0.5 * d2))
        fixed[f"{leg}_bar1_mid_fixed"] = _se3((-0.5 * l1, 0.0, 0.0))
        fixed[f"{leg}_bar2_mid_fixed"] = _se3((-0.5 * l2, 0.0, 0.0))
        fixed[f"{leg}_bar2_end_fixed"] = _se3((-l2, 0.0, 0.0))
        fixed[f"{leg}_pa4_fixed"] = _se3((0.0, 0.0, -d2))
        if leg == "x":
            fixed["platform_fixed"] = _se3(T.T @ (-g.r * x_hat), T.T)
            fixed["tcp_fixed"] = _se3()
            for j, other in enumerate(LEGS[1:], start=1):
                fixed[f"platform_mount_{other}_fixed"] = _se3(g.r * np.eye(3)[j], LEG_FRAMES[j])
        else:
            fixed[f"{leg}_mount_fixed"] = _se3(R=T.T)
    return TreePlacements(joints, fixed)


__all__ = ["TreePlacements", "tree_placements"]
