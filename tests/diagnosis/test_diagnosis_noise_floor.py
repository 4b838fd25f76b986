"""The stiction law against the independent generator's breakaway, and the realised noise floor.

tests/diagnosis/independent_rig.py makes its hidden stiction with a LuGre bristle law (000 eq 1 with
σ1 = σ2 = 0) and a Stribeck capacity g(v) = T_c + ΔT·exp(−(v/v_s)²), stepped on its own grid. The
workflow's stiction is Dahl's law dT/dθ = σ0·|e|^α·sgn e, e = 1 − T·sgn θ̇/g (docs/diagnosis.md,
"Friction as it really is") with the same capacity: for α = 1 and σ0 = T_c/x_pre the two are one law.
So the model at the generator's own values must follow the generator's noise-free loop far below the
noise, and on the noisy file it must show the realised noise floor — the gap the noise-free file
itself shows — not more. (That floor is what bounds the benchmark's held-out gap ratio for this case.)
"""

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))
import independent_rig as ir  # noqa: E402

from dmflab.diagnosis.measurements import read_rig_tests  # noqa: E402
from dmflab.diagnosis.rig import RigProblem, gaps, noise_gap  # noqa: E402

pytestmark = pytest.mark.slow  # the generator steps its LuGre law on a fine grid: ~15 s under load


def _gap(prob, pred):
    """gaps() with each test's torque offset projected out, as in the workflow's residuals."""
    c = prob.counts
    pred = pred + (np.sum(c * (prob.T - pred), axis=1) / np.sum(c, axis=1))[:, None]
    return gaps(prob, pred)[0]


@pytest.fixture(scope="module")
def stiction_case():
    text, truth = ir.rig_case("stiction", noise_Nm=0.5, noise_free=True)
    meas = RigProblem(read_rig_tests(text))
    quiet = RigProblem(read_rig_tests(truth["noise_free_csv"]))
    v = truth["values"]
    values = {
        "spring.stiffness_Nm_per_deg": v["spring.stiffness_Nm_per_deg"],
        "coulomb_friction.torque_Nm": v["coulomb_friction.torque_Nm"],
        "stiction.breakaway_excess_Nm": v["stiction.breakaway_excess_Nm"],
        "stiction.stribeck_speed_deg_s": v["stiction.stribeck_speed_deg_s"],
        "friction.compliance_deg_per_Nm": v["friction.presliding_deg"] / v["coulomb_friction.torque_Nm"],
        "friction.dahl_exponent": 1.0,
    }
    return meas, quiet, values


def test_stiction_law_follows_the_generators_breakaway(stiction_case):
    """Model at the generator's values vs its noise-free loop: under a fifth of the noise floor."""
    meas, quiet, values = stiction_case
    eff = ("coulomb_friction", "stiction")
    assert np.array_equal(quiet.counts, meas.counts)
    law_error = _gap(quiet, quiet.predict(eff, values))
    assert law_error < 0.2 * noise_gap(meas)[0]
    # and without the breakaway (ΔT = 0) the same model misses the loop by more than the noise floor
    no_breakaway = _gap(quiet, quiet.predict(eff, {**values, "stiction.breakaway_excess_Nm": 0.0}))
    assert no_breakaway > noise_gap(meas)[0]


def test_model_at_true_values_shows_the_realised_noise_floor(stiction_case):
    """On the noisy file the perfect model's gap is the noise-free file's gap (to 2 %), which differs
    from gap_noise — its expectation from the estimated σ — by the noise's own scatter."""
    meas, quiet, values = stiction_case
    floor = _gap(meas, quiet.T)
    model = _gap(meas, meas.predict(("coulomb_friction", "stiction"), values))
    assert model == pytest.approx(floor, rel=0.02)
    assert floor == pytest.approx(noise_gap(meas)[0], rel=0.15)
