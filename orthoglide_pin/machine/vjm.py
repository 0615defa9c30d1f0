"""The virtual-joint (VJM) model of the Orthoglide: the rigid tree plus virtual springs.

Built in Pinocchio directly from a geometry (same placements as the URDF, from
:func:`~orthoglide_pin.machine.placements.tree_placements`), with:

* per actuator, a prismatic spring joint ``<leg>_actuator_spring`` along the axis, after
  the actuated joint (stiffness: the actuator's axial stiffness);
* per parallelogram bar, a 6-dof spring ``<leg>_bar<k>_spring_{tx,ty,tz,rx,ry,rz}`` at
  the bar's platform-side end, just before its revolute (spring frame: x from the
  carriage-side end towards that end, y along the revolute axes); its stiffness is the
  inverse tip compliance of the bar clamped at its carriage-side end (Timoshenko,
  :func:`~orthoglide_pin.closedchain.springs.cantilever_compliance`).

A revolute joint cannot be cut by a point constraint without turning it into a ball
joint, which would free the bending moments the real joint transmits. So every loop is
cut inside a rigid body and closed by a ``6d`` weld: each parallelogram at the end of
one bar (``pa4``: the distal short side hangs on bar 1 and bar 2 ends at a copy of it;
``pa2``: the other way round), and the platform either hangs on one leg (``x``, ``y``
or ``z``) and is welded to the other two, or is ``free`` (six joints from the world)
and welded to all three. All choices describe the same mechanism; the tests check that
they give the same equilibrium.

Masses (for gravity): bars from their section and the density; carriages, short sides
and platform as solid boxes of the bar material with the URDF's visual sizes (an
assumption stated in ``docs/elastostatics.md``).

A geometry change (geometric or stiffness parameters) does not build the model again:
:func:`update_vjm` runs the same construction code against a stand-in for the model that
writes, by name, every joint placement, frame placement, merged inertia and actuator
limit into the existing ``pin.Model``, then the constraint models' anchors and the
springs' stiffness matrices (``tests/test_vjm_update.py`` checks it against fresh builds).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
import pinocchio as pin

from ..closedchain.elastostatics import Spring
from ..closedchain.loader import ClosedChain, closed_chain_from_model
from ..closedchain.springs import SPRING_JOINTS, add_six_dof_spring, cantilever_compliance, spring_velocity_indices
from ..errors import GeometryError, OrthoglideError
from .closure import leg_angles
from .geometry import LEGS, Geometry
from .placements import tree_placements
from .pss import PSSModel
from .sections import box_inertia, prismatic_bar_inertia
from .urdf import CARRIAGE_SIZE, LEG_FRAMES, PLATFORM_SIZE, SHORT_SIDE_THICKNESS, revolute_tilt, rot_z

#: Where the platform can hang.
PLATFORM_CHOICES = ("x", "y", "z", "free")
#: Where each parallelogram can be cut.
PARALLELOGRAM_CUTS = ("pa4", "pa2")

_FLIP = rot_z(math.pi)  # spring frame of a bar: x from the carriage-side end to the platform-side end
#: Axes of a short side's half-beam in its joint's frame: x along +z (key 1.0) or -z (-1.0), y kept.
_ALONG_Z = {
    1.0: np.array([[0.0, 0.0, -1.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]]),
    -1.0: np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]]),
}


class SpringFactors(NamedTuple):
    """Factors on the springs that the stiffness model gives (stiffness-ratio studies; 1: unchanged).

    Attributes:
        bar_axial: On the bars' axial rigidity EA.
        bar_bending: On the bars' bending rigidities E I (both planes).
        bar_torsion: On the bars' torsional rigidity G J.
        actuator: On the actuators' axial stiffness.
    """

    bar_axial: float = 1.0
    bar_bending: float = 1.0
    bar_torsion: float = 1.0
    actuator: float = 1.0


#: The springs as the stiffness model gives them.
UNIT_FACTORS = SpringFactors()


class VJMModel(NamedTuple):
    """The Orthoglide's VJM model.

    Attributes:
        geometry: The geometry it was built from.
        chain: The closed chain (tree, loops, actuated joints).
        springs: The virtual springs with their stiffness matrices.
        platform_on: Where the platform hangs (``x``, ``y``, ``z`` or ``free``).
        parallelogram_cut: Where the parallelograms are cut (``pa4`` or ``pa2``).
        factors: Factors on the springs it was built with.
        bar_nodes: Fractions along each bar where extra springs and frames sit.
    """

    geometry: Geometry
    chain: ClosedChain
    springs: tuple[Spring, ...]
    platform_on: str
    parallelogram_cut: str
    factors: SpringFactors = UNIT_FACTORS
    bar_nodes: tuple[float, ...] = ()

    def v(self, joint: str) -> int:
        """Velocity index of a named joint."""
        model = self.chain.model
        return model.joints[model.getJointId(joint)].idx_v


def build_vjm(
    geometry: Geometry,
    platform_on: str = "x",
    parallelogram_cut: str = "pa4",
    factors: SpringFactors = UNIT_FACTORS,
    bar_nodes: tuple[float, ...] = (),
) -> VJMModel:
    """Build the VJM model of a geometry (springs from ``geometry.stiffness``, times ``factors``).

    Raises:
        GeometryError: an unknown cut choice.
    """
    bar_nodes = tuple(float(f) for f in bar_nodes)
    if any(not 0.0 < f < 1.0 for f in bar_nodes) or list(bar_nodes) != sorted(set(bar_nodes)):
        raise GeometryError(f"bar_nodes must be increasing fractions strictly between 0 and 1, got {bar_nodes}")
    if platform_on not in PLATFORM_CHOICES:
        raise GeometryError(f"platform_on must be one of {', '.join(PLATFORM_CHOICES)}, got {platform_on!r}")
    if parallelogram_cut not in PARALLELOGRAM_CUTS:
        raise GeometryError(f"parallelogram_cut must be one of {', '.join(PARALLELOGRAM_CUTS)}, got {parallelogram_cut!r}")
    _check_factors(factors)
    global _builds
    _builds += 1
    model = pin.Model()
    model.name = "orthoglide_vjm"
    loops = _populate(model, geometry, platform_on, parallelogram_cut, bar_nodes)
    sidecar = {
        "closed_loop": [list(pair) for pair in loops],
        "type": ["6d"] * len(loops),
        "name_mot": [f"{leg}_actuator" for leg in LEGS],
    }
    chain = closed_chain_from_model(model, sidecar)
    springs = _springs(model, geometry, factors, bar_nodes)
    return VJMModel(geometry, chain, springs, platform_on, parallelogram_cut, factors, bar_nodes)


def update_vjm(vjm: VJMModel, geometry: Geometry, factors: SpringFactors | None = None) -> VJMModel:
    """Make ``vjm``'s Pinocchio model that of ``geometry``, in place (no model build).

    Writes the joint placements, frame placements, merged inertias and actuator limits
    (from the construction code of :func:`build_vjm`, replayed by name), the anchors of
    the loop constraints and the springs' stiffness matrices. The cut choices and bar
    nodes stay those of ``vjm``.

    Args:
        vjm: The model to update; its ``chain`` (model and constraints) is modified, so
            ``vjm`` itself describes the new geometry's model afterwards only through
            the returned value.
        geometry: The new geometry (its ``stiffness`` gives the springs).
        factors: New factors on the springs (default: those of ``vjm``).

    Returns:
        The VJM model of ``geometry``: the same chain, the new springs.

    Raises:
        GeometryError: non-positive or non-finite factors, or a geometry whose model has
            other joints (see :func:`same_joints`).
    """
    factors = vjm.factors if factors is None else factors
    _check_factors(factors)
    if not same_joints(vjm, geometry):
        raise GeometryError("the short sides change between rigid and beams: the VJM model has other joints, build it anew")
    chain = vjm.chain
    model = chain.model
    writer = _ModelWriter(model)
    _populate(writer, geometry, vjm.platform_on, vjm.parallelogram_cut, vjm.bar_nodes)  # type: ignore[arg-type]
    writer.finish()
    _write_anchors(chain)
    springs = _springs(model, geometry, factors, vjm.bar_nodes)
    return vjm._replace(geometry=geometry, springs=springs, factors=factors)


def same_joints(vjm: VJMModel, geometry: Geometry) -> bool:
    """True when ``geometry``'s VJM model has the joints of ``vjm`` (short sides both rigid or both beams)."""
    return (vjm.geometry.stiffness.short_side_section is None) == (geometry.stiffness.short_side_section is None)


