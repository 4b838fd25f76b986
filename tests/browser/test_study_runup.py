"""The orders view's simulated run-up (job kind `run-up`, angle domain) overlaid on the stepped-speed
tracks, and the parameter-study view (job kind `parameter-study`: 003 Table 2, a two-level factorial
over chosen parameters, cancel of a long grid). Small studies and fast ramps: the CI machine has 2 cores.
Screenshots land in artifacts/screenshots/."""

from __future__ import annotations

import json

import numpy as np
import pytest

from browser_helpers import (js_errors, layout, open_view, revision, set_field, traces, wait_job, wait_revision,
                             wait_traces)

pytestmark = [pytest.mark.browser, pytest.mark.timeout(300)]

TRACKS_PLOT = ".view-orders .plot-grid > .plot-panel .plot"
RUNS_PLOT = ".view-study .plot-study-runs .plot"
EFFECTS_PLOT = ".view-study .plot-study-effects .plot"


def test_run_up_overlaid_on_stepped_tracks(dash, server, screenshots):
    open_view(dash, "orders")
    for field, value in (("nmin", "1000"), ("nmax", "2000"), ("speeds_rpm", "3"), ("orders", "2")):
        set_field(dash, "orders", field, value)
    dash.locator(".view-orders .btn-primary", has_text="Run order track").click()
    wait_job(dash, ".view-orders .job:not(.job-run-up)")
    wait_traces(dash, TRACKS_PLOT, 1)
    rev = revision(dash, TRACKS_PLOT)
    # a fast ramp (2 s simulated) keeps the test short; 003's 14 rpm/s is the default
    for field, value in (("from_rpm", "1000"), ("to_rpm", "2000"), ("rate_rpm_per_s", "500")):
        set_field(dash, "orders", field, value)
    dash.locator(".view-orders .btn-primary", has_text="Run run-up").click()
    wait_job(dash, ".view-orders .job-run-up")
    assert dash.locator(".view-orders .job-run-up .progress-bar").get_attribute("aria-valuenow") == "100"
    wait_revision(dash, TRACKS_PLOT, rev)
    tr = {t["name"]: t for t in traces(dash, TRACKS_PLOT)}
    assert list(tr) == ["secondary speed · order 2", "secondary speed · order 2 · run-up"]
    stepped, run_up = tr["secondary speed · order 2"], tr["secondary speed · order 2 · run-up"]
    assert stepped["x"] == pytest.approx([1000, 1500, 2000])
    assert len(run_up["x"]) > 5 and 1000 <= min(run_up["x"]) and max(run_up["x"]) <= 2000
    # what is drawn is the run-up job's result, in rpm like the stepped track
    job_id = dash.locator(".view-orders .job-run-up").get_attribute("data-job-id")
    res = json.loads(server.get(f"/api/jobs/{job_id}/result"))
    assert res["method"].startswith("run-up") and run_up["x"] == pytest.approx(res["speeds_rpm"])
    # a slow ramp above the resonance follows the steady states (within the windows' averaging)
    at_1500 = np.interp(1500, run_up["x"], run_up["y"])
    assert at_1500 == pytest.approx(stepped["y"][1], rel=0.3)
    lines = dash.evaluate("(s) => document.querySelector(s).data.map(t => t.line)", TRACKS_PLOT)
    assert lines[0]["color"] == lines[1]["color"] and lines[1]["dash"] == "dot"
    dash.wait_for_function("() => location.hash.includes('upRate=500')")  # URL writes are debounced
    dash.screenshot(path=str(screenshots / "orders-run-up-overlay.png"))
    # another model: the tracks drawn are said to be outdated
    assert dash.locator(".view-orders .tracks-outdated").is_hidden()
    dash.locator('.model-panel .param[data-param="c_spring"] input[type=range]').focus()
    dash.keyboard.press("ArrowRight")
    dash.locator(".view-orders .tracks-outdated").wait_for(state="visible", timeout=10_000)
    assert js_errors(dash) == []


def test_run_up_too_slow_is_refused_at_the_ramp_field(dash):
    open_view(dash, "orders")
    set_field(dash, "orders", "rate_rpm_per_s", "2")
    dash.locator(".view-orders .btn-primary", has_text="Run run-up").click()
    err = dash.locator('.view-orders .field[data-field="rate_rpm_per_s"] .field-error')
    err.wait_for(state="visible", timeout=10_000)
    assert "600 s" in err.inner_text()
    assert dash.locator(".view-orders .job-run-up").is_hidden()


