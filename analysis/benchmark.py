"""Benchmark: closure solves, the generic alternative, the PSS closed form, sensitivity.

Every figure is measured in the same run, on one core; ratios are against a baseline
measured in the same process. Nothing here is asserted by a test.

* closure: posture solves per second of the full model (the seven postures of random
  geometries), with the package's solver (Gauss-Newton, Pinocchio Jacobians, PSS warm
  start), for six-parameter geometries and for geometries with actuator tilts and
  offsets (which take Gauss-Newton iterations);
* the generic path a user would otherwise take: ``scipy.optimize.least_squares`` on the
  same constraint residual with a finite-difference Jacobian, from the same start;
* the PSS closed form (eq. 4), vectorised over all postures at once;
* the implicit-function sensitivity of the twelve readings to all 30 geometric
  parameters, against central finite differences of full closed-chain solves;
* the elastostatic closure (VJM model, Newton on the KKT system) of the same
  over-constrained geometries (tilts and offsets), unloaded, against the rigid
  least-squares closure of the same postures; and the Cartesian stiffness matrix of the
  platform per posture;
* ``orthoglide design`` for 12 readings, and its exchange step with rank-one updates
  against the direct covariance formula (same start, same optimum);
* the start of ``orthoglide --help`` and ``orthoglide postures``: the import time that
  ``python -X importtime`` reports (sum of the self times, best of the repeats), against
  importing only what they cannot do without (argparse; numpy and Pinocchio);
* a Machine's geometry change written into its Pinocchio model, against building the
  model from the regenerated URDF; and the same for the elastostatic (VJM) model
  (``ElastostaticModel.set_geometry`` against a fresh ``ElastostaticModel``);
* the report's Monte Carlo: 1000 noisy experiments identified by one stacked
  Gauss-Newton, against one scipy ``least_squares`` per trial on the same trials;
* ``orthoglide report`` (default settings): as a command in a new process, from its start
  to its exit (imports included, with bytecode); and ``write_report`` in this process: its
  total time, each section's time, and the number of Pinocchio model builds (``pin.buildModelFromXML`` calls, and VJM models
  built in code by ``build_vjm``) and visual-geometry builds during it.

Usage: ``python -m analysis.benchmark [--geometries N] [--trials N] [--report default|quick|none] [--json]``
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import os
import platform
import re
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # one core, as the figures claim

import numpy as np  # noqa: E402
import pinocchio as pin  # noqa: E402
import scipy  # noqa: E402
import scipy.optimize  # noqa: E402

from orthoglide_pin import PROTOTYPE, ClosureSolver, Machine, OrthoglideModel  # noqa: E402
from orthoglide_pin.machine.elastostatics import ElastostaticModel  # noqa: E402
from orthoglide_pin.machine.gauges import full_model_readings  # noqa: E402
from orthoglide_pin.machine.geometry import PARAMETERS  # noqa: E402
from orthoglide_pin.machine.postures import POSTURES, commanded_actuators  # noqa: E402
from orthoglide_pin.machine.pss import PSSModel  # noqa: E402
from orthoglide_pin.machine.urdf import generate_urdf  # noqa: E402
from orthoglide_pin.machine.vjm import initial_guess, vjm_builds  # noqa: E402
from orthoglide_pin.report import QUICK, ReportSettings, write_report  # noqa: E402
from orthoglide_pin.study.batch_identification import identify_pss_batch  # noqa: E402
from orthoglide_pin.study.comparison import random_six_parameter_geometry, reachable_samples  # noqa: E402
from orthoglide_pin.study.covariance import sample_reading_noise  # noqa: E402
from orthoglide_pin.study.identification import identify_nonlinear  # noqa: E402
from orthoglide_pin.study.sensitivity import ReadingSensitivity  # noqa: E402


def machine() -> dict:
    cpu = platform.processor() or "unknown"
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return {
        "cpu": cpu,
        "cores": os.cpu_count(),
        "python": platform.python_version(),
        "pinocchio": pin.__version__,
        "numpy": np.__version__,
        "scipy": scipy.__version__,
    }


def random_geometries(rng: np.random.Generator, n: int, errors: bool):
    out = []
    for _ in range(n):
        g = random_six_parameter_geometry(rng, PROTOTYPE, 5e-3)
        if errors:
            g = g.replace(
                axis_tilt=tuple(tuple(np.radians(rng.uniform(-0.3, 0.3, 2))) for _ in range(3)),
                axis_offset=tuple(tuple(rng.uniform(-5e-4, 5e-4, 2)) for _ in range(3)),
            )
        out.append(g)
    return out


def _cases(geometries):
    return [(ClosureSolver(OrthoglideModel.from_geometry(g)), [commanded_actuators(g, p) for p in POSTURES]) for g in geometries]


def time_package(cases, repeat: int) -> tuple[float, float]:
    """Solves per second and mean iterations of the package's solver."""
    best, iterations, n = float("inf"), 0, 0
    for _ in range(repeat):
        t0 = time.perf_counter()
        iterations, n = 0, 0
        for solver, rhos in cases:
            for rho in rhos:
                iterations += solver.solve(rho).iterations
                n += 1
        best = min(best, time.perf_counter() - t0)
    return n / best, iterations / n