def _write_anchors(chain: ClosedChain) -> None:
    """Each loop constraint's two anchors from its frames' placements (as the loader sets them)."""
    frames = chain.model.frames
    for loop, constraint in zip(chain.loops, chain.constraints):
        constraint.joint1_placement = frames[chain.frame_id(loop.frame1)].placement
        constraint.joint2_placement = frames[chain.frame_id(loop.frame2)].placement


def vjm_builds() -> int:
    """How many VJM models :func:`build_vjm` has built in this process (benchmarks count them)."""
    return _builds


_builds = 0


def _check_factors(factors: SpringFactors) -> None:
    if not all(np.isfinite(f) and f > 0.0 for f in factors):
        raise GeometryError(f"spring factors must be positive and finite, got {tuple(factors)}")


def _populate(model: pin.Model, geometry: Geometry, platform_on: str, cut: str, bar_nodes: tuple[float, ...]) -> list[tuple[str, str]]:
    """Add the legs and the platform to ``model`` (or write them, see :class:`_ModelWriter`); return the loops."""
    loops: list[tuple[str, str]] = []
    side_joints = {}
    placements = tree_placements(geometry).joints
    for i, leg in enumerate(LEGS):
        side_joints[leg] = _leg(model, geometry, i, cut, loops, bar_nodes, placements)
    _platform(model, geometry, platform_on, side_joints, loops)
    return loops


