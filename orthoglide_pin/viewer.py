"""3D views in meshcat: the mechanism in its postures, the gauges, the sensitivity.

The only module that imports meshcat. :func:`build_scene` draws on any
``meshcat.Visualizer`` (a notebook's, or the one :class:`MeshcatServer` starts):

* ``orthoglide/mechanism``: the URDF's visual geometry through Pinocchio's
  ``MeshcatVisualizer``, at one posture or animated through the experiment
  (Zero -> XMax -> XMin -> Zero -> YMax -> ... -> Zero);
* ``orthoglide/extras``: the actuator axes, the TCP, the six gauges (a stem along the
  measuring direction, touching the leg's midline at Zero) and, for a chosen parameter,
  one arrow per reading at its gauge, of length ``scale * d(reading)/d(parameter)``;
* ``orthoglide/deformed`` and ``orthoglide/ghost``: for a chosen parameter, the mechanism
  with that parameter exaggerated (``K`` mm or ``K`` deg added) over a translucent ghost
  of the given geometry;
* with a load (a wrench at the TCP and/or gravity): ``orthoglide/mechanism`` is the
  deflected mechanism, its deflections multiplied by ``K`` for display, over
  ``orthoglide/ghost``, the unloaded one.

The closure (``closure``): ``"elastic"`` (default) shows the elastostatic equilibrium of
the VJM model (:mod:`orthoglide_pin.machine.elastic_closure`), ``"rigid"`` the rigid
closure. The VJM model is drawn with the rigid model's visual geometry: every body of
the rigid model is placed where the VJM joint of the same name puts it (the carriage on
the actuator's spring joint), which is exact because each rigid body is one rigid piece
of the VJM model, its springs lumped at the bars' platform-side ends
(:func:`body_placements`). With ``K``, each visual object is drawn at its unloaded
placement moved by ``K`` times its displacement: the origin shift times ``K``, the
rotation angle times ``K`` (:func:`exaggerated`).
"""

from __future__ import annotations

import contextlib
import ctypes
import io
import math
import os
import signal
import subprocess
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import NamedTuple

import meshcat
import meshcat.geometry as mg
import numpy as np
import pinocchio as pin
from meshcat.animation import Animation, AnimationClip
from pinocchio.visualize import MeshcatVisualizer
from pinocchio.visualize.meshcat_visualizer import applyScalingOnHomegeneousTransform

from .errors import ClosureError, OrthoglideError
from .machine.elastic_closure import CLOSURES, ElasticClosureSolver, closure_solver
from .machine.gauges import READINGS, reading_axes
from .machine.geometry import PARAMETERS, PROTOTYPE, Geometry, from_boundary, parameter_unit
from .machine.machine import Machine
from .machine.postures import POSTURES, commanded_actuators, frame_position, frame_positions
from .machine.urdf import BAR_RADIUS
from .study.sensitivity import reading_sensitivity

#: Posture order of the experiment (section 4.1: Zero -> Max -> Min -> Zero, per leg).
EXPERIMENT_ORDER = ("Zero", "XMax", "XMin", "Zero", "YMax", "YMin", "Zero", "ZMax", "ZMin", "Zero")
ROOT = "orthoglide"
GAUGE_STEM = 0.06  # [m] visual length of a gauge body
ARROW_MAX = 0.08  # [m] the longest sensitivity arrow
LEG_COLORS = {"x": 0xD93333, "y": 0x33B34D, "z": 0x3359D9}
GHOST_COLOR = [0.7, 0.7, 0.75, 0.25]
#: Exaggeration of the deflections under a load when none is given.
DEFAULT_LOAD_EXAGGERATION = 1000.0


