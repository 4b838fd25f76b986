"""The dashboard as a working engineer uses it, in real chromium: plots readable at laptop and desktop
sizes (legends off the data, every axis titled with its unit), the units switch, pin and compare,
parameters a view does not use, the operating point, a lost server, the job fallback of a refused
synchronous request, and the layout at 1366×768, 1024×768 and phone width.

Screenshots for the documentation are written to docs/screenshots/."""

from __future__ import annotations

import json
import math
import pathlib

import pytest
from browser_helpers import HYST_PLOT, js_errors, open_view, revision, traces, wait_job, wait_revision, wait_traces

DOCS = pathlib.Path(__file__).resolve().parents[2] / "docs" / "screenshots"
MODES_PLOT = ".view-modes .plot-panel .plot"

# every drawn plot of the visible view: the legend's box, the data areas (one per subplot), the axis titles
GEOMETRY = """() => {
  const out = [];
  for (const gd of document.querySelectorAll('.view:not([hidden]) .plot')) {
    if (!gd._fullLayout || !(gd.data || []).length) continue;
    const r = (el) => { const b = el.getBoundingClientRect(); return {x: b.left, y: b.top, w: b.width, h: b.height}; };
    const legend = gd.querySelector('g.legend rect.bg');
    const areas = [...gd.querySelectorAll('rect.nsewdrag')].map(r);
    const titles = [...gd.querySelectorAll('.g-xtitle text, .g-ytitle text, [class^="g-y"][class$="title"] text, [class^="g-x"][class$="title"] text')].map(t => t.textContent);
    const axes = Object.keys(gd._fullLayout).filter(k => /^[xy]axis\\d*$/.test(k) && gd._fullLayout[k].visible !== false);
    const axisTitles = axes.map(k => ({axis: k, title: (gd._fullLayout[k].title || {}).text || '', category: gd._fullLayout[k].type === 'category'}));
    out.push({panel: (gd.closest('.plot-panel').querySelector('.plot-title') || {}).textContent || '',
              legend: legend && gd._fullLayout.showlegend !== false ? r(legend) : null, areas, titles, axisTitles});
  }
  return out;
}"""


def _overlap(a, b) -> float:
    w = min(a["x"] + a["w"], b["x"] + b["w"]) - max(a["x"], b["x"])
    h = min(a["y"] + a["h"], b["y"] + b["h"]) - max(a["y"], b["y"])
    return max(0.0, w) * max(0.0, h)


def _check_readable(page, where: str) -> int:
    plots = page.evaluate(GEOMETRY)
    assert plots, f"{where}: no plot drawn"
    for p in plots:
        for t in p["axisTitles"]:
            # an axis without a title or without "[unit]" cannot be pasted into a report
            assert t["title"], f"{where} {p['panel']}: {t['axis']} has no title"
            if t["category"]:
                continue  # names (the inertias of a mode shape) have no unit
            assert "[" in t["title"] and t["title"].rstrip().endswith("]"), (
                f"{where} {p['panel']}: '{t['title']}' has no unit"
            )
        if p["legend"]:
            for a in p["areas"]:
                assert _overlap(p["legend"], a) < 1.0, (
                    f"{where} {p['panel']}: the legend {p['legend']} covers the data area {a}"
                )
    return len(plots)


@pytest.mark.slow
def test_plots_are_readable_at_laptop_and_desktop_size(dash):
    counted = 0
    for width, height in ((1366, 768), (1920, 1080)):
        dash.set_viewport_size({"width": width, "height": height})
        open_view(dash, "hysteresis", "preset=arc-spring-5-mass")
        wait_traces(dash, HYST_PLOT, 2)
        dash.wait_for_timeout(300)  # the resize after showing a view
        counted += _check_readable(dash, f"hysteresis {width}×{height}")
        open_view(dash, "modes", "preset=arc-spring-5-mass")
        wait_traces(dash, MODES_PLOT, 1)
        dash.wait_for_timeout(300)
        counted += _check_readable(dash, f"modes {width}×{height}")
        if width == 1366:
            dash.screenshot(path=str(DOCS / "modes-1366x768.png"))
            # stacked panels of the time view: one legend beside all of them, a constant signal readable
            open_view(dash, "time", "preset=arc-spring-5-mass")
            wait_traces(dash, ".view-time .plot-time .plot", 2)
            dash.wait_for_timeout(300)
            counted += _check_readable(dash, f"time {width}×{height}")
        open_view(dash, "orders", "preset=arc-spring-5-mass")
        dash.wait_for_function(
            "() => { const el = document.querySelectorAll('.view-orders .plot')[1]; return el && el.data && el.data.length > 0; }",
            timeout=60_000,
        )
        dash.wait_for_timeout(300)
        counted += _check_readable(dash, f"orders {width}×{height}")
        open_view(dash, "hysteresis", "preset=arc-spring-5-mass")
        wait_traces(dash, HYST_PLOT, 2)
        dash.wait_for_timeout(300)
        dash.screenshot(path=str(DOCS / f"hysteresis-{width}x{height}.png"))
    assert counted >= 6
    assert js_errors(dash) == []


