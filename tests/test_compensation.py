"""Compensation (full-model inverse kinematics) and the accuracy map."""

import json

import numpy as np
import pytest

from orthoglide_pin.cli import main
from orthoglide_pin.machine.closure import ClosureSolver
from orthoglide_pin.machine.geometry import PROTOTYPE, dump_geometry
from orthoglide_pin.machine.machine import Machine
from orthoglide_pin.machine.model import OrthoglideModel
from orthoglide_pin.machine.postures import tcp_position
from orthoglide_pin.machine.pss import PSSModel
from orthoglide_pin.study.accuracy import accuracy_map
from orthoglide_pin.study.compensation import (
    WorkspaceError,
    check_reachable,
    commands,
    commands_many,
    compensate,
    reachable,
    workspace_grid,
)

#: Errors beyond the paper's assumptions: the PSS model is no longer the machine.
TILTED = PROTOTYPE.replace(
    drho=(3e-4, -2e-4, 1e-4),
    dL=(1e-4, 4e-4, -2e-4),
    axis_tilt=((0.002, -0.001), (0.001, 0.0015), (-0.002, 0.001)),
    axis_offset=((1e-4, 0.0), (0.0, -2e-4), (1e-4, 1e-4)),
    bar_length_diff=(5e-5, 0.0, -5e-5),
)
TARGETS = np.array([[0.0, 0.0, 0.0], [0.02, -0.03, 0.05], [-0.08, 0.01, 0.0], [0.05, 0.05, -0.05]])


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def true_tcp(geometry, rho) -> np.ndarray:
    """The TCP of a freshly built model (not the Machine under test) at commands ``rho``."""
    solver = ClosureSolver(OrthoglideModel.from_geometry(geometry))
    return tcp_position(solver.omodel, solver.model.createData(), solver.solve(rho).q)


def test_compensation_puts_the_true_tcp_on_the_target():
    machine = Machine(TILTED)
    for target in TARGETS:
        result = compensate(machine, target)
        assert np.linalg.norm(true_tcp(TILTED, result.rho) - target) < 1e-12  # 1e-9 mm
        assert result.tcp_error < 1e-12 and result.iterations >= 1 and not result.exact_closure
        # the PSS model of the same six parameters is off by the tilts: Newton was needed
        assert np.linalg.norm(result.rho - PSSModel.from_geometry(TILTED).inverse_kinematics(target)) > 1e-5
        # the nominal controller's commands are eq. (3) of the nominal geometry
        np.testing.assert_allclose(result.rho_nominal, PSSModel.from_geometry(PROTOTYPE).inverse_kinematics(target), atol=1e-15)
        assert result.nominal_tcp_error == pytest.approx(np.linalg.norm(true_tcp(TILTED, result.rho_nominal) - target), abs=1e-12)


def test_six_parameter_compensation_is_the_closed_form_inverse_kinematics(rng):
    geometry = PROTOTYPE.replace(drho=tuple(rng.uniform(-1e-3, 1e-3, 3)), dL=tuple(rng.uniform(-1e-3, 1e-3, 3)))
    machine = Machine(geometry)
    for target in TARGETS:
        result = compensate(machine, target)
        # eq. (3) by hand: rho_i = p_i + sqrt(L_i^2 - p_j^2 - p_k^2) - drho_i
        lengths = [geometry.L + d for d in geometry.dL]
        expected = [target[i] + np.sqrt(lengths[i] ** 2 - (target @ target - target[i] ** 2)) - geometry.drho[i] for i in range(3)]
        np.testing.assert_allclose(result.rho, expected, atol=1e-12)


def test_a_target_outside_the_workspace_is_named_with_the_limits(capsys, tmp_path):
    machine = Machine(PROTOTYPE)
    with pytest.raises(
        WorkspaceError, match=r"\(-100, -100, -100\) mm is outside the workspace: it needs rho_x = 176\.\d+.*\[210\.250, 370\.250\] mm"
    ):
        compensate(machine, np.array([-0.1, -0.1, -0.1]))
    with pytest.raises(WorkspaceError, match="a leg cannot reach it"):
        compensate(machine, np.array([0.5, 0.0, 0.0]))
    targets = tmp_path / "t.csv"
    targets.write_text("x_mm,y_mm,z_mm\n0,0,0\n-100,-100,-100\n")
    out_file = tmp_path / "commands.csv"
    code, out, err = run(capsys, "compensate", "--targets", targets, "--out", out_file)
    assert code == 1 and out == "" and "target 2 of" in err and "outside the workspace" in err and len(err.strip().splitlines()) == 1
    assert not out_file.exists()


