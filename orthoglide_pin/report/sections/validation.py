"""Report section: model validation, full model against the PSS model.

Six parameters only (the models must agree), one error parameter beyond the paper's
assumptions at a time, and the maps of the TCP difference over a workspace slice.
"""

from __future__ import annotations

import numpy as np

from ...errors import OrthoglideError
from ...machine.geometry import MAX_ERROR_ANGLE, Geometry, from_boundary
from ...machine.machine import Machine
from ...machine.pss import PSSModel
from ...study.comparison import beyond_assumptions, six_parameter_agreement
from ...study.full_model import full_model_poses
from .. import markdown as md
from .. import plots
from ..section import ReportContext, Section, report_geometry
from ..settings import ReportSettings

#: Error parameter of the second workspace map, and its value added [deg].
MAP_TILT = "axis_tilt_x_a"
MAP_TILT_DEG = 0.1

EFFECT_HEADER = (
    "parameter",
    "magnitude",
    "max TCP difference [mm]",
    "platform orientation [mrad]",
    "rigid closure residual [mm]",
    "max reading change [mm]",
)


#: What the full model is, per closure (the section's first paragraph).
CLOSURE_TEXT = {
    "elastic": "Full model: the unloaded elastostatic equilibrium (VJM model, `--closure elastic`). Where the rigid loops close "
    "it is the rigid closure; where they cannot (the rows with a rigid closure residual well above 1e-9 mm: tilts that "
    "take an axis out of its leg's plane, unequal bars or short sides) the mechanism closes by deforming, and that column "
    "says by how much the rigid loops miss.",
    "rigid": "Full model: the rigid closure (`--closure rigid`): where the loops cannot close, a least-squares compromise whose "
    "answer depends on the solver's weights (see the elastostatic model for the physical one).",
}

#: Points per axis of the coarse grids on which the slice of the largest tilt effect is
#: searched (the map itself is then computed on the full grid of that slice only).
SEARCH_POINTS = 9


def _slice_map(geometry: Geometry, g: Geometry, xs: np.ndarray, z: float, machine: Machine, closure: str = "rigid") -> np.ndarray:
    """|TCP full - TCP PSS| [mm] of ``g`` on the slice ``z``, commanded by ``geometry``'s nominal."""
    nominal = PSSModel.from_geometry(geometry.nominal())
    pss = PSSModel.from_geometry(geometry)
    machine.set_geometry(g)
    values = np.full((len(xs), len(xs)), np.nan)  # NaN: outside the actuator limits
    above: dict[int, np.ndarray] = {}  # the row before's deformations, by column
    for i, y in enumerate(xs):
        columns, rhos_row = _row_commands(nominal, xs, y, z)
        if not columns:
            continue
        # a grid row in one stacked elastostatic solve, warm-started from the row before;
        # no rigid residuals needed once the rigid loops miss
        poses = full_model_poses(machine, rhos_row, closure, deformations=_from_above(above, columns), rigid_residuals=False)
        above = {} if poses.deformation is None else dict(zip(columns, poses.deformation))
        values[i, columns] = np.linalg.norm(poses.tcp - pss.direct_kinematics(rhos_row), axis=1) * 1e3
    return values


def _from_above(above: dict[int, np.ndarray], columns: list[int]) -> np.ndarray | None:
    """Warm starts of a grid row's columns: the row before's deformation in the same column,
    or in its nearest column where the row before stops short (None for the first row)."""
    if not above:
        return None
    known = np.array(sorted(above))
    return np.array([above[j] if j in above else above[int(known[np.argmin(np.abs(known - j))])] for j in columns])


def _row_commands(nominal: PSSModel, xs: np.ndarray, y: float, z: float) -> tuple[list[int], np.ndarray]:
    """The grid columns of the TCPs ``(x, y, z)`` [m] within the actuator limits, and their commands [m]."""
    points = np.column_stack([xs, np.full(len(xs), y), np.full(len(xs), z)])
    try:  # the whole row at once; then the limits point by point
        candidates = list(enumerate(nominal.inverse_kinematics(points, check_limits=False)))
    except OrthoglideError:  # a point out of reach of a leg: each point alone
        candidates = []
        for j, point in enumerate(points):
            try:
                candidates.append((j, nominal.inverse_kinematics(point, check_limits=False)))
            except OrthoglideError:
                continue
    columns, rhos = [], []
    for j, rho in candidates:
        try:
            nominal.check_actuators(rho)
        except OrthoglideError:
            continue
        columns.append(j)
        rhos.append(rho)
    return columns, np.array(rhos).reshape(-1, 3)


def slice_candidates(geometry: Geometry) -> tuple[float, ...]:
    """z values [m] of the slices searched for the largest effect: half the lower limit, 0, the upper limit."""
    return (0.5 * geometry.rho_min, 0.0, geometry.rho_max)


def workspace_maps(
    geometry: Geometry, points: int, machine: Machine | None = None, closure: str = "rigid"
) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """The grid [mm] and the maps of :func:`workspace_slice_maps` (without the slice)."""
    xs_mm, maps, _ = workspace_slice_maps(geometry, points, machine, closure)
    return xs_mm, maps


def _largest(values: np.ndarray) -> float:
    return float(np.nanmax(values)) if np.any(~np.isnan(values)) else -1.0


