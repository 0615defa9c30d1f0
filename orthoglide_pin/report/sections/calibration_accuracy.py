"""Report section: the accuracy of the built-in example before and after calibration."""

from __future__ import annotations

from ...machine.geometry import to_boundary
from ...machine.machine import Machine
from ...study.calibration_example import EXAMPLE_DL_MM, EXAMPLE_DRHO_MM, EXAMPLE_TILTS_DEG, run_example
from .. import markdown as md
from ..accuracy_plot import accuracy_comparison
from ..section import ReportContext, Section
from ..settings import ReportSettings


def _label(key) -> str:
    return "nominal" if key == "nominal" else f"{key[1]} ({'noise-free' if key[0] == 0.0 else f'sigma {key[0]:g} mm'})"


def section(context: ReportContext, settings: ReportSettings) -> Section:
    """Accuracy maps of the simulated example: nominal, six-parameter and extended calibration."""
    # The report's scratch machine is moved through the controller models and the fits'
    # geometries: it already holds a sensitivity model, and the nominal start of the paper
    # identification's fits (prediction and Jacobian), which these fits start from too. One
    # more machine plays the true machine (closures only).
    machines = {"actual": Machine(context.geometry), "model": context.scratch_machine}
    study = run_example(context.geometry, (0.0, context.sigma_mm), settings.seed, settings.accuracy_grid, **machines)
    figure = "calibration_accuracy.png"
    shown = {_label(k): m for k, m in study.maps.items() if k == "nominal" or k[0] == context.sigma_mm}
    accuracy_comparison(shown, context.folder / figure)
    rows, maps = [], {}
    for key, result in study.maps.items():
        ex, ey, ez = result.per_axis_max * 1e3
        rows.append([_label(key), result.max * 1e3, result.rms * 1e3, ex, ey, ez])
        entry = result.to_json()
        if key in study.fits:
            fit = study.fits[key]
            entry["corrections"] = {n: to_boundary(n, v) for n, v in fit.parameters.items()}
            entry["residual_rms_mm_after"] = fit.rms_after * 1e3
        maps[_label(key)] = entry
    grid = settings.accuracy_grid
    inside = len(study.maps["nominal"].targets)
    text = md.join(
        md.text(
            "The true machine has the report geometry's "
            f"nominal dimensions and the built-in example's errors: drho = {list(EXAMPLE_DRHO_MM)} mm, dL = {list(EXAMPLE_DL_MM)} mm "
            f"and actuator axis tilts {[list(p) for p in EXAMPLE_TILTS_DEG]} deg (per leg, a and b). Its twelve readings are "
            f"simulated with the full model (noise-free, and with sigma = {context.sigma_mm:g} mm per raw reading, seed "
            f"{settings.seed}), calibrated from the nominal geometry with the six parameters of the paper and with the six "
            "plus the six axis tilts (12 parameters from 12 readings: exactly determined). Each result is the controller's "
            "model: for every target it commands the actuators by its full closed-chain inverse kinematics (orthoglide "
            "compensate), the true machine closes its loops there, and the table gives its TCP error (orthoglide accuracy). "
            f"Grid: {grid}^3 targets on the cube [rho_min, rho_max]^3, {inside} of them inside the workspace."
        ),
        md.table(["controller model (readings)", "max [mm]", "rms [mm]", "max x [mm]", "max y [mm]", "max z [mm]"], rows),
        md.image(figure, f"|TCP error| of the true machine per controller model (sigma {context.sigma_mm:g} mm), one linear scale from 0"),
        md.text(
            "Noise-free, the twelve-parameter calibration recovers the machine (what is left is the fit's tolerance); with "
            "gauge noise, twelve parameters from twelve readings amplify it, and the six parameters alone cannot absorb the tilts."
        ),
        md.text(
            "This section uses the rigid closure whatever the report's closure. The tilts a over-constrain the machine; under "
            "the elastostatic closure (the physical answer) they are nearly unidentifiable from these twelve readings (for the "
            "prototype the smallest singular values of the twelve-parameter Jacobian drop about 500-fold: docs/elastostatics.md), "
            "because the rigid closure's least-squares compromise gives the readings a sensitivity the machine does not have. "
            "A twelve-parameter calibration of the real machine needs more readings (orthoglide design)."
        ),
    )
    data = {
        "calibration_accuracy": {
            "truth": {
                "drho_mm": list(EXAMPLE_DRHO_MM),
                "dL_mm": list(EXAMPLE_DL_MM),
                "axis_tilt_deg": [list(p) for p in EXAMPLE_TILTS_DEG],
            },
            "closure": "rigid",
            "sigma_mm": context.sigma_mm,
            "seed": settings.seed,
            "grid_points_per_axis": grid,
            "maps": maps,
        }
    }
    where = "not the report's geometry but the built-in example's simulated true machine, and its calibrations"
    return Section("Accuracy before and after calibration (simulated example)", text, data, (figure,), geometry=where)
