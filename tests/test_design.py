"""Experiment design: feasible protocols, their predicted precision, protocol files, the CLI."""

from __future__ import annotations

import itertools
import json
import math

import numpy as np
import pytest

from orthoglide_pin import PROTOTYPE, ClosureSolver, OrthoglideModel
from orthoglide_pin.cli import main
from orthoglide_pin.machine.geometry import SIX_PARAMETERS
from orthoglide_pin.machine.postures import frame_positions
from orthoglide_pin.machine.pss import PSSModel
from orthoglide_pin.study.design import (
    CandidateSet,
    Criterion,
    DesignError,
    build_candidates,
    design_in,
    design_protocol,
    design_space,
    direct_swap_values,
    expand_parameters,
    swap_values,
    workspace_tcp_jacobians,
)
from orthoglide_pin.study.feasibility import GaugeLimits, InfeasibleReadingError, posture_problem, reachable_postures
from orthoglide_pin.study.identification import identify_linear, identify_nonlinear
from orthoglide_pin.study.measurement_model import MeasurementModel
from orthoglide_pin.study.protocol import (
    Protocol,
    ProtocolError,
    ProtocolReading,
    dump_protocol,
    load_protocol,
    protocol_from_dict,
    reference_protocol,
)
from orthoglide_pin.study.sensitivity import ReadingSensitivity

L = PROTOTYPE.L


@pytest.fixture(scope="module")
def sensitivity() -> ReadingSensitivity:
    return ReadingSensitivity(PROTOTYPE)


@pytest.fixture(scope="module")
def designed(sensitivity):
    return design_protocol(PROTOTYPE, 12, SIX_PARAMETERS, "params", sensitivity=sensitivity)


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


# ---- feasibility, recomputed with the full multibody model ------------------------------


def _gauge_displacement_full_model(reading: ProtocolReading):
    """Along, across and distance to the bar's ends, from the closed full model's frames."""
    solver = ClosureSolver(OrthoglideModel.from_geometry(PROTOTYPE))
    data = solver.omodel.model.createData()
    p = np.array(reading.tcp)
    others = [k for k in range(3) if k != reading.leg]
    rho = np.array([p[i] + math.sqrt(L * L - sum(p[j] ** 2 for j in range(3) if j != i)) for i in range(3)])  # eq. (3) by hand
    leg = "xyz"[reading.leg]

    def ends(rho_values):
        q = solver.solve(rho_values, strict=True).q
        return frame_positions(solver.omodel, data, q, f"{leg}_B", f"{leg}_C")

    B0, C0 = ends(np.array([L, L, L]))
    gauge = B0 + reading.fraction * (C0 - B0)
    B, C = ends(rho)
    # The plane through the gauge, normal to the leg's axis, meets B + t (C - B) where:
    t = (gauge[reading.leg] - B[reading.leg]) / (C[reading.leg] - B[reading.leg])
    hit = B + t * (C - B)
    across_axis = next(k for k in others if k != reading.direction)
    length = np.linalg.norm(C - B)
    return rho, hit[reading.direction] - gauge[reading.direction], hit[across_axis] - gauge[across_axis], min(t, 1 - t) * length


def test_every_designed_reading_is_feasible_by_an_independent_computation(designed):
    limits = GaugeLimits()
    for reading, along_mm in zip(designed.protocol.readings, designed.along_mm):
        rho, along, across, ends = _gauge_displacement_full_model(reading)
        assert np.all(rho >= L + PROTOTYPE.rho_min - 1e-12) and np.all(rho <= L + PROTOTYPE.rho_max + 1e-12), reading
        assert abs(along) <= limits.gauge_range, reading
        assert abs(across) <= limits.contact_margin, reading
        assert ends >= limits.end_clearance, reading
        assert along * 1e3 == pytest.approx(along_mm, abs=1e-9)  # the design's own figure agrees