def workspace_slice_maps(
    geometry: Geometry, points: int, machine: Machine | None = None, closure: str = "rigid", rigid_machine: Machine | None = None
) -> tuple[np.ndarray, dict[str, np.ndarray], str]:
    """Full-vs-PSS TCP distance [mm] over the workspace slice where the tilt's effect is
    largest (of :func:`slice_candidates`), nominal commands.

    The slice is chosen on coarse grids (:data:`SEARCH_POINTS` per axis, or ``points`` if
    fewer); the maps are computed on the full grid of the chosen slice.
    ``machine`` is moved (in place) to each map's geometry; default: one built here.
    ``closure``: the full model's closure (:data:`~orthoglide_pin.study.full_model.CLOSURES`).
    ``rigid_machine``: the machine of the six-parameter map (default ``machine``): its
    loops close, so one whose elastostatic model is never built is cheaper to move.

    Returns:
        The grid (``points`` values per axis, TCP x and y) [mm]; per map title a
        ``points x points`` array indexed ``[y, x]`` [mm], NaN outside the actuator
        limits; and the slice, as text (``"z = 60 mm, the largest effect of z = ..."``).
    """
    xs = np.linspace(geometry.rho_min, geometry.rho_max, points)
    # The extra tilt goes towards zero when adding it would pass the largest angle accepted.
    current, step = geometry.parameter(MAP_TILT), from_boundary(MAP_TILT, MAP_TILT_DEG)
    if abs(current + step) > MAX_ERROR_ANGLE:
        step = -step
    tilted = geometry.with_parameter(MAP_TILT, current + step)
    tilted_title = f"with {MAP_TILT} {'+' if step > 0 else '-'} {MAP_TILT_DEG:g} deg"
    machine = machine or Machine(geometry)
    coarse = np.linspace(geometry.rho_min, geometry.rho_max, min(points, SEARCH_POINTS))
    candidates = {z: _slice_map(geometry, tilted, coarse, z, machine, closure) for z in slice_candidates(geometry)}
    z = max(candidates, key=lambda level: _largest(candidates[level]))
    searched = ", ".join(f"{v * 1e3:g}" for v in candidates)
    where = f"z = {z * 1e3:g} mm, the largest effect of z = {searched} mm"
    if len(coarse) != points:
        where += f" (searched on {len(coarse)} x {len(coarse)} grids)"
    tilted_map = candidates[z] if len(coarse) == points else _slice_map(geometry, tilted, xs, z, machine, closure)
    six = _slice_map(geometry, geometry, xs, z, rigid_machine or machine, closure)
    maps = {"six parameters of this geometry": six, tilted_title: tilted_map}
    return xs * 1e3, maps, where


def section(context: ReportContext, settings: ReportSettings) -> Section:
    """Six-parameter agreement, error effects at 0.1 mm or 0.1 deg, workspace maps."""
    geometry = context.geometry
    # One machine for the rigid closures and the elastostatic equilibria: moving it costs no
    # more for its elastostatic model, which follows only where it is read (the rigid loops miss).
    machine = context.scratch_machine
    closure = settings.closure
    six = six_parameter_agreement(geometry, settings.samples, settings.seed, settings.grid, machine=machine, closure=closure)
    base = geometry.nominal_with(drho=geometry.drho, dL=geometry.dL)
    effects = beyond_assumptions(base, grid=settings.grid, machine=machine, closure=closure)
    s6 = {**six.to_mm(), "geometries": settings.samples + 1}
    effect_records = [e.to_mm() for e in effects]
    xs_mm, maps, where = workspace_slice_maps(geometry, settings.workspace_grid, machine, closure)
    figure = "workspace_difference.png"
    plots.workspace_difference(xs_mm, xs_mm, maps, context.folder / figure, slice_text=where)
    rows = [
        [
            r["parameter"],
            f"{r['magnitude']:g} {r['unit']}",
            r["max_tcp_difference_mm"],
            r["max_orientation_error_mrad"],
            r["closure_residual_mm"],
            r["max_reading_change_mm"],
        ]
        for r in effect_records
        if r["magnitude"] == 0.1
    ]
    text = md.join(
        CLOSURE_TEXT[closure],
        f"Six parameters only ({s6['geometries']} geometries, {s6['postures']} postures, grid {settings.grid}^3 of the actuator box "
        f"plus the seven postures): the full model equals the PSS model to {s6['max_tcp_difference_mm']:.2g} mm (TCP), "
        f"{s6['max_orientation_error_mrad']:.2g} mrad (platform), {s6['max_reading_difference_mm']:.2g} mm (readings); "
        f"largest rigid closure residual {s6['max_closure_residual_mm']:.2g} mm."
        + (
            f" {s6['unreachable_grid_points']} grid points of the actuator box have no assembly for these geometries "
            "and were left out (the reachable part of the box is compared)."
            if s6["unreachable_grid_points"]
            else ""
        ),
        "One error parameter beyond the paper's assumptions at a time (full model minus PSS prediction), at 0.1 mm or 0.1 deg:",
        md.table(EFFECT_HEADER, rows),
        md.image(
            figure, "Full-vs-PSS TCP difference over the workspace slice where the tilt's effect is largest (nominal commands), log10 mm"
        ),
    )
    data = {
        "model_validation_closure": closure,
        "six_parameters": s6,
        "beyond_assumptions": effect_records,
        "workspace_difference_mm": {
            k: {
                "max": float(np.nanmax(v)),
                "grid_mm": xs_mm.tolist(),
                # every cell shown in the map, [y index][x index]; null outside the actuator limits
                "values_mm": [[None if np.isnan(c) else float(c) for c in row] for row in v],
            }
            for k, v in maps.items()
        },
    }
    where = report_geometry(
        context,
        f": its six parameters and {settings.samples} random six-parameter draws about its nominal dimensions, one error "
        f"parameter at a time added to its six, and for the map also {MAP_TILT} + {MAP_TILT_DEG:g} deg",
    )
    return Section("Model validation", text, data, (figure,), geometry=where)
