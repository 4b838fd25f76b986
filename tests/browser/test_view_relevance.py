"""Parameters a view marks as not used, checked against the server, and a job followed across a reload.

For the job views (Torque observer, Engine start / stop, Parameter study) the test reads the names the
model panel dims for the open view, then asks the server for the same analysis twice — every marked
parameter at its preset value, and every marked parameter moved inside its range — and requires the two
results to be identical bit for bit (JSON equality of every number). A parameter the view does not mark
is moved as a control: the result must change, so the comparison can fail. The Time simulation marks
nothing and says it uses the panel's speed.

A reload during a running observer job: the page follows the same job by itself (no new submission,
no Run pressed) and draws its result.
"""

from __future__ import annotations

import json
import pathlib
import time
import urllib.request

import pytest
from browser_helpers import js_errors, open_view, wait_job

SHOTS = pathlib.Path(__file__).resolve().parents[2] / "docs" / "screenshots"

pytestmark = [pytest.mark.browser, pytest.mark.timeout(300)]

IGNORED = "() => [...document.querySelectorAll('.model-panel .param.is-ignored')].map(r => r.dataset.param).sort()"


def _post(server, path, body):
    req = urllib.request.Request(
        server.url + path, data=json.dumps(body).encode(), headers={"Content-Type": "application/json"}
    )
    with urllib.request.urlopen(req, timeout=60) as r:
        return json.loads(r.read())


def _result(server, job_id, timeout=120.0):
    """The result of a job once it has finished (the job API the views use)."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        st = json.loads(server.get(f"/api/jobs/{job_id}"))
        if st["status"] in ("succeeded", "failed", "cancelled"):
            assert st["status"] == "succeeded", st
            return json.loads(server.get(f"/api/jobs/{job_id}/result"))
        time.sleep(0.1)
    raise AssertionError(f"job {job_id} did not finish in {timeout} s")


def _strip_timing(res):
    """A result without its wall-clock times (the only part of a rerun that may differ)."""
    if isinstance(res, dict):
        return {k: _strip_timing(v) for k, v in res.items() if "wall" not in k}
    if isinstance(res, list):
        return [_strip_timing(v) for v in res]
    return res


def _params(server, preset):
    listed = json.loads(server.get("/api/presets"))
    presets = listed if isinstance(listed, list) else listed["presets"]
    return {p["name"]: p for p in next(p for p in presets if p["name"] == preset)["parameters"]}


def _moved(meta, names):
    """Each named parameter moved to a value inside its plausible range, away from the preset's."""
    out = {}
    for n in names:
        p = meta[n]
        lo, hi, v = p["low"], p["high"], p["value"]
        x = lo + 0.63 * (hi - lo)
        if abs(x - v) < 1e-9 * max(1.0, abs(v)):
            x = lo + 0.29 * (hi - lo)
        out[n] = round(x, 6) if abs(x) >= 1e-3 else x
    return out


def _marked(dash):
    dash.wait_for_function("() => document.querySelectorAll('.model-panel .param').length > 0")
    return dash.evaluate(IGNORED)


