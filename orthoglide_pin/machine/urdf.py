"""URDF (tree) and Extended-URDF sidecar (loop closures) generated from a geometry.

The mechanism is a kinematic tree rooted at the fixed base ``world``. Per leg ``i`` in
(x, y, z), in the leg's own frame (local x along the actuator, a and b the two other
axes, see :mod:`orthoglide_pin.machine.geometry`)::

    world --i_actuator (P, x)--> i_carriage --i_carriage_revolute (R, b)--> i_proximal
    i_proximal --i_pa1 (R, a)--> i_bar1 --i_pa2 (R, a)--> i_distal
    i_proximal --i_pa3 (R, a)--> i_bar2                      (cut: i_bar2_end ~ i_pa4)
    i_distal --i_platform_revolute (R, b)--> i_platform_side

The X leg carries the platform (``x_platform_side`` -> ``platform``, fixed); the Y and
Z legs end at a mount frame that is welded to the platform. So the loops are cut at the
fourth joint of each parallelogram (``3d`` point constraints: the revolute cut leaves
one redundant row each) and inside the platform for the Y and Z legs (``6d`` welds).

Every moving link is one primitive (box or cylinder) with the same ``<visual>`` and
``<collision>``, and the mass and inertia tensor of that primitive for the stiffness
model's material, the bars with its cross-section (:mod:`orthoglide_pin.machine.links`).
Effort and velocity limits are assumptions (:data:`ACTUATOR_EFFORT_N`,
:data:`ACTUATOR_VELOCITY_M_PER_S`; passive joints: effort 0).

At the all-zero configuration the nominal mechanism is assembled in the Zero posture.
The actuator joint value is the encoder reading relative to Zero, ``q_i = rho_i - L``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import NamedTuple

import numpy as np
import pinocchio as pin

from ..files import OutputError, check_file_target, write_text_atomically
from .geometry import LEGS, PARAMETERS, PROTOTYPE, Geometry
from .links import PhysicalLink, Shape, bar_inertia, link_xml, solid_inertia

#: Committed files for the prototype geometry.
URDF_DIR = Path(__file__).resolve().parents[2] / "urdf"
PROTOTYPE_URDF = URDF_DIR / "orthoglide.urdf"
PROTOTYPE_SIDECAR = URDF_DIR / "orthoglide.yaml"

#: Columns (local x, a, b) of each leg frame in world coordinates.
LEG_FRAMES = (
    np.eye(3),
    np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]),
    np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]]),
)

# Visual sizes [m]: thin enough to see the parallelogram, thick enough to see at all.
BAR_RADIUS = 0.006
SHORT_SIDE_THICKNESS = 0.012
CARRIAGE_SIZE = (0.05, 0.05, 0.05)
RAIL_LENGTH = 0.30
PLATFORM_SIZE = 0.045
HUB_RADIUS = 0.01  # the platform-side revolute's hub: a short cylinder on its axis
HUB_LENGTH = 0.012

# Joint limits that the reference does not give: assumptions, documented as such.
#: Actuator force limit [N] (assumed: a ball-screw drive of a small machine tool).
ACTUATOR_EFFORT_N = 200.0
#: Actuator speed limit [m/s] (assumed, of the order of the Orthoglide's published 1.2 m/s).
ACTUATOR_VELOCITY_M_PER_S = 1.2
#: Passive joints carry no actuator: effort limit 0 [N m].
PASSIVE_EFFORT = 0.0
#: Passive joint speed limit [rad/s] (assumed; only tools that read URDF limits use it).
PASSIVE_VELOCITY_RAD_PER_S = 10.0


def rot_x(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rot_y(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rot_z(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def actuator_tilt(geometry: Geometry, leg: int) -> np.ndarray:
    """Rotation of a leg's actuator axis in its leg frame: about a, then about b."""
    ta, tb = geometry.axis_tilt[leg]
    return rot_z(tb) @ rot_y(ta)


def revolute_tilt(geometry: Geometry, leg: int) -> np.ndarray:
    """Rotation of a leg's platform-side revolute axis in the distal link: about x, then a."""
    tx, ta = geometry.revolute_tilt[leg]
    return rot_y(ta) @ rot_x(tx)


