"""The analysis views against the server's real endpoints (items 2–4): mode shapes and the
Campbell diagram recompute as inputs change; dynamic stiffness, order tracks and the torque observer
run as jobs with a progress bar and draw their results. Screenshots land in artifacts/screenshots/."""

from __future__ import annotations

import json
import math
import urllib.request

import pytest

from browser_helpers import (js_errors, layout, open_view, revision, set_field, traces, wait_revision,
                             wait_traces)

pytestmark = [pytest.mark.browser, pytest.mark.timeout(300)]

MODES_PLOT = ".view-modes .plot"
TRACKS_PLOT = ".view-orders .plot-grid > .plot-panel .plot"
CAMPBELL_PLOT = ".view-orders .plot-grid > div:not(.plot-panel) .plot"
STIFF_PLOT = ".view-stiffness .plot"
OBS_PLOT = ".view-observer .plot"


def _post(server, path: str, body: dict) -> dict:
    req = urllib.request.Request(server.url + path, data=json.dumps(body).encode(),
                                 headers={"Content-Type": "application/json"})
    return json.loads(urllib.request.urlopen(req, timeout=120).read())


def _run_job(page, view: str, button: str, *, timeout: float = 180_000) -> None:
    page.locator(f".view-{view} .btn-primary", has_text=button).click()
    page.wait_for_function(f"() => document.querySelector('.view-{view} .job').dataset.status === 'succeeded'",
                           timeout=timeout)
    # the first job of the view (the orders view has a second one, the run-up)
    assert page.locator(f".view-{view} .progress-bar").first.get_attribute("role") == "progressbar"


def test_modes_view_draws_the_servers_modes_and_follows_the_speed(dash, server, screenshots):
    # the view follows the panel's speed: the panel at the reference's 2000 rpm
    open_view(dash, "modes", "preset=driveline-4cyl&p.speed=2000")
    wait_traces(dash, MODES_PLOT, 1)
    # the view's default friction state is sliding
    ref = _post(server, "/api/modes", {"model": {"preset": "driveline-4cyl", "parameters": {}}, "speed_rpm": 2000,
                                       "friction": "sliding"})
    names = [t["name"] for t in traces(dash, MODES_PLOT)]
    assert len(names) == len(ref["modes"]) and all("Hz modal" in n for n in names)
    assert f"{ref['modes'][0]['modal_frequency_Hz']:.3}"[:3] in names[0]
    lay = layout(dash, MODES_PLOT)
    assert lay["xaxis"]["type"] == "category"
    assert list(traces(dash, MODES_PLOT)[0]["x"]) == ref["nodes"]
    assert dash.locator(".view-modes .data-table tbody tr").count() == len(ref["modes"])
    # the centrifugal absorber stiffens with speed: another speed, other frequencies, drawn in place
    rev = revision(dash, MODES_PLOT)
    set_field(dash, "modes", "speed_rpm", "4000")
    wait_revision(dash, MODES_PLOT, rev)
    assert [t["name"] for t in traces(dash, MODES_PLOT)] != names
    dash.wait_for_function("() => location.hash.includes('speed=4000')")
    dash.screenshot(path=str(screenshots / "modes-driveline-4000rpm.png"))
    assert js_errors(dash) == []


def test_campbell_and_order_tracks(dash, server, screenshots):
    open_view(dash, "orders")
    wait_traces(dash, CAMPBELL_PLOT, 2)  # the mode tracks and the order lines
    camp = traces(dash, CAMPBELL_PLOT)
    assert any(t["name"].startswith("order") for t in camp)
    assert "[Hz]" in layout(dash, CAMPBELL_PLOT)["yaxis"]["title"]["text"]
    set_field(dash, "orders", "speeds_rpm", "3")
    set_field(dash, "orders", "orders", "2, 4")
    _run_job(dash, "orders", "Run order track")
    wait_traces(dash, TRACKS_PLOT, 2)
    tr = traces(dash, TRACKS_PLOT)
    assert [t["name"] for t in tr] == ["secondary speed · order 2", "secondary speed · order 4"]
    assert tr[0]["x"] == pytest.approx([800, 3400, 6000])
    lay = layout(dash, TRACKS_PLOT)
    assert "[rpm]" in lay["xaxis"]["title"]["text"] and "[rpm]" in lay["yaxis"]["title"]["text"]
    # order 2 is the engine's: mass-controlled above resonance, Δn ∝ 1/n, and far above order 4
    y2, y4 = tr[0]["y"], tr[1]["y"]
    assert all(a > 10 * b for a, b in zip(y2, y4))
    assert y2[0] * 800 == pytest.approx(y2[-1] * 6000, rel=0.05)
    dash.screenshot(path=str(screenshots / "orders-tracks-campbell.png"))
    assert js_errors(dash) == []