@pytest.mark.slow
def test_job_views_mark_only_what_their_result_does_not_depend_on(dash, server):
    # Torque observer: the launch replaces the model's torques and speed (analyses/observer.py launch_demo)
    open_view(dash, "observer", "preset=arc-spring-5-mass")
    marked = _marked(dash)
    assert marked == sorted(["T_2", "T_mean", "kp_load", "ki_load", "speed"])
    assert "not used" in dash.locator(".view-observer .operating-point").inner_text()
    sent = []
    dash.on("request", lambda r: sent.append(r.url) if "/api/jobs" in r.url and r.method == "POST" else None)
    box = dash.locator('.model-panel .param[data-param="T_mean"] input[type=number]')
    box.fill("180")
    box.press("Enter")
    dash.wait_for_timeout(300)
    assert sent == []
    arc = _params(server, "arc-spring-5-mass")
    drv = _params(server, "driveline-4cyl")
    cases = []  # (what, kind, bodies [preset values, marked moved, control moved or None])

    def case(what, kind, preset, meta, marked, control, body):
        ps = [{}, _moved(meta, marked)] + ([control] if control else [])
        cases.append((what, kind, [{"model": {"preset": preset, "parameters": p}, **body} for p in ps]))

    obs = {"from_rpm": 900, "to_rpm": 1500, "duration_s": 0.6, "engine_torque_Nm": 150, "max_samples": 300}
    case("observer", "observer", "arc-spring-5-mass", arc, marked, {"c_spring": 700}, obs)

    # Engine start on driveline-4cyl: from rest, gearbox in neutral (analyses/engine_start.py start_model)
    open_view(dash, "start", "preset=driveline-4cyl")
    marked = _marked(dash)
    assert {"speed", "throttle", "k_mesh", "J_rig", "imep_factor_2"} <= set(marked)
    assert not {"k1_arc", "J_primary", "k_clutch", "full_load_imep", "engine_friction"} & set(marked)
    SHOTS.mkdir(parents=True, exist_ok=True)
    # the panel's dimmed rows and the view's operating point
    dash.screenshot(
        path=str(SHOTS / "unused-parameters-engine-start.png"), clip={"x": 0, "y": 0, "width": 1366, "height": 380}
    )
    start = {"case": "start", "duration_s": 0.3, "output_step_s": 2e-3}
    case("engine start, driveline-4cyl", "engine-start", "driveline-4cyl", drv, marked, {"k_clutch": 8000}, start)
    # and on arc-spring-5-mass (its excitation group)
    open_view(dash, "start", "preset=arc-spring-5-mass")
    marked = _marked(dash)
    assert marked == sorted(["T_2", "T_mean", "kp_load", "ki_load", "speed"])
    case("engine start, arc-spring-5-mass", "engine-start", "arc-spring-5-mass", arc, marked, None, start)

    # Parameter study, a grid over c_spring at 2000 rpm: the factor and the speed come from the view
    open_view(dash, "study", "preset=arc-spring-5-mass&design=grid&params=c_spring&levels=c_spring=400:650&speed=2000")
    dash.wait_for_function("() => document.querySelector('.model-panel .param[data-param=\"c_spring\"].is-ignored')")
    marked = _marked(dash)
    assert marked == ["c_spring", "speed"]
    assert "set by the design" in dash.locator(".view-study .operating-point").inner_text()
    grid = {
        "design": "grid",
        "factors": [{"name": "c_spring", "values": [400, 650]}],
        "response": {"analysis": "modes", "n_modes": 3, "f_max_Hz": 150, "speed_rpm": 2000},
    }
    case("grid study", "parameter-study", "arc-spring-5-mass", arc, marked, {"J_sec": 0.02}, grid)
    # one at a time: its nominal run is the model's value, so the factor is not marked
    open_view(dash, "study", "preset=arc-spring-5-mass&design=one-at-a-time&params=c_spring&levels=c_spring=400:650")
    dash.wait_for_function(
        "() => document.querySelector('.view-study .operating-point').textContent.includes('every parameter')"
    )
    assert _marked(dash) == []
    # 003 Table 2 on driveline-4cyl: the design sets speed, throttle, stiff_scale and the factors'
    # parameters; the frequencies of the 8 runs are the same whatever the panel says for them
    open_view(dash, "study", "preset=driveline-4cyl&design=table-2")
    dash.wait_for_function("() => document.querySelector('.model-panel .param[data-param=\"k_input\"].is-ignored')")
    marked = _marked(dash)
    assert set(marked) == {
        "speed",
        "throttle",
        "stiff_scale",
        "k1_arc",
        "k2_arc",
        "k_input",
        "k_ds_left",
        "k_ds_right",
        "J_rig",
    }
    t2 = {"design": "table-2", "static_load_Nm": 100, "response": {"analysis": "modes", "n_modes": 4, "f_max_Hz": 150}}
    case("003 Table 2", "parameter-study", "driveline-4cyl", drv, marked, {"J_secondary": 0.09}, t2)

    # each case's runs side by side (the server's workers run them together; it queues a few per user)
    for what, kind, bodies in cases:
        res = [_result(server, i) for i in [_post(server, f"/api/jobs/{kind}", b)["id"] for b in bodies]]
        if kind == "parameter-study":
            # a study's `overrides` echoes the model's values per run; the responses and effects are the result
            res = [{k: r.get(k) for k in ("responses", "main_effects", "response_names")} for r in res]
        assert _strip_timing(res[1]) == _strip_timing(res[0]), f"{what}: a marked parameter changed the result"
        if len(res) > 2:
            assert _strip_timing(res[2]) != _strip_timing(res[0]), f"{what}: the control did not change the result"

    # Time simulation: the model as the panel sets it — nothing marked, the panel's speed named
    open_view(dash, "time", "preset=arc-spring-5-mass&p.speed=1250")
    assert _marked(dash) == []
    dash.wait_for_function(
        "() => document.querySelector('.view-time .operating-point').textContent.includes('1250 rpm')"
    )
    assert js_errors(dash) == []


@pytest.mark.slow
def test_a_running_job_is_followed_again_after_a_reload(dash, server):
    open_view(dash, "observer", "preset=arc-spring-5-mass&from=900&to=3000&duration=8")
    dash.evaluate("() => localStorage.removeItem('dmflab.jobs.inflight.v1')")
    dash.locator(".view-observer .btn-primary", has_text="Run observer").click()
    dash.wait_for_function(
        "() => { const j = document.querySelector('.view-observer .job'); return j && j.dataset.jobId && j.dataset.status === 'running'; }",
        timeout=60_000,
    )
    job_id = dash.locator(".view-observer .job").get_attribute("data-job-id")
    posts = []
    dash.on("request", lambda r: posts.append(r.url) if "/api/jobs/observer" in r.url and r.method == "POST" else None)
    dash.reload()
    dash.wait_for_function("() => window.__dmf && window.__dmf.marks && window.__dmf.marks.ready")
    # no click: the view finds its job still running and follows it, progress first
    dash.wait_for_function(
        f"() => {{ const j = document.querySelector('.view-observer .job'); return j && !j.hidden && j.dataset.jobId === '{job_id}'; }}",
        timeout=30_000,
    )
    wait_job(dash, ".view-observer .job", timeout=120_000)
    dash.wait_for_function("() => (document.querySelector('.view-observer .plot-panel .plot').data || []).length >= 2")
    assert posts == [], "the reload submitted the observer again instead of following the running job"
    assert "RMS error" in dash.locator(".view-observer .stats").first.inner_text()
    assert js_errors(dash) == []
