"""The design search (greedy start, exchange, restarts) against a one-at-a-time reference.

The reference below is the search as first written: every candidate's criterion from its
own design, one candidate at a time, by the direct least-squares covariance
``P E P^T`` (``P`` the pseudo-inverse, ``E = sigma^2 (I + S)``), and sweeps over all
positions until a whole sweep swaps nothing. The package's search (batched rank-two
updates, a transposed candidate layout, an exchange that stops once every position is
settled) must choose the same readings, in the same number of sweeps and swaps.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from orthoglide_pin import PROTOTYPE
from orthoglide_pin.machine.geometry import SIX_PARAMETERS
from orthoglide_pin.study.design import (
    _MAX_SWEEPS,
    SINGULAR,
    CandidateSet,
    Criterion,
    design_in,
    design_space,
    greedy,
    optimise,
)
from orthoglide_pin.study.sensitivity import ReadingSensitivity


def _covariance(J: np.ndarray, gauges: np.ndarray, sigma: float) -> np.ndarray:
    P = np.linalg.pinv(J)
    E = sigma**2 * (np.eye(len(J)) + (gauges[:, None] == gauges[None, :]))
    return P @ E @ P.T


def _value(J: np.ndarray, gauges: np.ndarray, kind: str, sigma: float, W: np.ndarray) -> float:
    """One design's criterion by the direct formula; inf when it does not identify."""
    eig = np.linalg.eigvalsh(J.T @ J)
    if len(J) < J.shape[1] or eig[0] <= SINGULAR * max(eig[-1], 1e-300):
        return math.inf
    V = _covariance(J, gauges, sigma)
    if kind == "params":
        return math.sqrt(np.max(np.diag(V)))
    if kind == "tcp":
        return math.sqrt(np.max(np.einsum("wai,ij,waj->w", W, V, W)))  # trace(J_w V J_w^T) at each w
    sign, logdet = np.linalg.slogdet(V)
    return logdet if sign > 0 else math.inf


def _reference_greedy(J, g, n, kind, sigma, W) -> list[int]:
    k = J.shape[1]
    eps = 1e-8 * float(np.max(np.sum(J * J, axis=0)))
    chosen: list[int] = []
    for _ in range(n):
        rest = [c for c in range(len(J)) if c not in chosen]
        values = [_value(J[chosen + [c]], g[chosen + [c]], kind, sigma, W) for c in rest]
        if not np.isfinite(values).any():  # not yet identifying: the regularised D-criterion
            values = [-np.linalg.slogdet(J[chosen + [c]].T @ J[chosen + [c]] + eps * np.eye(k))[1] for c in rest]
        chosen.append(rest[int(np.argmin(values))])
    return chosen


def _reference_exchange(J, g, start, kind, sigma, W) -> tuple[tuple[int, ...], float, int, int]:
    chosen = list(start)
    value = _value(J[chosen], g[chosen], kind, sigma, W)
    sweeps = swaps = 0
    improved = True
    while improved and sweeps < _MAX_SWEEPS:
        improved, sweeps = False, sweeps + 1
        for position in range(len(chosen)):
            values = np.full(len(J), np.inf)
            for c in range(len(J)):
                if c not in chosen:
                    rows = list(chosen)
                    rows[position] = c
                    values[c] = _value(J[rows], g[rows], kind, sigma, W)
            best = int(np.argmin(values))
            if values[best] < value - 1e-12 * abs(value):
                chosen[position], value, improved, swaps = best, float(values[best]), True, swaps + 1
    return tuple(chosen), value, sweeps, swaps


def _reference_optimise(J, g, n, kind, sigma, W, seed=0, restarts=2):
    best = _reference_exchange(J, g, _reference_greedy(J, g, n, kind, sigma, W), kind, sigma, W)
    rng = np.random.default_rng(seed)
    for _ in range(restarts):
        start = sorted(rng.choice(len(J), size=n, replace=False).tolist())
        result = _reference_exchange(J, g, start, kind, sigma, W)
        if result[1] < best[1] - 1e-12 * abs(best[1]):
            best = result
    return best


def _assert_same_search(candidates: CandidateSet, n: int, kind: str, sigma: float, W: np.ndarray, restarts: int = 2) -> None:
    J, g = candidates.jacobian, candidates.gauges
    chosen, value, sweeps, swaps = _reference_optimise(J, g, n, kind, sigma, W, restarts=restarts)
    search = optimise(candidates, n, Criterion(kind, sigma, W), seed=0, restarts=restarts)
    assert search.chosen == chosen, kind
    assert (search.sweeps, search.swaps) == (sweeps, swaps), kind
    # The search's value is the rank-two update's: its rounding grows with the conditioning
    # of the design less one reading (1.2e-10 relative seen on the prototype's grid-6 set).
    assert search.value == pytest.approx(value, rel=1e-9, abs=1e-12), kind


