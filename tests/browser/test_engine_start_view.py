"""Issue 15 item 7 in the browser: the Engine start / stop view runs the `engine-start` job for
driveline-4cyl, plots the speeds and the DMF twist with the predicted resonance speed and the observed
crossing marked, and lists peak twist, impacts and crossing speeds. A stop follows on the same page.
The finished start is kept as docs/screenshots/engine-start-view.png (1600×1150)."""

from __future__ import annotations

import json
import pathlib

import pytest

from browser_helpers import js_errors, layout, open_view, revision, traces, wait_job, wait_revision, wait_traces

pytestmark = [pytest.mark.browser, pytest.mark.timeout(300)]

ROOT = pathlib.Path(__file__).resolve().parents[2]
PLOT = ".view-start .plot-engine-start .plot"


def test_engine_start_and_stop_view(dash, server):
    open_view(dash, "start", "preset=driveline-4cyl")
    wait_traces(dash, PLOT, 0)
    rev = revision(dash, PLOT)
    dash.locator(".view-start .btn-primary", has_text="Run").click()
    wait_job(dash, ".view-start .job")
    wait_revision(dash, PLOT, rev)
    names = [t["name"] for t in traces(dash, PLOT)]
    assert names[:3] == ["primary speed", "secondary speed", "DMF twist θ_p − θ_s"]
    job_id = dash.locator(".view-start .job").get_attribute("data-job-id")
    res = json.loads(server.get(f"/api/jobs/{job_id}/result"))
    assert res["preset"] == "driveline-4cyl" and res["case"] == "start"
    lay = layout(dash, PLOT)
    marked = [s for s in lay["shapes"] if s.get("yref") == "y" and s["y0"] == s["y1"]]
    assert marked and marked[0]["y0"] == pytest.approx(res["predicted_crossing_rpm"])
    assert any("resonance (linear)" in a["text"] for a in lay["annotations"])
    text = dash.locator(".view-start .start-summary").inner_text()
    assert "peak twist" in text and "block impacts" in text and "predicted at" in text
    # the run reached idle
    assert 600 < res["final_speed_rpm"] < 1000
    dash.set_viewport_size({"width": 1600, "height": 1150})
    dash.wait_for_timeout(400)
    out = ROOT / "docs" / "screenshots"
    out.mkdir(parents=True, exist_ok=True)
    dash.screenshot(path=str(out / "engine-start-view.png"))

    # a stop on the same page
    dash.locator('.view-start .field[data-field="case"] select').select_option("stop")
    rev = revision(dash, PLOT)
    dash.locator(".view-start .btn-primary", has_text="Run").click()
    wait_job(dash, ".view-start .job")
    wait_revision(dash, PLOT, rev)
    job_id = dash.locator(".view-start .job").get_attribute("data-job-id")
    res = json.loads(server.get(f"/api/jobs/{job_id}/result"))
    assert res["case"] == "stop" and abs(res["final_speed_rpm"]) < 30
    assert "engine stop" in layout(dash, PLOT)["title"]["text"]
    assert js_errors(dash) == []


def test_engine_start_view_refuses_other_presets(dash):
    open_view(dash, "start", "preset=equivalent-fractional")
    btn = dash.locator(".view-start .btn-primary", has_text="Run")
    assert btn.is_disabled()
    assert "arc-spring-5-mass" in dash.locator(".view-start .start-note").inner_text()
