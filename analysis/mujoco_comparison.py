"""A second engine on the closure: MuJoCo on the exported MJCF, beside the package's answers.

For each geometry and posture: the package's rigid closure (exact, or least squares for
an over-constrained geometry), MuJoCo's settled state on the same mechanism (gravity off,
the actuators held at the same values by position actuators, started from the package's
closure, stepped until it stops), and the elastostatic equilibrium (the machine closes by
deforming). MuJoCo's equalities are soft: where the loops cannot close, it settles where
its constraint forces balance, another compromise.

Usage: ``python -m analysis.mujoco_comparison [--duration S] [--json]``
"""

from __future__ import annotations

import argparse
import json
import math

import numpy as np
import pinocchio as pin

from orthoglide_pin import PROTOTYPE, Geometry, OrthoglideModel, commanded_actuators
from orthoglide_pin.machine.machine import Machine
from orthoglide_pin.machine.mjcf import generate_mjcf

#: Geometries compared: the prototype (closes exactly) and one error of each over-constraining kind.
CASES = {
    "prototype": PROTOTYPE,
    "bar_diff_x 0.1 mm": PROTOTYPE.replace(bar_length_diff=(1e-4, 0.0, 0.0)),
    "axis_tilt_x_a 0.1 deg": PROTOTYPE.replace(axis_tilt=((math.radians(0.1), 0.0), (0.0, 0.0), (0.0, 0.0))),
    "revolute_tilt_x_x 0.1 deg": PROTOTYPE.replace(revolute_tilt=((math.radians(0.1), 0.0), (0.0, 0.0), (0.0, 0.0))),
}


def mujoco_settle(geometry: Geometry, q: np.ndarray, omodel: OrthoglideModel, duration_s: float) -> dict:
    """MuJoCo from configuration ``q`` (package joint order), actuators held at q's values."""
    import mujoco

    mj = mujoco.MjModel.from_xml_string(generate_mjcf(geometry))
    mj.opt.gravity[:] = 0.0
    data = mujoco.MjData(mj)
    for j in range(1, omodel.model.njoints):
        jid = mujoco.mj_name2id(mj, mujoco.mjtObj.mjOBJ_JOINT, omodel.model.names[j])
        data.qpos[mj.jnt_qposadr[jid]] = q[omodel.model.joints[j].idx_q]
    data.ctrl[:] = q[omodel.actuated]
    for _ in range(int(round(duration_s / mj.opt.timestep))):
        mujoco.mj_step(mj, data)
    mujoco.mj_forward(mj, data)
    rows = data.efc_pos[: data.nefc][data.efc_type[: data.nefc] == mujoco.mjtConstraint.mjCNSTR_EQUALITY]
    # rows: 3 connects x 3 (m), then 2 welds x (3 translation [m], 3 rotation)
    translation = np.concatenate([rows[:9], rows[9:12], rows[15:18]])
    rotation = np.concatenate([rows[12:15], rows[18:21]])
    tcp = data.site_xpos[mujoco.mj_name2id(mj, mujoco.mjtObj.mjOBJ_SITE, "tcp")].copy()
    return {
        "tcp": tcp,
        "max_translation_violation_m": float(np.max(np.abs(translation))),
        "max_rotation_violation": float(np.max(np.abs(rotation))),
        "max_speed": float(np.max(np.abs(data.qvel))),
    }


def compare(label: str, geometry: Geometry, posture: str, duration_s: float) -> dict:
    """One row of the comparison (lengths in mm)."""
    machine = Machine(geometry)  # one machine: its rigid closure and its elastostatic model
    omodel, solver = machine.omodel, machine.solver
    rho = commanded_actuators(geometry, posture)
    closure = solver.solve(rho)
    data = omodel.model.createData()
    pin.framesForwardKinematics(omodel.model, data, closure.q)
    tcp = data.oMf[omodel.frame_id("tcp")].translation.copy()
    engine = mujoco_settle(geometry, closure.q, omodel, duration_s)
    elastic_tcp = machine.elastostatics.solve(rho).tcp
    return {
        "geometry": label,
        "posture": posture,
        "package_closure": "exact" if closure.exact else "least squares",
        "package_residual_mm": closure.residual_m * 1e3,
        "mujoco_translation_violation_mm": engine["max_translation_violation_m"] * 1e3,
        "mujoco_rotation_violation": engine["max_rotation_violation"],
        "mujoco_max_speed": engine["max_speed"],
        "tcp_mujoco_minus_package_mm": float(np.linalg.norm(engine["tcp"] - tcp)) * 1e3,
        "tcp_elastostatic_minus_package_mm": float(np.linalg.norm(elastic_tcp - tcp)) * 1e3,
        "tcp_mujoco_minus_elastostatic_mm": float(np.linalg.norm(engine["tcp"] - elastic_tcp)) * 1e3,
    }


def run(
    cases: dict[str, Geometry] | None = None, postures: tuple[str, ...] = ("YMax", "ZMin"), duration_s: float = 3.0, quiet: bool = True
) -> list[dict]:
    """Every case at every posture; prints a table unless ``quiet``."""
    rows = [compare(label, g, p, duration_s) for label, g in (cases or CASES).items() for p in postures]
    if not quiet:
        print(
            f"{'geometry':26} {'posture':7} {'package':13} {'residual [mm]':>13} {'MuJoCo gap [mm]':>15} "
            f"{'TCP MuJoCo-pkg [mm]':>19} {'elastic-pkg [mm]':>16} {'MuJoCo-elastic [mm]':>19}"
        )
        for r in rows:
            print(
                f"{r['geometry']:26} {r['posture']:7} {r['package_closure']:13} {r['package_residual_mm']:13.2e} "
                f"{r['mujoco_translation_violation_mm']:15.2e} {r['tcp_mujoco_minus_package_mm']:19.4f} "
                f"{r['tcp_elastostatic_minus_package_mm']:16.4f} {r['tcp_mujoco_minus_elastostatic_mm']:19.4f}"
            )
    return rows


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0], formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    parser.add_argument("--duration", type=float, default=3.0, help="simulated time per case [s]")
    parser.add_argument("--json", action="store_true", help="print the rows as JSON (lengths in mm)")
    args = parser.parse_args(argv)
    rows = run(duration_s=args.duration, quiet=args.json)
    if args.json:
        print(json.dumps(rows, indent=1))


if __name__ == "__main__":
    main()
