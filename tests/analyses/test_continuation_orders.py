"""Speed continuation of an order-excited model equals the frequency continuation of its time-harmonic twin.

A base-excited Duffing rotor (J 0.01 kg·m², cubic spring k1 400 N·m/rad, k3 4e5 N·m/rad³, damper 0.1
N·m·s/rad to a driving inertia) whose drive follows φ_d = A·cos(2·θ_ref) (order 2, rotating at Ω) obeys,
in the twist δ = φ − φ_d, exactly the equation of the same rotor driven by φ_d = A·sin(2π·f·t) at
f = 2·Ω/2π: the branches in speed and in frequency must coincide (folds to rounding), and the speed at
each point is 60·f/2 rpm."""

import numpy as np
import pytest

from dmflab.analyses.frequency_response import frequency_response
from dmflab.models import Harmonic, Inertia, Model, OrderMotion, PolynomialSpring, PrescribedMotion, ViscousDamper

A = 1.25e-3   # drive amplitude [rad]


def _model(component, speed):
    return Model(name="base-duffing",
                 inertias=(Inertia(name="drive", inertia=1.0), Inertia(name="rotor", inertia=0.01)),
                 elements=(PolynomialSpring(name="spring", a="rotor", b="drive", k1=400.0, k3=4e5),
                           ViscousDamper(name="damper", a="rotor", b="drive", damping=0.1)),
                 motions=(PrescribedMotion(node="drive", components=(component,)),), speed=speed, root="drive")


@pytest.fixture(scope="module")
def pair():
    by_speed = frequency_response(_model(OrderMotion(order=2.0, amplitude=A), 100.0), signal="spring.twist",
                                  from_hz=25, to_hz=45, n_harmonics=3)
    by_freq = frequency_response(_model(Harmonic(amplitude=A, frequency=30.0), 0.0), signal="spring.twist",
                                 from_hz=25, to_hz=45, n_harmonics=3)
    return by_speed, by_freq


def test_speed_continuation_is_the_frequency_continuation(pair):
    by_speed, by_freq = pair
    assert by_speed.parameter == "speed" and by_speed.unit == "rpm"
    assert by_freq.parameter == "frequency" and by_freq.unit == "Hz"
    b = by_speed.branches[0]
    assert np.allclose(b.values, 60 * b.frequency_Hz / 2)
    assert b.frequency_Hz[0] == pytest.approx(25.0) and b.frequency_Hz[-1] == pytest.approx(45.0)
    assert len(by_speed.folds) == len(by_freq.folds) == 2
    for fs, ff in zip(by_speed.folds, by_freq.folds):
        assert fs.frequency_Hz == pytest.approx(ff.frequency_Hz, rel=1e-9)
        assert fs.amplitude == pytest.approx(ff.amplitude, rel=1e-7)
        assert fs.value == pytest.approx(60 * ff.frequency_Hz / 2, rel=1e-9)
    assert np.array_equal(b.stable, by_freq.branches[0].stable)
