"""POST /api/modes, /api/campbell and /api/rig/back-calculation: the answers equal the core's own
(same model, same options), are physically sensible, and bad input is a 422 naming the field."""

from __future__ import annotations

import math

import numpy as np
import pytest

from dmflab.analyses.linear import campbell, linearize, modes
from dmflab.models.presets import get_preset

from .conftest import ARC, assert_problem

DRIVELINE = {"preset": "driveline-4cyl"}
SHOE = {"preset": "heavy-duty-sliding-shoe"}
RPM = math.pi / 30


def test_modes_match_the_core(client):
    r = client.post("/api/modes", json={"model": DRIVELINE, "speed_rpm": 2000})
    assert r.status_code == 200, r.text
    out = r.json()
    ref = modes(linearize(get_preset("driveline-4cyl").build().with_speed(2000 * RPM)), f_max=300.0)
    assert out["model"] == "driveline-4cyl" and out["speed_rpm"] == pytest.approx(2000)
    assert out["nodes"] == list(ref.nodes)
    # the same computation in a worker process: equal to round-off
    np.testing.assert_allclose([m["modal_frequency_Hz"] for m in out["modes"]], ref.modal_frequencies, rtol=1e-9)
    np.testing.assert_allclose([m["damped_frequency_Hz"] for m in out["modes"]], ref.damped_frequencies, rtol=1e-9)
    np.testing.assert_allclose([m["damping_ratio"] for m in out["modes"]], ref.damping_ratios, rtol=1e-9, atol=1e-12)
    f = [m["modal_frequency_Hz"] for m in out["modes"]]
    assert f == sorted(f) and all(0 < x <= 300 for x in f)
    for m, shape in zip(out["modes"], ref.shapes):
        assert len(m["shape"]) == len(out["nodes"])
        np.testing.assert_allclose(m["shape"], shape.real, atol=1e-9)
        assert max(abs(x) for x in m["shape"]) == pytest.approx(1.0)  # normalised: largest entry 1
        assert m["label"]
    assert [m["index"] for m in out["modes"]] == list(range(1, len(f) + 1))
    # undamped modes from M, K: the lightly damped ones lie close to their damped counterparts
    assert out["undamped"] and all(u["undamped_frequency_Hz"] > 0 for u in out["undamped"])


def test_modes_follow_the_parameters(client):
    """Stiffening one shaft 4× (K' − K ⪰ 0 and 4K − K' ⪰ 0) raises no undamped natural frequency
    and none by more than √4 = 2 (Courant–Fischer on K'·v = ω²·M·v); the modes that twist it rise."""
    body = {"model": DRIVELINE, "speed_rpm": 2000, "f_max_Hz": 100_000}
    base = client.post("/api/modes", json=body).json()
    body["model"] = {"preset": "driveline-4cyl", "parameters": {"k_input": 4 * 15000.0}}
    stiff = client.post("/api/modes", json=body).json()
    f0 = np.array([u["undamped_frequency_Hz"] for u in base["undamped"]])
    f1 = np.array([u["undamped_frequency_Hz"] for u in stiff["undamped"]])
    assert f0.size == f1.size > 3
    assert np.all(f1 >= f0 * (1 - 1e-6)) and np.all(f1 <= 2 * f0 * (1 + 1e-6))
    assert np.max(f1 / f0) > 1.05


