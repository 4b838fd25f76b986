"""Issue 4 item 3: identify 002's [b, β, c_eq, c_e] from a noisy sweep of the model and recover them."""

import numpy as np
import pytest

from dmflab.calibration.fractional import SweepResiduals, analytic_sweep, measured_sweep, round_trip

pytestmark = pytest.mark.slow


def test_analytic_sae_quantities_match_the_loops_of_the_time_domain_model():
    f = np.array([2.0, 8.0, 15.0, 25.0])
    ff, k, psi, how = measured_sweep(frequencies=f, amplitudes_deg=(3.5,), pretwists_deg=(20.0,), noise=0.0)
    assert how == "harmonic-balance"
    k_a, psi_a = analytic_sweep(ff, {})
    assert np.allclose(k, k_a, rtol=0.01, atol=0.01 * np.max(k))
    assert np.allclose(psi, psi_a, rtol=0.01, atol=0.005)
    assert np.allclose(SweepResiduals(ff, k_a, psi_a)({}), 0.0, atol=1e-12)


def test_round_trip_recovers_the_four_parameters_within_5_percent():
    rt = round_trip(noise=0.02, seed=1)
    for name, err in rt.relative_errors.items():
        assert err < 0.05, (name, rt.identified.values[name], rt.truth[name])
        lo, hi = rt.identified.ci95[name]
        assert lo < rt.identified.values[name] < hi
    # the model error of 002 §4.4 sits at the noise level (2 % → mean |error| ≈ 1.6 %)
    assert rt.model_error["stiffness_error_pct"] < 3.0
    assert rt.model_error["lag_error_above_pct"] < 3.0
