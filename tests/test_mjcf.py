"""MJCF export: Pinocchio's MJCF parser and MuJoCo read the same closed chain as the URDF."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from orthoglide_pin import POSTURES, PROTOTYPE, ClosureSolver, OrthoglideModel, commanded_actuators
from orthoglide_pin.cli import main
from orthoglide_pin.closedchain.closure import LoopClosureSolver
from orthoglide_pin.closedchain.fivebar import FiveBar
from orthoglide_pin.closedchain.loader import closed_chain_from_urdf
from orthoglide_pin.closedchain.mjcf import chain_to_mjcf
from orthoglide_pin.machine.mjcf import generate_mjcf

from .utils import random_six_parameters

mujoco = pytest.importorskip("mujoco", reason="MuJoCo is a test dependency (pip install -e '.[test]')")


def read_with_pinocchio(tmp_path, text: str):
    path = tmp_path / "model.xml"
    path.write_text(text)
    model, constraints, _, _ = pin.buildModelsAndConstraintsFromMJCF(str(path))
    return model, list(constraints["point_anchor_constraint_models"]) + list(constraints["frame_anchor_constraint_models"])


def to_model(source: pin.Model, target: pin.Model, q: np.ndarray) -> np.ndarray:
    """Configuration of ``target`` with the joint values of ``source`` (joints matched by name)."""
    out = pin.neutral(target)
    for j in range(1, source.njoints):
        joint, k = source.joints[j], target.joints[target.getJointId(source.names[j])]
        out[k.idx_q : k.idx_q + k.nq] = q[joint.idx_q : joint.idx_q + joint.nq]
    return out


def to_mujoco(model: pin.Model, mj_model, q: np.ndarray) -> np.ndarray:
    qpos = mj_model.qpos0.copy()
    for j in range(1, model.njoints):
        jid = mujoco.mj_name2id(mj_model, mujoco.mjtObj.mjOBJ_JOINT, model.names[j])
        qpos[mj_model.jnt_qposadr[jid]] = q[model.joints[j].idx_q]
    return qpos


def from_mujoco(model: pin.Model, mj_model, qpos: np.ndarray) -> np.ndarray:
    q = np.zeros(model.nq)
    for j in range(1, model.njoints):
        jid = mujoco.mj_name2id(mj_model, mujoco.mjtObj.mjOBJ_JOINT, model.names[j])
        q[model.joints[j].idx_q] = qpos[mj_model.jnt_qposadr[jid]]
    return q


def equality_violation(mj_model, qpos: np.ndarray) -> float:
    data = mujoco.MjData(mj_model)
    data.qpos[:] = qpos
    mujoco.mj_forward(mj_model, data)
    rows = data.efc_type[: data.nefc] == mujoco.mjtConstraint.mjCNSTR_EQUALITY
    assert rows.sum() == 21
    return float(np.max(np.abs(data.efc_pos[: data.nefc][rows])))


GEOMETRIES = {"prototype": PROTOTYPE, "six-parameter draw": random_six_parameters(np.random.default_rng(7))}


@pytest.mark.parametrize("label", GEOMETRIES)
def test_pinocchio_reads_the_loops_closed_at_the_package_closure(tmp_path, label):
    geometry = GEOMETRIES[label]
    solver = ClosureSolver(OrthoglideModel.from_geometry(geometry))
    model, constraints = read_with_pinocchio(tmp_path, generate_mjcf(geometry))
    assert len(constraints) == 5 and sum(c.residualSize() for c in constraints) == 21
    data = model.createData()
    for posture in POSTURES:
        q = to_model(solver.model, model, solver.solve(commanded_actuators(geometry, posture), strict=True).q)
        pin.forwardKinematics(model, data, q)
        for c in constraints:
            cd = c.createData()
            c.calc(model, data, cd)
            assert np.max(np.abs(cd.constraint_position_error)) < 1e-12
    # and they are not zero elsewhere: an unclosed configuration shows a gap
    pin.forwardKinematics(model, data, to_model(solver.model, model, np.full(solver.model.nq, 0.05)))
    gaps = []
    for c in constraints:
        cd = c.createData()
        c.calc(model, data, cd)
        gaps.append(np.max(np.abs(cd.constraint_position_error)))
    assert max(gaps) > 1e-3


def test_pinocchio_model_read_from_mjcf_has_the_urdf_frames_and_inertias(tmp_path, rng):
    omodel = OrthoglideModel.from_geometry(random_six_parameters(rng))
    urdf_model = omodel.model
    model, _ = read_with_pinocchio(tmp_path, chain_to_mjcf(omodel.chain, "orthoglide", extra_sites=("tcp",)))
    assert model.nq == urdf_model.nq
    names = [f.name for f in model.frames if f.type in (pin.FrameType.BODY, pin.FrameType.OP_FRAME) and urdf_model.existFrame(f.name)]
    assert len(names) >= 18 + 10 + 1  # every moving link, the ten cut frames, the TCP
    d_urdf, d_mjcf = urdf_model.createData(), model.createData()
    for _ in range(5):
        q = rng.uniform(-0.5, 0.5, urdf_model.nq)
        pin.framesForwardKinematics(urdf_model, d_urdf, q)
        pin.framesForwardKinematics(model, d_mjcf, to_model(urdf_model, model, q))
        for name in names:
            a, b = d_urdf.oMf[urdf_model.getFrameId(name)], d_mjcf.oMf[model.getFrameId(name)]
            assert np.max(np.abs(a.translation - b.translation)) < 1e-12, name
            assert np.max(np.abs(a.rotation - b.rotation)) < 1e-12, name
    for j in range(1, urdf_model.njoints):
        a, b = urdf_model.inertias[j], model.inertias[model.getJointId(urdf_model.names[j])]
        assert a.isApprox(b, 1e-12), urdf_model.names[j]


@pytest.mark.parametrize("label", GEOMETRIES)
def test_mujoco_sees_no_equality_violation_at_the_package_closure(label):
    geometry = GEOMETRIES[label]
    solver = ClosureSolver(OrthoglideModel.from_geometry(geometry))
    mj_model = mujoco.MjModel.from_xml_string(generate_mjcf(geometry))
    assert mj_model.neq == 5 and mj_model.nu == 3 and mj_model.ngeom == 3 * 7 + 1
    for posture in POSTURES:
        q = solver.solve(commanded_actuators(geometry, posture), strict=True).q
        assert equality_violation(mj_model, to_mujoco(solver.model, mj_model, q)) < 1e-12
    assert equality_violation(mj_model, to_mujoco(solver.model, mj_model, np.full(solver.model.nq, 0.05))) > 1e-3


def settle(mj_model, qpos0: np.ndarray, ctrl: np.ndarray, target: np.ndarray, duration_s: float = 2.0):
    """Step MuJoCo (gravity off) from qpos0; the time after which |qpos - target| < 1e-6 stays, and the final gap."""
    mj_model.opt.gravity[:] = 0.0
    data = mujoco.MjData(mj_model)
    data.qpos[:] = qpos0
    data.ctrl[:] = ctrl
    settled_at = None
    for _ in range(int(round(duration_s / mj_model.opt.timestep))):
        mujoco.mj_step(mj_model, data)
        gap = float(np.max(np.abs(data.qpos - target)))
        settled_at = (settled_at or data.time) if gap < 1e-6 else None
    return settled_at, float(np.max(np.abs(data.qpos - target))), data.qpos.copy()


def test_mujoco_settles_to_the_package_closure_from_a_perturbed_configuration(rng):
    geometry = GEOMETRIES["six-parameter draw"]  # closes exactly
    solver = ClosureSolver(OrthoglideModel.from_geometry(geometry))
    mj_model = mujoco.MjModel.from_xml_string(generate_mjcf(geometry))
    q = solver.solve(commanded_actuators(geometry, "XMax"), strict=True).q
    target = to_mujoco(solver.model, mj_model, q)
    start = target + rng.normal(0.0, 0.01, target.size)  # ~0.6 deg / 10 mm off
    ctrl = q[solver.omodel.actuated]
    settled_at, gap, final = settle(mj_model, start, ctrl, target)
    assert settled_at is not None and settled_at < 1.5, (settled_at, gap)
    assert gap < 1e-6
    # the answer is a closure of the package's model
    closed = solver.solve_configuration(from_mujoco(solver.model, mj_model, final))
    assert np.max(np.abs(closed.q - q)) < 1e-6


def test_the_five_bar_exports_and_closes_in_both_engines(tmp_path, rng):
    chain = closed_chain_from_urdf(FiveBar().urdf(), FiveBar().sidecar())
    q = LoopClosureSolver(chain).close(chain.with_motor_values(pin.neutral(chain.model), rng.uniform(-0.2, 0.2, 2)), strict=True).q
    text = chain_to_mjcf(chain, "fivebar")
    model, constraints = read_with_pinocchio(tmp_path, text)
    data = model.createData()
    pin.forwardKinematics(model, data, to_model(chain.model, model, q))
    cd = constraints[0].createData()
    constraints[0].calc(model, data, cd)
    assert np.max(np.abs(cd.constraint_position_error)) < 1e-12
    mj_model = mujoco.MjModel.from_xml_string(text)
    mj_data = mujoco.MjData(mj_model)
    mj_data.qpos[:] = to_mujoco(chain.model, mj_model, q)
    mujoco.mj_forward(mj_model, mj_data)
    assert mj_data.nefc == 3 and np.max(np.abs(mj_data.efc_pos[:3])) < 1e-12


def test_cli_export_writes_mjcf_and_urdf_and_refuses_to_overwrite(tmp_path, capsys):
    assert main(["export", "--format", "mjcf", "--out", str(tmp_path)]) == 0
    assert (tmp_path / "orthoglide.xml").read_text() == generate_mjcf(PROTOTYPE)
    assert main(["export", "--format", "urdf", "--out", str(tmp_path)]) == 0
    assert (tmp_path / "orthoglide.urdf").is_file() and (tmp_path / "orthoglide.yaml").is_file()
    capsys.readouterr()
    (tmp_path / "orthoglide.xml").write_text("keep me")
    assert main(["export", "--format", "mjcf", "--out", str(tmp_path)]) == 1
    assert "refusing to overwrite" in capsys.readouterr().err
    assert (tmp_path / "orthoglide.xml").read_text() == "keep me"
    assert main(["export", "--format", "mjcf", "--out", str(tmp_path), "--force"]) == 0