class LegNumbers(NamedTuple):
    """One leg's geometry-dependent numbers, as the URDF and the placements use them (SI).

    Attributes:
        F: The leg frame in the world.
        tilt: The actuator axis's rotation in the leg frame (:func:`actuator_tilt`).
        R_axis: The actuator frame in the world (``F @ tilt``).
        axis_point: The actuator axis line's point at zero stroke offset, in the world.
        stroke_zero: Distance along the axis from ``axis_point`` to the carriage point B at q = 0.
        d1, d2: The short sides (:meth:`Geometry.short_sides`).
        l1, l2: The bar lengths (:meth:`Geometry.bar_lengths`).
        T: The platform-side revolute's rotation (:func:`revolute_tilt`).
        rail_centre: The rail's centre (the middle of the stroke), in the world.
    """

    F: np.ndarray
    tilt: np.ndarray
    R_axis: np.ndarray
    axis_point: np.ndarray
    stroke_zero: float
    d1: float
    d2: float
    l1: float
    l2: float
    T: np.ndarray
    rail_centre: np.ndarray


def leg_numbers(g: Geometry, i: int) -> LegNumbers:
    """The numbers of leg ``i`` of ``g`` (:class:`LegNumbers`)."""
    F = LEG_FRAMES[i]
    tilt = actuator_tilt(g, i)
    R_axis = F @ tilt
    oa, ob = g.axis_offset[i]
    axis_point = F @ np.array([0.0, oa, ob])
    d1, d2 = g.short_sides(i)
    l1, l2 = g.bar_lengths(i)
    rail_centre = axis_point + R_axis[:, 0] * (g.L + g.r + 0.5 * (g.rho_min + g.rho_max))
    return LegNumbers(F, tilt, R_axis, axis_point, g.L + g.r + g.drho[i], d1, d2, l1, l2, revolute_tilt(g, i), rail_centre)


@dataclass(frozen=True)
class Closure:
    """One loop cut: two frames that must coincide (``3d``) or be welded (``6d``)."""

    frame1: str
    frame2: str
    kind: str


def closures() -> list[Closure]:
    """The loop cuts, in the order the solver stacks their residuals."""
    cuts = [Closure(f"{leg}_bar2_end", f"{leg}_pa4", "3d") for leg in LEGS]
    cuts += [Closure(f"{leg}_mount", f"platform_mount_{leg}", "6d") for leg in LEGS[1:]]
    return cuts


def actuated_joints() -> list[str]:
    """Names of the actuated joints, ordered (x, y, z)."""
    return [f"{leg}_actuator" for leg in LEGS]


def _num(v: float) -> str:
    # Shortest text that reads back to the same double: the file is exact.
    return "0" if v == 0.0 else repr(float(v))


def _vec(v) -> str:
    return " ".join(_num(float(x)) for x in v)


def _rpy(R: np.ndarray) -> np.ndarray:
    """Roll-pitch-yaw (URDF convention R = Rz(y) Ry(p) Rx(r)), robust at pitch = +-pi/2."""
    return pin.rpy.matrixToRpy(R)


def _origin(xyz=(0.0, 0.0, 0.0), R: np.ndarray | None = None) -> str:
    rpy = np.zeros(3) if R is None else _rpy(R)
    return f'<origin xyz="{_vec(xyz)}" rpy="{_vec(rpy)}"/>'


def _link(name: str) -> str:
    # A massless frame link (cut frames, named points, virtual-joint links).
    return link_xml(name)


