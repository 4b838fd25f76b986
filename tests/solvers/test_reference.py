"""The compiled kernel and integrators agree with the independent plain-Python/solve_ivp reference
within 0.5 % on every preset (issue 2). Agreement is measured per state, relative to the state's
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


@pytest.mark.parametrize("name", list(PRESETS))
def test_trajectories_agree_with_solve_ivp(name):
    model = build_preset(name)
    duration = 0.1
    t = np.linspace(0, duration, 201)
    res = simulate(model, duration=duration, n_output=201, rtol=1e-8)
    _, y_ref, _ = simulate_reference(model, duration=duration, t_eval=t, rtol=1e-8, method="RK45")
    span = np.ptp(res.states, axis=0)
    keep = span > 1e-9
    err = np.max(np.abs(res.states - y_ref), axis=0)[keep] / span[keep]
    assert np.max(err) < 5e-3, dict(zip(np.array(res.state_names)[keep], err))
