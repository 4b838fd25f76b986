"""Workspaces, job history and datasets in real chromium against the real server: a saved workspace
reopens with its preset, parameters, view and view options; a double click on Run starts one job and a
reload reattaches to it; datasets are uploaded with a column mapping, renamed and deleted."""

from __future__ import annotations

import json
import pathlib
import urllib.request

import pytest
from browser_helpers import js_errors, open_view

ROOT = pathlib.Path(__file__).resolve().parents[2]
SHOTS = ROOT / "docs" / "screenshots"


def _api(server, path):
    with urllib.request.urlopen(server.url + path, timeout=30) as r:
        return json.loads(r.read())


def _panel(page, name):
    page.click(f'.js-worktools [data-panel="{name}"]')
    page.wait_for_selector(f'.js-worktools-panel[data-panel="{name}"]:not([hidden])')


def test_save_and_reopen_a_workspace(dash, server):
    page = dash
    open_view(page, "stiffness", "preset=arc-spring-5-mass&p.speed=1500&p.c_spring=640&amplitudes=5,30")
    # options of views that are not open: the observer's launch and the time view's duration
    page.evaluate(
        "() => { const c = window.__dmf.app.ctx; c.setOption('observer', 'from', 1100); c.setOption('time', 'duration', 0.3); }"
    )
    pin_id = page.evaluate("""async () => { const m = await import('/js/pins.js');
        const p = m.makePin({ view: 'stiffness', label: 'baseline', preset: 'arc-spring-5-mass', values: { speed: 1500 },
                              options: { amplitudes: [5, 30] }, figures: [], table: null });
        m.setPins([p]); return p.id; }""")
    _panel(page, "workspaces")
    page.fill(".js-ws-name", "arc spring 1500 rpm")
    page.click(".js-ws-save")
    page.wait_for_selector('.js-ws-list li[data-name="arc spring 1500 rpm"]')
    SHOTS.mkdir(parents=True, exist_ok=True)
    page.screenshot(path=str(SHOTS / "workspaces-panel.png"))
    saved = [w for w in _api(server, "/api/workspaces")["workspaces"] if w["name"] == "arc spring 1500 rpm"]
    assert len(saved) == 1
    state = _api(server, f"/api/workspaces/{saved[0]['id']}")["state"]
    assert state["preset"] == "arc-spring-5-mass" and state["view"] == "stiffness"
    assert state["parameters"] == {"speed": 1500, "c_spring": 640}
    assert state["view_options"]["stiffness"]["amplitudes"] == [5, 30]
    assert state["view_options"]["observer"]["from"] == 1100 and state["view_options"]["time"]["duration"] == 0.3
    assert [p["id"] for p in state["pins"]] == [pin_id]

    # somewhere else entirely, then reopen
    open_view(page, "model", "preset=driveline-4cyl")
    page.evaluate("async () => (await import('/js/pins.js')).setPins([])")
    _panel(page, "workspaces")
    with page.expect_navigation():
        page.click('.js-ws-list li[data-name="arc spring 1500 rpm"] .js-ws-open')
    page.wait_for_function("() => window.__dmf && window.__dmf.marks && window.__dmf.marks.ready")
    now = page.evaluate("() => window.__dmf.app.state()")
    assert now["view"] == "stiffness" and now["preset"] == "arc-spring-5-mass"
    assert now["params"] == {"speed": 1500, "c_spring": 640}
    assert now["options"]["amplitudes"] == [5, 30]
    # every view's options, not only the open one's: the observer's field shows the saved launch speed
    assert page.evaluate("() => window.__dmf.app.ctx.options('observer').from") == 1100
    assert page.evaluate("() => window.__dmf.app.ctx.options('time').duration") == 0.3
    page.evaluate("() => window.__dmf.app.show('observer', true)")
    assert page.locator('.view-observer .field[data-field="from_rpm"] input').input_value() == "1100"
    # taken once: a later reload starts the other views from their defaults again
    assert page.evaluate("() => sessionStorage.getItem('dmflab.workspace.view-options.v1')") is None
    assert page.evaluate("async () => (await import('/js/pins.js')).getPins().map(p => p.label)") == ["baseline"]
    assert js_errors(page) == []


