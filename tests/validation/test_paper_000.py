"""000 (Wramner et al.) behaviours of the heavy-duty DMF model.

§2.1: at small amplitude only the 'a' springs of each package act (the 'b' springs have clearances).
§3.1: with the primary prescribed, the DMF has its resonance between 11 and 18 Hz (000 measured
about 15 Hz).
"""

import numpy as np
import pytest

from dmflab.analyses.steady_state import periodic_steady_state
from dmflab.models import build_preset
from dmflab.models.excitations import Harmonic, PrescribedMotion
from dmflab.solvers.assembly import assemble


def driven(model, amp, f):
    return model.with_motions(PrescribedMotion(node="primary", components=(Harmonic(amplitude=amp, frequency=f),)))


def relative_amplitude(model, amp, freqs):
    y0, out = None, []
    for f in freqs:
        ss = periodic_steady_state(assemble(driven(model, amp, f)), 1 / f, y0=y0, tol=1e-4, samples=128,
                                   observe=["primary.angle", "secondary.angle"])
        y0 = ss.final_state
        rel = ss.signal("primary.angle") - ss.signal("secondary.angle")
        out.append((0.5 * np.ptp(rel), ss))
    return out


def test_small_amplitude_only_a_springs():
    model = build_preset("heavy-duty-sliding-shoe")
    amp = 5e-4
    res = relative_amplitude(model, amp, [8.0, 14.0, 20.0])
    no_b = build_preset("heavy-duty-sliding-shoe", {"k_2b": 0.0, "k_3b": 0.0, "k_4b": 0.0})
    res_a = relative_amplitude(no_b, amp, [8.0, 14.0, 20.0])
    for (a, ss), (a_only, _) in zip(res, res_a):
        for pkg, gap in (("k2", 0.007), ("k3", 0.003), ("k4", 0.007)):
            assert np.max(ss.signal(f"{pkg}.twist")) < gap
        assert a == pytest.approx(a_only, rel=1e-4)


@pytest.mark.slow
def test_dmf_resonance_with_primary_prescribed():
    model = build_preset("heavy-duty-sliding-shoe")
    freqs = np.arange(8.0, 24.01, 1.0)
    # 0.5 mrad: shoes held by the LuGre presliding stiffness; 5 mrad: shoes sliding (000 §3.1's 15 Hz row)
    for amp in (5e-4, 5e-3):
        res = relative_amplitude(model, amp, freqs)
        amps = np.array([r[0] for r in res])
        i_peak = int(np.argmax(amps))
        assert 11.0 <= freqs[i_peak] <= 18.0
        # a real resonance, not a plateau: well above the high-frequency asymptote (relative = drive
        # amplitude with the secondary free) and above both ends of the sweep
        assert amps.max() > 2.0 * amp
        assert amps.max() > 1.3 * max(amps[0], amps[-1])