def test_parameter_study_table_2(dash, server, screenshots):
    open_view(dash, "study", "preset=driveline-4cyl")
    wait_traces(dash, EFFECTS_PLOT, 0)
    rev = revision(dash, EFFECTS_PLOT)
    assert "8 runs" in dash.locator(".view-study .run-count").inner_text()
    dash.locator(".view-study .btn-primary", has_text="Run study").click()
    wait_job(dash, ".view-study .job")
    wait_revision(dash, EFFECTS_PLOT, rev)
    job_id = dash.locator(".view-study .job").get_attribute("data-job-id")
    res = json.loads(server.get(f"/api/jobs/{job_id}/result"))
    assert res["design"]["kind"] == "2^(4-1)"
    bars = traces(dash, EFFECTS_PLOT)
    assert len(bars) == len(res["response_names"]) >= 4
    assert bars[0]["x"] == ["arc_spring_stiffness", "input_shaft_stiffness", "driveshaft_stiffness", "rig_inertia"]
    for j, b in enumerate(bars):
        assert b["y"] == pytest.approx([res["main_effects"][f][j] for f in b["x"]])
    runs = traces(dash, RUNS_PLOT)
    assert len(runs) == len(res["response_names"]) and runs[0]["x"] == [str(i) for i in range(1, 9)]
    assert "[Hz]" in layout(dash, RUNS_PLOT)["yaxis"]["title"]["text"]
    assert dash.locator(".view-study .data-table tbody tr").count() == 8
    with dash.expect_download() as dl:
        dash.locator(".view-study .plot-study-effects button", has_text="CSV").click()
    assert "arc_spring_stiffness" in open(dl.value.path(), encoding="utf-8").read()
    dash.screenshot(path=str(screenshots / "study-table-2.png"))
    assert js_errors(dash) == []


def test_parameter_study_factorial_over_chosen_parameters(dash, server, screenshots):
    open_view(dash, "study", "preset=heavy-duty-sliding-shoe&design=fractional-factorial")
    for p in ("k_2a", "k_3a"):
        dash.locator(f'.view-study input[data-param="{p}"]').check()
    set_field(dash, "study", "factor-k_2a", "15000, 30000")
    assert "4 runs" in dash.locator(".view-study .run-count").inner_text()
    rev = revision(dash, EFFECTS_PLOT)
    dash.locator(".view-study .btn-primary", has_text="Run study").click()
    wait_job(dash, ".view-study .job")
    wait_revision(dash, EFFECTS_PLOT, rev)
    bars = traces(dash, EFFECTS_PLOT)
    assert bars[0]["x"] == ["k_2a", "k_3a"]
    # the server's main effects of the design it ran: a stiffer spring stage raises the modes
    job_id = dash.locator(".view-study .job").get_attribute("data-job-id")
    res = json.loads(server.get(f"/api/jobs/{job_id}/result"))
    assert res["design"]["levels"]["k_2a"] == [15000, 30000] and len(res["design"]["runs"]) == 4
    assert [b["y"][0] for b in bars] == pytest.approx(res["main_effects"]["k_2a"][:len(bars)])
    assert bars[0]["y"][0] > 0
    dash.wait_for_function("() => decodeURIComponent(location.hash).includes('k_2a=15000:30000')")
    dash.screenshot(path=str(screenshots / "study-factorial.png"))
    assert js_errors(dash) == []


def test_parameter_study_cancel(dash, server):
    """A 256-run grid of rig loops: cancelled while it runs, the job stops and the view says so."""
    open_view(dash, "study", "preset=arc-spring-5-mass&design=grid&response=hysteresis")
    for p in ("c_spring", "J_sec"):
        dash.locator(f'.view-study input[data-param="{p}"]').check()
    set_field(dash, "study", "factor-c_spring", ", ".join(str(300 + 50 * i) for i in range(16)))
    set_field(dash, "study", "factor-J_sec", ", ".join(f"{0.005 + 0.001 * i:.3f}" for i in range(16)))
    assert "256 runs" in dash.locator(".view-study .run-count").inner_text()
    dash.locator(".view-study .btn-primary", has_text="Run study").click()
    dash.wait_for_function("() => Number(document.querySelector('.view-study .progress-bar').getAttribute('aria-valuenow')) > 0",
                           timeout=60_000)
    dash.locator(".view-study .job button", has_text="Cancel").click()
    wait_job(dash, ".view-study .job", "cancelled", timeout=30_000)
    job_id = dash.locator(".view-study .job").get_attribute("data-job-id")
    rec = json.loads(server.get(f"/api/jobs/{job_id}"))
    assert rec["status"] == "cancelled" and rec["progress"] < 1
    assert "cancelled" in dash.locator(".view-study .message").inner_text()
    assert js_errors(dash) == []


def test_parameter_study_error_appears_at_its_level_input(dash):
    """A level the preset refuses (a negative inertia) fails the job; the rule shows at that factor's levels."""
    open_view(dash, "study", "preset=arc-spring-5-mass&design=one-at-a-time")
    dash.locator('.view-study input[data-param="J_sec"]').check()
    set_field(dash, "study", "factor-J_sec", "-1, 0.02")
    assert "3 runs" in dash.locator(".view-study .run-count").inner_text()
    dash.locator(".view-study .btn-primary", has_text="Run study").click()
    err = dash.locator('.view-study .field[data-field="factor-J_sec"] .field-error')
    err.wait_for(state="visible", timeout=60_000)
    assert "must be" in err.inner_text()
    assert dash.locator('.view-study .field[data-field="factor-J_sec"] input').get_attribute("aria-invalid") == "true"
    assert js_errors(dash) == []
