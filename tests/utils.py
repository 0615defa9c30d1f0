"""Helpers shared by the tests."""

from __future__ import annotations

import contextlib
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin

from orthoglide_pin import PROTOTYPE, Geometry
from orthoglide_pin.study.comparison import random_six_parameter_geometry


def random_six_parameters(rng: np.random.Generator, scale_m: float = 0.005) -> Geometry:
    """The prototype with encoder offsets and leg-length deviations drawn in +-scale."""
    return random_six_parameter_geometry(rng, PROTOTYPE, scale_m)


def assert_legs_have_their_lengths(pss, rho: np.ndarray, points) -> None:
    """Eq. (2) by hand: from each carriage point ``(rho_i + drho_i) e_i`` to every TCP of
    ``points`` [m], leg i has its length, to 1e-12 m."""
    a = np.asarray(rho, dtype=float) + np.asarray(pss.drho)
    for p in points:
        for i in range(3):
            d = np.array(p, dtype=float)
            d[i] -= a[i]
            assert abs(np.linalg.norm(d) - pss.leg_lengths[i]) <= 1e-12, (i, p)


def finite_difference(f, x: np.ndarray, eps: float) -> np.ndarray:
    """Central finite-difference Jacobian of f at x (columns: components of x)."""
    x = np.asarray(x, dtype=float)
    cols = []
    for k in range(x.size):
        e = np.zeros_like(x)
        e[k] = eps
        cols.append((np.asarray(f(x + e)) - np.asarray(f(x - e))) / (2 * eps))
    return np.stack(cols, axis=-1)


def start_cli(cwd: str | Path, *args: str) -> subprocess.Popen:
    """``python -m orthoglide_pin ARGS`` as a child process of the test, in ``cwd``, text pipes."""
    return subprocess.Popen(
        [sys.executable, "-m", "orthoglide_pin", *args],
        cwd=cwd,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env={**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[1])},
    )


@contextlib.contextmanager
def owned(proc: subprocess.Popen):
    """The test's own child process: killed if still running, reaped, and its pipes closed,
    however the test ends."""
    try:
        yield proc
    finally:
        if proc.poll() is None:
            proc.kill()  # SIGKILL ends a stopped (SIGSTOP) process too
        proc.wait()
        for pipe in (proc.stdin, proc.stdout, proc.stderr):
            if pipe is not None:
                pipe.close()


def read_until(stream, marker: str) -> str:
    """Characters of ``stream`` up to ``marker`` (progress lines end without a newline)."""
    seen = ""
    while marker not in seen:
        char = stream.read(1)
        if not char:
            break
        seen += char
    return seen


def frames_and_jacobians(model: pin.Model, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Every link and fixed frame's placement and LOCAL_WORLD_ALIGNED Jacobian at ``q``.

    Joint frames may be turned about their own axis (see ``closedchain/urdf_update.py``):
    links and fixed frames may not, and the Jacobians are those of the links.
    """
    data = model.createData()
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    kept = [k for k, f in enumerate(model.frames) if f.type != pin.FrameType.JOINT]
    placements = np.array([data.oMf[k].homogeneous for k in kept])
    jacobians = np.array([pin.getFrameJacobian(model, data, k, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED) for k in kept])
    return placements, jacobians