def test_legend_toggles_off_and_a_constant_signal_reads_one_value(dash):
    open_view(dash, "hysteresis")
    wait_traces(dash, HYST_PLOT, 2)
    rev = revision(dash, HYST_PLOT)
    dash.locator(".view-hysteresis .plot-hysteresis .js-legend-toggle").click()
    wait_revision(dash, HYST_PLOT, rev)
    assert dash.evaluate(f"() => document.querySelector('{HYST_PLOT}')._fullLayout.showlegend") is False
    assert dash.locator(f"{HYST_PLOT} g.legend").count() == 0
    # a constant signal: the axis spans ±5 % around it, so its tick labels are distinct numbers
    fig = dash.evaluate("""async () => {
      const m = await import('./js/figures/common.js');
      const f = m.prepareFigure({data: [{x: [0, 1, 2], y: [96.3264, 96.3264, 96.3264]}], layout: m.baseLayout({x: 'time [s]', y: 'speed [rpm]'})});
      const el = document.createElement('div'); el.style.width = '600px'; el.style.height = '300px'; document.body.append(el);
      await Plotly.newPlot(el, f.data, f.layout);
      const ticks = [...el.querySelectorAll('.ytick text')].map(t => t.textContent);
      el.remove();
      return {range: f.layout.yaxis.range, ticks};
    }""")
    lo, hi = fig["range"]
    assert lo == pytest.approx(96.3264 * 0.95) and hi == pytest.approx(96.3264 * 1.05)
    assert len(fig["ticks"]) >= 3 and len(set(fig["ticks"])) == len(fig["ticks"]), fig["ticks"]


