"""Command-line interface: ``orthoglide <command> ...``.

Every number printed names its unit; ``--json`` prints exactly one JSON object with
lengths in mm. Errors from the package become one line on stderr and exit code 2.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from collections.abc import Sequence

import numpy as np

from .errors import OrthoglideError
from .geometry import PROTOTYPE, Geometry, load_geometry


def get_argument_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``orthoglide`` command."""
    parser = argparse.ArgumentParser(
        prog="orthoglide",
        description="Full multibody model and calibration study of the Orthoglide (Pinocchio).",
    )
    sub = parser.add_subparsers(dest="command", required=True)

    postures = sub.add_parser("postures", help="solve the seven calibration postures with the full model")
    _add_geometry(postures)
    postures.add_argument("--json", action="store_true", help="print one JSON object (lengths in mm)")
    postures.set_defaults(handler=_cmd_postures)

    urdf = sub.add_parser("urdf", help="write the URDF and its loop-closure sidecar for a geometry")
    _add_geometry(urdf)
    urdf.add_argument("--out", metavar="DIR", required=True, help="folder to write orthoglide.urdf/.yaml into")
    urdf.add_argument("--force", action="store_true", help="overwrite existing files")
    urdf.set_defaults(handler=_cmd_urdf)
    compare = sub.add_parser("compare", help="full multibody model versus the simplified PSS model")
    _add_geometry(compare)
    compare.add_argument("--samples", type=int, default=20, metavar="N", help="random six-parameter draws (default 20)")
    compare.add_argument("--seed", type=int, default=0, help="seed of the draws (default 0)")
    compare.add_argument("--grid", type=int, default=3, metavar="G", help="actuator grid values per axis (default 3)")
    compare.add_argument("--params", default=None, help="comma list of error parameters (default: all of them)")
    compare.add_argument("--json", action="store_true", help="print one JSON object (lengths in mm)")
    compare.set_defaults(handler=_cmd_compare)

    simulate = sub.add_parser("simulate", help="simulate the twelve gauge readings with the full model")
    _add_geometry(simulate)
    simulate.add_argument("--sigma", type=float, default=None, metavar="MM", help="gauge noise std [mm] (default: none)")
    simulate.add_argument("--seed", type=int, default=0, help="seed of the noise (default 0)")
    simulate.add_argument("--out", required=True, metavar="FILE.csv", help="readings file to write (reading,value_mm)")
    simulate.add_argument("--force", action="store_true", help="overwrite an existing file")
    simulate.add_argument(
        "--bar-radius",
        type=float,
        default=None,
        metavar="MM",
        help="gauges touch bar 1 of this radius [mm] (default: the midline)",
    )
    simulate.add_argument("--json", action="store_true", help="print one JSON object (lengths in mm)")
    simulate.set_defaults(handler=_cmd_simulate)

    sensitivity = sub.add_parser("sensitivity", help="reading Jacobian, identifiability and estimate std")
    _add_geometry(sensitivity)
    sensitivity.add_argument("--params", default="all", metavar="SET", help="all (default), rho, L, extended, or a comma list")
    sensitivity.add_argument("--sigma", type=float, default=0.01, metavar="MM", help="gauge noise std [mm] (default 0.01)")
    sensitivity.add_argument("--json", action="store_true", help="print one JSON object (lengths in mm)")
    sensitivity.set_defaults(handler=_cmd_sensitivity)

    calibrate = sub.add_parser("calibrate", help="identify parameters from twelve readings")
    source = calibrate.add_mutually_exclusive_group(required=True)
    source.add_argument("readings", nargs="?", metavar="READINGS.csv", help="readings file (reading,value_mm)")
    source.add_argument("--paper-experiment", type=int, metavar="N", help="use the paper's experiment 1, 2 or 3")
    _add_geometry(calibrate)
    calibrate.add_argument("--params", default="all", metavar="SET", help="all (default), rho, L, extended, or a comma list")
    calibrate.add_argument("--method", choices=("linear", "nonlinear"), default="nonlinear")
    calibrate.add_argument("--model", choices=("full", "pss"), default="full", help="model fitted by the nonlinear method")
    calibrate.add_argument("--json", action="store_true", help="print one JSON object (lengths in mm)")
    calibrate.set_defaults(handler=_cmd_calibrate)
    report = sub.add_parser("report", help="the whole study of a geometry: report.md/.html/.json, plots, 3D page")
    _add_geometry(report)
    report.add_argument("--out", default="orthoglide-report", metavar="DIR", help="output folder (default orthoglide-report/)")
    report.add_argument("--sigma", type=float, default=0.01, metavar="MM", help="gauge noise std [mm] (default 0.01)")
    report.add_argument("--force", action="store_true", help="replace an existing output folder")
    report.add_argument("--quick", action="store_true", help="reduced settings (a few seconds; for tests)")
    report.set_defaults(handler=_cmd_report)

    view = sub.add_parser("view", help="show the mechanism, the gauges and the sensitivity in meshcat")
    _add_geometry(view)
    shown = view.add_mutually_exclusive_group()
    shown.add_argument("--posture", default="XMax", help="posture to show (default XMax)")
    shown.add_argument("--animate", action="store_true", help="animate the experiment's posture sequence")
    view.add_argument("--param", default=None, metavar="NAME", help="parameter whose sensitivity to show")
    view.add_argument("--exaggerate", type=float, default=5.0, metavar="K", help="deformed mechanism: K mm or K deg added (default 5)")
    view.add_argument("--html", metavar="FILE", help="write a self-contained static page instead of serving")
    view.add_argument("--force", action="store_true", help="overwrite an existing --html file")
    view.set_defaults(handler=_cmd_view)
    return parser