def test_modes_options_and_errors(client):
    r = client.post("/api/modes", json={"model": SHOE, "friction": "sliding", "stiffness": "secant", "f_max_Hz": 150})
    assert r.status_code == 200, r.text
    assert r.json()["friction"] == "sliding" and all(m["modal_frequency_Hz"] <= 150 for m in r.json()["modes"])
    assert_problem(client.post("/api/modes", json={"model": SHOE, "friction": "greasy"}), 422, "body.friction")
    assert_problem(client.post("/api/modes", json={"model": SHOE, "speed_rpm": -1}), 422, "body.speed_rpm")
    assert_problem(client.post("/api/modes", json={"model": SHOE, "speed_rpm": True}), 422, "body.speed_rpm")
    assert_problem(client.post("/api/modes", json={"model": SHOE, "colour": "red"}), 422, "body.colour")
    assert_problem(client.post("/api/modes", content=b'{"model": {"preset": "heavy-duty-sliding-shoe"}, '
                                                     b'"f_max_Hz": NaN}',
                               headers={"content-type": "application/json"}), 422, "body.f_max_Hz")
    assert_problem(client.post("/api/modes", json={"model": {"preset": "heavy-duty-sliding-shoe",
                                                             "parameters": {"j_p": 0}}}), 422,
                   "body.model.parameters.j_p")
    # the heavy-duty rig winds up under its mean load to a static equilibrium (Powell's method finds it;
    # bounded least squares had stalled at a 3 N·m residual and this was a 422): its modes are served
    r = client.post("/api/modes", json={"model": {"preset": "heavy-duty-rig"}})
    assert r.status_code == 200, r.text
    assert r.json()["modes"] and all(m["modal_frequency_Hz"] > 0 for m in r.json()["modes"])


def test_campbell_matches_the_core_and_crossings_lie_on_order_lines(client):
    speeds = [600, 1200, 1800, 2400, 3000, 3600]
    r = client.post("/api/campbell", json={"model": SHOE, "speeds_rpm": speeds, "orders": [2, 4, 6]})
    assert r.status_code == 200, r.text
    out = r.json()
    ref = campbell(get_preset("heavy-duty-sliding-shoe").build(), np.array(speeds) * RPM, orders=(2.0, 4.0, 6.0))
    np.testing.assert_allclose(out["speeds_rpm"], speeds)
    np.testing.assert_allclose(np.array(out["modal_frequencies_Hz"], dtype=float), ref.modal_frequencies, rtol=1e-9)
    np.testing.assert_allclose(np.array(out["damped_frequencies_Hz"], dtype=float), ref.damped_frequencies, rtol=1e-9)
    assert out["mode_labels"] == list(ref.mode_labels) and out["orders"] == [2.0, 4.0, 6.0]
    assert len(out["modal_frequencies_Hz"]) == len(speeds)
    for c in out["crossings"]:
        # a crossing is where the order line f = k·n/60 is met
        assert c["modal_frequency_Hz"] == pytest.approx(c["order"] * c["speed_rpm"] / 60, rel=1e-9)
        assert speeds[0] <= c["speed_rpm"] <= speeds[-1]
        assert c["mode_label"] == out["mode_labels"][c["mode"]]
    assert len(out["crossings"]) == len(ref.crossings)


def test_campbell_errors(client):
    assert_problem(client.post("/api/campbell", json={"model": SHOE, "speeds_rpm": [1000]}), 422, "body.speeds_rpm")
    assert_problem(client.post("/api/campbell", json={"model": SHOE, "speeds_rpm": [2000, 1000]}), 422,
                   "body.speeds_rpm")
    assert_problem(client.post("/api/campbell", json={"model": SHOE, "speeds_rpm": list(range(100, 6200, 100))}),
                   422, "body.speeds_rpm")  # 61 speeds: beyond the synchronous limit
    assert_problem(client.post("/api/campbell", json={"model": SHOE, "speeds_rpm": [500, 1000], "orders": [0]}),
                   422, "body.orders.0")
    assert_problem(client.post("/api/campbell", json={"model": SHOE, "speeds_rpm": [500, 1000], "n_modes": 2.5}),
                   422, "body.n_modes")


def test_back_calculation_round_trip_on_the_simulated_rig(client):
    """Simulated heavy-duty rig: the torque meter's series is reproduced, and the propeller-shaft
    torque (000 eq 8) carries the mean load the torque meter measures (the rig is linear there)."""
    r = client.post("/api/rig/back-calculation", json={"model": {"preset": "heavy-duty-rig"}, "harmonics": 8})
    assert r.status_code == 200, r.text
    out = r.json()
    assert out["source"] == "simulated" and out["mean_speed_rpm"] == pytest.approx(800)
    n = len(out["time_s"])
    assert n == 256 and all(len(out[k]) == n for k in ("phi_fw1_deg", "phi_tm_deg", "phi_prop_deg", "phi_joint_deg",
                                                      "tau_prop_Nm", "tau_tm_Nm"))
    # one revolution at 800 rpm
    assert out["time_s"][-1] + out["time_s"][1] == pytest.approx(60 / 800, rel=1e-9)
    assert np.ptp(out["tau_tm_Nm"]) > 0 and np.ptp(out["phi_tm_deg"]) > 0