@pytest.mark.parametrize("wide_limits", [False, True])
def test_vectorised_reachability_equals_the_posture_by_posture_check(rng, wide_limits):
    """Random TCPs over and beyond the workspace (out of reach, beyond the actuator limits),
    at and near a singular posture, at the actuator limits, not finite: one vectorised pass
    against posture_problem. With wide actuator limits the singular posture lies within them
    and only the eq. (5) test rejects it."""
    prototype = PSSModel.from_geometry(PROTOTYPE)
    nominal = PSSModel(prototype.leg_lengths, (0.001, -0.002, 0.0005), L, -10 * L, 10 * L) if wide_limits else prototype
    points = rng.uniform(-2.0 * L, 1.5 * L, size=(400, 3))
    points[:150] *= 0.2  # most of these inside the workspace
    # Around the parallel singularity on the diagonal, p = L / sqrt(6) (1, 1, 1) (the three
    # legs coplanar: eq. (5) singular), and across the actuator limits' tolerance of 1e-12 m.
    steps = np.repeat([0.0, 1e-12, -1e-11, 1e-10, -1e-9, 1e-8, -1e-6, 1e-3], 5)
    wobble = rng.normal(size=(len(steps), 3))
    near = L / math.sqrt(6.0) * (1.0 + steps[:, None] * (1.0 + wobble))
    excess = np.array([-1e-11, -1e-13, 5e-13, 2e-12, 1e-11])
    rho = np.tile([L + prototype.rho_max, L, L + 0.3 * prototype.rho_min], (len(excess), 1))
    rho[:, 0] += excess
    edge = prototype.direct_kinematics(rho, check_limits=False)
    points = np.concatenate([points, near, edge, [[np.nan, 0.0, 0.0], [0.0, np.inf, 0.0]]])
    expected = np.array([posture_problem(nominal, p) is None for p in points])
    assert 50 < expected.sum() < len(points) - 50  # both kinds well represented
    if wide_limits:  # the singularity test rejects some of the points near it, not all
        assert 0 < expected[400:440].sum() < 40
    else:  # the limits' tolerance keeps the first three edge points, not the last two
        np.testing.assert_array_equal(expected[440:445], [True, True, True, False, False])
    np.testing.assert_array_equal(reachable_postures(nominal, points), expected)


def test_tighter_constraints_are_honoured_and_cost_precision(sensitivity, designed):
    tight = GaugeLimits(gauge_range=2e-3, contact_margin=1e-3)
    result = design_protocol(PROTOTYPE, 12, SIX_PARAMETERS, "params", tight, sensitivity=sensitivity, restarts=0)
    for reading in result.protocol.readings:
        _, along, across, ends = _gauge_displacement_full_model(reading)
        assert abs(along) <= 2e-3 and abs(across) <= 1e-3 and ends >= 20e-3
    assert max(result.assessment.std.values()) >= max(designed.assessment.std.values()) - 1e-12


def test_targets_of_the_issue(designed, sensitivity):
    """12 feasible readings: largest std <= 0.30 mm (params), largest TCP std <= 0.10 mm (tcp)."""
    assert max(designed.assessment.std.values()) <= 0.30
    tcp = design_protocol(PROTOTYPE, 12, SIX_PARAMETERS, "tcp", sensitivity=sensitivity, restarts=0)
    assert tcp.assessment.tcp_std_max_mm <= 0.10


# ---- the reference protocol ---------------------------------------------------------


def test_reference_candidate_set_alone_gives_the_papers_0727_mm(sensitivity):
    reference = reference_protocol(PROTOTYPE)
    result = design_protocol(PROTOTYPE, 12, SIX_PARAMETERS, "params", readings=reference.readings, sensitivity=sensitivity)
    assert sorted(r.tcp + r.gauge for r in result.protocol.readings) == sorted(r.tcp + r.gauge for r in reference.readings)
    assert max(result.assessment.std.values()) == pytest.approx(0.727, abs=5e-4)  # the paper's figure (section 3)
    assert max(result.reference.std.values()) == pytest.approx(0.727, abs=5e-4)


def test_reference_protocol_is_the_papers_design():
    design = reference_protocol(PROTOTYPE).design
    from orthoglide_pin.machine.gauges import paper_design

    paper = paper_design(PROTOTYPE)
    assert design.names == paper.names
    np.testing.assert_array_equal(design.noise_covariance(), paper.noise_covariance())
    assert set(design.crossings) == set(paper.crossings)


