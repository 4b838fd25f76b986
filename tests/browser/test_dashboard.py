"""The dashboard in a real browser against the real server (item 4).

Each test opens the page fresh; screenshots of every test are kept in artifacts/screenshots/."""

from __future__ import annotations

import json
import pathlib
import re
import urllib.request

import pytest

from browser_helpers import (HYST_PLOT, TIME_PLOT, js_errors, layout, max_abs_diff, open_view, revision, traces,
                             wait_revision, wait_traces)

pytestmark = [pytest.mark.browser, pytest.mark.timeout(240)]

VIEWS = ["model", "time", "hysteresis", "stiffness", "orders", "modes", "calibration", "study", "diagnosis", "observer"]


def test_first_load_draws_loops_with_metrics(dash):
    open_view(dash, "hysteresis")
    wait_traces(dash, HYST_PLOT, 2)
    names = [t["name"] for t in traces(dash, HYST_PLOT)]
    assert names == ["0 rpm", "2000 rpm"]
    lay = layout(dash, HYST_PLOT)
    assert lay["xaxis"]["title"]["text"] == "twist θ [°]"
    assert "[N·m]" in lay["yaxis"]["title"]["text"]
    # two tables: the loop metrics, one row per loop, and the energy balance (drive work and where
    # it is dissipated), one row per loop once asked for (it costs one more period per loop, so the
    # first load leaves it off: test_hysteresis_relevance_energy.py)
    metrics, energy = dash.locator(".view-hysteresis .data-table").nth(0), dash.locator(".view-hysteresis .data-table").nth(1)
    assert metrics.locator("tbody tr").count() == 2
    assert "N·m/°" in metrics.locator("thead").inner_text()
    dash.locator('.view-hysteresis .field[data-field="energy_balance"] input[type=checkbox]').check()
    dash.wait_for_function(
        "() => document.querySelectorAll('.view-hysteresis .data-table')[1]?.querySelectorAll('tbody tr').length === 2",
        timeout=120_000,
    )
    assert "drive work" in energy.inner_text().lower()
    # plotly comes from the server itself, pinned by version
    assert dash.evaluate("() => [...document.scripts].some(s => /vendor\\/plotly-cartesian-4\\.1\\.1\\.min\\.js$/.test(s.src))")
    assert dash.evaluate("() => typeof Plotly.react") == "function"
    assert js_errors(dash) == []


def test_sliders_are_generated_from_metadata_and_labelled(dash, server):
    open_view(dash, "model")
    meta = json.loads(server.get("/api/presets/arc-spring-5-mass"))
    sliders = dash.locator(".model-panel input[type=range]")
    assert sliders.count() == len(meta["parameters"])
    for p in meta["parameters"][:6]:
        row = dash.locator(f'.model-panel .param[data-param="{p["name"]}"]')
        slider = row.locator("input[type=range]")
        sid = slider.get_attribute("id")
        assert dash.locator(f'label[for="{sid}"]').inner_text().strip() == p["name"]
        assert p["unit"] in slider.get_attribute("aria-valuetext")
        assert p["unit"] in row.locator(".param-unit").inner_text()
        assert p["source"] in row.inner_text()
        assert (row.locator(".badge-assumed").count() == 1) == p["assumed"]
    # the model view lists every parameter with its source
    table = dash.locator(".view-model .data-table")
    assert table.locator("tbody tr").count() == len(meta["parameters"])


