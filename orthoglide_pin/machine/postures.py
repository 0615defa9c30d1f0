"""The seven calibration postures of the reference (sections 2.4 and 3.1).

The control software commands the actuator values of the *nominal* geometry: Zero is
``rho = (L, L, L)``; XMax moves the TCP of the nominal machine to
``(rho_max, 0, 0)``, i.e. ``rho = (L + L sin(alpha), L cos(alpha), L cos(alpha))`` with
``alpha = asin(rho_max / L)``; XMin uses ``rho_min``; Y and Z alike. The mechanism is
then solved with the *actual* geometry, as in the experiment.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
import pinocchio as pin

from ..errors import ActuatorRangeError, ClosureError, UnreachableError
from .closure import ClosureResult, ClosureSolver
from .geometry import Geometry
from .model import OrthoglideModel
from .pss import PSSModel

#: Posture names in the order of the paper.
POSTURES = ("Zero", "XMax", "XMin", "YMax", "YMin", "ZMax", "ZMin")


def nominal_tcp(geometry: Geometry, name: str) -> np.ndarray:
    """TCP position [m] the nominal machine reaches at a named posture."""
    if name not in POSTURES:
        raise ValueError(f"unknown posture {name!r}; known: {', '.join(POSTURES)}")
    p = np.zeros(3)
    if name != "Zero":
        axis = "XYZ".index(name[0])
        p[axis] = geometry.rho_max if name.endswith("Max") else geometry.rho_min
    return p


def posture_angle(geometry: Geometry, name: str) -> float:
    """The characteristic angle alpha of a Max/Min posture [rad] (0 for Zero)."""
    if name not in POSTURES:
        raise ValueError(f"unknown posture {name!r}; known: {', '.join(POSTURES)}")
    if name == "Zero":
        return 0.0
    return math.asin((geometry.rho_max if name.endswith("Max") else geometry.rho_min) / geometry.L)


def commanded_actuators(geometry: Geometry, name: str) -> np.ndarray:
    """Actuator values [m] commanded at a posture: nominal inverse kinematics, eq. (3)."""
    return PSSModel.from_geometry(geometry.nominal()).inverse_kinematics(nominal_tcp(geometry, name))


class PostureSolution(NamedTuple):
    """A posture solved with the full model.

    Attributes:
        name: Posture name.
        rho: Commanded actuator values (x, y, z) [m].
        tcp: TCP position from the full model [m].
        closure: The closure result (q, residual, iterations).
    """

    name: str
    rho: np.ndarray
    tcp: np.ndarray
    closure: ClosureResult


def tcp_position(omodel: OrthoglideModel, data: pin.Data, q: np.ndarray) -> np.ndarray:
    """TCP position [m] at configuration ``q`` (paper coordinates)."""
    return frame_position(omodel, data, q, "tcp")


def frame_position(omodel: OrthoglideModel, data: pin.Data, q: np.ndarray, frame: str) -> np.ndarray:
    """World position [m] of a named frame at ``q``."""
    return frame_positions(omodel, data, q, frame)[0]


def frame_positions(omodel: OrthoglideModel, data: pin.Data, q: np.ndarray, *frames: str) -> list[np.ndarray]:
    """World positions [m] of named frames at ``q`` (one forward kinematics for all)."""
    pin.forwardKinematics(omodel.model, data, q)
    return [pin.updateFramePlacement(omodel.model, data, omodel.frame_id(f)).translation.copy() for f in frames]


def solve_postures(
    geometry: Geometry,
    names: tuple[str, ...] = POSTURES,
    solver: ClosureSolver | None = None,
    strict: bool = False,
) -> list[PostureSolution]:
    """Solve the full model at each posture (commanded by the nominal geometry).

    Raises:
        ActuatorRangeError, UnreachableError, ClosureError: naming the posture.
    """
    solver = solver or ClosureSolver(OrthoglideModel.from_geometry(geometry))
    data = solver.omodel.model.createData()
    out = []
    for name in names:
        try:
            rho = commanded_actuators(geometry, name)
            result = solver.solve(rho, strict=strict)
        except (ActuatorRangeError, UnreachableError, ClosureError) as exc:
            exc.args = (f"posture {name}: {exc}", *exc.args[1:])  # the same error, named
            raise
        out.append(PostureSolution(name, rho, tcp_position(solver.omodel, data, result.q), result))
    return out
