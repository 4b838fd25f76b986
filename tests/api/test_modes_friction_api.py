"""Issue 15 item 6 over HTTP: POST /api/modes and /api/campbell name each frequency (modal |λ|/2π,
damped Im λ/2π, undamped from K, M), take the friction state stuck / sliding / equivalent with twist
amplitudes in degrees, and answer bad values with a 422 naming the field."""

from __future__ import annotations

import math

import numpy as np
import pytest

from dmflab.analyses.linear import campbell, linearize, modes
from dmflab.models.presets import get_preset

from .conftest import ARC, assert_problem

RPM = math.pi / 30


def test_modes_fields_and_the_arc_spring_dmf_mode(client):
    r = client.post("/api/modes", json={"model": ARC, "speed_rpm": 2000, "friction": "sliding"})
    assert r.status_code == 200, r.text
    out = r.json()
    ms = out["modes"]
    for m in ms:
        assert set(m) >= {"modal_frequency_Hz", "damped_frequency_Hz", "undamped_frequency_Hz", "damping_ratio"}
        assert "frequency_Hz" not in m
        # Im λ = |λ|·√(1 − ζ²)
        assert m["damped_frequency_Hz"] == pytest.approx(
            m["modal_frequency_Hz"] * math.sqrt(1 - m["damping_ratio"] ** 2), rel=1e-6
        )
    assert any(30 < m["modal_frequency_Hz"] < 35 for m in ms)  # the DMF mode, 32.9 Hz
    assert all("undamped_frequency_Hz" in u for u in out["undamped"])
    assert out["amplitudes_deg"] is None


def test_modes_equivalent_matches_the_core(client):
    body = {
        "model": ARC,
        "speed_rpm": 2000,
        "friction": "equivalent",
        "amplitude_deg": 20,
        "amplitudes_deg": {"seal": 5},
    }
    r = client.post("/api/modes", json=body)
    assert r.status_code == 200, r.text
    out = r.json()
    ref = modes(
        linearize(
            get_preset("arc-spring-5-mass").build().with_speed(2000 * RPM),
            friction="equivalent",
            amplitude=math.radians(20),
            amplitudes={"seal": math.radians(5)},
        ),
        f_max=300.0,
    )
    np.testing.assert_allclose([m["modal_frequency_Hz"] for m in out["modes"]], ref.modal_frequencies, rtol=1e-9)
    np.testing.assert_allclose([m["damped_frequency_Hz"] for m in out["modes"]], ref.damped_frequencies, rtol=1e-9)
    assert out["friction"] == "equivalent"
    assert out["amplitudes_deg"]["seal"] == pytest.approx(5) and out["amplitudes_deg"]["F1"] == pytest.approx(20)


@pytest.mark.parametrize(
    "extra, field",
    [
        ({"friction": "greasy"}, "body.friction"),
        ({"friction": "equivalent"}, "body.amplitude_deg"),
        ({"friction": "equivalent", "amplitude_deg": 0}, "body.amplitude_deg"),
        ({"friction": "equivalent", "amplitude_deg": -3}, "body.amplitude_deg"),
        ({"friction": "equivalent", "amplitude_deg": True}, "body.amplitude_deg"),
        ({"friction": "sliding", "amplitude_deg": 2}, "body.amplitude_deg"),
        ({"friction": "equivalent", "amplitudes_deg": {"F1": 0}}, "body.amplitudes_deg.F1"),
        ({"friction": "equivalent", "amplitudes_deg": {"F1": 2}}, "body.amplitude_deg"),  # F2 … seal have none
        ({"friction": "equivalent", "amplitude_deg": 2, "amplitudes_deg": {"S2": 2}}, "body.amplitudes_deg.S2"),
    ],
)
def test_bad_friction_options_are_422_naming_the_field(client, extra, field):
    assert_problem(client.post("/api/modes", json={"model": ARC, **extra}), 422, field)
    assert_problem(client.post("/api/campbell", json={"model": ARC, "speeds_rpm": [1000, 2000], **extra}), 422, field)


def test_campbell_fields_and_equivalent(client):
    speeds = [1000, 1500, 2000]
    r = client.post(
        "/api/campbell",
        json={"model": ARC, "speeds_rpm": speeds, "orders": [2], "friction": "equivalent", "amplitude_deg": 20},
    )
    assert r.status_code == 200, r.text
    out = r.json()
    ref = campbell(
        get_preset("arc-spring-5-mass").build(),
        np.array(speeds) * RPM,
        orders=(2.0,),
        friction="equivalent",
        amplitude=math.radians(20),
    )
    np.testing.assert_allclose(np.array(out["modal_frequencies_Hz"], float), ref.modal_frequencies, rtol=1e-9)
    np.testing.assert_allclose(np.array(out["damped_frequencies_Hz"], float), ref.damped_frequencies, rtol=1e-9)
    assert "frequencies_Hz" not in out and out["friction"] == "equivalent"
    for c in out["crossings"]:
        assert c["modal_frequency_Hz"] == pytest.approx(c["order"] * c["speed_rpm"] / 60, rel=1e-9)