def test_compensate_command_csv_and_json(capsys, tmp_path):
    geometry = tmp_path / "tilted.yaml"
    geometry.write_text(dump_geometry(TILTED))
    targets = tmp_path / "t.csv"
    targets.write_text("# two targets\nx_mm,y_mm,z_mm\n" + "\n".join(",".join(f"{v * 1e3:g}" for v in t) for t in TARGETS[:2]) + "\n")
    out_file = tmp_path / "commands.csv"
    from orthoglide_pin.machine.elastostatics import ElastostaticModel

    code, out, err = run(capsys, "compensate", "--geometry", geometry, "--targets", targets, "--closure", "rigid", "--json")
    assert code == 0, err
    rigid = json.loads(out)
    assert rigid["closure"] == "rigid"
    for row, target in zip(rigid["targets"], TARGETS):
        np.testing.assert_allclose(true_tcp(TILTED, np.array(row["rho_mm"]) * 1e-3), target, atol=1e-12)
    code, out, err = run(capsys, "compensate", "--geometry", geometry, "--targets", targets, "--out", out_file, "--json")
    assert code == 0, err
    data = json.loads(out)
    assert data["units"] == "mm" and len(data["targets"]) == 2 and data["closure"] == "elastic"  # the default
    equilibrium = ElastostaticModel(TILTED)  # a fresh model, not the Machine's
    for row, target in zip(data["targets"], TARGETS):
        assert set(row) >= {"target_mm", "rho_mm", "rho_nominal_mm", "tcp_error_mm"}
        np.testing.assert_allclose(equilibrium.solve(np.array(row["rho_mm"]) * 1e-3).tcp, target, atol=1e-12)
    assert "elastic closure" in out_file.read_text().splitlines()[0]
    lines = [line for line in out_file.read_text().splitlines() if not line.startswith("#")]
    assert lines[0].split(",")[:7] == ["x_mm", "y_mm", "z_mm", "rho_x_mm", "rho_y_mm", "rho_z_mm", "rho_nominal_x_mm"]
    np.testing.assert_allclose([float(v) for v in lines[2].split(",")[3:6]], data["targets"][1]["rho_mm"], rtol=0, atol=1e-12)
    code, _, err = run(capsys, "compensate", "--geometry", geometry, "--grid", 2, "--out", out_file)
    assert code == 1 and "refusing to overwrite" in err
    code, out, err = run(capsys, "compensate", "--grid", 3, "--json")
    assert code == 0, err
    data = json.loads(out)
    assert len(data["targets"]) + data["skipped_outside_workspace"] == 27 and data["skipped_outside_workspace"] > 0


def test_accuracy_map_of_a_machine_against_itself_is_zero():
    result = accuracy_map(Machine(TILTED), Machine(TILTED), 3)
    assert len(result.targets) > 5 and result.max < 1e-12


def test_accuracy_map_of_the_nominal_controller_is_the_closed_form_error(rng):
    """Six-parameter machine, nominal controller: the error is eq. (4) of the machine at
    eq. (3) of the nominal geometry, computed here in closed form."""
    geometry = PROTOTYPE.replace(drho=tuple(rng.uniform(-1e-3, 1e-3, 3)), dL=tuple(rng.uniform(-1e-3, 1e-3, 3)))
    result = accuracy_map(Machine(geometry), Machine(PROTOTYPE), 4)
    commands = PSSModel.from_geometry(PROTOTYPE).inverse_kinematics(result.targets)
    expected = PSSModel.from_geometry(geometry).direct_kinematics(commands, check_limits=False) - result.targets
    np.testing.assert_allclose(result.errors, expected, atol=1e-12)
    norms = np.linalg.norm(expected, axis=1)
    assert result.max == pytest.approx(norms.max(), abs=1e-12)
    assert result.rms == pytest.approx(np.sqrt(np.mean(norms**2)), abs=1e-12)
    np.testing.assert_allclose(result.per_axis_max, np.abs(expected).max(axis=0), atol=1e-12)


@pytest.mark.parametrize(
    "actual, model", [(TILTED.nominal_with(drho=TILTED.drho, dL=TILTED.dL), TILTED), (TILTED, TILTED.nominal_with(dL=TILTED.dL))]
)
def test_accuracy_map_is_one_compensation_per_target(actual, model):
    """The map's commands are those of :func:`compensate` (Newton from eq. 3) and the errors the
    actual machine's TCP there, from a fresh model; to 1e-12 m: the map starts Newton from a
    fitted correction (a tilted model) or takes eq. (3) as it is (a six-parameter one), and
    Newton's test stops within 1e-13 m of the target from any start."""
    result = accuracy_map(Machine(actual), Machine(model), 4)
    controller = Machine(model)
    for target, error in zip(result.targets, result.errors):
        rho = compensate(controller, target).rho
        np.testing.assert_array_equal(commands(controller, target).rho, rho)
        np.testing.assert_allclose(true_tcp(actual, rho) - target, error, rtol=0, atol=1e-12)


