"""Can a real dial gauge take a reading? Travel, contact and reachability on the nominal machine.

A gauge stands at a fixed point of the base: on the observed leg's midline at the Zero
posture, a fraction ``f`` of the way from the carriage point B to the platform point C, and
keeps its coordinate along the leg's axis (the gauge plane). At another posture the leg's
midline crosses that plane at a point displaced from the gauge's zero position:

* along the gauge's axis: the nominal reading itself, which must stay within the gauge's
  travel, ``|reading| <= gauge_range``;
* across it (the third axis, normal to both the leg's axis and the gauge's): the tip slides
  sideways on the bar and must stay on it, ``|across| <= contact_margin``;
* along the bar: the contact point must stay on the bar, at least ``end_clearance`` from
  either end (the revolute joints at B and C).

The posture must be reachable by the nominal machine with actuator values inside the
limits, and not singular. Everything is computed with the nominal machine (the paper's
simplified model, exact for the nominal geometry): with B = rho_i e_i and C = p the TCP,
the gauge plane is ``x_i = (1 - f) L`` and the crossing is ``B + mu (C - B)`` with
``mu = ((1 - f) L - rho_i) / (p_i - rho_i)``; the contact lies ``mu L`` from B.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from ..errors import OrthoglideError
from ..machine.geometry import Geometry
from ..machine.pss import SINGULARITY_TOLERANCE, PSSModel

if TYPE_CHECKING:  # pragma: no cover
    from .protocol import ProtocolReading

AXES = "xyz"


class InfeasibleReadingError(OrthoglideError, ValueError):
    """A reading that a dial gauge cannot take (travel, contact, reachability)."""


@dataclass(frozen=True)
class GaugeLimits:
    """What a dial gauge can measure (SI).

    Attributes:
        gauge_range: Largest |nominal reading| the gauge's travel allows [m] (default 5 mm).
        contact_margin: Largest sideways slide of the tip on the bar [m] (default 3 mm).
        end_clearance: Smallest distance from the contact point to either end of the bar
            (the joints at B and C) [m] (default 20 mm).
    """

    gauge_range: float = 5e-3
    contact_margin: float = 3e-3
    end_clearance: float = 20e-3

    def __post_init__(self) -> None:
        for name in ("gauge_range", "contact_margin"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value <= 0:
                raise OrthoglideError(f"{name.replace('_', ' ')} must be a positive number of mm, got {_mm_text(value)}")
        value = self.end_clearance
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value < 0:
            raise OrthoglideError(f"end clearance must be a non-negative number of mm, got {_mm_text(value)}")

    def to_mm(self) -> dict[str, float]:
        return {
            "gauge_range_mm": self.gauge_range * 1e3,
            "contact_margin_mm": self.contact_margin * 1e3,
            "end_clearance_mm": self.end_clearance * 1e3,
        }


class GaugeDisplacement(NamedTuple):
    """Where the observed leg crosses the gauge plane, relative to the gauge's zero (arrays, m).

    Attributes:
        along: Displacement along the gauge's axis: the nominal reading [m].
        across: Displacement across it (normal to the leg's and the gauge's axes) [m].
        from_carriage: Distance along the bar from B to the contact point [m] (negative: before B).
        from_platform: Distance along the bar from the contact point to C [m].
    """

    along: np.ndarray
    across: np.ndarray
    from_carriage: np.ndarray
    from_platform: np.ndarray


def nominal_displacements(geometry: Geometry, legs, fractions, directions, tcps) -> GaugeDisplacement:
    """Displacements at the gauges of many readings on the nominal machine (vectorised).

    Args:
        geometry: Only its nominal part is used (L and the limits).
        legs, fractions, directions: Arrays (n,) of leg axes, gauge fractions, gauge axes.
        tcps: Commanded TCPs (n, 3) [m]; they must be reachable (see :func:`posture_problem`).
    """
    nominal = PSSModel.from_geometry(geometry.nominal())
    legs, directions = np.asarray(legs, dtype=int), np.asarray(directions, dtype=int)
    fractions, tcps = np.asarray(fractions, dtype=float), np.atleast_2d(np.asarray(tcps, dtype=float))
    rows = np.arange(len(legs))
    rho = nominal.inverse_kinematics(tcps, check_limits=False)
    carriage = rho[rows, legs]
    plane = (1.0 - fractions) * geometry.L
    mu = (plane - carriage) / (tcps[rows, legs] - carriage)
    crossing = mu[:, None] * tcps  # B lies on the leg's axis: its other coordinates are zero
    across_axis = 3 - legs - directions
    length = geometry.L
    return GaugeDisplacement(crossing[rows, directions], crossing[rows, across_axis], mu * length, (1.0 - mu) * length)


def posture_problem(geometry: Geometry | PSSModel, tcp) -> str | None:
    """Why the nominal machine (of a geometry, or given as its PSS model) cannot take the
    posture of commanded TCP ``tcp`` [m] within the actuator limits, or None."""
    nominal = geometry if isinstance(geometry, PSSModel) else PSSModel.from_geometry(geometry.nominal())
    p = np.asarray(tcp, dtype=float)
    try:
        rho = nominal.inverse_kinematics(p)
        nominal.jacobians(p, rho)
    except OrthoglideError as exc:
        return str(exc)
    return None


def reachable_postures(nominal: PSSModel, tcps) -> np.ndarray:
    """Which commanded TCPs ``tcps`` [m] (n x 3) the machine ``nominal`` takes within its
    actuator limits and away from singularities: :func:`posture_problem` ``is None`` for
    each row, in one vectorised pass (the same tests: eq. (3) reaches, the actuator values
    lie within the limits, the eq. (5) matrix is regular).

    Returns:
        Booleans (n,).
    """
    p = np.atleast_2d(np.asarray(tcps, dtype=float))
    ok = np.all(np.isfinite(p), axis=1)
    p = np.where(ok[:, None], p, 0.0)
    radicand = np.square(nominal.leg_lengths) - (np.sum(p * p, axis=-1, keepdims=True) - p * p)
    ok &= np.all(radicand >= 0.0, axis=1)
    rho = nominal.inverse_kinematics(np.where(ok[:, None], p, 0.0), check_limits=False)
    lo, hi = nominal.L + nominal.rho_min - 1e-12, nominal.L + nominal.rho_max + 1e-12
    ok &= np.all((rho >= lo) & (rho <= hi), axis=1)
    M = np.repeat(p[:, None, :], 3, axis=1)
    M[:, range(3), range(3)] = p - (rho + np.asarray(nominal.drho))
    ok &= np.abs(np.linalg.det(M)) >= SINGULARITY_TOLERANCE * nominal.L**3
    return ok


def reading_problems(geometry: Geometry, reading: ProtocolReading, limits: GaugeLimits) -> list[str]:
    """Each constraint a reading breaks, as text naming the displacement and the limit."""
    problem = posture_problem(geometry, reading.tcp)
    if problem is not None:
        return [f"posture not reachable by the nominal machine within the actuator limits: {problem}"]
    d = nominal_displacements(geometry, [reading.leg], [reading.fraction], [reading.direction], [reading.tcp])
    along, across = float(d.along[0]), float(d.across[0])
    ends = min(float(d.from_carriage[0]), float(d.from_platform[0]))
    out = []
    if abs(along) > limits.gauge_range:
        out.append(f"nominal reading {along * 1e3:+.3f} mm exceeds the gauge range {limits.gauge_range * 1e3:g} mm")
    if abs(across) > limits.contact_margin:
        out.append(
            f"the bar slides {across * 1e3:+.3f} mm sideways ({AXES[3 - reading.leg - reading.direction]}) under the tip, "
            f"beyond the contact margin {limits.contact_margin * 1e3:g} mm"
        )
    if ends < limits.end_clearance:
        clearance = limits.end_clearance * 1e3
        out.append(f"the contact point lies {ends * 1e3:.1f} mm from an end of the bar, less than the end clearance {clearance:g} mm")
    return out


def check_protocol_feasible(geometry: Geometry, readings, limits: GaugeLimits, source: str = "protocol") -> None:
    """Raise :class:`InfeasibleReadingError` at the first reading a gauge within ``limits`` cannot take."""
    for reading in readings:
        problems = reading_problems(geometry, reading, limits)
        if problems:
            raise InfeasibleReadingError(f"{source}: {reading.describe()} is infeasible: {'; '.join(problems)}")


def _mm_text(value) -> str:
    return f"{value * 1e3:g}" if isinstance(value, (int, float)) and not isinstance(value, bool) else repr(value)
