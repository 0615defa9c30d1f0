"""The calibrated machine file: a geometry YAML with the identified absolute values.

``calibrate --write-geometry`` writes the start geometry (the nominal file, or the
built-in prototype) with each identified parameter replaced by its absolute value
(start value + correction), preceded by a comment block saying where it comes from:
the readings, the measurement, the method, the parameter set, the residual rms and each
estimate's std. It is an ordinary geometry file (:func:`~orthoglide_pin.machine.geometry.load_geometry`
reads it, so every command accepts it), and it reads back to the identified geometry to
the file's 1e-12 mm rounding.
"""

from __future__ import annotations

from pathlib import Path

from ..errors import OrthoglideError
from ..files import write_text_atomically
from ..machine.geometry import Geometry, dump_geometry, parameter_unit, to_boundary


class CalibrationFileError(OrthoglideError):
    """The calibrated geometry cannot be written (existing file, unwritable folder)."""


def check_writable(path: str | Path, force: bool = False) -> Path:
    """Refuse, before any work, a target that exists (without ``force``) or cannot be created."""
    path = Path(path)
    if path.exists() and not force:
        raise CalibrationFileError(f"refusing to overwrite {path} (use --force)")
    if path.exists() and not path.is_file():
        raise CalibrationFileError(f"cannot write {path}: not a regular file")
    folder = path.parent if str(path.parent) else Path(".")
    if not folder.is_dir():
        raise CalibrationFileError(f"cannot write {path}: folder {folder} does not exist")
    return path


def calibrated_geometry_text(
    start: Geometry,
    identified: Geometry,
    corrections: dict[str, float],
    std: dict[str, float] | None,
    provenance: dict[str, str],
) -> str:
    """YAML text of ``identified`` with a comment block.

    Args:
        start: The geometry the corrections were added to.
        identified: Start + corrections (SI).
        corrections: ``{name: correction}`` in SI (m or rad).
        std: ``{name: std}`` in boundary units (mm or deg), or None.
        provenance: Ordered ``{label: text}`` lines (source readings, measurement, method, ...).
    """
    lines = ["Calibrated geometry written by `orthoglide calibrate` (mm, deg).", "Absolute values = start geometry + corrections."]
    lines += [f"{label}: {' '.join(str(text).split())}" for label, text in provenance.items()]
    lines.append("parameter: start value + correction = calibrated value (std)")
    for name, correction in corrections.items():
        unit = parameter_unit(name)
        before, after = to_boundary(name, start.parameter(name)), to_boundary(name, identified.parameter(name))
        spread = "" if std is None else f" (std {std[name]:.4g} {unit})"
        lines.append(f"  {name}: {before:+.6f} {to_boundary(name, correction):+.6f} = {after:+.6f} {unit}{spread}")
    return "".join(f"# {line}\n" for line in lines) + dump_geometry(identified)


def write_calibrated_geometry(path: str | Path, text: str, force: bool = False) -> Path:
    """Write the text atomically; an existing file only with ``force``."""
    check_writable(path, force)
    try:
        return write_text_atomically(path, text, force=force)
    except OrthoglideError as exc:
        raise CalibrationFileError(str(exc)) from None
