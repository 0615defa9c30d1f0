"""Studies on a machine use that machine's VJM models: no spare builds, the same numbers, the model moved back."""

from __future__ import annotations

import math
from contextlib import contextmanager

import numpy as np
import pytest

from orthoglide_pin import PROTOTYPE, Machine
from orthoglide_pin.closedchain.elastostatics import NO_LOAD
from orthoglide_pin.machine.elastostatics import ElastostaticModel, make_loads
from orthoglide_pin.machine.gauges import READINGS
from orthoglide_pin.machine.postures import commanded_actuators
from orthoglide_pin.machine.vjm import UNIT_FACTORS, SpringFactors, vjm_builds
from orthoglide_pin.study import elastic_sensitivity as es
from orthoglide_pin.study.elastic_comparison import elastostatic_comparison
from orthoglide_pin.study.gauge_force import contact_fractions, contact_nodes, gauge_force_bias, gauge_node_model

#: Over-constrained (the springs preloaded) and off the nominal dimensions.
TILTED = PROTOTYPE.with_parameter("axis_tilt_x_a", math.radians(0.1)).with_parameter("bar_diff_y", 1e-4)
#: Parameters of the Jacobian checks: two of the six, over-constraining ones, a closable tilt.
NAMES = ("drho_x", "dL_y", "axis_tilt_x_a", "axis_tilt_y_b", "bar_diff_z", "revolute_tilt_x_x", "short_side_diff_y")


def snapshot(model: ElastostaticModel) -> dict[str, np.ndarray]:
    """Every number the partials move: placements, inertias, limits, anchors, springs (copies)."""
    m, chain = model.model, model.vjm.chain
    return {
        "joints": np.array([p.homogeneous for p in m.jointPlacements]),
        "frames": np.array([f.placement.homogeneous for f in m.frames]),
        "inertias": np.array([i.matrix() for i in m.inertias]),
        "limits": np.concatenate([m.lowerPositionLimit, m.upperPositionLimit]),
        "anchors": np.array([[c.joint1_placement.homogeneous, c.joint2_placement.homogeneous] for c in chain.constraints]),
        "springs": np.concatenate([s.stiffness.ravel() for s in model.vjm.springs]),
        "solver K": model.solver.K.copy(),
    }


def assert_unchanged(before: dict[str, np.ndarray], model: ElastostaticModel, geometry) -> None:
    """Exactly as before; the merged inertias to rounding (the in-place write sums a bar-node
    model's bodies in the last bit differently from Pinocchio's build: 4e-18 relative measured)."""
    after = snapshot(model)
    moved = [key for key in before if key != "inertias" and not np.array_equal(before[key], after[key])]
    if not np.allclose(before["inertias"], after["inertias"], rtol=1e-14, atol=0.0):
        moved.append("inertias")
    assert not moved, f"the machine's VJM model was left moved: {moved}"
    assert model.geometry == geometry and model.vjm.geometry == geometry


@contextmanager
def fresh_models(self):
    """The previous path: a VJM model built afresh for every perturbed geometry."""
    yield lambda geometry: ElastostaticModel(geometry, factors=self.factors, bar_nodes=self.bar_nodes)


@pytest.mark.parametrize("force", [0.0, 1.0], ids=["weightless gauges", "1 N gauges"])
def test_the_machine_models_give_the_jacobian_of_fresh_models(force, monkeypatch):
    machine = Machine(TILTED)
    machine.set_geometry(PROTOTYPE)
    machine.set_geometry(TILTED)  # its VJM model updated in place, not as built
    mine = es.elastic_reading_sensitivity(machine, force).jacobian(NAMES)
    monkeypatch.setattr(es._Models, "perturbed", fresh_models)
    previous = es.ElasticReadingSensitivity(TILTED, force).jacobian(NAMES)
    # entries of 0.05-0.3 m/m; the same operations on equal models: equal to rounding
    np.testing.assert_allclose(mine, previous, rtol=1e-10, atol=1e-12)


def test_the_partials_leave_the_machine_models_at_its_geometry():
    machine = Machine(TILTED)
    sensitivity = es.elastic_reading_sensitivity(machine, 1.0)
    sensitivity.readings()  # both models built
    models = (machine.elastostatics, gauge_node_model(machine))
    before = [snapshot(m) for m in models]
    sensitivity.jacobian(NAMES)
    for b, m in zip(before, models):
        assert_unchanged(b, m, TILTED)
    # and its equilibria are the machine's: the same as a fresh model's
    fresh = ElastostaticModel(TILTED)
    rho = np.array([0.01, -0.02, 0.005])
    np.testing.assert_allclose(machine.elastostatics.solve(rho).q, fresh.solve(rho).q, rtol=0, atol=1e-12)


