"""``orthoglide calibrate``: identify parameters from twelve readings, with their uncertainty.

The estimates are *corrections* to the start geometry (``--geometry`` or the built-in
prototype); the calibrated (absolute) value of a parameter is the start value plus its
correction, and ``--write-geometry`` writes those absolute values as a geometry file.
Each estimate comes with its std for the gauge noise sigma (eq. 12 with the correlated
noise of eq. 14), the correlation matrix, the std of the differences ``drho_i - dL_i``
and of the directions the readings observe (SVD of the reading Jacobian).
"""

from __future__ import annotations

import argparse

from ..errors import OrthoglideError
from .common import add_closure, add_geometry, geometry_from_args, mm

TYPE_CHECKING = False  # as typing.TYPE_CHECKING (type checkers take it as True), without importing typing for --help
if TYPE_CHECKING:
    import numpy as np

#: Default gauge noise [mm] when neither ``--sigma`` nor the readings file gives one.
DEFAULT_SIGMA_MM = 0.01


def add_parser(subparsers) -> None:
    """Register the ``calibrate`` subcommand."""
    parser = subparsers.add_parser("calibrate", help="identify parameters from twelve readings, with their std")
    source = parser.add_mutually_exclusive_group(required=True)
    source.add_argument(
        "readings",
        nargs="?",
        metavar="READINGS.csv",
        help="readings file (reading,value_mm; header: docs/readings-files.md; this or --paper-experiment is required)",
    )
    source.add_argument(
        "--paper-experiment", type=int, metavar="N", help="use the paper's experiment 1, 2 or 3 (this or READINGS.csv is required)"
    )
    add_geometry(parser)
    parser.add_argument(
        "--params", default="all", metavar="SET", help="all (default, the six), rho, L, tilts, offsets, extended or names; joined by + or ,"
    )
    parser.add_argument("--method", choices=("linear", "nonlinear"), default="nonlinear", help="default: nonlinear")
    parser.add_argument("--model", choices=("full", "pss"), default="full", help="model fitted by the nonlinear method (default: full)")
    add_closure(parser, "the full model fitted", default=None, note="; elastic models a readings file's gauge force, rigid does not")
    parser.add_argument(
        "--sigma",
        type=float,
        default=None,
        metavar="MM",
        help=f"std of one raw gauge reading [mm] for the estimates' std (default: the file's sigma_mm, else {DEFAULT_SIGMA_MM:g})",
    )
    parser.add_argument(
        "--gauge-model",
        choices=("midline", "bar_surface"),
        default=None,
        help="gauge model of the readings (default: the file's header, else midline); contradicting the header is an error",
    )
    parser.add_argument(
        "--bar-radius", type=float, default=None, metavar="MM", help="bar radius of bar_surface gauges [mm] (default: the file's)"
    )
    parser.add_argument(
        "--gauge-fraction", type=float, default=None, metavar="F", help="gauge position along the leg, 0..1 (default: the file's, else 0.5)"
    )
    parser.add_argument(
        "--write-geometry", metavar="FILE.yaml", help="write the calibrated geometry (absolute values, mm/deg; default: none)"
    )
    parser.add_argument("--force", action="store_true", help="overwrite an existing --write-geometry file")
    parser.add_argument("--json", action="store_true", help="print one JSON object (lengths in mm)")
    parser.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    import numpy as np

    from ..machine.gauges import READINGS
    from ..machine.geometry import parameter_unit, to_boundary
    from ..machine.machine import Machine
    from ..study.calibration_file import calibrated_geometry_text, check_writable, write_calibrated_geometry
    from ..study.covariance import check_sigma_mm
    from ..study.identifiability import scale_to_boundary_units
    from ..study.identification import identify_linear, identify_nonlinear
    from ..study.measurement_model import resolve_measurement
    from ..study.measurements import read_readings_file
    from ..study.paper_data import DIFFERENCES, difference_matrix, experiment_differences, experiment_readings
    from ..study.sensitivity import reading_sensitivity, resolve_parameters
    from ..study.uncertainty import estimate_uncertainty

    if args.write_geometry:
        check_writable(args.write_geometry, args.force)  # before any work: nothing computed for nothing
    geometry = geometry_from_args(args)
    names = resolve_parameters(args.params)
    bar_radius = None if args.bar_radius is None else args.bar_radius * 1e-3
    combine, labels, recorded, simulated_with = None, READINGS, None, None
    if args.paper_experiment is not None:
        if args.paper_experiment == 1:
            observations = experiment_differences(1) * 1e-3
            combine, labels = difference_matrix(), DIFFERENCES
        else:
            observations = experiment_readings(args.paper_experiment) * 1e-3
        source = f"paper experiment {args.paper_experiment}"
    else:
        readings_file = read_readings_file(args.readings)
        observations, recorded = readings_file.readings, readings_file.measurement
        simulated_with = readings_file.header.get("closure")  # simulate's closure, if the file says
        source = args.readings
    measurement = resolve_measurement(recorded, args.gauge_model, bar_radius, args.gauge_fraction, source)
    if combine is None:
        labels = measurement.names(geometry)  # a protocol's readings (header), else the paper's twelve
    closure = _closure(args, measurement)
    sigma_mm, sigma_from = _sigma(args.sigma, measurement)
    check_sigma_mm(sigma_mm, f"sigma ({sigma_from})")
    if args.method == "linear":
        if measurement.gauge_model != "midline":
            raise OrthoglideError("the linear method uses the midline reading Jacobian; fit bar_surface readings with --method nonlinear")
        measurement.check_geometry(geometry)
        machine = Machine(geometry)
        design = measurement.design(geometry)
        if closure == "elastic":
            from ..study.elastic_sensitivity import elastic_reading_sensitivity

            sens = elastic_reading_sensitivity(machine, measurement.gauge_force)
            predicted = sens.readings(design)
        else:
            sens = reading_sensitivity(machine)
            predicted = machine.readings(design).readings
        result = _identify(
            identify_linear, names, combine, observations, sens.jacobian(names, design), names, geometry, predicted, combine, design
        )
    else:
        result = _identify(
            identify_nonlinear,
            names,
            combine,
            observations,
            names,
            geometry,
            args.model,
            combine=combine,
            measurement=measurement,
            machine=Machine(geometry) if args.model == "full" else None,
            closure=closure or "rigid",
        )
    S = np.eye(len(labels)) if combine is None else combine
    noise = S @ measurement.design(geometry).noise_covariance(sigma_mm) @ S.T  # mm^2
    corrections = {n: to_boundary(n, v) for n, v in result.parameters.items()}
    absolute = {n: to_boundary(n, result.geometry.parameter(n)) for n in names}
    estimate = np.array(list(corrections.values()))
    unc = estimate_uncertainty(scale_to_boundary_units(result.jacobian, names), noise, names, estimate, sigma_mm)
    std = dict(zip(names, unc.std.tolist()))
    start_label = args.geometry or "built-in prototype"
    model_label = args.model if args.method == "nonlinear" else "full (linearised)"
    report = {
        "units": "mm",
        "source": source,
        "start_geometry": start_label,
        "method": args.method,
        "model": model_label,
        "closure": closure,
        "readings_closure": simulated_with,
        "gauge_force_modelled": closure == "elastic",
        "measurement": {**measurement.to_json(), "description": measurement.describe(), "from_header": recorded is not None},
        "parameter_units": {n: parameter_unit(n) for n in names},
        "parameters": corrections,
        "corrections": corrections,
        "absolute": absolute,
        "sigma_mm": sigma_mm,
        "sigma_from": sigma_from,
        "std_mm": {n: v for n, v in std.items() if parameter_unit(n) == "mm"},
        "std_deg": {n: v for n, v in std.items() if parameter_unit(n) == "deg"},
        "std_larger_than_estimate": list(unc.not_significant(estimate)),
        "correlation": {"parameters": list(names), "matrix": unc.correlation.tolist()},
        "differences": [{"name": c.name, "value_mm": c.value, "std_mm": c.std} for c in unc.differences],
        "directions": [
            {"singular_value": c.singular_value, "coefficients": dict(zip(names, c.coefficients.tolist())), "value": c.value, "std": c.std}
            for c in unc.directions
        ],
        "residual_rms_mm_before": result.rms_before * 1e3,
        "residual_rms_mm_after": result.rms_after * 1e3,
        "residuals_mm": dict(zip(labels, mm(result.residuals_after))),
        "geometry_written": None,
    }
    if args.write_geometry:
        provenance = {
            "source readings": source,
            "measurement": measurement.describe(),
            "start geometry": start_label,
            "method": f"{args.method} fit, {model_label} model",
            "parameter set": ", ".join(names),
            "residual rms": f"{report['residual_rms_mm_before']:.6g} mm before, {report['residual_rms_mm_after']:.6g} mm after",
            "std": f"for sigma = {sigma_mm:g} mm per raw reading ({sigma_from}), eq. (12) with the correlated noise of eq. (14)",
        }
        text = calibrated_geometry_text(geometry, result.geometry, result.parameters, std, provenance)
        report["geometry_written"] = str(write_calibrated_geometry(args.write_geometry, text, args.force))
    if args.json:
        import json

        print(json.dumps(report, allow_nan=False))
        return 0
    _print(report, result, labels, unc)
    return 0


