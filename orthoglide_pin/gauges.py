"""The dial-gauge experiment of section 3: twelve readings from leg observations.

For each leg two gauges stand at the middle of the leg at the Zero posture and measure
along the two world directions orthogonal to that leg. A gauge keeps its coordinate
along the leg's axis: the reading is where the leg's midline (the line B_i C_i,
halfway between the parallelogram's bars) crosses the gauge's plane
``x_i = g_i`` (``g`` the midline's midpoint at Zero), taken along the measuring
direction. Readings are differences with the Zero posture.

Names are ``<direction><leg><sign>``: ``xy+`` is the x-direction reading on the Y leg
at YMax. :data:`READINGS` is the order of eq. (11).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .closure import ClosureSolver
from .geometry import Geometry
from .model import OrthoglideModel
from .postures import POSTURES, commanded_actuators, frame_position, solve_postures
from .pss import PSSModel

#: The twelve readings in the order of eq. (11).
READINGS = ("xy+", "yx+", "xy-", "yx-", "yz+", "zy+", "yz-", "zy-", "xz+", "zx+", "xz-", "zx-")
_AXIS = {"x": 0, "y": 1, "z": 2}


def reading_posture(name: str) -> str:
    """The posture at which a reading is taken (``"xy+"`` -> ``"YMax"``)."""
    _check_name(name)
    return f"{name[1].upper()}{'Max' if name[2] == '+' else 'Min'}"


def reading_axes(name: str) -> tuple[int, int]:
    """(leg axis, measuring direction) of a reading, as world axis indices."""
    _check_name(name)
    return _AXIS[name[1]], _AXIS[name[0]]


def _check_name(name: str) -> None:
    if name not in READINGS:
        raise ValueError(f"unknown reading {name!r}; known: {' '.join(READINGS)}")


def midline_crossing(B: np.ndarray, C: np.ndarray, leg_axis: int, plane: float) -> np.ndarray:
    """Point where the line B -> C crosses the plane ``x[leg_axis] = plane`` [m]."""
    mu = (plane - B[leg_axis]) / (C[leg_axis] - B[leg_axis])
    return B + mu * (C - B)


def readings_from_midlines(midlines: dict[str, tuple[np.ndarray, np.ndarray]]) -> np.ndarray:
    """Twelve readings [m] from the legs' midline ends.

    Args:
        midlines: ``{"<posture>:<leg>": (B, C)}`` for the Zero posture and each leg's
            Max and Min posture, e.g. ``"XMax:x"``.
    """
    out = np.empty(len(READINGS))
    for k, name in enumerate(READINGS):
        leg_axis, direction = reading_axes(name)
        leg = "xyz"[leg_axis]
        B0, C0 = midlines[f"Zero:{leg}"]
        gauge = 0.5 * (B0 + C0)
        B, C = midlines[f"{reading_posture(name)}:{leg}"]
        out[k] = midline_crossing(B, C, leg_axis, gauge[leg_axis])[direction] - gauge[direction]
    return out


def readings_jacobian_from_midlines(
    midlines: dict[str, tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]],
) -> np.ndarray:
    """Chain rule of :func:`readings_from_midlines` (12 x k).

    Args:
        midlines: ``{"<posture>:<leg>": (B, dB, C, dC)}``, ``dB`` and ``dC`` of shape
            (3, k): the derivatives of the midline ends w.r.t. k parameters.
    """
    rows = []
    for name in READINGS:
        leg_axis, direction = reading_axes(name)
        leg = "xyz"[leg_axis]
        B0, dB0, C0, dC0 = midlines[f"Zero:{leg}"]
        B, dB, C, dC = midlines[f"{reading_posture(name)}:{leg}"]
        g, dg = 0.5 * (B0 + C0), 0.5 * (dB0 + dC0)
        span = C[leg_axis] - B[leg_axis]
        mu = (g[leg_axis] - B[leg_axis]) / span
        dmu = (dg[leg_axis] - dB[leg_axis] - mu * (dC[leg_axis] - dB[leg_axis])) / span
        rows.append(dB[direction] + dmu * (C[direction] - B[direction]) + mu * (dC[direction] - dB[direction]) - dg[direction])
    return np.array(rows)


class GaugeExperiment(NamedTuple):
    """Simulated readings and the postures they came from.

    Attributes:
        readings: The twelve readings in :data:`READINGS` order [m].
        closure_residual_m: Largest closure residual over the seven postures [m].
        exact: True when every posture closed exactly.
    """

    readings: np.ndarray
    closure_residual_m: float
    exact: bool


def full_model_readings(geometry: Geometry, solver: ClosureSolver | None = None) -> GaugeExperiment:
    """The twelve readings from the full multibody model of ``geometry``."""
    solver = solver or ClosureSolver(OrthoglideModel.from_geometry(geometry))
    omodel = solver.omodel
    data = omodel.model.createData()
    midlines = {}
    worst, exact = 0.0, True
    for sol in solve_postures(geometry, solver=solver):
        worst = max(worst, sol.closure.residual_m)
        exact = exact and sol.closure.exact
        for leg in "xyz":
            midlines[f"{sol.name}:{leg}"] = (
                frame_position(omodel, data, sol.closure.q, f"{leg}_B"),
                frame_position(omodel, data, sol.closure.q, f"{leg}_C"),
            )
    return GaugeExperiment(readings_from_midlines(midlines), worst, exact)


def pss_midlines(geometry: Geometry) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Midline ends of the PSS model: carriage point ``(rho_i + drho_i) e_i`` and TCP.

    The physical midline is this link shifted by ``r e_i`` along the leg's own axis,
    which moves neither the gauge readings nor the crossing points' other coordinates.
    """
    pss = PSSModel.from_geometry(geometry)
    out = {}
    for posture in POSTURES:
        rho = commanded_actuators(geometry, posture)
        p = pss.direct_kinematics(rho)
        for i, leg in enumerate("xyz"):
            out[f"{posture}:{leg}"] = ((rho[i] + geometry.drho[i]) * np.eye(3)[i], p)
    return out


def pss_readings(geometry: Geometry) -> np.ndarray:
    """The twelve readings [m] from the PSS model (six parameters only)."""
    return readings_from_midlines(pss_midlines(geometry))


def pss_readings_jacobian(geometry: Geometry) -> np.ndarray:
    """d(readings)/d(drho_x..z, dL_x..z) of the PSS model at ``geometry`` (12 x 6), by
    eq. (5) for the TCP and ``d(a_i e_i) / d(drho_i) = e_i`` for the carriage point."""
    pss = PSSModel.from_geometry(geometry)
    mid = {}
    for posture in POSTURES:
        rho = commanded_actuators(geometry, posture)
        p = pss.direct_kinematics(rho)
        J_rho, J_L = pss.jacobians(p, rho)
        dC = np.hstack([J_rho, J_L])
        for i, leg in enumerate("xyz"):
            dB = np.zeros((3, 6))
            dB[i, i] = 1.0
            mid[f"{posture}:{leg}"] = ((rho[i] + geometry.drho[i]) * np.eye(3)[i], dB, p, dC)
    return readings_jacobian_from_midlines(mid)
