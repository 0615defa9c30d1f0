"""Generic closed kinematic chains on Pinocchio: knows nothing of the Orthoglide.

Loading a URDF with its Extended-URDF sidecar, constraint models, the closure solver for
over-constrained chains and the implicit-function sensitivity belong here.
"""
