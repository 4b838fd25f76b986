"""Generic pseudo-arclength continuation (dmflab.analyses.continuation) on closed-form branches."""

import math

import numpy as np
import pytest

from dmflab.analyses.continuation import continue_branch
from dmflab.errors import Cancelled, ParameterError


def _s_curve(u, lam):
    """λ = u³ − u: folds at u = ±1/√3, λ = ∓2/(3√3); equilibria of u̇ = −(u³ − u − λ) are stable
    where the slope 3u² − 1 > 0 (outer branches) and unstable on the middle one."""
    return np.array([u[0] ** 3 - u[0] - lam])


def _stab(u, lam, Ju):
    # equilibrium of u̇ = −R: eigenvalue −R_u, multiplier over unit time e^{−R_u}
    return Ju[0, 0] > 0, np.array([math.exp(-Ju[0, 0])])


@pytest.fixture(scope="module")
def s_branch():
    return continue_branch(_s_curve, [-1.2], -1.2 ** 3 + 1.2, lam_range=(-1.0, 1.0), step=0.1, step_max=0.2,
                           stability=_stab)


def test_s_curve_passes_both_folds_and_locates_them(s_branch):
    lam_f = 2 / (3 * math.sqrt(3))
    assert s_branch.stop_reason == "lam_range"
    assert s_branch.lam[-1] == pytest.approx(1.0)
    assert s_branch.u[-1, 0] ** 3 - s_branch.u[-1, 0] == pytest.approx(1.0, abs=1e-9)
    assert len(s_branch.folds) == 2
    got = sorted((f.lam, f.u[0]) for f in s_branch.folds)
    assert got[0][0] == pytest.approx(-lam_f, abs=1e-7) and got[0][1] == pytest.approx(1 / math.sqrt(3), abs=1e-4)
    assert got[1][0] == pytest.approx(lam_f, abs=1e-7) and got[1][1] == pytest.approx(-1 / math.sqrt(3), abs=1e-4)
    # every stored point is on the curve
    assert np.max(np.abs(s_branch.u[:, 0] ** 3 - s_branch.u[:, 0] - s_branch.lam)) < 1e-9


def test_s_curve_stability_labels_and_bifurcations(s_branch):
    u = s_branch.u[:, 0]
    expect = 3 * u ** 2 - 1 > 0
    clear = np.abs(3 * u ** 2 - 1) > 1e-6
    assert np.array_equal(s_branch.stable[clear], expect[clear])
    assert not all(s_branch.stable) and any(s_branch.stable)
    kinds = [b.kind for b in s_branch.bifurcations]
    assert kinds == ["fold", "fold"]
    for b in s_branch.bifurcations:
        assert abs(b.u[0]) == pytest.approx(1 / math.sqrt(3), abs=0.05)


def test_circle_with_analytic_jacobian_and_scaling():
    """u² + (λ/10)² = 1 with λ scaled by 10: folds at λ = ±10, u = 0."""
    def res(u, lam):
        return np.array([u[0] ** 2 + (lam / 10) ** 2 - 1])

    def jac(u, lam):
        return np.array([[2 * u[0]]]), np.array([2 * lam / 100])

    br = continue_branch(res, [1.0], 0.0, jacobian=jac, lam_range=(-20, 20), step=0.1, step_max=0.3,
                         lam_scale=10.0, max_points=60)
    assert br.stop_reason == "max_points"
    assert len(br.folds) >= 2
    for f in br.folds[:2]:
        assert abs(f.lam) == pytest.approx(10.0, abs=1e-6)
        assert abs(f.u[0]) < 1e-3


def test_cancel_and_bad_input():
    with pytest.raises(Cancelled):
        continue_branch(_s_curve, [-1.5], -1.875 + 1.5, cancel=lambda: True)
    with pytest.raises(ParameterError, match="lam_range"):
        continue_branch(_s_curve, [-1.5], 0.0, lam_range=(1.0, 0.0))
    with pytest.raises(ParameterError, match="step"):
        continue_branch(_s_curve, [-1.5], 0.0, step=1.0, step_max=0.5)
    with pytest.raises(ParameterError, match="lam0"):
        continue_branch(_s_curve, [-1.5], 2.0, lam_range=(-1.0, 1.0))