class SceneInfo(NamedTuple):
    """What :func:`build_scene` drew (paths relative to the visualizer root).

    Attributes:
        nodes: Path -> 4x4 world transform of every extra node placed (m).
        tcp: TCP position of the displayed posture [m].
        posture: The displayed posture (or ``"animation"``).
        arrow_scale: Arrow length per unit of reading sensitivity [m per (mm/unit)],
            None without a parameter.
        arrow_caption: Human-readable statement of the scale (or of the load and its
            exaggeration), or None.
        closure: The closure drawn (``"elastic"`` or ``"rigid"``).
        tcp_deflection: Under a load: the TCP's computed deflection [m] (drawn ``K`` times), else None.
        exaggeration: Under a load: ``K``, else None.
    """

    nodes: dict
    tcp: np.ndarray
    posture: str
    arrow_scale: float | None
    arrow_caption: str | None
    closure: str = "elastic"
    tcp_deflection: np.ndarray | None = None
    exaggeration: float | None = None


def _translation(p) -> np.ndarray:
    T = np.eye(4)
    T[:3, 3] = p
    return T


def _along(direction: np.ndarray, start: np.ndarray, length: float) -> np.ndarray:
    """Transform of a meshcat cylinder (axis +y, centred) spanning start -> start + length*direction."""
    d = np.asarray(direction, dtype=float)
    d = d / np.linalg.norm(d)
    y = np.array([0.0, 1.0, 0.0])
    axis = np.cross(y, d)
    s, c = np.linalg.norm(axis), float(y @ d)
    R = np.eye(3) if s < 1e-12 else pin.exp3(axis / s * math.atan2(s, c))
    if s < 1e-12 and c < 0:
        R = np.diag([1.0, -1.0, -1.0])
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = np.asarray(start) + 0.5 * length * d
    return T


@dataclass
class _Scene:
    vis: meshcat.Visualizer
    nodes: dict = field(default_factory=dict)

    def put(self, path: str, obj, material, T: np.ndarray) -> None:
        node = self.vis[f"{ROOT}/{path}"]
        node.set_object(obj, material)
        node.set_transform(T)
        self.nodes[f"{ROOT}/{path}"] = T

    def arrow(self, path: str, start: np.ndarray, vector: np.ndarray, color: int) -> None:
        length = float(np.linalg.norm(vector))
        if length < 1e-6:
            return
        material = mg.MeshLambertMaterial(color=color)
        head = min(0.3 * length, 0.012)
        self.put(f"{path}/shaft", mg.Cylinder(length - head, 0.0015), material, _along(vector, start, length - head))
        tip = np.asarray(start) + vector * (length - head) / length
        self.put(f"{path}/head", mg.Cylinder(head, radiusTop=0.0, radiusBottom=0.004), material, _along(vector, tip, head))


def _vjm_joint(rigid_joint: str) -> str:
    """The VJM joint that carries the body of a rigid-model joint: the same name, but the
    carriage rides on the actuator's spring joint."""
    return f"{rigid_joint}_spring" if rigid_joint.endswith("_actuator") else rigid_joint


def body_placements(rigid: pin.Model, vjm: pin.Model, vjm_data: pin.Data, q: np.ndarray) -> list[pin.SE3]:
    """World placement of each joint frame of the rigid model at a VJM configuration ``q``.

    Raises:
        OrthoglideError: a rigid joint without its VJM counterpart.
    """
    pin.forwardKinematics(vjm, vjm_data, np.asarray(q))
    out = [pin.SE3.Identity()]
    for j in range(1, rigid.njoints):
        name = _vjm_joint(rigid.names[j])
        if not vjm.existJointName(name):
            raise OrthoglideError(f"the VJM model has no joint {name!r} to carry the rigid model's {rigid.names[j]!r}")
        out.append(vjm_data.oMi[vjm.getJointId(name)].copy())
    return out


def exaggerated(before: pin.SE3, after: pin.SE3, k: float) -> pin.SE3:
    """``before`` moved by ``k`` times its displacement to ``after``: the origin shift times
    ``k``, the rotation vector (world axes) times ``k``."""
    rotation = pin.exp3(k * pin.log3(after.rotation @ before.rotation.T)) @ before.rotation
    return pin.SE3(rotation, before.translation + k * (after.translation - before.translation))