def physical_links(geometry: Geometry = PROTOTYPE) -> dict[str, PhysicalLink]:
    """Every drawn link of the URDF: its primitive and mass properties (see :mod:`.links`).

    Solids are of the stiffness model's material; the bars have its cross-section.
    """
    density = geometry.stiffness.material.density_kg_per_m3

    def solid(shape: Shape) -> PhysicalLink:
        return PhysicalLink(shape, solid_inertia(shape, density))

    out: dict[str, PhysicalLink] = {}
    colors = dict(zip(LEGS, ("red", "green", "blue")))
    for i, leg in enumerate(LEGS):
        d1, d2 = geometry.short_sides(i)
        # The rail is fixed to the ground: drawn and collidable, no inertia (it never moves).
        out[f"{leg}_rail"] = PhysicalLink(Shape("cylinder", (0.004, RAIL_LENGTH), (0, 0, 0), _ALONG_X, "steel"), None)
        out[f"{leg}_carriage"] = solid(Shape("box", CARRIAGE_SIZE, (0.5 * CARRIAGE_SIZE[0] + 0.01, 0, 0), material=colors[leg]))
        out[f"{leg}_proximal"] = solid(Shape("box", (SHORT_SIDE_THICKNESS, SHORT_SIDE_THICKNESS, d1)))
        for bar, length in zip(("bar1", "bar2"), geometry.bar_lengths(i)):
            # Along -x of its link: drawn at the visual radius, massed with the stiffness section.
            shape = Shape("cylinder", (BAR_RADIUS, length), (-0.5 * length, 0.0, 0.0), _ALONG_X, "steel")
            out[f"{leg}_{bar}"] = PhysicalLink(shape, bar_inertia(geometry.stiffness.bar_section, length, density))
        out[f"{leg}_distal"] = solid(Shape("box", (SHORT_SIDE_THICKNESS, SHORT_SIDE_THICKNESS, d2), (0, 0, -0.5 * d2)))
        out[f"{leg}_platform_side"] = solid(Shape("cylinder", (HUB_RADIUS, HUB_LENGTH)))
    out["platform"] = solid(Shape("box", (PLATFORM_SIZE,) * 3, material="gold"))
    return out


def _joint(name: str, kind: str, parent: str, child: str, xyz=(0.0, 0.0, 0.0), R=None, axis=None, limits=None, rates=None) -> str:
    body = f'{_origin(xyz, R)}<parent link="{parent}"/><child link="{child}"/>'
    if axis is not None:
        body += f'<axis xyz="{_vec(axis)}"/>'
    if limits is not None:
        lo, hi = limits
        effort, velocity = rates or (PASSIVE_EFFORT, PASSIVE_VELOCITY_RAD_PER_S)
        body += f'<limit lower="{_num(lo)}" upper="{_num(hi)}" effort="{_num(effort)}" velocity="{_num(velocity)}"/>'
    return f'  <joint name="{name}" type="{kind}">{body}</joint>\n'


def _fixed_frame(name: str, parent: str, xyz=(0.0, 0.0, 0.0), R=None) -> str:
    return _link(name) + _joint(f"{name}_fixed", "fixed", parent, name, xyz, R)


_ALONG_X = rot_y(math.pi / 2)  # a URDF cylinder's axis is z: turn it onto x
_ALONG_Z = np.eye(3)


class _Writer:
    """Accumulates URDF elements; in sensitivity mode, inserts virtual joints.

    A *virtual joint* sits where a geometric parameter enters a placement: a zero-valued
    prismatic or revolute joint whose axis is the derivative of that placement with
    respect to the parameter (a twist in the frame of the placement). At zero it
    changes nothing; its Jacobian column is the parameter's effect, so Pinocchio
    computes the sensitivity to geometry like any joint motion.
    """

    def __init__(self, sensitivity: bool) -> None:
        self.sensitivity = sensitivity
        self.parts: list[str] = []

    def add(self, text: str) -> None:
        self.parts.append(text)

    def joint(self, name, kind, parent, child, xyz=(0.0, 0.0, 0.0), R=None, axis=None, limits=None, virtuals=(), rates=None) -> str:
        """A joint, preceded by its virtual joints; returns the first virtual link (or parent)."""
        if not (self.sensitivity and virtuals):
            self.add(_joint(name, kind, parent, child, xyz, R, axis, limits, rates))
            return parent
        link = parent
        first_link = None
        for k, (vname, vkind, vaxis) in enumerate(virtuals):
            vlink = f"{vname}_link"
            self.add(_link(vlink))
            origin = (xyz, R) if k == 0 else ((0.0, 0.0, 0.0), None)
            self.add(_joint(vname, vkind, link, vlink, origin[0], origin[1], vaxis, (-1.0, 1.0)))
            link = vlink
            first_link = first_link or vlink
        self.add(_joint(name, kind, link, child, axis=axis, limits=limits, rates=rates))
        return first_link

    def frame(self, name, parent, xyz=(0.0, 0.0, 0.0), R=None, virtual=None) -> None:
        """A named frame (a link on a fixed joint, or on a virtual joint in sensitivity mode)."""
        self.add(_link(name))
        if self.sensitivity and virtual is not None:
            vname, vkind, vaxis = virtual
            self.add(_joint(vname, vkind, parent, name, xyz, R, vaxis, (-1.0, 1.0)))
        else:
            self.add(_joint(f"{name}_fixed", "fixed", parent, name, xyz, R))


