"""The Frequency response view in real chromium on the duffing preset (J = 0.01 kg·m², k = 400 N·m/rad,
k3 = 4e5 N·m/rad³, c = 0.1 N·m·s/rad, F = 0.5 N·m): run the harmonic-balance continuation as a job,
the branch has a dashed (unstable) middle part, two fold markers where the single-harmonic Duffing
result puts them (34.69 and 37.01 Hz, docs/continuation.md), two jump arrows at those folds, the
fold table, three coexisting solutions at a frequency between the folds, the units switch (° ↔ rad)
on the amplitude axis, and a friction preset refused in words that say what to use instead — the
view's multi-start search of the coexisting rig loops (job kind `coexisting-loops`), run here.

Writes docs/screenshots/frequency-response-duffing.png."""

from __future__ import annotations

import math
import pathlib

from browser_helpers import js_errors, open_view, set_field, wait_job, wait_revision

DOCS = pathlib.Path(__file__).resolve().parents[2] / "docs" / "screenshots"
VIEW = ".view-frequency-response"
PLOT = f"{VIEW} .plot-frequency-response .plot"
JOB = f"{VIEW} .job"

DATA = """(s) => (document.querySelector(s).data || []).map(t => ({name: t.name, dash: t.line && t.line.dash,
  meta: t.meta || null, x: Array.from(t.x || []), y: Array.from(t.y || [])}))"""


def _frequency_jobs(page) -> set:
    """Ids of the newest page of frequency-response jobs (newest first): the server is session-wide and
    other modules' tests submit jobs too, so a test counts the ids that are new."""
    return set(page.evaluate("async () => { const r = await fetch('/api/jobs'); const j = await r.json(); "
                             "return (j.jobs || j.items || j).filter(x => x.kind === 'frequency-response').map(x => x.id); }"))


def test_duffing_branch_folds_jumps_and_coexisting_solutions(dash):
    dash.set_viewport_size({"width": 1366, "height": 1000})
    open_view(dash, "frequency-response", "preset=duffing")
    before = _frequency_jobs(dash)
    rev = int(dash.evaluate(f"() => Number(document.querySelector('{PLOT}').dataset.revision || 0)"))
    # a double click starts one job, not two
    dash.locator(f"{VIEW} button", has_text="Run continuation").dblclick()
    wait_job(dash, JOB, "succeeded", timeout=60_000)
    wait_revision(dash, PLOT, rev)
    traces = dash.evaluate(DATA, PLOT)
    assert any(t["dash"] == "dash" for t in traces), "no dashed (unstable) segment"
    assert any(t["dash"] == "solid" for t in traces)
    folds = [t for t in traces if t["meta"] and t["meta"].get("folds")]
    assert len(folds) == 1 and len(folds[0]["x"]) == 2
    fx = sorted(folds[0]["x"])
    assert abs(fx[0] - 34.69) < 0.05 and abs(fx[1] - 37.01) < 0.05, fx
    jumps = [t for t in traces if t["meta"] and t["meta"].get("jump")]
    assert sorted(j["x"][0] for j in jumps) == fx   # the sweeps jump at the folds
    # amplitudes in degrees by default: the upper fold of the duffing is ≈ 0.0214 rad ≈ 1.23°
    assert abs(max(folds[0]["y"]) - math.degrees(0.02140)) < 0.02
    y_title = dash.evaluate(f"() => document.querySelector('{PLOT}').layout.yaxis.title.text")
    assert y_title.endswith("[°]"), y_title
    rows = dash.locator(f"{VIEW} .table-panel").last.locator("tbody tr")
    assert rows.count() == 2
    # coexisting solutions between the folds: three on the branch, the middle one unstable
    rev = int(dash.evaluate(f"() => Number(document.querySelector('{PLOT}').dataset.revision || 0)"))
    set_field(dash, "frequency-response", "at", "36")
    wait_revision(dash, PLOT, rev)
    sel = [t for t in dash.evaluate(DATA, PLOT) if t["meta"] and t["meta"].get("selected")]
    assert len(sel) == 1 and len(sel[0]["x"]) == 3
    states = dash.locator(f"{VIEW} .table-panel").first.locator("tbody tr td:last-child").all_text_contents()
    assert states == ["stable", "unstable", "stable"]
    dash.evaluate(f"() => {{ document.activeElement.blur(); document.querySelector('{VIEW} .view-head').scrollIntoView(); }}")
    dash.wait_for_timeout(300)
    dash.screenshot(path=str(DOCS / "frequency-response-duffing.png"))
    # the units switch: radians on the amplitude axis
    rev = int(dash.evaluate(f"() => Number(document.querySelector('{PLOT}').dataset.revision || 0)"))
    dash.select_option(".js-units-angle", "rad")
    wait_revision(dash, PLOT, rev)
    assert dash.evaluate(f"() => document.querySelector('{PLOT}').layout.yaxis.title.text").endswith("[rad]")
    dash.select_option(".js-units-angle", "°")
    # continue in a model parameter at a fixed frequency: the forcing F at 36 Hz (between the folds) has an
    # S-curve too, its two folds in F (the API test of the job checks the same)
    dash.select_option(f'{VIEW} .field[data-field="range"] select', "parameter")
    dash.select_option(f'{VIEW} .field[data-field="parameter"] select', "F")
    set_field(dash, "frequency-response", "from_value", "0.05")
    rev = int(dash.evaluate(f"() => Number(document.querySelector('{PLOT}').dataset.revision || 0)"))
    dash.locator(f"{VIEW} button", has_text="Run continuation").click()
    wait_revision(dash, PLOT, rev, timeout=60_000)
    dash.wait_for_function(f"() => document.querySelector('{PLOT}').layout.xaxis.title.text.startsWith('parameter F')", timeout=60_000)
    assert dash.evaluate(f"() => document.querySelector('{PLOT}').layout.xaxis.title.text") == "parameter F [N·m]"
    folds = [t for t in dash.evaluate(DATA, PLOT) if t["meta"] and t["meta"].get("folds")]
    assert len(folds) == 1 and len(folds[0]["x"]) == 2 and all(0.05 < x < 1.0 for x in folds[0]["x"])
    # one job per click: the double click above and this click made two
    assert len(_frequency_jobs(dash) - before) == 2
    assert js_errors(dash) == []


def test_a_friction_preset_is_refused_in_words(dash):
    open_view(dash, "frequency-response", "preset=arc-spring-5-mass")
    dash.locator(f"{VIEW} button", has_text="Run continuation").click()
    msg = dash.locator(f"{VIEW} .message").first
    msg.wait_for(state="visible", timeout=30_000)
    dash.wait_for_function(f"() => /harmonic balance cannot follow it/.test(document.querySelector('{VIEW}').textContent)", timeout=30_000)
    text = dash.locator(VIEW).inner_text()
    assert "friction" in text and "dmflab coexisting" in text
    # what it offers instead: every steady rig loop at ±5°, 20 Hz (the free angle makes several)
    loops = f"{VIEW} .plot-coexisting-loops .plot"
    dash.locator(f"{VIEW} button", has_text="Find coexisting loops").click()
    wait_job(dash, f"{VIEW} .fr-loops .job", "succeeded", timeout=60_000)
    dash.wait_for_function("(s) => (document.querySelector(s).data || []).length >= 2", arg=loops, timeout=30_000)
    names = dash.evaluate("(s) => document.querySelector(s).data.map(t => t.name)", loops)
    assert all(n.startswith("loop ") and "k_dyn" in n for n in names), names
    assert "depends on where it starts" in dash.locator(f"{VIEW} .fr-loops-note").inner_text()
    assert js_errors(dash) == []