def _closure(args: argparse.Namespace, measurement) -> str | None:
    """The full model's closure: elastic by default, rigid for bar-surface gauges (the elastic
    readings are midline ones); None for the PSS model, which has no closure."""
    if args.method == "nonlinear" and args.model == "pss":
        if args.closure is not None:
            raise OrthoglideError(f"--closure {args.closure} applies to the full model; the PSS model (--model pss) has no closure")
        return None
    if args.closure is None and measurement.gauge_model != "midline":
        return "rigid"
    return args.closure or "elastic"


def _sigma(flag: float | None, measurement) -> tuple[float, str]:
    """Sigma [mm] and where it comes from; a flag contradicting the file is an error."""
    recorded = None if measurement.sigma is None else measurement.sigma * 1e3
    if flag is not None:
        if recorded is not None and abs(flag - recorded) > 1e-12 * recorded:
            raise OrthoglideError(f"--sigma {flag:g} mm contradicts the readings file's sigma_mm: {recorded:g}")
        return flag, "--sigma"
    if recorded is not None:
        return recorded, "the readings file's header"
    return DEFAULT_SIGMA_MM, "default"


def _identify(function, names, observed_combination, *args, **kwargs):
    """Run an identification; an unidentifiable set says which smaller sets would work."""
    from ..study.identification import IdentifiabilityError

    try:
        return function(*args, **kwargs)
    except IdentifiabilityError as exc:
        hint = _identifiable_subsets(names, observed_combination)
        raise IdentifiabilityError(f"{exc}; {hint}" if hint else str(exc)) from None