def generate_urdf(geometry: Geometry = PROTOTYPE, sensitivity: bool = False) -> str:
    """URDF text of the whole mechanism as a tree (metres, radians).

    Args:
        geometry: The geometry.
        sensitivity: Insert the zero-valued virtual joints of
            :func:`virtual_joint_coefficients` (for sensitivity to the geometry).
    """
    g = geometry
    w = _Writer(sensitivity)
    w.add('<?xml version="1.0"?>\n<robot name="orthoglide">\n')
    for name, rgba in (
        ("grey", "0.6 0.6 0.65 1"),
        ("steel", "0.35 0.4 0.5 1"),
        ("red", "0.85 0.2 0.2 1"),
        ("green", "0.2 0.7 0.3 1"),
        ("blue", "0.2 0.35 0.85 1"),
        ("gold", "0.9 0.7 0.2 1"),
    ):
        w.add(f'  <material name="{name}"><color rgba="{rgba}"/></material>\n')
    w.add(_link("world"))
    links = physical_links(g)
    x_hat, y_hat, z_hat = np.eye(3)
    for i, leg in enumerate(LEGS):
        _, tilt, R_axis, axis_point, stroke_zero, d1, d2, l1, l2, T, rail_centre = leg_numbers(g, i)
        v = f"{leg}_v_"
        # Rail: a fixed visual along the actuator axis, centred on the stroke.
        w.add(link_xml(f"{leg}_rail", links[f"{leg}_rail"]))
        w.add(_joint(f"{leg}_rail_fixed", "fixed", "world", f"{leg}_rail", rail_centre, R_axis))
        w.add(link_xml(f"{leg}_carriage", links[f"{leg}_carriage"]))
        actuator = dict(axis=(1, 0, 0), limits=(g.rho_min, g.rho_max), rates=(ACTUATOR_EFFORT_N, ACTUATOR_VELOCITY_M_PER_S))
        if sensitivity:
            # Axis line through axis_point: offsets along the leg's a, b; tilts about a, b
            # (d tilt / d t_a = tilt [y]x, d tilt / d t_b = [z]x tilt); drho along the axis.
            w.add(_link(f"{v}axis_link"))
            w.add(_joint(f"{v}axis", "fixed", "world", f"{v}axis_link", axis_point, R_axis))
            parent = f"{v}axis_link"
            for vname, vkind, vaxis in (
                (f"{v}offset_a", "prismatic", tilt.T @ y_hat),
                (f"{v}offset_b", "prismatic", tilt.T @ z_hat),
                (f"{v}tilt_a", "revolute", y_hat),
                (f"{v}tilt_b", "revolute", tilt.T @ z_hat),
            ):
                w.add(_link(f"{vname}_link"))
                w.add(_joint(vname, vkind, parent, f"{vname}_link", axis=vaxis, limits=(-1.0, 1.0)))
                parent = f"{vname}_link"
            w.joint(
                f"{leg}_actuator",
                "prismatic",
                parent,
                f"{leg}_carriage",
                stroke_zero * x_hat,
                virtuals=((f"{v}drho", "prismatic", x_hat),),
                **actuator,
            )
        else:
            w.joint(f"{leg}_actuator", "prismatic", "world", f"{leg}_carriage", axis_point + R_axis[:, 0] * stroke_zero, R_axis, **actuator)
        w.add(link_xml(f"{leg}_proximal", links[f"{leg}_proximal"]))
        w.joint(f"{leg}_carriage_revolute", "revolute", f"{leg}_carriage", f"{leg}_proximal", axis=(0, 0, 1), limits=(-1.5, 1.5))
        w.add(link_xml(f"{leg}_bar1", links[f"{leg}_bar1"]))
        w.joint(
            f"{leg}_pa1",
            "revolute",
            f"{leg}_proximal",
            f"{leg}_bar1",
            (0, 0, 0.5 * d1),
            axis=(0, 1, 0),
            limits=(-1.5, 1.5),
            virtuals=((f"{v}pa1_z", "prismatic", z_hat),),
        )
        w.add(link_xml(f"{leg}_distal", links[f"{leg}_distal"]))
        w.joint(
            f"{leg}_pa2",
            "revolute",
            f"{leg}_bar1",
            f"{leg}_distal",
            (-l1, 0, 0),
            axis=(0, 1, 0),
            limits=(-1.5, 1.5),
            virtuals=((f"{v}bar1", "prismatic", -x_hat),),
        )
        w.add(link_xml(f"{leg}_bar2", links[f"{leg}_bar2"]))
        w.joint(
            f"{leg}_pa3",
            "revolute",
            f"{leg}_proximal",
            f"{leg}_bar2",
            (0, 0, -0.5 * d1),
            axis=(0, 1, 0),
            limits=(-1.5, 1.5),
            virtuals=((f"{v}pa3_z", "prismatic", z_hat),),
        )
        w.add(link_xml(f"{leg}_platform_side", links[f"{leg}_platform_side"]))
        # Revolute tilt T = Ry(t_a) Rx(t_x): d T / d t_x = T [x]x, d T / d t_a = [y]x T.
        c_link = w.joint(
            f"{leg}_platform_revolute",
            "revolute",
            f"{leg}_distal",
            f"{leg}_platform_side",
            (0, 0, -0.5 * d2),
            T,
            (0, 0, 1),
            (-1.5, 1.5),
            virtuals=(
                (f"{v}platform_z", "prismatic", T.T @ z_hat),
                (f"{v}rtilt_x", "revolute", x_hat),
                (f"{v}rtilt_a", "revolute", T.T @ y_hat),
            ),
        )
        # Named frames: midline ends, bar midpoints (where the gauges touch at Zero), cut frames.
        w.frame(f"{leg}_B", f"{leg}_proximal")
        if sensitivity:
            w.frame(f"{leg}_C", c_link)  # C follows the short-side virtual joint
        else:
            w.frame(f"{leg}_C", f"{leg}_distal", (0, 0, -0.5 * d2))
        w.frame(f"{leg}_bar1_mid", f"{leg}_bar1", (-0.5 * l1, 0, 0))
        w.frame(f"{leg}_bar2_mid", f"{leg}_bar2", (-0.5 * l2, 0, 0))
        w.frame(f"{leg}_bar2_end", f"{leg}_bar2", (-l2, 0, 0), virtual=(f"{v}bar2", "prismatic", -x_hat))
        w.frame(f"{leg}_pa4", f"{leg}_distal", (0, 0, -d2), virtual=(f"{v}pa4_z", "prismatic", z_hat))
        # Undo the revolute tilt in the platform: its d(T^T) gives the axes -T x and -y.
        compensation = ((f"{v}rcomp_x", "revolute", -T @ x_hat), (f"{v}rcomp_a", "revolute", -y_hat))
        if leg == "x":
            # The platform hangs on the X leg; its frame is the TCP, world-aligned at Zero.
            w.add(link_xml("platform", links["platform"]))
            if sensitivity:
                w.add(_link(f"{v}platform_link"))
                w.joint(f"{v}platform", "fixed", "x_platform_side", f"{v}platform_link", R=T.T, virtuals=compensation)
                w.add(_joint("platform_fixed", "fixed", f"{v}platform_link", "platform", -g.r * x_hat))
            else:
                w.add(_joint("platform_fixed", "fixed", "x_platform_side", "platform", T.T @ (-g.r * x_hat), T.T))
            w.frame("tcp", "platform")
            for j, other in enumerate(LEGS[1:], start=1):
                w.frame(f"platform_mount_{other}", "platform", g.r * np.eye(3)[j], LEG_FRAMES[j])
        else:
            if sensitivity:
                w.add(_link(f"{leg}_mount"))
                w.joint(f"{leg}_mount_fixed", "fixed", f"{leg}_platform_side", f"{leg}_mount", R=T.T, virtuals=compensation)
            else:
                w.frame(f"{leg}_mount", f"{leg}_platform_side", R=T.T)
    w.add("</robot>\n")
    return "".join(w.parts)


