"""``orthoglide report``: the whole study of one geometry, as Markdown, HTML, JSON and PNGs.

The report is built in a temporary folder beside the target and renamed into place at
the end: an interrupted run leaves no half report, and an older report is replaced only
once the new one is complete.
"""

from __future__ import annotations

import html
import json
import math
import os
import re
import shutil
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import OrthoglideError
from ..machine.closure import ClosureSolver
from ..machine.gauges import READINGS, full_model_readings
from ..machine.geometry import (
    ERROR_PARAMETERS,
    PARAMETERS,
    SIX_PARAMETERS,
    Geometry,
    dump_geometry,
    from_boundary,
    parameter_unit,
    to_boundary,
)
from ..machine.model import OrthoglideModel
from ..machine.postures import solve_postures, tcp_position
from ..machine.pss import PSSModel
from ..study.comparison import beyond_assumptions, six_parameter_agreement
from ..study.covariance import check_sigma, least_squares_covariance, sample_reading_noise
from ..study.identifiability import analyse, describe_direction, scale_to_boundary_units
from ..study.identification import identify_linear, identify_nonlinear
from ..study.paper_data import DIFFERENCES, difference_matrix, experiment_differences, experiment_readings
from ..study.reproduction import section_3_4, table1, table2_and_3
from ..study.sensitivity import ReadingSensitivity, analytic_jacobian, resolve_parameters


@dataclass(frozen=True)
class ReportSettings:
    """How much work the report does (the defaults take about a minute on 2 cores)."""

    samples: int = 20  # random six-parameter geometries for the validation
    grid: int = 4  # actuator values per axis of the validation grid
    workspace_grid: int = 33  # points per axis of the TCP-difference maps
    monte_carlo_trials: int = 1000
    seed: int = 0
    viewer: bool = True  # write the meshcat page of the postures


QUICK = ReportSettings(samples=2, grid=2, workspace_grid=5, monte_carlo_trials=40, viewer=False)


class _Doc:
    """Blocks rendered both as Markdown and as HTML."""

    def __init__(self) -> None:
        self.blocks: list[tuple] = []

    def h(self, level: int, text: str) -> None:
        self.blocks.append(("h", level, text))

    def p(self, text: str) -> None:
        self.blocks.append(("p", text))

    def table(self, header: list[str], rows: list[list]) -> None:
        self.blocks.append(("table", header, rows))

    def img(self, path: str, caption: str) -> None:
        self.blocks.append(("img", path, caption))

    def code(self, text: str) -> None:
        self.blocks.append(("code", text))

    def markdown(self) -> str:
        out = []
        for b in self.blocks:
            if b[0] == "h":
                out.append("#" * b[1] + " " + b[2])
            elif b[0] == "p":
                out.append(b[1])
            elif b[0] == "table":
                out.append("| " + " | ".join(b[1]) + " |")
                out.append("|" + "---|" * len(b[1]))
                out.extend("| " + " | ".join(_cell(c) for c in row) + " |" for row in b[2])
            elif b[0] == "img":
                out.append(f"![{b[2]}]({b[1]})\n\n*{b[2]}*")
            elif b[0] == "code":
                out.append("```\n" + b[1].rstrip() + "\n```")
            out.append("")
        return "\n".join(out)

    def html(self, title: str) -> str:
        out = [
            "<!DOCTYPE html><html><head><meta charset='utf-8'>",
            f"<title>{html.escape(title)}</title>",
            "<style>body{font-family:sans-serif;max-width:1100px;margin:2em auto;padding:0 1em;line-height:1.4}"
            "table{border-collapse:collapse;margin:0.5em 0 1em}td,th{border:1px solid #bbb;padding:2px 6px;"
            "font-size:13px;text-align:right}th{background:#eee}img{max-width:100%}pre{background:#f4f4f4;padding:0.5em}"
            "figcaption{font-style:italic;font-size:13px}</style></head><body>",
        ]
        for b in self.blocks:
            if b[0] == "h":
                out.append(f"<h{b[1]}>{html.escape(b[2])}</h{b[1]}>")
            elif b[0] == "p":
                out.append(f"<p>{_inline(b[1])}</p>")
            elif b[0] == "table":
                out.append("<table><tr>" + "".join(f"<th>{html.escape(h)}</th>" for h in b[1]) + "</tr>")
                out.extend("<tr>" + "".join(f"<td>{html.escape(_cell(c))}</td>" for c in row) + "</tr>" for row in b[2])
                out.append("</table>")
            elif b[0] == "img":
                out.append(
                    f"<figure><img src='{html.escape(b[1])}' alt='{html.escape(b[2])}'>"
                    f"<figcaption>{html.escape(b[2])}</figcaption></figure>"
                )
            elif b[0] == "code":
                out.append(f"<pre>{html.escape(b[1])}</pre>")
        out.append("</body></html>")
        return "\n".join(out)


