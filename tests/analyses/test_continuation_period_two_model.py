"""Period-2 branches from `frequency_response(..., period_two=True)` on a model: a centrifugal pendulum
absorber whose carrier turns at Ω with a prescribed speed fluctuation — the parametrically excited
Duffing oscillator of tests/analyses/test_continuation_period_two.py, built from elements.

The carrier's angle is θ_a = A_m·sin ωt about its mean rotation, its speed ω_a = Ω + A_m·ω·cos ωt; the
absorber (elements.PendulumAbsorber, order n) has the centrifugal stiffness J_b·n²·ω_a², a cubic
spring k3 is in parallel. With x = θ_b − θ_a (= −twist):

    ẍ + c̃·ẋ + ω0²·(1 + 2ε·cos ωt + ε²·cos² ωt)·x + γ·x³ = A_m·ω²·sin ωt
    ω0 = n·Ω,  ε = A_m·ω/Ω,  c̃ = c/J_b,  γ = k3/J_b

the parametric Duffing equation of the other test (δ = ω0², its ε·cos ωt = 2ε·ω0²·cos ωt), plus the
carrier's inertial forcing at ω, whose period-1 response X1·sin ωt stiffens the ω/2 motion by the
mean of 3γ·x1², (3/2)·γ·X1² (the cubic's cross terms with X1 make no ω/2 component). Single-harmonic
balance at Ω_s = ω/2 (the other test's closed form with these substitutions):

    tongue edges:      Ω_s² = ω0²·(1 + ε²/2) + (3/2)·γ·X1² ± sqrt(ε²·ω0⁴ − c̃²·Ω_s²)
    period-2 branches: a² = 4/(3γ)·(Ω_s² − ω0²·(1 + ε²/2) − (3/2)·γ·X1² ± sqrt(ε²·ω0⁴ − c̃²·Ω_s²))

(+: stable, from the lower edge, hardening γ > 0; −: unstable, from the upper edge).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from dmflab.analyses.frequency_response import frequency_response, frequency_response_json
from dmflab.errors import ParameterError
from dmflab.models.elements import PendulumAbsorber, PolynomialSpring
from dmflab.models.excitations import Harmonic, PrescribedMotion
from dmflab.models.network import Inertia, Model

OMEGA, JB, N_ORDER, C, K3, AM = 100.0, 1e-3, 1.0, 2e-4, 100.0, 0.005  # rad/s, kg·m², -, N·m·s/rad, N·m/rad³, rad
W0, GAMMA, CT = N_ORDER * OMEGA, K3 / JB, C / JB


def cpva_model() -> Model:
    return Model(
        name="cpva",
        inertias=(Inertia(name="carrier", inertia=1.0), Inertia(name="pendulum", inertia=JB)),
        elements=(
            PendulumAbsorber(name="absorber", a="carrier", b="pendulum", order=N_ORDER, damping=C),
            PolynomialSpring(name="cubic", a="carrier", b="pendulum", k1=0.0, k3=K3),
        ),
        motions=(PrescribedMotion(node="carrier", components=(Harmonic(amplitude=AM, frequency=30.0),)),),
        speed=OMEGA,
    )


def _detuning(w, X1):
    """(Ω_s² − ω0²(1 + ε²/2) − 3/2·γ·X1², sqrt(ε²ω0⁴ − c̃²Ω_s²)) at excitation ω [rad/s]."""
    eps = AM * w / OMEGA
    om2 = (w / 2) ** 2
    return om2 - W0**2 * (1 + eps**2 / 2) - 1.5 * GAMMA * X1**2, math.sqrt((eps * W0**2) ** 2 - CT**2 * om2)


@pytest.fixture(scope="module")
def response():
    return frequency_response(
        cpva_model(), signal="absorber.twist", from_hz=26, to_hz=38, n_harmonics=3, period_two=True
    )


def test_doublings_at_the_tongue_edges(response):
    """The period-1 branch loses stability at two period doublings, at the closed-form tongue edges
    (solved for ω with X1 the branch's own twist amplitude there) to 2e-4 relative: the single-harmonic
    edges leave out O(ε²) terms, ε = 0.01 (measured 5e-5 and 2e-7). Without the X1 stiffening the
    edges would be 3.4e-4 lower: the check sees it."""
    p1 = response.branches[0]
    assert p1.period == 1
    pds = [b for b in p1.bifurcations if b.kind == "period_doubling"]
    assert len(pds) == 2
    for pd, sign in zip(sorted(pds, key=lambda b: b.frequency_Hz), (-1, +1)):
        X1 = pd.amplitude
        w = 2 * np.pi * pd.frequency_Hz
        for _ in range(50):  # fixed point of Ω_s² = ω0²(1 + ε²/2) + 3/2·γ·X1² ± sqrt(...)
            d, r = _detuning(w, X1)
            w = 2 * math.sqrt((w / 2) ** 2 - d + sign * r)
        assert pd.frequency_Hz == pytest.approx(w / (2 * np.pi), rel=2e-4)
    # between the edges the period-1 response is unstable, outside stable
    f = p1.frequency_Hz
    lo, hi = sorted(pd.frequency_Hz for pd in pds)
    inside = (f > lo + 1e-3) & (f < hi - 1e-3)
    outside = (f < lo - 1e-3) | (f > hi + 1e-3)
    assert inside.any() and not any(p1.stable[inside]) and all(p1.stable[outside])


def test_period_two_branches_against_the_closed_form(response):
    """One period-2 branch per doubling, starting there; the lower edge's is stable (the + branch), the
    upper's unstable (−), each amplitude (the ω/2 component, a) on the closed form within the
    truncation of the 3·ω/2 harmonic: 1.5 % at a = 0.05–0.24 rad (measured 0.6 % (+) and 0.7 % (−))."""
    p1 = response.branches[0]
    pds = sorted((b for b in p1.bifurcations if b.kind == "period_doubling"), key=lambda b: b.frequency_Hz)
    p2 = [b for b in response.branches if b.period == 2]
    assert len(p2) == 2
    for br, pd, sign, tol in zip(sorted(p2, key=lambda b: b.frequency_Hz[0]), pds, (+1, -1), (0.015, 0.015)):
        assert br.frequency_Hz[0] == pytest.approx(pd.frequency_Hz, abs=2e-3)
        assert br.stop_reason == "lam_range"
        assert br.amplitude[0] < 0.01 and br.amplitude[-1] > 0.1
        if sign > 0:
            assert all(br.stable)
        else:
            assert not any(br.stable[1:])
        big = br.amplitude > 0.05
        w = 2 * np.pi * br.frequency_Hz[big]
        a_cf = np.array(
            [
                math.sqrt(4 / (3 * GAMMA) * (lambda d, r: d + sign * r)(*_detuning(wi, X1)))
                for wi, X1 in zip(w, br.amplitude_excitation[big])
            ]
        )
        assert np.max(np.abs(br.amplitude[big] / a_cf - 1)) < tol


def test_json_labels_the_period_two_branches(response):
    out = frequency_response_json(response)
    assert [b["period"] for b in out["branches"]] == [1, 2, 2]
    assert [b["label"] for b in out["branches"]] == ["period 1", "period 2", "period 2"]
    assert all("amplitude_excitation" in p for p in out["branches"][1]["points"])
    assert "amplitude_excitation" not in out["branches"][0]["points"][0]


def test_period_two_needs_continuation():
    with pytest.raises(ParameterError, match="period_two"):
        frequency_response(
            cpva_model(), signal="absorber.twist", from_hz=26, to_hz=38, continuation=False, period_two=True
        )
