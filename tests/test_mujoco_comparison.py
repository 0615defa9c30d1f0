"""analysis.mujoco_comparison on a small case: MuJoCo agrees where the loops close exactly."""

from __future__ import annotations

import pytest

pytest.importorskip("mujoco", reason="MuJoCo is a test dependency (pip install -e '.[test]')")

from analysis import mujoco_comparison  # noqa: E402 - after the skip


def test_mujoco_comparison_run():
    cases = {k: mujoco_comparison.CASES[k] for k in ("prototype", "bar_diff_x 0.1 mm")}
    exact, over = mujoco_comparison.run(cases, postures=("YMax",), duration_s=1.0)
    assert exact["package_closure"] == "exact"
    assert exact["tcp_mujoco_minus_package_mm"] < 1e-6 and exact["mujoco_translation_violation_mm"] < 1e-6
    assert exact["tcp_elastostatic_minus_package_mm"] < 1e-9
    assert over["package_closure"] == "least squares" and over["package_residual_mm"] > 0.01
    # MuJoCo's soft equalities settle elsewhere than the rigid least-squares closure,
    # nearer the elastostatic equilibrium (docs/model-validation.md)
    assert over["mujoco_translation_violation_mm"] > 1e-4 and over["mujoco_max_speed"] < 1e-6
    assert over["tcp_mujoco_minus_package_mm"] > 0.005
    assert over["tcp_mujoco_minus_elastostatic_mm"] < over["tcp_elastostatic_minus_package_mm"]
