"""The closure solver against its previous implementation, kept here as the reference.

The solver's hot path was rewritten for speed (the weld Jacobian as ``Jlog6`` of the
inverse relative placement, its weights folded into that 6 x 6 factor; ``close_many``
taking each row's Jacobian right after its residual). The reference below is the solver
of 71a5d03, one configuration at a time, with its own Jacobian
(``Jlog6(c1Mc2) Ad(c1Mc2^-1) J`` and the rotation rows scaled afterwards): the new
closures must be the same configurations (1e-12), with the same iteration counts and
``exact`` flags, on the prototype (exact closures) and on random tilted and offset
geometries (over-constrained: least-squares closures).
"""

import math

import numpy as np
import pinocchio as pin
import pytest
from scipy.linalg.lapack import dposv

from orthoglide_pin.closedchain.closure import EXACT_TOLERANCE, STEP_TOLERANCE
from orthoglide_pin.machine.closure import ClosureSolver
from orthoglide_pin.machine.geometry import PROTOTYPE
from orthoglide_pin.machine.model import OrthoglideModel
from orthoglide_pin.machine.postures import POSTURES, commanded_actuators


def reference_jacobian(solver, q: np.ndarray) -> np.ndarray:
    """The weighted closure Jacobian at ``q`` as 71a5d03 computed it (constraint data at ``q``)."""
    model, data = solver.model, solver.data
    pin.computeJointJacobians(model, data, q)
    J = np.zeros((solver.n_rows, model.nv))
    for cm, cd, rows, weld in zip(solver.chain.constraints, solver.cdatas, solver.slices, solver._weld):
        if weld:
            J[rows] = pin.Jlog6(cd.c1Mc2) @ cd.c1Mc2.toActionMatrixInverse() @ cm.jacobian(model, data, cd)
            J[rows.start + 3 : rows.stop] *= solver.angle_weight
        else:
            J[rows] = cm.jacobian(model, data, cd)
    return J


def reference_close(solver, q0: np.ndarray, max_iterations: int = 50) -> tuple[np.ndarray, float, int, bool]:
    """71a5d03's Gauss-Newton closure: (q, residual norm [m], iterations, exact)."""
    q, passive = np.array(q0, dtype=float), np.asarray(solver.chain.passive_v)

    def residual(x):
        r = solver.residual(x)
        return r, math.sqrt(float(r @ r))

    r, norm = residual(q)
    previous, settled = math.inf, False
    for iteration in range(max_iterations + 1):
        if norm < EXACT_TOLERANCE:
            return q, norm, iteration, True
        if settled:
            return q, norm, iteration, False
        assert iteration < max_iterations, "the reference did not converge"
        Jp = reference_jacobian(solver, q)[:, passive]
        H, gradient = Jp.T @ Jp, Jp.T @ r
        H.flat[:: H.shape[0] + 1] *= 1.0 + 1e-12
        _, step, info = dposv(H, gradient)
        if info != 0:
            step = np.linalg.lstsq(Jp, r, rcond=1e-10)[0]
        step = -step
        step_norm = math.sqrt(float(step @ step))
        if math.sqrt(float(gradient @ gradient)) <= 1e-13 * (1.0 + norm) or step_norm < STEP_TOLERANCE:
            trial = q.copy()
            trial[passive] += step
            r_trial, trial_norm = residual(trial)
            if trial_norm < EXACT_TOLERANCE:
                return trial, trial_norm, iteration + 1, True
            return q, norm, iteration, False
        for _ in range(30):  # the line search
            trial = q.copy()
            trial[passive] += step
            r_trial, trial_norm = residual(trial)
            if trial_norm <= norm * (1.0 + 1e-6):
                break
            step, step_norm = 0.5 * step, 0.5 * step_norm
        q, r, norm = trial, r_trial, trial_norm
        rate = step_norm / previous
        settled = 0.0 < rate < 0.5 and step_norm * rate / (1.0 - rate) < STEP_TOLERANCE
        previous = step_norm
    raise AssertionError("unreachable")


def tilted_geometry(rng) -> object:
    """Random actuator tilts and offsets (the benchmark's): an over-constrained machine."""
    return PROTOTYPE.replace(
        drho=tuple(rng.uniform(-5e-3, 5e-3, 3)),
        dL=tuple(rng.uniform(-5e-3, 5e-3, 3)),
        axis_tilt=tuple(tuple(np.radians(rng.uniform(-0.3, 0.3, 2))) for _ in range(3)),
        axis_offset=tuple(tuple(rng.uniform(-5e-4, 5e-4, 2)) for _ in range(3)),
    )


def starts(solver, geometry, rng) -> np.ndarray:
    """PSS warm starts at the seven postures and random actuator values, and poorer starts."""
    rhos = np.array([commanded_actuators(geometry, name) for name in POSTURES])
    rhos = np.vstack([rhos, geometry.L + rng.uniform(geometry.rho_min, geometry.rho_max, (6, 3)) * 0.8])
    guesses = solver.initial_guesses(rhos)
    poor = guesses + rng.uniform(-3e-3, 3e-3, guesses.shape) * np.isin(np.arange(solver.model.nq), solver.chain.passive_v)
    return np.vstack([guesses, poor])


@pytest.mark.parametrize("case", ["prototype", "tilted-1", "tilted-2", "tilted-3"])
def test_closures_equal_the_previous_implementation(rng, case):
    geometry = PROTOTYPE if case == "prototype" else tilted_geometry(rng)
    solver = ClosureSolver(OrthoglideModel.from_geometry(geometry))
    q0s = starts(solver, geometry, rng)
    expected = [reference_close(solver, q0) for q0 in q0s]
    one = [solver.close(q0) for q0 in q0s]
    many = solver.close_many(q0s)
    assert any(not e[3] for e in expected) == (case != "prototype")  # least-squares closures where tilted
    assert any(e[2] >= 2 for e in expected)
    for (q, residual, iterations, exact), a, b in zip(expected, one, many):
        for result in (a, b):
            assert (result.iterations, result.exact) == (iterations, exact)
            assert abs(result.residual_m - residual) < 1e-15
            np.testing.assert_allclose(result.q, q, rtol=0, atol=1e-12)


def test_jacobian_equals_the_previous_formula_away_from_closure(rng):
    """Far from closure (welds turned by up to ~0.1 rad) the new weld rows are the previous
    ones: Jlog6 of the inverse is Jlog6 times the inverse adjoint."""
    geometry = tilted_geometry(rng)
    solver = ClosureSolver(OrthoglideModel.from_geometry(geometry), angle_weight=0.05)
    for q0 in starts(solver, geometry, rng)[:5]:
        q = q0 + rng.normal(0.0, 0.05, q0.shape)
        _, J = solver.evaluate(q)
        assert max(e.angle_rad for e in solver.loop_errors(q)) > 1e-2
        np.testing.assert_allclose(J, reference_jacobian(solver, q), rtol=0, atol=1e-13)