class _Mechanism:
    """A machine's visual geometry in meshcat, posed by a configuration of a closure's model.

    With the rigid closure, ``q`` is a configuration of the rigid model; with the elastic
    one, of the VJM model (see :func:`body_placements`). ``viewer`` is the meshcat node
    drawn on; an animation is written into its clips (:meth:`clips`, :func:`key_frame`).
    """

    def __init__(self, vis: meshcat.Visualizer, machine: Machine, name: str, solver, color=None) -> None:
        self.viz = MeshcatVisualizer(machine.model, None, machine.visual_model())
        self.viz.initViewer(viewer=vis, open=False)
        self.viz.loadViewerModel(rootNodeName=f"{ROOT}/{name}", visual_color=color)
        self.model, self.data = machine.model, machine.model.createData()
        self.vjm = solver.model if isinstance(solver, ElasticClosureSolver) else None
        self.vjm_data = None if self.vjm is None else self.vjm.createData()

    @property
    def viewer(self):
        return self.viz.viewer

    def placements(self, q: np.ndarray) -> list[pin.SE3]:
        """World placement of every visual object at ``q``."""
        if self.vjm is None:
            pin.forwardKinematics(self.model, self.data, np.asarray(q))
            joints = list(self.data.oMi)
        else:
            joints = body_placements(self.model, self.vjm, self.vjm_data, q)
        return [joints[g.parentJoint] * g.placement for g in self.viz.visual_model.geometryObjects]

    def show(self, placements: list[pin.SE3]) -> dict:
        """Draw every visual object at its placement; returns node path -> 4x4 transform."""
        drawn = {}
        for g, placement in zip(self.viz.visual_model.geometryObjects, placements):
            name = self.viz.getViewerNodeName(g, pin.GeometryType.VISUAL)
            T = applyScalingOnHomegeneousTransform(placement.homogeneous, g.meshScale)
            self.viz.viewer[name].set_transform(T)
            drawn[name] = T
        return drawn

    def display(self, q: np.ndarray) -> dict:
        return self.show(self.placements(q))

    def clips(self, animation: Animation) -> list[AnimationClip]:
        """The clip of ``animation`` that moves each visual object (its node, as :meth:`show` draws it)."""
        clips = []
        for g in self.viz.visual_model.geometryObjects:
            path = self.viewer[self.viz.getViewerNodeName(g, pin.GeometryType.VISUAL)].path
            clips.append(animation.clips.setdefault(path, AnimationClip(fps=animation.default_framerate)))
        return clips


def key_frame(clips: list[AnimationClip], frame: int, placements: list[pin.SE3]) -> None:
    """Frame ``frame`` of each clip: its object at its placement, as the position [m] and
    quaternion (x, y, z, w; w >= 0) tracks that meshcat's ``AnimationFrameVisualizer.set_transform``
    writes for the placement's matrix.

    Pinocchio's quaternion of the rotation replaces meshcat's, an eigen-decomposition of a
    4x4 matrix in Python (0.16 of the report viewer's 0.5 s CPU went into ``show`` per
    frame, most of it there); the two agree to rounding. meshcat animates no scale, so the
    mesh scale that :meth:`_Mechanism.show` multiplies into the matrix stays out.
    """
    for clip, placement in zip(clips, placements):
        quaternion = pin.Quaternion(placement.rotation).coeffs()  # x, y, z, w
        if quaternion[3] < 0.0:  # meshcat's sign: the same rotation with w >= 0
            quaternion = -quaternion
        clip.set_property(frame, "position", "vector3", placement.translation.tolist())
        clip.set_property(frame, "quaternion", "quaternion", quaternion.tolist())


def _animate(viz: _Mechanism, solver, geometry: Geometry, frames_per_move: int) -> Animation:
    """Bake the experiment's posture sequence into a meshcat animation."""
    anim = Animation(default_framerate=frames_per_move)
    clips = viz.clips(anim)
    frame, q = 0, None
    order = EXPERIMENT_ORDER
    targets = [commanded_actuators(geometry, name) for name in order]
    for k in range(len(order) - 1):
        for s in np.linspace(0.0, 1.0, frames_per_move, endpoint=(k == len(order) - 2)):
            rho = (1.0 - s) * targets[k] + s * targets[k + 1]
            q = solver.solve(rho, q0=q).q
            key_frame(clips, frame, viz.placements(q))
            frame += 1
    return anim


