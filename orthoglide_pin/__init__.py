"""orthoglide-pin: the Orthoglide's full multibody model and its calibration study.

The main objects:

* :class:`~orthoglide_pin.geometry.Geometry` and :data:`~orthoglide_pin.geometry.PROTOTYPE`;
* :class:`~orthoglide_pin.model.OrthoglideModel`: the Pinocchio tree and its loop closures;
* :class:`~orthoglide_pin.closure.ClosureSolver`: the closed-chain solver;
* :class:`~orthoglide_pin.pss.PSSModel`: the paper's simplified model;
* :func:`~orthoglide_pin.postures.solve_postures`: the seven calibration postures.
"""

from .closure import ClosureResult, ClosureSolver
from .errors import (
    ActuatorRangeError,
    ClosureError,
    GeometryError,
    OrthoglideError,
    UnreachableError,
)
from .geometry import PROTOTYPE, Geometry, dump_geometry, load_geometry
from .model import OrthoglideModel
from .postures import POSTURES, commanded_actuators, solve_postures
from .pss import PSSModel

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
    "OrthoglideError",
    "OrthoglideModel",
    "PSSModel",
    "UnreachableError",
    "commanded_actuators",
    "dump_geometry",
    "load_geometry",
    "solve_postures",
]
