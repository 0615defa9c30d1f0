"""The dial-gauge experiment of section 3: readings from leg observations.

A *raw reading* (:class:`Crossing`) is what one gauge shows at one posture. The gauge
stands at a fixed point of the base: on the leg's midline (the line B_i C_i, halfway
between the parallelogram's bars) at the Zero posture, a fraction ``f`` of the way from
B_i to C_i (the paper: ``f = 1/2``, the leg's middle), and keeps its coordinate along
the leg's axis. Its value is the coordinate, along the measuring direction, of the point
where the midline crosses that gauge plane.

An *observation* is a signed sum of raw readings; an :class:`ExperimentDesign` is a list
of them. The paper's design (:func:`paper_design`) has twelve, each the difference
between a Max/Min posture and the Zero posture of the same gauge, named
``<direction><leg><sign>``: ``xy+`` is the x-direction reading on the Y leg at YMax.
:data:`READINGS` is the order of eq. (11).

Every raw reading carries independent gauge noise; observations sharing a raw reading
(the Zero reading of one gauge) are correlated: :meth:`ExperimentDesign.noise_covariance`
gives eq. (14) for the paper's design.

Postures are commanded as the control software does: the nominal inverse kinematics of a
commanded TCP (a posture is keyed by that TCP, a tuple in m; Zero is the origin). The
paper's postures move the TCP by a ``stroke`` along one leg's axis (:func:`stroke_tcp`);
a general protocol (:mod:`orthoglide_pin.study.protocol`) may command any TCP.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import NamedTuple

import numpy as np

from .closure import ClosureSolver
from .geometry import Geometry
from .model import OrthoglideModel
from .postures import frame_position, frame_positions
from .pss import PSSModel

#: The twelve readings of the paper in the order of eq. (11).
READINGS = ("xy+", "yx+", "xy-", "yx-", "yz+", "zy+", "yz-", "zy-", "xz+", "zx+", "xz-", "zx-")
_AXIS = {"x": 0, "y": 1, "z": 2}


class Crossing(NamedTuple):
    """One raw gauge reading.

    Attributes:
        leg: World axis of the observed leg (0, 1, 2 for X, Y, Z).
        direction: World axis the gauge measures along (not ``leg``).
        tcp: Commanded TCP of the posture, (x, y, z) [m] (the nominal machine reaches it).
        fraction: Where the gauge stands along the leg at Zero (0 at B_i, 1 at C_i).
    """

    leg: int
    direction: int
    tcp: tuple[float, float, float]
    fraction: float = 0.5


class Observation(NamedTuple):
    """A named signed sum of raw readings: ``sum(coefficient * crossing)``."""

    name: str
    terms: tuple[tuple[Crossing, float], ...]


@dataclass(frozen=True)
class ExperimentDesign:
    """A list of observations (the rows of the calibration equations)."""

    observations: tuple[Observation, ...]

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(o.name for o in self.observations)

    @cached_property
    def crossings(self) -> tuple[Crossing, ...]:
        """The distinct raw readings, in order of first use."""
        seen: dict[Crossing, None] = {}
        for o in self.observations:
            for c, _ in o.terms:
                seen.setdefault(c, None)
        return tuple(seen)

    @cached_property
    def combination(self) -> np.ndarray:
        """Matrix C (observations x raw readings): observations = C @ raw readings."""
        index = {c: k for k, c in enumerate(self.crossings)}
        C = np.zeros((len(self.observations), len(self.crossings)))
        for i, o in enumerate(self.observations):
            for c, coefficient in o.terms:
                C[i, index[c]] += coefficient
        return C

    @cached_property
    def postures(self) -> tuple[tuple[float, float, float], ...]:
        """Postures to visit, as commanded TCPs [m]; the first is Zero, :data:`ZERO`."""
        keys: dict[tuple[float, float, float], None] = {ZERO: None}
        for c in self.crossings:
            keys.setdefault(c.tcp, None)
        return tuple(keys)

    def noise_covariance(self, sigma: float = 1.0) -> np.ndarray:
        """Covariance of the observations when each raw reading has independent noise."""
        C = self.combination
        return sigma * sigma * (C @ C.T)

    def __add__(self, other: ExperimentDesign) -> ExperimentDesign:
        return ExperimentDesign(self.observations + other.observations)


#: The Zero posture's key: the commanded TCP at the origin [m].
ZERO = (0.0, 0.0, 0.0)


def stroke_tcp(leg: int, stroke: float) -> tuple[float, float, float]:
    """The posture key (commanded TCP [m]) of a TCP moved by ``stroke`` [m] along a leg's axis."""
    p = [0.0, 0.0, 0.0]
    p[leg] = float(stroke)
    return (p[0], p[1], p[2])


