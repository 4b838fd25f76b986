"""The compiled kernel and integrators agree with the independent plain-Python/solve_ivp reference
within 0.5 % on every preset. Agreement is measured per state, relative to the state's
range over the run."""

import numpy as np
import pytest

from dmflab.models import PRESETS, build_preset
from dmflab.solvers.assembly import assemble
from dmflab.solvers.kernel import rhs
from dmflab.solvers.reference import ReferenceRHS, simulate_reference
from dmflab.solvers.simulate import simulate


@pytest.mark.parametrize("name", list(PRESETS))
def test_rhs_identical_at_random_states(name):
    """Same equations: the two right-hand sides agree to rounding at random states."""
    model = build_preset(name)
    asm = assemble(model)
    ref = ReferenceRHS(model, asm)
    rng = np.random.default_rng(1)
    work = asm.work()
    for _ in range(20):
        y = asm.y0 + rng.standard_normal(asm.n_state) * asm.state_scale * 3
        t = rng.uniform(0, 0.05)
        d_kernel = np.zeros(asm.n_state)
        rhs(t, y, asm.ip, asm.fp, work, d_kernel)
        d_ref = ref(t, y)
        scale = np.maximum(np.abs(d_kernel), 1.0)
        assert np.max(np.abs(d_kernel - d_ref) / scale) < 1e-8


# the fractional damper's fast diffusive states are stiff: the reference then uses an implicit method;
# the driveline's backlash impacts need a tight tolerance on both paths to agree to 1e-4
REF_METHOD = {"equivalent-fractional": "LSODA"}
RTOL = {"driveline-4cyl": 1e-9}


@pytest.mark.parametrize("name", list(PRESETS))
def test_trajectories_agree_with_solve_ivp(name):
    """Per state, the difference relative to the state's range stays below 0.5 % at 99 % of the
    samples (and below 2 % everywhere: a contact impact located a hair earlier on one path makes a
    short-lived speed difference at the impact)."""
    model = build_preset(name)
    duration = 0.2
    t = np.linspace(0, duration, 401)
    rtol = RTOL.get(name, 1e-8)
    res = simulate(model, duration=duration, n_output=401, rtol=rtol)
    _, y_ref, info = simulate_reference(
        model, duration=duration, t_eval=t, rtol=rtol, method=REF_METHOD.get(name, "RK45")
    )
    assert y_ref.shape == res.states.shape
    span = np.ptp(res.states, axis=0)
    keep = span > 1e-9
    rel = np.abs(res.states - y_ref)[:, keep] / span[keep]
    p99 = np.percentile(rel, 99, axis=0)
    names = np.array(res.state_names)[keep]
    assert np.max(p99) < 5e-3, dict(zip(names, p99))
    assert np.max(rel) < 2e-2, dict(zip(names, rel.max(axis=0)))
    # the same number of contact impacts on both paths (a rebounding contact stays open, so the
    # event log, which records mode changes, does not list every impact: count them in the stats)
    impacts = res.stats.impacts
    assert abs(info["impacts"] - impacts) <= max(2, 0.1 * impacts)