def time_package_many(cases, repeat: int, grid: int = 4) -> tuple[float, float]:
    """Solves per second at the model validation's samples of each geometry (a ``grid``^3 box
    and the seven postures): one ``solve`` per sample, and all at once (``solve_many``)."""
    samples = [(solver, reachable_samples(solver.omodel.geometry, grid)[0]) for solver, _ in cases]
    n = sum(len(rhos) for _, rhos in samples)
    one, many = _one_and_many(samples, repeat)
    return n / one, n / many


def _one_and_many(cases, repeat: int) -> tuple[float, float]:
    """Best seconds of ``(solver, inputs)`` cases solved one input at a time (``solve``), then
    all of a solver's inputs at once (``solve_many``), best of ``repeat``."""
    one = many = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        for solver, inputs in cases:
            for x in inputs:
                solver.solve(x)
        t1 = time.perf_counter()
        for solver, inputs in cases:
            solver.solve_many(inputs)
        one, many = min(one, t1 - t0), min(many, time.perf_counter() - t1)
    return one, many


def time_generic(cases, warm_start: bool = True) -> tuple[float, float]:
    """Solves per second of scipy least_squares (2-point Jacobian) on the same residual,
    and the largest configuration difference from the package's answer [rad or m].

    ``warm_start``: start from the package's PSS warm start (the conservative
    comparison); otherwise from the assembled nominal Zero configuration (all passive
    joints zero), as a user without the PSS solution would.
    """
    t0 = time.perf_counter()
    n, worst = 0, 0.0
    answers = []
    for solver, rhos in cases:
        passive = solver.omodel.passive
        for rho in rhos:
            q = solver.initial_guess(rho) if warm_start else np.zeros(solver.model.nq)
            q[solver.omodel.actuated] = rho - PROTOTYPE.L

            def residual(x, q=q, solver=solver, passive=passive):
                q[passive] = x
                return solver.residual(q).copy()

            fit = scipy.optimize.least_squares(residual, q[passive].copy(), jac="2-point", xtol=1e-15, ftol=1e-15, gtol=1e-15)
            answers.append((solver, rho, fit.x))
            n += 1
    elapsed = time.perf_counter() - t0
    for solver, rho, x in answers:
        worst = max(worst, float(np.max(np.abs(solver.solve(rho).q[solver.omodel.passive] - x))))
    return n / elapsed, worst


def time_pss(geometries, repeat: int) -> float:
    """Postures per second of the vectorised PSS direct kinematics (1,400 postures of the
    actuator box at once, per geometry)."""
    grid = PROTOTYPE.L + np.random.default_rng(1).uniform(PROTOTYPE.rho_min, PROTOTYPE.rho_max, (len(POSTURES) * 200, 3))
    models = [PSSModel.from_geometry(g) for g in geometries]
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        for m in models:
            m.direct_kinematics(grid)
        best = min(best, time.perf_counter() - t0)
    return len(models) * grid.shape[0] / best


def time_elastostatic(cases, repeat: int) -> dict:
    """Elastostatic closures per second (unloaded, PSS warm start) and stiffness matrices per posture.

    The same geometries and postures as the rigid rows; every solve starts from the PSS
    warm start with the springs at zero, as the rigid closure does.
    """
    models = [(ElastostaticModel(solver.omodel.geometry), rhos) for solver, rhos in cases]
    best, iterations, n = float("inf"), 0, 0
    for _ in range(repeat):
        t0 = time.perf_counter()
        iterations, n = 0, 0
        results = []
        for model, rhos in models:
            for rho in rhos:
                result = model.solve(rho)
                iterations += result.equilibrium.iterations
                n += 1
                results.append((model, result))
        best = min(best, time.perf_counter() - t0)
    best_k = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        for model, result in results:
            model.stiffness(result)
        best_k = min(best_k, time.perf_counter() - t0)
    energy = max(result.elastic_energy_J for _, result in results)
    # the equilibria alone from the same starts: one solve at a time, then stacked (solve_many)
    starts = [(model.solver, np.array([initial_guess(model.vjm, rho) for rho in rhos])) for model, rhos in models]
    best_one, best_many = _one_and_many(starts, repeat)
    return {
        "rate": n / best,
        "iterations": iterations / n,
        "stiffness_ms": 1e3 * best_k / n,
        "max_energy_J": energy,
        "solver_rate": n / best_one,
        "stacked_rate": n / best_many,
    }


