"""orthoglide-pin: the Orthoglide's full multibody model and its calibration study.

The main objects:

* :class:`~orthoglide_pin.machine.geometry.Geometry` and :data:`~orthoglide_pin.machine.geometry.PROTOTYPE`;
* :class:`~orthoglide_pin.machine.machine.Machine`: one machine, built once from a geometry, updated in place;
* :class:`~orthoglide_pin.machine.model.OrthoglideModel`: the Pinocchio tree and its loop closures;
* :class:`~orthoglide_pin.machine.closure.ClosureSolver`: the closed-chain solver;
* :class:`~orthoglide_pin.machine.pss.PSSModel`: the paper's simplified model;
* :func:`~orthoglide_pin.machine.postures.solve_postures`: the seven calibration postures.
"""

from .errors import (
    ActuatorRangeError,
    ClosureError,
    GeometryError,
    OrthoglideError,
    UnreachableError,
)
from .machine.closure import ClosureResult, ClosureSolver
from .machine.geometry import PROTOTYPE, Geometry, dump_geometry, load_geometry
from .machine.machine import Machine
from .machine.model import OrthoglideModel
from .machine.postures import POSTURES, commanded_actuators, solve_postures
from .machine.pss import PSSModel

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
