"""How much a dial gauge's own force biases its readings (elastostatic model).

A dial gauge presses its tip on the leg with its spring, about 1 N. The leg yields: the
touched point moves away from the gauge by ``c F``, ``c`` the compliance of the mechanism
at that point along the measuring direction. An observation of the paper is the
difference of two raw readings of the same gauge (a Max/Min posture minus Zero), so only
the change of ``c`` between the two contact points counts.

The gauge stays where it stood at Zero (at the middle of the leg, see
:mod:`orthoglide_pin.machine.gauges`); at the Max/Min posture of its leg the leg has slid
along its axis by the stroke ``s`` (it stays parallel to it there), so the gauge touches
the bar at the fraction ``1/2 + s / L`` of its length from the carriage-side end. The VJM
model gets a spring and a frame at those points of every bar (``bar_nodes``), so the
bar's own bending under the point force is that of beam theory.
"""

from __future__ import annotations

import weakref
from typing import NamedTuple

import numpy as np

from ..machine.elastostatics import ElastostaticModel
from ..machine.gauges import READINGS
from ..machine.geometry import PROTOTYPE, Geometry
from ..machine.machine import Machine
from ..machine.postures import commanded_actuators

_AXIS = {"x": 0, "y": 1, "z": 2}


class GaugeForceBias(NamedTuple):
    """The gauge-force effect on one observation of the paper (SI).

    Attributes:
        reading: Name, e.g. ``xy+`` (x-direction reading on the Y leg at YMax).
        posture: The Max/Min posture of the observation.
        yield_at_zero_m: How far the touched point yields at Zero, per bar [m].
        yield_at_posture_m: The same at the posture [m].
        bias_m: Posture minus Zero, per bar: the bias of the observation [m].
    """

    reading: str
    posture: str
    yield_at_zero_m: tuple[float, float]
    yield_at_posture_m: tuple[float, float]
    bias_m: tuple[float, float]


def contact_fractions(geometry: Geometry) -> dict[str, float]:
    """Where a gauge set at Zero touches its leg's bars: ``Zero``, ``Max``, ``Min`` -> fraction from the carriage side."""
    return {"Zero": 0.5, "Max": 0.5 + geometry.rho_max / geometry.L, "Min": 0.5 + geometry.rho_min / geometry.L}


def contact_nodes(geometry: Geometry) -> tuple[float, ...]:
    """The distinct contact fractions of :func:`contact_fractions`, increasing: the bar nodes of a gauge model."""
    return tuple(sorted(set(contact_fractions(geometry).values())))


#: Per machine, its VJM model with bar nodes at the gauges' contact points.
_NODE_MODELS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def gauge_node_model(machine: Machine) -> ElastostaticModel:
    """A machine's VJM model with bar nodes where its gauges touch, moved in place to its geometry.

    Kept with the machine: built on first use, then moved (no build) on each call; built
    again only when the contact points move (another ``L`` or actuator limits). The bar
    nodes add spring joints, so it is a model of its own beside :attr:`Machine.elastostatics`.
    """
    geometry = machine.geometry
    nodes = contact_nodes(geometry)
    model = _NODE_MODELS.get(machine)
    if model is None or model.vjm.bar_nodes != nodes:
        model = _NODE_MODELS[machine] = ElastostaticModel(geometry, bar_nodes=nodes)
    else:
        model.set_geometry(geometry)
    return model


def gauge_force_bias(geometry: Geometry = PROTOTYPE, force_N: float = 1.0, machine: Machine | None = None) -> list[GaugeForceBias]:
    """The gauge-force bias of each of the paper's twelve observations, for a gauge force ``force_N``.

    ``machine``: a machine to move (in place) to ``geometry`` whose gauge node model
    (:func:`gauge_node_model`) to use; default: a model built here.
    """
    fractions = contact_fractions(geometry)
    nodes = contact_nodes(geometry)
    node_of = {key: nodes.index(value) + 1 for key, value in fractions.items()}
    if machine is None:
        model = ElastostaticModel(geometry, bar_nodes=nodes)
    else:
        machine.set_geometry(geometry)
        model = gauge_node_model(machine)
    rows, wanted = [], {"Zero": {}}  # per posture, the frames whose compliance it needs (ordered, no repeats)
    for name in READINGS:
        direction, leg, sign = _AXIS[name[0]], name[1], name[2]
        where = "Max" if sign == "+" else "Min"
        posture = f"{leg.upper()}{where}"
        at_zero, there = (tuple(f"{leg}_bar{k}_node{node_of[w]}" for k in (1, 2)) for w in ("Zero", where))
        rows.append((name, posture, direction, at_zero, there))
        wanted["Zero"].update(dict.fromkeys(at_zero))
        wanted.setdefault(posture, {}).update(dict.fromkeys(there))
    compliance = {}
    for posture, frames in wanted.items():
        q = np.asarray(model.solve(commanded_actuators(geometry, posture), posture=posture).q)
        # one KKT solve per posture for all its frames (a frame at a time: 48 solves of the 168-dof model)
        compliance.update(((posture, f), C) for f, C in zip(frames, model.solver.compliances(q, tuple(frames))))

    def yielding(posture: str, frames: tuple[str, ...], direction: int) -> tuple[float, float]:
        return tuple(float(compliance[posture, f][direction, direction]) * force_N for f in frames)  # type: ignore[return-value]

    out = []
    for name, posture, direction, at_zero, there in rows:
        zero, moved = yielding("Zero", at_zero, direction), yielding(posture, there, direction)
        out.append(GaugeForceBias(name, posture, zero, moved, (moved[0] - zero[0], moved[1] - zero[1])))
    return out


def reading_bias(geometry: Geometry = PROTOTYPE, force_N: float = 1.0, machine: Machine | None = None) -> np.ndarray:
    """The bias [m] of the paper's twelve readings (``READINGS`` order) for a gauge force ``force_N``.

    Each gauge's tip touches bar 1 of its leg and pushes along the gauge's +axis (the
    world axis the reading measures), so the touched point moves along +axis by its
    compliance times the force, and the reading (posture minus Zero) by
    :attr:`GaugeForceBias.bias_m` of bar 1.
    """
    return np.array([row.bias_m[0] for row in gauge_force_bias(geometry, force_N, machine)])
