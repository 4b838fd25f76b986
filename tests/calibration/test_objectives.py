"""Objectives of 003 (eqs 1–8) and 002 (eq 27, §4.4) against hand-computed values."""

import math

import numpy as np
import pytest

from dmflab.calibration import (Track, TrackObjective, model_error_002, objective_002, relative_residuals_002,
                                weighted_residuals)
from dmflab.calibration.objectives import peak_speed_error, zero_mean_deviation
from dmflab.errors import ParameterError


def test_zero_mean_deviation_by_hand():
    # γ = [1-0, 2-1, 4-1] = [1, 1, 3]; mean 5/3; γ̃ = [-2/3, -2/3, 4/3]   (eqs 2-4)
    g = zero_mean_deviation([1, 2, 4], [0, 1, 1])
    assert np.allclose(g, [-2 / 3, -2 / 3, 4 / 3])
    assert abs(g.sum()) < 1e-12
    # a constant offset between the tracks is not an error (absolute level not judged)
    assert np.allclose(zero_mean_deviation([3, 4, 5], [1, 2, 3]), 0)


def test_peak_speed_error_by_hand():
    v = np.array([800, 1000, 1200, 1400, 1600.0])
    m = np.array([1, 2, 5, 2, 1.0])      # peak at 1200
    s = np.array([1, 4, 2, 1, 1.0])      # peak at 1000
    assert peak_speed_error(v, m, v, s) == pytest.approx(200.0)        # eq 5: ᴹv − ˢv
    flat = np.array([5, 4, 3, 2, 1.0])   # no interior peak: worst case, the speed range
    assert peak_speed_error(v, m, v, flat) == pytest.approx(800.0)


def test_track_objective_weights_and_normalisation():
    v = np.linspace(800, 1600, 5)
    meas = [Track.of(v, [1, 2, 5, 2, 1]), Track.of(v, [1, 1, 2, 6, 1])]
    nom = [Track.of(v, [1, 4, 2, 1, 1]), Track.of(v, [2, 1, 1, 1, 3])]
    obj = TrackObjective.calibrated_to(meas, nom)
    assert np.sum(obj.weights ** 2) == pytest.approx(1.0)              # eq 7
    assert obj(nom) == pytest.approx(1.0)                              # w5: φ(nominal) = 1
    eps = obj.error_vector(nom) / obj.scale
    # every weighted component has the same magnitude for the nominal model
    parts = [np.linalg.norm(eps[0:5]), abs(eps[5]), np.linalg.norm(eps[6:11]), abs(eps[11])]
    assert np.allclose(parts, parts[0])
    # by hand for load I: γ̃ of [0,-2,3,1,0] is γ - 0.4; δ = 1200-1000
    g = np.array([0, -2, 3, 1, 0]) - 0.4
    assert eps[0:5] == pytest.approx(g * obj.weights[0])
    assert eps[5] == pytest.approx(200 * obj.weights[1])
    assert obj(meas) == pytest.approx(0.0, abs=1e-20)                  # a perfect model scores 0
    better = [meas[0], nom[1]]
    assert obj(better) < 1.0


def test_objective_002_by_hand():
    k_e, psi_e = np.array([2.0, 4.0]), np.array([10.0, 20.0])
    k_s, psi_s = np.array([1.0, 5.0]), np.array([10.0, 25.0])
    # [(2-1)/2]² + [(4-5)/4]² + 0 + [(20-25)/20]² = 0.25 + 0.0625 + 0.0625
    assert objective_002(k_e, psi_e, k_s, psi_s) == pytest.approx(0.375)
    assert relative_residuals_002(k_e, psi_e, k_s, psi_s) == pytest.approx([0.5, -0.25, 0.0, -0.25])
    with pytest.raises(ParameterError, match="zero"):
        objective_002([0.0, 1.0], psi_e, k_s, psi_s)


def test_model_error_002_reports_all_and_above_20_hz():
    f = np.array([10.0, 25.0])
    err = model_error_002(f, [1.0, 2.0], [10.0, 50.0], [1.5, 2.2], [11.0, 50.0])
    assert err["stiffness_error_pct"] == pytest.approx((50 + 10) / 2)
    assert err["lag_error_pct"] == pytest.approx(5.0)
    assert err["stiffness_error_above_pct"] == pytest.approx(10.0)
    assert err["lag_error_above_pct"] == pytest.approx(0.0)


def test_weighted_residuals_and_errors():
    r = weighted_residuals([1.0, 3.0], [0.0, 1.0], sigma=[0.5, 2.0], weights=[1.0, 2.0])
    assert r == pytest.approx([2.0, 2.0])
    with pytest.raises(ParameterError, match="sigma"):
        weighted_residuals([1.0], [1.0], sigma=0.0)
    with pytest.raises(ParameterError, match="finite"):
        weighted_residuals([math.nan], [1.0])
