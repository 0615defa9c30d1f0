"""Experiment design: choose the dial-gauge readings that calibrate best, among feasible ones.

Candidates (:func:`candidate_readings`): postures on a grid of the actuator box (``grid``
values per actuator between the limits, commanded as the nominal machine's TCP there) and the
paper's six Max/Min postures; gauges at :data:`FRACTIONS` of each leg; both directions
across each leg. Only readings that a gauge within :class:`~.feasibility.GaugeLimits` can take
on the nominal machine are kept.

Each candidate's row of the exact full-model reading Jacobian (mm per mm or per deg,
:class:`~.sensitivity.ReadingSensitivity`, at the nominal geometry) gives, for a chosen set
of readings, the covariance of the parameters that ``calibrate`` estimates (least squares,
eq. 12 with the protocol's correlated noise ``sigma^2 (I + S)``, S = shared zero readings):

.. math:: V = (J^T J)^{-1} J^T E J (J^T J)^{-1} .

Criteria, all minimised:

* ``params``: the largest std of the parameters, ``max_k sqrt(V_kk)``;
* ``tcp``: the largest std of the TCP the identified parameters predict over the workspace
  (the actuator-box grid of :data:`WORKSPACE_GRID` values per actuator),
  ``max_w sqrt(trace(J_w V J_w^T))`` with ``J_w = dTCP/dtheta`` at fixed actuators;
* ``d-optimal``: ``log det V`` (the volume of the confidence ellipsoid).

Algorithm (deterministic for a seed): a greedy start (add the reading that most improves the
criterion; while fewer readings than parameters, the regularised D-criterion
``log det(J^T J + eps I)``), then Fedorov exchange: sweep over the chosen readings, replace
each by the candidate that improves the criterion most, until a whole sweep improves nothing
(it stops once every position has been tried since the last swap: the same answer).
The same exchange runs from ``restarts`` random starts drawn with ``seed``; the best wins.
Each replacement is evaluated for all candidates at once (batched numpy, one rank-two
update per candidate, candidates along the last axis); for ``tcp`` a lower bound at a few
workspace points rules most candidates out before their traces are computed in full.
"""

from __future__ import annotations

import itertools
import math
import time
from typing import NamedTuple

import numpy as np

from ..errors import OrthoglideError
from ..machine.geometry import SIX_PARAMETERS, Geometry, parameter_unit
from ..machine.pss import PSSModel
from .covariance import check_sigma
from .feasibility import GaugeLimits, nominal_displacements, reachable_postures
from .identifiability import Identifiability, analyse, describe_direction, scale_to_boundary_units
from .parameter_sets import resolve_parameters
from .protocol import AXES, Protocol, ProtocolReading, reference_protocol
from .sensitivity import ReadingSensitivity

#: Gauge positions along the leg offered to the design (fractions of B -> C at Zero).
FRACTIONS = (0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9)
#: Actuator values per axis of the candidate posture grid.
CANDIDATE_GRID = 9
#: Actuator values per axis of the workspace grid of the ``tcp`` criterion.
WORKSPACE_GRID = 5
CRITERIA = ("params", "tcp", "d-optimal")
#: Relative smallest eigenvalue of J^T J below which a design counts as not identifying.
SINGULAR = 1e-12
#: A std above this (mm or deg) says a parameter is out of practical reach of the protocol.
PRACTICAL_STD = 1.0
_MAX_SWEEPS = 200


class DesignError(OrthoglideError, ValueError):
    """A design request that cannot be met (too few or too many readings, unidentifiable set)."""


def expand_parameters(spec: str) -> tuple[str, ...]:
    """Parameter names of a ``--params`` specification (:mod:`.parameter_sets`), e.g. ``six+tilts``."""
    return resolve_parameters(spec)


class CandidateSet(NamedTuple):
    """Feasible readings with their Jacobian rows.

    Attributes:
        readings: The candidate readings.
        jacobian: Reading Jacobian (n x k), mm per mm or per deg, at the nominal geometry.
        gauges: Gauge index of each reading (equal when two readings share a gauge).
        along_m: Nominal reading of each candidate [m].
        across_m: Sideways slide of the bar under the tip [m].
        postures: Postures tried (reachable ones), for the record.
        considered: Readings tried before the feasibility filter.
    """

    readings: tuple[ProtocolReading, ...]
    jacobian: np.ndarray
    gauges: np.ndarray
    along_m: np.ndarray
    across_m: np.ndarray
    postures: int
    considered: int