def test_a_failing_partial_still_moves_the_model_back(monkeypatch):
    machine = Machine(TILTED)
    sensitivity = es.elastic_reading_sensitivity(machine)
    sensitivity.readings()
    before = snapshot(machine.elastostatics)
    calls = {"n": 0}
    residual = type(machine.elastostatics.solver).kkt_residual

    def failing(self, *args, **kwargs):
        calls["n"] += 1
        if calls["n"] == 9:  # with the model at some p + h
            raise RuntimeError("planted")
        return residual(self, *args, **kwargs)

    monkeypatch.setattr(type(machine.elastostatics.solver), "kkt_residual", failing)
    with pytest.raises(RuntimeError, match="planted"):
        sensitivity.jacobian(NAMES)
    assert_unchanged(before, machine.elastostatics, TILTED)


def test_a_machine_sensitivity_follows_the_machine_only():
    machine = Machine(PROTOTYPE)
    sensitivity = es.elastic_reading_sensitivity(machine)
    with pytest.raises(es.OrthoglideError, match="move the machine"):
        sensitivity.set_geometry(TILTED)
    machine.set_geometry(TILTED)
    assert es.elastic_reading_sensitivity(machine) is sensitivity and sensitivity.model.geometry == TILTED


def test_studies_on_a_machine_build_no_vjm_model_of_their_own():
    machine = Machine(PROTOTYPE)
    own = machine.elastostatics
    builds = vjm_builds()
    es.elastic_reading_sensitivity(machine).jacobian(NAMES)
    elastostatic_comparison(PROTOTYPE, ("axis_tilt_x_a",), grid=2, variations=(("soft", SpringFactors(actuator=0.1)),), machine=machine)
    assert vjm_builds() == builds
    assert machine.elastostatics is own and own.factors == UNIT_FACTORS  # the factors set back
    assert own.geometry == machine.geometry
    gauge_force_bias(machine.geometry, 1.0, machine=machine)
    es.elastic_reading_sensitivity(machine, 1.0).jacobian(("drho_x",))
    gauge_force_bias(machine.geometry, 2.0, machine=machine)
    assert vjm_builds() == builds + 1  # the gauge node model (other joints), once


def test_gauge_force_bias_on_a_machine_is_that_of_a_fresh_model():
    machine = Machine(PROTOTYPE)
    gauge_force_bias(PROTOTYPE, 1.0, machine=machine)
    mine = gauge_force_bias(TILTED, 1.0, machine=machine)  # the node model moved in place
    assert machine.geometry == TILTED
    previous = gauge_force_bias(TILTED, 1.0)
    for a, b in zip(mine, previous):
        assert a.reading == b.reading
        np.testing.assert_allclose(a.yield_at_posture_m + a.bias_m, b.yield_at_posture_m + b.bias_m, rtol=1e-10, atol=1e-18)


def test_compliances_of_several_frames_are_those_of_one_frame_at_a_time():
    model = ElastostaticModel(TILTED)
    loads = make_loads(tcp_wrench=(30.0, -20.0, 50.0, 1.0, -0.5, 0.8), gravity=(0.0, 0.0, -9.80665))
    result = model.solve(np.array([0.01, -0.02, 0.005]), loads)
    frames = ("tcp", "x_bar1_mid", "y_C", "z_B")
    for multipliers, on in ((None, NO_LOAD), (result.equilibrium.multipliers, loads)):
        together = model.solver.compliances(result.q, frames, multipliers, on)
        for frame, C in zip(frames, together):
            alone = model.solver.compliance(result.q, frame, multipliers, on)
            np.testing.assert_allclose(C, alone, rtol=1e-10, atol=1e-10 * np.max(np.abs(alone)))


def test_gauge_force_bias_is_that_of_one_frame_at_a_time():
    """Against the previous computation: a compliance solve per posture, reading and bar."""
    fractions = contact_fractions(TILTED)
    nodes = contact_nodes(TILTED)
    model = ElastostaticModel(TILTED, bar_nodes=nodes)
    rows = gauge_force_bias(TILTED, 2.0)
    for row, name in zip(rows, READINGS):
        direction, leg = "xyz".index(name[0]), name[1]
        for posture, where, got in (("Zero", "Zero", row.yield_at_zero_m), (row.posture, row.posture[1:], row.yield_at_posture_m)):
            q = model.solve(commanded_actuators(TILTED, posture)).q
            for k, value in zip((1, 2), got):
                frame = f"{leg}_bar{k}_node{nodes.index(fractions[where]) + 1}"
                expected = 2.0 * model.solver.compliance(q, frame)[direction, direction]
                assert value == pytest.approx(expected, rel=1e-10, abs=1e-18)
        assert row.bias_m == pytest.approx(np.subtract(row.yield_at_posture_m, row.yield_at_zero_m), rel=1e-12)


def test_a_machine_with_its_sensitivities_is_freed():
    import gc
    import weakref

    machine = Machine(PROTOTYPE)
    es.elastic_reading_sensitivity(machine, 1.0).readings()  # its sensitivity and its gauge node model kept with it
    gauge_force_bias(PROTOTYPE, 1.0, machine=machine)
    gone = weakref.ref(machine)
    del machine
    gc.collect()
    assert gone() is None  # nothing kept with a machine holds the machine (each node model holds 150 MB of pin.Data)