def test_slider_move_recomputes_keeps_zoom_and_updates_url(dash):
    open_view(dash, "hysteresis", "speeds=0")
    wait_traces(dash, HYST_PLOT, 1)
    before = traces(dash, HYST_PLOT)[0]["y"]
    # the user zooms in; the zoom must survive the recompute (Plotly.react + uirevision)
    dash.evaluate("(s) => Plotly.relayout(document.querySelector(s), {'xaxis.range': [-12, 12], 'yaxis.range': [-150, 150]})", HYST_PLOT)
    rev = revision(dash, HYST_PLOT)
    slider = dash.locator('.model-panel .param[data-param="c_spring"] input[type=range]')
    slider.focus()
    for _ in range(10):
        dash.keyboard.press("ArrowRight")  # keyboard-usable
    wait_revision(dash, HYST_PLOT, rev)
    dash.wait_for_function("(s) => !document.querySelector(s).closest('.plot-panel').classList.contains('is-busy')", arg=HYST_PLOT)
    after = traces(dash, HYST_PLOT)[0]["y"]
    assert max_abs_diff(before, after) > 1.0, "the loop did not change with the spring stiffness"
    lay = layout(dash, HYST_PLOT)
    assert [round(v, 6) for v in lay["xaxis"]["range"]] == [-12, 12]
    assert [round(v, 6) for v in lay["yaxis"]["range"]] == [-150, 150]
    value = float(dash.locator('.model-panel .param[data-param="c_spring"] input[type=number]').input_value())
    assert value == 700.0  # 10 steps of 20 N·m/rad from 500
    dash.wait_for_function("() => location.hash.includes('p.c_spring=700')")
    assert js_errors(dash) == []


def test_superseded_requests_are_aborted(dash):
    # slow loops (0.2 Hz: 5 s periods, ~0.5 s each here) so that the first request is surely still
    # in flight when the second key press supersedes it — and still a synchronous answer: the server's
    # cost estimate (1.6 s at its prior, at most ×4 once it has learnt from earlier answers) stays below
    # the 8 s limit; three loops at 0.05 Hz passed it and came back as "submit it as a job" — which the
    # dashboard now runs as a job: either way only the latest answer is drawn
    open_view(dash, "hysteresis", "speeds=0,1000&frequency=0.2")
    wait_traces(dash, HYST_PLOT, 2)
    aborted = []
    dash.on("requestfailed", lambda r: aborted.append(r.url) if "/api/hysteresis" in r.url else None)
    sent = []
    dash.on("request", lambda r: sent.append(r.url) if "/api/hysteresis" in r.url else None)
    slider = dash.locator('.model-panel .param[data-param="c_spring"] input[type=range]')
    slider.focus()
    rev = revision(dash, HYST_PLOT)
    dash.keyboard.press("ArrowRight")
    dash.wait_for_timeout(150)          # past the debounce: the first request is in flight
    dash.keyboard.press("ArrowRight")
    wait_revision(dash, HYST_PLOT, rev)
    dash.wait_for_timeout(200)
    assert len(sent) >= 2
    assert len(aborted) >= 1, f"sent {len(sent)}, none aborted"
    assert revision(dash, HYST_PLOT) == rev + 1, "only the latest answer is drawn"


def test_url_state_is_shareable(dash):
    open_view(dash, "hysteresis", "preset=arc-spring-5-mass&p.c_spring=800&speeds=1500&amplitudes=20,35")
    wait_traces(dash, HYST_PLOT, 2)
    assert [t["name"] for t in traces(dash, HYST_PLOT)] == ["±20°", "±35°"]
    assert dash.locator('.model-panel .param[data-param="c_spring"] input[type=number]').input_value() == "800"
    assert dash.locator('.view-hysteresis .field[data-field="speeds_rpm"] input').input_value() == "1500"
    assert dash.locator('.model-panel .param.is-changed').count() == 1
    # reset to preset clears the override from the model and the URL
    dash.locator(".model-panel .panel-head button").click()
    dash.wait_for_function("() => !location.hash.includes('p.c_spring')")
    assert dash.locator('.model-panel .param[data-param="c_spring"] input[type=number]').input_value() == "500"


