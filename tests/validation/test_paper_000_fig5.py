"""000 Fig 5 analogue: the heavy-duty model with its primary driven by the rig's
2nd-order joint motion (joint angles 3–15°, 100–1200 rpm): the 2nd-order track of the relative
displacement has its resonance between 330 and 520 rpm (000 measured about 400 rpm at 14–15°)."""

import math

import numpy as np
import pytest

from dmflab.analyses.order_tracking import order_track, track_peak
from dmflab.models import build_preset

REL = "primary.angle - secondary.angle"


@pytest.mark.slow
@pytest.mark.parametrize("joint_deg", [9.0, 15.0])
def test_second_order_resonance_window(joint_deg):
    model = build_preset("heavy-duty-sliding-shoe", {"joint_angle": joint_deg})
    speeds = np.linspace(150, 1200, 36) * math.pi / 30
    tr = order_track(model, speeds=speeds, orders=(2.0,), signals=(REL,), tol=1e-4)
    rpm, peak = track_peak(tr.speeds * 30 / math.pi, tr.amplitude(REL, 2.0))
    assert 330 <= rpm <= 520
    # a resonance: the peak stands well above both ends of the track (above it the relative
    # displacement tends to the primary's own motion; with Table 2's friction per spring set, n_sets = 3,
    # the peak is about 2× that, not 3× as with σ0–σ2 used once)
    amp = tr.amplitude(REL, 2.0)
    assert peak > 1.5 * max(amp[0], amp[-1])