def _inline(text: str) -> str:
    # `code` spans and [text](link) links, the only inline Markdown the report writes.
    text = html.escape(text)
    text = re.sub(r"`([^`]+)`", r"<code>\1</code>", text)
    return re.sub(r"\[([^\]]+)\]\(([^)]+)\)", r"<a href='\2'>\1</a>", text)


def _cell(value) -> str:
    if isinstance(value, float):
        if value == 0.0:
            return "0"
        if not math.isfinite(value):
            return "-"
        return f"{value:.3g}" if abs(value) < 1e-3 or abs(value) >= 1e4 else f"{value:.4f}".rstrip("0").rstrip(".")
    return str(value)


class _Progress:
    def __init__(self, total: int, stream=None) -> None:
        self.total, self.k, self.stream = total, 0, stream if stream is not None else sys.stderr

    def step(self, label: str, work: Callable):
        self.k += 1
        start = time.perf_counter()
        print(f"[{self.k}/{self.total}] {label} ...", file=self.stream, end="", flush=True)
        result = work()
        print(f" {time.perf_counter() - start:.1f} s", file=self.stream, flush=True)
        return result


def write_report(
    out: str | Path,
    geometry: Geometry,
    sigma_mm: float = 0.01,
    force: bool = False,
    settings: ReportSettings = ReportSettings(),
    geometry_source: str = "built-in prototype",
    stream=None,
) -> Path:
    """Write the report folder ``out``; refuse an existing one unless ``force``.

    Raises:
        OrthoglideError: existing folder without ``force``, unwritable parent, bad sigma.
    """
    check_sigma(sigma_mm)
    out = Path(out)
    if out.exists() and not force:
        raise OrthoglideError(f"refusing to write into the existing {out} (use --force)")
    parent = out.parent if str(out.parent) else Path(".")
    if not parent.is_dir() or not os.access(parent, os.W_OK):
        raise OrthoglideError(f"cannot write {out}: folder {parent} is missing or not writable")
    tmp = parent / f".{out.name}.partial-{os.getpid()}"
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.mkdir()
    try:
        _build(tmp, geometry, sigma_mm, settings, geometry_source, stream)
        if out.exists():
            backup = parent / f".{out.name}.old-{os.getpid()}"
            os.replace(out, backup)
            os.replace(tmp, out)
            shutil.rmtree(backup, ignore_errors=True)
        else:
            os.replace(tmp, out)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return out


def _mm(x) -> list[float]:
    return [float(v) * 1e3 for v in np.atleast_1d(x)]