def check_scene_arguments(
    geometry: Geometry,
    posture: str | None,
    animate: bool,
    parameter: str | None,
    exaggerate: float | None,
    closure: str = "elastic",
    wrench=None,
    gravity: bool = False,
) -> None:
    """Raise :class:`OrthoglideError` for arguments :func:`build_scene` would refuse."""
    if not animate and posture not in POSTURES:
        raise OrthoglideError(f"unknown posture {posture!r}; known: {', '.join(POSTURES)}")
    if parameter is not None and parameter not in PARAMETERS:
        raise OrthoglideError(f"unknown parameter {parameter!r}; known: {', '.join(PARAMETERS)}")
    if closure not in CLOSURES:
        raise OrthoglideError(f"unknown closure {closure!r}; known: {', '.join(CLOSURES)}")
    if exaggerate is not None and not (math.isfinite(exaggerate) and exaggerate > 0):
        raise OrthoglideError(f"the exaggeration K must be positive, got {exaggerate!r}")
    if wrench is not None:
        values = np.asarray(wrench, dtype=float).ravel()
        if values.size != 6:
            raise OrthoglideError(f"the wrench needs 6 components FX,FY,FZ,MX,MY,MZ [N, N m], got {values.size}")
        if not np.all(np.isfinite(values)):
            raise OrthoglideError(f"the wrench must be finite, got {values.tolist()}")
    if wrench is not None or gravity:
        if closure != "elastic":
            raise OrthoglideError("a load (wrench, gravity) deflects the elastostatic model: use the elastic closure")
        if parameter is not None or animate:
            raise OrthoglideError("a load is drawn at one posture without a parameter: not with a parameter or the animation")
    if parameter is not None:  # the deformed geometry must be valid
        k = 5.0 if exaggerate is None else exaggerate
        geometry.with_parameter(parameter, geometry.parameter(parameter) + from_boundary(parameter, k))


