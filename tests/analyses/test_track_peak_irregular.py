"""Resonance detection never counts irregular / period-2 steady states as a peak."""

import numpy as np

from dmflab.analyses.order_tracking import irregular_points, track_peak
from dmflab.calibration.driveline import resonance_near
from dmflab.calibration.objectives import Track

SPEEDS = np.arange(800.0, 1701.0, 100.0)
#   a falling track with a bump made only of averaged irregular points at 1100–1300 rpm
AMP = np.array([10.0, 8.0, 6.0, 14.0, 20.0, 15.0, 4.0, 3.5, 3.0, 2.8])
KINDS = ["periodic"] * 3 + ["irregular", "period-2", "irregular"] + ["periodic"] * 4


def test_irregular_points_are_left_out_of_the_peak_test():
    assert list(irregular_points(KINDS)) == [k != "periodic" for k in KINDS]
    assert list(irregular_points(["run-up"] * 3)) == [False] * 3
    assert track_peak(SPEEDS, AMP) == (1200.0, 20.0)               # without kinds: the bump is a peak
    s, v = track_peak(SPEEDS, AMP, KINDS)                          # with them: no interior peak is left
    assert np.isnan(s) and np.isnan(v)


def test_resonance_near_flags_and_returns_the_irregular_points():
    with_kinds = resonance_near(Track.of(SPEEDS, AMP / AMP.max(), KINDS), window=(1000.0, 1500.0))
    without = resonance_near(Track.of(SPEEDS, AMP / AMP.max()), window=(1000.0, 1500.0))
    assert without["resonance"] is True and without["peak_speed_rpm"] == 1200.0
    assert with_kinds["resonance"] is False
    assert with_kinds["irregular_rpm"] == [1100.0, 1200.0, 1300.0]
    assert with_kinds["irregular_amplitude"] == list(AMP[3:6] / AMP.max())
    # a real peak on periodic points is still found next to irregular ones
    amp = AMP.copy()
    amp[7] = 25.0
    found = resonance_near(Track.of(SPEEDS, amp / amp.max(), KINDS), window=(1000.0, 1500.0))
    assert found["resonance"] is True and found["peak_speed_rpm"] == 1500.0
