"""The generic closed-chain core on the package's own five-bar (no shared folder needed)."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from orthoglide_pin.closedchain.closure import LoopClosureSolver, assemble
from orthoglide_pin.closedchain.fivebar import FiveBar
from orthoglide_pin.closedchain.implicit import frame_sensitivity, motor_directions
from orthoglide_pin.closedchain.loader import closed_chain_from_urdf, load_closed_chain, replace_joints
from orthoglide_pin.errors import ClosureError, ModelFileError

FIVEBAR = FiveBar()


def fivebar_chain(free_flyer: bool = False, sidecar: dict | None = None):
    return closed_chain_from_urdf(FIVEBAR.urdf(), sidecar or FIVEBAR.sidecar(), free_flyer=free_flyer)


def tip(solver: LoopClosureSolver, q: np.ndarray) -> np.ndarray:
    pin.framesForwardKinematics(solver.model, solver.data, q)
    return solver.data.oMf[solver.chain.frame_id("tip1")].translation.copy()


def test_zero_configuration_is_assembled_with_the_tip_on_the_y_axis():
    solver = LoopClosureSolver(fivebar_chain())
    q = pin.neutral(solver.model)
    assert np.linalg.norm(solver.residual(q)) < 1e-15
    p = tip(solver, q)
    assert abs(p[0]) < 1e-15 and p[1] > 0.2


def test_closure_at_random_motor_values_matches_the_circle_intersection(rng):
    chain = fivebar_chain()
    solver = LoopClosureSolver(chain)
    for _ in range(10):
        motors = rng.uniform(-0.2, 0.2, 2)
        result = solver.close(chain.with_motor_values(pin.neutral(chain.model), motors), strict=True)
        assert result.exact and result.residual_m < 1e-12
        np.testing.assert_allclose(result.q[chain.actuated_q], motors, rtol=0, atol=0)
        np.testing.assert_allclose(tip(solver, result.q), FIVEBAR.tip(motors), rtol=0, atol=1e-12)


def test_tip_sensitivity_to_the_motors_matches_finite_differences(rng):
    chain = fivebar_chain()
    solver = LoopClosureSolver(chain)
    motors = rng.uniform(-0.2, 0.2, 2)
    q = solver.close(chain.with_motor_values(pin.neutral(chain.model), motors), strict=True).q
    S = frame_sensitivity(solver, q, ["tip1", "tip2"], motor_directions(solver))
    eps = 1e-6
    fd = np.column_stack([(FIVEBAR.tip(motors + eps * e) - FIVEBAR.tip(motors - eps * e)) / (2 * eps) for e in np.eye(2)])
    for k in range(2):
        np.testing.assert_allclose(S[k, :3], fd, rtol=0, atol=1e-8)
    assert np.linalg.norm(fd) > 0.05  # a real derivative, not zero


def test_free_flyer_root_is_kept_and_moves_the_whole_assembly(rng):
    fixed = LoopClosureSolver(fivebar_chain())
    floating = LoopClosureSolver(fivebar_chain(free_flyer=True))
    assert floating.model.nq == fixed.model.nq + 7 and list(floating.chain.fixed_v[:6]) == list(range(6))
    motors = rng.uniform(-0.2, 0.2, 2)
    root = pin.SE3(pin.exp3(rng.normal(size=3)), rng.normal(size=3))
    q0 = floating.chain.with_motor_values(np.concatenate([pin.SE3ToXYZQUAT(root), np.zeros(fixed.model.nq)]), motors)
    result = floating.close(q0, strict=True)
    np.testing.assert_array_equal(result.q[:7], q0[:7])  # the root did not move
    expected = root.act(FIVEBAR.tip(motors))
    np.testing.assert_allclose(tip(floating, result.q), expected, rtol=0, atol=1e-12)


def test_unreachable_motor_values_name_the_loop_and_the_limiting_joint():
    chain = fivebar_chain()
    solver = LoopClosureSolver(chain)
    motors = np.array([0.9, -0.9])  # both proximal links turned outwards: the distal links cannot meet
    with pytest.raises(ValueError):
        FIVEBAR.tip(motors)
    q0 = chain.with_motor_values(pin.neutral(chain.model), motors)
    with pytest.raises(ClosureError, match=r"worst loop tip1~tip2: .* mm; the joint limiting it is 'motor[12]'") as info:
        solver.close(q0, strict=True)
    assert "\n" not in str(info.value)
    # No configuration leaves a smaller gap than the reach deficit |b2 - b1| - 2 l2.
    b1, b2 = FIVEBAR.elbows(motors)
    gap = np.linalg.norm(b2 - b1) - 2 * FIVEBAR.l2
    assert gap - 1e-12 <= info.value.residual_m < gap + 1e-3


def test_assemble_frees_the_motors():
    chain = fivebar_chain()
    q0 = pin.neutral(chain.model)
    q0[chain.actuated_q] = (0.3, -0.3)
    q0[chain.model.joints[chain.model.getJointId("elbow1")].idx_q] = 0.4  # far from closed
    result = assemble(chain, q0)
    assert result.exact
    assert np.any(result.q[chain.actuated_q] != q0[chain.actuated_q])


@pytest.mark.parametrize(
    "sidecar, message",
    [
        ({"closed_loop": [["tip1", "nowhere"]], "type": ["3d"], "name_mot": ["motor1"]}, "frame 'nowhere'"),
        ({"closed_loop": [["tip1", "tip2"]], "type": ["5d"], "name_mot": ["motor1"]}, "'5d' is neither 3d nor 6d"),
        ({"closed_loop": [["tip1", "tip2"]], "type": ["3d"], "name_mot": ["motor9"]}, "actuated joint.*motor9"),
        ({"closed_loop": [["tip1", "tip2"]], "type": ["3d", "6d"]}, "same length"),
        ({"type": ["3d"]}, "must define 'closed_loop' and 'type'"),
        ({**FIVEBAR.sidecar(), "joint_name": ["elbow7"], "joint_type": ["SPHERICAL"]}, "joint_name names joint.*elbow7"),
        ({**FIVEBAR.sidecar(), "joint_name": ["elbow1"], "joint_type": ["HELICAL"]}, "joint type 'HELICAL' of joint 'elbow1'"),
    ],
)
def test_bad_sidecars_give_one_line_errors(sidecar, message):
    with pytest.raises(ModelFileError, match=message) as info:
        fivebar_chain(sidecar=sidecar)
    assert "\n" not in str(info.value)


def test_missing_mesh_names_the_mesh_the_link_and_where_it_looked(tmp_path):
    urdf = FIVEBAR.urdf().replace(
        '<link name="proximal1">',
        '<link name="proximal1"><visual><geometry><mesh filename="package:///arm.stl"/></geometry></visual>',
    )
    (tmp_path / "fivebar.urdf").write_text(urdf)
    with pytest.raises(ModelFileError, match=rf"mesh package:///arm.stl of link 'proximal1' not found: looked under {tmp_path}"):
        load_closed_chain(tmp_path / "fivebar.urdf", FIVEBAR.sidecar())
    # geometry=False does not read meshes
    assert load_closed_chain(tmp_path / "fivebar.urdf", FIVEBAR.sidecar(), geometry=False).visual_model is None


def _frames(model: pin.Model, q: np.ndarray) -> dict[str, pin.SE3]:
    data = model.createData()
    pin.framesForwardKinematics(model, data, q)
    return {f.name: data.oMf[i] for i, f in enumerate(model.frames) if f.type != pin.FrameType.JOINT}


def _assert_same_frames(a: dict, b: dict) -> None:
    for name, placement in a.items():
        assert placement.isApprox(b[name], 1e-14), name


def test_spherical_replacement_turns_like_the_revolute_about_its_axis(rng):
    chain = fivebar_chain()
    model = chain.model
    new, _, _ = replace_joints(model, [("elbow1", "SPHERICAL")])
    assert new.nq == model.nq + 3 and new.nv == model.nv + 2
    assert new.joints[new.getJointId("elbow1")].shortname() == "JointModelSpherical"
    q = rng.uniform(-0.5, 0.5, model.nq)
    angle = q[model.joints[model.getJointId("elbow1")].idx_q]
    q_new = pin.neutral(new)
    for name in ("motor1", "motor2", "elbow2"):
        q_new[new.joints[new.getJointId(name)].idx_q] = q[model.joints[model.getJointId(name)].idx_q]
    i = new.joints[new.getJointId("elbow1")].idx_q
    q_new[i : i + 4] = pin.Quaternion(pin.exp3(np.array([0.0, 0.0, angle]))).coeffs()  # revolute axis is z
    _assert_same_frames(_frames(model, q), _frames(new, q_new))


def test_cardan_and_fixed_replacements_keep_the_zero_configuration():
    model = fivebar_chain().model
    reference = _frames(model, pin.neutral(model))
    cardan, _, _ = replace_joints(model, [("elbow1", "CARDAN")])
    assert [cardan.names[i] for i in range(1, cardan.njoints)].count("elbow1_X") == 1
    assert cardan.joints[cardan.getJointId("elbow1_Y")].shortname() == "JointModelRY"
    _assert_same_frames(reference, _frames(cardan, pin.neutral(cardan)))
    fixed, _, _ = replace_joints(model, [("elbow1", "FIXED")])
    assert fixed.nq == model.nq - 1 and not fixed.existJointName("elbow1")
    _assert_same_frames(reference, _frames(fixed, pin.neutral(fixed)))
    # a locked elbow leaves one passive joint for two loop rows: least squares only
    chain = fivebar_chain(sidecar={**FIVEBAR.sidecar(), "joint_name": ["elbow1"], "joint_type": ["FIXED"]})
    q0 = chain.with_motor_values(pin.neutral(chain.model), (0.1, 0.1))
    assert not LoopClosureSolver(chain).close(q0).exact


def test_weld_jacobian_is_the_derivative_of_the_residual_with_a_spherical_joint(rng):
    # 6d loop and a spherical joint: the Jacobian is with respect to the tangent space.
    sidecar = {
        "closed_loop": [["tip1", "tip2"]],
        "type": ["6d"],
        "name_mot": ["motor1"],
        "joint_name": ["elbow2"],
        "joint_type": ["SPHERICAL"],
    }
    solver = LoopClosureSolver(fivebar_chain(sidecar=sidecar), angle_weight=0.1)
    model = solver.model
    while True:
        # Drawn from the test's own generator (not Pinocchio's global one): the same q in any test order.
        q = pin.integrate(model, pin.neutral(model), rng.uniform(-1.0, 1.0, model.nv))
        _, J = solver.evaluate(q)
        # log6 is singular at a weld angle of pi: draw configurations away from it, where
        # the residual is smooth and central differences are accurate.
        if np.linalg.norm(pin.log3(solver.cdatas[0].c1Mc2.rotation)) < 3.0:
            break
    J = J.copy()
    eps = 1e-7
    fd = np.column_stack(
        [
            (solver.residual(pin.integrate(model, q, eps * e)) - solver.residual(pin.integrate(model, q, -eps * e))) / (2 * eps)
            for e in np.eye(model.nv)
        ]
    )
    np.testing.assert_allclose(J, fd, rtol=0, atol=1e-7)
    assert math.isfinite(np.linalg.norm(J)) and np.max(np.abs(J)) > 0.01


@pytest.mark.parametrize("free_flyer", [False, True])
def test_many_closures_side_by_side_equal_one_close_each(rng, free_flyer):
    """close_many takes close()'s steps for every row (with a free-flyer root too): the same
    closures to rounding, and close()'s error for motor values out of reach. (The
    Orthoglide's least-squares closures: tests/test_closure.py.)"""
    chain = fivebar_chain(free_flyer=free_flyer)
    solver = LoopClosureSolver(chain)
    q0 = pin.neutral(chain.model)
    if free_flyer:
        q0[:7] = pin.SE3ToXYZQUAT(pin.SE3(pin.exp3(rng.normal(size=3)), rng.normal(size=3)))
    starts = np.array([chain.with_motor_values(q0, m) for m in rng.uniform(-0.2, 0.2, (8, 2))])
    one = [solver.close(q) for q in starts]
    many = solver.close_many(starts)
    assert all(r.exact for r in many)
    for a, b in zip(one, many):
        assert a.iterations == b.iterations and b.residual_m < 1e-12
        np.testing.assert_allclose(a.q, b.q, rtol=0, atol=1e-12)
    out_of_reach = np.vstack([starts, chain.with_motor_values(q0, np.array([0.9, -0.9]))])
    with pytest.raises(ClosureError, match=r"did not converge.*worst loop tip1~tip2: .* mm; the joint limiting it is 'motor[12]'"):
        solver.close_many(out_of_reach)
    with pytest.raises(ValueError):
        solver.close_many(starts[:, :-1])
