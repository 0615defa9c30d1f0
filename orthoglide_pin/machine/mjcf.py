"""The Orthoglide as MJCF: the same mechanism for MuJoCo and Pinocchio's MJCF parser.

Built from the URDF and sidecar of :mod:`orthoglide_pin.machine.urdf` by the generic
exporter :func:`orthoglide_pin.closedchain.mjcf.chain_to_mjcf`: 18 joints in one root
body, sites at the ten cut frames and the TCP, three ``connect`` equalities (the
parallelogram cuts) and two ``weld`` equalities (the platform mounts of the Y and Z
legs), and the three actuators as ``<position>`` actuators whose control is the
actuator joint value ``q_i = rho_i - L`` [m].
"""

from __future__ import annotations

from pathlib import Path

from ..closedchain.mjcf import PositionActuation, chain_to_mjcf
from ..files import OutputError, check_file_target, write_text_atomically
from .geometry import PROTOTYPE, Geometry
from .model import OrthoglideModel

#: Gains of the position actuators: 2e4 N/m and 400 N s/m (assumed; they drive carriages
#: of about 0.34 kg plus the legs, critically damped well inside a millisecond step).
ACTUATION = PositionActuation(kp=2.0e4, kv=4.0e2)


def generate_mjcf(geometry: Geometry = PROTOTYPE) -> str:
    """MJCF text of the Orthoglide for ``geometry`` (metres, radians)."""
    chain = OrthoglideModel.from_geometry(geometry).chain
    return chain_to_mjcf(chain, "orthoglide", ACTUATION, extra_sites=("tcp",))


def write_mjcf(directory: Path, geometry: Geometry = PROTOTYPE, stem: str = "orthoglide", force: bool = False) -> Path:
    """Write ``<stem>.xml`` into ``directory`` (atomically; see :mod:`orthoglide_pin.files`); return its path.

    Raises:
        OrthoglideError: the target exists and not ``force``, is not a regular file, or
            cannot be written.
    """
    directory = Path(directory)
    path = directory / f"{stem}.xml"
    if directory.is_dir():  # refuse before building anything
        check_file_target(path, force)
    text = generate_mjcf(geometry)
    try:
        directory.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputError(f"cannot create the folder {directory}: {exc.strerror}") from None
    return write_text_atomically(path, text, force=force)


__all__ = ["ACTUATION", "generate_mjcf", "write_mjcf"]