# ---- the criteria and the fast exchange -----------------------------------------------


def test_protocol_noise_covariance_is_one_plus_shared_zero():
    readings = (
        ProtocolReading("a", 0, 0.5, 1, (0.02, 0.0, 0.0)),
        ProtocolReading("b", 0, 0.5, 1, (-0.03, 0.0, 0.0)),
        ProtocolReading("c", 0, 0.3, 1, (-0.03, 0.0, 0.0)),
        ProtocolReading("d", 1, 0.5, 0, (0.0, 0.04, 0.0)),
    )
    E = Protocol(readings).noise_covariance(2.0)
    expected = 4.0 * np.array([[2, 1, 0, 0], [1, 2, 0, 0], [0, 0, 2, 0], [0, 0, 0, 2]])
    np.testing.assert_array_equal(E, expected)


def test_exchange_formula_equals_the_direct_covariance(sensitivity, rng):
    candidates = build_candidates(sensitivity, SIX_PARAMETERS, GaugeLimits(), grid=4, fractions=(0.3, 0.5))
    W = workspace_tcp_jacobians(sensitivity, SIX_PARAMETERS, grid=3)
    J, g = candidates.jacobian, candidates.gauges
    for kind in ("params", "tcp", "d-optimal"):
        criterion = Criterion(kind, 0.01, W)
        chosen = rng.choice(len(J), size=9, replace=False).tolist()
        for position in (0, 4):
            fast = swap_values(candidates, chosen, position, criterion)
            for c in rng.choice(len(J), size=15, replace=False):
                rows = list(chosen)
                rows[position] = int(c)
                Jd = J[rows]
                E = 0.01**2 * (np.eye(len(rows)) + (g[rows][:, None] == g[rows][None, :]))
                P = np.linalg.pinv(Jd)
                V = P @ E @ P.T
                if kind == "params":
                    direct = math.sqrt(np.max(np.diag(V)))
                elif kind == "tcp":
                    direct = math.sqrt(max(np.trace(Jw @ V @ Jw.T) for Jw in W))
                else:
                    direct = np.linalg.slogdet(V)[1]
                assert fast[c] == pytest.approx(direct, rel=1e-8, abs=1e-10), (kind, position, c)


