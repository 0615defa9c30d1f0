"""Helpers shared by the tests."""

from __future__ import annotations

import numpy as np

from orthoglide_pin import PROTOTYPE, Geometry
from orthoglide_pin.study.comparison import random_six_parameter_geometry


def random_six_parameters(rng: np.random.Generator, scale_m: float = 0.005) -> Geometry:
    """The prototype with encoder offsets and leg-length deviations drawn in +-scale."""
    return random_six_parameter_geometry(rng, PROTOTYPE, scale_m)


def finite_difference(f, x: np.ndarray, eps: float) -> np.ndarray:
    """Central finite-difference Jacobian of f at x (columns: components of x)."""
    x = np.asarray(x, dtype=float)
    cols = []
    for k in range(x.size):
        e = np.zeros_like(x)
        e[k] = eps
        cols.append((np.asarray(f(x + e)) - np.asarray(f(x - e))) / (2 * eps))
    return np.stack(cols, axis=-1)