def build_scene(
    vis: meshcat.Visualizer,
    geometry: Geometry = PROTOTYPE,
    posture: str | None = "XMax",
    animate: bool = False,
    parameter: str | None = None,
    exaggerate: float | None = None,
    frames_per_move: int = 12,
    protocol=None,
    closure: str = "elastic",
    wrench=None,
    gravity: bool = False,
    machine: Machine | None = None,
) -> SceneInfo:
    """Draw the Orthoglide scene on ``vis`` (see the module docstring).

    Args:
        vis: A meshcat visualizer.
        geometry: The machine.
        posture: Posture to display (ignored when ``animate``).
        animate: Bake the experiment's posture sequence as an animation.
        parameter: A parameter name (``orthoglide_pin.machine.geometry.PARAMETERS``) to show
            the sensitivity of the readings to, and the deformed mechanism.
        exaggerate: ``K``: the deformed mechanism adds ``K`` mm or ``K`` deg to the parameter
            (default 5); under a load, the deflections are drawn ``K`` times
            (default :data:`DEFAULT_LOAD_EXAGGERATION`).
        frames_per_move: Animation frames between two postures.
        protocol: A measurement protocol (:class:`~orthoglide_pin.study.protocol.Protocol`):
            its gauges are drawn where it puts them (at their fraction of the leg at Zero)
            instead of the paper's six; not with ``parameter``.
        closure: ``"elastic"`` (the elastostatic equilibrium, default) or ``"rigid"``.
        wrench: A wrench at the TCP, world axes (FX, FY, FZ [N], MX, MY, MZ [N m]), or None.
        gravity: Add gravity (9.80665 m/s^2 along -z).
        machine: The machine of ``geometry`` to draw (not moved); default: one built here.

    Raises:
        OrthoglideError: unknown posture, parameter or closure, ``K <= 0``, a deformation
            the geometry refuses, a bad wrench, a load with the rigid closure.
    """
    check_scene_arguments(geometry, posture, animate, parameter, exaggerate, closure, wrench, gravity)
    if protocol is not None and parameter is not None:
        raise OrthoglideError("the sensitivity arrows are drawn for the paper's twelve readings: not with a protocol")
    loaded = wrench is not None or gravity
    if exaggerate is None:
        exaggerate = DEFAULT_LOAD_EXAGGERATION if loaded else 5.0
    scene = _Scene(vis)
    # Look at the workspace from the octant the three actuators come from.
    # (meshcat 0.3.2: the camera orbits the origin of /Cameras/default; its position is
    # given in three.js's y-up frame, i.e. (x, z, -y) of ours.)
    target, eye = np.array([0.03, 0.03, 0.0]), np.array([0.62, 0.48, 0.42])
    vis["/Cameras/default"].set_transform(_translation(target))
    offset = eye - target
    vis["/Cameras/default/rotated/<object>"].set_property("position", [offset[0], offset[2], -offset[1]])
    vis["/Grid"].set_property("visible", False)
    if machine is None or machine.geometry != geometry:
        machine = Machine(geometry)
    solver = closure_solver(machine, closure)
    omodel = solver.omodel
    data = omodel.model.createData()
    shown = "Zero" if animate else posture
    rho_shown = commanded_actuators(geometry, shown)
    q = solver.solve(rho_shown).q

    deformed_geometry = None
    if parameter is not None:
        value = geometry.parameter(parameter) + from_boundary(parameter, exaggerate)
        deformed_geometry = geometry.with_parameter(parameter, value)  # may raise GeometryError

    ghosted = deformed_geometry is not None or loaded
    viz = _Mechanism(vis, machine, "ghost" if ghosted else "mechanism", solver, color=GHOST_COLOR if ghosted else None)
    ghost_placements = viz.placements(q)
    viz.show(ghost_placements)

    # Actuator axes (the actual ones: tilts and offsets included), from the rigid model.
    rigid, rigid_data = machine.omodel, machine.model.createData()
    for leg in "xyz":
        start = frame_position(rigid, rigid_data, np.zeros(rigid.model.nq), f"{leg}_B")
        direction = rigid_data.oMi[rigid.model.getJointId(f"{leg}_actuator")].rotation[:, 0]
        scene.put(
            f"extras/axes/{leg}",
            mg.Cylinder(geometry.L + 0.25, 0.001),
            mg.MeshLambertMaterial(color=LEG_COLORS[leg], opacity=0.6, transparent=True),
            _along(-direction, start + 0.15 * direction, geometry.L + 0.25),
        )
    tcp = frame_position(omodel, data, q, "tcp")
    tcp_deflection = caption = None
    if loaded:
        tcp, tcp_deflection, caption = _deflected(vis, scene, machine, rho_shown, q, ghost_placements, wrench, gravity, exaggerate)
    scene.put("extras/tcp", mg.Sphere(0.006), mg.MeshLambertMaterial(color=0xFFD700), _translation(tcp))

    # Gauges: on the leg's midline at Zero (its middle, or the protocol's fraction), measuring across it.
    q_zero = solver.solve(commanded_actuators(geometry, "Zero")).q
    gauges = {}
    if protocol is None:
        wanted = [(name[:2], *reading_axes(name), 0.5) for name in READINGS]
    else:  # one per gauge of the protocol: (leg, fraction, direction)
        wanted = [(f"{'xyz'[d]}{'xyz'[leg]}@{f:g}", leg, d, f) for leg, f, d in protocol.gauges]
    for key, leg_axis, direction, fraction in wanted:
        if key in gauges:
            continue
        leg = "xyz"[leg_axis]
        B0, C0 = frame_positions(omodel, data, q_zero, f"{leg}_B", f"{leg}_C")
        mid = B0 + fraction * (C0 - B0)
        e = np.eye(3)[direction]
        # Drawn where a real gauge touches: on the bar surface, the width-side gauge on
        # the outer bar (the model itself measures the midline, see gauges.py).
        width_axis = (leg_axis + 2) % 3
        touch = mid + ((geometry.d / 2 if direction == width_axis else 0.0) + BAR_RADIUS) * e
        gauges[key] = (touch, e)
        material = mg.MeshLambertMaterial(color=0x444444)
        scene.put(f"extras/gauges/{key}/stem", mg.Cylinder(GAUGE_STEM, 0.004), material, _along(e, touch, GAUGE_STEM))
        scene.put(f"extras/gauges/{key}/tip", mg.Sphere(0.003), mg.MeshLambertMaterial(color=0xFF8800), _translation(touch))

    arrow_scale = None
    if parameter is not None:
        J = _reading_jacobian(machine, closure, parameter) * (1e3 * from_boundary(parameter, 1.0))  # mm per unit
        unit = parameter_unit(parameter)
        largest = float(np.max(np.abs(J)))
        arrow_scale = ARROW_MAX / largest if largest > 0 else 0.0
        caption = (
            f"arrows: reading change per {unit} of {parameter} ({closure} closure's sensitivity); {arrow_scale * 1e3:.3g} mm of "
            f"arrow per 1 mm/{unit} (longest {largest:.3g} mm/{unit}); red = Max posture, blue = Min posture; "
            f"deformed mechanism ({{closure}}): {parameter} + {exaggerate:g} {unit}, over the translucent nominal"
        )
        for k, name in enumerate(READINGS):
            touch, e = gauges[name[:2]]
            # the Max and Min arrows of one gauge side by side along the leg
            offset = 0.012 * (1 if name.endswith("+") else -1) * np.eye(3)[reading_axes(name)[0]]
            scene.arrow(f"extras/sensitivity/{name}", touch + offset, arrow_scale * J[k] * e, 0xCC2222 if name.endswith("+") else 0x2244CC)
        deformed = Machine(deformed_geometry)
        solver, drawn_closure = _deformed_solver(deformed, closure, EXPERIMENT_ORDER if animate else (shown,))
        caption = caption.replace("{closure}", drawn_closure)
        viz = _Mechanism(vis, deformed, "mechanism", solver)
        viz.display(solver.solve(commanded_actuators(deformed_geometry, shown)).q)
        geometry = deformed_geometry

    if animate:
        vis.set_animation(_animate(viz, solver, geometry, frames_per_move), play=True, repetitions=0)
    return SceneInfo(
        scene.nodes,
        tcp,
        "animation" if animate else shown,
        arrow_scale,
        caption,
        closure,
        tcp_deflection,
        exaggerate if loaded else None,
    )


