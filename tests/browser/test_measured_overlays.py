"""Measured data in the analysis views, in real chromium against the real server: a CSV uploaded through a
view's picker with its columns mapped to roles (names no guess matches), the per-test picker, and the
overlay trace drawn from the mapped columns in the plot's units (radians converted to degrees, or left in
radians under the units switch; rad/s to rpm, ms to s)."""

from __future__ import annotations

import math
import pathlib

import pytest
from browser_helpers import HYST_PLOT, TIME_PLOT, js_errors, open_view, traces

ROOT = pathlib.Path(__file__).resolve().parents[2]
SHOTS = ROOT / "docs" / "screenshots"


def _measured(page, plot):
    return [t for t in traces(page, plot) if (t["name"] or "").startswith("measured:")]


def _wait_measured(page, plot, name_part, n, timeout=30_000):
    page.wait_for_function(
        """([s, part, n]) => { const el = document.querySelector(s);
             return el && (el.data || []).some(t => (t.name || '').startsWith('measured:') && t.name.includes(part) && (t.y || []).length === n); }""",
        arg=[plot, name_part, n],
        timeout=timeout,
    )


def test_loops_overlay_mapped_columns_per_test_and_units(dash, tmp_path):
    page = dash
    # two rig tests: 40 and 30 samples of a 30° (0.5236 rad) loop, torque 10 N·m per degree of twist
    rows = []
    peak = {}  # largest |twist| of each run [rad], as written
    for run, n in ((1, 40), (2, 30)):
        for i in range(n):
            th = (0.2 + 0.3 * (run - 1)) * math.sin(2 * math.pi * i / n)
            rows.append(f"{i / n:.4f},{th:.6f},{10 * math.degrees(th):.4f},{run}")
            peak[run] = max(peak.get(run, 0), abs(round(th, 6)))
    csv = tmp_path / "rig-two-runs.csv"
    csv.write_text("t [s],phi [rad],M [N·m],run\n" + "\n".join(rows) + "\n")
    open_view(page, "hysteresis")
    page.set_input_files(".view-hysteresis .upload input[type=file]", str(csv))
    # the header is read before the upload: "phi" and "M" match no name guess, so the engineer maps them
    page.wait_for_selector(".view-hysteresis .js-picker-roles select[data-role=angle]")
    page.select_option(".view-hysteresis .js-picker-roles select[data-role=angle]", "phi")
    page.select_option(".view-hysteresis .js-picker-roles select[data-role=torque]", "M")
    page.locator(".view-hysteresis .upload button", has_text="Upload").click()
    # several tests: the per-test picker shows them, and the first is drawn
    page.wait_for_selector('.view-hysteresis .field[data-field="dataset_test"]:not([hidden])')
    options = page.locator('.view-hysteresis select[data-field="dataset_test"] option').all_inner_texts()
    assert options == ["all rows", "run 1", "run 2"]
    _wait_measured(page, HYST_PLOT, "rig-two-runs run 1", 40)
    m = _measured(page, HYST_PLOT)
    assert len(m) == 1 and m[0]["mode"] == "markers"
    # twist in degrees from radians; torque as given
    assert max(abs(x) for x in m[0]["x"]) == pytest.approx(math.degrees(peak[1]), rel=1e-9)
    assert all(abs(y - 10 * x) < 0.01 for x, y in zip(m[0]["x"], m[0]["y"]))
    page.select_option('.view-hysteresis select[data-field="dataset_test"]', "2")
    _wait_measured(page, HYST_PLOT, "rig-two-runs run 2", 30)
    m = _measured(page, HYST_PLOT)
    assert max(abs(x) for x in m[0]["x"]) == pytest.approx(math.degrees(peak[2]), rel=1e-9)
    page.wait_for_function(
        f"() => (document.querySelector('{HYST_PLOT}').data || []).length >= 3"
    )  # two loops + measured
    SHOTS.mkdir(parents=True, exist_ok=True)
    page.locator(".view-hysteresis .plot-hysteresis").scroll_into_view_if_needed()
    page.screenshot(path=str(SHOTS / "measured-overlay-loops.png"))
    # the units switch: the measured twist follows the axis into radians
    page.evaluate("async () => (await import('/js/units.js')).setUnitPrefs({ angle: 'rad' })")
    page.wait_for_function(f"""() => {{ const el = document.querySelector('{HYST_PLOT}');
        const t = (el.data || []).find(t => (t.name || '').startsWith('measured:'));
        return t && Math.max(...Array.from(t.x).map(Math.abs)) < 1; }}""")
    m = _measured(page, HYST_PLOT)
    assert max(abs(x) for x in m[0]["x"]) == pytest.approx(peak[2], rel=1e-9)
    assert "[rad]" in page.evaluate(f"() => document.querySelector('{HYST_PLOT}').layout.xaxis.title.text")
    page.evaluate("async () => (await import('/js/units.js')).setUnitPrefs({ angle: '°' })")
    assert js_errors(page) == []


