"""Shared fixtures: seeded RNGs and the prototype model, built once per session."""

from __future__ import annotations

import random

import numpy as np
import pytest

from orthoglide_pin import PROTOTYPE, ClosureSolver, OrthoglideModel


@pytest.fixture(autouse=True)
def _seed_everything():
    random.seed(0)
    np.random.seed(0)


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(20261213)


@pytest.fixture(scope="session")
def prototype_solver() -> ClosureSolver:
    return ClosureSolver(OrthoglideModel.from_geometry(PROTOTYPE))


@pytest.fixture(scope="session", autouse=True)
def _no_meshcat_server_survives():
    """Fail the session if a meshcat server started by the tests is still running."""
    yield
    import gc

    gc.collect()
    from .test_viewer import meshcat_children

    leftover = meshcat_children()
    assert leftover == [], f"meshcat server process(es) left running: {leftover}"