def _reading_jacobian(machine: Machine, closure: str, parameter: str) -> np.ndarray:
    """d(the twelve readings)/d(parameter) [m per m or rad] of the closure's model (exact: implicit function theorem)."""
    if closure == "elastic":
        from .study.elastic_sensitivity import elastic_reading_sensitivity

        return elastic_reading_sensitivity(machine).jacobian((parameter,))[:, 0]
    return reading_sensitivity(machine).jacobian((parameter,))[:, 0]


def _deformed_solver(deformed: Machine, closure: str, postures) -> tuple:
    """The closure of the exaggerated geometry, and how to name it.

    An exaggerated over-constraining error (5 mm of unequal bars, 5 deg of tilt) may be
    beyond what the elastostatic model assembles with small deflections; the rigid
    closure then draws its shape, and the caption says so.
    """
    solver = closure_solver(deformed, closure)
    try:
        for name in dict.fromkeys(postures):
            solver.solve(commanded_actuators(deformed.geometry, name))
    except ClosureError:
        if closure != "elastic":
            raise
        return deformed.solver, "rigid closure: the elastostatic model cannot assemble it with small deflections"
    return solver, f"{closure} closure"


def _deflected(vis, scene: _Scene, machine: Machine, rho, q_unloaded, ghost_placements, wrench, gravity: bool, k: float):
    """Draw the mechanism under the load, deflections times ``k``, over the unloaded ghost.

    Returns the drawn TCP [m], the computed TCP deflection [m] and the caption.
    """
    from .machine.elastostatics import STANDARD_GRAVITY, make_loads

    loads = make_loads(tcp_wrench=wrench, gravity=(0.0, 0.0, -STANDARD_GRAVITY) if gravity else None)
    loaded_solver = ElasticClosureSolver(machine.elastostatics, loads)
    q_loaded = loaded_solver.solve(rho).q
    mechanism = _Mechanism(vis, machine, "mechanism", loaded_solver)
    mechanism.show([exaggerated(a, b, k) for a, b in zip(ghost_placements, mechanism.placements(q_loaded))])
    model, data, tcp_id = loaded_solver.model, loaded_solver.model.createData(), loaded_solver.omodel.frame_id("tcp")
    placements = []
    for configuration in (q_unloaded, q_loaded):
        pin.forwardKinematics(model, data, np.asarray(configuration))
        placements.append(pin.updateFramePlacement(model, data, tcp_id).copy())
    before, after = placements
    tcp, deflection = before.translation, after.translation - before.translation
    rotation = pin.log3(after.rotation @ before.rotation.T)
    material = mg.MeshLambertMaterial(color=0xB3B3BF, opacity=0.5, transparent=True)
    scene.put("extras/tcp_unloaded", mg.Sphere(0.004), material, _translation(tcp))
    load = []
    if wrench is not None:
        w = [float(v) for v in wrench]
        load.append(f"wrench F = ({w[0]:g}, {w[1]:g}, {w[2]:g}) N, M = ({w[3]:g}, {w[4]:g}, {w[5]:g}) N m at the TCP")
    if gravity:
        load.append(f"gravity {STANDARD_GRAVITY:g} m/s^2 along -z")
    caption = (
        f"deflected mechanism (elastic closure) under {' and '.join(load)}, deflections x{k:g}, over the translucent "
        f"unloaded mechanism; TCP deflection ({', '.join(f'{v * 1e3:.4g}' for v in deflection)}) mm, "
        f"|d| = {float(np.linalg.norm(deflection)) * 1e3:.4g} mm; platform rotation "
        f"{float(np.linalg.norm(rotation)) * 1e3:.4g} mrad"
    )
    return tcp + k * deflection, deflection, caption