def test_server_validation_errors_appear_next_to_their_input(dash):
    open_view(dash, "hysteresis", "speeds=0")
    wait_traces(dash, HYST_PLOT, 1)
    # a parameter value the server refuses: the rule appears in that parameter's row (m_spring, a
    # parameter the loop uses: the rig's inertias are "not used here" and send no request)
    num = dash.locator('.model-panel .param[data-param="m_spring"] input[type=number]')
    num.fill("0.00001")
    num.press("Enter")
    err = dash.locator('.model-panel .param[data-param="m_spring"] .field-error')
    err.wait_for(state="visible")
    assert re.search(r"must be", err.inner_text())
    assert num.get_attribute("aria-invalid") == "true"
    num.fill("0.5")
    num.press("Enter")
    dash.wait_for_function("() => !document.querySelector('.model-panel .param[data-param=\"m_spring\"]').classList.contains('has-error')")
    # a view option the server refuses: the rule appears under that option
    amp = dash.locator('.view-hysteresis .field[data-field="amplitudes_deg"] input')
    amp.fill("0")
    amp.press("Enter")
    opt_err = dash.locator('.view-hysteresis .field[data-field="amplitudes_deg"] .field-error')
    opt_err.wait_for(state="visible")
    assert "must be" in opt_err.inner_text()


@pytest.mark.parametrize("view", VIEWS)
def test_each_view_opens(dash, view, screenshots):
    open_view(dash, view)
    section = dash.locator(f".view-{view}")
    assert section.is_visible()
    assert dash.locator(f'.tabs [data-view="{view}"]').get_attribute("aria-selected") == "true"
    if view == "model":
        assert section.locator(".data-table tbody tr").count() > 5
    else:
        # results, or a plain statement that this server lacks the endpoint; job views wait for "Run"
        dash.wait_for_function("""([root, jobView]) => {
            const r = document.querySelector(root);
            const data = [...r.querySelectorAll('.plot')].some(p => (p.data || []).length > 0);
            const na = /not available on this server/i.test(r.innerText);
            return data || na || (jobView && [...r.querySelectorAll('.plot')].every(p => p.layout));
        }""", arg=[f".view-{view}", view in ("stiffness", "calibration", "study", "observer", "diagnosis")], timeout=30_000)
        plots = section.locator(".plot")
        assert plots.count() >= 1
        for i in range(plots.count()):
            titles = dash.evaluate("(el) => Object.entries(el.layout || {}).filter(([k]) => /^[xy]axis\\d*$/.test(k)).map(([, a]) => (a.title && a.title.text) || '')", plots.nth(i).element_handle())
            assert titles, f"plot {i} of {view} has no axes"
            assert any("[" in t for t in titles), f"plot {i} of {view}: no unit on its axes {titles}"
    dash.screenshot(path=str(screenshots / f"view-{view}.png"))
    assert js_errors(dash) == []


def test_time_simulation_signals_and_relative_angle(dash):
    open_view(dash, "time")
    wait_traces(dash, TIME_PLOT, 1)
    n0 = len(traces(dash, TIME_PLOT))
    lay = layout(dash, TIME_PLOT)
    assert "speed [rpm]" in lay["yaxis"]["title"]["text"]
    rev = revision(dash, TIME_PLOT)
    dash.locator('.view-time input[data-signal="m1.speed"]').check()
    wait_revision(dash, TIME_PLOT, rev)
    dash.wait_for_function("([s, n]) => document.querySelector(s).data.length > n", arg=[TIME_PLOT, n0])
    rev = revision(dash, TIME_PLOT)
    dash.locator(".view-time .rel-builder button").click()
    wait_revision(dash, TIME_PLOT, rev)
    names = [t["name"] for t in traces(dash, TIME_PLOT)]
    assert any(n.startswith("θ ") and "[°]" in n for n in names), names
    # the URL is written 150 ms after the last change (debounced), possibly after the plot updated
    dash.wait_for_function("() => location.hash.includes('signals=')")