@pytest.mark.parametrize("scale", [1.0, 1.5, 4.0])
def test_reachable_targets_are_those_compensate_accepts(scale):
    # the cube, and cubes beyond it (out of the limits, then out of a leg's reach: one at a time)
    machine = Machine(TILTED)
    grid = workspace_grid(machine, 5) * scale
    expected = []
    for target in grid:
        try:
            check_reachable(machine, target)
            expected.append(True)
        except WorkspaceError:
            expected.append(False)
    np.testing.assert_array_equal(reachable(machine, grid), expected)
    assert 0 < sum(expected) < len(grid) or scale == 1.0


def test_accuracy_command(capsys, tmp_path):
    actual = tmp_path / "actual.yaml"
    actual.write_text(dump_geometry(TILTED))
    six = tmp_path / "six.yaml"
    six.write_text(dump_geometry(PROTOTYPE.replace(drho=TILTED.drho, dL=TILTED.dL)))
    plot = tmp_path / "map.png"
    code, out, err = run(capsys, "accuracy", "--actual", actual, "--model", six, "--grid", 3, "--json", "--plot", plot)
    assert code == 0, err
    data = json.loads(out)
    assert data["units"] == "mm" and set(data) >= {"max_mm", "rms_mm", "per_axis_max_mm", "grid"} and data["closure"] == "elastic"
    assert 0.05 < data["max_mm"] and max(data["per_axis_max_mm"]) <= data["max_mm"] + 1e-12
    assert plot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    code, out, err = run(capsys, "accuracy", "--actual", actual, "--model", actual, "--grid", 3, "--json")
    assert code == 0 and json.loads(out)["max_mm"] < 1e-9, err
    code, out, err = run(capsys, "accuracy", "--actual", actual, "--model", six, "--grid", 3)
    assert code == 0 and f"max {data['max_mm']:.4g} mm" in out, err
    code, _, err = run(capsys, "accuracy", "--actual", actual, "--plot", plot)
    assert code == 1 and "refusing to overwrite" in err


def test_elastic_compensation_puts_the_equilibrium_tcp_on_the_target():
    """The tilts over-constrain TILTED: the rigid and elastic closures put its TCP apart."""
    from orthoglide_pin.study.compensation import _elastic_tcp_jacobian

    machine = Machine(TILTED)
    model = machine.elastostatics  # the equilibrium, solved here directly from the commands
    for target in (np.zeros(3), np.array([0.03, -0.04, 0.05])):
        elastic = compensate(machine, target, closure="elastic")
        np.testing.assert_allclose(model.solve(elastic.rho).tcp, target, rtol=0, atol=1e-12)
        rigid = compensate(machine, target)
        assert np.max(np.abs(elastic.rho - rigid.rho)) > 1e-6  # the closure matters here
    # the Newton Jacobian against central differences of equilibria
    from orthoglide_pin.machine.elastic_closure import closure_solver

    solver, rho, h = closure_solver(machine, "elastic"), elastic.rho, 1e-6
    q = solver.solve(rho, allow_out_of_range=True).q
    J = _elastic_tcp_jacobian(solver, q)
    for k in range(3):
        e = np.eye(3)[k] * h
        fd = (model.solve(rho + e).tcp - model.solve(rho - e).tcp) / (2 * h)
        np.testing.assert_allclose(J[:, k], fd, atol=1e-8)


def test_an_over_constrained_machine_against_itself_has_no_elastic_error():
    result = accuracy_map(Machine(TILTED), Machine(TILTED), 3, closure="elastic")
    assert result.max < 1e-11


def test_commands_side_by_side_equal_one_newton_each():
    """commands_many (the targets' Newton iterations side by side, each keeping its first
    Jacobian) ends on the TCP test of commands (one Newton per target): the same commands
    within that test, and the true machine's TCP on the target."""
    machine = Machine(TILTED)
    grid = workspace_grid(machine, 3)
    targets = np.vstack([TARGETS, grid[reachable(machine, grid)]])
    one = [commands(machine, target) for target in targets]
    eq3 = machine.pss.inverse_kinematics(targets)
    for start in (None, eq3 + 3e-5):
        many = commands_many(machine, targets, initial=start)
        assert len(many) == len(targets)
        for target, a, b in zip(targets, one, many):
            assert b.tcp_error < 1e-13 and b.exact_closure == a.exact_closure and b.iterations >= 1
            np.testing.assert_allclose(b.rho, a.rho, rtol=0, atol=1e-12)
            assert np.linalg.norm(true_tcp(TILTED, b.rho) - target) < 1e-12
    with pytest.raises(WorkspaceError, match=r"target 2 \(0, 0, 400\) mm is outside the workspace"):
        commands_many(machine, [[0.0, 0.0, 0.0], [0.0, 0.0, 0.4]])
    assert [c.rho.tolist() for c in commands_many(machine, targets[:2], closure="elastic")] == [
        commands(machine, t, closure="elastic").rho.tolist() for t in targets[:2]
    ]