class MeshcatServer:
    """A local meshcat server that dies with this process (use as a context manager).

    The server is :mod:`orthoglide_pin.meshcat_server` (meshcat's bridge, listening on
    ``host`` only), started in its own session (a terminal's Ctrl-C reaches only this
    process, which then shuts it down) and, on Linux, with a parent-death signal: it is
    killed when this process ends, however it ends (even by SIGKILL). ``close`` (or the
    end of the ``with`` block) terminates it at once.

    Args:
        host: Interface the web server listens on (default 127.0.0.1: this machine only).
        process: A server already started by :func:`start_server_process` (it boots
            while the caller computes); this object then owns it.

    Raises:
        OrthoglideError: the server did not start.
    """

    def __init__(self, host: str = "127.0.0.1", process: subprocess.Popen | None = None) -> None:
        self.process = _start_server_process(host) if process is None else process
        try:
            zmq_url, self.web_url = _server_urls(self.process)
            # meshcat prints its URL on connecting; callers print it when the user needs it.
            with contextlib.redirect_stdout(io.StringIO()):
                self.vis = meshcat.Visualizer(zmq_url=zmq_url)
        except BaseException:
            _stop(self.process)
            raise

    @property
    def url(self) -> str:
        return self.web_url

    def close(self) -> None:
        window = getattr(getattr(self, "vis", None), "window", None)
        if window is not None:
            with contextlib.suppress(Exception):  # the socket may already be gone
                window.zmq_socket.close(linger=0)
        _stop(self.process)

    def __enter__(self) -> MeshcatServer:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def _die_with_parent(parent: int):
    """A ``preexec_fn`` asking Linux to SIGKILL the child when ``parent`` ends."""

    def preexec() -> None:
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
        if os.getppid() != parent:  # the parent ended before the prctl call
            os._exit(1)

    return preexec


def start_server_process(host: str = "127.0.0.1") -> subprocess.Popen:
    """Start a meshcat server without waiting for it (hand it to :class:`MeshcatServer`).

    Stop it with :func:`stop_server_process` if it is never handed over.

    Raises:
        OrthoglideError: the server process could not be started.
    """
    return _start_server_process(host)