class _ModelWriter:
    """Stands in for a ``pin.Model`` under construction: writes into an existing one instead.

    The construction code (:func:`_populate`) calls ``addJoint``, ``appendBodyToJoint``,
    ``addFrame`` and sets the position limits; here each call finds the joint or frame
    of the same name and writes its placement (a joint must keep its parent), inertias
    are summed afresh as Pinocchio's ``appendBodyToJoint`` sums them, and
    :meth:`finish` stores them and checks that every joint and frame was written.
    """

    def __init__(self, model: pin.Model) -> None:
        self._model = model
        self._inertias = [pin.Inertia.Zero() for _ in range(model.njoints)]
        self._joints: set[int] = set()
        self._frames: set[int] = set()
        self.joints = model.joints
        self.lowerPositionLimit = model.lowerPositionLimit
        self.upperPositionLimit = model.upperPositionLimit

    def getJointId(self, name: str) -> int:  # noqa: N802 (pin.Model's name)
        return self._model.getJointId(name)

    def addJoint(self, parent: int, joint_model, placement: pin.SE3, name: str) -> int:  # noqa: N802
        model = self._model
        joint = model.getJointId(name)
        if joint >= model.njoints or model.parents[joint] != parent:
            raise OrthoglideError(f"VJM update: joint {name!r} is not in the model under the same parent")
        model.jointPlacements[joint] = placement
        self._joints.add(joint)
        return joint

    def appendBodyToJoint(self, joint: int, inertia: pin.Inertia, placement: pin.SE3) -> None:  # noqa: N802
        self._inertias[joint] += placement.act(inertia)

    def addFrame(self, frame: pin.Frame) -> int:  # noqa: N802
        model = self._model
        index = model.getFrameId(frame.name)
        if index >= model.nframes or model.frames[index].parentJoint != frame.parentJoint:
            raise OrthoglideError(f"VJM update: frame {frame.name!r} is not in the model on the same joint")
        stored = model.frames[index]
        stored.placement = frame.placement
        model.frames[index] = stored
        self._frames.add(index)
        return index

    def finish(self) -> None:
        model = self._model
        if len(self._joints) != model.njoints - 1 or len(self._frames) != model.nframes - 1:
            raise OrthoglideError("VJM update: the construction code did not write every joint and frame")
        for joint in range(1, model.njoints):
            model.inertias[joint] = self._inertias[joint]


