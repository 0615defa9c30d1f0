"""orthoglide-pin: the Orthoglide's full multibody model and its calibration study.

The main objects:

* :class:`~orthoglide_pin.machine.geometry.Geometry` and :data:`~orthoglide_pin.machine.geometry.PROTOTYPE`;
* :class:`~orthoglide_pin.machine.machine.Machine`: one machine, built once from a geometry, updated in place;
* :class:`~orthoglide_pin.machine.model.OrthoglideModel`: the Pinocchio tree and its loop closures;
* :class:`~orthoglide_pin.machine.closure.ClosureSolver`: the closed-chain solver;
* :class:`~orthoglide_pin.machine.pss.PSSModel`: the paper's simplified model;
* :func:`~orthoglide_pin.machine.postures.solve_postures`: the seven calibration postures.
"""

from __future__ import annotations

import importlib

from .errors import (
    ActuatorRangeError,
    ClosureError,
    GeometryError,
    OrthoglideError,
    UnreachableError,
)

TYPE_CHECKING = False  # as typing.TYPE_CHECKING (type checkers take it as True), without importing typing for --help
if TYPE_CHECKING:
    from .machine.closure import ClosureResult, ClosureSolver
    from .machine.geometry import PROTOTYPE, Geometry, dump_geometry, load_geometry
    from .machine.machine import Machine
    from .machine.model import OrthoglideModel
    from .machine.postures import POSTURES, commanded_actuators, solve_postures
    from .machine.pss import PSSModel

#: Public names imported on first use (``import orthoglide_pin.cli`` stays light: no
#: Pinocchio, numpy or scipy until a command needs them): name -> module.
_LAZY = {
    "ClosureResult": "machine.closure",
    "ClosureSolver": "machine.closure",
    "PROTOTYPE": "machine.geometry",
    "Geometry": "machine.geometry",
    "dump_geometry": "machine.geometry",
    "load_geometry": "machine.geometry",
    "Machine": "machine.machine",
    "OrthoglideModel": "machine.model",
    "POSTURES": "machine.postures",
    "commanded_actuators": "machine.postures",
    "solve_postures": "machine.postures",
    "PSSModel": "machine.pss",
}


def __getattr__(name: str):
    if name in _LAZY:
        value = getattr(importlib.import_module(f".{_LAZY[name]}", __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY))


__version__ = "0.1.0"

__all__ = [
    "PROTOTYPE",
    "POSTURES",
    "ActuatorRangeError",
    "ClosureError",
    "ClosureResult",
    "ClosureSolver",
    "Geometry",
    "GeometryError",
    "Machine",
    "OrthoglideError",
    "OrthoglideModel",
    "PSSModel",
    "UnreachableError",
    "commanded_actuators",
    "dump_geometry",
    "load_geometry",
    "solve_postures",
]
