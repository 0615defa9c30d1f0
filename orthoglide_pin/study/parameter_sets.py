"""Parameter sets by name: one grammar for every command that takes ``--params``.

A specification is a comma or ``+`` separated list of set names and parameter names:
``all`` or ``six`` (the paper's six), ``rho`` (encoder offsets), ``L`` (leg lengths),
``tilts`` (actuator axis tilts), ``offsets`` (actuator axis offsets), ``extended`` (every
parameter), or names such as ``drho_x``; e.g. ``six+tilts`` or ``rho,dL_x``.
"""

from __future__ import annotations

from ..errors import GeometryError
from ..machine.geometry import PARAMETERS, SIX_PARAMETERS

TILTS = tuple(f"axis_tilt_{leg}_{c}" for leg in "xyz" for c in "ab")
OFFSETS = tuple(f"axis_offset_{leg}_{c}" for leg in "xyz" for c in "ab")

#: Set name -> its parameters.
SETS = {
    "all": SIX_PARAMETERS,
    "six": SIX_PARAMETERS,
    "rho": SIX_PARAMETERS[:3],
    "L": SIX_PARAMETERS[3:],
    "tilts": TILTS,
    "offsets": OFFSETS,
    "extended": tuple(PARAMETERS),
}


def resolve_parameters(spec: str | list[str] | tuple[str, ...]) -> tuple[str, ...]:
    """Parameter names from a specification (module docstring) or a sequence of names.

    Raises:
        GeometryError: an unknown name, an empty specification, or a parameter named
            twice (the overlaps of sets, such as ``six+rho``, are merged in order).
    """
    if isinstance(spec, (list, tuple)):
        names = tuple(spec)
    else:
        tokens = [t.strip() for t in spec.replace("+", ",").split(",") if t.strip()]
        listed = [t for t in tokens if t not in SETS]
        if len(set(listed)) != len(listed):
            raise GeometryError(f"parameter listed twice in {', '.join(tokens)}")
        names = tuple(dict.fromkeys(n for t in tokens for n in SETS.get(t, (t,))))
    unknown = [n for n in names if n not in PARAMETERS]
    if unknown or not names:
        raise GeometryError(
            f"unknown parameter(s) {', '.join(unknown) or '(none given)'}; use {', '.join(SETS)} "
            f"(joined by + or ,) or names from: {', '.join(PARAMETERS)}"
        )
    if len(set(names)) != len(names):
        raise GeometryError(f"parameter listed twice in {', '.join(names)}")
    return names
