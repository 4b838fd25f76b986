"""Step halving and tolerance tightening change results by less than 0.1 %."""

import numpy as np
import pytest

from dmflab.models import PRESETS, build_preset
from dmflab.solvers.simulate import simulate

MAIN = {
    "arc-spring-5-mass": ["secondary.speed", "S6.torque", "m3.angle"],
    "heavy-duty-sliding-shoe": ["secondary.speed", "k3.twist", "f2.torque"],
    "heavy-duty-rig": ["secondary.speed", "k_tm.torque", "k3.twist"],
    "equivalent-fractional": ["secondary.torque", "arc_spring.angle"],
    "driveline-4cyl": ["input_gear.speed", "arc_spring.torque", "ring_gear.speed"],
    "duffing": ["rotor.angle", "spring.torque"],
}


def rel_change(a, b, names):
    return max(np.max(np.abs(a.signal(n) - b.signal(n))) / max(np.ptp(b.signal(n)), 1e-12) for n in names)


# the gear meshes' backlash impacts of the driveline need a tighter tolerance for 0.1 %; so do the
# heavy-duty caps, which rattle between the lugs with the contacts' restitution (0.86 at the preset's
# ζ = 0.05): at rtol 1e-6 a bounce sequence resolved otherwise moves the secondary
# speed by 0.24 % (sliding-shoe) / 0.21 % (rig) of its range, at 1e-7 by 0.12 % / 0.007 %, at 1e-8 by
# 9e-6 / 7e-6 (957 vs 913 impacts in 0.3 s at 1e-6 vs 1e-9)
LOOSE_RTOL = {"driveline-4cyl": 1e-7, "heavy-duty-sliding-shoe": 1e-8, "heavy-duty-rig": 1e-8}


@pytest.mark.parametrize("name", list(PRESETS))
def test_tolerance_tightening(name):
    model = build_preset(name)
    loose = simulate(model, duration=0.3, n_output=601, rtol=LOOSE_RTOL.get(name, 1e-6))
    tight = simulate(model, duration=0.3, n_output=601, rtol=1e-9)
    assert rel_change(loose, tight, MAIN[name]) < 1e-3


def test_fixed_step_100us_of_001_checked_against_converged():
    """001 §V integrated with a 100 µs fixed step. With stick–slip located as events (switches
    never fall inside a step) the fixed step converges: measured 1.5e-6 at 100 µs and 1.3e-6 at
    50 µs against a run at rtol 1e-10 (before events were located: 0.15 %, 0.45 % — not monotone);
    the adaptive path reaches 9e-6 at rtol 1e-6 with 5× fewer steps."""
    model = build_preset("arc-spring-5-mass")
    names = MAIN["arc-spring-5-mass"]
    ref = simulate(model, duration=0.3, n_output=601, rtol=1e-10)
    fixed = simulate(model, duration=0.3, n_output=601, method="dopri5", fixed_step=1e-4)
    half = simulate(model, duration=0.3, n_output=601, method="dopri5", fixed_step=5e-5)
    adaptive = simulate(model, duration=0.3, n_output=601, rtol=1e-6)
    assert rel_change(fixed, ref, names) < 1e-4
    assert rel_change(fixed, half, names) < 1e-4
    assert rel_change(adaptive, ref, names) < 1e-4
    assert fixed.stats.events == ref.stats.events
    assert adaptive.stats.steps < fixed.stats.steps
