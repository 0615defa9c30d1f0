"""The package's error hierarchy.

Every failure the package can diagnose raises a subclass of :class:`OrthoglideError`,
so that callers (and the CLI) can catch one type and print one line.
"""

from __future__ import annotations


class OrthoglideError(Exception):
    """Base class of every error raised on purpose by orthoglide-pin."""


class GeometryError(OrthoglideError, ValueError):
    """A geometry value or geometry file is invalid (unknown key, bad number, ...)."""


class ActuatorRangeError(OrthoglideError, ValueError):
    """Actuator values are non-finite or outside the actuator limits."""

    def __init__(self, message: str, rho_m) -> None:
        super().__init__(message)
        self.rho_m = rho_m


class UnreachableError(OrthoglideError, ValueError):
    """A pose or set of actuator values has no assembly (or is singular)."""


class ClosureError(OrthoglideError, RuntimeError):
    """The loop-closure solver did not reach the requested tolerance."""

    def __init__(self, message: str, residual_m: float, tolerance_m: float) -> None:
        super().__init__(message)
        self.residual_m = residual_m
        self.tolerance_m = tolerance_m


class ModelFileError(OrthoglideError, ValueError):
    """A robot description is invalid: URDF, Extended-URDF sidecar, or a mesh it names."""


class ElastostaticError(OrthoglideError, RuntimeError):
    """The elastostatic equilibrium cannot be found: singular posture, buckling, divergence, bad stiffness."""