def _add_geometry(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--geometry", metavar="FILE", help="geometry YAML (mm, deg); default: the built-in prototype")


def _geometry(args: argparse.Namespace) -> Geometry:
    return load_geometry(args.geometry) if args.geometry else PROTOTYPE


def _fixed(v: float, width: int = 9, digits: int = 4) -> str:
    """Fixed-point text without a misleading '-0.0000'."""
    return f"{(0.0 if abs(v) < 0.5 * 10**-digits else v):{width}.{digits}f}"


def _mm(x) -> list[float]:
    return [float(v) * 1e3 for v in np.atleast_1d(x)]


def _cmd_postures(args: argparse.Namespace) -> int:
    from .postures import solve_postures
    from .pss import PSSModel

    geometry = _geometry(args)
    pss = PSSModel.from_geometry(geometry)
    rows = []
    for sol in solve_postures(geometry):
        rows.append(
            {
                "name": sol.name,
                "rho_mm": _mm(sol.rho),
                "tcp_mm": _mm(sol.tcp),
                "tcp_pss_mm": _mm(pss.direct_kinematics(sol.rho)),
                "closure_residual_mm": sol.closure.residual_m * 1e3,
                "exact_closure": sol.closure.exact,
                "iterations": sol.closure.iterations,
            }
        )
    if args.json:
        print(json.dumps({"units": "mm", "postures": rows}))
        return 0
    print(f"Seven calibration postures, full model (L = {geometry.L * 1e3:g} mm); lengths in mm")
    header = (
        f"{'posture':8} {'rho_x':>9} {'rho_y':>9} {'rho_z':>9}   {'tcp_x':>9} {'tcp_y':>9} {'tcp_z':>9}   "
        f"{'residual [mm]':>13} {'iter':>4}  closure"
    )
    print(header)
    for row in rows:
        rho, tcp = row["rho_mm"], row["tcp_mm"]
        print(
            f"{row['name']:8} {' '.join(map(_fixed, rho))}   {' '.join(map(_fixed, tcp))}"
            f"   {row['closure_residual_mm']:13.2e} {row['iterations']:4d}  {'exact' if row['exact_closure'] else 'least squares'}"
        )
    return 0


def _cmd_urdf(args: argparse.Namespace) -> int:
    from pathlib import Path

    from .urdf import write_model_files

    geometry = _geometry(args)
    out = Path(args.out)
    targets = [out / "orthoglide.urdf", out / "orthoglide.yaml"]
    existing = [str(t) for t in targets if t.exists()]
    if existing and not args.force:
        raise OrthoglideError(f"refusing to overwrite {', '.join(existing)} (use --force)")
    try:
        for path in write_model_files(out, geometry):
            print(f"wrote {path}")
    except OSError as exc:
        raise OrthoglideError(f"cannot write into {out}: {exc.strerror}") from None
    return 0


def _cmd_compare(args: argparse.Namespace) -> int:
    from .comparison import beyond_assumptions, six_parameter_agreement
    from .geometry import ERROR_PARAMETERS

    geometry = _geometry(args)
    if args.samples < 0 or args.grid < 2:
        raise OrthoglideError("--samples must be >= 0 and --grid >= 2")
    params = ERROR_PARAMETERS if args.params is None else tuple(p.strip() for p in args.params.split(",") if p.strip())
    unknown = [p for p in params if p not in ERROR_PARAMETERS]
    if unknown:
        raise OrthoglideError(f"not error parameters: {', '.join(unknown)}; known: {', '.join(ERROR_PARAMETERS)}")
    six = six_parameter_agreement(geometry, samples=args.samples, seed=args.seed, grid=args.grid)
    effects = beyond_assumptions(geometry, params, grid=args.grid)
    report = {
        "units": "mm",
        "six_parameters": {**six.to_mm(), "geometries": args.samples + 1},
        "beyond_assumptions": [e.to_mm() for e in effects],
    }
    if args.json:
        print(json.dumps(report))
        return 0
    s6 = report["six_parameters"]
    print(
        f"Six parameters only ({s6['geometries']} geometries, {s6['postures']} postures): full model = PSS model to\n"
        f"  TCP {s6['max_tcp_difference_mm']:.2e} mm, platform orientation {s6['max_orientation_error_mrad']:.2e} mrad, "
        f"closure residual {s6['max_closure_residual_mm']:.2e} mm, readings {s6['max_reading_difference_mm']:.2e} mm"
    )
    print("\nOne error parameter beyond the paper's assumptions (full model minus PSS prediction):")
    print(f"{'parameter':22} {'magnitude':>12} {'TCP [mm]':>10} {'orient. [mrad]':>14} {'closure [mm]':>12} {'readings [mm]':>13}")
    for row in report["beyond_assumptions"]:
        print(
            f"{row['parameter']:22} {row['magnitude']:>8g} {row['unit']:>3} {row['max_tcp_difference_mm']:10.4f} "
            f"{row['max_orientation_error_mrad']:14.4f} {row['closure_residual_mm']:12.2e} {row['max_reading_change_mm']:13.4f}"
        )
    return 0


def _cmd_simulate(args: argparse.Namespace) -> int:
    from .covariance import check_sigma, sample_reading_noise
    from .gauges import READINGS, full_model_readings
    from .measurements import write_readings

    geometry = _geometry(args)
    experiment = full_model_readings(geometry)
    readings = experiment.readings.copy()
    if args.bar_radius is not None:
        from .gauges import bar_surface_readings

        if not (np.isfinite(args.bar_radius) and args.bar_radius > 0):
            raise OrthoglideError(f"--bar-radius must be positive, got {args.bar_radius}")
        readings = bar_surface_readings(geometry, args.bar_radius * 1e-3)
    if args.sigma is not None:
        check_sigma(args.sigma)
        readings += sample_reading_noise(np.random.default_rng(args.seed), args.sigma * 1e-3, 1)[0]
    comment = (
        f"simulated by orthoglide simulate (full model; geometry: {args.geometry or 'built-in prototype'}; "
        f"sigma: {args.sigma if args.sigma is not None else 'none'} mm; seed: {args.seed}; "
        f"gauges on {'the midline' if args.bar_radius is None else f'bar 1, radius {args.bar_radius:g} mm'})"
    )
    write_readings(args.out, readings, comment=comment, force=args.force)
    if args.json:
        print(
            json.dumps(
                {
                    "units": "mm",
                    "readings_mm": dict(zip(READINGS, _mm(readings))),
                    "sigma_mm": args.sigma,
                    "closure_residual_mm": experiment.closure_residual_m * 1e3,
                    "out": str(args.out),
                }
            )
        )
        return 0
    print(f"Twelve gauge readings (full model), written to {args.out}")
    print(f"{'reading':8} {'value [mm]':>12}")
    for name, value in zip(READINGS, _mm(readings)):
        print(f"{name:8} {value:12.6f}")
    print(f"largest closure residual over the seven postures: {experiment.closure_residual_m * 1e3:.2e} mm")
    return 0


def _boundary(name: str, value_si: float) -> float:
    from .geometry import to_boundary

    return to_boundary(name, value_si)


def _cmd_sensitivity(args: argparse.Namespace) -> int:
    from .covariance import check_sigma, gls_covariance, least_squares_covariance
    from .gauges import READINGS
    from .geometry import SIX_PARAMETERS, parameter_unit
    from .identifiability import analyse, describe_direction, scale_to_boundary_units
    from .sensitivity import ReadingSensitivity, analytic_jacobian, resolve_parameters

    geometry = _geometry(args)
    check_sigma(args.sigma)
    names = resolve_parameters(args.params)
    J_si = ReadingSensitivity(geometry).jacobian(names)
    J = scale_to_boundary_units(J_si, names)  # mm per mm or per deg
    info = analyse(J, names)
    analytic = None
    if all(n in SIX_PARAMETERS for n in names):
        columns = [SIX_PARAMETERS.index(n) for n in names]
        analytic = scale_to_boundary_units(analytic_jacobian(geometry)[:, columns], names)
    std, std_gls = {}, {}
    if info.identifiable:
        sigma = args.sigma  # mm: J is in mm per boundary unit, so V is in boundary units squared
        V = least_squares_covariance(J, sigma)
        W = gls_covariance(J, sigma)
        std = dict(zip(names, np.sqrt(np.diag(V)).tolist()))
        std_gls = dict(zip(names, np.sqrt(np.diag(W)).tolist()))
    report = {
        "units": "mm",
        "parameter_units": {n: parameter_unit(n) for n in names},
        "readings": list(READINGS),
        "parameters": list(names),
        "jacobian_full": J.tolist(),
        "jacobian_analytic": None if analytic is None else analytic.tolist(),
        "max_difference_full_vs_analytic": None if analytic is None else float(np.max(np.abs(J - analytic))),
        "singular_values": info.singular_values.tolist(),
        "condition_number": info.condition_number if info.identifiable else None,
        "condition_number_normalised": info.condition_number_normalised if info.identifiable else None,
        "rank": info.rank,
        "base_parameters": list(info.base_parameters),
        "identifiable_combinations": [describe_direction(v, names) for v in info.identifiable_combinations],
        "unidentifiable_directions": [describe_direction(v, names) for v in info.unidentifiable_directions],
        "observability": info.observability,
        "sigma_mm": args.sigma,
        "std_mm": {n: v for n, v in std.items() if parameter_unit(n) == "mm"},
        "std_deg": {n: v for n, v in std.items() if parameter_unit(n) == "deg"},
        "std_gls": std_gls,
    }
    if args.json:
        print(json.dumps(report, allow_nan=False))
        return 0
    print(f"Reading Jacobian of the full model [mm per mm or per deg], {len(names)} parameter(s)")
    print("reading " + " ".join(f"{n[:11]:>11}" for n in names))
    for name, row in zip(READINGS, J):
        print(f"{name:7} " + " ".join(_fixed(v, 11, 5) for v in row))
    if analytic is not None:
        print(f"eq. (11) analytic Jacobian: largest difference from the full model {report['max_difference_full_vs_analytic']:.2e}")
    print(f"rank {info.rank} of {len(names)}; singular values " + " ".join(f"{v:.4g}" for v in info.singular_values))
    if info.identifiable:
        print(
            f"condition number {info.condition_number:.4g} (mm/mm, mm/deg scaling), {info.condition_number_normalised:.4g} (unit columns)"
        )
        print(f"std of the estimates for sigma = {args.sigma:g} mm (eq. 12 with the correlated noise of eq. 14; GLS):")
        for n in names:
            unit = parameter_unit(n)
            print(f"  {n:22} {std[n]:10.4f} {unit}   GLS {std_gls[n]:10.4f} {unit}")
    else:
        print("not identifiable; unidentifiable directions:")
        for text in report["unidentifiable_directions"]:
            print(f"  {text}")
    return 0


def _cmd_calibrate(args: argparse.Namespace) -> int:
    from .gauges import READINGS
    from .geometry import parameter_unit
    from .identification import identify_linear, identify_nonlinear
    from .measurements import read_readings
    from .paper_data import DIFFERENCES, difference_matrix, experiment_differences, experiment_readings
    from .sensitivity import ReadingSensitivity, resolve_parameters

    geometry = _geometry(args)
    names = resolve_parameters(args.params)
    combine, labels = None, READINGS
    if args.paper_experiment is not None:
        if args.paper_experiment == 1:
            observations = experiment_differences(1) * 1e-3
            combine, labels = difference_matrix(), DIFFERENCES
        else:
            observations = experiment_readings(args.paper_experiment) * 1e-3
        source = f"paper experiment {args.paper_experiment}"
    else:
        observations = read_readings(args.readings)
        source = args.readings
    if args.method == "linear":
        sens = ReadingSensitivity(geometry)
        from .gauges import full_model_readings

        predicted = full_model_readings(geometry, solver=sens.solver).readings
        result = identify_linear(observations, sens.jacobian(names), names, geometry, predicted, combine)
    else:
        result = identify_nonlinear(observations, names, geometry, args.model, combine=combine)
    values = {n: _boundary(n, v) for n, v in result.parameters.items()}
    report = {
        "units": "mm",
        "source": source,
        "method": args.method,
        "model": args.model if args.method == "nonlinear" else "full (linearised)",
        "parameter_units": {n: parameter_unit(n) for n in names},
        "parameters": values,
        "residual_rms_mm_before": result.rms_before * 1e3,
        "residual_rms_mm_after": result.rms_after * 1e3,
        "residuals_mm": dict(zip(labels, _mm(result.residuals_after))),
    }
    if args.json:
        print(json.dumps(report))
        return 0
    print(f"Identification from {source} ({args.method}, {report['model']} model)")
    for n, v in values.items():
        print(f"  {n:22} {v:+10.4f} {parameter_unit(n)}")
    print(f"residual rms: {report['residual_rms_mm_before']:.4f} mm before, {report['residual_rms_mm_after']:.4f} mm after")
    print(f"{'reading':8} {'before [mm]':>12} {'after [mm]':>12}")
    for label, b, a in zip(labels, _mm(result.residuals_before), _mm(result.residuals_after)):
        print(f"{label:8} {b:12.4f} {a:12.4f}")
    return 0


def _cmd_report(args: argparse.Namespace) -> int:
    from .report import QUICK, ReportSettings, write_report

    geometry = _geometry(args)
    out = write_report(
        args.out,
        geometry,
        sigma_mm=args.sigma,
        force=args.force,
        settings=QUICK if args.quick else ReportSettings(),
        geometry_source=args.geometry or "built-in prototype",
    )
    print(f"wrote {out}/report.md, report.html, report.json and the plots")
    return 0


def _cmd_view(args: argparse.Namespace) -> int:
    import signal
    import time
    from pathlib import Path

    geometry = _geometry(args)
    target = Path(args.html) if args.html else None
    if target is not None:
        # Refuse before any server starts: nothing to clean up, nothing clobbered.
        if target.exists() and not args.force:
            raise OrthoglideError(f"refusing to overwrite {target} (use --force)")
        folder = target.parent if str(target.parent) else Path(".")
        if not folder.is_dir() or not os.access(folder, os.W_OK):
            raise OrthoglideError(f"cannot write {target}: folder {folder} is missing or not writable")
    from .files import write_text_atomically
    from .viewer import MeshcatServer, build_scene, check_scene_arguments, static_page

    check_scene_arguments(geometry, args.posture, args.animate, args.param, args.exaggerate)
    with MeshcatServer() as server:
        info = build_scene(
            server.vis, geometry, posture=args.posture, animate=args.animate, parameter=args.param, exaggerate=args.exaggerate
        )
        if info.arrow_caption:
            print(info.arrow_caption)
        if target is not None:
            html = static_page(server.vis, info.arrow_caption)
            write_text_atomically(target, html, force=args.force)
            print(f"wrote {target} ({len(html) / 1e6:.1f} MB, opens without a server)")
            return 0

        def stop(signum, frame):  # also where SIGINT was inherited as ignored (background jobs, CI)
            raise KeyboardInterrupt

        previous = {s: signal.signal(s, stop) for s in (signal.SIGINT, signal.SIGTERM)}
        try:
            # Announced only once Ctrl-C is handled, so that an early one still shuts down cleanly.
            print(f"meshcat scene at {server.url} (posture: {info.posture}); Ctrl-C to stop", flush=True)
            while True:
                time.sleep(3600)
        except KeyboardInterrupt:
            print("stopping the meshcat server")
        finally:
            for s, handler in previous.items():
                signal.signal(s, handler)
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Run the CLI; returns the exit code."""
    parser = get_argument_parser()
    args = parser.parse_args(argv)
    try:
        return args.handler(args)
    except OrthoglideError as exc:
        print(f"orthoglide: error: {exc}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # output piped into `head` and the like: not an error
        sys.stdout = open(os.devnull, "w")  # noqa: SIM115 - keep Python's exit flush quiet
        return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
