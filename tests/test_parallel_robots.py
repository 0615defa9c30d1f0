"""The generic core on seven robots of Gepetto's example-parallel-robots.

The robots are read from ``../shared/thirdparty/example-parallel-robots/`` beside the
repository (BSD-3-Clause, unchanged, never copied into the project); the tests skip,
saying so, when that folder is absent (as on a user's machine).

Their URDF's zero configuration is not assembled: each robot is first assembled with
its motors free (:func:`~orthoglide_pin.closedchain.closure.assemble`), then closed at
random motor values near that configuration with the motors held.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from orthoglide_pin.closedchain.closure import LoopClosureSolver, assemble
from orthoglide_pin.closedchain.implicit import follower_sensitivity, frame_sensitivity, free_joints, motor_directions
from orthoglide_pin.closedchain.loader import load_closed_chain, read_sidecar
from orthoglide_pin.errors import ModelFileError

ROBOTS_DIR = Path(__file__).resolve().parents[2] / "shared" / "thirdparty" / "example-parallel-robots" / "robots"
ROBOTS = ("5bar_linkage", "5bar_linkage_iso3d", "robot_delta", "disney_robot", "cassie_like", "digit_like", "wl16_like")
#: The Disney-like leg's URDF spells one joint with a circumflex that its sidecar lacks.
DISNEY_TYPO = ("left_spherical_free_foot", "left_s\u0125erical_free_foot")

pytestmark = pytest.mark.skipif(
    not ROBOTS_DIR.is_dir(), reason=f"example-parallel-robots not found at {ROBOTS_DIR} (test data beside the repository, not shipped)"
)


def sidecar_of(name: str) -> dict:
    sidecar = read_sidecar(ROBOTS_DIR / name / "robot.yaml")
    if name == "disney_robot":
        wrong, right = DISNEY_TYPO
        sidecar["joint_name"] = [right if n == wrong else n for n in sidecar["joint_name"]]
    return sidecar


def load(name: str, geometry: bool = False):
    return load_closed_chain(ROBOTS_DIR / name / "robot.urdf", sidecar_of(name), package_dirs=[ROBOTS_DIR / name], geometry=geometry)


@pytest.mark.parametrize("name", ROBOTS)
def test_robot_closes_at_random_motor_values_near_its_assembly(name):
    chain = load(name)
    assembled = assemble(chain, pin.neutral(chain.model)).q
    solver = LoopClosureSolver(chain)
    rng = np.random.default_rng(sum(map(ord, name)))
    for _ in range(3):
        motors = assembled[chain.actuated_q] + rng.uniform(-0.02, 0.02, len(chain.actuated))
        # Not strict: the solver's exact label needs a weighted norm under 1e-12 m; the
        # criterion here is every loop under 1e-10 m and 1e-10 rad.
        result = solver.close(chain.with_motor_values(assembled, motors))
        np.testing.assert_array_equal(result.q[chain.actuated_q], motors)
        for error in solver.loop_errors(result.q):
            assert error.point_m < 1e-10 and error.angle_rad < 1e-10, error
        # the motors moved the chain: the closure is not the starting point
        assert np.max(np.abs(pin.difference(chain.model, assembled, result.q))) > 1e-4


@pytest.mark.parametrize("name", ROBOTS)
def test_sensitivity_to_the_motors_matches_finite_differences(name):
    # Some robots have idle internal motions (e.g. two coaxial revolutes in a loop): the
    # free joints' Jacobian has a null space N, the implicit function theorem gives the
    # minimum-norm answer, and a closure may drift along N. So the finite differences are
    # compared after removing their N part, and frames are compared only where N does
    # not move them.
    chain = load(name)
    solver = LoopClosureSolver(chain)
    q = assemble(chain, pin.neutral(chain.model)).q
    C = motor_directions(solver)
    free = free_joints(solver, C)
    dfree = follower_sensitivity(solver, q, C, free)
    _, J = solver.evaluate(q)
    _, sigma, Vt = np.linalg.svd(J[:, free])
    N = Vt[np.sum(sigma > 1e-9 * sigma[0]) :].T
    data = solver.data
    pin.updateFramePlacements(chain.model, data)
    names = [f.name for f in chain.model.frames if f.type == pin.FrameType.BODY]
    moved_by_n = [
        np.linalg.norm(pin.getFrameJacobian(chain.model, data, chain.frame_id(n), pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)[:, free] @ N)
        for n in names
    ]
    frames = [n for n, m in zip(names, moved_by_n) if m < 1e-9]
    assert len(frames) >= 2
    S = frame_sensitivity(solver, q, frames, C, free)
    eps = 1e-6
    for m in range(len(chain.actuated)):
        configurations, placements = [], []
        for sign in (1.0, -1.0):
            moved = q.copy()
            moved[chain.actuated_q[m]] += sign * eps
            closed = solver.close(moved).q
            configurations.append(closed)
            pin.framesForwardKinematics(chain.model, data, closed)
            placements.append([data.oMf[chain.frame_id(f)].copy() for f in frames])
        fd = pin.difference(chain.model, configurations[1], configurations[0])[free] / (2 * eps)
        np.testing.assert_allclose(fd - N @ (N.T @ fd), dfree[:, m], rtol=0, atol=1e-6)
        for k in range(len(frames)):
            plus, minus = placements[0][k], placements[1][k]
            np.testing.assert_allclose(S[k, :3, m], (plus.translation - minus.translation) / (2 * eps), rtol=0, atol=1e-6)
            np.testing.assert_allclose(S[k, 3:, m], pin.log3(plus.rotation @ minus.rotation.T) / (2 * eps), rtol=0, atol=1e-6)
    assert np.max(np.abs(dfree)) > 1e-2  # the motors move the passive joints


def test_meshes_are_found_through_package_dirs():
    chain = load("5bar_linkage", geometry=True)
    assert chain.visual_model.ngeoms > 0 and chain.collision_model.ngeoms > 0
    assert all(Path(g.meshPath).is_file() for g in chain.visual_model.geometryObjects)
    with pytest.raises(ModelFileError, match=r"mesh package:///\w+\.stl of link '\w+' not found: looked under /nonexistent"):
        load_closed_chain(ROBOTS_DIR / "5bar_linkage" / "robot.urdf", package_dirs=["/nonexistent"])


def test_spherical_replacements_of_the_disney_leg_and_its_misspelt_joint():
    chain = load("disney_robot")
    spherical = [chain.model.names[j] for j in range(1, chain.model.njoints) if chain.model.joints[j].shortname() == "JointModelSpherical"]
    assert len(spherical) == 10
    with pytest.raises(
        ModelFileError, match="joint_name names joint.*'left_spherical_free_foot' \\(did you mean 'left_s\u0125erical_free_foot'\\?\\)"
    ):
        load_closed_chain(ROBOTS_DIR / "disney_robot" / "robot.urdf", geometry=False)