def posture_tcp(key: tuple[float, float, float]) -> np.ndarray:
    """Nominal TCP [m] of a posture key, as an array."""
    return np.array(key, dtype=float)


def gauge_reading(name: str, leg: int, direction: int, tcp, fraction: float = 0.5) -> Observation:
    """A gauge's reading at the posture of commanded TCP ``tcp`` [m] minus its reading at Zero."""
    key = tuple(float(v) for v in tcp)
    return Observation(name, ((Crossing(leg, direction, key, fraction), 1.0), (Crossing(leg, direction, ZERO, fraction), -1.0)))


def relative_reading(name: str, leg: int, direction: int, stroke: float, fraction: float = 0.5) -> Observation:
    """A gauge's reading at ``stroke`` minus its reading at Zero (the paper's kind)."""
    return gauge_reading(name, leg, direction, stroke_tcp(leg, stroke), fraction)


def paper_design(geometry: Geometry, fraction: float = 0.5) -> ExperimentDesign:
    """The twelve readings of eq. (11): Max and Min postures against Zero."""
    out = []
    for name in READINGS:
        leg, direction = reading_axes(name)
        stroke = geometry.rho_max if name.endswith("+") else geometry.rho_min
        out.append(relative_reading(name, leg, direction, stroke, fraction))
    return ExperimentDesign(tuple(out))


def stroke_design(geometry: Geometry, strokes, fraction: float = 0.5) -> ExperimentDesign:
    """Both gauges of every leg read at each stroke [m] (non-zero), against Zero.

    Names: ``<direction><leg>@<stroke in mm>``, e.g. ``yx@+30``.
    """
    out = []
    for stroke in strokes:
        if stroke == 0.0:
            continue
        if not geometry.rho_min <= stroke <= geometry.rho_max:
            raise ValueError(f"stroke {stroke * 1e3:g} mm outside [{geometry.rho_min * 1e3:g}, {geometry.rho_max * 1e3:g}] mm")
        for leg in range(3):
            for direction in range(3):
                if direction != leg:
                    name = f"{'xyz'[direction]}{'xyz'[leg]}@{stroke * 1e3:+g}"
                    out.append(relative_reading(name, leg, direction, float(stroke), fraction))
    return ExperimentDesign(tuple(out))


def two_gauge_design(
    geometry: Geometry, fractions: tuple[float, float] = (0.25, 0.75), legs_directions=((0, 2), (1, 2))
) -> ExperimentDesign:
    """Fig. 4a, single posture / double sensor: two gauges on one leg, same posture.

    The observation is the difference of the two gauges (absolute in the posture, not
    referred to Zero): the leg's slope times their spacing. By default the X and Y legs
    against the XY plane (z readings) at Zero, Max and Min, as the paper describes.
    Names: ``<direction><leg>|<posture>``, e.g. ``zx|XMax``.
    """
    f1, f2 = fractions
    out = []
    for leg, direction in legs_directions:
        for label, stroke in (("Zero", 0.0), ("Max", geometry.rho_max), ("Min", geometry.rho_min)):
            posture = "Zero" if stroke == 0.0 else f"{'XYZ'[leg]}{label}"
            name = f"{'xyz'[direction]}{'xyz'[leg]}|{posture}"
            key = stroke_tcp(leg, stroke)
            out.append(Observation(name, ((Crossing(leg, direction, key, f2), 1.0), (Crossing(leg, direction, key, f1), -1.0))))
    return ExperimentDesign(tuple(out))


def reading_posture(name: str) -> str:
    """The posture at which a reading of the paper is taken (``"xy+"`` -> ``"YMax"``)."""
    _check_name(name)
    return f"{name[1].upper()}{'Max' if name[2] == '+' else 'Min'}"


def reading_axes(name: str) -> tuple[int, int]:
    """(leg axis, measuring direction) of a reading of the paper, as world axis indices."""
    _check_name(name)
    return _AXIS[name[1]], _AXIS[name[0]]


def _check_name(name: str) -> None:
    if name not in READINGS:
        raise ValueError(f"unknown reading {name!r}; known: {' '.join(READINGS)}")


def midline_crossing(B: np.ndarray, C: np.ndarray, leg_axis: int, plane: float) -> np.ndarray:
    """Point where the line B -> C crosses the plane ``x[leg_axis] = plane`` [m]."""
    mu = (plane - B[leg_axis]) / (C[leg_axis] - B[leg_axis])
    return B + mu * (C - B)