def test_time_view_overlays_a_mapped_speed_in_rpm(dash, tmp_path):
    page = dash
    n = 50
    csv = tmp_path / "bench-speed.csv"
    csv.write_text("time [ms],w2 [rad/s]\n" + "".join(f"{10 * i},{100 + i}\n" for i in range(n)))
    open_view(page, "time")
    page.set_input_files(".view-time .upload input[type=file]", str(csv))
    page.wait_for_selector(".view-time .js-picker-roles select[data-role=speed]")
    assert page.eval_on_selector(".view-time .js-picker-roles select[data-role=time]", "s => s.value") == "time"
    page.select_option(".view-time .js-picker-roles select[data-role=speed]", "w2")
    page.locator(".view-time .upload button", has_text="Upload").click()
    _wait_measured(page, TIME_PLOT, "bench-speed w2 [rpm]", n, timeout=60_000)
    m = [t for t in _measured(page, TIME_PLOT) if "bench-speed" in t["name"]][0]
    assert m["x"][1] == pytest.approx(0.01)  # ms → s
    assert m["y"][0] == pytest.approx(100 * 30 / math.pi, rel=1e-9)  # rad/s → rpm
    assert page.locator('.view-time .field[data-field="dataset_test"]').is_hidden()  # one test: no test picker
    # deleted in the top bar's Datasets panel: the view's picker and its overlay follow
    page.on("dialog", lambda d: d.accept())
    page.click('.js-worktools [data-panel="datasets"]')
    page.locator('.js-ds-list li[data-name="bench-speed"] .js-ds-delete').click()
    page.wait_for_function(
        "(s) => !(document.querySelector(s).data || []).some(t => (t.name || '').includes('bench-speed'))",
        arg=TIME_PLOT,
        timeout=10_000,
    )
    assert page.eval_on_selector('.view-time select[data-field="dataset"]', "s => s.value") == ""
    assert js_errors(page) == []


def test_orders_view_analyses_a_measured_run_up(dash, tmp_path):
    """A run-up (time and speed mapped, 1200 → 1800 rpm in 1 s) with a torque of 3 N·m at order 2: the
    view computes its order tracks in the angle domain and draws order 2 at 3 N·m against speed."""
    page = dash
    fs, dur, n0, n1 = 2000, 1.0, 1200.0, 1800.0
    w0, alpha = n0 * math.pi / 30, (n1 - n0) * math.pi / 30 / dur
    lines = []
    for i in range(int(dur * fs) + 1):
        t = i / fs
        phi = w0 * t + 0.5 * alpha * t * t
        lines.append(f"{t:.5f},{n0 + (n1 - n0) * t / dur:.4f},{3 * math.cos(2 * phi) + 0.5 * math.cos(phi):.6f}")
    csv = tmp_path / "runup.csv"
    csv.write_text("time,n [rpm],Tq [N·m]\n" + "\n".join(lines) + "\n")
    open_view(page, "orders", "orders=1,2")
    page.set_input_files(".view-orders .upload input[type=file]", str(csv))
    page.wait_for_selector(".view-orders .js-picker-roles select[data-role=speed]")
    page.select_option(".view-orders .js-picker-roles select[data-role=speed]", "n")
    page.locator(".view-orders .upload button", has_text="Upload").click()
    plot = ".view-orders .plot-grid.two > .plot-panel .plot"
    page.wait_for_function(
        "(s) => (document.querySelector(s).data || []).some(t => (t.name || '').includes('runup Tq order 2'))",
        arg=plot,
        timeout=30_000,
    )
    m = {t["name"]: t for t in _measured(page, plot)}
    o2, o1 = m["measured: runup Tq order 2"], m["measured: runup Tq order 1"]
    assert o2["mode"] == "markers" and len(o2["x"]) >= 4
    assert all(n0 < x < n1 for x in o2["x"])
    assert all(abs(y - 3) < 0.02 for y in o2["y"]) and all(abs(y - 0.5) < 0.02 for y in o1["y"])
    assert "[N·m]" in page.evaluate(f"() => document.querySelector('{plot}').layout.yaxis.title.text")
    assert "computed here from the measured run-up" in page.locator(".view-orders .measured-note").inner_text()
    assert js_errors(page) == []


