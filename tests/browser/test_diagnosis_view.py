"""The Diagnosis view for a test-rig engineer: upload the shipped rig tests, say the model
already has Coulomb friction, run the diagnosis, and read the verdict, the named effect with its parameters
and a loop per test — with no raw objects, null, undefined or NaN anywhere in the view's text.

The finished view is also kept as docs/screenshots/diagnosis-view.png (1440×900)."""

from __future__ import annotations

import json
import pathlib
import re

import pytest

from browser_helpers import js_errors, open_view, traces, wait_traces

pytestmark = [pytest.mark.browser, pytest.mark.timeout(300)]

ROOT = pathlib.Path(__file__).resolve().parents[2]
SRC = ROOT / "examples" / "diagnosis" / "rig_tests_hidden_effect.csv"
PLOT = ".view-diagnosis .plot-diagnosis .plot"
LEAKS = re.compile(r"\[object Object\]|\bnull\b|\bundefined\b|\bNaN\b")


def test_rig_engineer_diagnoses_the_shipped_example(dash, server, tmp_path):
    truth = json.loads(SRC.with_suffix(".truth.json").read_text())
    dash.set_viewport_size({"width": 1440, "height": 900})
    csv = tmp_path / "rig-diagnosis.csv"
    csv.write_bytes(SRC.read_bytes())
    open_view(dash, "diagnosis")
    # the baseline choice is the server's effect vocabulary
    vocab = json.loads(server.get("/api/diagnosis/vocabulary"))
    boxes = ".view-diagnosis fieldset[data-field=baseline] input[type=checkbox]"
    dash.wait_for_function("([s, n]) => document.querySelectorAll(s).length === n", arg=[boxes, len(vocab["effects"])])
    assert dash.eval_on_selector_all(boxes, "els => els.map(e => e.value)") == [e["name"] for e in vocab["effects"]]

    dash.locator(".view-diagnosis .upload input[type=file]").set_input_files(str(csv))
    assert dash.locator(".view-diagnosis .upload select[data-field=kind]").input_value() == "torsion_rig"
    dash.locator(".view-diagnosis .upload button", has_text="Upload").click()
    dash.wait_for_function("() => document.querySelector('.view-diagnosis select[data-field=dataset]').value !== ''", timeout=30_000)
    # before the diagnosis: the measured loop of one test, twist from the angle column (not the pretwist)
    dash.wait_for_function("(s) => (document.querySelector(s).data || []).some(t => /^measured/.test(t.name))", arg=PLOT)
    m = traces(dash, PLOT)[0]
    assert len(set(round(x, 3) for x in m["x"] if x is not None)) > 50 and m["n"] == 625

    dash.locator(".view-diagnosis fieldset[data-field=baseline] input[value=coulomb_friction]").check()
    dash.wait_for_function("() => location.hash.includes('baseline=coulomb_friction')")
    with dash.expect_request(lambda r: r.url.endswith("/api/jobs/diagnose") and r.method == "POST") as req:
        dash.locator(".view-diagnosis .btn-primary", has_text="Diagnose").click()
    body = json.loads(req.value.post_data)
    assert body["baseline"] == ["coulomb_friction"] and body["kind"] == "torsion_rig" and "model" not in body

    summary = dash.locator(".view-diagnosis .diag-summary")
    summary.wait_for(state="visible", timeout=240_000)
    # the hidden effect is named, with its parameter, unit and interval
    step1 = dash.locator('.view-diagnosis .diag-step[data-step="1"]')
    assert step1.get_attribute("data-named") == truth["hidden"] == "centrifugal_friction"
    assert "centrifugal_friction" in summary.inner_text()
    param = step1.locator('.param-list li[data-key="centrifugal_friction.torque_at_1000rpm_Nm"]').inner_text()
    assert re.search(r"= 1\.6\d* ± [\d.e-]+ N·m · 95 % interval", param), param
    # the verdict
    verdict = dash.locator(".view-diagnosis .diag-summary .verdict").inner_text().strip()
    assert verdict in ("explained", "partly explained", "not explained"), verdict
    assert dash.locator(".view-diagnosis .verdict-text").inner_text().strip()
    # the ranking table names the winner
    assert "centrifugal_friction ✓ named" in dash.locator(".view-diagnosis .diag-ranking").inner_text()

    # a loop per test: pick one, then the small multiple of all 16
    tests = dash.eval_on_selector_all(".view-diagnosis select[data-field=test] option", "els => els.map(e => e.value)")
    assert tests[0] == "all" and len(tests) == 17 and tests[5] == "T05"
    dash.select_option(".view-diagnosis select[data-field=test]", "T05")
    dash.wait_for_function("(s) => { const el = document.querySelector(s); return el.layout && el.layout.title && /^T05/.test(el.layout.title.text); }", arg=PLOT)
    assert [t["name"] for t in traces(dash, PLOT)] == ["measured", "baseline (calibrated)", "with the named effects"]
    dash.wait_for_function("() => location.hash.includes('test=T05')")
    lay = dash.evaluate("(s) => document.querySelector(s).layout.xaxis.title.text", PLOT)
    assert lay == "twist θ [°]"
    dash.select_option(".view-diagnosis select[data-field=test]", "all")
    wait_traces(dash, PLOT, 48)
    assert len({t["name"] for t in traces(dash, PLOT)}) == 3

    shown = dash.locator(".view-diagnosis").inner_text()
    assert LEAKS.findall(shown) == [], [ln for ln in shown.splitlines() if LEAKS.search(ln)]
    assert js_errors(dash) == []

    # the screenshot of the finished view, one test shown, for docs/
    dash.select_option(".view-diagnosis select[data-field=test]", "T14")
    dash.wait_for_function("(s) => /^T14/.test((document.querySelector(s).layout.title || {}).text || '')", arg=PLOT)
    dash.evaluate("() => window.scrollTo(0, 0)")
    out = ROOT / "docs" / "screenshots"
    out.mkdir(parents=True, exist_ok=True)
    dash.screenshot(path=str(out / "diagnosis-view.png"), full_page=False)
    # and the loops of the test below it
    dash.locator(".view-diagnosis .plot-diagnosis").scroll_into_view_if_needed()
    dash.evaluate("() => document.querySelector('.view-diagnosis .plot-diagnosis').scrollIntoView({block: 'start'})")
    dash.screenshot(path=str(out / "diagnosis-view-loops.png"), full_page=False)