#: Midline ends per posture and leg: ``{posture key: {leg axis: (B, C)}}``, or with
#: derivatives ``(B, dB, C, dC)`` (``dB``, ``dC`` of shape (3, k)).
Midlines = dict


def _crossing_values(design: ExperimentDesign, midlines: Midlines) -> np.ndarray:
    values = []
    for c in design.crossings:
        B0, C0 = midlines[ZERO][c.leg]
        gauge = B0 + c.fraction * (C0 - B0)
        B, C = midlines[c.tcp][c.leg]
        values.append(midline_crossing(B, C, c.leg, gauge[c.leg])[c.direction])
    return np.array(values)


def _crossing_jacobian(design: ExperimentDesign, midlines: Midlines) -> np.ndarray:
    rows = []
    for c in design.crossings:
        B0, dB0, C0, dC0 = midlines[ZERO][c.leg]
        B, dB, C, dC = midlines[c.tcp][c.leg]
        a, d = c.leg, c.direction
        g = B0 + c.fraction * (C0 - B0)
        dg = dB0 + c.fraction * (dC0 - dB0)
        span = C[a] - B[a]
        mu = (g[a] - B[a]) / span
        dmu = (dg[a] - dB[a] - mu * (dC[a] - dB[a])) / span
        rows.append(dB[d] + dmu * (C[d] - B[d]) + mu * (dC[d] - dB[d]))
    return np.array(rows)


def observations_from_midlines(design: ExperimentDesign, midlines: Midlines) -> np.ndarray:
    """Observation values [m] from the legs' midline ends at the design's postures."""
    return design.combination @ _crossing_values(design, midlines)


def observations_jacobian_from_midlines(design: ExperimentDesign, midlines: Midlines) -> np.ndarray:
    """Chain rule of :func:`observations_from_midlines`: ``midlines`` hold (B, dB, C, dC),
    ``dB`` and ``dC`` of shape (3, k); returns (observations x k)."""
    return design.combination @ _crossing_jacobian(design, midlines)


class GaugeExperiment(NamedTuple):
    """Simulated observations and the closures they came from.

    Attributes:
        readings: Observation values in design order [m] (the twelve readings by default).
        closure_residual_m: Largest closure residual over the postures [m].
        exact: True when every posture closed exactly.
        tcp: TCP of each posture, {posture key: position [m]}.
        configurations: The closed configuration of each posture, {posture key: q (read-only)}
            [m, rad]: what a reading Jacobian at the same geometry starts from.
    """

    readings: np.ndarray
    closure_residual_m: float
    exact: bool
    tcp: dict
    configurations: dict | None = None


def full_model_midlines(geometry: Geometry, design: ExperimentDesign, solver: ClosureSolver) -> tuple[Midlines, float, bool, dict, dict]:
    """Solve the full model at the design's postures: midline ends of every leg, the largest
    closure residual, whether all closed exactly, the TCPs and the closed configurations."""
    nominal = PSSModel.from_geometry(geometry.nominal())
    omodel = solver.omodel
    data = omodel.model.createData()
    midlines, tcp, closed, worst, exact = {}, {}, {}, 0.0, True
    for key in design.postures:
        result = solver.solve(nominal.inverse_kinematics(posture_tcp(key)))
        worst, exact = max(worst, result.residual_m), exact and result.exact
        *ends, tcp[key] = frame_positions(omodel, data, result.q, *(f"{leg}_{end}" for leg in "xyz" for end in "BC"), "tcp")
        midlines[key] = {i: (ends[2 * i], ends[2 * i + 1]) for i in range(3)}
        closed[key] = result.q
    return midlines, worst, exact, tcp, closed


def full_model_readings(geometry: Geometry, solver: ClosureSolver | None = None, design: ExperimentDesign | None = None) -> GaugeExperiment:
    """Observations (default: the twelve readings) from the full multibody model."""
    solver = solver or ClosureSolver(OrthoglideModel.from_geometry(geometry))
    design = design or paper_design(geometry)
    midlines, worst, exact, tcp, closed = full_model_midlines(geometry, design, solver)
    return GaugeExperiment(observations_from_midlines(design, midlines), worst, exact, tcp, closed)