def bar_stiffness(geometry: Geometry, length_m: float, factors: SpringFactors = UNIT_FACTORS) -> np.ndarray:
    """6x6 stiffness of one bar's spring (inverse of its Timoshenko tip compliance) [SI]."""
    s = geometry.stiffness
    E, G, sec = s.material.young_modulus_Pa, s.material.shear_modulus_Pa, s.bar_section
    C = cantilever_compliance(
        length_m,
        E * sec.area_m2 * factors.bar_axial,
        E * sec.second_moment_y_m4 * factors.bar_bending,
        E * sec.second_moment_z_m4 * factors.bar_bending,
        G * sec.torsion_constant_m4 * factors.bar_torsion,
        sec.shear_coefficient(s.material.poisson_ratio) * G * sec.area_m2,
    )
    return np.linalg.inv(C)


def short_side_stiffness(geometry: Geometry, length_m: float) -> np.ndarray:
    """6x6 stiffness of a short side's half-beam spring (inverse Timoshenko tip compliance) [SI].

    The beam of ``stiffness.short_sides`` (a section) and the bars' material, clamped at
    the short side's middle, loaded at its end ``length_m`` away.

    Raises:
        GeometryError: the short sides are rigid.
    """
    s = geometry.stiffness
    sec = s.short_side_section
    if sec is None:
        raise GeometryError("the short sides are rigid: they have no spring")
    E, G = s.material.young_modulus_Pa, s.material.shear_modulus_Pa
    C = cantilever_compliance(
        length_m,
        E * sec.area_m2,
        E * sec.second_moment_y_m4,
        E * sec.second_moment_z_m4,
        G * sec.torsion_constant_m4,
        sec.shear_coefficient(s.material.poisson_ratio) * G * sec.area_m2,
    )
    return np.linalg.inv(C)


def _springs(model: pin.Model, g: Geometry, factors: SpringFactors, nodes: tuple[float, ...]) -> tuple[Spring, ...]:
    springs = []
    k_actuator = np.array([[g.stiffness.actuator_stiffness_N_per_m * factors.actuator]])
    for i, leg in enumerate(LEGS):
        name = f"{leg}_actuator_spring"
        springs.append(Spring(name, np.array([model.joints[model.getJointId(name)].idx_v]), k_actuator))
        for k, length in zip((1, 2), g.bar_lengths(i)):
            cuts = (0.0, *nodes, 1.0)
            for j, (a, b) in enumerate(zip(cuts[:-1], cuts[1:])):
                name = f"{leg}_bar{k}_node{j + 1}_spring" if b < 1.0 else f"{leg}_bar{k}_spring"
                springs.append(Spring(name, spring_velocity_indices(model, name), bar_stiffness(g, (b - a) * length, factors)))
        if g.stiffness.short_side_section is not None:
            for side, width, ends in ((1, g.short_sides(i)[0], ("pa1", "pa3")), (2, g.short_sides(i)[1], ("pa2", "pa4"))):
                for pa in ends:
                    name = f"{leg}_short{side}_{pa}_spring"
                    springs.append(Spring(name, spring_velocity_indices(model, name), short_side_stiffness(g, 0.5 * width)))
    return tuple(springs)


def _inertia(mass_properties, centre) -> pin.Inertia:
    return pin.Inertia(mass_properties.mass_kg, np.asarray(centre, dtype=float), np.array(mass_properties.inertia_kg_m2))