def test_units_switch_converts_plots_tables_and_inputs(dash):
    open_view(dash, "hysteresis", "speeds=0&amplitudes=40")
    wait_traces(dash, HYST_PLOT, 1)
    deg = traces(dash, HYST_PLOT)[0]
    k_deg = dash.evaluate(
        "() => document.querySelector('.view-hysteresis .table-panel').__table.rows[0].complex_stiffness_Nm_per_deg"
    )
    rev = revision(dash, HYST_PLOT)
    dash.select_option(".js-units-angle", "rad")
    dash.select_option(".js-units-speed", "Hz")
    wait_revision(dash, HYST_PLOT, rev)
    rad = traces(dash, HYST_PLOT)[0]
    lay = dash.evaluate(f"() => document.querySelector('{HYST_PLOT}').layout.xaxis.title.text")
    assert lay.endswith("[rad]")
    # the same loop, its twist in radians: 40° = 0.6981 rad at the turning point
    assert max(rad["x"]) == pytest.approx(math.radians(max(deg["x"])), rel=1e-9)
    assert rad["y"] == pytest.approx(deg["y"])
    head = dash.locator(".view-hysteresis .table-panel").first.locator("thead").inner_text()
    assert "N·m/rad" in head and "N·m/°" not in head
    k_rad = dash.evaluate(
        "() => document.querySelector('.view-hysteresis .table-panel').__table.rows[0].complex_stiffness_Nm_per_deg"
    )
    assert k_rad == pytest.approx(k_deg * 180 / math.pi, rel=1e-12)
    # inputs: the amplitude box now reads radians, the speeds box Hz; typing in them still means the same loop
    amp = dash.locator('.view-hysteresis .field[data-field="amplitudes_deg"]')
    assert "[rad]" in amp.locator(".field-label").inner_text()
    assert float(amp.locator("input").input_value()) == pytest.approx(math.radians(40), rel=1e-5)
    sent = []
    dash.on(
        "request",
        lambda r: (
            sent.append(json.loads(r.post_data)) if r.url.endswith("/api/hysteresis") and r.method == "POST" else None
        ),
    )
    rev = revision(dash, HYST_PLOT)
    speeds = dash.locator('.view-hysteresis .field[data-field="speeds_rpm"] input')
    speeds.fill("25")  # 25 rev/s
    speeds.press("Enter")
    wait_revision(dash, HYST_PLOT, rev)
    assert sent and sent[-1]["speeds_rpm"] == [pytest.approx(1500)]
    # exports: the plot's CSV and the metrics table's CSV carry the switched units and values
    with dash.expect_download() as dl:
        dash.locator(".view-hysteresis .plot-hysteresis .plot-actions button", has_text="CSV").click()
    csv_text = pathlib.Path(dl.value.path()).read_text()
    head = csv_text.splitlines()[0]
    assert "twist θ [rad]" in head and "[°]" not in head, head
    twist = [float(r.split(",")[0]) for r in csv_text.splitlines()[1:] if r.split(",")[0]]
    assert max(twist) == pytest.approx(math.radians(40), rel=1e-6)  # ±40° written in radians
    with dash.expect_download() as dl:
        dash.locator(".view-hysteresis .table-panel").first.locator("button", has_text="CSV").click()
    table_csv = pathlib.Path(dl.value.path()).read_text()
    assert "N·m/rad" in table_csv.splitlines()[0] and "N·m/°" not in table_csv.splitlines()[0]
    DOCS.mkdir(parents=True, exist_ok=True)
    dash.screenshot(path=str(DOCS / "units-switch-rad-Hz.png"))
    dash.select_option(".js-units-angle", "°")
    dash.select_option(".js-units-speed", "rpm")
    # the panel: c_spring's source unit is N·m/rad; under ° it is also shown, and typed, in N·m/°
    alt = dash.locator('.model-panel .param[data-param="c_spring"] .param-alt-input')
    assert alt.is_visible() and float(alt.input_value()) == pytest.approx(500 * math.pi / 180, rel=1e-5)
    rev = revision(dash, HYST_PLOT)
    alt.fill("10")
    alt.press("Enter")
    wait_revision(dash, HYST_PLOT, rev)
    # 10 N·m/° = 572.957795131 N·m/rad, the request in the source's unit
    assert sent[-1]["model"]["parameters"]["c_spring"] == pytest.approx(10 * 180 / math.pi, rel=1e-11)
    box = dash.locator('.model-panel .param[data-param="c_spring"] input[type=number]')
    assert float(box.input_value()) == pytest.approx(10 * 180 / math.pi, rel=1e-11)
    dash.locator('.model-panel .param[data-param="c_spring"] .param-reset').click()
    assert js_errors(dash) == []