def time_sensitivity(geometry, eps: float = 1e-6) -> dict:
    names = tuple(PARAMETERS)
    t0 = time.perf_counter()
    S = ReadingSensitivity(geometry)
    J = S.jacobian(names)
    t_ift = time.perf_counter() - t0
    t0 = time.perf_counter()
    cols = []
    for name in names:
        v = geometry.parameter(name)
        plus = full_model_readings(geometry.with_parameter(name, v + eps)).readings
        minus = full_model_readings(geometry.with_parameter(name, v - eps)).readings
        cols.append((plus - minus) / (2 * eps))
    t_fd = time.perf_counter() - t0
    return {"ift_s": t_ift, "fd_s": t_fd, "max_difference": float(np.max(np.abs(J - np.stack(cols, 1)))), "parameters": len(names)}


def time_design(readings: int = 12) -> dict:
    """``orthoglide design`` for the prototype (params criterion), and its exchange step with the
    direct covariance formula instead of the rank-one update (same start, same answer)."""
    from orthoglide_pin.study import design as d
    from orthoglide_pin.study.feasibility import GaugeLimits

    t0 = time.perf_counter()
    result = d.design_protocol(PROTOTYPE, readings)
    total = time.perf_counter() - t0
    sensitivity = ReadingSensitivity(PROTOTYPE)
    names = result.assessment.parameters
    candidates = d.build_candidates(sensitivity, names, GaugeLimits())
    criterion = d.Criterion("params", 0.01)
    start = d.greedy(candidates, readings, criterion)
    times, values = [], []
    for swap in (d.swap_values, d.direct_swap_values):
        t0 = time.perf_counter()
        values.append(d.exchange(candidates, start, criterion, swap).value)
        times.append(time.perf_counter() - t0)
    return {
        "total_s": total,
        "max_std_mm": max(result.assessment.std.values()),
        "candidates": result.candidates,
        "exchange_s": times[0],
        "exchange_direct_s": times[1],
        "same_value": abs(values[0] - values[1]) <= 1e-9 * abs(values[1]),
    }


def import_time(argv: tuple[str, ...], repeat: int) -> float:
    """Import time [s] of ``python -X importtime ARGV`` (sum of the self times), best of ``repeat`` runs.

    With bytecode, as an installed package has it (pip compiles it at install): the runs
    write and read it in a temporary cache (``PYTHONPYCACHEPREFIX``), whatever
    ``PYTHONDONTWRITEBYTECODE`` says; without it, every run compiles the package's
    modules again (0.09 s of the 0.34 s ``orthoglide postures`` took on 2026-12-21).
    """
    root = Path(__file__).resolve().parents[1]
    best = float("inf")
    with tempfile.TemporaryDirectory() as cache:
        env = {**os.environ, "PYTHONPATH": str(root), "PYTHONPYCACHEPREFIX": cache}
        env.pop("PYTHONDONTWRITEBYTECODE", None)
        for _ in range(max(repeat, 1) + 1):  # the first run writes the bytecode
            command = [sys.executable, "-X", "importtime", *argv]
            done = subprocess.run(command, capture_output=True, text=True, cwd=root, env=env, check=True)
            best = min(best, sum(int(t) for t in re.findall(r"import time:\s+(\d+) \|", done.stderr)) * 1e-6)
    return best


#: The third-party packages the report's modules import (its floor: what no change here can save).
REPORT_LIBRARIES = "numpy, pinocchio, scipy.optimize, matplotlib.figure, markdown_it, meshcat"


def time_start(repeat: int) -> dict:
    """Import times [s] of ``orthoglide --help``, ``orthoglide postures`` and the report's modules, and of their floors."""
    return {
        "help": import_time(("-m", "orthoglide_pin", "--help"), repeat),
        "help_floor": import_time(("-c", "import argparse"), repeat),
        "postures": import_time(("-m", "orthoglide_pin", "postures"), repeat),
        "postures_floor": import_time(("-c", "import numpy, pinocchio"), repeat),
        "report": import_time(("-c", "import orthoglide_pin.report.report, orthoglide_pin.viewer"), repeat),
        "report_floor": import_time(("-c", f"import {REPORT_LIBRARIES}"), repeat),
    }


