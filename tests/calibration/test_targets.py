"""Residuals against measured targets of a preset (dmflab.calibration.targets)."""

from __future__ import annotations

import math

import numpy as np

from dmflab.analyses.hysteresis import hysteresis_loop
from dmflab.calibration.targets import LOOP_GRID, PresetResiduals, loop_branches
from dmflab.models.presets import get_preset


def test_loop_branches_do_not_depend_on_where_the_period_starts():
    t = np.linspace(0, 1, 401)[:-1]
    twist = 10 * np.sin(2 * np.pi * t)
    torque = 30 * twist / 10 + 5 * np.cos(2 * np.pi * t)       # an ellipse: branches differ by ±5 cos
    a = loop_branches(twist, torque, 0.0, 10.0)
    b = loop_branches(np.roll(twist, 137), np.roll(torque, 137), 0.0, 10.0)
    np.testing.assert_allclose(a, b, atol=1e-9)
    # closed form on the grid: loading branch (cos > 0) 3θ + 5·√(1 − (θ/10)²), unloading minus
    x = LOOP_GRID * 10
    np.testing.assert_allclose(a[:x.size], 3 * x + 5 * np.sqrt(1 - (x / 10) ** 2), atol=0.05)
    np.testing.assert_allclose(a[x.size:], 3 * x - 5 * np.sqrt(1 - (x / 10) ** 2), atol=0.05)


def test_a_loop_made_by_the_preset_has_no_residual_at_its_own_values():
    preset = get_preset("arc-spring-5-mass")
    measured = hysteresis_loop(preset.build({"c_spring": 600.0}), amplitude=math.radians(30), frequency=1.0,
                               speed=0.0, samples=256)
    target = {"kind": "loop", "name": "rig", "twist_deg": np.degrees(measured.twist), "torque_Nm": measured.torque,
              "frequency": 1.0, "speed_rpm": 0.0, "weight": 1.0}
    res = PresetResiduals(preset, {}, [target])
    at_truth = float(np.sqrt(np.mean(res({"c_spring": 600.0}) ** 2)))
    off = float(np.sqrt(np.mean(res({"c_spring": 450.0}) ** 2)))
    assert at_truth < 2e-3 and off > 20 * at_truth