def test_pin_compare_and_keep_across_reload(dash):
    # energy=1: the energy table is shown too, so the view has two tables to compare
    open_view(dash, "hysteresis", "preset=arc-spring-5-mass&speeds=0&energy=1")
    wait_traces(dash, HYST_PLOT, 1)
    dash.evaluate("() => localStorage.removeItem('dmflab.pins.v1')")
    dash.locator(".view-hysteresis .js-pin").click()
    pins = dash.evaluate("() => JSON.parse(localStorage.getItem('dmflab.pins.v1'))")
    assert len(pins) == 1 and pins[0]["view"] == "hysteresis" and pins[0]["values"]["c_spring"] == 500
    pinned = traces(dash, HYST_PLOT)[0]
    # a stiffer spring: the current loop changes, the pinned one is drawn with it, dashed
    rev = revision(dash, HYST_PLOT)
    box = dash.locator('.model-panel .param[data-param="c_spring"] input[type=number]')
    box.fill("700")
    box.press("Enter")
    wait_revision(dash, HYST_PLOT, rev)
    dash.wait_for_function(f"() => document.querySelector('{HYST_PLOT}').data.some(t => t.meta && t.meta.pin)")
    tr = dash.evaluate(
        f"() => document.querySelector('{HYST_PLOT}').data.map(t => ({{name: t.name, pin: !!(t.meta && t.meta.pin), y: Array.from(t.y)}}))"
    )
    overlay = [t for t in tr if t["pin"]]
    current = [t for t in tr if not t["pin"]]
    assert len(overlay) == 1 and overlay[0]["name"].startswith("Pin 1")
    assert overlay[0]["y"] == pytest.approx(pinned["y"])
    assert max(abs(a - b) for a, b in zip(current[0]["y"], pinned["y"])) > 1.0
    diff = dash.locator(".view-hysteresis .pin-compare")
    dash.wait_for_function("() => document.querySelector('.view-hysteresis .pin-compare').textContent.includes('700')")
    rows = diff.locator("table").first.locator("tbody tr").all_inner_texts()
    assert any("c_spring" in r and "500" in r and "700" in r for r in rows), rows
    # the key metrics of every table of the view: the loop metrics and the energy per period
    dash.wait_for_function("() => document.querySelectorAll('.view-hysteresis .pin-compare .pin-table').length === 2")
    captions = diff.locator(".pin-table").evaluate_all("els => els.map(e => e.dataset.caption)")
    assert captions[0] == "Loop metrics" and captions[1].startswith("Energy per period"), captions
    # a stiffer spring gives a larger |k_T| than the pinned loop's
    metrics = diff.locator(".pin-table").first.locator("tbody tr").all_inner_texts()
    k_row = [r for r in metrics if "|k_T|" in r]
    assert k_row and not k_row[0].split("\t")[-2].startswith("-"), metrics
    assert "N·m/°" in k_row[0]
    k_deg = float(k_row[0].split("\t")[-3])
    # the units switch: the comparison's metrics follow it (N·m/° → N·m/rad, ×180/π)
    dash.select_option(".js-units-angle", "rad")
    dash.wait_for_function(
        "() => document.querySelector('.view-hysteresis .pin-compare .pin-table').textContent.includes('N·m/rad')"
    )
    k_row = [r for r in diff.locator(".pin-table").first.locator("tbody tr").all_inner_texts() if "|k_T|" in r]
    assert float(k_row[0].split("\t")[-3]) == pytest.approx(
        k_deg * 180 / math.pi, rel=2e-3
    )  # 4 significant digits shown
    dash.select_option(".js-units-angle", "°")
    dash.set_viewport_size({"width": 1920, "height": 1080})
    dash.locator(".view-hysteresis .pins").scroll_into_view_if_needed()
    dash.wait_for_timeout(300)
    dash.locator(".view-hysteresis .pins").screenshot(path=str(DOCS / "pin-compare-1920x1080.png"))
    dash.set_viewport_size({"width": 1366, "height": 768})
    # reload: the pin is still there and still overlaid
    dash.reload()
    dash.wait_for_function("() => window.__dmf && window.__dmf.marks && window.__dmf.marks.ready")
    dash.wait_for_function(
        f"() => (document.querySelector('{HYST_PLOT}').data || []).some(t => t.meta && t.meta.pin)", timeout=30_000
    )
    assert dash.locator(".view-hysteresis .pin-list li").count() == 1
    dash.locator(".view-hysteresis .pin-list li button", has_text="Remove").click()
    assert dash.evaluate("() => JSON.parse(localStorage.getItem('dmflab.pins.v1'))") == []
    assert js_errors(dash) == []


def _post(server, path, body):
    import urllib.request

    req = urllib.request.Request(
        server.url + path, data=json.dumps(body).encode(), headers={"Content-Type": "application/json"}
    )
    with urllib.request.urlopen(req, timeout=60) as r:
        return json.loads(r.read())


def test_the_rig_ignores_what_the_hysteresis_view_marks_as_not_used(server):
    # the claim behind the marks: the torsion rig removes the model's applied torques and prescribed
    # motions and runs at the view's speeds (analyses/rig.py torsion_rig), so the 'excitation' group
    # (speed, T_mean, T_2, kp_load, ki_load) leaves the loop identical — bit for bit
    body = {"speeds_rpm": [2000], "amplitudes_deg": [30], "frequency_Hz": 1.0, "samples": 64}
    base = _post(server, "/api/hysteresis", {"model": {"preset": "arc-spring-5-mass", "parameters": {}}, **body})
    moved = _post(
        server,
        "/api/hysteresis",
        {
            "model": {
                "preset": "arc-spring-5-mass",
                "parameters": {"speed": 3000, "T_mean": 180, "T_2": 80, "kp_load": 5, "ki_load": 50},
            },
            **body,
        },
    )
    assert moved["loops"][0]["torque_Nm"] == base["loops"][0]["torque_Nm"]
    # and a parameter it does not mark (the spring) does change it
    stiff = _post(
        server, "/api/hysteresis", {"model": {"preset": "arc-spring-5-mass", "parameters": {"c_spring": 700}}, **body}
    )
    assert stiff["loops"][0]["torque_Nm"] != base["loops"][0]["torque_Nm"]