def pss_midlines(geometry: Geometry, design: ExperimentDesign | None = None, with_jacobian: bool = False) -> Midlines:
    """Midline ends of the PSS model: carriage point ``(rho_i + drho_i) e_i`` and TCP.

    The physical midline is this link shifted by ``r e_i`` along the leg's own axis,
    which moves neither the gauge planes' crossings nor the readings. With
    ``with_jacobian``, the ends carry their derivatives w.r.t. the six parameters
    (eq. 5 for the TCP, ``d(a_i e_i)/d(drho_i) = e_i`` for the carriage point).
    """
    design = design or paper_design(geometry)
    pss = PSSModel.from_geometry(geometry)
    nominal = PSSModel.from_geometry(geometry.nominal())
    out: Midlines = {}
    for key in design.postures:
        rho = nominal.inverse_kinematics(posture_tcp(key))
        p = pss.direct_kinematics(rho)
        if with_jacobian:
            J_rho, J_L = pss.jacobians(p, rho)
            dC = np.hstack([J_rho, J_L])
        ends = {}
        for i in range(3):
            B = (rho[i] + geometry.drho[i]) * np.eye(3)[i]
            if with_jacobian:
                dB = np.zeros((3, 6))
                dB[i, i] = 1.0
                ends[i] = (B, dB, p, dC)
            else:
                ends[i] = (B, p)
        out[key] = ends
    return out


def pss_readings(geometry: Geometry, design: ExperimentDesign | None = None) -> np.ndarray:
    """Observations [m] (default: the twelve readings) from the PSS model."""
    design = design or paper_design(geometry)
    return observations_from_midlines(design, pss_midlines(geometry, design))


def pss_readings_jacobian(geometry: Geometry, design: ExperimentDesign | None = None) -> np.ndarray:
    """d(observations)/d(drho_x..z, dL_x..z) of the PSS model at ``geometry``."""
    design = design or paper_design(geometry)
    return observations_jacobian_from_midlines(design, pss_midlines(geometry, design, with_jacobian=True))


def bar_contact(gauge_point: np.ndarray, direction: np.ndarray, bar_point: np.ndarray, bar_axis: np.ndarray, radius: float) -> float:
    """Where a gauge's tip, moving along ``gauge_point + t * direction`` from large ``t``,
    first touches a cylinder of ``radius`` about the line ``bar_point + s * bar_axis``.

    Returns the largest ``t`` at which the tip's distance to the bar axis is ``radius``
    (a quadratic in ``t``). Units: those of the inputs (m).
    """
    u = bar_axis / np.linalg.norm(bar_axis)
    e = direction / np.linalg.norm(direction)
    w = gauge_point - bar_point
    eu, wu = float(e @ u), float(w @ u)
    a = 1.0 - eu * eu
    b = 2.0 * (float(w @ e) - wu * eu)
    c = float(w @ w) - wu * wu - radius * radius
    disc = b * b - 4.0 * a * c
    if a <= 0.0 or disc < 0.0:
        raise ValueError("the gauge's line misses the bar")
    return (-b + disc**0.5) / (2.0 * a)


def bar_surface_readings(geometry: Geometry, radius: float, solver: ClosureSolver | None = None) -> np.ndarray:
    """The twelve readings of gauges that touch the surface of bar 1 (radius ``radius``, m).

    A physical gauge touches a bar, not the midline: here each gauge's line passes
    through the axis of bar 1 at its middle at the Zero posture, along the measuring
    direction, and its (point) tip comes from the positive side. The reading is the
    tip's travel at the Max/Min posture relative to Zero (m), in :data:`READINGS` order.
    It differs from the midline reading mostly by ``-s^2 / 2R``, ``s`` the bar's sideways
    displacement (the other gauge's reading): the tip touches the round bar off-centre.
    """
    solver = solver or ClosureSolver(OrthoglideModel.from_geometry(geometry))
    omodel = solver.omodel
    data = omodel.model.createData()
    nominal = PSSModel.from_geometry(geometry.nominal())
    bars = {}
    for key in paper_design(geometry).postures:
        q = solver.solve(nominal.inverse_kinematics(posture_tcp(key))).q
        pin_frames = {}
        for i, leg in enumerate("xyz"):
            position = frame_position(omodel, data, q, f"{leg}_bar1_mid")
            axis = data.oMf[omodel.frame_id(f"{leg}_bar1_mid")].rotation[:, 0].copy()
            pin_frames[i] = (position, axis)
        bars[key] = pin_frames
    out = []
    for name in READINGS:
        leg, direction = reading_axes(name)
        e = np.eye(3)[direction]
        gauge, axis0 = bars[ZERO][leg]
        stroke = geometry.rho_max if name.endswith("+") else geometry.rho_min
        point, axis = bars[stroke_tcp(leg, stroke)][leg]
        out.append(bar_contact(gauge, e, point, axis, radius) - bar_contact(gauge, e, gauge, axis0, radius))
    return np.array(out)
