"""Spikes judged against their neighbours in cycle phase (measurements.phase_spikes).

A torque spike on the sample next to a rigid Coulomb jump is found and left out, and genuine sharp
reversals — a rigid Coulomb jump, a stiff Jenkins (elasto-plastic) reversal, a Stribeck breakaway
peak — are never taken for spikes. The loops are written here from their closed forms (spring
k·θ plus friction), not by dmflab.
"""

import functools
import math

import numpy as np
import pytest

from dmflab.diagnosis.measurements import phase_spikes, read_rig_tests

HEADER = "test_id,speed_rpm,pretwist_deg,amplitude_deg,frequency_Hz,time_s,angle_deg,torque_Nm"
K, TC, A = 10.0, 8.0, 10.0  # N·m/°, N·m, °


def _jenkins(theta, k_s, cap):
    """Elasto-plastic friction along a twist path: T ← clip(T + k_s·Δθ, −cap, cap), exact per step."""
    out = np.empty_like(theta)
    T = -cap
    for _ in range(2):  # the second pass starts from the first one's end: the periodic state
        for i in range(theta.size):
            T = float(np.clip(T + k_s * (theta[i] - theta[i - 1]), -cap, cap)) if i else T
            out[i] = T
    return out


@functools.cache
def _jenkins_period():
    """One period of the Jenkins torque for θ = A·cos(2πφ), presliding 0.02° (fine enough for the stick)."""
    fine = np.linspace(0, 1, 20001)[:-1]
    return fine, _jenkins(A * np.sin(2 * math.pi * fine + math.pi / 2), TC / 0.02, TC)


def _csv(torque_fn, *, f=1.0, n=640, cycles=4, noise=0.25, spikes=(), seed=0, phase0=0.3):
    rng = np.random.default_rng(seed)
    t = np.arange(n) * cycles / (f * n)
    ph = 2 * math.pi * f * t + phase0
    th = A * np.sin(ph)
    T = K * th + torque_fn(t, ph, th) + rng.normal(0, noise, n)
    for j, size in spikes:
        T[j] += size
    rows = [HEADER] + [f"T1,0,0,{A:g},{f:g},{a:.6f},{b + rng.normal(0, 0.01):.5f},{c:.4f}" for a, b, c in zip(t, th, T)]
    return "\n".join(rows) + "\n", ph


def _coulomb(t, ph, th):
    return TC * np.sign(np.cos(ph))


def _next_to_jump(ph):
    """Indices of the samples just after each reversal (cos changes sign between j − 1 and j)."""
    c = np.cos(ph)
    return np.flatnonzero(np.sign(c[1:]) != np.sign(c[:-1])) + 1


def test_spike_next_to_a_rigid_coulomb_jump_is_left_out():
    """The time-order judge on the Fourier residual missed a 20σ spike beside a 16 N·m jump (the
    series' ringing there is as large); in phase order the jump is a step between smooth pieces."""
    _, ph = _csv(_coulomb)
    after = _next_to_jump(ph)
    spikes = [(int(after[0]), 5.0), (int(after[3]) - 1, -5.0), (int(after[5]), 5.0)]
    clean = read_rig_tests(_csv(_coulomb)[0]).tests[0]
    bad = read_rig_tests(_csv(_coulomb, spikes=spikes)[0]).tests[0]
    assert clean.outliers == 0
    assert bad.outliers == 3
    # and the bins come back to the clean record's within 4σ of a bin mean (8 samples per bin)
    d = bad.torque_bins - clean.torque_bins
    assert np.max(np.abs(d - d.mean())) < 4 * 0.25 / math.sqrt(8)


def test_the_spike_itself_is_flagged_not_the_jump_sample():
    _, ph = _csv(_coulomb)
    j = int(_next_to_jump(ph)[2])
    text, ph = _csv(_coulomb, spikes=[(j, -5.0)], noise=0.25)
    torque = np.array([float(r.split(",")[-1]) for r in text.splitlines()[1:]])
    phase = np.mod(ph / (2 * math.pi), 1.0)
    mask = phase_spikes(torque, phase, 0.25)
    assert np.flatnonzero(mask).tolist() == [j]


@pytest.mark.parametrize("f, n, cycles", [(1.0, 640, 4), (2.0, 640, 6), (5.0, 640, 12), (1.0, 500, 3)])
@pytest.mark.parametrize("law", ["coulomb", "jenkins", "stribeck"])
def test_sharp_reversals_are_not_spikes(law, f, n, cycles):
    """No sample of a genuine loop is flagged, over noise seeds, sampling rates and phases: a rigid
    Coulomb jump (16 N·m within one sample), a Jenkins reversal with a presliding twist of 0.02°
    (stick stiffness 400 N·m/°: the torque crosses 2·T_c in 0.04° of twist, over 7 phase positions
    at 500 samples), and a Stribeck breakaway peak of 6 N·m above T_c that decays within a tenth of
    the peak rate (about 2 % of a cycle). A rigid breakaway narrower than the phase sampling (one
    or two samples wide) is indistinguishable from a spike by any judge of neighbours and is not
    asserted here; a real breakaway is spread by the contact's presliding compliance."""
    if law == "coulomb":
        fn = _coulomb
    elif law == "jenkins":
        fine, T = _jenkins_period()

        def fn(t, ph, th):
            return np.interp(np.mod((ph - math.pi / 2) / (2 * math.pi), 1.0), fine, T, period=1.0)

    else:

        def fn(t, ph, th):
            v_peak = A * 2 * math.pi * f  # °/s
            v = v_peak * np.cos(ph)
            return np.sign(v) * (TC + 6.0 * np.exp(-((v / (0.1 * v_peak)) ** 2)))

    total = 0
    for seed in range(3):
        for phase0 in (0.3, 1.1):
            text, _ = _csv(fn, f=f, n=n, cycles=cycles, seed=seed, phase0=phase0)
            total += read_rig_tests(text).tests[0].outliers
    assert total == 0