def stop_server_process(process: subprocess.Popen) -> None:
    """Terminate a server process and wait for it (nothing happens if it has ended)."""
    _stop(process)


def _start_server_process(host: str) -> subprocess.Popen:
    script = Path(__file__).with_name("meshcat_server.py")
    isolate = ["-P"] if sys.version_info >= (3, 11) else ["-I"]  # not the package folder on sys.path
    env = dict(os.environ, PYTHONPATH=str(Path(meshcat.__file__).resolve().parents[1]))
    try:
        return subprocess.Popen(
            [sys.executable, *isolate, "-u", str(script), "--host", host],
            stdin=subprocess.DEVNULL,
            stdout=subprocess.PIPE,
            stderr=subprocess.DEVNULL,
            env=env,
            start_new_session=True,
            preexec_fn=_die_with_parent(os.getpid()) if sys.platform.startswith("linux") else None,
        )
    except OSError as exc:
        raise OrthoglideError(f"cannot start the meshcat server: {exc.strerror}") from None


def _server_urls(process: subprocess.Popen) -> tuple[str, str]:
    urls: dict[str, str] = {}
    while len(urls) < 2:
        line = process.stdout.readline().decode("utf-8", "replace").strip()
        if not line:
            raise OrthoglideError(f"the meshcat server stopped before it started (exit code {process.wait()})")
        key, _, value = line.partition("=")
        if key in ("zmq_url", "web_url"):
            urls[key] = value
    process.stdout.close()
    return urls["zmq_url"], urls["web_url"]


def _stop(process: subprocess.Popen) -> None:
    if process.poll() is None:
        process.terminate()
        try:
            process.wait(timeout=10)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait(timeout=10)
    if process.stdout is not None:
        process.stdout.close()


#: What the colours of a scene mean: (CSS colour, text), drawn as the static page's legend.
LEGEND = (
    ("#d93333", "X leg: carriage and actuator axis"),
    ("#33b34d", "Y leg: carriage and actuator axis"),
    ("#3359d9", "Z leg: carriage and actuator axis"),
    ("#59667f", "parallelogram bars"),
    ("#e6b333", "platform"),
    ("#ffd700", "TCP (sphere)"),
    ("#444444", "dial gauge stems, tips (orange) where they touch the leg at Zero"),
    ("#cc2222", "with --param: sensitivity arrow at the Max posture"),
    ("#2244cc", "with --param: sensitivity arrow at the Min posture"),
    ("#b3b3bf", "with --param: translucent ghost = the given geometry"),
    ("#b3b3bf", "with --wrench/--gravity: translucent ghost = the unloaded mechanism (small sphere: its TCP)"),
)


def legend_html() -> str:
    """The legend of :data:`LEGEND` as a fixed HTML box (top left of the page)."""
    rows = "".join(
        f'<div><span style="display:inline-block;width:12px;height:12px;background:{color};margin-right:6px"></span>{text}</div>'
        for color, text in LEGEND
    )
    return (
        '<div style="position:fixed;left:8px;top:8px;z-index:10;background:rgba(255,255,255,0.85);'
        f'font:12px sans-serif;padding:4px 8px;border-radius:4px">{rows}</div>'
    )


def static_page(vis: meshcat.Visualizer, caption: str | None = None) -> str:
    """Self-contained HTML of the scene (needs the live server to fetch it), with a legend."""
    html = vis.static_html()
    html = html.replace("</body>", legend_html() + "</body>", 1)
    if caption:
        note = (
            '<div style="position:fixed;left:8px;bottom:8px;z-index:10;background:rgba(255,255,255,0.85);'
            'font:13px sans-serif;padding:4px 8px;border-radius:4px;max-width:70vw">'
            + caption.replace("&", "&amp;").replace("<", "&lt;")
            + "</div>"
        )
        html = html.replace("</body>", note + "</body>", 1)
    return html


__all__ = ["EXPERIMENT_ORDER", "LEGEND", "MeshcatServer", "SceneInfo", "build_scene", "check_scene_arguments", "legend_html", "static_page"]
