"""Golden outputs of the compiled kernel: every preset's short simulation against stored results.

The safety net for refactoring the kernel and the integrators: the final state, states and signals
at 26 samples of 0.05 s and the step/impact counts must match the stored files to 1e-12 relative
(to each column's largest magnitude; the arithmetic of a refactor that keeps the physics is the
same, so the results are the same to rounding). Regenerate only with a reason, with
`python tests/solvers/golden/make_golden.py`, and review what moved.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from dmflab.models import PRESETS, build_preset
from dmflab.solvers.simulate import simulate

CASES = tuple(PRESETS)
DURATION = 0.05  # [s]: long enough for contact impacts and friction events on the presets that have them
N_OUT = 26


def run_case(name: str) -> dict[str, np.ndarray]:
    """Final state, the states and signals at N_OUT samples and the integration counts of one run."""
    r = simulate(build_preset(name), duration=DURATION, n_output=N_OUT, rtol=1e-6)
    st = r.stats
    return dict(
        final_state=r.final_state,
        states=r.states,
        signals=r.signals,
        stats=np.array([st.steps, st.rejected, st.impacts, st.events, st.impact_loss, st.impulse_work], dtype=float),
    )


GOLDEN = Path(__file__).parent / "golden"
RTOL = 1e-12


def _close(a, b):
    a = np.atleast_2d(a)
    b = np.atleast_2d(b)
    scale = np.maximum(np.max(np.abs(b), axis=0), 1e-300)
    return np.max(np.abs(a - b) / scale, initial=0.0)


@pytest.mark.parametrize("name", CASES)
def test_preset_matches_golden(name):
    path = GOLDEN / f"{name}.npz"
    assert path.exists(), f"no golden file for {name}: run tests/solvers/golden/make_golden.py"
    ref = np.load(path)
    out = run_case(name)
    assert out["states"].shape == ref["states"].shape and out["signals"].shape == ref["signals"].shape
    np.testing.assert_array_equal(out["stats"][:4], ref["stats"][:4])  # steps, rejected, impacts, events
    for key in ("final_state", "states", "signals"):
        assert _close(out[key], ref[key]) <= RTOL, key
    assert _close(out["stats"][4:], ref["stats"][4:]) <= RTOL