def test_a_parameter_the_view_does_not_use_recomputes_nothing(dash):
    open_view(dash, "hysteresis", "preset=arc-spring-5-mass&speeds=0")
    wait_traces(dash, HYST_PLOT, 1)
    assert "not used" in dash.locator(".view-hysteresis .operating-point").inner_text()
    row = dash.locator('.model-panel .param[data-param="T_mean"]')
    assert "is-ignored" in row.get_attribute("class")
    assert "is-ignored" not in dash.locator('.model-panel .param[data-param="c_spring"]').get_attribute("class")
    sent = []
    dash.on("request", lambda r: sent.append(r.url) if "/api/hysteresis" in r.url else None)
    box = row.locator("input[type=number]")
    box.fill("180")
    box.press("Enter")
    dash.wait_for_timeout(600)
    assert sent == [], "T_mean cannot change a rig loop (the rig removes the applied torques) yet it was recomputed"
    # the Modes view follows the panel's speed and says so
    open_view(dash, "modes", "preset=arc-spring-5-mass&p.speed=1250")
    bodies = []
    dash.on(
        "request",
        lambda r: (
            bodies.append(json.loads(r.post_data)) if r.url.endswith("/api/modes") and r.method == "POST" else None
        ),
    )
    dash.wait_for_function("() => document.querySelector('.view-modes .operating-point').textContent.includes('1250')")
    assert "panel's speed" in dash.locator(".view-modes .operating-point").inner_text()
    box = dash.locator('.model-panel .param[data-param="speed"] input[type=number]')
    box.fill("3000")
    box.press("Enter")
    dash.wait_for_function("() => document.querySelector('.view-modes .operating-point').textContent.includes('3000')")
    dash.wait_for_timeout(300)
    assert bodies and bodies[-1]["speed_rpm"] == 3000
    assert dash.locator('.view-modes .field[data-field="speed_rpm"] input').input_value() == "3000"


def test_a_lost_server_turns_the_light_red_and_retry_brings_it_back(dash):
    open_view(dash, "hysteresis", "speeds=0")
    wait_traces(dash, HYST_PLOT, 1)
    assert "ok" in dash.locator(".js-server").get_attribute("class")
    dash.route("**/api/**", lambda route: route.abort("connectionrefused"))
    dash.locator('.view-hysteresis .field[data-field="amplitudes_deg"] input').fill("30")
    dash.locator('.view-hysteresis .field[data-field="amplitudes_deg"] input').press("Enter")
    dash.wait_for_function("() => document.querySelector('.js-server').classList.contains('bad')")
    assert dash.locator(".js-server-retry").is_visible()
    msg = dash.locator(".view-hysteresis .message").inner_text()
    assert "does not answer" in msg and "fetch" not in msg.lower() and "/api/" not in msg
    dash.unroute("**/api/**")
    dash.locator(".js-server-retry").click()
    dash.wait_for_function("() => document.querySelector('.js-server').classList.contains('ok')")
    assert not dash.locator(".js-server-retry").is_visible()


def test_a_refused_heavy_request_runs_as_a_job_with_progress(dash):
    """422 too-much-work with a job_route (backend/dmflab_api/lanes.py): the same body goes to the job."""
    open_view(dash, "hysteresis", "speeds=0")
    wait_traces(dash, HYST_PLOT, 1)
    problem = {
        "type": "https://dmflab.dev/problems/too-much-work",
        "title": "Analysis too heavy for a synchronous answer",
        "status": 422,
        "detail": "estimated 12 s of computation; synchronous answers take at most 8 s; submit it as a job: POST /api/jobs/hysteresis",
        "estimated_s": 12.0,
        "max_s": 8.0,
        "job_route": "/api/jobs/hysteresis",
    }
    dash.route(
        "**/api/hysteresis",
        lambda route: route.fulfill(status=422, content_type="application/problem+json", body=json.dumps(problem)),
    )
    jobs = []
    dash.on(
        "request",
        lambda r: (
            jobs.append(json.loads(r.post_data))
            if r.url.endswith("/api/jobs/hysteresis") and r.method == "POST"
            else None
        ),
    )
    rev = revision(dash, HYST_PLOT)
    box = dash.locator('.view-hysteresis .field[data-field="amplitudes_deg"] input')
    box.fill("25")
    box.press("Enter")
    wait_revision(dash, HYST_PLOT, rev, timeout=60_000)
    assert len(jobs) == 1 and jobs[0]["amplitudes_deg"] == [25]
    (loop,) = traces(dash, HYST_PLOT)
    assert max(loop["x"]) == pytest.approx(25, rel=1e-6)  # the job's loop: ±25° of twist
    assert dash.locator(".view-hysteresis .message").is_hidden()
    dash.unroute("**/api/hysteresis")


