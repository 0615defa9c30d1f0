"""Joint and fixed-frame placements of the Orthoglide's tree, computed from a geometry.

The same placements as :func:`orthoglide_pin.machine.urdf.generate_urdf` writes into
the URDF (``tests/test_machine.py`` checks them against a model parsed from the
regenerated URDF to 1e-12 m), but without URDF text: :class:`~orthoglide_pin.machine.machine.Machine`
writes them into its existing Pinocchio model when the geometry changes.

Placements are Pinocchio ``SE3`` (metres), keyed by URDF joint name: the moving joints'
placements in their parent joint's frame, and each fixed joint's origin in its parent
link's frame (Pinocchio turns fixed joints into frames).

:func:`sensitivity_placements` does the same for the sensitivity URDF
(``generate_urdf(g, sensitivity=True)``, with its virtual joints): every joint's origin and
every moving joint's axis, the numbers that URDF carries, for
:class:`~orthoglide_pin.study.sensitivity.ReadingSensitivity` to write into its model
without generating and parsing the text (``tests/test_sensitivity_placements.py`` checks
them against the URDF's and the moved model against a fresh one).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import pinocchio as pin

from .geometry import LEGS, Geometry
from .urdf import ACTUATOR_EFFORT_N, ACTUATOR_VELOCITY_M_PER_S, LEG_FRAMES, leg_numbers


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
        _, _, R_axis, axis_point, stroke_zero, d1, d2, l1, l2, T, rail_centre = leg_numbers(g, i)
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


class SensitivityPlacements(NamedTuple):
    """The geometry's numbers in its sensitivity URDF (SI), keyed by URDF joint name.

    Attributes:
        origins: Every joint (moving, virtual and fixed) -> its origin in its parent link's frame.
        axes: Every moving joint -> its unit axis in its joint frame.
        limits: The actuated joints -> ``(lower, upper, velocity, effort)`` (m, m/s, N); the
            other joints' limits do not depend on the geometry.
    """

    origins: dict[str, pin.SE3]
    axes: dict[str, np.ndarray]
    limits: dict[str, tuple[float, float, float, float]]


def _urdf_rotation(R: np.ndarray) -> np.ndarray:
    # A URDF origin carries roll-pitch-yaw: the rotation as the text gives it back, bit for bit.
    return pin.rpy.rpyToMatrix(pin.rpy.matrixToRpy(R))


def _unit(axis: np.ndarray) -> np.ndarray:
    # As the URDF reader normalises the axis it reads.
    return axis / np.linalg.norm(axis)


_X, _Y, _Z = (np.eye(3)[k] for k in range(3))


def sensitivity_placements(g: Geometry) -> SensitivityPlacements:
    """Every joint origin, moving-joint axis and actuator limit of the sensitivity URDF of ``g``.

    The same numbers as :func:`~orthoglide_pin.machine.urdf.generate_urdf` writes with
    ``sensitivity=True`` (its origins computed the same way, rotations through the URDF's
    roll-pitch-yaw): a virtual joint sits before the joint or frame whose placement its
    parameter enters and carries that placement's origin, the joint itself then sits at the
    virtual link's origin.
    """
    origins: dict[str, pin.SE3] = {}
    axes: dict[str, np.ndarray] = {}
    limits: dict[str, tuple[float, float, float, float]] = {}

    def joint(name: str, xyz=None, R: np.ndarray | None = None, axis: np.ndarray | None = None) -> None:
        if xyz is None and R is None:
            origins[name] = pin.SE3.Identity()
        else:
            origins[name] = _se3((0.0, 0.0, 0.0) if xyz is None else xyz, None if R is None else _urdf_rotation(R))
        if axis is not None:
            axes[name] = _unit(axis)

    for i, leg in enumerate(LEGS):
        _, tilt, R_axis, axis_point, stroke_zero, d1, d2, l1, l2, T, rail_centre = leg_numbers(g, i)
        v = f"{leg}_v_"
        joint(f"{leg}_rail_fixed", rail_centre, R_axis)
        # The actuator axis line: offsets along a, b and tilts about a, b, then drho along it.
        joint(f"{v}axis", axis_point, R_axis)
        joint(f"{v}offset_a", axis=tilt.T @ _Y)
        joint(f"{v}offset_b", axis=tilt.T @ _Z)
        joint(f"{v}tilt_a", axis=_Y)
        joint(f"{v}tilt_b", axis=tilt.T @ _Z)
        joint(f"{v}drho", stroke_zero * _X, axis=_X)
        joint(f"{leg}_actuator", axis=_X)
        limits[f"{leg}_actuator"] = (g.rho_min, g.rho_max, ACTUATOR_VELOCITY_M_PER_S, ACTUATOR_EFFORT_N)
        joint(f"{leg}_carriage_revolute", axis=_Z)
        # The parallelogram: short sides and bars.
        joint(f"{v}pa1_z", (0.0, 0.0, 0.5 * d1), axis=_Z)
        joint(f"{leg}_pa1", axis=_Y)
        joint(f"{v}bar1", (-l1, 0.0, 0.0), axis=-_X)
        joint(f"{leg}_pa2", axis=_Y)
        joint(f"{v}pa3_z", (0.0, 0.0, -0.5 * d1), axis=_Z)
        joint(f"{leg}_pa3", axis=_Y)
        # The platform-side revolute: its short side and tilts.
        joint(f"{v}platform_z", (0.0, 0.0, -0.5 * d2), T, axis=T.T @ _Z)
        joint(f"{v}rtilt_x", axis=_X)
        joint(f"{v}rtilt_a", axis=T.T @ _Y)
        joint(f"{leg}_platform_revolute", axis=_Z)
        # Named frames.
        joint(f"{leg}_B_fixed")
        joint(f"{leg}_C_fixed")  # on the short side's virtual link: C follows it
        joint(f"{leg}_bar1_mid_fixed", (-0.5 * l1, 0.0, 0.0))
        joint(f"{leg}_bar2_mid_fixed", (-0.5 * l2, 0.0, 0.0))
        joint(f"{v}bar2", (-l2, 0.0, 0.0), axis=-_X)
        joint(f"{v}pa4_z", (0.0, 0.0, -d2), axis=_Z)
        # The revolute tilt undone in the platform (X leg) or in the mount (Y, Z legs).
        joint(f"{v}rcomp_x", R=T.T, axis=-T @ _X)
        joint(f"{v}rcomp_a", axis=-_Y)
        if leg == "x":
            joint(f"{v}platform")
            joint("platform_fixed", -g.r * _X)
            joint("tcp_fixed")
            for j, other in enumerate(LEGS[1:], start=1):
                joint(f"platform_mount_{other}_fixed", g.r * np.eye(3)[j], LEG_FRAMES[j])
        else:
            joint(f"{leg}_mount_fixed")
    return SensitivityPlacements(origins, axes, limits)


__all__ = ["SensitivityPlacements", "TreePlacements", "sensitivity_placements", "tree_placements"]
