"""Pinocchio model builds of report sections: one per machine, not one per geometry visited."""

from __future__ import annotations

import pinocchio as pin
import pytest

from orthoglide_pin.machine.geometry import PROTOTYPE
from orthoglide_pin.machine.vjm import vjm_builds
from orthoglide_pin.report.section import ReportContext
from orthoglide_pin.report.sections import calibration_accuracy, paper_identification, sensitivity, stiffness
from orthoglide_pin.report.settings import QUICK


@pytest.fixture
def builds(monkeypatch):
    count = {"models": 0}
    build = pin.buildModelFromXML

    def counted(*args, **kwargs):
        count["models"] += 1
        return build(*args, **kwargs)

    monkeypatch.setattr(pin, "buildModelFromXML", counted)
    return count


@pytest.mark.parametrize(
    ("section", "allowed"),
    [
        # the scratch machine and its reading sensitivity, moved through every geometry of the fits
        (paper_identification.section, 2),
        # the scratch machine (the true machine), the controller-model machine and its sensitivity
        (calibration_accuracy.section, 3),
        # the report's machine (its elastostatic model) and the scratch machine, moved through
        # the compared error geometries (was one machine per geometry: 5)
        (stiffness.section, 2),
    ],
)
def test_a_section_builds_one_model_per_machine(section, allowed, builds, tmp_path):
    section(ReportContext(PROTOTYPE, 0.01, tmp_path), QUICK)
    assert builds["models"] == allowed


def test_analysis_scripts_build_one_model_per_machine(builds):
    from analysis import identifiability, model_validation

    model_validation.run(samples=1, grid=2)
    assert builds["models"] == 2  # the machine and its reading sensitivity, whatever the geometries visited
    builds["models"] = 0
    identifiability.run(budget=2)
    assert builds["models"] == 2


@pytest.mark.parametrize(
    ("section", "allowed"),
    [
        # the report's machine: its elastostatic model, moved in place for the partials (was 3: two spares)
        (sensitivity.section, 1),
        # the report's machine (its elastostatic model and its gauge node model, which has other
        # joints) and the scratch machine's, moved through the compared errors (was 4)
        (stiffness.section, 3),
    ],
)
def test_a_section_builds_one_vjm_model_per_machine(section, allowed, tmp_path):
    before = vjm_builds()
    section(ReportContext(PROTOTYPE, 0.01, tmp_path), QUICK)
    assert vjm_builds() - before == allowed