def _build(folder: Path, geometry: Geometry, sigma_mm: float, settings: ReportSettings, source: str, stream) -> None:
    from . import plots

    doc = _Doc()
    data: dict = {"units": "mm (lengths), deg (angles), mrad (platform orientation)", "sigma_mm": sigma_mm}
    progress = _Progress(9 + settings.viewer, stream)
    doc.h(1, "Orthoglide calibration study")
    doc.p(
        f"Geometry: {source}. Full closed-chain model in Pinocchio against the simplified PSS model of "
        "Pashkevich, Chablat, Wenger and Gomolitsky (leg-observation calibration). Gauge noise sigma = "
        f"{sigma_mm:g} mm. Every number is in `report.json`."
    )

    # 1. geometry
    doc.h(2, "1. Geometry")
    doc.code(dump_geometry(geometry))
    data["geometry"] = {name: to_boundary(name, geometry.parameter(name)) for name in PARAMETERS}
    data["geometry"].update({"L_mm": geometry.L * 1e3, "d_mm": geometry.d * 1e3, "r_mm": geometry.r * 1e3})

    # 2. postures
    def postures():
        pss = PSSModel.from_geometry(geometry)
        rows, records = [], []
        for sol in solve_postures(geometry):
            p_pss = pss.direct_kinematics(sol.rho)
            diff = float(np.linalg.norm(sol.tcp - p_pss)) * 1e3
            # positions to 1e-6 mm in the table (the JSON keeps every digit)
            rows.append(
                [
                    sol.name,
                    *_mm(sol.rho),
                    *(round(v, 6) + 0.0 for v in _mm(sol.tcp)),
                    diff,
                    sol.closure.residual_m * 1e3,
                    sol.closure.iterations,
                ]
            )
            records.append(
                {
                    "name": sol.name,
                    "rho_mm": _mm(sol.rho),
                    "tcp_mm": _mm(sol.tcp),
                    "tcp_pss_mm": _mm(p_pss),
                    "tcp_difference_mm": diff,
                    "closure_residual_mm": sol.closure.residual_m * 1e3,
                    "exact_closure": sol.closure.exact,
                    "iterations": sol.closure.iterations,
                }
            )
        return rows, records

    rows, data["postures"] = progress.step("postures", postures)
    doc.h(2, "2. The seven postures: full model and PSS model")
    doc.p("Actuator values commanded by the nominal geometry (what the control software sends); loops solved with this geometry.")
    doc.table(
        [
            "posture",
            "rho_x [mm]",
            "rho_y [mm]",
            "rho_z [mm]",
            "tcp_x [mm]",
            "tcp_y [mm]",
            "tcp_z [mm]",
            "full-PSS distance [mm]",
            "closure residual [mm]",
            "iterations",
        ],
        rows,
    )

    # 3. model validation
    def validation():
        six = six_parameter_agreement(geometry, samples=settings.samples, seed=settings.seed, grid=settings.grid)
        effects = beyond_assumptions(geometry.nominal_with(drho=geometry.drho, dL=geometry.dL), grid=settings.grid)
        return six, effects

    six, effects = progress.step("model validation (full vs PSS)", validation)
    data["six_parameters"] = {**six.to_mm(), "geometries": settings.samples + 1}
    data["beyond_assumptions"] = [e.to_mm() for e in effects]
    s6 = data["six_parameters"]
    doc.h(2, "3. Model validation")
    doc.p(
        f"Six parameters only ({s6['geometries']} geometries, {s6['postures']} postures, grid {settings.grid}^3 of the actuator box "
        f"plus the seven postures): the full model equals the PSS model to {s6['max_tcp_difference_mm']:.2g} mm (TCP), "
        f"{s6['max_orientation_error_mrad']:.2g} mrad (platform), {s6['max_reading_difference_mm']:.2g} mm (readings); "
        f"largest closure residual {s6['max_closure_residual_mm']:.2g} mm."
    )
    doc.p("One error parameter beyond the paper's assumptions at a time (full model minus PSS prediction), at 0.1 mm or 0.1 deg:")
    doc.table(
        [
            "parameter",
            "magnitude",
            "max TCP difference [mm]",
            "platform orientation [mrad]",
            "closure residual [mm]",
            "max reading change [mm]",
        ],
        [
            [
                r["parameter"],
                f"{r['magnitude']:g} {r['unit']}",
                r["max_tcp_difference_mm"],
                r["max_orientation_error_mrad"],
                r["closure_residual_mm"],
                r["max_reading_change_mm"],
            ]
            for r in data["beyond_assumptions"]
            if r["magnitude"] == 0.1
        ],
    )

    def workspace_maps():
        n = settings.workspace_grid
        xs = np.linspace(geometry.rho_min, geometry.rho_max, n)
        tilt = "axis_tilt_x_a"
        tilted = geometry.with_parameter(tilt, geometry.parameter(tilt) + from_boundary(tilt, 0.1))
        maps = {}
        nominal = PSSModel.from_geometry(geometry.nominal())
        for title, g in (("six parameters of this geometry", geometry), (f"with {tilt} + 0.1 deg", tilted)):
            solver = ClosureSolver(OrthoglideModel.from_geometry(g))
            dat = solver.omodel.model.createData()
            pss = PSSModel.from_geometry(geometry)
            values = np.full((n, n), np.nan)  # NaN: outside the actuator limits
            for i, y in enumerate(xs):
                for j, x in enumerate(xs):
                    try:
                        rho = nominal.inverse_kinematics(np.array([x, y, 0.0]))
                    except OrthoglideError:
                        continue
                    q = solver.solve(rho).q
                    values[i, j] = np.linalg.norm(tcp_position(solver.omodel, dat, q) - pss.direct_kinematics(rho)) * 1e3
            maps[title] = values
        return xs * 1e3, maps

    xs_mm, maps = progress.step("workspace maps", workspace_maps)
    plots.workspace_difference(xs_mm, xs_mm, maps, folder / "workspace_difference.png")
    data["workspace_difference_mm"] = {k: {"max": float(np.nanmax(v)), "grid_mm": xs_mm.tolist()} for k, v in maps.items()}
    doc.img("workspace_difference.png", "Full-vs-PSS TCP difference over the z = 0 slice of the workspace (nominal commands), log10 mm")

    # 4. sensitivity and identifiability
    def sensitivity():
        S = ReadingSensitivity(geometry)
        return S, S.jacobian(tuple(PARAMETERS))

    S, J_all = progress.step("sensitivity (implicit function theorem)", sensitivity)
    names_all = tuple(PARAMETERS)
    J_all_b = scale_to_boundary_units(J_all, names_all)
    plots.sensitivity_heatmap(J_all_b, READINGS, names_all, [parameter_unit(n) for n in names_all], folder / "sensitivity.png")
    eq11 = analytic_jacobian(geometry)
    data["sensitivity"] = {
        "readings": list(READINGS),
        "parameters": list(names_all),
        "units": [parameter_unit(n) for n in names_all],
        "jacobian_mm_per_unit": J_all_b.tolist(),
        "max_difference_six_vs_eq11": float(np.max(np.abs(J_all[:, :6] - eq11))),
    }
    doc.h(2, "4. Sensitivity and identifiability")
    doc.p(
        "Exact reading Jacobian of the full model (implicit function theorem through the loop closures, "
        f"virtual joints for the parameters). For the six parameters it differs from eq. (11) by "
        f"{data['sensitivity']['max_difference_six_vs_eq11']:.2g} (eq. 11 is the linearisation at the nominal geometry)."
    )
    doc.img("sensitivity.png", "Sensitivity of the twelve readings to every geometric parameter [mm per mm or per deg]")
    sets = {
        "all (six)": "all",
        "rho": "rho",
        "L": "L",
        "six + actuator tilts": SIX_PARAMETERS + tuple(n for n in ERROR_PARAMETERS if n.startswith("axis_tilt")),
        "extended (30)": "extended",
    }
    rows, svs, ident = [], {}, {}
    for label, spec in sets.items():
        names = resolve_parameters(spec)
        idx = [names_all.index(n) for n in names]
        info = analyse(J_all_b[:, idx], names)
        svs[label] = info.singular_values
        std = np.sqrt(np.diag(least_squares_covariance(info.jacobian, sigma_mm))) if info.identifiable else None
        ident[label] = {
            "parameters": list(names),
            "rank": info.rank,
            "singular_values": info.singular_values.tolist(),
            "condition_number": info.condition_number if info.identifiable else None,
            "base_parameters": list(info.base_parameters),
            "unidentifiable_directions": [describe_direction(v, names) for v in info.unidentifiable_directions],
            "observability": info.observability,
            "std": None if std is None else dict(zip(names, std.tolist())),
        }
        rows.append(
            [
                label,
                len(names),
                info.rank,
                info.condition_number if info.identifiable else float("inf"),
                float(info.singular_values[-1]),
                "-" if std is None else f"{std.max():.3g}",
            ]
        )
    data["identifiability"] = ident
    plots.singular_values(svs, folder / "singular_values.png")
    doc.table(
        [
            "parameter set",
            "parameters",
            "rank",
            "condition number (mm/mm, mm/deg)",
            "smallest singular value",
            f"largest std for sigma {sigma_mm:g} mm [mm or deg]",
        ],
        rows,
    )
    doc.img("singular_values.png", "Singular values of the reading Jacobian per parameter set")
    six_std = ident["all (six)"]["std"]
    if six_std:
        doc.p(
            "Six parameters, std of each estimate for sigma = "
            f"{sigma_mm:g} mm: "
            + ", ".join(f"{k} {v:.3g} mm" for k, v in six_std.items())
            + ". The poorly observed directions are the sums drho_i + dL_i; the differences drho_i - dL_i are well determined."
        )

    # 5. std vs sigma
    def std_curves():
        sigmas = np.logspace(-3, -1, 9)
        J6 = analytic_jacobian(geometry)
        D = np.hstack([np.eye(3), -np.eye(3)])
        curves = {}
        for name in ("drho_x", "dL_x"):
            k = SIX_PARAMETERS.index(name)
            curves[name] = np.array([math.sqrt(least_squares_covariance(J6, s)[k, k]) for s in sigmas])
        curves["drho_x - dL_x"] = np.array([math.sqrt((D @ least_squares_covariance(J6, s) @ D.T)[0, 0]) for s in sigmas])
        return sigmas, curves

    sigmas, curves = progress.step("estimate std vs sigma", std_curves)
    plots.std_vs_sigma(sigmas, curves, folder / "std_vs_sigma.png")
    data["std_vs_sigma"] = {"sigma_mm": sigmas.tolist(), **{k: v.tolist() for k, v in curves.items()}}
    doc.h(2, "5. Precision of the estimates versus gauge noise")
    doc.img("std_vs_sigma.png", "Standard deviation of the estimates (linear in sigma), eq. (12) with eq. (14)")

    # 6. paper experiments
    def paper():
        out = {}
        for e in (2, 3):
            y = experiment_readings(e) * 1e-3
            for spec in ("all", "rho", "L"):
                columns = [SIX_PARAMETERS.index(n) for n in resolve_parameters(spec)]
                lin = identify_linear(y, analytic_jacobian(geometry.nominal())[:, columns], spec)
                non = identify_nonlinear(y, spec, start=geometry.nominal(), tolerance=1e-12)
                out[f"{e}:{spec}"] = (lin, non)
        y1 = experiment_differences(1) * 1e-3
        lin1 = identify_linear(y1, analytic_jacobian(geometry.nominal())[:, :3], "rho", combine=difference_matrix())
        return out, lin1

    fits, lin1 = progress.step("identification of the paper's experiments", paper)
    doc.h(2, "6. Identification from the paper's measured data")
    doc.p(
        "Experiments 2 and 3: the twelve readings of Table 2; experiment 1: the six differences of Table 1 (they cannot "
        "identify all six: drho + dL of all legs is invisible in them), fitted with {drho}. Linear: pseudoinverse of "
        "eq. (11); nonlinear: least-squares fit of the full model."
    )
    rows, records = [], {}
    for key, (lin, non) in fits.items():
        e, spec = key.split(":")
        for method, r in (("linear", lin), ("nonlinear", non)):
            values = {n: v * 1e3 for n, v in r.parameters.items()}
            rows.append(
                [
                    f"exp. {e}",
                    "{" + spec + "}",
                    method,
                    " ".join(f"{v:+.2f}" for v in values.values()),
                    r.rms_before * 1e3,
                    r.rms_after * 1e3,
                ]
            )
            records[f"{key}:{method}"] = {
                "parameters_mm": values,
                "residual_rms_mm_before": r.rms_before * 1e3,
                "residual_rms_mm_after": r.rms_after * 1e3,
                "residuals_mm": dict(zip(READINGS, _mm(r.residuals_after))),
            }
    rows.append(
        [
            "exp. 1",
            "{rho}",
            "linear",
            " ".join(f"{v * 1e3:+.2f}" for v in lin1.parameters.values()),
            lin1.rms_before * 1e3,
            lin1.rms_after * 1e3,
        ]
    )
    records["1:rho:linear"] = {
        "parameters_mm": {n: v * 1e3 for n, v in lin1.parameters.items()},
        "residual_rms_mm_before": lin1.rms_before * 1e3,
        "residual_rms_mm_after": lin1.rms_after * 1e3,
        "residuals_mm": dict(zip(DIFFERENCES, _mm(lin1.residuals_after))),
    }
    data["paper_identification"] = records
    doc.table(["data", "set", "method", "estimates [mm] (in set order)", "rms before [mm]", "rms after [mm]"], rows)

    # 7. Monte Carlo check of the covariance
    def monte_carlo():
        rng = np.random.default_rng(settings.seed)
        truth_geometry = geometry.nominal_with(drho=tuple(rng.uniform(-1e-3, 1e-3, 3)), dL=tuple(rng.uniform(-1e-3, 1e-3, 3)))
        clean = full_model_readings(truth_geometry).readings
        truth = np.array([*truth_geometry.drho, *truth_geometry.dL])
        noise = sample_reading_noise(rng, sigma_mm * 1e-3, settings.monte_carlo_trials)
        errors = []
        for k in range(settings.monte_carlo_trials):
            fit = identify_nonlinear(clean + noise[k], "all", start=geometry.nominal(), model="pss", tolerance=1e-12)
            errors.append((np.array(list(fit.parameters.values())) - truth) * 1e3)
        return np.array(errors)

    errors = progress.step(f"Monte Carlo ({settings.monte_carlo_trials} noisy experiments)", monte_carlo)
    V = least_squares_covariance(analytic_jacobian(geometry.nominal()), sigma_mm)
    D = np.hstack([np.eye(3), -np.eye(3)])
    all_errors = np.hstack([errors, errors @ D.T])
    predicted = np.concatenate([np.sqrt(np.diag(V)), np.sqrt(np.diag(D @ V @ D.T))])
    labels = list(SIX_PARAMETERS) + ["drho_x - dL_x", "drho_y - dL_y", "drho_z - dL_z"]
    plots.monte_carlo_histograms(all_errors, predicted, labels, folder / "monte_carlo.png")
    sample_std = all_errors.std(axis=0, ddof=1)
    n = settings.monte_carlo_trials
    data["monte_carlo"] = {
        "trials": n,
        "labels": labels,
        "sample_std_mm": sample_std.tolist(),
        "predicted_std_mm": predicted.tolist(),
        "mean_error_mm": all_errors.mean(axis=0).tolist(),
        "relative_standard_error": 1 / math.sqrt(2 * (n - 1)),
    }
    doc.h(2, "7. Monte Carlo check of the covariance")
    doc.p(
        f"{n} simulated experiments: readings of the full model of a random machine (six parameters in +-1 mm) plus gauge noise "
        f"(sigma = {sigma_mm:g} mm on every raw reading), identified by the nonlinear fit of the PSS model (equal to the full "
        "model for the six parameters, and faster). The sample std of a normal sample has a "
        f"relative standard error of {100 / math.sqrt(2 * (n - 1)):.1f} %."
    )
    doc.table(
        ["estimate", "sample std [mm]", "eq. (12) std [mm]", "ratio", "mean error [mm]"],
        [[lab, float(s), float(p), float(s / p), float(m)] for lab, s, p, m in zip(labels, sample_std, predicted, all_errors.mean(axis=0))],
    )
    doc.img("monte_carlo.png", "Monte Carlo estimate errors against the normal law of eq. (12)")

    # 8. paper's printed figures
    def reproduction():
        return table1(), table2_and_3(), section_3_4()

    t1, t23, s34 = progress.step("the paper's printed figures", reproduction)
    data["paper"] = {"table1": t1, "table2_3": {str(k): v for k, v in t23.items()}, "section_3_4": s34}
    doc.h(2, "8. The paper's printed figures beside the computed ones")
    rows = []
    for name in ("all", "rho", "L"):
        s = t23[2]["sets"][name]
        rows.append(
            [
                f"Table 3 {{{name}}}",
                " ".join(f"{v:+.2f}" for v in s["printed_estimate"]),
                " ".join(f"{v:+.2f}" for v in s["estimate"]),
                f"{max(abs(a - b) for a, b in zip(s['estimate'], s['printed_estimate'])):.2f}",
            ]
        )
        rows.append(
            [
                f"Table 2 exp. 2 average {{{name}}}",
                f"{s['printed_average']:.2f}",
                f"{s['rms_after']:.3f}",
                f"{abs(s['rms_after'] - s['printed_average']):.3f}",
            ]
        )
    for e in (1, 2, 3):
        t = t1[e]
        rows.append(
            [
                f"Table 1 exp. {e} rms expected",
                f"{t['printed_rms_expected']:.2f}",
                f"{t['rms_expected']:.3f}",
                f"{abs(t['rms_expected'] - t['printed_rms_expected']):.3f}",
            ]
        )
    rows.append(["section 3.4: alpha_1, alpha_2 [deg]", "11.0, -18.7", f"{s34['alpha_1_deg']:.2f}, {s34['alpha_2_deg']:.2f}", "-"])
    rows.append(
        [
            f"section 3.4: std for sigma {s34['sigma_mm']} mm",
            f"{s34['printed_std_mm']}",
            f"{s34['rms_std_mm']:.3f}",
            f"printed value needs sigma = {s34['sigma_giving_printed_std_mm']:.4f} mm",
        ]
    )
    doc.table(["figure", "printed", "computed", "difference"], rows)
    doc.p(
        "Table 2's expected-improvement columns are the fitted readings J theta (four entries carry a sign typo); "
        "the full-set estimates of "
        "Table 3 are ill-conditioned (the rounding of the readings to 0.01 mm allows 0.49 mm); Tables 1 and 2 disagree for experiment 3. "
        "The full list is in the package's docs/paper-notes.md."
    )

    # 9. viewer
    if settings.viewer:

        def page():
            from ..viewer import MeshcatServer, build_scene, static_page

            with MeshcatServer() as server:
                build_scene(server.vis, geometry, animate=True)
                (folder / "postures.html").write_text(static_page(server.vis), encoding="utf-8")

        progress.step("meshcat page of the postures", page)
        doc.h(2, "9. The postures in 3D")
        doc.p(
            "[postures.html](postures.html): the mechanism animated through Zero -> XMax -> XMin -> Zero -> YMax -> ... "
            "(meshcat, no server needed)."
        )

    (folder / "report.json").write_text(json.dumps(data, indent=1, allow_nan=False, default=_json_default), encoding="utf-8")
    (folder / "report.md").write_text(doc.markdown(), encoding="utf-8")
    (folder / "report.html").write_text(doc.html("Orthoglide calibration study"), encoding="utf-8")
    progress.step("report.md, report.html, report.json", lambda: None)


def _json_default(value):
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, (np.floating, np.integer)):
        return value.item()
    raise TypeError(f"not JSON serialisable: {type(value).__name__}")