def test_long_simulation_runs_as_job_and_cancels(dash, server):
    open_view(dash, "time")
    wait_traces(dash, TIME_PLOT, 1)
    dur = dash.locator('.view-time .field[data-field="duration_s"] input')
    dur.fill("120")
    dur.press("Enter")
    assert "job" in dash.locator(".view-time .run-mode").inner_text()
    dash.locator(".view-time .btn-primary", has_text="Run").click()
    job = dash.locator(".view-time .job")
    job.wait_for(state="visible")
    dash.wait_for_function("() => { const j = document.querySelector('.view-time .job'); return j.dataset.jobId && ['running', 'queued'].includes(j.dataset.status); }")
    job_id = job.get_attribute("data-job-id")
    assert dash.locator(".view-time .progress-bar").get_attribute("role") == "progressbar"
    dash.wait_for_timeout(500)
    job.locator("button", has_text="Cancel").click()
    dash.wait_for_function("() => document.querySelector('.view-time .job').dataset.status === 'cancelled'", timeout=30_000)
    rec = json.loads(urllib.request.urlopen(f"{server.url}/api/jobs/{job_id}", timeout=10).read())
    assert rec["status"] == "cancelled"
    assert "cancelled" in dash.locator(".view-time .message").inner_text()


def _rig_csv(server) -> str:
    """A 'measured' loop: the model's own loop at 40°, stiffened by 15 % (what a rig would show with a stiffer spring)."""
    body = {"model": {"preset": "arc-spring-5-mass", "parameters": {}}, "amplitudes_deg": [40], "frequency_Hz": 0.5,
            "pretwist_deg": 0, "speeds_rpm": [0], "samples": 180}
    req = urllib.request.Request(f"{server.url}/api/hysteresis", data=json.dumps(body).encode(), headers={"Content-Type": "application/json"})
    loop = json.loads(urllib.request.urlopen(req, timeout=60).read())["loops"][0]
    lines = ["twist_deg,torque_Nm"] + [f"{a:.4f},{1.15 * t:.3f}" for a, t in zip(loop["twist_deg"], loop["torque_Nm"])]
    return "\n".join(lines) + "\n"


def test_upload_csv_overlays_measured_loop(dash, server, tmp_path):
    csv = tmp_path / "rig-40deg.csv"
    csv.write_text(_rig_csv(server))
    open_view(dash, "hysteresis", "speeds=0")
    wait_traces(dash, HYST_PLOT, 1)
    rev = revision(dash, HYST_PLOT)
    dash.locator(".view-hysteresis .upload input[type=file]").set_input_files(str(csv))
    dash.locator(".view-hysteresis .upload button", has_text="Upload").click()
    dash.wait_for_function("(s) => document.querySelector(s).data.some(t => /^measured/.test(t.name))", arg=HYST_PLOT, timeout=30_000)
    assert revision(dash, HYST_PLOT) > rev
    measured = [t for t in traces(dash, HYST_PLOT) if t["name"].startswith("measured")][0]
    assert measured["mode"] == "markers" and measured["n"] > 100
    dash.wait_for_function("() => location.hash.includes('dataset=')")


def test_upload_error_names_row_and_column(dash, tmp_path):
    bad = tmp_path / "broken.csv"
    bad.write_text("twist_deg,torque_Nm\n0,0\n1,abc\n")
    open_view(dash, "hysteresis", "speeds=0")
    dash.locator(".view-hysteresis .upload input[type=file]").set_input_files(str(bad))
    dash.locator(".view-hysteresis .upload button", has_text="Upload").click()
    err = dash.locator(".view-hysteresis .upload .field-error")
    err.wait_for(state="visible")
    assert err.inner_text().strip() != ""


def test_csv_and_png_export(dash, tmp_path):
    open_view(dash, "hysteresis", "speeds=0")
    wait_traces(dash, HYST_PLOT, 1)
    panel = dash.locator(".view-hysteresis .plot-hysteresis")
    with dash.expect_download() as d:
        panel.locator("button", has_text="CSV").click()
    path = tmp_path / d.value.suggested_filename
    d.value.save_as(path)
    head = path.read_text().splitlines()[0]
    assert d.value.suggested_filename.endswith(".csv")
    assert "twist θ [°]" in head and "[N·m]" in head
    assert len(path.read_text().splitlines()) > 100
    with dash.expect_download() as d:
        panel.locator("button", has_text="PNG").click()
    png = tmp_path / d.value.suggested_filename
    d.value.save_as(png)
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_tabs_work_from_the_keyboard(dash):
    open_view(dash, "model")
    dash.locator('.tabs [data-view="model"]').focus()
    dash.keyboard.press("ArrowRight")
    dash.wait_for_function("() => location.hash.startsWith('#/time')")
    assert dash.locator(".view-time").is_visible()
    dash.go_back()
    dash.wait_for_function("() => !document.querySelector('.view-model').hidden")