def test_layout_tabs_panel_and_phone(dash):
    for width, height in ((1366, 768), (1024, 768)):
        dash.set_viewport_size({"width": width, "height": height})
        open_view(dash, "gallery")
        for tab in dash.locator(".js-tabs [role=tab]").all():
            b = tab.bounding_box()
            assert b and b["x"] >= 0 and b["x"] + b["width"] <= width and b["y"] + b["height"] <= height, (
                tab.inner_text(),
                b,
                width,
            )
    # keyboard: the tabs are reachable by Tab and switch with the arrow keys
    dash.locator(".js-tabs [role=tab][aria-selected=true]").focus()
    dash.keyboard.press("ArrowRight")
    assert dash.evaluate("() => document.activeElement.dataset.view") == "model"
    # the panel collapses and the analysis takes the width
    open_view(dash, "hysteresis", "speeds=0")
    wait_traces(dash, HYST_PLOT, 1)
    before = dash.locator(HYST_PLOT).bounding_box()["width"]
    dash.locator(".js-panel-toggle").click()
    assert dash.locator(".model-panel").is_hidden()
    dash.wait_for_timeout(400)
    assert dash.locator(HYST_PLOT).bounding_box()["width"] > before + 200
    dash.locator(".js-panel-toggle").click()
    assert dash.locator(".model-panel").is_visible()
    # phone: a plot an engineer can read, not a 26 px strip
    dash.set_viewport_size({"width": 390, "height": 844})
    dash.wait_for_timeout(400)
    box = dash.locator(HYST_PLOT).bounding_box()
    assert box["height"] >= 300 and box["width"] >= 300, box
    # "Skip to the analysis" moves the focus without reloading (which lost every change)
    dash.evaluate("() => { window.__noReload = 1; }")
    dash.keyboard.press("Tab")
    dash.locator(".js-skip").focus()
    dash.keyboard.press("Enter")
    assert dash.evaluate("() => window.__noReload") == 1
    assert dash.evaluate("() => document.activeElement.id") == "main"


def test_a_preset_whose_campbell_cannot_be_computed_says_why_and_what_to_choose(dash):
    # heavy-duty-rig: no static equilibrium at some speeds of the grid (the free secondary on stiff contacts)
    open_view(dash, "orders", "preset=heavy-duty-rig")
    note = dash.locator(".view-orders .plot-panel").nth(1).locator(".plot-note")
    dash.wait_for_function(
        "() => { const n = document.querySelectorAll('.view-orders .plot-panel')[1].querySelector('.plot-note'); return n && !n.hidden && n.textContent.length > 0; }",
        timeout=60_000,
    )
    text = note.inner_text()
    assert "static equilibrium" in text and "heavy-duty-sliding-shoe" in text and "/api/" not in text
    # the suggested preset draws its Campbell diagram (its estimate is no longer scaled as if it integrated)
    open_view(dash, "orders", "preset=heavy-duty-sliding-shoe")
    dash.wait_for_function(
        "() => { const el = document.querySelectorAll('.view-orders .plot')[1]; return el && el.data && el.data.length > 0; }",
        timeout=60_000,
    )
    assert dash.locator(".view-orders .message[role=alert]").is_hidden()


def test_frequency_response_plot_is_readable_at_laptop_size(dash):
    # the duffing's continued branch: legend beside the data, both axes titled with their unit
    dash.set_viewport_size({"width": 1366, "height": 768})
    open_view(dash, "frequency-response", "preset=duffing")
    dash.locator(".view-frequency-response button", has_text="Run continuation").click()
    wait_job(dash, ".view-frequency-response .job", "succeeded", timeout=60_000)
    dash.wait_for_function(
        "() => (document.querySelector('.view-frequency-response .plot').data || []).some(t => t.meta && t.meta.folds)",
        timeout=30_000,
    )
    dash.wait_for_timeout(300)
    assert _check_readable(dash, "frequency response 1366×768") == 1
    assert js_errors(dash) == []
