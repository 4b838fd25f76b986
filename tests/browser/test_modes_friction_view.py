"""Issue 15 item 6 in the browser: the Modes view offers the friction state (stuck / sliding / equivalent
at a twist amplitude / equivalent with each element's amplitude from the operating point's steady state),
defaults to sliding, and so shows the arc-spring preset's DMF mode (≈ 33 Hz at 2000 rpm) with its modal,
damped and undamped frequencies named; the Campbell diagram has the same control. The finished views are
kept as docs/screenshots/modes-view-arc-spring.png and modes-view-steady-state.png (1600×900)."""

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
    req = urllib.request.Request(
        server.url + path, data=json.dumps(body).encode(), headers={"Content-Type": "application/json"}
    )
    return json.loads(urllib.request.urlopen(req, timeout=120).read())


def _table(page) -> tuple[list[str], list[list[str]]]:
    return _rows(page, ".view-modes .table-panel:not(.element-amplitudes) .data-table")


def _rows(page, table: str) -> tuple[list[str], list[list[str]]]:
    heads = page.locator(f"{table} thead th").all_inner_texts()
    rows = [r.locator("td").all_inner_texts() for r in page.locator(f"{table} tbody tr").all()]
    return heads, rows


def test_modes_view_friction_control_and_the_arc_spring_dmf_mode(dash, server):
    # the view follows the panel's speed: the panel at the reference's 2000 rpm
    open_view(dash, "modes", "preset=arc-spring-5-mass&p.speed=2000")
    wait_traces(dash, MODES_PLOT, 1)
    sel = dash.locator('.view-modes .field[data-field="friction"] select')
    assert sel.count() == 1 and sel.input_value() == "sliding"
    assert {o for o in sel.locator("option").evaluate_all("els => els.map(e => e.value)")} == {
        "stuck",
        "sliding",
        "equivalent",
        "steady-state",
    }
    assert dash.locator('.view-modes .field[data-field="amplitude_deg"]').is_hidden()

    heads, rows = _table(dash)
    joined = " | ".join(heads)
    assert "modal |λ|/2π" in joined and "damped Im λ/2π" in joined and "undamped (K, M)" in joined
    col = next(i for i, h in enumerate(heads) if h.startswith("modal"))
    modal = [float(r[col].replace(",", "")) for r in rows]
    assert any(30 <= f <= 35 for f in modal), modal  # the DMF mode, 32.9 Hz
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
    dash.wait_for_timeout(500)  # plotly's resize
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


def test_modes_view_amplitude_from_the_operating_point(dash, server):
    """driveline-4cyl at 1200 rpm, 40 % throttle: with the amplitudes from the operating point the view
    lists each friction/clearance element with its own amplitude (the arc spring's ≈ 2.2°, the gear
    mesh's three orders smaller), the same as POST /api/modes reports, and says where they came from."""
    open_view(dash, "modes", "preset=driveline-4cyl&p.speed=1200")
    wait_traces(dash, MODES_PLOT, 1)
    assert dash.locator(".view-modes .element-amplitudes").is_hidden()
    rev = revision(dash, MODES_PLOT)
    dash.locator('.view-modes .field[data-field="friction"] select').select_option("steady-state")
    wait_revision(dash, MODES_PLOT, rev, timeout=120_000)
    assert dash.locator('.view-modes .field[data-field="amplitude_deg"]').is_hidden()
    table = ".view-modes .element-amplitudes .data-table"
    dash.wait_for_selector(f"{table} tbody tr")
    heads, rows = _rows(dash, table)
    assert heads[0] == "element" and heads[1].startswith("amplitude used")
    ref = _post(
        server,
        "/api/modes",
        {
            "model": {"preset": "driveline-4cyl", "parameters": {}},
            "speed_rpm": 1200,
            "friction": "equivalent",
            "amplitude_source": "steady-state",
        },
    )
    shown = {r[0]: float(r[1].replace(",", "")) for r in rows}
    assert set(shown) == set(ref["amplitudes_deg"]) == {"arc_spring", "dmf_hysteresis", "gear_mesh", "final_drive"}
    for name, a in ref["amplitudes_deg"].items():
        assert shown[name] == pytest.approx(a, rel=0.01), name
    assert shown["arc_spring"] > 100 * shown["gear_mesh"]
    note = dash.locator(".view-modes .steady-state-note")
    assert note.is_visible() and "1200 rpm" in note.inner_text() and "periodic" in note.inner_text()
    _, modes_rows = _table(dash)
    assert len(modes_rows) == len(ref["modes"])
    dash.wait_for_function("() => location.hash.includes('friction=steady-state')")
    dash.set_viewport_size({"width": 1600, "height": 900})
    dash.wait_for_timeout(500)  # plotly's resize
    dash.evaluate("() => window.scrollTo(0, 0)")
    out = ROOT / "docs" / "screenshots"
    out.mkdir(parents=True, exist_ok=True)
    dash.screenshot(path=str(out / "modes-view-steady-state.png"), full_page=False)
    assert js_errors(dash) == []


def test_campbell_amplitude_from_the_operating_point(dash, server):
    """The Campbell view's same choice: the diagram is recomputed with steady states solved at a few
    speeds (the server's default 3) and the DMF track stays on it."""
    open_view(dash, "orders", "preset=arc-spring-5-mass")
    wait_traces(dash, CAMPBELL_PLOT, 2)
    rev = revision(dash, CAMPBELL_PLOT)
    dash.locator('.view-orders .campbell-controls .field[data-field="friction"] select').select_option("steady-state")
    wait_revision(dash, CAMPBELL_PLOT, rev, timeout=120_000)
    dash.wait_for_function("() => location.hash.includes('friction=steady-state')")
    tracks = [t for t in traces(dash, CAMPBELL_PLOT) if not t["name"].startswith(("order", "resonance"))]
    assert tracks and any(any(y is not None for y in t["y"]) for t in tracks)
    note = dash.locator(".view-orders .plot-grid > div:not(.plot-panel) .plot-note")
    assert "steady states at" in note.inner_text() and note.inner_text().count(" rpm (") == 3
    assert js_errors(dash) == []
