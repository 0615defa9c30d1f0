"""Report section: stiffness and loads, from the elastostatic (VJM) model.

The Cartesian stiffness at the seven postures, a map of the smallest translational
eigen-stiffness over the z = 0 slice, the deflection under gravity, the bias of the
paper's observations from the gauges' own force (next to sigma), and the rigid
least-squares against the elastostatic TCP discrepancy for the over-constrained errors.
"""

from __future__ import annotations

import numpy as np

from ...errors import OrthoglideError
from ...machine.elastostatics import STANDARD_GRAVITY, make_loads
from ...machine.postures import POSTURES, commanded_actuators
from ...machine.pss import PSSModel
from ...machine.sections import CircularSection
from ...study.elastic_comparison import VARIATIONS, elastostatic_comparison
from ...study.gauge_force import gauge_force_bias
from .. import markdown as md
from .. import plots
from ..section import ReportContext, Section, report_geometry
from ..settings import ReportSettings

#: The over-constrained errors of the comparison (X leg; the others are alike by symmetry).
COMPARED = ("axis_tilt_x_a", "bar_diff_x", "revolute_tilt_x_x", "short_side_diff_x")
#: Gauge force of the bias table [N].
GAUGE_FORCE_N = 1.0


def _section_text(section) -> str:
    """The bar section in words (mm)."""
    if isinstance(section, CircularSection):
        if section.wall_thickness_m is None:
            return f"solid round bar, {section.outer_diameter_m * 1e3:g} mm"
        return f"round tube {section.outer_diameter_m * 1e3:g} x {section.wall_thickness_m * 1e3:g} mm"
    return f"rectangle {section.width_m * 1e3:g} x {section.height_m * 1e3:g} mm"


def _postures(context: ReportContext) -> tuple[list, list]:
    model = context.machine.elastostatics
    gravity = make_loads(gravity=(0.0, 0.0, -STANDARD_GRAVITY))
    rows, records = [], []
    for name in POSTURES:
        rho = commanded_actuators(context.geometry, name)
        unloaded = model.solve(rho, posture=name)
        loaded = model.solve(rho, gravity, q0=unloaded.q, posture=name)
        k = model.stiffness(unloaded)
        sag = (loaded.tcp - unloaded.tcp) * 1e6
        eig = k.translational_eigenvalues * 1e-6
        rows.append([name, *eig, *sag, float(np.linalg.norm(loaded.platform_rotation_rad - unloaded.platform_rotation_rad)) * 1e3])
        records.append(
            {
                "name": name,
                "translational_eigenvalues_N_per_um": eig.tolist(),
                "translational_stiffness_N_per_mm": (k.translational * 1e-3).tolist(),
                "gravity_deflection_um": sag.tolist(),
                "gravity_actuator_forces_N": loaded.actuator_forces_N.tolist(),
                "preload_energy_J": unloaded.elastic_energy_J,
            }
        )
    return rows, records


def _map(context: ReportContext, points: int) -> tuple[np.ndarray, np.ndarray]:
    g = context.geometry
    model = context.machine.elastostatics
    nominal = PSSModel.from_geometry(g.nominal())
    xs = np.linspace(g.rho_min, g.rho_max, points)
    values = np.full((points, points), np.nan)
    for i, y in enumerate(xs):
        for j, x in enumerate(xs):
            try:
                rho = nominal.inverse_kinematics(np.array([x, y, 0.0]))
                nominal.check_actuators(rho)
                values[i, j] = model.stiffness(model.solve(rho)).translational_eigenvalues[0] * 1e-6
            except OrthoglideError:
                continue  # out of reach: blank
    return xs * 1e3, values


