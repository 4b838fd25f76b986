"""Cylinder-pressure engine torque: sense checks and cylinder-to-cylinder variation.

The closed forms are computed here independently of the series code: the cycle torque is summed in the
angle domain from one cylinder's curve (shifted on the grid by its firing place), its half-order
amplitudes taken by FFT, and the imbalance orders predicted from one cylinder's combustion harmonics.
"""

import math

import numpy as np
import pytest

from dmflab.errors import ParameterError
from dmflab.models.excitations import (EngineGeometry, EngineTorque, cylinder_pressure, cylinder_torque_curves,
                                       engine_series_parts)

N = 2880                     # grid points per cycle (4π): 0.25° steps, a multiple of 8
FIRING = (1, 3, 4, 2)


def _cycle_torque(e: EngineTorque, speed: float):
    """Engine torque over one cycle from one cylinder's curves: cylinder c at firing place j fires
    j·180° after cylinder 1, T_c(θ) = T_1(θ − j·π)."""
    psi, mot, comb, mass = cylinder_torque_curves(e.geometry, N)
    factors = list(e.cylinder_factors or (1.0,) * 4)
    if e.misfire is not None:
        factors[e.misfire - 1] = 0.0
    total = np.zeros(N)
    for place, cyl in enumerate(FIRING):
        one = mot + e.throttle * factors[cyl - 1] * comb + speed ** 2 * mass
        total += np.roll(one, place * N // 4)
    return psi, total


def _half_order_amplitudes(curve):
    """|c_k| of T = Σ c_k·e^{ikθ/2}: amplitude of order k/2 (k ≥ 1), the mean at k = 0."""
    c = np.fft.rfft(curve) / curve.size
    amp = 2 * np.abs(c)
    amp[0] = np.abs(c[0])
    return amp


def _series_amplitudes(e: EngineTorque, speed: float):
    p = engine_series_parts(e, N)
    a = p.mot_a + e.throttle * p.comb_a + speed ** 2 * p.mass_a
    b = p.mot_b + e.throttle * p.comb_b + speed ** 2 * p.mass_b
    return np.hypot(a, b)


def test_equal_cylinders_have_only_multiples_of_order_two():
    e = EngineTorque(node="p", throttle=0.4)
    amp = _series_amplitudes(e, 100.0)
    scale = np.max(amp[1:])
    for k in range(1, amp.size):
        if k % 4:   # order k/2 not a multiple of 2
            assert amp[k] < 1e-9 * scale, (k / 2, amp[k])
    assert amp[4] > 0.1 * scale and amp[8] > 0.05 * scale


@pytest.mark.parametrize("kw", [dict(misfire=3), dict(cylinder_factors=(1.0, 1.0, 1.0, 0.85)),
                                dict(cylinder_factors=(1.1, 0.95, 1.0, 0.9))])
def test_imbalance_orders_match_the_closed_form(kw):
    """Half orders appear with the amplitudes of the angle-domain sum; for one cylinder off by ε the
    orders 0.5, 1, 1.5 are |ε|·throttle times that cylinder's own combustion harmonics (the balanced
    part cancels there)."""
    e = EngineTorque(node="p", throttle=0.4, **kw)
    speed = 150.0
    _, cycle = _cycle_torque(e, speed)
    fft_amp = _half_order_amplitudes(cycle)
    series = _series_amplitudes(e, speed)
    kmax = series.size
    assert np.allclose(series, fft_amp[:kmax], rtol=0, atol=1e-6 * np.max(fft_amp))
    for k in (1, 2, 3):
        assert series[k] > 1.0, (k / 2, series[k])
    factors = np.array(e.combustion_factors()) - 1.0
    if np.count_nonzero(factors) == 1:
        eps = factors[np.flatnonzero(factors)[0]]
        _, _, comb, _ = cylinder_torque_curves(e.geometry, N)
        single = _half_order_amplitudes(comb)
        for k in (1, 2, 3, 5, 6, 7):
            assert series[k] == pytest.approx(abs(eps) * e.throttle * single[k], rel=1e-9)


def test_compression_only_torque_averages_to_zero_and_changes_sign_at_tdc():
    g = EngineGeometry(intake_pressure=1.0e5, polytropic=1.3)
    psi, mot, comb, mass = cylinder_torque_curves(g, N)
    peak = np.max(np.abs(mot))
    assert abs(np.mean(mot)) < 1e-9 * peak          # polytropic compression and expansion: no net work
    assert abs(np.mean(mass)) < 1e-9 * np.max(np.abs(mass))
    d = N // 72                                      # 10° of crank angle
    before, after = mot[-d], mot[d]                  # ψ = −10° (compression) and +10° (expansion) of firing TDC
    assert before < -0.05 * peak and after > 0.05 * peak
    assert before == pytest.approx(-after, rel=1e-6)


def test_motored_pressure_at_tdc_and_combustion_work():
    """p_TDC = p_IVC·ε^κ (polytropic from BDC, closed form); the full-load cycle work is IMEP·V_d."""
    g = EngineGeometry(intake_pressure=1.0e5, polytropic=1.3, compression_ratio=16.5)
    psi, p, vol = cylinder_pressure(g, N)
    assert p[0] == pytest.approx(1.0e5 * 16.5 ** 1.3, rel=2e-3)
    e = EngineTorque(node="p", geometry=g, throttle=1.0)
    parts = engine_series_parts(e, N)
    v_d = math.pi / 4 * g.bore ** 2 * g.stroke
    assert parts.comb_a[0] * 4 * math.pi == pytest.approx(4 * g.full_load_imep * v_d, rel=1e-6)
    assert abs(parts.mot_a[0]) < 1e-9 * np.max(np.hypot(parts.mot_a, parts.mot_b))


def test_misfire_validation():
    with pytest.raises(ParameterError):
        EngineTorque(node="p", misfire=5)
    with pytest.raises(ParameterError):
        EngineTorque(node="p", misfire=0)
    assert EngineTorque(node="p", misfire=2).combustion_factors() == (1.0, 0.0, 1.0, 1.0)


def test_driveline_preset_exposes_misfire_and_imep_factors():
    """driveline-4cyl: the preset's engine gets the misfire and per-cylinder factors; defaults unchanged."""
    from dmflab.models.presets import get_preset

    spec = get_preset("driveline-4cyl")
    base = next(t for t in spec.build().torques if isinstance(t, EngineTorque))
    assert base.misfire is None and base.cylinder_factors == ()
    mis = next(t for t in spec.build({"misfire": 3}).torques if isinstance(t, EngineTorque))
    assert mis.misfire == 3
    amp = _series_amplitudes(mis, 100.0)
    assert amp[1] > 1.0 and amp[2] > 1.0 and amp[3] > 1.0      # orders 0.5, 1, 1.5
    var = next(t for t in spec.build({"imep_factor_2": 0.95}).torques if isinstance(t, EngineTorque))
    assert var.combustion_factors() == (1.0, 0.95, 1.0, 1.0)