def _time_update(update, build, geometries, repeat: int) -> dict:
    """Seconds per geometry change by ``update(g)`` (in place) and by ``build(g)``, best of ``repeat``."""
    best = {"update_s": float("inf"), "build_s": float("inf")}
    for _ in range(repeat):
        for key, change in (("update_s", update), ("build_s", build)):
            t0 = time.perf_counter()
            for g in geometries:
                change(g)
            best[key] = min(best[key], (time.perf_counter() - t0) / len(geometries))
    return best


def time_machine_update(geometries, repeat: int) -> dict:
    """Seconds per geometry change: in place (Machine.set_geometry) and by a URDF rebuild."""
    return _time_update(Machine(PROTOTYPE).set_geometry, OrthoglideModel.from_geometry, geometries, repeat)


def time_vjm_update(geometries, repeat: int) -> dict:
    """Seconds per geometry change of the elastostatic model: in place and by a fresh build."""
    return _time_update(ElastostaticModel(PROTOTYPE).set_geometry, ElastostaticModel, geometries, repeat)


def time_sensitivity_update(geometries, repeat: int) -> dict:
    """Seconds per geometry change of the reading sensitivity model: its URDF's numbers written
    in place (``ReadingSensitivity.set_geometry``), and through its URDF text, generated then
    parsed by ``UrdfKinematicsUpdate.write`` (the way before 2026-12-21) as ``build_s``."""
    moved = ReadingSensitivity(PROTOTYPE)
    sens = moved.sens
    anchors = [name.split("~") for name in sens.constraint_names]

    def through_text(geometry) -> None:
        moved._update.write(generate_urdf(geometry, sensitivity=True), sens.constraints, anchors)

    return _time_update(moved.set_geometry, through_text, geometries, repeat)


def time_monte_carlo(trials: int, seed: int, sigma_mm: float = 0.01) -> dict:
    """The report's Monte Carlo on the same noisy trials: batched fit and scipy per trial."""
    rng = np.random.default_rng(seed)
    truth = random_six_parameter_geometry(rng, PROTOTYPE, 1e-3)
    noisy = Machine(truth).readings().readings + sample_reading_noise(rng, sigma_mm * 1e-3, trials)
    t0 = time.perf_counter()
    batch = identify_pss_batch(noisy, "all", start=PROTOTYPE, tolerance=1e-12)
    t_batch = time.perf_counter() - t0
    t0 = time.perf_counter()
    one = [identify_nonlinear(y, "all", start=PROTOTYPE, model="pss", tolerance=1e-12, method="lm") for y in noisy]
    t_scipy = time.perf_counter() - t0
    estimates = np.array([list(r.parameters.values()) for r in one])
    return {
        "trials": trials,
        "batch_s": t_batch,
        "scipy_s": t_scipy,
        "max_difference_mm": float(np.max(np.abs(estimates - batch.parameters)) * 1e3),
        "iterations": float(batch.iterations.mean()),
    }


def time_full_model_fits() -> dict:
    """CPU time of the full model's nonlinear fits of the report's paper identification
    (experiments 2 and 3, sets all, rho, L, from the nominal geometry, on one machine each):
    scipy's least_squares (the default) and the Gauss-Newton of ``method="gauss-newton"``, one after the other."""
    from orthoglide_pin.study.paper_data import experiment_readings

    cases = [(experiment_readings(e) * 1e-3, spec) for e in (2, 3) for spec in ("all", "rho", "L")]
    out = {}
    for method in ("gauss-newton", "lm"):
        machine = Machine(PROTOTYPE)
        t0 = time.process_time()
        out[method] = [identify_nonlinear(y, spec, start=PROTOTYPE, tolerance=1e-12, machine=machine, method=method) for y, spec in cases]
        out[f"{method}_s"] = time.process_time() - t0
    difference = max(max(abs(a.parameters[n] - b.parameters[n]) for n in a.parameters) for a, b in zip(out["gauss-newton"], out["lm"]))
    return {"fits": len(cases), "gn_s": out["gauss-newton_s"], "lm_s": out["lm_s"], "max_difference_mm": difference * 1e3}


