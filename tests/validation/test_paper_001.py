"""001 (Schaper et al.) behaviours of the arc-spring model on the torsion rig.

Fig 5 / §III A: at standstill the hysteresis width grows with the twist angle (redirection forces).
Fig 7 / §III B: at higher speed the friction grows and, at 2000–3000 rpm, the torque stays nearly
constant over a range of angles (the compressed spring is shifted in its channel) and jumps near 0°.
"""

import math

import numpy as np
import pytest

from dmflab.analyses.hysteresis import hysteresis_loop
from dmflab.models import build_preset

DEG = math.pi / 180
RPM = math.pi / 30


@pytest.fixture(scope="module")
def loops():
    model = build_preset("arc-spring-5-mass")
    return {rpm: hysteresis_loop(model, amplitude=40 * DEG, frequency=0.5, speed=rpm * RPM, samples=720)
            for rpm in (0, 1000, 2000, 3000)}


def branch_width(loop, at):
    th, tq = loop.twist[:-1], loop.torque[:-1]
    i1, i2 = int(np.argmin(th)), int(np.argmax(th))
    a, b = sorted((i1, i2))
    inner = np.arange(a, b + 1)
    outer = np.concatenate([np.arange(b, th.size), np.arange(0, a + 1)])

    def at_twist(idx):
        o = np.argsort(th[idx])
        return np.interp(at, th[idx][o], tq[idx][o])

    return abs(at_twist(inner) - at_twist(outer))


def longest_flat(loop, frac=0.03):
    """Longest twist range [rad] over which one branch stays within ±frac·T0 of a loaded torque
    (|T| > 0.25·T0), and that torque."""
    th, tq = loop.twist[:-1], loop.torque[:-1]
    t0 = loop.metrics.torque_amplitude
    best, level = 0.0, 0.0
    n = th.size
    for i in range(n):
        if abs(tq[i]) < 0.25 * t0:
            continue
        j = i
        while j + 1 < i + n and abs(tq[(j + 1) % n] - tq[i]) < frac * t0:
            j += 1
        span = abs(th[j % n] - th[i])
        if span > best:
            best, level = span, tq[i]
    return best, level


def test_loops_are_periodic(loops):
    for loop in loops.values():
        assert loop.steady_kind == "periodic" and loop.converged


def test_standstill_width_grows_with_twist(loops):
    w15 = branch_width(loops[0], 15 * DEG)
    w30 = branch_width(loops[0], 30 * DEG)
    assert w30 > 1.4 * w15 > 0
    # below the stoppers' free angle only the sealing friction acts: width 2·T_seal
    assert branch_width(loops[0], 0.0) == pytest.approx(2 * 10.0, rel=0.02)


def test_friction_grows_with_speed(loops):
    e = [loops[r].metrics.loop_area for r in (0, 1000, 2000, 3000)]
    assert all(b > a for a, b in zip(e, e[1:]))
    assert e[3] > 2.0 * e[0]
    # the loop area equals the actuator's work per cycle (steady state: nothing stored)
    for loop in loops.values():
        assert loop.drive_work == pytest.approx(loop.metrics.loop_area, rel=0.02)


def test_stiction_plateau_at_high_speed(loops):
    span3000, level3000 = longest_flat(loops[3000])
    span2000, _ = longest_flat(loops[2000])
    span0, _ = longest_flat(loops[0])
    assert span3000 > 10 * DEG and abs(level3000) > 0.3 * loops[3000].metrics.torque_amplitude
    assert span2000 > 6 * DEG
    assert span0 < 0.5 * span3000
    # the plateau ends in a jump near zero twist (within the stoppers' 4° width difference)
    th, tq = loops[3000].twist[:-1], loops[3000].torque[:-1]
    jumps = np.abs(np.diff(tq))
    k = int(np.argmax(jumps))
    assert abs(th[k]) < 6 * DEG and jumps[k] > 0.3 * loops[3000].metrics.torque_amplitude
