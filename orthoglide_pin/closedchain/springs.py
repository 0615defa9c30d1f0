"""Virtual springs of the virtual-joint method (VJM): joints that carry a link's compliance.

A flexible link is a rigid link followed by a *6-dof virtual spring*: three prismatic
joints along the x, y, z axes of a spring frame, then three revolute joints about them
(Pashkevich, Chablat & Wenger, Mech. Mach. Theory 44 (2009)). At zero the spring joints
change nothing; for small values their coordinates ``(dx, dy, dz, rx, ry, rz)`` are the
deflection twist of the link's end in the spring frame, and the spring energy is
``theta^T K theta / 2`` with ``K`` the inverse of the link's end compliance.

The compliance of a straight beam clamped at its base and loaded at its tip comes from
Timoshenko beam theory (:func:`cantilever_compliance`): Euler-Bernoulli bending plus the
shear deflection of a Timoshenko beam, axial and Saint-Venant torsion terms.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

#: Joint models of a 6-dof spring, in order, with the suffix of each joint's name.
SPRING_JOINTS = (
    ("tx", pin.JointModelPX),
    ("ty", pin.JointModelPY),
    ("tz", pin.JointModelPZ),
    ("rx", pin.JointModelRX),
    ("ry", pin.JointModelRY),
    ("rz", pin.JointModelRZ),
)


def cantilever_compliance(
    length_m: float,
    axial_rigidity_N: float,
    bending_rigidity_y_Nm2: float,
    bending_rigidity_z_Nm2: float,
    torsional_rigidity_Nm2: float,
    shear_rigidity_N: float,
) -> np.ndarray:
    """Tip compliance (6x6) of a Timoshenko beam along +x, clamped at x = 0, loaded at x = L.

    Rows and columns ``(dx, dy, dz, rx, ry, rz)`` of the tip, in the beam frame at the
    tip, against the tip wrench ``(Fx, Fy, Fz, Mx, My, Mz)``:

    .. math::

        C = \\begin{pmatrix}
        \\frac{L}{EA} & & & & & \\\\
        & \\frac{L^3}{3EI_z} + \\frac{L}{\\kappa G A} & & & & \\frac{L^2}{2EI_z} \\\\
        & & \\frac{L^3}{3EI_y} + \\frac{L}{\\kappa G A} & & -\\frac{L^2}{2EI_y} & \\\\
        & & & \\frac{L}{GJ} & & \\\\
        & & -\\frac{L^2}{2EI_y} & & \\frac{L}{EI_y} & \\\\
        & \\frac{L^2}{2EI_z} & & & & \\frac{L}{EI_z}
        \\end{pmatrix}

    (units m/N, 1/N and rad/(N m)). The shear term changes only the deflections: the
    tip rotation of a Timoshenko cantilever is that of Euler-Bernoulli.

    Args:
        length_m: Beam length L [m].
        axial_rigidity_N: EA [N].
        bending_rigidity_y_Nm2: E I_y, bending about y (deflection along z) [N m^2].
        bending_rigidity_z_Nm2: E I_z, bending about z (deflection along y) [N m^2].
        torsional_rigidity_Nm2: G J [N m^2].
        shear_rigidity_N: kappa G A [N].
    """
    L = length_m
    EIy, EIz = bending_rigidity_y_Nm2, bending_rigidity_z_Nm2
    shear = L / shear_rigidity_N
    C = np.zeros((6, 6))
    C[0, 0] = L / axial_rigidity_N
    C[1, 1] = L**3 / (3.0 * EIz) + shear
    C[2, 2] = L**3 / (3.0 * EIy) + shear
    C[3, 3] = L / torsional_rigidity_Nm2
    C[4, 4] = L / EIy
    C[5, 5] = L / EIz
    C[1, 5] = C[5, 1] = L**2 / (2.0 * EIz)
    C[2, 4] = C[4, 2] = -(L**2) / (2.0 * EIy)
    return C


def add_six_dof_spring(model: pin.Model, parent_joint: int, placement: pin.SE3, name: str) -> int:
    """Append a 6-dof virtual spring (``<name>_tx`` ... ``<name>_rz``) after ``parent_joint``.

    Args:
        model: The model to extend (modified in place).
        parent_joint: Joint the spring hangs on.
        placement: Spring frame in the parent joint's frame.
        name: Prefix of the six joint names.

    Returns:
        The id of the last spring joint (``<name>_rz``): what comes after the spring hangs on it.
    """
    joint = parent_joint
    for k, (suffix, joint_model) in enumerate(SPRING_JOINTS):
        joint = model.addJoint(joint, joint_model(), placement if k == 0 else pin.SE3.Identity(), f"{name}_{suffix}")
    return joint


def spring_velocity_indices(model: pin.Model, name: str) -> np.ndarray:
    """Velocity indices of the six joints of spring ``name``, in spring order."""
    return np.array([model.joints[model.getJointId(f"{name}_{suffix}")].idx_v for suffix, _ in SPRING_JOINTS], dtype=int)