def time_report(settings: ReportSettings, folder: Path | None = None) -> dict:
    """``orthoglide report`` on the prototype: total and per-section seconds, model builds."""
    counts = {"model": 0, "visual": 0}
    build_model, build_visual = pin.buildModelFromXML, pin.buildGeomFromUrdfString

    def counted_model(*args, **kwargs):
        counts["model"] += 1
        return build_model(*args, **kwargs)

    def counted_visual(*args, **kwargs):
        counts["visual"] += 1
        return build_visual(*args, **kwargs)

    pin.buildModelFromXML, pin.buildGeomFromUrdfString = counted_model, counted_visual
    vjm_before = vjm_builds()
    try:
        with tempfile.TemporaryDirectory(dir=folder) as tmp, _machines_studied() as machines:
            t0 = time.perf_counter()
            out = write_report(Path(tmp) / "report", PROTOTYPE, settings=settings, stream=io.StringIO())
            total = time.perf_counter() - t0
            sections = json.loads((out / "report.json").read_text())["sections"]
    finally:
        pin.buildModelFromXML, pin.buildGeomFromUrdfString = build_model, build_visual
    return {
        "total_s": total,
        "model_builds": counts["model"],
        "vjm_builds": vjm_builds() - vjm_before,
        "visual_builds": counts["visual"],
        "machines": len(machines["rigid"]),
        "elastic_machines": len(machines["elastic"]),
        "sections": sections,
    }


def time_report_command(quick: bool, folder: Path | None = None) -> dict:
    """``orthoglide report`` as a user runs it: a new process, imports included, with bytecode.

    Wall and CPU seconds [s] of the whole process (``resource`` counts the child's CPU).
    A first process imports what the report and its meshcat server import, writing their
    bytecode into a temporary cache (``PYTHONPYCACHEPREFIX``), as pip does at install:
    with a cache of its own, Python reads no other bytecode, not even the libraries'.
    """
    root = Path(__file__).resolve().parents[1]
    modules = "import orthoglide_pin.cli, orthoglide_pin.report.report, orthoglide_pin.viewer, orthoglide_pin.meshcat_server"
    with tempfile.TemporaryDirectory(dir=folder) as tmp:
        env = {**os.environ, "PYTHONPATH": str(root), "PYTHONPYCACHEPREFIX": str(Path(tmp) / "pycache")}
        env.pop("PYTHONDONTWRITEBYTECODE", None)
        subprocess.run([sys.executable, "-c", modules], env=env, check=True)
        command = [sys.executable, "-m", "orthoglide_pin", "report", "--out", str(Path(tmp) / "report")] + (["--quick"] if quick else [])
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        t0 = time.perf_counter()
        subprocess.run(command, env=env, check=True, capture_output=True)
        wall = time.perf_counter() - t0
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return {"wall_s": wall, "cpu_s": cpu}


@contextlib.contextmanager
def _machines_studied():
    """The distinct machines a run's models are made to describe, by kind of model.

    A machine is a geometry (with its stiffness model) and, for the elastostatic model, the
    factors on its springs. They are recorded where a model is built for one or moved to
    one (``Machine``, ``ReadingSensitivity``, ``ElastostaticModel``: ``__init__`` and
    ``set_geometry``), so code that writes a model in place by other means is not seen:
    the counts are lower bounds.
    """
    seen: dict[str, set] = {"rigid": set(), "elastic": set()}
    patched = []

    def record(cls, method: str, kind: str) -> None:
        original = getattr(cls, method)

        def wrapper(self, *args, **kwargs):
            original(self, *args, **kwargs)
            seen[kind].add((self.vjm.geometry, self.vjm.factors) if kind == "elastic" else self.geometry)

        setattr(cls, method, wrapper)
        patched.append((cls, method, original))

    for cls, kind in ((Machine, "rigid"), (ReadingSensitivity, "rigid"), (ElastostaticModel, "elastic")):
        for method in ("__init__", "set_geometry"):
            record(cls, method, kind)
    try:
        yield seen
    finally:
        for cls, method, original in patched:
            setattr(cls, method, original)