def candidate_postures(geometry: Geometry, grid: int = CANDIDATE_GRID) -> np.ndarray:
    """Commanded TCPs [m] (n x 3): the actuator-box grid and the paper's Max/Min postures.

    Unreachable or singular postures and the Zero posture are left out.
    """
    if not isinstance(grid, int) or grid < 2:
        raise DesignError(f"the candidate grid needs at least 2 values per actuator, got {grid!r}")
    nominal = PSSModel.from_geometry(geometry.nominal())
    axis = geometry.L + np.linspace(geometry.rho_min, geometry.rho_max, grid)
    rho = np.array(list(itertools.product(axis, axis, axis)))
    tcps = [nominal.direct_kinematics(rho[nominal.assembles(rho)])]  # where there is no assembly: not a candidate
    for leg in range(3):
        for stroke in (geometry.rho_max, geometry.rho_min):
            p = np.zeros((1, 3))
            p[0, leg] = stroke
            tcps.append(p)
    points = np.concatenate(tcps)
    out = points[(np.linalg.norm(points, axis=1) > 1e-9) & reachable_postures(nominal, points)]
    return np.unique(np.round(np.array(out), 12), axis=0)


def candidate_readings(
    geometry: Geometry,
    limits: GaugeLimits,
    grid: int = CANDIDATE_GRID,
    fractions: tuple[float, ...] = FRACTIONS,
) -> tuple[list[ProtocolReading], np.ndarray, np.ndarray, int, int]:
    """Feasible readings over the candidate postures, gauge fractions and directions.

    Returns (readings, nominal readings [m], sideways slides [m], postures, readings tried).
    """
    tcps = candidate_postures(geometry, grid)
    combos = [(leg, f, d) for leg in range(3) for f in fractions for d in range(3) if d != leg]
    legs = np.repeat([c[0] for c in combos], len(tcps))
    fracs = np.repeat([c[1] for c in combos], len(tcps))
    dirs = np.repeat([c[2] for c in combos], len(tcps))
    points = np.tile(tcps, (len(combos), 1))
    d = nominal_displacements(geometry, legs, fracs, dirs, points)
    ok = (np.abs(d.along) <= limits.gauge_range) & (np.abs(d.across) <= limits.contact_margin)
    ok &= np.minimum(d.from_carriage, d.from_platform) >= limits.end_clearance
    # Python numbers first (tolist: the same values), not one numpy scalar at a time: 1074 readings of 39636 tried
    keep = np.flatnonzero(ok)
    rows = zip(keep.tolist(), legs[keep].tolist(), fracs[keep].tolist(), dirs[keep].tolist(), points[keep].tolist())
    readings = [ProtocolReading(f"c{k}", leg, frac, d, tuple(tcp)) for k, leg, frac, d, tcp in rows]
    return readings, d.along[ok], d.across[ok], len(tcps), len(legs)


def build_candidates(
    sensitivity: ReadingSensitivity,
    names: tuple[str, ...],
    limits: GaugeLimits,
    grid: int = CANDIDATE_GRID,
    fractions: tuple[float, ...] = FRACTIONS,
    readings: tuple[ProtocolReading, ...] | None = None,
) -> CandidateSet:
    """Candidates with their exact Jacobian rows; ``readings`` replaces the generated set."""
    geometry = sensitivity.geometry
    if readings is None:
        found, along, across, postures, considered = candidate_readings(geometry, limits, grid, fractions)
    else:
        found = list(readings)
        d = nominal_displacements(
            geometry, [r.leg for r in found], [r.fraction for r in found], [r.direction for r in found], [r.tcp for r in found]
        )
        along, across, postures, considered = d.along, d.across, len({r.tcp for r in found}), len(found)
    if not found:
        raise DesignError(f"no feasible reading under the constraints {limits.to_mm()} (mm)")
    design = Protocol(tuple(found)).design
    # F-ordered: its transpose (k x m), which the exchange works with, is a contiguous view.
    J = np.asfortranarray(scale_to_boundary_units(sensitivity.jacobian(names, design), names))
    index: dict[tuple, int] = {}
    gauges = np.array([index.setdefault(r.gauge, len(index)) for r in found])
    return CandidateSet(tuple(found), J, gauges, np.asarray(along), np.asarray(across), postures, considered)


def workspace_tcp_jacobians(sensitivity: ReadingSensitivity, names: tuple[str, ...], grid: int = WORKSPACE_GRID) -> np.ndarray:
    """dTCP/dtheta (w x 3 x k), mm per mm or per deg, on the actuator-box grid of the nominal machine."""
    geometry = sensitivity.geometry
    axis = geometry.L + np.linspace(geometry.rho_min, geometry.rho_max, grid)
    out = [scale_to_boundary_units(sensitivity.tcp_jacobian(names, np.array(rho)), names) for rho in itertools.product(axis, axis, axis)]
    return np.array(out)


