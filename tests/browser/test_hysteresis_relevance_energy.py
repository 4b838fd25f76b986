"""The Hysteresis view's relevant controls and its energy balance on request, in chromium against the real server.

* The rig prescribes the motion of its driven and held nodes (002 §4.1, 001 §III), so their inertias
  (J_pri, J_sec on arc-spring-5-mass) cannot change a loop: the server lists them in
  `unused_parameters`, the view marks them "not used" and sends no request when they move, and the
  server's loops are bit-identical (JSON equality of every number) with them moved — the energy
  balance included. The spring rate c_spring is the control: moving it must change the loop.
* The per-group energy balance costs one more integrated period per loop: the view asks for it
  (energy_balance true) only while its table is shown. Without it every loop still reports the drive
  work, as the trapezoid over the loop's samples, which must agree with the balance's drive work.
"""

from __future__ import annotations

import json
import urllib.request

import pytest
from browser_helpers import HYST_PLOT, js_errors, open_view, traces, wait_traces

pytestmark = [pytest.mark.browser, pytest.mark.timeout(240)]

IGNORED = "() => [...document.querySelectorAll('.model-panel .param.is-ignored')].map(r => r.dataset.param).sort()"
BODY = {"amplitudes_deg": [40], "frequency_Hz": 0.5, "pretwist_deg": 0, "speeds_rpm": [0, 2000], "samples": 360}


def _post(server, body):
    req = urllib.request.Request(
        server.url + "/api/hysteresis", data=json.dumps(body).encode(), headers={"Content-Type": "application/json"}
    )
    with urllib.request.urlopen(req, timeout=120) as r:
        return json.loads(r.read())


def _loops(server, parameters, **extra):
    return _post(server, {"model": {"preset": "arc-spring-5-mass", "parameters": parameters}, **BODY, **extra})


@pytest.mark.slow
def test_rig_inertias_are_not_used_and_identical_loops_prove_it(dash, server):
    sent = []
    dash.on(
        "request",
        lambda r: (
            sent.append(json.loads(r.post_data or "{}"))
            if r.url.endswith("/api/hysteresis") and r.method == "POST"
            else None
        ),
    )
    open_view(dash, "hysteresis", "preset=arc-spring-5-mass")
    wait_traces(dash, HYST_PLOT, 2, timeout=60_000)
    dash.wait_for_function("() => document.querySelector('.model-panel .param[data-param=\"J_pri\"].is-ignored')")
    marked = dash.evaluate(IGNORED)
    assert {"J_pri", "J_sec"} <= set(marked)
    assert not {"c_spring", "m_spring", "mu"} & set(marked)
    assert "J_pri" in dash.locator(".view-hysteresis .operating-point").inner_text()
    # the dashboard's default: no energy balance asked, its table hidden
    assert sent and sent[-1]["energy_balance"] is False
    assert dash.locator(".view-hysteresis .table-panel").nth(1).is_hidden()
    before = traces(dash, HYST_PLOT)
    n_sent = len(sent)
    for name, value in (("J_pri", "0.37"), ("J_sec", "0.15")):
        box = dash.locator(f'.model-panel .param[data-param="{name}"] input[type=number]')
        box.fill(value)
        box.press("Enter")
    dash.wait_for_timeout(400)  # past the debounce window
    assert len(sent) == n_sent, "moving a rig inertia sent a request"
    assert traces(dash, HYST_PLOT) == before

    # the server: the same loops, bit for bit, with the inertias moved (energy balance included) ...
    base = _loops(server, {})
    assert base["unused_parameters"] == ["J_pri", "J_sec"]
    moved = _loops(server, {"J_pri": 0.37, "J_sec": 0.15})
    assert moved == base
    # ... and different ones when a parameter the view uses moves
    control = _loops(server, {"c_spring": 640})
    assert control["loops"][0]["torque_Nm"] != base["loops"][0]["torque_Nm"]
    # without the balance: the same loops, the drive work from the loop's samples within 1 % of the
    # balance's (360 trapezoid panels across the friction's stick–slip corners)
    quick = _loops(server, {}, energy_balance=False)
    for q, b in zip(quick["loops"], base["loops"], strict=True):
        assert q["energy_balance"] is None and b["energy_balance"] is not None
        assert q["torque_Nm"] == b["torque_Nm"] and q["twist_deg"] == b["twist_deg"]
        assert q["drive_work_J"] == pytest.approx(b["energy_balance"]["drive_work_J"], rel=1e-2)
        assert abs(b["energy_balance"]["closure_error"]) < 5e-3
    assert js_errors(dash) == []


@pytest.mark.slow
def test_energy_table_asks_for_the_balance_when_shown(dash, server):
    sent = []
    dash.on(
        "request",
        lambda r: (
            sent.append(json.loads(r.post_data or "{}"))
            if r.url.endswith("/api/hysteresis") and r.method == "POST"
            else None
        ),
    )
    open_view(dash, "hysteresis", "preset=arc-spring-5-mass&speeds=0")
    wait_traces(dash, HYST_PLOT, 1, timeout=60_000)
    energy = dash.locator(".view-hysteresis .table-panel").nth(1)
    assert energy.is_hidden()
    dash.locator('.view-hysteresis .field[data-field="energy_balance"] input[type=checkbox]').check()
    dash.wait_for_function(
        "() => { const t = document.querySelectorAll('.view-hysteresis .table-panel')[1];"
        " return t && !t.hidden && t.querySelectorAll('tbody tr').length >= 1; }",
        timeout=60_000,
    )
    assert sent[-1]["energy_balance"] is True
    text = energy.inner_text()
    assert "friction" in text.lower()
    # the choice is part of the view's state: it survives a reload
    dash.reload()
    dash.wait_for_function(
        "() => { const t = document.querySelectorAll('.view-hysteresis .table-panel')[1];"
        " return t && !t.hidden && t.querySelectorAll('tbody tr').length >= 1; }",
        timeout=60_000,
    )
    assert js_errors(dash) == []