@pytest.mark.parametrize("k", [3, 6, 8])
def test_rank_two_swap_equals_the_direct_batched_covariance_on_random_candidates(rng, k):
    """The closed-form swap (one rank-two update per candidate) against every candidate's
    design rebuilt and its covariance computed in full (:func:`direct_swap_values`)."""
    m, n = 60, k + 4
    for trial in range(4):
        J = rng.normal(size=(m, k)) * rng.uniform(0.1, 10.0, size=k)  # unequal column scales
        gauges = rng.integers(0, 7 if trial % 2 else 40, size=m)  # few shared gauges, or many
        candidates = CandidateSet(tuple(range(m)), J, gauges, np.zeros(m), np.zeros(m), m, m)
        W = rng.normal(size=(11, 3, k))
        for kind in ("params", "tcp", "d-optimal"):
            criterion = Criterion(kind, 0.02, W)
            chosen = rng.choice(m, size=n, replace=False).tolist()
            for position in (0, n // 2, n - 1):
                fast = swap_values(candidates, chosen, position, criterion)
                direct = direct_swap_values(candidates, chosen, position, criterion)
                finite = np.isfinite(direct)
                assert finite.sum() > m // 2
                np.testing.assert_array_equal(np.isfinite(fast), finite)
                np.testing.assert_allclose(fast[finite], direct[finite], rtol=1e-9, atol=0.0, err_msg=f"{kind}, position {position}")


def test_designs_in_one_shared_space_equal_designs_built_alone(sensitivity):
    """The report's path (one DesignSpace, several designs in turn) against one
    design_protocol call per design, each building its own candidates."""
    space = design_space(PROTOTYPE, SIX_PARAMETERS, grid=4, sensitivity=sensitivity)
    for n, criterion in ((8, "params"), (10, "d-optimal"), (8, "tcp")):
        shared = design_in(space, n, criterion, restarts=1)
        alone = design_protocol(PROTOTYPE, n, SIX_PARAMETERS, criterion, restarts=1, grid=4)
        assert shared.protocol == alone.protocol
        assert shared.value == alone.value
        assert shared.assessment == alone.assessment
        assert shared.reference == alone.reference


def test_design_is_deterministic_and_no_reading_twice(sensitivity, designed):
    again = design_protocol(PROTOTYPE, 12, SIX_PARAMETERS, "params", sensitivity=sensitivity)
    assert again.protocol == designed.protocol
    keys = [(r.gauge, r.tcp) for r in designed.protocol.readings]
    assert len(set(keys)) == len(keys)


# ---- predicted precision against a seeded Monte Carlo ---------------------------------


def test_predicted_std_and_tcp_std_match_a_seeded_monte_carlo(sensitivity, designed):
    """Simulate noisy readings of a true machine (full model), calibrate, compare the spreads.

    Statistical tolerance: with n trials the sample std's relative standard error is
    1/sqrt(2(n-1)) = 1.6 % for n = 2000; we allow four of them (6.4 %).
    """
    protocol, sigma = designed.protocol, 1e-5
    design = protocol.design
    truth = PROTOTYPE.replace(drho=(3e-4, -2e-4, 1e-4), dL=(-2e-4, 2.5e-4, 1.5e-4))
    from orthoglide_pin.machine.gauges import full_model_readings

    clean = full_model_readings(truth, design=design).readings
    J = sensitivity.jacobian(SIX_PARAMETERS, design)
    rng = np.random.default_rng(7)
    n = 2000
    raw = rng.normal(0.0, sigma, (n, len(design.crossings)))  # independent raw gauge readings
    noisy = clean + raw @ design.combination.T
    nominal = full_model_readings(PROTOTYPE, design=design).readings  # a general protocol's nominal readings are not zero
    estimates = np.array(
        [list(identify_linear(y, J, SIX_PARAMETERS, PROTOTYPE, predicted=nominal, design=design).parameters.values()) for y in noisy]
    )
    tolerance = 4.0 / math.sqrt(2 * (n - 1))
    sample = estimates.std(axis=0, ddof=1) * 1e3
    predicted = np.array([designed.assessment.std[p] for p in SIX_PARAMETERS])
    np.testing.assert_allclose(sample, predicted, rtol=tolerance)
    # Unbiased (to first order): the mean lies within four standard errors of the truth.
    truth_mm = np.array([truth.parameter(p) for p in SIX_PARAMETERS]) * 1e3
    np.testing.assert_array_less(np.abs(estimates.mean(axis=0) * 1e3 - truth_mm), 4 * predicted / math.sqrt(n) + 2e-3)
    # The calibrated TCP (nonlinear direct kinematics of each identified machine) at fixed actuators.
    axis = L + np.linspace(PROTOTYPE.rho_min, PROTOTYPE.rho_max, 5)
    rho = np.array(list(itertools.product(axis, axis, axis)))
    base = estimates.mean(axis=0)
    errors = []
    for theta in estimates:
        g = PROTOTYPE.replace(drho=tuple(theta[:3]), dL=tuple(theta[3:]))
        gm = PROTOTYPE.replace(drho=tuple(base[:3]), dL=tuple(base[3:]))
        errors.append(PSSModel.from_geometry(g).direct_kinematics(rho) - PSSModel.from_geometry(gm).direct_kinematics(rho))
    errors = np.array(errors) * 1e3  # trials x points x 3, mm
    tcp_std = np.sqrt(np.sum(errors.var(axis=0, ddof=1), axis=1))
    assert tcp_std.max() == pytest.approx(designed.assessment.tcp_std_max_mm, rel=tolerance)
    assert math.sqrt(np.mean(tcp_std**2)) == pytest.approx(designed.assessment.tcp_std_rms_mm, rel=tolerance)


def test_nonlinear_calibration_of_a_protocol_agrees_with_the_linear_one(sensitivity, designed):
    """So the linear Monte Carlo above speaks for `calibrate` (nonlinear) too, at this noise."""
    design = designed.protocol.design
    truth = PROTOTYPE.replace(drho=(3e-4, -2e-4, 1e-4), dL=(-2e-4, 2.5e-4, 1.5e-4))
    from orthoglide_pin.machine.gauges import full_model_readings

    clean = full_model_readings(truth, design=design).readings
    J = sensitivity.jacobian(SIX_PARAMETERS, design)
    y = clean + np.random.default_rng(3).normal(0.0, 1e-5, len(design.crossings)) @ design.combination.T
    nonlinear = identify_nonlinear(y, SIX_PARAMETERS, PROTOTYPE, "pss", measurement=MeasurementModel(protocol=designed.protocol))
    nominal = full_model_readings(PROTOTYPE, design=design).readings
    linear = identify_linear(y, J, SIX_PARAMETERS, PROTOTYPE, predicted=nominal, design=design)
    for name in SIX_PARAMETERS:
        std_m = designed.assessment.std[name] * 1e-3
        assert abs(nonlinear.parameters[name] - truth.parameter(name)) < 4 * std_m
        assert abs(nonlinear.parameters[name] - linear.parameters[name]) < 0.05 * std_m  # the linearisation error is small


# ---- protocol files ------------------------------------------------------------------


def test_protocol_file_round_trip(tmp_path, designed):
    text = dump_protocol(designed.protocol, GaugeLimits(6e-3, 4e-3, 0.0), comment="a test")
    path = tmp_path / "p.yaml"
    path.write_text(text)
    loaded, limits = load_protocol(path, PROTOTYPE)
    assert limits == GaugeLimits(6e-3, 4e-3, 0.0)
    assert loaded.names == designed.protocol.names
    for a, b in zip(loaded.readings, designed.protocol.readings):
        assert (a.leg, a.fraction, a.direction) == (b.leg, b.fraction, b.direction)
        np.testing.assert_allclose(a.tcp, b.tcp, atol=1e-14)
    assert dump_protocol(loaded, limits, comment="a test") == text


def _one(**reading):
    row = {"leg": "x", "fraction": 0.5, "direction": "y", "tcp_mm": [30.0, 0.0, 0.0], **reading}
    return {"readings": [row]}


@pytest.mark.parametrize(
    "data, message",
    [
        (_one(leg="w"), "leg must be x, y or z"),
        (_one(direction="x"), "cannot be the leg's axis"),
        (_one(fraction=1.0), "outside (0, 1)"),
        (_one(fraction=0.0), "outside (0, 1)"),
        (_one(tcp_mm=[1.0, 2.0]), "three numbers"),
        (_one(tcp_mm=[0.0, 0.0, 0.0]), "zero by construction"),
        (_one(colour="red"), "unknown key(s) colour"),
        ({"readings": []}, "non-empty list"),
        ({"readings": [_one()["readings"][0]] * 2}, "appears twice"),
        ({"units": "inch", "readings": _one()["readings"]}, "units must be mm"),
        ({"constraints": {"gauge_range_mm": 0}, "readings": _one()["readings"]}, "gauge range must be a positive"),
    ],
)
def test_bad_protocol_files_are_refused(data, message):
    with pytest.raises(ProtocolError, match=None) as info:
        protocol_from_dict(data, "p.yaml")
    assert message in str(info.value)


@pytest.mark.parametrize(
    "tcp, words",
    [
        # by hand: the leg crosses the gauge plane x = L/2 at mu = 1 - (L/2) / sqrt(L^2 - 40^2), y = 40 mu = 19.83 mm
        ([0.0, 40.0, 0.0], ["nominal reading +19.83", "gauge range 5 mm"]),
        ([0.0, 0.0, 40.0], ["sideways", "contact margin 3 mm"]),
        ([300.0, 0.0, 0.0], ["not reachable"]),
        ([0.0, 0.0, 70.0], ["not reachable", "outside the limits"]),
    ],
)
def test_infeasible_reading_in_a_file_is_named_with_displacement_and_limit(tmp_path, tcp, words):
    path = tmp_path / "p.yaml"
    path.write_text(json.dumps(_one(name="r7", tcp_mm=tcp)))  # JSON is YAML
    with pytest.raises(InfeasibleReadingError) as info:
        load_protocol(path, PROTOTYPE)
    text = str(info.value)
    assert "reading 'r7'" in text and "\n" not in text
    for word in words:
        assert word in text


# ---- the command ----------------------------------------------------------------------


def test_design_command_json_and_file(capsys, tmp_path):
    out_file = tmp_path / "protocol.yaml"
    code, out, err = run(capsys, "design", "--readings", 12, "--restarts", 0, "--out", out_file, "--json")
    assert code == 0, err
    data = json.loads(out)
    assert data["units"] == "mm" and len(data["readings"]) == 12
    assert set(data["readings"][0]) >= {"leg", "fraction", "direction", "tcp_mm"}
    assert set(data["std_mm"]) == set(SIX_PARAMETERS)
    assert data["tcp_std_max_mm"] >= data["tcp_std_rms_mm"] > 0
    assert max(data["reference"]["std_mm"].values()) == pytest.approx(0.727, abs=5e-4)
    assert data["constraints"]["gauge_range_mm"] == 5 and data["constraints"]["contact_margin_mm"] == 3
    loaded, _ = load_protocol(out_file, PROTOTYPE)
    assert [r.to_mm()["tcp_mm"] for r in loaded.readings] == [r["tcp_mm"] for r in data["readings"]]
    code, _, err = run(capsys, "design", "--readings", 12, "--out", out_file)
    assert code == 1 and "refusing to overwrite" in err


@pytest.mark.parametrize(
    "argv, words",
    [
        (["--readings", 5], "at least 6"),
        (["--readings", 100000], "feasible candidates"),
        (["--gauge-range", 0], "gauge range must be a positive"),
        (["--contact-margin", -1], "contact margin must be a positive"),
        (["--params", "six+offsets"], "no feasible protocol identifies"),  # a translation of the whole machine
        (["--params", "nonsense"], "unknown parameter"),
    ],
)
def test_design_command_bad_input(capsys, argv, words):
    code, out, err = run(capsys, "design", "--restarts", 0, *argv)
    assert code == 1 and out == ""
    assert words in err and err.count("\n") == 1


def test_expand_parameters():
    assert expand_parameters("six") == SIX_PARAMETERS
    assert expand_parameters("six+tilts")[6:] == tuple(f"axis_tilt_{leg}_{c}" for leg in "xyz" for c in "ab")
    assert expand_parameters("rho,dL_x") == ("drho_x", "drho_y", "drho_z", "dL_x")
    with pytest.raises(DesignError):
        design_protocol(PROTOTYPE, 3, SIX_PARAMETERS)


def test_simulate_and_calibrate_a_protocol_through_the_readings_header(capsys, tmp_path, designed):
    """One measurement model end to end: the readings file's header carries the protocol."""
    from orthoglide_pin.machine.geometry import dump_geometry
    from orthoglide_pin.study.protocol import write_protocol

    protocol_file = write_protocol(tmp_path / "p.yaml", designed.protocol)
    truth = PROTOTYPE.replace(drho=(3e-4, -2e-4, 1e-4), dL=(-2e-4, 2.5e-4, 1.5e-4))
    (tmp_path / "truth.yaml").write_text(dump_geometry(truth))
    readings = tmp_path / "r.csv"
    code, out, err = run(
        capsys, "simulate", "--protocol", protocol_file, "--geometry", tmp_path / "truth.yaml", "--out", readings, "--json"
    )
    assert code == 0, err
    assert list(json.loads(out)["readings_mm"]) == list(designed.protocol.names)
    code, out, err = run(capsys, "calibrate", readings, "--json")
    assert code == 0, err
    data = json.loads(out)
    for name in SIX_PARAMETERS:
        assert data["corrections"][name] == pytest.approx(truth.parameter(name) * 1e3, abs=1e-6)  # noise-free: exact
    assert data["std_mm"]["drho_x"] == pytest.approx(designed.assessment.std["drho_x"], rel=0.02)  # at the calibrated geometry
    assert data["measurement"]["protocol"] == designed.protocol.to_mm()
    code, _, err = run(capsys, "calibrate", readings, "--gauge-fraction", 0.5)
    assert code == 1 and "gauge fraction" in err
    code, _, err = run(capsys, "simulate", "--protocol", protocol_file, "--bar-radius", 5, "--out", tmp_path / "x.csv")
    assert code == 1 and "--protocol" in err


def test_sensitivity_of_a_protocol_file(capsys, tmp_path, designed):
    from orthoglide_pin.study.protocol import write_protocol

    path = write_protocol(tmp_path / "p.yaml", designed.protocol)
    code, out, err = run(capsys, "sensitivity", "--protocol", path, "--json")
    assert code == 0, err
    data = json.loads(out)
    assert data["readings"] == list(designed.protocol.names) and data["jacobian_analytic"] is None
    for name in SIX_PARAMETERS:  # eq. (12) of covariance.py with the design's noise, against the design's batched formula
        assert data["std_mm"][name] == pytest.approx(designed.assessment.std[name], rel=1e-9)


def test_beyond_the_six_offsets_that_translate_the_machine_are_out_of_reach(sensitivity, designed):
    """Moving the whole machine (carriage axes and encoder zeros) by t changes no reading taken
    against Zero: leg observation cannot see it, so design names it instead of printing a std."""
    t = (3e-4, -2e-4, 5e-4)
    moved = PROTOTYPE.replace(drho=t, axis_offset=((t[1], t[2]), (t[2], t[0]), (t[0], t[1])))  # legs' (a, b) axes: yz, zx, xy
    from orthoglide_pin.machine.gauges import full_model_readings

    design = designed.protocol.design
    change = full_model_readings(moved, design=design).readings - full_model_readings(PROTOTYPE, design=design).readings
    assert np.max(np.abs(change)) < 1e-10  # physically invisible (0.5 mm moves, below 1e-7 mm of reading)
    names = expand_parameters("six+offsets")
    with pytest.raises(DesignError, match="no feasible protocol identifies"):
        design_protocol(PROTOTYPE, 12, names, sensitivity=sensitivity, restarts=0, grid=5)
    result = design_protocol(PROTOTYPE, 12, names, sensitivity=sensitivity, restarts=0, drop_unreachable=True, grid=5)
    assert len(result.out_of_reach) == 3 and len(result.blind_to) == 3
    assert set(result.assessment.parameters) | set(result.out_of_reach) == set(names)
    J = build_candidates(sensitivity, names, GaugeLimits(), grid=5).jacobian
    v = np.array([*t, 0.0, 0.0, 0.0, t[1], t[2], t[2], t[0], t[0], t[1]])  # drho, dL, offsets (mm per mm: SI works as is)
    assert np.linalg.norm(J @ v) < 1e-9 * np.linalg.norm(J) * np.linalg.norm(v)


def test_view_draws_the_protocols_gauges_where_it_puts_them(designed):
    from orthoglide_pin import viewer

    with viewer.MeshcatServer() as server:
        info = viewer.build_scene(server.vis, PROTOTYPE, posture="Zero", protocol=designed.protocol)
    stems = {k: v for k, v in info.nodes.items() if k.startswith("orthoglide/extras/gauges/") and k.endswith("/stem")}
    assert len(stems) == len(designed.protocol.gauges)
    for leg, fraction, direction in designed.protocol.gauges:
        stem = stems[f"orthoglide/extras/gauges/{'xyz'[direction]}{'xyz'[leg]}@{fraction:g}/stem"]
        # B at Zero lies at L + r along the leg's axis, C at r: the gauge is (1 - f) L + r from the origin
        assert stem[leg, 3] == pytest.approx((1 - fraction) * L + PROTOTYPE.r, abs=1e-9)
    with pytest.raises(Exception, match="not with a protocol"):
        with viewer.MeshcatServer() as server:
            viewer.build_scene(server.vis, PROTOTYPE, posture="Zero", parameter="drho_x", protocol=designed.protocol)
