"""One Orthoglide: its geometry, URDF, closed-chain model, solver, PSS model, postures and gauges.

Imports only the generic core (:mod:`orthoglide_pin.closedchain`) and the package's errors.
"""