def virtual_joint_coefficients(name: str) -> list[tuple[str, float]]:
    """Virtual joints of a named parameter, with d(joint value) / d(parameter).

    Every parameter of :data:`orthoglide_pin.machine.geometry.PARAMETERS` is a combination of
    virtual joints of the sensitivity URDF (``generate_urdf(..., sensitivity=True)``).
    """
    if name not in PARAMETERS:
        raise KeyError(name)
    field, leg_index, comp, _ = PARAMETERS[name]
    v = f"{LEGS[leg_index]}_v_"
    table = {
        ("drho", None): [("drho", 1.0)],
        ("dL", None): [("bar1", 1.0), ("bar2", 1.0)],
        ("bar_length_diff", None): [("bar1", 0.5), ("bar2", -0.5)],
        ("short_side_diff", None): [("pa1_z", 0.25), ("pa3_z", -0.25), ("pa4_z", 0.5), ("platform_z", 0.25)],
        ("axis_offset", 0): [("offset_a", 1.0)],
        ("axis_offset", 1): [("offset_b", 1.0)],
        ("axis_tilt", 0): [("tilt_a", 1.0)],
        ("axis_tilt", 1): [("tilt_b", 1.0)],
        ("revolute_tilt", 0): [("rtilt_x", 1.0), ("rcomp_x", 1.0)],
        ("revolute_tilt", 1): [("rtilt_a", 1.0), ("rcomp_a", 1.0)],
    }
    return [(v + joint, coefficient) for joint, coefficient in table[(field, comp)]]