def run(
    geometries: int = 20,
    repeat: int = 5,
    seed: int = 0,
    quiet: bool = True,
    trials: int = 1000,
    report: str = "default",
    report_folder: Path | None = None,
) -> dict:
    rng = np.random.default_rng(seed)
    six = _cases(random_geometries(rng, geometries, errors=False))
    err = _cases(random_geometries(rng, geometries, errors=True))
    rate_six, it_six = time_package(six, repeat)
    rate_err, it_err = time_package(err, repeat)
    one_err, many_err = time_package_many(err, repeat)
    generic_six, diff_six = time_generic(six)
    generic_err, diff_err = time_generic(err)
    cold_err, diff_cold = time_generic(err, warm_start=False)
    pss_rate = time_pss([s.omodel.geometry for s, _ in six], repeat)
    sens = time_sensitivity(six[0][0].omodel.geometry)
    elastic = time_elastostatic(err, repeat)
    design = time_design()
    start = time_start(repeat)
    update = time_machine_update([s.omodel.geometry for s, _ in err], repeat)
    vjm_update = time_vjm_update([s.omodel.geometry for s, _ in err], repeat)
    sensitivity_update = time_sensitivity_update([s.omodel.geometry for s, _ in err], repeat)
    mc = time_monte_carlo(trials, seed)
    fits = time_full_model_fits()
    rows = [
        {"what": "closure, six-parameter geometries (package)", "value": rate_six, "unit": "solves/s", "note": f"{it_six:.2f} iterations"},
        {
            "what": "closure, six-parameter geometries (scipy least_squares, FD Jacobian)",
            "value": generic_six,
            "unit": "solves/s",
            "note": f"package is {rate_six / generic_six:.0f}x faster; answers differ by {diff_six:.1e}",
        },
        {"what": "closure, with tilts and offsets (package)", "value": rate_err, "unit": "solves/s", "note": f"{it_err:.2f} iterations"},
        {
            "what": "closure, tilts and offsets, 4^3 + 7 validation samples, one solve each",
            "value": one_err,
            "unit": "solves/s",
            "note": "the samples of a geometry in the model validation",
        },
        {
            "what": "closure, tilts and offsets, 4^3 + 7 validation samples, solve_many",
            "value": many_err,
            "unit": "solves/s",
            "note": f"{many_err / one_err:.1f}x one solve each (side by side: the linear algebra stacked)",
        },
        {
            "what": "closure, with tilts and offsets (scipy least_squares, FD Jacobian)",
            "value": generic_err,
            "unit": "solves/s",
            "note": f"package is {rate_err / generic_err:.0f}x faster; answers differ by {diff_err:.1e}",
        },
        {
            "what": "closure, with tilts and offsets (scipy, from the nominal Zero configuration)",
            "value": cold_err,
            "unit": "solves/s",
            "note": f"package is {rate_err / cold_err:.0f}x faster; answers differ by {diff_cold:.1e}",
        },
        {
            "what": "PSS closed form, vectorised",
            "value": pss_rate,
            "unit": "postures/s",
            "note": f"{pss_rate / rate_six:.0f}x the full model (six parameters)",
        },
        {
            "what": f"sensitivity of 12 readings to {sens['parameters']} parameters (implicit function)",
            "value": sens["ift_s"] * 1e3,
            "unit": "ms",
            "note": "model build included",
        },
        {
            "what": f"same by central finite differences ({2 * sens['parameters']} x 7 solves)",
            "value": sens["fd_s"] * 1e3,
            "unit": "ms",
            "note": f"{sens['fd_s'] / sens['ift_s']:.0f}x slower; largest difference {sens['max_difference']:.1e}",
        },
        {
            "what": "elastostatic closure, with tilts and offsets, unloaded (package, KKT Newton)",
            "value": elastic["rate"],
            "unit": "solves/s",
            "note": f"{elastic['iterations']:.2f} iterations; {rate_err / elastic['rate']:.1f}x the time of the rigid "
            f"least-squares closure of the same postures; preload energy up to {elastic['max_energy_J']:.1e} J",
        },
        {
            "what": "elastostatic equilibria of the same postures stacked (ElastostaticSolver.solve_many)",
            "value": elastic["stacked_rate"],
            "unit": "solves/s",
            "note": f"{elastic['stacked_rate'] / elastic['solver_rate']:.2f}x the rate of ElastostaticSolver.solve one at a time "
            f"from the same starts ({elastic['solver_rate']:.0f}/s; equilibria only, no internal forces)",
        },
        {
            "what": "Cartesian stiffness matrix of the platform (6x6, at an equilibrium)",
            "value": elastic["stiffness_ms"],
            "unit": "ms/posture",
            "note": "one KKT solve with six right-hand sides",
        },
        {
            "what": "orthoglide design, 12 readings, params criterion (target < 10 s)",
            "value": design["total_s"],
            "unit": "s",
            "note": f"{design['candidates']} feasible candidates; largest std {design['max_std_mm']:.3f} mm; model build included",
        },
        {
            "what": "  its Fedorov exchange from the greedy start (rank-one updates)",
            "value": design["exchange_s"],
            "unit": "s",
            "note": f"{design['exchange_direct_s'] / design['exchange_s']:.1f}x faster than the direct formula "
            f"({design['exchange_direct_s']:.2f} s); same optimum: {design['same_value']}",
        },
        {
            "what": "orthoglide --help, import time (python -X importtime; target < 0.3 s)",
            "value": start["help"],
            "unit": "s",
            "note": f"{start['help'] / start['help_floor']:.1f}x importing argparse alone ({start['help_floor']:.3f} s)",
        },
        {
            "what": "orthoglide postures, import time (python -X importtime; target < 0.3 s)",
            "value": start["postures"],
            "unit": "s",
            "note": f"{start['postures'] / start['postures_floor']:.2f}x importing numpy and pinocchio alone "
            f"({start['postures_floor']:.3f} s; the package's share {start['postures'] - start['postures_floor']:.3f} s)",
        },
        {
            "what": "the report's modules (and the viewer), import time (python -X importtime)",
            "value": start["report"],
            "unit": "s",
            "note": f"importing the libraries alone ({REPORT_LIBRARIES}): {start['report_floor']:.3f} s; "
            f"the package's share {start['report'] - start['report_floor']:.3f} s",
        },
        {
            "what": "geometry change, Machine in place (placements, inertias, anchors)",
            "value": update["update_s"] * 1e3,
            "unit": "ms",
            "note": f"{update['build_s'] / update['update_s']:.1f}x faster than a build from the URDF",
        },
        {
            "what": "geometry change, model built from the regenerated URDF",
            "value": update["build_s"] * 1e3,
            "unit": "ms",
            "note": "with visual geometry, as OrthoglideModel.from_geometry does",
        },
        {
            "what": "geometry change, elastostatic (VJM) model in place (placements, inertias, anchors, springs)",
            "value": vjm_update["update_s"] * 1e3,
            "unit": "ms",
            "note": f"{vjm_update['build_s'] / vjm_update['update_s']:.1f}x faster than a fresh ElastostaticModel "
            f"({vjm_update['build_s'] * 1e3:.2f} ms)",
        },
        {
            "what": "geometry change, reading sensitivity model in place (its URDF's numbers, no text)",
            "value": sensitivity_update["update_s"] * 1e3,
            "unit": "ms",
            "note": f"{sensitivity_update['build_s'] / sensitivity_update['update_s']:.1f}x faster than generating and parsing "
            f"its URDF text ({sensitivity_update['build_s'] * 1e3:.2f} ms)",
        },
        {
            "what": f"Monte Carlo, {mc['trials']} noisy experiments identified (stacked Gauss-Newton)",
            "value": mc["batch_s"],
            "unit": "s",
            "note": f"{mc['scipy_s'] / mc['batch_s']:.0f}x faster; {mc['iterations']:.1f} iterations per trial",
        },
        {
            "what": f"Monte Carlo, same {mc['trials']} trials, one scipy least_squares each",
            "value": mc["scipy_s"],
            "unit": "s",
            "note": f"estimates differ by {mc['max_difference_mm']:.1e} mm (scipy's stopping test)",
        },
        {
            "what": f"full-model fits of the paper's data ({fits['fits']}, the report's), method=\"gauss-newton\", CPU",
            "value": fits["gn_s"],
            "unit": "s",
            "note": f"{fits['lm_s'] / fits['gn_s']:.1f}x faster than scipy least_squares, the default ({fits['lm_s']:.2f} s); "
            f"estimates differ by {fits['max_difference_mm']:.1e} mm (scipy's stopping test)",
        },
    ]
    if report != "none":
        settings = QUICK if report == "quick" else ReportSettings()
        rep = time_report(settings, report_folder)
        command = time_report_command(report == "quick", report_folder)
        slowest = sorted(rep["sections"], key=lambda s: -s["seconds"])[:3]
        rows += [
            {
                "what": f"orthoglide report ({report} settings) as a command, from its start to its exit",
                "value": command["wall_s"],
                "unit": "s",
                "note": f"{command['cpu_s']:.2f} s CPU; a new process, imports included (with bytecode)",
            },
            {
                "what": f"orthoglide report ({report} settings), write_report in this process",
                "value": rep["total_s"],
                "unit": "s",
                "note": "slowest sections: " + ", ".join(f"{s['name']} {s['seconds']:.2f} s" for s in slowest),
            },
            {
                "what": "Pinocchio model builds during the report",
                "value": rep["model_builds"],
                "unit": "builds",
                "note": f"{rep['visual_builds']} visual-geometry build(s); {rep['machines']} distinct geometries studied with them",
            },
            {
                "what": "VJM (elastostatic) model builds during the report",
                "value": rep["vjm_builds"],
                "unit": "builds",
                "note": f"built in code, not from URDF; {rep['elastic_machines']} distinct (geometry, spring factors) studied",
            },
        ]
    result = {"machine": machine(), "geometries": geometries, "postures_per_geometry": len(POSTURES), "rows": rows}
    if not quiet:
        print(format_table(result))
    return result