class Criterion:
    """Batched evaluation of a design criterion (smaller is better; inf: not identifying).

    Args:
        kind: ``params``, ``tcp`` or ``d-optimal``.
        sigma_mm: Gauge noise std [mm].
        tcp_jacobians: (w x 3 x k) TCP Jacobians of the workspace (for ``tcp``).
    """

    def __init__(self, kind: str, sigma_mm: float, tcp_jacobians: np.ndarray | None = None) -> None:
        if kind not in CRITERIA:
            raise DesignError(f"unknown criterion {kind!r}; known: {', '.join(CRITERIA)}")
        self.kind = kind
        self.sigma = sigma_mm
        self.tcp_metric = None if tcp_jacobians is None else np.einsum("wai,waj->wij", tcp_jacobians, tcp_jacobians)
        if self.tcp_metric is not None:  # the metrics as rows (w x k*k): one matrix product gives every trace
            self._metric_rows = np.ascontiguousarray(self.tcp_metric.reshape(len(self.tcp_metric), -1))
            self._tcp_rows = np.ascontiguousarray(tcp_jacobians.reshape(-1, tcp_jacobians.shape[-1]))  # (3w x k)
        # Workspace points where the winner's TCP std was largest in recent calls of
        # best_of_updates: where to bound the others first. Only a hint: any set gives the same answer.
        self._hot: list[int] = []

    def covariances(self, J: np.ndarray, gauges: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Least-squares covariances (b x k x k) of designs J (b x n x k) and which are regular (b,)."""
        A = np.einsum("bni,bnj->bij", J, J)
        eig = np.linalg.eigvalsh(A)
        regular = eig[:, 0] > SINGULAR * np.maximum(eig[:, -1], 1e-300)
        A[~regular] += np.eye(A.shape[-1])  # placeholder: keeps solve defined, result discarded
        P = np.linalg.solve(A, np.transpose(J, (0, 2, 1)))  # b x k x n
        shared = (gauges[:, :, None] == gauges[:, None, :]).astype(float)
        E = self.sigma**2 * (np.eye(J.shape[1]) + shared)
        return P @ E @ np.transpose(P, (0, 2, 1)), regular

    def __call__(self, J: np.ndarray, gauges: np.ndarray) -> np.ndarray:
        return self.value_of(*self.covariances(J, gauges))

    def value_of(self, V: np.ndarray, regular: np.ndarray) -> np.ndarray:
        """The criterion of covariances V (b x k x k); inf where not ``regular``."""
        if self.kind == "params":
            value = np.sqrt(np.max(np.diagonal(V, axis1=1, axis2=2), axis=1))
        elif self.kind == "tcp":
            value = np.sqrt(np.max(np.einsum("bij,wij->bw", V, self.tcp_metric), axis=1))
        else:
            sign, logdet = np.linalg.slogdet(V)
            value = np.where(sign > 0, logdet, np.inf)
        return np.where(regular, value, np.inf)

    def value_of_updates(self, V0: np.ndarray, u: np.ndarray, f: np.ndarray, alpha: np.ndarray) -> np.ndarray:
        """The criterion of ``sigma^2 (V0 + alpha_c u_c u_c^T + u_c f_c^T + f_c u_c^T)`` for each column c.

        Args:
            V0: The common part (k x k), symmetric.
            u, f: Update vectors, one per column (k x m): candidates run along the last axis,
                so that every elementwise pass and every reduction over k is a pass over
                contiguous rows of m values.
            alpha: Update weights (m,).

        Returns:
            The criterion of each of the m covariances (m,), without forming them for
            ``params`` (their diagonals) and ``tcp`` (traces against the workspace metric).
        """
        s2 = self.sigma**2
        if self.kind == "d-optimal":
            uc, fc = u.T[:, :, None], f.T[:, :, None]  # m x k x 1
            ut, ft = np.transpose(uc, (0, 2, 1)), np.transpose(fc, (0, 2, 1))
            V = V0[None] + alpha[:, None, None] * uc * ut + uc * ft + fc * ut
            return self.value_of(s2 * V, np.ones(len(alpha), dtype=bool))
        # Against a symmetric M, the update alpha u u^T + u f^T + f u^T weighs as u g^T with
        # g = alpha u + 2 f: its diagonal is u * g, its trace with M is sum_ij u_i g_j M_ij.
        g = alpha * u + 2.0 * f
        if self.kind == "params":
            return np.sqrt(s2 * np.max(np.diagonal(V0)[:, None] + u * g, axis=0))
        k = len(u)
        traces = self._metric_rows @ (u[:, None, :] * g[None, :, :]).reshape(k * k, -1)  # w x m
        traces += (self._metric_rows @ V0.reshape(-1))[:, None]  # trace(V0 M_w), common to every candidate
        return np.sqrt(s2 * np.max(traces, axis=0))

    def best_of_updates(self, V0: np.ndarray, u: np.ndarray, f: np.ndarray, alpha: np.ndarray, excluded) -> tuple[int, float]:
        """The update of :meth:`value_of_updates` with the smallest criterion, among the columns
        not ``excluded``: (its index, its value). The same as the argmin of
        ``value_of_updates`` with the excluded columns set to inf (the lowest index among
        equal values; index 0 and inf when every column is excluded)."""
        if self.kind != "tcp":
            values = self.value_of_updates(V0, u, f, alpha)
            values[excluded] = np.inf
            best = int(np.argmin(values))
            return best, float(values[best])
        # Nearly every candidate has its largest TCP std at the same one or two workspace
        # points. Its traces at a few points bound its criterion from below: only the
        # candidates whose bound does not exceed the best value found need all w traces.
        g = alpha * u + 2.0 * f
        t0 = self._metric_rows @ V0.reshape(-1)  # trace(V0 M_w)
        points = np.unique(np.concatenate([self._hot, np.argsort(t0)[-2:]])).astype(int)
        rows = (3 * points[:, None] + np.arange(3)).ravel()  # their TCP Jacobian rows
        Ju, Jg = self._tcp_rows[rows] @ u, self._tcp_rows[rows] @ g  # trace(M_w u g^T) = sum_a (J_wa u)(J_wa g)
        bound = t0[points] + np.sum((Ju * Jg).reshape(len(points), 3, -1), axis=1).T  # (m x points)
        bound = np.max(bound, axis=1)
        bound[excluded] = np.inf
        first = int(np.argmin(bound))
        if not np.isfinite(bound[first]):
            return 0, math.inf
        k = len(u)

        def traces(columns: np.ndarray) -> np.ndarray:  # as value_of_updates computes them
            out = self._metric_rows @ (u[:, None, columns] * g[None, :, columns]).reshape(k * k, -1)
            out += t0[:, None]
            return out

        reach = float(np.max(traces(np.array([first]))))
        # 1e-9: the bound and the traces are rounded differently; a candidate within it is computed in full.
        maybe = np.flatnonzero(bound <= reach + 1e-9 * abs(reach))
        full = traces(maybe)
        largest = np.max(full, axis=0)
        j = int(np.argmin(largest))
        self._hot = [int(np.argmax(full[:, j])), *self._hot[:5]]
        return int(maybe[j]), float(np.sqrt(self.sigma**2 * largest[j]))


class Search(NamedTuple):
    """A finished exchange: chosen candidate indices, criterion value, sweeps, swaps."""

    chosen: tuple[int, ...]
    value: float
    sweeps: int
    swaps: int


def _regularised_d(J: np.ndarray, eps: float) -> np.ndarray:
    A = np.einsum("bni,bnj->bij", J, J) + eps * np.eye(J.shape[-1])
    return -np.linalg.slogdet(A)[1]


def greedy(candidates: CandidateSet, n: int, criterion: Criterion, start: tuple[int, ...] = ()) -> list[int]:
    """Add readings one at a time, each the best for the criterion given those before.

    Once the readings chosen identify the parameters, every candidate's addition is one
    rank-two update (:func:`added_values`); before, the direct batched formula. ``start``:
    the first readings, already chosen (:func:`regularised_start` of the same candidates).
    """
    J, g = candidates.jacobian, candidates.gauges
    k = J.shape[1]
    eps = 1e-8 * float(np.max(np.sum(J * J, axis=0)))
    chosen = list(start)
    for _ in range(n - len(chosen)):
        terms = update_terms(candidates, chosen) if len(chosen) >= k else None
        if terms is not None:
            chosen.append(criterion.best_of_updates(*terms, chosen)[0])
            continue
        rest = np.setdiff1d(np.arange(len(J)), chosen)
        Js = np.concatenate([np.broadcast_to(J[chosen], (len(rest), len(chosen), k)), J[rest][:, None, :]], axis=1)
        gs = np.concatenate([np.broadcast_to(g[chosen], (len(rest), len(chosen))), g[rest][:, None]], axis=1)
        values = criterion(Js, gs) if len(chosen) + 1 >= k else np.full(len(rest), np.inf)
        if not np.isfinite(values).any():
            values = _regularised_d(Js, eps)
        chosen.append(int(rest[int(np.argmin(values))]))
    return chosen


def regularised_start(candidates: CandidateSet) -> tuple[int, ...]:
    """The first k - 1 readings of every greedy start on ``candidates`` (k parameters): no
    design of fewer than k readings identifies, so :func:`greedy` picks them by the
    regularised D-criterion alone, whatever the criterion. Computed once, they serve every
    design in the same candidates (:class:`DesignSpace`)."""
    k = candidates.jacobian.shape[1]
    if len(candidates.readings) < k:
        return ()
    return tuple(greedy(candidates, k - 1, Criterion("d-optimal", 1.0)))  # the first k - 1 steps never call the criterion


def swap_values(candidates: CandidateSet, chosen: list[int], position: int, criterion: Criterion) -> np.ndarray:
    """Criterion of the design ``chosen`` with reading ``position`` replaced by each candidate.

    With ``A = J^T J`` and the shared zeros, ``J^T E J = sigma^2 (A + sum_g s_g s_g^T)`` (``s_g``
    the sum of the rows of gauge g), so ``V = sigma^2 (G + G B G)``, ``G = A^-1``,
    ``B = sum_g s_g s_g^T``. Removing row k and adding candidate c changes A by rank one
    (Sherman-Morrison from ``H = (A - j_k j_k^T)^-1``) and B by ``c s^T + s c^T + c c^T`` (``s``
    the sum of the other rows of c's gauge). Expanded, every candidate's covariance is a
    rank-two update of one matrix,

    .. math::

        V_c / \\sigma^2 = H + H B H + \\alpha_c u u^T + u f^T + f u^T, \\qquad
        u = H c, \\; d = 1 + c^T u, \\; f = (H s - H B u) / d, \\;
        \\alpha_c = (u^T B u - 2 u^T s + 1) / d^2 - 1 / d,

    which :meth:`Criterion.value_of_updates` evaluates for all candidates at once
    (:func:`added_values` of the design without row k). When the design without row k does
    not identify the parameters, the direct batched formula (:func:`direct_swap_values`) is
    used instead.
    """
    values = added_values(candidates, [k for j, k in enumerate(chosen) if j != position], criterion)
    return values if values is not None else direct_swap_values(candidates, chosen, position, criterion)


def best_swap(candidates: CandidateSet, chosen: list[int], position: int, criterion: Criterion) -> tuple[int, float]:
    """The best replacement of reading ``position`` by a candidate not in ``chosen``: (its
    index, the criterion then); the argmin of :func:`swap_values` without computing every
    value in full where the criterion can rule candidates out (:meth:`Criterion.best_of_updates`)."""
    terms = update_terms(candidates, [k for j, k in enumerate(chosen) if j != position])
    if terms is not None:
        return criterion.best_of_updates(*terms, chosen)
    values = direct_swap_values(candidates, chosen, position, criterion)
    values[chosen] = np.inf
    best = int(np.argmin(values))
    return best, float(values[best])


def added_values(candidates: CandidateSet, rows: list[int], criterion: Criterion) -> np.ndarray | None:
    """Criterion of the design of readings ``rows`` plus each candidate in turn (see
    :func:`swap_values` for the formula); None when ``rows`` alone do not identify the
    parameters well (smallest eigenvalue of ``J^T J`` below ``1e3 SINGULAR`` of the largest)."""
    terms = update_terms(candidates, rows)
    return None if terms is None else criterion.value_of_updates(*terms)


def update_terms(candidates: CandidateSet, rows: list[int]) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None:
    """``(V0, u, f, alpha)`` of :func:`swap_values`'s formula for the design ``rows`` plus each
    candidate (u, f: k x m, one column per candidate); None as for :func:`added_values`."""
    J, g = candidates.jacobian, candidates.gauges
    k = J.shape[1]
    Jr = J[rows]
    A = Jr.T @ Jr
    eig = np.linalg.eigvalsh(A)
    if eig[0] <= 1e3 * SINGULAR * max(eig[-1], 1e-300):
        return None
    H = np.linalg.inv(A)
    sums = np.zeros((int(g.max()) + 1, k))  # per gauge, the sum of its rows among ``rows`` (0: unused)
    np.add.at(sums, g[rows], Jr)
    B = sums.T @ sums
    HBH = H @ B @ H
    # Every candidate c at once, as columns (k x m; a C-ordered view when J is F-ordered, see
    # build_candidates): u = H c, H B u = (H B H) c and H s (s: the sum of the rows of c's gauge).
    Jt = J.T
    uw = np.concatenate([H, HBH]) @ Jt
    u, HBu = uw[:k], uw[k:]
    Hs = np.take(H @ sums.T, g, axis=1)
    d = 1.0 + np.sum(u * Jt, axis=0)
    us = np.sum(Hs * Jt, axis=0)  # c^T H s
    uBu = np.sum((B @ u) * u, axis=0)  # u^T B u rather than c^T (H B H) c: 6x closer to the direct value when H is ill-conditioned
    f = (Hs - HBu) / d
    alpha = (uBu - 2.0 * us + 1.0) / d**2 - 1.0 / d
    return H + HBH, u, f, alpha


def direct_swap_values(candidates: CandidateSet, chosen: list[int], position: int, criterion: Criterion) -> np.ndarray:
    """The same as :func:`swap_values` by the direct batched formula (the benchmark's baseline)."""
    J, g = candidates.jacobian, candidates.gauges
    Js = np.repeat(J[chosen][None], len(J), axis=0)
    Js[:, position] = J
    gs = np.repeat(g[chosen][None], len(J), axis=0)
    gs[:, position] = g
    return criterion(Js, gs)


def exchange(candidates: CandidateSet, start: list[int], criterion: Criterion, swap=None) -> Search:
    """Fedorov exchange from ``start`` until no single replacement improves the criterion.

    Sweeps over the positions in turn; it stops once every position has been tried against
    the current design without improvement. That is the classic rule (stop after a whole
    sweep without a swap) without its repeated work: a position tried since the last swap
    would give the same values again, and so would the swapped position itself (its other
    readings are unchanged and the reading put there was the best). ``sweeps`` counts as
    the classic rule does (the sweep of the last swap, plus the clean sweep after it).

    ``swap``: how the criterion of every single replacement is computed (default:
    :func:`best_swap`, which finds the best without every value in full; :func:`swap_values`
    computes them all, :func:`direct_swap_values` the same more slowly).
    """
    J, g = candidates.jacobian, candidates.gauges
    chosen = list(start)
    value = float(criterion(J[chosen][None], g[chosen][None])[0])
    swaps = last_swept = settled = 0  # settled: positions in a row known not to improve the current design
    for sweep in range(1, _MAX_SWEEPS + 1):
        for position in range(len(chosen)):
            if settled == len(chosen):
                break
            if swap is None:
                best, best_value = best_swap(candidates, chosen, position, criterion)
            else:
                values = swap(candidates, chosen, position, criterion)
                values[chosen] = np.inf  # no reading twice (the current one is `value`)
                best = int(np.argmin(values))
                best_value = float(values[best])
            if best_value < value - 1e-12 * abs(value):
                chosen[position], value, swaps, last_swept, settled = best, best_value, swaps + 1, sweep, 1
            else:
                settled += 1
        if settled == len(chosen):
            break
    return Search(tuple(chosen), value, min(last_swept + 1, _MAX_SWEEPS), swaps)


def optimise(
    candidates: CandidateSet, n: int, criterion: Criterion, seed: int = 0, restarts: int = 3, start: tuple[int, ...] = ()
) -> Search:
    """Greedy start and ``restarts`` seeded random starts, each improved by exchange; the best.

    ``start``: the greedy start's first readings if known (:func:`regularised_start`).
    """
    best = exchange(candidates, greedy(candidates, n, criterion, start), criterion)
    rng = np.random.default_rng(seed)
    for _ in range(restarts):
        start = sorted(rng.choice(len(candidates.readings), size=n, replace=False).tolist())
        result = exchange(candidates, start, criterion)
        if result.value < best.value - 1e-12 * abs(best.value):
            best = result
    return best


class Assessment(NamedTuple):
    """How well a protocol calibrates (parameters in their boundary units: mm or deg).

    Attributes:
        parameters: Parameter names.
        std: Std of each estimate (mm or deg); None where the protocol does not identify the set.
        combinations: (combination text, std) along the covariance's principal directions, worst first.
        tcp_std_max_mm: Largest TCP std over the workspace grid [mm].
        tcp_std_rms_mm: Rms of the TCP std over the workspace grid [mm].
        rank: Rank of the reading Jacobian.
        unidentifiable: Combinations the protocol does not see at all (rank deficiency).
    """

    parameters: tuple[str, ...]
    std: dict[str, float] | None
    combinations: list[tuple[str, float]]
    tcp_std_max_mm: float | None
    tcp_std_rms_mm: float | None
    rank: int
    unidentifiable: list[str]

    def to_json(self) -> dict:
        std = self.std or {}
        return {
            "std_mm": {n: v for n, v in std.items() if parameter_unit(n) == "mm"},
            "std_deg": {n: v for n, v in std.items() if parameter_unit(n) == "deg"},
            "combinations": [{"combination": c, "std": s} for c, s in self.combinations],
            "tcp_std_max_mm": self.tcp_std_max_mm,
            "tcp_std_rms_mm": self.tcp_std_rms_mm,
            "rank": self.rank,
            "unidentifiable": self.unidentifiable,
        }


def assess(jacobian: np.ndarray, gauges: np.ndarray, names: tuple[str, ...], sigma_mm: float, tcp_jacobians: np.ndarray) -> Assessment:
    """Std of the parameters, principal combinations and TCP std of one design (boundary units)."""
    info = analyse(jacobian, names)
    if not info.identifiable:
        return Assessment(names, None, [], None, None, info.rank, [describe_direction(v, names) for v in info.unidentifiable_directions])
    V = Criterion("params", sigma_mm).covariances(jacobian[None], np.asarray(gauges)[None])[0][0]
    values, vectors = np.linalg.eigh(V)
    combos = [(describe_direction(vectors[:, k], names), float(math.sqrt(max(values[k], 0.0)))) for k in np.argsort(values)[::-1]]
    tcp = np.sqrt(np.einsum("wai,ij,waj->w", tcp_jacobians, V, tcp_jacobians))
    std = dict(zip(names, np.sqrt(np.diag(V)).tolist()))
    return Assessment(names, std, combos, float(tcp.max()), float(np.sqrt(np.mean(tcp**2))), info.rank, [])


class DesignResult(NamedTuple):
    """A designed protocol and the evidence that it is good and feasible.

    Attributes:
        protocol: The chosen readings, grouped by gauge.
        criterion: The criterion minimised; ``value`` its value (mm, or log det for d-optimal).
        assessment: Std of parameters, combinations, TCP std of the design.
        reference: The same figures for the paper's protocol (None if not feasible here).
        along_mm: Nominal reading of each chosen reading [mm] (gauge travel used).
        across_mm: Sideways slide of the bar under the tip [mm].
        candidates: Feasible candidates; ``postures``/``considered``: postures and readings tried.
        search: The exchange that won (sweeps, swaps).
        seconds: Wall time of the whole design [s].
        out_of_reach: Parameters left out (``drop_unreachable``): no feasible reading tells them
            apart from the others; ``blind_to``: the combinations no feasible reading sees.
    """

    protocol: Protocol
    criterion: str
    value: float
    assessment: Assessment
    reference: Assessment | None
    along_mm: list[float]
    across_mm: list[float]
    candidates: int
    postures: int
    considered: int
    search: Search
    seconds: float
    out_of_reach: tuple[str, ...] = ()
    blind_to: tuple[str, ...] = ()


def reachable_subset(jacobian: np.ndarray, names: tuple[str, ...]) -> tuple[str, ...]:
    """The parameters kept, in order, while each one adds to the rank of the candidates' Jacobian."""
    kept: list[int] = []
    for k in range(len(names)):
        if analyse(jacobian[:, kept + [k]], tuple(names[j] for j in kept + [k])).identifiable:
            kept.append(k)
    return tuple(names[k] for k in kept)


class DesignSpace(NamedTuple):
    """What every design for one machine, parameter set and candidate set shares, computed once
    (:func:`design_space`); :func:`design_in` chooses protocols in it.

    Attributes:
        names: Parameters to identify (all of them, before any ``drop_unreachable``).
        candidates: The feasible candidates and their Jacobian rows (boundary units).
        tcp_jacobians: dTCP/dtheta on the workspace grid (w x 3 x k), boundary units.
        reference_jacobian: The paper's protocol's Jacobian rows (12 x k), boundary units.
        reference_gauges: Gauge index of each of the paper's readings.
        seconds: Wall time of building the space [s].
        sensitivity: The reading sensitivity of the nominal machine the space was built with.
        identifiability: What the whole candidate set identifies of ``names``.
        greedy_start: :func:`regularised_start` of the candidates (all ``names``), shared by
            every greedy start in the space; empty when the set does not identify ``names``.
    """

    names: tuple[str, ...]
    candidates: CandidateSet
    tcp_jacobians: np.ndarray
    reference_jacobian: np.ndarray
    reference_gauges: np.ndarray
    seconds: float
    sensitivity: ReadingSensitivity
    identifiability: Identifiability
    greedy_start: tuple[int, ...] = ()


def design_space(
    geometry: Geometry,
    names: tuple[str, ...] = SIX_PARAMETERS,
    limits: GaugeLimits | None = None,
    grid: int = CANDIDATE_GRID,
    fractions: tuple[float, ...] = FRACTIONS,
    readings: tuple[ProtocolReading, ...] | None = None,
    sensitivity: ReadingSensitivity | None = None,
) -> DesignSpace:
    """The candidates, workspace TCP Jacobians and the paper's protocol, for designs on the
    nominal machine of ``geometry`` (arguments as :func:`design_protocol`'s).

    Raises:
        DesignError: no feasible candidate, a bad grid; GeometryError: unknown parameters.
    """
    started = time.perf_counter()
    names = resolve_parameters(names)
    sensitivity = sensitivity or ReadingSensitivity(geometry.nominal())
    candidates = build_candidates(sensitivity, names, limits or GaugeLimits(), grid, fractions, readings)
    reference = reference_protocol(sensitivity.geometry)
    index: dict[tuple, int] = {}
    info = analyse(candidates.jacobian, names)
    tcp_jacobians = workspace_tcp_jacobians(sensitivity, names)
    reference_jacobian = scale_to_boundary_units(sensitivity.jacobian(names, reference.design), names)
    greedy_start = regularised_start(candidates) if info.identifiable else ()
    return DesignSpace(
        names,
        candidates,
        tcp_jacobians,
        reference_jacobian,
        np.array([index.setdefault(r.gauge, len(index)) for r in reference.readings]),
        time.perf_counter() - started,
        sensitivity,
        info,
        greedy_start,
    )


def design_protocol(
    geometry: Geometry,
    n_readings: int,
    names: tuple[str, ...] = SIX_PARAMETERS,
    criterion: str = "params",
    limits: GaugeLimits | None = None,
    sigma_mm: float = 0.01,
    seed: int = 0,
    restarts: int = 3,
    grid: int = CANDIDATE_GRID,
    fractions: tuple[float, ...] = FRACTIONS,
    readings: tuple[ProtocolReading, ...] | None = None,
    sensitivity: ReadingSensitivity | None = None,
    drop_unreachable: bool = False,
) -> DesignResult:
    """Choose ``n_readings`` feasible readings minimising ``criterion`` (see the module docstring).

    Args:
        geometry: Its nominal machine defines feasibility and the Jacobians.
        n_readings: Readings to choose (at least the number of parameters).
        names: Parameters to identify.
        criterion: ``params``, ``tcp`` or ``d-optimal``.
        limits: Gauge travel, contact margin, end clearance (defaults: 5, 3, 20 mm).
        sigma_mm: Gauge noise std [mm].
        seed, restarts: Random starts of the exchange (deterministic for a seed).
        grid, fractions: The candidate set (ignored when ``readings`` is given).
        readings: An explicit candidate set instead of the generated one.
        sensitivity: A :class:`ReadingSensitivity` of the nominal geometry to reuse.
        drop_unreachable: Leave out (and report) the parameters no feasible protocol tells
            apart from those before them in ``names``, instead of refusing the set.

    Several designs in the same candidate set: build it once with :func:`design_space` and
    call :func:`design_in` for each.

    Raises:
        DesignError: ``n_readings`` below the number of parameters or above the candidates; a
            parameter set that no feasible protocol identifies (the combination is named).
    """
    started = time.perf_counter()
    check_sigma(sigma_mm)
    names = resolve_parameters(names)
    if criterion not in CRITERIA:
        raise DesignError(f"unknown criterion {criterion!r}; known: {', '.join(CRITERIA)}")
    _check_count(n_readings, names)
    space = design_space(geometry, names, limits, grid, fractions, readings, sensitivity)
    result = design_in(space, n_readings, criterion, sigma_mm, seed, restarts, drop_unreachable)
    return result._replace(seconds=time.perf_counter() - started)


def design_in(
    space: DesignSpace,
    n_readings: int,
    criterion: str = "params",
    sigma_mm: float = 0.01,
    seed: int = 0,
    restarts: int = 3,
    drop_unreachable: bool = False,
) -> DesignResult:
    """:func:`design_protocol` in a prepared :class:`DesignSpace` (arguments as there).

    ``seconds`` of the result is the time of this design plus that of building the space.
    """
    started = time.perf_counter()
    check_sigma(sigma_mm)
    if criterion not in CRITERIA:
        raise DesignError(f"unknown criterion {criterion!r}; known: {', '.join(CRITERIA)}")
    names, candidates = space.names, space.candidates
    _check_count(n_readings, names)
    if n_readings > len(candidates.readings):
        raise DesignError(
            f"{n_readings} readings asked for, but only {len(candidates.readings)} feasible candidates exist under the constraints"
        )
    info = space.identifiability
    out_of_reach: tuple[str, ...] = ()
    blind = tuple(describe_direction(v, names) for v in info.unidentifiable_directions)
    columns: slice | list[int] = slice(None)  # a view while nothing is dropped: the same arrays, the same sums
    if not info.identifiable:
        if not drop_unreachable:
            raise DesignError(
                f"no feasible protocol identifies {{{', '.join(names)}}}: every candidate reading is blind to {'; '.join(blind)}"
            )
        kept = reachable_subset(candidates.jacobian, names)
        out_of_reach = tuple(n for n in names if n not in kept)
        columns = [names.index(n) for n in kept]
        candidates = candidates._replace(jacobian=candidates.jacobian[:, columns])
        names = kept
        _check_count(n_readings, names)
    tcp_jacobians = space.tcp_jacobians[:, :, columns]
    start = space.greedy_start if columns == slice(None) else ()  # the space's start is for all its columns
    search = optimise(candidates, n_readings, Criterion(criterion, sigma_mm, tcp_jacobians), seed, restarts, start)
    order = sorted(search.chosen, key=lambda k: (candidates.gauges[k], candidates.readings[k].tcp))
    protocol = Protocol(tuple(_named(candidates.readings[k], j) for j, k in enumerate(order, start=1)))
    assessment = assess(candidates.jacobian[order], candidates.gauges[order], names, sigma_mm, tcp_jacobians)
    if out_of_reach:  # the paper's protocol's Jacobian for the kept parameters alone, as before the space
        reference = assess_protocol(space.sensitivity, reference_protocol(space.sensitivity.geometry), names, sigma_mm, tcp_jacobians)
    else:
        reference = assess(space.reference_jacobian, space.reference_gauges, names, sigma_mm, tcp_jacobians)
    return DesignResult(
        protocol,
        criterion,
        search.value,
        assessment,
        reference,
        [float(candidates.along_m[k] * 1e3) for k in order],
        [float(candidates.across_m[k] * 1e3) for k in order],
        len(candidates.readings),
        candidates.postures,
        candidates.considered,
        search,
        time.perf_counter() - started + space.seconds,
        out_of_reach,
        blind,
    )


def _check_count(n_readings, names: tuple[str, ...]) -> None:
    if isinstance(n_readings, bool) or not isinstance(n_readings, int) or n_readings < len(names):
        raise DesignError(f"{n_readings!r} readings cannot identify {len(names)} parameters: ask for at least {len(names)}")


def assess_protocol(
    sensitivity: ReadingSensitivity, protocol: Protocol, names: tuple[str, ...], sigma_mm: float, tcp_jacobians: np.ndarray | None = None
) -> Assessment:
    """Std of the parameters, combinations and TCP std of a given protocol."""
    names = resolve_parameters(names)
    if tcp_jacobians is None:
        tcp_jacobians = workspace_tcp_jacobians(sensitivity, names)
    J = scale_to_boundary_units(sensitivity.jacobian(names, protocol.design), names)
    index: dict[tuple, int] = {}
    gauges = np.array([index.setdefault(r.gauge, len(index)) for r in protocol.readings])
    return assess(J, gauges, names, sigma_mm, tcp_jacobians)


def _named(reading: ProtocolReading, index: int) -> ProtocolReading:
    name = f"{AXES[reading.direction]}{AXES[reading.leg]}{reading.fraction:g}_{index}"
    return reading._replace(name=name)