def sidecar_data() -> dict:
    """The Extended-URDF sidecar as a mapping: exactly what YAML reads back from :func:`generate_sidecar`.

    The models are built from this mapping, not from the text: the built-in machine needs no YAML.
    """
    return {
        "closed_loop": [[c.frame1, c.frame2] for c in closures()],
        "type": [c.kind for c in closures()],
        "name_mot": actuated_joints(),
    }


def generate_sidecar() -> str:
    """Extended-URDF sidecar YAML: the loop cuts and the actuated joints (:func:`sidecar_data`)."""
    import yaml  # only to write the file

    data = sidecar_data()
    header = (
        "# Loop closures of orthoglide.urdf (Extended-URDF convention):\n"
        "# closed_loop lists frame pairs to close, type gives 3d (points coincide)\n"
        "# or 6d (frames welded), name_mot lists the actuated joints.\n"
    )
    return header + yaml.safe_dump(data, sort_keys=False, default_flow_style=None)


def write_model_files(directory: Path, geometry: Geometry = PROTOTYPE, stem: str = "orthoglide", force: bool = True) -> tuple[Path, Path]:
    """Write ``<stem>.urdf`` and ``<stem>.yaml`` into ``directory``; return their paths.

    Each file is written atomically; an existing one is replaced only when ``force`` and
    only if it is a regular file (see :mod:`orthoglide_pin.files`).

    Raises:
        OrthoglideError: a target may not be replaced, or cannot be written.
    """
    directory = Path(directory)
    urdf_path = directory / f"{stem}.urdf"
    sidecar_path = directory / f"{stem}.yaml"
    if directory.is_dir():  # refuse before writing either file
        for path in (urdf_path, sidecar_path):
            check_file_target(path, force)
    try:
        directory.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputError(f"cannot create the folder {directory}: {exc.strerror}") from None
    write_text_atomically(urdf_path, generate_urdf(geometry), force=force)
    write_text_atomically(sidecar_path, generate_sidecar(), force=force)
    return urdf_path, sidecar_path