def _identifiable_subsets(names: tuple[str, ...], combine) -> str:
    from ..machine.geometry import PROTOTYPE, SIX_PARAMETERS
    from ..study.identifiability import analyse, scale_to_boundary_units
    from ..study.sensitivity import analytic_jacobian

    if not set(names) <= set(SIX_PARAMETERS):
        return ""
    J = analytic_jacobian(PROTOTYPE) if combine is None else combine @ analytic_jacobian(PROTOTYPE)
    works = []
    for spec, subset in (("rho", SIX_PARAMETERS[:3]), ("L", SIX_PARAMETERS[3:])):
        if set(subset) <= set(names) and set(subset) != set(names):
            columns = [SIX_PARAMETERS.index(n) for n in subset]
            if analyse(scale_to_boundary_units(J[:, columns], subset), subset).identifiable:
                works.append(f"--params {spec}")
    return f"these readings identify {' or '.join(works)}" if works else ""


def _print(report: dict, result, labels, unc) -> None:
    names = list(report["parameters"])
    units = report["parameter_units"]
    measured = report["measurement"]
    closure = f", {report['closure']} closure" if report["closure"] else ""
    print(f"Identification from {report['source']} ({report['method']}, {report['model']} model{closure})")
    origin = "from the readings file's header" if measured["from_header"] else "assumed: the readings have no measurement header"
    print(f"measurement: {measured['description']} ({origin})")
    if report["readings_closure"] and report["closure"] and report["readings_closure"] != report["closure"]:
        print(
            f"note: the readings were simulated with the {report['readings_closure']} closure (their header), "
            f"this fit uses the {report['closure']} one (--closure {report['readings_closure']} to fit with the same model)"
        )
    if report["closure"] == "rigid" and measured["gauge_model"] != "midline":
        print("closure: rigid (the elastic closure models midline gauges only)")
    if measured["gauge_force_n"]:
        if report["gauge_force_modelled"]:
            print("gauge force: modelled (each gauge's force loads the elastostatic equilibrium of its reading)")
        else:
            print("gauge force: its bias on the readings is not modelled by this fit (use the elastic closure of the full model)")
    print(f"corrections are added to the start geometry ({report['start_geometry']}); calibrated value = start + correction")
    print(
        f"std for sigma = {report['sigma_mm']:g} mm per raw gauge reading ({report['sigma_from']}), "
        "eq. (12) with the correlated noise of eq. (14)"
    )
    print(f"{'parameter':22} {'correction':>12} {'std':>10}   {'calibrated (absolute)':>21}")
    flagged = set(report["std_larger_than_estimate"])
    for n in names:
        u = units[n]
        note = "   std larger than the correction" if n in flagged else ""
        value, spread = report["corrections"][n], unc.std[names.index(n)]
        print(f"{n:22} {value:+9.4f} {u:3}{spread:7.4f} {u:3}   {report['absolute'][n]:+17.4f} {u:3}{note}")
    if len(names) > 1:
        _print_correlation(names, unc.correlation)
    if report["differences"]:
        print("differences drho_i - dL_i (correction, std):")
        for c in report["differences"]:
            print(f"  {c['name']:20} {c['value_mm']:+9.4f} mm {c['std_mm']:8.4f} mm")
    short = len(names) > 6
    print(
        "directions the readings observe (SVD of the reading Jacobian, best first; value and std in mm or deg"
        + ("; coefficients >= 0.1 shown, all in --json):" if short else "):")
    )
    for c in unc.directions:
        terms = " ".join(f"{v:+.3f} {n}" for v, n in zip(c.coefficients, names) if abs(v) >= (0.1 if short else 5e-4))
        print(f"  s = {c.singular_value:<8.4g} {c.value:+9.4f} {c.std:8.4f}   {terms}")
    print(f"residual rms: {report['residual_rms_mm_before']:.4f} mm before, {report['residual_rms_mm_after']:.4f} mm after")
    print(f"{'reading':8} {'before [mm]':>12} {'after [mm]':>12}")
    for label, b, a in zip(labels, mm(result.residuals_before), mm(result.residuals_after)):
        print(f"{label:8} {b:12.4f} {a:12.4f}")
    if report["geometry_written"]:
        print(f"wrote the calibrated geometry (absolute values) to {report['geometry_written']}")


def _print_correlation(names: list[str], correlation: np.ndarray) -> None:
    if len(names) <= 8:
        print("correlation of the estimates:")
        print(" " * 14 + " ".join(f"{n:>10}" for n in names))
        for n, row in zip(names, correlation):
            print(f"  {n:12}" + " ".join(f"{v:+10.3f}" for v in row))
        return
    strong = [(names[i], names[j], correlation[i, j]) for i in range(len(names)) for j in range(i) if abs(correlation[i, j]) >= 0.9]
    strong.sort(key=lambda pair: -abs(pair[2]))
    shown = "" if len(strong) <= 10 else "; the 10 strongest shown"
    print(f"correlation of the estimates: {len(strong)} pair(s) with |r| >= 0.9{shown} (the whole matrix is in --json)")
    for a, b, r in strong[:10]:
        print(f"  {a} ~ {b}: {r:+.3f}")
