from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import yaml

from orthoglide_pin import PROTOTYPE, OrthoglideModel
from orthoglide_pin.errors import OrthoglideError
from orthoglide_pin.machine.urdf import actuated_joints, closures, generate_sidecar, generate_urdf, sidecar_data

REPO_URDF = Path(__file__).resolve().parent.parent / "urdf"


def test_committed_urdf_and_sidecar_are_regenerated_identically():
    assert (REPO_URDF / "orthoglide.urdf").read_text() == generate_urdf(PROTOTYPE)
    assert (REPO_URDF / "orthoglide.yaml").read_text() == generate_sidecar()


def test_model_has_the_expected_joints_and_closures():
    om = OrthoglideModel.from_files(REPO_URDF / "orthoglide.urdf", REPO_URDF / "orthoglide.yaml")
    names = list(om.model.names)[1:]
    for leg in "xyz":
        for joint in ("actuator", "carriage_revolute", "pa1", "pa2", "pa3", "platform_revolute"):
            assert f"{leg}_{joint}" in names
    assert om.model.nq == 18
    kinds = [type(c).__name__ for c in om.constraints]
    assert kinds == ["PointAnchorConstraintModel"] * 3 + ["FrameAnchorConstraintModel"] * 2
    assert sum(c.residualSize() for c in om.constraints) == 21
    assert [om.model.names[om.model.joints[i].id] for i in []] == []
    assert [list(om.model.names)[1:][i] for i in om.actuated] == actuated_joints()
    assert len(om.passive) == 15
    for leg in "xyz":
        for frame in om.leg_frames(leg):
            om.frame_id(frame)
    om.frame_id("tcp")
    assert om.model.lowerPositionLimit[om.actuated] == pytest.approx([-0.1] * 3)
    assert om.model.upperPositionLimit[om.actuated] == pytest.approx([0.06] * 3)


def test_nominal_zero_configuration_is_assembled():
    om = OrthoglideModel.from_geometry(PROTOTYPE)
    data = om.model.createData()
    pin.framesForwardKinematics(om.model, data, np.zeros(om.model.nq))
    for c in closures():
        a = data.oMf[om.frame_id(c.frame1)]
        b = data.oMf[om.frame_id(c.frame2)]
        assert np.linalg.norm(pin.log6(a.actInv(b)).vector) < 1e-14
    L, r, d = PROTOTYPE.L, PROTOTYPE.r, PROTOTYPE.d
    for i, leg in enumerate("xyz"):
        e = np.eye(3)[i]
        np.testing.assert_allclose(data.oMf[om.frame_id(f"{leg}_B")].translation, (L + r) * e, atol=1e-15)
        np.testing.assert_allclose(data.oMf[om.frame_id(f"{leg}_C")].translation, r * e, atol=1e-15)
    # X leg: parallelogram width along z, joint axes along y (issue's convention).
    x_bar1 = data.oMf[om.frame_id("x_bar1_mid")].translation
    x_bar2 = data.oMf[om.frame_id("x_bar2_mid")].translation
    np.testing.assert_allclose(x_bar1 - x_bar2, [0, 0, d], atol=1e-15)
    y_bar1 = data.oMf[om.frame_id("y_bar1_mid")].translation
    y_bar2 = data.oMf[om.frame_id("y_bar2_mid")].translation
    np.testing.assert_allclose(y_bar1 - y_bar2, [d, 0, 0], atol=1e-15)
    pa1 = om.model.getJointId("x_pa1")
    np.testing.assert_allclose(data.oMi[pa1].rotation[:, 1], [0, 1, 0], atol=1e-15)


def test_sidecar_follows_the_extended_urdf_convention():
    sidecar = yaml.safe_load(generate_sidecar())
    assert set(sidecar) == {"closed_loop", "type", "name_mot"}
    assert all(len(pair) == 2 for pair in sidecar["closed_loop"])
    assert sidecar["type"] == ["3d", "3d", "3d", "6d", "6d"]


def test_the_sidecar_mapping_the_models_use_is_what_yaml_reads_from_the_file():
    # The models are built from sidecar_data() without YAML; the file must say the same.
    assert sidecar_data() == yaml.safe_load(generate_sidecar())
    assert sidecar_data() == yaml.safe_load((REPO_URDF / "orthoglide.yaml").read_text())
    committed = OrthoglideModel.from_files(REPO_URDF / "orthoglide.urdf", REPO_URDF / "orthoglide.yaml")
    built = OrthoglideModel.from_geometry(PROTOTYPE)
    assert [type(c).__name__ for c in built.constraints] == [type(c).__name__ for c in committed.constraints]
    for a, b in zip(built.constraints, committed.constraints):
        assert (a.joint1_id, a.joint2_id) == (b.joint1_id, b.joint2_id)
        assert a.joint1_placement.isApprox(b.joint1_placement, 1e-12) and a.joint2_placement.isApprox(b.joint2_placement, 1e-12)


def test_bad_sidecar_is_refused():
    om = OrthoglideModel.from_geometry(PROTOTYPE)
    bad = {"closed_loop": [["x_bar2_end", "nowhere"]], "type": ["3d"], "name_mot": ["x_actuator"]}
    with pytest.raises(OrthoglideError, match="nowhere"):
        OrthoglideModel.from_pinocchio(om.model, om.visual_model, bad)
    bad = {"closed_loop": [["x_bar2_end", "x_pa4"]], "type": ["5d"], "name_mot": ["x_actuator"]}
    with pytest.raises(OrthoglideError, match="5d"):
        OrthoglideModel.from_pinocchio(om.model, om.visual_model, bad)
    bad = {"closed_loop": [["x_bar2_end", "x_pa4"]], "type": ["3d"], "name_mot": ["w_actuator"]}
    with pytest.raises(OrthoglideError, match="w_actuator"):
        OrthoglideModel.from_pinocchio(om.model, om.visual_model, bad)
