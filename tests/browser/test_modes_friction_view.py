"""Issue 15 item 6 in the browser: the Modes view offers the friction state (stuck / sliding / equivalent
at a twist amplitude), defaults to sliding, and so shows the arc-spring preset's DMF mode (≈ 33 Hz at
2000 rpm) with its modal, damped and undamped frequencies named; the Campbell diagram has the same control.
The finished view is kept as docs/screenshots/modes-view-arc-spring.png (1600×900)."""

from __future__ import annotations

import json
import pathlib
import re
import urllib.request

import pytest

from browser_helpers import js_errors, layout, open_view, revision, set_field, traces, wait_revision, wait_traces

pytestmark = [pytest.mark.browser, pytest.mark.timeout(300)]

ROOT = pathlib.Path(__file__).resolve().parents[2]
MODES_PLOT = ".view-modes .plot"
CAMPBELL_PLOT = ".view-orders .plot-grid > div:not(.plot-panel) .plot"
ARC = {"preset": "arc-spring-5-mass", "parameters": {}}


def _post(server, path: str, body: dict) -> dict:
    req = urllib.request.Request(server.url + path, data=json.dumps(body).encode(),
                                 headers={"Content-Type": "application/json"})
    return json.loads(urllib.request.urlopen(req, timeout=120).read())


def _table(page) -> tuple[list[str], list[list[str]]]:
    heads = page.locator(".view-modes .data-table thead th").all_inner_texts()
    rows = [r.locator("td").all_inner_texts() for r in page.locator(".view-modes .data-table tbody tr").all()]
    return heads, rows


def test_modes_view_friction_control_and_the_arc_spring_dmf_mode(dash, server):
    # the view follows the panel's speed: the panel at the reference's 2000 rpm
    open_view(dash, "modes", "preset=arc-spring-5-mass&p.speed=2000")
    wait_traces(dash, MODES_PLOT, 1)
    sel = dash.locator('.view-modes .field[data-field="friction"] select')
    assert sel.count() == 1 and sel.input_value() == "sliding"
    assert {o for o in sel.locator("option").evaluate_all("els => els.map(e => e.value)")} == {"stuck", "sliding", "equivalent"}
    assert dash.locator('.view-modes .field[data-field="amplitude_deg"]').is_hidden()

    heads, rows = _table(dash)
    joined = " | ".join(heads)
    assert "modal |λ|/2π" in joined and "damped Im λ/2π" in joined and "undamped (K, M)" in joined
    col = next(i for i, h in enumerate(heads) if h.startswith("modal"))
    modal = [float(r[col].replace(",", "")) for r in rows]
    assert any(30 <= f <= 35 for f in modal), modal                     # the DMF mode, 32.9 Hz
    ref = _post(server, "/api/modes", {"model": ARC, "speed_rpm": 2000, "friction": "sliding"})
    assert len(rows) == len(ref["modes"])
    names = [t["name"] for t in traces(dash, MODES_PLOT)]
    assert any(re.search(r"3[0-5]\.\d+ Hz modal, \d+(\.\d+)? Hz damped", n) for n in names), names

    # friction stuck: the DMF mode is gone (the quasi-rigid mode only)
    rev = revision(dash, MODES_PLOT)
    sel.select_option("stuck")
    wait_revision(dash, MODES_PLOT, rev)
    _, rows = _table(dash)
    assert not any(30 <= float(r[col]) <= 35 for r in rows)
    dash.wait_for_function("() => location.hash.includes('friction=stuck')")

    # equivalent linearisation at 20°: the amplitude field appears, the DMF mode is back, damped harder
    rev = revision(dash, MODES_PLOT)
    sel.select_option("equivalent")
    assert dash.locator('.view-modes .field[data-field="amplitude_deg"]').is_visible()
    rev = wait_revision(dash, MODES_PLOT, rev)
    set_field(dash, "modes", "amplitude_deg", "20")
    wait_revision(dash, MODES_PLOT, rev)
    eq = _post(server, "/api/modes", {"model": ARC, "speed_rpm": 2000, "friction": "equivalent", "amplitude_deg": 20})
    heads, rows = _table(dash)
    assert len(rows) == len(eq["modes"])
    assert any(30 <= float(r[col]) <= 35 for r in rows)

    # back to the default for the documentation screenshot
    rev = revision(dash, MODES_PLOT)
    sel.select_option("sliding")
    wait_revision(dash, MODES_PLOT, rev)
    dash.set_viewport_size({"width": 1600, "height": 900})
    dash.wait_for_timeout(500)   # plotly's resize
    dash.evaluate("() => window.scrollTo(0, 0)")
    out = ROOT / "docs" / "screenshots"
    out.mkdir(parents=True, exist_ok=True)
    dash.screenshot(path=str(out / "modes-view-arc-spring.png"), full_page=False)
    assert js_errors(dash) == []


def test_campbell_friction_control(dash):
    open_view(dash, "orders", "preset=arc-spring-5-mass")
    wait_traces(dash, CAMPBELL_PLOT, 2)
    sel = dash.locator('.view-orders .campbell-controls .field[data-field="friction"] select')
    assert sel.input_value() == "sliding"
    assert "modal frequency |λ|/2π [Hz]" in layout(dash, CAMPBELL_PLOT)["yaxis"]["title"]["text"]
    # with sliding friction the DMF track (≈ 33 Hz) is on the diagram
    tracks = [t for t in traces(dash, CAMPBELL_PLOT) if not t["name"].startswith(("order", "resonance"))]
    assert any(any(y is not None and 30 <= y <= 36 for y in t["y"]) for t in tracks)
    rev = revision(dash, CAMPBELL_PLOT)
    sel.select_option("stuck")
    wait_revision(dash, CAMPBELL_PLOT, rev, timeout=120_000)
    dash.wait_for_function("() => location.hash.includes('friction=stuck')")
    assert js_errors(dash) == []