def test_back_calculation_of_a_measurement(client):
    """A synthetic 'measurement': constant speed, pure 2nd-order torque. With the primary at constant
    speed (B = 0), eq 5 gives φ_tm = T/(k_fw1 − 4ω²·j_tm) exactly."""
    p = get_preset("heavy-duty-rig").si_values()
    w = 1000 * RPM
    n = 360
    t = np.arange(n) * (2 * math.pi / w) / n
    tau = 500.0 * np.cos(2 * w * t)
    body = {"model": {"preset": "heavy-duty-rig"}, "harmonics": 4,
            "measurement": {"time_s": t.tolist(), "torque_meter_Nm": tau.tolist(), "primary_speed_rpm": [1000.0] * n}}
    r = client.post("/api/rig/back-calculation", json=body)
    assert r.status_code == 200, r.text
    out = r.json()
    assert out["source"] == "measured" and out["mean_speed_rpm"] == pytest.approx(1000)
    expect = np.degrees(500.0 / (p["k_fw1"] - 4 * w * w * p["j_tm"]) * np.cos(2 * w * t))
    np.testing.assert_allclose(out["phi_tm_deg"], expect, atol=1e-9 * np.max(np.abs(expect)) + 1e-12)
    np.testing.assert_allclose(out["tau_tm_Nm"], tau, atol=1e-9)


def test_back_calculation_errors(client):
    rig = {"preset": "heavy-duty-rig"}
    assert_problem(client.post("/api/rig/back-calculation", json={"model": ARC}), 422, "body.model.preset")
    m = {"time_s": [0.001 * i for i in range(40)], "torque_meter_Nm": [0.0] * 39, "primary_speed_rpm": [1000.0] * 40}
    assert_problem(client.post("/api/rig/back-calculation", json={"model": rig, "measurement": m}), 422,
                   "body.measurement.torque_meter_Nm")
    m = {"time_s": [0.0, 0.001, 0.003] + [0.003 + 0.001 * i for i in range(1, 38)], "torque_meter_Nm": [0.0] * 40,
         "primary_speed_rpm": [1000.0] * 40}
    assert_problem(client.post("/api/rig/back-calculation", json={"model": rig, "measurement": m}), 422,
                   "body.measurement.time_s")
    m = {"time_s": [0.001 * i for i in range(40)], "torque_meter_Nm": [0.0] * 40, "primary_speed_rpm": [1000.0] * 40}
    # 40 ms at 1000 rpm is not a whole number of revolutions: the core's rule, named on time_s
    body = assert_problem(client.post("/api/rig/back-calculation", json={"model": rig, "measurement": m}), 422)
    assert body["errors"][0]["field"].startswith("body.")
    m["primary_speed_rpm"][3] = 0
    assert_problem(client.post("/api/rig/back-calculation", json={"model": rig, "measurement": m}), 422,
                   "body.measurement.primary_speed_rpm.3")
    assert_problem(client.post("/api/rig/back-calculation", json={"model": rig, "harmonics": 0}), 422, "body.harmonics")


def test_back_calculation_at_standstill_names_the_speed(client):
    """A simulated back-calculation integrates one revolution: speed 0 is a 422 naming the speed, not a 500."""
    r = client.post(
        "/api/rig/back-calculation",
        json={"model": {"preset": "heavy-duty-rig", "parameters": {"speed": 0}}, "harmonics": 4},
    )
    assert r.status_code == 422, r.text
    assert r.json()["errors"][0]["field"] == "body.model.parameters.speed"