@pytest.mark.parametrize("k", [3, 6])
@pytest.mark.parametrize("kind", ["params", "tcp", "d-optimal"])
def test_search_equals_the_one_at_a_time_reference_on_random_candidates(rng, k, kind):
    """Random rows with unequal column scales; few shared gauges, or many."""
    m, n = 40, k + 3
    for trial in range(2):
        J = rng.normal(size=(m, k)) * rng.uniform(0.1, 10.0, size=k)
        if trial:
            J = np.asfortranarray(J)  # the layout build_candidates gives: the same answer
        gauges = rng.integers(0, 5 if trial else 30, size=m)
        candidates = CandidateSet(tuple(range(m)), J, gauges, np.zeros(m), np.zeros(m), m, m)
        _assert_same_search(candidates, n, kind, 0.02, rng.normal(size=(7, 3, k)))


@pytest.fixture(scope="module")
def small_space():
    """A small feasible candidate set of the prototype (full-model Jacobian rows)."""
    return design_space(PROTOTYPE, SIX_PARAMETERS, grid=3, fractions=(0.3, 0.5, 0.7), sensitivity=ReadingSensitivity(PROTOTYPE))


@pytest.mark.parametrize("kind", ["params", "tcp", "d-optimal"])
def test_search_equals_the_one_at_a_time_reference_on_the_prototypes_candidates(small_space, kind):
    _assert_same_search(small_space.candidates, 8, kind, 0.01, small_space.tcp_jacobians)


def test_designed_protocols_std_equals_the_direct_covariance(small_space):
    """The std of a design's readings (what the report prints) against P E P^T, to 1e-12."""
    for kind in ("params", "tcp"):
        result = design_in(small_space, 9, kind, sigma_mm=0.01, restarts=1)
        c = small_space.candidates
        rows = [next(k for k, r in enumerate(c.readings) if (r.gauge, r.tcp) == (p.gauge, p.tcp)) for p in result.protocol.readings]
        V = _covariance(c.jacobian[rows], c.gauges[rows], 0.01)
        np.testing.assert_allclose([result.assessment.std[p] for p in SIX_PARAMETERS], np.sqrt(np.diag(V)), rtol=1e-12, atol=0.0)
        W = small_space.tcp_jacobians
        tcp = np.sqrt([np.trace(Jw @ V @ Jw.T) for Jw in W])
        assert result.assessment.tcp_std_max_mm == pytest.approx(tcp.max(), rel=1e-12)


@pytest.mark.parametrize("kind", ["params", "tcp", "d-optimal"])
def test_best_of_updates_is_the_argmin_of_every_value(rng, kind):
    """The pruned search for the best candidate (tcp: bounds at a few workspace points)
    against the argmin of every candidate's value, on random updates and exclusions: mild
    ones (every candidate's largest trace at the same point, as in the designs) and strong
    ones (the largest trace at 8 to 28 different points)."""
    k, m = 6, 300
    for trial in range(8):
        W = rng.normal(size=(9 if trial % 2 else 40, 3, k))
        criterion = Criterion(kind, 0.02, W)
        u = rng.normal(size=(k, m))
        if trial < 4 or kind == "d-optimal":  # a strong update is seldom positive definite
            G = rng.normal(size=(k, k))
            V0, u, f, alpha = G @ G.T + k * np.eye(k), 0.3 * u, 0.1 * rng.normal(size=(k, m)), rng.uniform(-0.5, 0.5, size=m)
        else:
            V0, f, alpha = 0.01 * np.eye(k), 0.3 * u + 0.1 * rng.normal(size=(k, m)), rng.uniform(0.0, 1.0, size=m)
        values = criterion.value_of_updates(V0, u, f, alpha)
        assert np.isfinite(values).all()
        for excluded in ([], rng.choice(m, size=20, replace=False).tolist(), [int(np.argmin(values))]):
            expected = values.copy()
            expected[excluded] = np.inf
            best, value = criterion.best_of_updates(V0, u, f, alpha, excluded)
            assert best == int(np.argmin(expected)), (kind, trial)
            assert value == pytest.approx(expected[best], rel=1e-13)
    assert criterion.best_of_updates(V0, u, f, alpha, list(range(m))) == (0, math.inf)


@pytest.mark.parametrize("kind", ["params", "tcp", "d-optimal"])
def test_greedy_from_the_spaces_start_equals_greedy_from_nothing(small_space, kind):
    """The first five readings of every greedy start, computed once per space, change nothing."""
    c = small_space.candidates
    assert len(small_space.greedy_start) == len(SIX_PARAMETERS) - 1
    criterion = Criterion(kind, 0.01, small_space.tcp_jacobians)
    for n in (6, 9):
        assert greedy(c, n, criterion, small_space.greedy_start) == greedy(c, n, criterion)


def test_a_design_with_dropped_parameters_searches_as_from_nothing(small_space):
    """With parameters dropped (``drop_unreachable``), the space's start (for all its columns)
    must not be used: the search equals one on the kept columns alone."""
    space = design_space(PROTOTYPE, "six+offsets", grid=3, fractions=(0.3, 0.5, 0.7), sensitivity=small_space.sensitivity)
    assert not space.identifiability.identifiable and space.greedy_start == ()
    result = design_in(space, 12, "params", sigma_mm=0.01, restarts=1, drop_unreachable=True)
    kept = [space.names.index(n) for n in result.assessment.parameters]
    candidates = space.candidates._replace(jacobian=space.candidates.jacobian[:, kept])
    alone = optimise(candidates, 12, Criterion("params", 0.01, space.tcp_jacobians[:, :, kept]), seed=0, restarts=1)
    assert result.search == alone
