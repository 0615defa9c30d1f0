"""URDF (tree) and Extended-URDF sidecar (loop closures) generated from a geometry.

The mechanism is a kinematic tree rooted at the fixed base ``world``. Per leg ``i`` in
(x, y, z), in the leg's own frame (local x along the actuator, a and b the two other
axes, see :mod:`orthoglide_pin.geometry`)::

    world --i_actuator (P, x)--> i_carriage --i_carriage_revolute (R, b)--> i_proximal
    i_proximal --i_pa1 (R, a)--> i_bar1 --i_pa2 (R, a)--> i_distal
    i_proximal --i_pa3 (R, a)--> i_bar2                      (cut: i_bar2_end ~ i_pa4)
    i_distal --i_platform_revolute (R, b)--> i_platform_side

The X leg carries the platform (``x_platform_side`` -> ``platform``, fixed); the Y and
Z legs end at a mount frame that is welded to the platform. So the loops are cut at the
fourth joint of each parallelogram (``3d`` point constraints: the revolute cut leaves
one redundant row each) and inside the platform for the Y and Z legs (``6d`` welds).

At the all-zero configuration the nominal mechanism is assembled in the Zero posture.
The actuator joint value is the encoder reading relative to Zero, ``q_i = rho_i - L``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin
import yaml

from .geometry import LEGS, PROTOTYPE, Geometry

#: Committed files for the prototype geometry.
URDF_DIR = Path(__file__).resolve().parent.parent / "urdf"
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


def _link(name: str, visuals: str = "", mass: float = 0.0) -> str:
    inertial = ""
    if mass > 0.0:
        i = 1e-4 * mass
        inertial = (
            f'<inertial><mass value="{_num(mass)}"/><origin xyz="0 0 0"/>'
            f'<inertia ixx="{_num(i)}" iyy="{_num(i)}" izz="{_num(i)}" ixy="0" ixz="0" iyz="0"/></inertial>'
        )
    return f'  <link name="{name}">{inertial}{visuals}</link>\n'


def _box(size, xyz=(0.0, 0.0, 0.0), R=None, material="grey") -> str:
    return f'<visual>{_origin(xyz, R)}<geometry><box size="{_vec(size)}"/></geometry><material name="{material}"/></visual>'


def _cylinder(radius: float, length: float, xyz, R, material: str) -> str:
    return (
        f"<visual>{_origin(xyz, R)}<geometry>"
        f'<cylinder radius="{_num(radius)}" length="{_num(length)}"/></geometry>'
        f'<material name="{material}"/></visual>'
    )


def _joint(name: str, kind: str, parent: str, child: str, xyz=(0.0, 0.0, 0.0), R=None, axis=None, limits=None) -> str:
    body = f"{_origin(xyz, R)}<parent link=\"{parent}\"/><child link=\"{child}\"/>"
    if axis is not None:
        body += f'<axis xyz="{_vec(axis)}"/>'
    if limits is not None:
        lo, hi = limits
        body += f'<limit lower="{_num(lo)}" upper="{_num(hi)}" effort="100" velocity="1"/>'
    return f'  <joint name="{name}" type="{kind}">{body}</joint>\n'


def _fixed_frame(name: str, parent: str, xyz=(0.0, 0.0, 0.0), R=None) -> str:
    return _link(name) + _joint(f"{name}_fixed", "fixed", parent, name, xyz, R)


_ALONG_X = rot_y(math.pi / 2)  # a URDF cylinder's axis is z: turn it onto x
_ALONG_Z = np.eye(3)


def generate_urdf(geometry: Geometry = PROTOTYPE) -> str:
    """URDF text of the whole mechanism as a tree (metres, radians)."""
    g = geometry
    out = ['<?xml version="1.0"?>\n', '<robot name="orthoglide">\n']
    for name, rgba in (
        ("grey", "0.6 0.6 0.65 1"),
        ("steel", "0.35 0.4 0.5 1"),
        ("red", "0.85 0.2 0.2 1"),
        ("green", "0.2 0.7 0.3 1"),
        ("blue", "0.2 0.35 0.85 1"),
        ("gold", "0.9 0.7 0.2 1"),
    ):
        out.append(f'  <material name="{name}"><color rgba="{rgba}"/></material>\n')
    out.append(_link("world"))
    colors = dict(zip(LEGS, ("red", "green", "blue")))
    for i, leg in enumerate(LEGS):
        F = LEG_FRAMES[i]
        Rt = F @ actuator_tilt(g, i)
        oa, ob = g.axis_offset[i]
        axis_point = F @ np.array([0.0, oa, ob])
        zero_position = axis_point + Rt[:, 0] * (g.L + g.r + g.drho[i])
        d1, d2 = g.short_sides(i)
        l1, l2 = g.bar_lengths(i)
        T = revolute_tilt(g, i)
        color = colors[leg]
        # Rail: a fixed visual along the actuator axis, centred on the stroke.
        rail_centre = axis_point + Rt[:, 0] * (g.L + g.r + 0.5 * (g.rho_min + g.rho_max))
        out.append(_link(f"{leg}_rail", _cylinder(0.004, RAIL_LENGTH, (0, 0, 0), _ALONG_X, "steel")))
        out.append(_joint(f"{leg}_rail_fixed", "fixed", "world", f"{leg}_rail", rail_centre, Rt))
        out.append(_link(f"{leg}_carriage", _box(CARRIAGE_SIZE, (0.5 * CARRIAGE_SIZE[0] + 0.01, 0, 0), material=color), 1.0))
        out.append(
            _joint(f"{leg}_actuator", "prismatic", "world", f"{leg}_carriage", zero_position, Rt, (1, 0, 0), (g.rho_min, g.rho_max))
        )
        out.append(_link(f"{leg}_proximal", _box((SHORT_SIDE_THICKNESS, SHORT_SIDE_THICKNESS, d1), material="grey"), 0.2))
        out.append(_joint(f"{leg}_carriage_revolute", "revolute", f"{leg}_carriage", f"{leg}_proximal", axis=(0, 0, 1), limits=(-1.5, 1.5)))
        bar_visual = lambda length: _cylinder(BAR_RADIUS, length, (-0.5 * length, 0, 0), _ALONG_X, "steel")  # noqa: E731
        out.append(_link(f"{leg}_bar1", bar_visual(l1), 0.1))
        out.append(_joint(f"{leg}_pa1", "revolute", f"{leg}_proximal", f"{leg}_bar1", (0, 0, 0.5 * d1), axis=(0, 1, 0), limits=(-1.5, 1.5)))
        out.append(_link(f"{leg}_distal", _box((SHORT_SIDE_THICKNESS, SHORT_SIDE_THICKNESS, d2), (0, 0, -0.5 * d2), material="grey"), 0.2))
        out.append(_joint(f"{leg}_pa2", "revolute", f"{leg}_bar1", f"{leg}_distal", (-l1, 0, 0), axis=(0, 1, 0), limits=(-1.5, 1.5)))
        out.append(_link(f"{leg}_bar2", bar_visual(l2), 0.1))
        out.append(_joint(f"{leg}_pa3", "revolute", f"{leg}_proximal", f"{leg}_bar2", (0, 0, -0.5 * d1), axis=(0, 1, 0), limits=(-1.5, 1.5)))
        out.append(_link(f"{leg}_platform_side", mass=0.05))
        out.append(
            _joint(f"{leg}_platform_revolute", "revolute", f"{leg}_distal", f"{leg}_platform_side", (0, 0, -0.5 * d2), T, (0, 0, 1), (-1.5, 1.5))
        )
        # Named frames: midline ends, bar midpoints (where the gauges touch at Zero), cut frames.
        out.append(_fixed_frame(f"{leg}_B", f"{leg}_proximal"))
        out.append(_fixed_frame(f"{leg}_C", f"{leg}_distal", (0, 0, -0.5 * d2)))
        out.append(_fixed_frame(f"{leg}_bar1_mid", f"{leg}_bar1", (-0.5 * l1, 0, 0)))
        out.append(_fixed_frame(f"{leg}_bar2_mid", f"{leg}_bar2", (-0.5 * l2, 0, 0)))
        out.append(_fixed_frame(f"{leg}_bar2_end", f"{leg}_bar2", (-l2, 0, 0)))
        out.append(_fixed_frame(f"{leg}_pa4", f"{leg}_distal", (0, 0, -d2)))
        if leg == "x":
            # The platform hangs on the X leg; its frame is the TCP, world-aligned at Zero.
            Tinv = T.T
            platform_visual = _box((PLATFORM_SIZE,) * 3, material="gold")
            out.append(_link("platform", platform_visual, 0.5))
            out.append(_joint("platform_fixed", "fixed", "x_platform_side", "platform", Tinv @ np.array([-g.r, 0, 0]), Tinv))
            out.append(_fixed_frame("tcp", "platform"))
            for j, other in enumerate(LEGS[1:], start=1):
                out.append(_fixed_frame(f"platform_mount_{other}", "platform", g.r * np.eye(3)[j], LEG_FRAMES[j]))
        else:
            out.append(_fixed_frame(f"{leg}_mount", f"{leg}_platform_side", R=T.T))
    out.append("</robot>\n")
    return "".join(out)


def generate_sidecar() -> str:
    """Extended-URDF sidecar YAML: the loop cuts and the actuated joints."""
    data = {
        "closed_loop": [[c.frame1, c.frame2] for c in closures()],
        "type": [c.kind for c in closures()],
        "name_mot": actuated_joints(),
    }
    header = (
        "# Loop closures of orthoglide.urdf (Extended-URDF convention):\n"
        "# closed_loop lists frame pairs to close, type gives 3d (points coincide)\n"
        "# or 6d (frames welded), name_mot lists the actuated joints.\n"
    )
    return header + yaml.safe_dump(data, sort_keys=False, default_flow_style=None)


def write_model_files(directory: Path, geometry: Geometry = PROTOTYPE, stem: str = "orthoglide") -> tuple[Path, Path]:
    """Write ``<stem>.urdf`` and ``<stem>.yaml`` into ``directory``; return their paths."""
    directory.mkdir(parents=True, exist_ok=True)
    urdf_path = directory / f"{stem}.urdf"
    sidecar_path = directory / f"{stem}.yaml"
    urdf_path.write_text(generate_urdf(geometry))
    sidecar_path.write_text(generate_sidecar())
    return urdf_path, sidecar_path