def section(context: ReportContext, settings: ReportSettings) -> Section:
    """Stiffness, gravity sag, gauge-force bias and the over-constrained comparison."""
    rows, records = _postures(context)
    xs_mm, smallest = _map(context, settings.stiffness_grid)
    figure = "stiffness_map.png"
    plots.stiffness_map(xs_mm, xs_mm, smallest, context.folder / figure)
    bias = gauge_force_bias(context.geometry, GAUGE_FORCE_N, machine=context.machine)
    sigma_um = context.sigma_mm * 1e3
    bias_rows = [
        [b.reading, b.posture, max(b.yield_at_zero_m) * 1e6, max(b.yield_at_posture_m) * 1e6, max(b.bias_m, key=abs) * 1e6] for b in bias
    ]
    worst = max(abs(r[-1]) for r in bias_rows)
    variations = VARIATIONS[: settings.stiffness_variations]
    compared = elastostatic_comparison(context.geometry, COMPARED, grid=2, variations=variations, machine=context.scratch_machine)
    effects = [e.to_boundary() for e in compared]
    compare_rows = [
        [
            e["parameter"],
            f"{e['magnitude']:g} {e['unit']}",
            e["rigid_tcp_mm"],
            e["elastic_tcp_mm"]["default"],
            *e["elastic_tcp_spread_mm"],
            e["preload_N"],
        ]
        for e in effects
    ]
    s = context.geometry.stiffness
    text = md.join(
        "Virtual-joint model (docs/elastostatics.md): each parallelogram bar a Timoshenko beam "
        f"({_section_text(s.bar_section)}, E = {s.material.young_modulus_Pa / 1e9:g} GPa), each actuator an axial spring of "
        f"{s.actuator_stiffness_N_per_m / 1e6:g} N/um; short sides, carriages and platform rigid. Stiffness of the platform at the TCP "
        "(force with no moment), and its sag under gravity (9.80665 m/s^2 along -z):",
        md.table(
            (
                "posture",
                "k1 [N/um]",
                "k2 [N/um]",
                "k3 [N/um]",
                "sag x [um]",
                "sag y [um]",
                "sag z [um]",
                "rotation [mrad]",
            ),
            rows,
        ),
        md.image(figure, "Smallest translational eigen-stiffness [N/um] over the z = 0 slice (blank: out of reach)."),
        f"The gauges' own force ({GAUGE_FORCE_N:g} N): how far the touched point of a bar yields at Zero and at the reading's "
        "posture, and the bias of the observation (posture minus Zero); "
        f"the largest is {worst:.2f} um, {worst / sigma_um:.2f} sigma for sigma = {sigma_um:g} um.",
        md.table(("reading", "posture", "yield at Zero [um]", "yield at the posture [um]", "bias [um]"), bias_rows),
        "Over-constrained errors (0.1 mm / 0.1 deg): largest TCP distance to the PSS prediction over the actuator grid "
        "and the seven postures, rigid least-squares closure against the elastostatic equilibrium, its range over the "
        f"stiffness variations ({', '.join(name for name, _ in variations)}), and the preload with no load.",
        md.table(
            (
                "parameter",
                "magnitude",
                "rigid least squares [mm]",
                "elastostatic [mm]",
                "elastostatic min [mm]",
                "elastostatic max [mm]",
                "preload [N]",
            ),
            compare_rows,
        ),
    )
    data = {
        "stiffness_postures": records,
        "stiffness_map_smallest_N_per_um": {
            "tcp_x_mm": xs_mm.tolist(),
            "tcp_y_mm": xs_mm.tolist(),
            "values": np.where(np.isnan(smallest), None, smallest).tolist(),
        },
        "gauge_force_bias": {
            "force_N": GAUGE_FORCE_N,
            "readings": [
                {
                    "reading": b.reading,
                    "posture": b.posture,
                    "yield_at_zero_um": [v * 1e6 for v in b.yield_at_zero_m],
                    "bias_um": [v * 1e6 for v in b.bias_m],
                }
                for b in bias
            ],
            "largest_bias_over_sigma": worst / sigma_um,
        },
        "elastostatic_comparison": effects,
    }
    return Section("Stiffness and loads (elastostatic model)", text, data, figures=(figure,), geometry=report_geometry(context))