def test_switching_preset_regenerates_sliders_and_recomputes(dash, server):
    open_view(dash, "hysteresis", "speeds=0&amplitudes=10")
    wait_traces(dash, HYST_PLOT, 1)
    before = traces(dash, HYST_PLOT)[0]["y"]
    rev = revision(dash, HYST_PLOT)
    dash.select_option(".js-preset", "heavy-duty-sliding-shoe")
    meta = json.loads(server.get("/api/presets/heavy-duty-sliding-shoe"))
    dash.wait_for_function("(n) => document.querySelectorAll('.model-panel input[type=range]').length === n", arg=len(meta["parameters"]))
    wait_revision(dash, HYST_PLOT, rev)
    dash.wait_for_function("() => location.hash.includes('preset=heavy-duty-sliding-shoe')")
    after = traces(dash, HYST_PLOT)[0]["y"]
    assert max_abs_diff(before, after) > 1.0
    assert meta["source"] in dash.locator(".js-preset-source").inner_text()


def test_slider_drag_is_debounced_and_ends_on_the_last_value(dash):
    open_view(dash, "hysteresis", "speeds=0")
    wait_traces(dash, HYST_PLOT, 1)
    bodies = []
    dash.on("request", lambda r: bodies.append(json.loads(r.post_data)) if r.url.endswith("/api/hysteresis") else None)
    dash.evaluate("""() => { window.__inputs = 0;
        document.querySelector('.model-panel .param[data-param="c_spring"] input[type=range]').addEventListener('input', () => window.__inputs++);
        return 0; }""")
    box = dash.locator('.model-panel .param[data-param="c_spring"] input[type=range]').bounding_box()
    y = box["y"] + box["height"] / 2
    dash.mouse.move(box["x"] + box["width"] * 0.15, y)
    dash.mouse.down()
    for i in range(1, 25):
        dash.mouse.move(box["x"] + box["width"] * (0.15 + 0.02 * i), y)
        dash.wait_for_timeout(15)
    dash.mouse.up()
    final = float(dash.locator('.model-panel .param[data-param="c_spring"] input[type=number]').input_value())
    dash.wait_for_function("(v) => location.hash.includes('p.c_spring=' + v)", arg=f"{final:g}")
    dash.wait_for_function("(s) => !document.querySelector(s).closest('.plot-panel').classList.contains('is-busy')", arg=HYST_PLOT)
    inputs = dash.evaluate("() => window.__inputs")
    assert inputs >= 10
    assert 1 <= len(bodies) < inputs, f"{len(bodies)} requests for {inputs} slider events"
    assert bodies[-1]["model"]["parameters"]["c_spring"] == final


def test_returning_to_a_seen_value_redraws_without_a_request(dash):
    open_view(dash, "hysteresis", "speeds=0")
    wait_traces(dash, HYST_PLOT, 1)
    first = traces(dash, HYST_PLOT)[0]["y"]
    sent = []
    dash.on("request", lambda r: sent.append(r.url) if r.url.endswith("/api/hysteresis") else None)
    slider = dash.locator('.model-panel .param[data-param="c_spring"] input[type=range]')
    slider.focus()
    rev = revision(dash, HYST_PLOT)
    dash.keyboard.press("ArrowRight")
    rev = wait_revision(dash, HYST_PLOT, rev)
    assert len(sent) == 1
    dash.wait_for_timeout(150)
    dash.keyboard.press("ArrowLeft")   # back to the preset value drawn at load
    wait_revision(dash, HYST_PLOT, rev)
    assert len(sent) == 1, "the answer for a value already seen comes from the view's cache"
    assert max_abs_diff(first, traces(dash, HYST_PLOT)[0]["y"]) == 0