def test_dynamic_stiffness_sweep_job(dash, server, screenshots):
    open_view(dash, "stiffness")
    set_field(dash, "stiffness", "amplitudes_deg", "10, 30")
    set_field(dash, "stiffness", "frequencies_Hz", "3")
    set_field(dash, "stiffness", "fmin", "0.5")
    set_field(dash, "stiffness", "fmax", "2")
    _run_job(dash, "stiffness", "Run sweep")
    wait_traces(dash, STIFF_PLOT, 4)  # k_dyn and lag per amplitude
    tr = traces(dash, STIFF_PLOT)
    kd = [t for t in tr if not t["name"].endswith("(lag)")]
    lag = [t for t in tr if t["name"].endswith("(lag)")]
    assert len(kd) == 2 and len(lag) == 2
    for t in kd:
        assert len(t["y"]) == 3 and all(v is not None and v > 0 for v in t["y"])
    for t in lag:
        assert all(v is not None and 0 <= v <= 90 for v in t["y"])
    # what is drawn is the job's result, in N·m/° and °
    job_id = dash.locator(".view-stiffness .job").get_attribute("data-job-id")
    res = json.loads(server.get(f"/api/jobs/{job_id}/result"))
    for j, t in enumerate(kd):
        assert t["y"] == pytest.approx(res["dynamic_stiffness_Nm_per_deg"][0][j], rel=1e-6)
        assert t["x"] == pytest.approx(res["frequencies_Hz"])
    assert res["amplitudes_deg"] == pytest.approx([10, 30])
    lay = layout(dash, STIFF_PLOT)
    assert "[N·m/°]" in lay["yaxis"]["title"]["text"] and "[°]" in lay["yaxis2"]["title"]["text"]
    dash.screenshot(path=str(screenshots / "stiffness-sweep.png"))
    assert js_errors(dash) == []


def test_observer_job_estimate_against_truth(dash, screenshots):
    open_view(dash, "observer")
    set_field(dash, "observer", "to_rpm", "2000")
    set_field(dash, "observer", "duration_s", "1.5")
    _run_job(dash, "observer", "Run observer")
    wait_traces(dash, OBS_PLOT, 3)
    names = [t["name"] for t in traces(dash, OBS_PLOT)]
    assert "clutch torque: truth (simulated)" in names and "clutch torque: observer estimate" in names
    truth = next(t for t in traces(dash, OBS_PLOT) if t["name"] == "clutch torque: truth (simulated)")
    assert truth["n"] > 100 and all(math.isfinite(v) for v in truth["y"])
    summary = dash.locator(".view-observer .stats").inner_text()
    assert "RMS error of the clutch torque" in summary and "N·m" in summary
    assert dash.locator(".view-observer .data-table tbody tr").count() >= 1
    dash.screenshot(path=str(screenshots / "observer-launch.png"))
    assert js_errors(dash) == []


def test_job_view_error_appears_next_to_its_field(dash):
    """A request the server refuses (a frequency below its 0.05 Hz bound) shows the rule at the input."""
    open_view(dash, "stiffness")
    set_field(dash, "stiffness", "fmin", "0.001")
    dash.locator(".view-stiffness .btn-primary", has_text="Run sweep").click()
    err = dash.locator('.view-stiffness .field[data-field="frequencies_Hz"] .field-error')
    err.wait_for(state="visible", timeout=30_000)
    assert "0.05" in err.inner_text()


def test_calibration_job_fits_a_measured_loop(dash, server, tmp_path, screenshots):
    """A 'measured' loop 15 % stiffer than the model's (0.5 Hz, 40°: what the dashboard's calibration
    assumes for a loop target): identifying c_spring raises it, lowers the objective, and draws the fit."""
    body = {"model": {"preset": "arc-spring-5-mass", "parameters": {}}, "amplitudes_deg": [40], "frequency_Hz": 0.5,
            "pretwist_deg": 0, "speeds_rpm": [0], "samples": 180}
    loop = _post(server, "/api/hysteresis", body)["loops"][0]
    csv = tmp_path / "stiffer-loop.csv"
    csv.write_text("twist_deg,torque_Nm\n" + "".join(f"{a:.4f},{1.15 * t:.4f}\n"
                                                      for a, t in zip(loop["twist_deg"], loop["torque_Nm"])))
    open_view(dash, "calibration")
    dash.locator('.view-calibration input[data-param="c_spring"]').check()
    dash.locator(".view-calibration .upload input[type=file]").set_input_files(str(csv))
    dash.locator(".view-calibration .upload button", has_text="Upload").click()
    dash.wait_for_function("() => document.querySelector('.view-calibration select[data-field=dataset]').value !== ''",
                           timeout=30_000)
    dash.locator(".view-calibration button", has_text="Add as target").click()
    set_field(dash, "calibration", "max_iterations", "12")
    _run_job(dash, "calibration", "Run calibration")
    rows = dash.locator(".view-calibration .data-table tbody tr")
    rows.first.wait_for(state="visible")
    cells = [c.strip() for c in rows.first.locator("td").all_inner_texts()]
    assert cells[0] == "c_spring"
    before, after = float(cells[2].replace(",", "")), float(cells[3].replace(",", ""))
    assert before == 500 and after > 1.05 * before
    text = dash.locator(".view-calibration .stats").inner_text()
    assert "→" in text
    wait_traces(dash, ".view-calibration .plot-grid.two:last-child .plot", 2)  # measured, before, after
    dash.screenshot(path=str(screenshots / "calibration-fit.png"))
    assert js_errors(dash) == []