def _bar(model: pin.Model, g: Geometry, joint: int, length: float, name: str, nodes: tuple[float, ...] = ()) -> int:
    """A bar along -x of ``joint``'s frame: rigid pieces, each followed by a 6-dof spring.

    ``nodes``: fractions of the length from the carriage-side end (0 < f < 1) where a
    spring and a frame ``<name>_node<k>`` sit besides the platform-side end; a load at a
    node bends the bar as beam theory says (each piece's spring has the compliance of
    that piece clamped at its start). The frame ``<name>_mid`` is at the midpoint (on the
    rigid piece that holds it, or on the node there). Returns the last spring joint (at
    the platform-side end, in the spring frame).
    """
    section, density = g.stiffness.bar_section, g.stiffness.material.density_kg_per_m3
    cuts = (0.0, *nodes, 1.0)
    parent = joint
    for k, (a, b) in enumerate(zip(cuts[:-1], cuts[1:])):
        piece = (b - a) * length
        mass = _inertia(prismatic_bar_inertia(section, piece, density), (0.0, 0.0, 0.0))
        if k == 0:  # in the bar joint's frame, the bar along -x
            model.appendBodyToJoint(parent, mass, pin.SE3(np.eye(3), np.array([-0.5 * piece, 0.0, 0.0])))
            placement = pin.SE3(_FLIP, np.array([-piece, 0.0, 0.0]))
        else:  # in the previous spring's frame, the bar along +x
            model.appendBodyToJoint(parent, mass, pin.SE3(np.eye(3), np.array([0.5 * piece, 0.0, 0.0])))
            placement = pin.SE3(np.eye(3), np.array([piece, 0.0, 0.0]))
        if a <= 0.5 < b:
            offset = (0.5 - a) * length
            mid = pin.SE3(np.eye(3), np.array([-offset, 0.0, 0.0])) if k == 0 else pin.SE3(_FLIP.T, np.array([offset, 0.0, 0.0]))
            model.addFrame(pin.Frame(f"{name}_mid", parent, mid, pin.FrameType.OP_FRAME))
        spring = f"{name}_node{k + 1}_spring" if b < 1.0 else f"{name}_spring"
        parent = add_six_dof_spring(model, parent, placement, spring)
        if b < 1.0:
            model.addFrame(pin.Frame(f"{name}_node{k + 1}", parent, pin.SE3(_FLIP.T, np.zeros(3)), pin.FrameType.OP_FRAME))
    return parent


def _leg(model: pin.Model, g: Geometry, i: int, cut: str, loops: list, nodes: tuple[float, ...], P: dict[str, pin.SE3]) -> int:
    """Add one leg (``P``: the tree's joint placements); return the joint of its platform side (after the platform revolute)."""
    leg = LEGS[i]
    density = g.stiffness.material.density_kg_per_m3
    d1, d2 = g.short_sides(i)
    l1, l2 = g.bar_lengths(i)
    actuator = model.addJoint(0, pin.JointModelPX(), P[f"{leg}_actuator"], f"{leg}_actuator")
    model.lowerPositionLimit[model.joints[actuator].idx_q] = g.rho_min
    model.upperPositionLimit[model.joints[actuator].idx_q] = g.rho_max
    carriage = model.addJoint(actuator, pin.JointModelPX(), pin.SE3.Identity(), f"{leg}_actuator_spring")
    model.appendBodyToJoint(
        carriage, _inertia(box_inertia(CARRIAGE_SIZE, density), (0.5 * CARRIAGE_SIZE[0] + 0.01, 0, 0)), pin.SE3.Identity()
    )
    proximal = model.addJoint(carriage, pin.JointModelRZ(), P[f"{leg}_carriage_revolute"], f"{leg}_carriage_revolute")
    model.addFrame(pin.Frame(f"{leg}_B", proximal, pin.SE3.Identity(), pin.FrameType.OP_FRAME))
    rigid = g.stiffness.short_side_section is None
    short = (SHORT_SIDE_THICKNESS, SHORT_SIDE_THICKNESS)
    if rigid:  # a box with the URDF's visual size
        model.appendBodyToJoint(proximal, _inertia(box_inertia((*short, d1), density), (0, 0, 0)), pin.SE3.Identity())
    ends = []
    for k, (length, pa_in, pa_out) in enumerate(((l1, "pa1", "pa2"), (l2, "pa3", "pa4")), start=1):
        # The carriage-side short side: rigid, or half-beams clamped at B (its middle), tips at the bars.
        parent, placement = _short_side_half(model, g, proximal, pin.SE3.Identity(), P[f"{leg}_{pa_in}"], f"{leg}_short1_{pa_in}_spring")
        bar = model.addJoint(parent, pin.JointModelRY(), placement, f"{leg}_{pa_in}")
        tip = _bar(model, g, bar, length, f"{leg}_bar{k}", nodes)
        end = model.addJoint(tip, pin.JointModelRY(), pin.SE3(_FLIP.T, np.zeros(3)), f"{leg}_{pa_out}")
        ends.append(end)
    # The distal short side hangs on the uncut end; the cut end carries a massless copy.
    carrier, copy = (ends[0], ends[1]) if cut == "pa4" else (ends[1], ends[0])
    down = -1.0 if cut == "pa4" else 1.0  # from the carrying end towards the other, along the distal z
    half = pin.SE3(np.eye(3), np.array([0.0, 0.0, 0.5 * down * d2]))
    carrier_pa, cut_pa = ("pa2", "pa4") if cut == "pa4" else ("pa4", "pa2")
    if rigid:
        model.appendBodyToJoint(carrier, _inertia(box_inertia((*short, d2), density), half.translation), pin.SE3.Identity())
    # Rigid, or half-beams clamped at C (its middle) whatever the cut: the tree reaches C from the
    # carrying end through a reversed spring, then the cut end through a plain one.
    middle, to_c = _short_side_half(model, g, carrier, pin.SE3.Identity(), half, f"{leg}_short2_{carrier_pa}_spring", reverse=True)
    model.addFrame(pin.Frame(f"{leg}_C", middle, to_c, pin.FrameType.OP_FRAME))
    far, to_end = _short_side_half(model, g, middle, to_c, to_c * half, f"{leg}_short2_{cut_pa}_spring")
    model.addFrame(pin.Frame(f"{leg}_{cut}_on_distal", far, to_end, pin.FrameType.OP_FRAME))
    model.addFrame(pin.Frame(f"{leg}_{cut}_on_bar", copy, pin.SE3.Identity(), pin.FrameType.OP_FRAME))
    loops.append((f"{leg}_{cut}_on_bar", f"{leg}_{cut}_on_distal"))
    T = revolute_tilt(g, i)
    side = model.addJoint(middle, pin.JointModelRZ(), to_c * pin.SE3(T, np.zeros(3)), f"{leg}_platform_revolute")
    model.addFrame(pin.Frame(f"{leg}_mount", side, pin.SE3(T.T, np.zeros(3)), pin.FrameType.OP_FRAME))
    return side