# ------------------------------------------------------------------ amplitudes from the steady state

ARC_LOADED = {"preset": "arc-spring-5-mass", "parameters": {"T_2": 400.0, "T_mean": 50.0}}


def test_modes_steady_state_amplitudes_match_the_core(client):
    """amplitude_source='steady-state': the amplitudes per element and the modes are those of
    modes_at_steady_state; the steady state is reported per element in degrees."""
    from dmflab.analyses.linear import modes_at_steady_state

    body = {
        "model": ARC_LOADED,
        "speed_rpm": 1500,
        "friction": "equivalent",
        "amplitude_source": "steady-state",
        "f_max_Hz": 200,
    }
    r = client.post("/api/modes", json=body)
    assert r.status_code == 200, r.text
    out = r.json()
    ref = modes_at_steady_state(
        get_preset("arc-spring-5-mass").build({"T_2": 400.0, "T_mean": 50.0}).with_speed(1500 * RPM), f_max=200.0
    )
    np.testing.assert_allclose([m["modal_frequency_Hz"] for m in out["modes"]], ref.modal_frequencies, rtol=1e-6)
    for name, a in ref.amplitudes.items():
        assert out["amplitudes_deg"][name] == pytest.approx(math.degrees(a), rel=1e-9)
    ss = out["steady_state"]
    assert ss["kind"] == "periodic" and ss["measure"] == "half-range"
    assert ss["elements"]["F1"]["stuck"] and ss["elements"]["F4"]["amplitude_deg"] != pytest.approx(
        ss["elements"]["F2"]["amplitude_deg"], rel=0.1
    )


@pytest.mark.parametrize(
    "extra, field",
    [
        ({"friction": "sliding", "amplitude_source": "steady-state"}, "body.amplitude_source"),
        ({"friction": "equivalent", "amplitude_source": "steady-state", "amplitude_deg": 2}, "body.amplitude_deg"),
        (
            {"friction": "equivalent", "amplitude_source": "steady-state", "amplitudes_deg": {"F1": 2}},
            "body.amplitudes_deg",
        ),
        (
            {"friction": "equivalent", "amplitude_deg": 2, "amplitude_measure": "first-harmonic"},
            "body.amplitude_measure",
        ),
        ({"friction": "equivalent", "amplitude_source": "measured"}, "body.amplitude_source"),
        (
            {"friction": "equivalent", "amplitude_source": "steady-state", "amplitude_measure": "rms"},
            "body.amplitude_measure",
        ),
        ({"friction": "equivalent", "amplitude_source": "steady-state", "speed_rpm": 0}, "body.speed_rpm"),
    ],
)
def test_bad_steady_state_combinations_are_422_naming_the_field(client, extra, field):
    r = client.post("/api/modes", json={"model": ARC, **extra})
    assert_problem(r, 422, field=field)


def test_campbell_steady_state_at_a_few_speeds(client):
    body = {
        "model": ARC_LOADED,
        "speeds_rpm": [1000, 1250, 1500],
        "orders": [2.0],
        "friction": "equivalent",
        "amplitude_source": "steady-state",
        "steady_state_speeds": 2,
        "f_max_Hz": 150,
    }
    r = client.post("/api/campbell", json=body)
    assert r.status_code == 200, r.text
    out = r.json()
    assert [s["speed_rpm"] for s in out["steady_states"]] == pytest.approx([1000, 1500])
    ref = campbell(
        get_preset("arc-spring-5-mass").build({"T_2": 400.0, "T_mean": 50.0}),
        np.array([1000, 1250, 1500]) * RPM,
        orders=(2.0,),
        friction="equivalent",
        amplitude_source="steady-state",
        steady_state_speeds=2,
        f_max=150.0,
    )
    got = np.array([[np.nan if v is None else v for v in row] for row in out["modal_frequencies_Hz"]])
    np.testing.assert_allclose(got, ref.modal_frequencies, rtol=1e-6)
    bad = dict(body, amplitude_source="given", amplitude_deg=2)
    assert_problem(client.post("/api/campbell", json=bad), 422, field="body.steady_state_speeds")
    assert_problem(
        client.post("/api/campbell", json=dict(body, steady_state_speeds=5)), 422, field="body.steady_state_speeds"
    )
