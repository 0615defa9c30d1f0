"""The elastostatic closure behind the rigid closure solver's interface.

:class:`ElasticClosureSolver` answers ``solve(rho, q0=None, strict=False,
allow_out_of_range=False)`` as :class:`~orthoglide_pin.machine.closure.ClosureSolver`
does, with a :class:`~orthoglide_pin.closedchain.closure.ClosureResult`, but the
configuration is the minimum-energy equilibrium of the VJM model
(:class:`~orthoglide_pin.machine.elastostatics.ElastostaticModel`, unloaded unless loads
are given): every loop closes exactly, by deforming the virtual springs where the
geometry is over-constrained. Its ``omodel`` wraps the VJM chain as an
:class:`~orthoglide_pin.machine.model.OrthoglideModel` (``model``, ``frame_id``,
``geometry``), whose frames ``<leg>_B``, ``<leg>_C``, ``<leg>_bar1_mid`` and ``tcp`` are
those of the rigid model, so :func:`~orthoglide_pin.machine.gauges.full_model_readings`,
:func:`~orthoglide_pin.machine.postures.solve_postures`,
:func:`~orthoglide_pin.machine.gauges.bar_surface_readings`, the comparison and the
viewer run on either closure unchanged.

The result's ``residual_m`` is the rigid solver's measure, the norm of the loop
residuals with the weld rotations weighted by the parallelogram width ``d`` [m], and
``exact`` compares it with the same tolerance (1e-12 m).

:func:`closure_solver` picks the closure of a :class:`~orthoglide_pin.machine.machine.Machine`
by name (``"elastic"`` or ``"rigid"``).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from ..closedchain.closure import EXACT_TOLERANCE, ClosureResult, LoopClosureSolver
from ..errors import ClosureError, ElastostaticError, OrthoglideError
from .closure import check_assembly_mode, checked_actuators
from .model import OrthoglideModel
from .pss import PSSModel

if TYPE_CHECKING:  # the elastostatic solver imports scipy: only when an elastic closure is built
    from ..closedchain.elastostatics import Loads
    from .elastostatics import ElastostaticModel
    from .machine import Machine

#: The closures a command accepts (``--closure``); the first is the default.
CLOSURES = ("elastic", "rigid")


class ElasticClosureSolver:
    """Closes the loops at actuator values by the elastostatic equilibrium (rigid solver's interface).

    Args:
        elastostatics: The elastostatic model of the geometry.
        loads: Loads of every equilibrium (default None: none, the unloaded closure).

    Attributes:
        omodel: The VJM chain as an :class:`OrthoglideModel` (frames as in the rigid model).
        model: Its Pinocchio model.
        pss: The PSS model of the geometry (actuator range, warm start, assembly mode).
        tolerance: Residual below which a closure counts as exact [m].
        last: The :class:`~orthoglide_pin.machine.elastostatics.ElastostaticResult` of the
            last solve (energy, internal forces), or None.
    """

    def __init__(self, elastostatics: ElastostaticModel, loads: Loads | None = None) -> None:
        from ..closedchain.elastostatics import NO_LOAD

        self.elastostatics = elastostatics
        self.loads = NO_LOAD if loads is None else loads
        geometry = elastostatics.geometry
        self.omodel = OrthoglideModel.from_chain(elastostatics.vjm.chain, geometry)
        self.model = self.omodel.model
        self.data = elastostatics.data  # one pin.Data per model (each holds nv^3 tensors)
        self.pss = PSSModel.from_geometry(geometry)
        self.tolerance = EXACT_TOLERANCE
        self._loops = LoopClosureSolver(elastostatics.vjm.chain, angle_weight=geometry.d, data=self.data)
        self._tcp = self.omodel.frame_id("tcp")
        self.last = None

    def solve(
        self,
        rho: np.ndarray,
        q0: np.ndarray | None = None,
        strict: bool = False,
        allow_out_of_range: bool = False,
    ) -> ClosureResult:
        """The equilibrium at actuator values ``rho`` (paper coordinates, m), as a closure result.

        Args:
            rho: Actuator values (x, y, z) [m].
            q0: Warm start (a configuration of the VJM model); default: the PSS solution
                with the springs at zero.
            strict: Raise :class:`ClosureError` unless the loops close exactly.
            allow_out_of_range: Accept actuator values outside the limits.

        Raises:
            ActuatorRangeError: non-finite values, or values outside the limits.
            UnreachableError: values with no assembly (from the PSS warm start).
            ClosureError: no equilibrium (singular posture, buckling, divergence), or
                (strict) loops left open; carries the residual.
            AssemblyModeError: the equilibrium (from ``q0``) is in the other assembly mode.
        """
        rho = checked_actuators(rho, None if allow_out_of_range else self.pss)
        try:
            result = self.elastostatics.solve(rho, self.loads, q0=q0)
        except ElastostaticError as exc:
            raise ClosureError(f"elastostatic closure: {exc}", math.nan, self.tolerance) from None
        self.last = result
        q = result.q
        r = self._loops.residual(q)
        residual = math.sqrt(float(r @ r))
        errors = self._loops.loop_errors(q)
        point = max((e.point_m for e in errors), default=0.0)
        angle = max((e.angle_rad for e in errors), default=0.0)
        exact = residual < self.tolerance
        if strict and not exact:
            raise ClosureError(f"the elastostatic closure left the loops open: residual {residual * 1e3:.3g} mm", residual, self.tolerance)
        if q0 is not None:
            self._check_assembly_mode(rho, q, residual)
        return ClosureResult(q, residual, point, angle, result.equilibrium.iterations, exact)

    def _check_assembly_mode(self, rho: np.ndarray, q: np.ndarray, residual: float) -> None:
        """As the rigid solver: the nearer PSS root to the TCP tells the assembly mode."""
        pin.forwardKinematics(self.model, self.data, q)
        tcp = pin.updateFramePlacement(self.model, self.data, self._tcp).translation
        check_assembly_mode(self.pss, rho, tcp, "the elastostatic closure", residual, self.tolerance)


def closure_solver(machine: Machine, closure: str = "elastic"):
    """The closure solver of a machine by name: ``"elastic"`` (unloaded equilibrium) or ``"rigid"``.

    The elastic one is built once per geometry (kept in :meth:`Machine.memo`).

    Raises:
        OrthoglideError: an unknown closure name.
    """
    if closure == "rigid":
        return machine.solver
    if closure != "elastic":
        raise OrthoglideError(f"unknown closure {closure!r}; known: {', '.join(CLOSURES)}")
    return machine.memo("elastic_closure", lambda: ElasticClosureSolver(machine.elastostatics))


__all__ = ["CLOSURES", "ElasticClosureSolver", "closure_solver"]