def _short_side_half(
    model: pin.Model, g: Geometry, joint: int, start: pin.SE3, end: pin.SE3, spring: str, reverse: bool = False
) -> tuple[int, pin.SE3]:
    """Half a short side, from ``start`` to ``end`` (frames in ``joint``'s frame: z along the short side, y along the revolute axes).

    Rigid short sides add nothing (the caller adds the whole side's mass) and return
    ``(joint, end)``. Beams (``stiffness.short_sides`` a section): the half is a cantilever
    clamped at ``start`` (or at ``end`` when ``reverse``), its 6-dof spring ``spring`` at the
    other end, in beam axes (x from the clamp to the tip, y along the revolute axes), with
    the compliance of :func:`short_side_stiffness`; its mass (section, length, density) sits
    on the clamp's side. A reversed spring has its six joints in the reverse order
    (``rz, ry, rx, tz, ty, tx``): their values are minus the tip deflection of the
    cantilever, the same energy. Returns the joint that carries ``end`` and ``end``'s
    placement in it.
    """
    section, density = g.stiffness.short_side_section, g.stiffness.material.density_kg_per_m3
    if section is None:
        return joint, end
    offset = start.actInv(end.translation)  # along start's z
    length = float(np.linalg.norm(offset))
    towards = 1.0 if offset[2] > 0.0 else -1.0
    centre = pin.SE3(np.eye(3), 0.5 * (start.translation + end.translation))
    mass = _inertia(prismatic_bar_inertia(section, length, density), (0.0, 0.0, 0.0))
    if not reverse:  # clamped at start, tip at end
        axes = start.rotation @ _ALONG_Z[towards]
        model.appendBodyToJoint(joint, mass, pin.SE3(axes, centre.translation))
        frame = pin.SE3(axes, end.translation)
        tip = add_six_dof_spring(model, joint, frame, spring)
        return tip, frame.inverse() * end
    axes = start.rotation @ _ALONG_Z[-towards]  # clamped at end, tip at start
    frame = pin.SE3(axes, start.translation)
    last = joint
    for k, (suffix, joint_model) in enumerate(reversed(SPRING_JOINTS)):
        last = model.addJoint(last, joint_model(), frame if k == 0 else pin.SE3.Identity(), f"{spring}_{suffix}")
    model.appendBodyToJoint(last, mass, frame.inverse() * pin.SE3(axes, centre.translation))
    return last, frame.inverse() * end