@pytest.mark.slow
def test_double_click_runs_one_job_and_reload_reattaches(dash, server):
    page = dash
    # a simulation long enough to be a job and to be running still after a reload (cancelled at the end)
    open_view(page, "time", "preset=driveline-4cyl&duration=120&step=0.01")
    before = _api(server, "/api/jobs?limit=200")["page"]["total"]
    run = page.locator(".view-time button.btn-primary", has_text="Run").first
    run.dblclick()
    page.wait_for_function("() => (document.querySelector('.view-time .job') || {dataset: {}}).dataset.jobId")
    job_id = page.evaluate("() => document.querySelector('.view-time .job').dataset.jobId")
    page.wait_for_timeout(500)
    assert _api(server, "/api/jobs?limit=200")["page"]["total"] == before + 1  # one job for two clicks

    page.reload()
    page.wait_for_function("() => window.__dmf && window.__dmf.marks && window.__dmf.marks.ready")
    _panel(page, "jobs")
    page.wait_for_selector(f'.js-history tr[data-job-id="{job_id}"]')
    status = page.get_attribute(f'.js-history tr[data-job-id="{job_id}"]', "data-status")
    assert status in ("queued", "running")
    page.screenshot(path=str(SHOTS / "job-history.png"))
    page.click(".js-worktools-panel .close")
    # Run again after the reload: the same request follows the job already running, no new one
    page.locator(".view-time button.btn-primary", has_text="Run").first.click()
    page.wait_for_function(
        "(id) => (document.querySelector('.view-time .job') || {dataset: {}}).dataset.jobId === id",
        arg=job_id,
        timeout=30_000,
    )
    assert _api(server, "/api/jobs?limit=200")["page"]["total"] == before + 1
    req = urllib.request.Request(f"{server.url}/api/jobs/{job_id}/cancel", method="POST")
    urllib.request.urlopen(req, timeout=30).read()


def test_datasets_upload_with_mapping_rename_delete(dash, server, tmp_path):
    page = dash
    open_view(page, "hysteresis")
    csv = tmp_path / "rig run 7.csv"
    csv.write_text("zeit;verdrehwinkel [deg];moment [Nm];test\n0;0,0;0,0;1\n0,1;1,5;12,0;1\n0,2;3,0;25,5;2\n")
    _panel(page, "datasets")
    page.select_option(".js-ds-kind", "torsion_rig")
    page.set_input_files(".js-ds-file", str(csv))
    # the header is read before the upload: semicolon, the roles guessed from the German names
    page.wait_for_selector('.js-ds-roles select[data-role="angle"]')
    assert page.input_value(".js-ds-delim") == ";"
    assert page.input_value('.js-ds-roles select[data-role="angle"]') == "verdrehwinkel"
    assert page.input_value('.js-ds-roles select[data-role="torque"]') == "moment"
    page.click(".js-ds-upload")
    page.wait_for_selector('.js-ds-list li[data-name="rig run 7"]')
    assert "tests by test" in page.text_content('.js-ds-list li[data-name="rig run 7"]')
    ds = next(d for d in _api(server, "/api/datasets")["datasets"] if d["name"] == "rig run 7")
    assert ds["channels"]["angle"] == "verdrehwinkel" and ds["channels"]["torque"] == "moment"
    assert _api(server, f"/api/datasets/{ds['id']}/data")["columns"]["moment"] == [0.0, 12.0, 25.5]
    page.screenshot(path=str(SHOTS / "datasets-panel.png"))

    page.click('.js-ds-list li[data-name="rig run 7"] .js-ds-rename')
    page.fill('.js-ds-list input[aria-label="new dataset name"]', "rig run 7, 20 °C")
    page.press('.js-ds-list input[aria-label="new dataset name"]', "Enter")
    page.wait_for_selector('.js-ds-list li[data-name="rig run 7, 20 °C"]')
    assert _api(server, f"/api/datasets/{ds['id']}")["name"] == "rig run 7, 20 °C"

    page.once("dialog", lambda d: d.accept())
    page.click('.js-ds-list li[data-name="rig run 7, 20 °C"] .js-ds-delete')
    page.wait_for_selector('.js-ds-list li[data-name="rig run 7, 20 °C"]', state="detached")
    assert ds["id"] not in [d["id"] for d in _api(server, "/api/datasets")["datasets"]]
    assert js_errors(page) == []
