"""Order extraction recovers known amplitudes and phases: 003 eqs 9–12 (least squares on
complex exponentials), 000 eq 2 (Fourier series), half orders, a run-up in the angle domain, and
toothed-wheel pulse timing."""

import math

import numpy as np
import pytest

from dmflab.analyses.order_tracking import (fourier_orders, least_squares_orders, pulse_speed,
                                            pulse_times_from_angle, run_up)
from dmflab.errors import MeasurementError
from dmflab.models import Inertia, Model, OrderTorque, SpeedControl, Spring

ORDERS = (0.5, 1.0, 1.5, 2.0, 4.0)
AMPS = (0.3, 1.2, 0.2, 2.5, 0.7)
PHASES = (0.4, -1.0, 2.0, 0.3, -2.5)


def synthetic(theta):
    return 5.0 + sum(a * np.cos(q * theta + p) for q, a, p in zip(ORDERS, AMPS, PHASES))


def test_least_squares_recovers_orders_including_half_orders():
    om = 150.0
    # non-integer number of periods and uneven sampling: least squares does not care
    rng = np.random.default_rng(3)
    t = np.sort(rng.uniform(0, 2.3 * 4 * np.pi / om, 900))
    y = synthetic(om * t)
    amp, ph, mean = least_squares_orders(t, y, speed=om, orders=ORDERS)
    np.testing.assert_allclose(amp, AMPS, rtol=1e-9)
    np.testing.assert_allclose(ph, PHASES, atol=1e-9)
    assert mean == pytest.approx(5.0)


def test_least_squares_with_noise_within_one_percent():
    om = 100.0
    t = np.linspace(0, 10 * 4 * np.pi / om, 4000, endpoint=False)
    y = synthetic(om * t) + np.random.default_rng(0).normal(0, 0.05, t.size)
    amp, _, _ = least_squares_orders(t, y, speed=om, orders=ORDERS)
    np.testing.assert_allclose(amp, AMPS, rtol=1e-2, atol=5e-3)


def test_fourier_series_of_000_eq2():
    n = 64
    theta = np.arange(n) * 2 * np.pi / n          # one revolution, integer orders only
    y = 2.0 + 1.5 * np.cos(2 * theta + 0.2) + 0.4 * np.cos(5 * theta - 1.0)
    amp, ph, mean = fourier_orders(y, n_harmonics=8)
    assert amp[1] == pytest.approx(1.5, rel=1e-12) and ph[1] == pytest.approx(0.2, abs=1e-12)
    assert amp[4] == pytest.approx(0.4, rel=1e-12) and ph[4] == pytest.approx(-1.0, abs=1e-12)
    assert mean == pytest.approx(2.0)
    assert np.all(np.delete(amp, [1, 4]) < 1e-12)


def test_pulse_timing_to_speed_round_trip():
    """A wheel with 60 teeth (000's rig flywheel) on a shaft whose speed carries a 2nd order."""
    om, a2 = 80.0, 4.0
    t = np.linspace(0, 2.0, 200001)
    theta = om * t + a2 / (2 * om) * np.sin(2 * om * t)        # ω = om + a2·cos(2 om t)
    tp = pulse_times_from_angle(t, theta, teeth=60)
    t_mid, w, ang = pulse_speed(tp, teeth=60)
    sel = t_mid > 0.05
    amp, _, mean = least_squares_orders(t_mid[sel], w[sel], speed=0.0, orders=(2.0,), angle=ang[sel])
    # speeds from pulse intervals average over angle, not time: Ω + a²/(2Ω)
    assert mean == pytest.approx(om + a2 ** 2 / (2 * om), rel=1e-5)
    # averaging over a tooth (6°) attenuates order 2 by sinc(2·π/60) = 0.9982
    assert amp[0] == pytest.approx(a2 * np.sinc(2 / 60), rel=2e-3)
    with pytest.raises(MeasurementError) as e:
        pulse_speed([0.0, 0.1, 0.1, 0.2], teeth=60)
    assert e.value.row == 2


def test_run_up_in_angle_domain_within_one_percent():
    """A stiffly speed-controlled rotor run up at 14 rpm/s (003) carries a side inertia on a damped
    spring with a 2nd-order torque of known amplitude on it: the angle-domain run-up analysis
    recovers its 2nd-order speed amplitude 2Ω·A/|k + i·c·2Ω − J·(2Ω)²| within 1 %, and the stepped
    steady-state track agrees."""
    from dmflab.analyses.order_tracking import order_track
    from dmflab.models import ViscousDamper

    Jm, Js, k, c, A = 1.0, 0.02, 20.0, 0.2, 30.0
    m = Model(name="runup", inertias=(Inertia(name="drive", inertia=Jm), Inertia(name="side", inertia=Js)),
              elements=(Spring(name="k", a="drive", b="side", stiffness=k),
                        ViscousDamper(name="c", a="drive", b="side", damping=c)),
              torques=(OrderTorque(node="side", orders=(2.0,), amplitudes=(A,)),
                       SpeedControl(node="drive", kp=500.0, ki=5e4)))
    rpm = math.pi / 30

    def expected(w):
        return 2 * w * A / np.abs(k + 1j * c * 2 * w - Js * (2 * w) ** 2)

    tr = run_up(m, speed_start=1500 * rpm, speed_end=1800 * rpm, rate=14 * rpm, orders=(2.0,),
                signals=("side.speed",), window_revs=16)
    w = tr.speeds
    sel = (w > 1520 * rpm) & (w < 1780 * rpm)
    np.testing.assert_allclose(tr.amplitude("side.speed", 2.0)[sel], expected(w[sel]), rtol=1e-2)
    steps = order_track(m, speeds=np.array([1550.0, 1700.0]) * rpm, orders=(2.0,), signals=("side.speed",))
    assert np.all(steps.kinds == "periodic")
    np.testing.assert_allclose(steps.amplitude("side.speed", 2.0), expected(steps.speeds), rtol=2e-3)