def _platform(model: pin.Model, g: Geometry, platform_on: str, side_joints: dict, loops: list) -> None:
    density = g.stiffness.material.density_kg_per_m3
    if platform_on == "free":
        joint = 0
        for name, joint_model in (("tx", pin.JointModelPX), ("ty", pin.JointModelPY), ("tz", pin.JointModelPZ)):
            joint = model.addJoint(joint, joint_model(), pin.SE3.Identity(), f"platform_{name}")
        for name, joint_model in (("rx", pin.JointModelRX), ("ry", pin.JointModelRY), ("rz", pin.JointModelRZ)):
            joint = model.addJoint(joint, joint_model(), pin.SE3.Identity(), f"platform_{name}")
        placement = pin.SE3.Identity()
        welded = LEGS
    else:
        i = LEGS.index(platform_on)
        T, F = revolute_tilt(g, i), LEG_FRAMES[i]
        joint = side_joints[platform_on]
        # Platform frame (the TCP, world-aligned at Zero) = mount * SE3(F_i, r e_i)^-1.
        placement = pin.SE3(T.T @ F.T, T.T @ np.array([-g.r, 0.0, 0.0]))
        welded = tuple(leg for leg in LEGS if leg != platform_on)
    # The box centred on the platform frame (the TCP): its centre is 0 in that frame.
    model.appendBodyToJoint(joint, _inertia(box_inertia((PLATFORM_SIZE,) * 3, density), (0.0, 0.0, 0.0)), placement)
    model.addFrame(pin.Frame("tcp", joint, placement, pin.FrameType.OP_FRAME))
    for leg in welded:
        j = LEGS.index(leg)
        mount = placement * pin.SE3(LEG_FRAMES[j], g.r * np.eye(3)[j])
        model.addFrame(pin.Frame(f"platform_mount_{leg}", joint, mount, pin.FrameType.OP_FRAME))
        loops.append((f"{leg}_mount", f"platform_mount_{leg}"))


_GUESS_JOINTS = ("actuator", "carriage_revolute", "pa1", "pa3", "pa2", "pa4", "platform_revolute")


def guess_indices(vjm: VJMModel) -> tuple[np.ndarray, np.ndarray]:
    """Velocity indices that :func:`initial_guess` sets: per leg (3 x 7, order of ``_GUESS_JOINTS``), and the free platform's (or empty)."""
    legs = np.array([[vjm.v(f"{leg}_{joint}") for joint in _GUESS_JOINTS] for leg in LEGS], dtype=int)
    platform = np.array([vjm.v(f"platform_t{axis}") for axis in "xyz"] if vjm.platform_on == "free" else [], dtype=int)
    return legs, platform


def initial_guess(vjm: VJMModel, rho: np.ndarray, indices: tuple[np.ndarray, np.ndarray] | None = None) -> np.ndarray:
    """Configuration from the PSS solution (springs at zero), on the prototype's assembly mode.

    A leg's midline direction from B_i to C_i, in its leg frame, is
    ``Rz(theta) Ry(phi) (-x)`` (:func:`~orthoglide_pin.machine.closure.leg_angles`, the rigid
    closure's warm start's too); the parallelogram then gives ``pa1 = pa3 = phi``,
    ``pa2 = pa4 = -phi`` and the platform revolute ``-theta``. ``indices``: those of
    :func:`guess_indices` (the same for every geometry of a model), to save looking them up.
    """
    legs_v, platform_v = guess_indices(vjm) if indices is None else indices
    g = vjm.geometry
    p = PSSModel.from_geometry(g).direct_kinematics(np.asarray(rho, dtype=float), check_limits=False)
    q = np.zeros(vjm.chain.model.nq)
    for i in range(3):
        theta, phi = leg_angles(p, float(rho[i]) + g.drho[i], i)
        q[legs_v[i]] = (float(rho[i]) - g.L, theta, phi, phi, -phi, -phi, -theta)  # order of _GUESS_JOINTS
    q[platform_v] = p[: platform_v.size]
    return q