def format_table(result: dict) -> str:
    m = result["machine"]
    lines = [
        f"machine: {m['cpu']}, {m['cores']} cores (one used); Python {m['python']}, pin {m['pinocchio']}, "
        f"numpy {m['numpy']}, scipy {m['scipy']}",
        f"{result['geometries']} random geometries x {result['postures_per_geometry']} postures",
        "",
        f"| {'measurement':72} | {'value':>12} | {'unit':10} | note |",
        f"|{'-' * 74}|{'-' * 14}|{'-' * 12}|------|",
    ]
    for r in result["rows"]:
        lines.append(f"| {r['what']:72} | {r['value']:12.4g} | {r['unit']:10} | {r['note']} |")
    return "\n".join(lines)


def closures_in_cpu_time(geometries: int, repeat: int, seed: int = 0) -> dict:
    """The rigid and elastostatic closure rows (tilts and offsets, the same geometries and
    postures as :func:`run`) in CPU time of this process (``time.process_time``, best of
    ``repeat``): on cores shared with other jobs the wall clock measures the scheduler."""
    rng = np.random.default_rng(seed)
    random_geometries(rng, geometries, errors=False)  # the six-parameter set run() draws first
    cases = _cases(random_geometries(rng, geometries, errors=True))
    models = [(ElastostaticModel(solver.omodel.geometry), rhos) for solver, rhos in cases]

    def best(solve_all) -> float:
        times = []
        for _ in range(repeat):
            t0 = time.process_time()
            solve_all()
            times.append(time.process_time() - t0)
        return min(times)

    results = [(model, model.solve(rho)) for model, rhos in models for rho in rhos]
    rigid = best(lambda: [solver.solve(rho) for solver, rhos in cases for rho in rhos])
    elastic = best(lambda: [model.solve(rho) for model, rhos in models for rho in rhos])
    stiffness = best(lambda: [model.stiffness(result) for model, result in results])
    n = len(results)
    return {
        "rigid_solves_per_s": n / rigid,
        "elastostatic_solves_per_s": n / elastic,
        "elastostatic_over_rigid_time": elastic / rigid,
        "elastostatic_iterations": float(np.mean([r.equilibrium.iterations for _, r in results])),
        "stiffness_ms_per_posture": 1e3 * stiffness / n,
    }


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0], formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    parser.add_argument("--geometries", type=int, default=20, help="random geometries per timed case")
    parser.add_argument("--repeat", type=int, default=5, help="repeats of each timing (the best is kept)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the random geometries")
    parser.add_argument("--json", action="store_true", help="print one JSON object (times in s, ratios)")
    parser.add_argument("--trials", type=int, default=1000, help="Monte Carlo trials (noisy experiments identified)")
    parser.add_argument(
        "--report", choices=("default", "quick", "none"), default="default", help="time orthoglide report with these settings"
    )
    parser.add_argument(
        "--closures-cpu-time",
        action="store_true",
        help="only the rigid and elastostatic closure rows and the stiffness matrix, in CPU time of this process",
    )
    args = parser.parse_args(argv)
    if args.trials < 1 or args.geometries < 1 or args.repeat < 1:
        parser.error("--trials, --geometries and --repeat must be at least 1")
    if args.closures_cpu_time:
        cpu = closures_in_cpu_time(args.geometries, args.repeat, args.seed)
        if args.json:
            print(json.dumps(cpu))
        else:
            print(
                f"CPU time, {args.geometries} geometries with tilts and offsets x {len(POSTURES)} postures: "
                f"rigid closure {cpu['rigid_solves_per_s']:.0f} solves/s; elastostatic closure "
                f"{cpu['elastostatic_solves_per_s']:.0f} solves/s ({cpu['elastostatic_iterations']:.2f} iterations, "
                f"{cpu['elastostatic_over_rigid_time']:.2f}x the rigid time); stiffness matrix "
                f"{cpu['stiffness_ms_per_posture']:.3f} ms/posture"
            )
        return 0
    result = run(args.geometries, args.repeat, args.seed, quiet=args.json, trials=args.trials, report=args.report)
    if args.json:
        print(json.dumps(result))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