def test_stiffness_view_reduces_measured_loops_per_frequency(dash, tmp_path):
    """Three rig loops of a Kelvin–Voigt element (k = 12 N·m/°, c = 0.05 N·m·s/°) at 1, 2 and 4 Hz, one per
    run: the view computes k_dyn = k and tan ψ = 2πf·c/k from each and draws them against frequency."""
    page = dash
    k, c = 12.0, 0.05
    lines = []
    for run, f in enumerate((4.0, 1.0, 2.0), start=1):
        w = 2 * math.pi * f
        for i in range(120):
            t = 2.0 / f * i / 120
            th = 20 * math.sin(w * t)
            lines.append(f"{t:.6f},{th:.6f},{k * th + c * 20 * w * math.cos(w * t):.6f},{run}")
    csv = tmp_path / "kv-loops.csv"
    csv.write_text("time [s],twist [deg],torque [N·m],run\n" + "\n".join(lines) + "\n")
    open_view(page, "stiffness")
    page.set_input_files(".view-stiffness .upload input[type=file]", str(csv))
    page.wait_for_selector(".view-stiffness .js-picker-roles select[data-role=angle]")
    page.select_option(".view-stiffness .upload select[data-field=kind]", "torsion_rig")
    page.locator(".view-stiffness .upload button", has_text="Upload").click()
    plot = ".view-stiffness .plot"
    page.wait_for_function(
        "(s) => (document.querySelector(s).data || []).some(t => t.name === 'measured: kv-loops (lag)')",
        arg=plot,
        timeout=30_000,
    )
    m = {t["name"]: t for t in _measured(page, plot)}
    kd, lag = m["measured: kv-loops"], m["measured: kv-loops (lag)"]
    assert kd["x"] == pytest.approx([1, 2, 4], abs=0.01)  # sorted by frequency, estimated from the crossings
    assert kd["y"] == pytest.approx([k] * 3, rel=2e-3)
    assert lag["y"] == pytest.approx([math.degrees(math.atan(2 * math.pi * f * c / k)) for f in (1, 2, 4)], abs=0.05)
    assert "3 measured loops" in page.locator(".view-stiffness .measured-note").inner_text()
    assert js_errors(page) == []


@pytest.mark.slow
def test_text_test_labels_and_a_thinned_dataset_say_what_they_are(dash, tmp_path):
    # a bench log with a text test column ("warm", "cold") and more rows than the overlay reads (the
    # pickers ask for 20 000): the tests are named by their text, and the view says the data is thinned
    page = dash
    n = 12_000  # per test; 24 000 rows in all
    lines = ["time [s],w2 [rpm],case"]
    for case, w0 in (("warm", 1000), ("cold", 2000)):
        lines += [f"{i * 1e-3:.3f},{w0 + (i % 100)},{case}" for i in range(n)]
    csv = tmp_path / "bench-cases.csv"
    csv.write_text("\n".join(lines) + "\n")
    open_view(page, "time")
    page.set_input_files(".view-time .upload input[type=file]", str(csv))
    page.wait_for_selector(".view-time .js-picker-roles select[data-role=speed]")
    page.select_option(".view-time .js-picker-roles select[data-role=speed]", "w2")
    page.locator(".view-time .upload button", has_text="Upload").click()
    page.wait_for_selector('.view-time .field[data-field="dataset_test"]:not([hidden])', timeout=60_000)
    options = page.locator('.view-time select[data-field="dataset_test"] option').all_inner_texts()
    assert options == ["all rows", "case warm", "case cold"]
    page.wait_for_function(
        "(s) => (document.querySelector(s).data || []).some(t => (t.name || '').includes('bench-cases case warm'))",
        arg=TIME_PLOT,
        timeout=60_000,
    )
    warn = page.locator(".view-time .ds-thinned")
    assert warn.is_visible()
    assert "20,000 of 24,000 rows" in warn.inner_text()
    # the overlay is the warm test's rows only (its speeds 1000…1099 rpm; the cold test's start at 2000)
    m = [t for t in _measured(page, TIME_PLOT) if "bench-cases" in t["name"]][0]
    assert m["n"] > 1000 and 1000 <= min(m["y"]) and max(m["y"]) <= 1099
    picker = page.locator(".view-time .dataset-picker")
    picker.scroll_into_view_if_needed()
    picker.screenshot(path=str(SHOTS / "measured-text-tests-thinned.png"))
    # a dataset within the limit: no warning
    page.select_option('.view-time select[data-field="dataset"]', "")
    assert warn.is_hidden()
    assert js_errors(page) == []
