"""Identifiability of parameters from the twelve readings: rank, SVD, base parameters.

The Jacobian is analysed in the boundary units (mm of reading per mm or per deg of
parameter), so that a length and an angle are compared as a user would state them:
this is the stated scaling of the condition number. A second condition number with
unit-norm columns is given too (scale-free).

Observability indices (``s`` the singular values of the scaled Jacobian, ``m`` the
number of parameters, ``n`` the number of readings):

* ``O1 = (s_1 s_2 ... s_m)^(1/m) / sqrt(n)`` (Borm and Menq): the mean gain;
* ``O2 = s_min / s_max``: the inverse condition number;
* ``O3 = s_min``: the minimum singular value (Nahvi et al.);
* ``O4 = s_min^2 / s_max``: the noise amplification index (Nahvi and Hollerbach).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
import scipy.linalg

from ..machine.geometry import parameter_unit

#: Relative singular-value threshold for the numerical rank.
RANK_TOLERANCE = 1e-9


class Identifiability(NamedTuple):
    """Identifiability of a parameter set.

    Attributes:
        parameters: Parameter names (columns).
        jacobian: The scaled Jacobian, readings [mm] per parameter unit (mm or deg).
        rank: Numerical rank (singular values above ``RANK_TOLERANCE * s_max``).
        singular_values: Of the scaled Jacobian, descending [mm/unit].
        condition_number: ``s_max / s_min`` of the scaled Jacobian (inf if rank-deficient).
        condition_number_normalised: The same with unit-norm columns.
        identifiable_combinations: Rows: right singular vectors with non-zero singular value.
        unidentifiable_directions: Rows: a basis of the null space (may be empty).
        base_parameters: A maximal identifiable subset (column-pivoted QR).
        observability: ``{"O1": .., "O2": .., "O3": .., "O4": ..}`` as defined above.
    """

    parameters: tuple[str, ...]
    jacobian: np.ndarray
    rank: int
    singular_values: np.ndarray
    condition_number: float
    condition_number_normalised: float
    identifiable_combinations: np.ndarray
    unidentifiable_directions: np.ndarray
    base_parameters: tuple[str, ...]
    observability: dict[str, float]

    @property
    def identifiable(self) -> bool:
        return self.rank == len(self.parameters)


def scale_to_boundary_units(jacobian_si: np.ndarray, parameters: tuple[str, ...]) -> np.ndarray:
    """Jacobian in SI (m per m or per rad) -> mm per mm or per deg."""
    factors = np.array([1.0 if parameter_unit(p) == "mm" else 1e3 * math.pi / 180.0 for p in parameters])
    return np.asarray(jacobian_si) * factors


def observability_indices(singular_values: np.ndarray, n_rows: int) -> dict[str, float]:
    """O1..O4 from singular values (descending), see the module docstring."""
    s = np.asarray(singular_values, dtype=float)
    smin, smax = float(s[-1]), float(s[0])
    with np.errstate(divide="ignore"):
        geometric = float(np.exp(np.mean(np.log(s)))) if smin > 0 else 0.0
    return {
        "O1": geometric / math.sqrt(n_rows),
        "O2": smin / smax if smax > 0 else 0.0,
        "O3": smin,
        "O4": smin * smin / smax if smax > 0 else 0.0,
    }


def analyse(jacobian_scaled: np.ndarray, parameters: tuple[str, ...]) -> Identifiability:
    """Identifiability of the columns of a (scaled) Jacobian."""
    J = np.asarray(jacobian_scaled, dtype=float)
    n, m = J.shape
    # No U is used; V must be complete (k x k: the null directions too). Tall J: the thin SVD's V
    # is complete already, and a full U (n x n: 1074 x 1074 for the designs' candidates) costs 8 ms.
    # Wide J (fewer readings than parameters): the full SVD, whose U is only n x n.
    _, s, Vt = np.linalg.svd(J, full_matrices=n < m)
    s_full = np.zeros(m)
    s_full[: s.size] = s
    threshold = RANK_TOLERANCE * (s_full[0] if m else 0.0)
    rank = int(np.sum(s_full > threshold))
    cond = float(s_full[0] / s_full[-1]) if rank == m else math.inf
    norms = np.linalg.norm(J, axis=0)
    Jn = J / np.where(norms > 0, norms, 1.0)
    sn = np.linalg.svd(Jn, compute_uv=False)
    sn_full = np.zeros(m)
    sn_full[: sn.size] = sn
    cond_n = float(sn_full[0] / sn_full[-1]) if rank == m and sn_full[-1] > 0 else math.inf
    _, _, pivots = scipy.linalg.qr(J, pivoting=True, mode="economic")
    base = tuple(parameters[k] for k in sorted(pivots[:rank]))
    return Identifiability(
        parameters=tuple(parameters),
        jacobian=J,
        rank=rank,
        singular_values=s_full,
        condition_number=cond,
        condition_number_normalised=cond_n,
        identifiable_combinations=Vt[:rank],
        unidentifiable_directions=Vt[rank:],
        base_parameters=base,
        observability=observability_indices(s_full, n),
    )


def describe_direction(direction: np.ndarray, parameters: tuple[str, ...], tol: float = 1e-3) -> str:
    """A readable combination, e.g. ``0.71 drho_x + 0.71 dL_x``."""
    v = np.asarray(direction, dtype=float)
    k = int(np.argmax(np.abs(v)))
    v = v * np.sign(v[k]) if v[k] != 0 else v
    terms = [f"{c:+.3g} {p}" for c, p in zip(v, parameters) if abs(c) > tol]
    return " ".join(terms).lstrip("+")
