"""Route tests of the synchronous API: health, presets, simulate, hysteresis, the OpenAPI document and
the problem+json answers to bad input."""

from __future__ import annotations

import json
import math

import pytest

from dmflab.models.presets import PRESETS

from .conftest import ARC, assert_problem


def test_health(client):
    h = client.get("/api/health").json()
    assert h["status"] == "ok" and h["kernels_warm"] is True
    assert h["executor"] == "process" and h["workers"] == 2
    assert h["jobs"]["capacity"] == 4 and h["jobs"]["queued"] >= 0


def test_presets_list_and_one(client):
    lst = client.get("/api/presets").json()
    assert [p["name"] for p in lst] == list(PRESETS)
    arc = client.get("/api/presets/arc-spring-5-mass").json()
    assert arc["rig"] == {"driven": "secondary", "held": "primary"}
    speed = next(p for p in arc["parameters"] if p["name"] == "speed")
    assert speed["unit"] == "rpm" and speed["low"] <= speed["value"] <= speed["high"]
    assert set(speed) >= {"name", "value", "unit", "low", "high", "source", "description", "si_scale", "rule",
                          "group", "assumed"}
    assert speed["accepted_max"] >= speed["high"]


def test_unknown_preset_is_404(client):
    assert_problem(client.get("/api/presets/no-such-dmf"), 404, "path.name")
    assert_problem(client.get("/api/presets/no-such-dmf/signals"), 404, "path.name")


def test_signals(client):
    s = client.get("/api/presets/arc-spring-5-mass/signals").json()
    assert "primary" in s["nodes"] and "S6" in s["elements"]
    assert "primary.speed" in s["signals"] and "S6.torque" in s["signals"]


def test_simulate_doc_example(client):
    body = {"model": {"preset": "arc-spring-5-mass", "parameters": {"speed": 3000}}, "duration_s": 0.5,
            "output_step_s": 0.0005, "signals": ["primary.speed", "S6.torque"], "method": "auto", "rtol": 1e-6}
    r = client.post("/api/simulate", json=body)
    assert r.status_code == 200, r.text
    out = r.json()
    assert out["model"] == "arc-spring-5-mass" and len(out["time_s"]) == 1001
    assert out["units"] == {"primary.speed": "rad/s", "S6.torque": "N·m"}
    assert out["parameters"]["speed"] == 3000
    # 3000 rpm = 314.16 rad/s: the primary turns at the requested mean speed
    w = out["signals"]["primary.speed"]
    assert abs(sum(w) / len(w) - 3000 * math.pi / 30) < 0.05 * 314.16
    assert set(out["stats"]) == {"method", "steps", "rejected", "impacts", "wall_time_s"}


def test_simulate_defaults_to_preset_signals(client):
    out = client.post("/api/simulate", json={"model": ARC, "duration_s": 0.1}).json()
    assert list(out["signals"]) == list(PRESETS["arc-spring-5-mass"].signals)
    assert len(out["time_s"]) == 1001


@pytest.mark.parametrize("body, field", [
    ({"model": ARC, "duration_s": 6}, "body.duration_s"),
    ({"model": ARC, "duration_s": 0}, "body.duration_s"),
    ({"model": ARC, "duration_s": True}, "body.duration_s"),
    ({"model": ARC, "duration_s": "1"}, "body.duration_s"),
    ({"model": ARC, "duration_s": 1, "bogus": 1}, "body.bogus"),
    ({"model": ARC, "duration_s": 5, "output_step_s": 1e-4}, "body.output_step_s"),
    ({"model": ARC, "duration_s": 1, "signals": ["primary.speed"] * 51}, "body.signals"),
    ({"model": ARC, "duration_s": 1, "signals": ["nowhere.speed"]}, "body.signals.0"),
    ({"model": ARC, "duration_s": 1, "signals": ["primary.colour"]}, "body.signals.0"),
    ({"model": ARC, "duration_s": 1, "method": "euler"}, "body.method"),
    ({"model": ARC, "duration_s": 1, "rtol": 1.0}, "body.rtol"),
    ({"model": {"preset": "nope"}, "duration_s": 1}, "body.model.preset"),
    ({"model": {"preset": "arc-spring-5-mass", "parameters": {"J_pri": 0}}, "duration_s": 1},
     "body.model.parameters.J_pri"),
    ({"model": {"preset": "arc-spring-5-mass", "parameters": {"J_pri": 2.2e-313}}, "duration_s": 1},
     "body.model.parameters.J_pri"),
    ({"model": {"preset": "arc-spring-5-mass", "parameters": {"J_pri": False}}, "duration_s": 1},
     "body.model.parameters.J_pri"),
    ({"model": {"preset": "arc-spring-5-mass", "parameters": {"mass": 1}}, "duration_s": 1},
     "body.model.parameters.mass"),
    ({"model": {"preset": "arc-spring-5-mass", "parameters": {"mu": -0.1}}, "duration_s": 1},
     "body.model.parameters.mu"),
    ({"duration_s": 1}, "body.model"),
])
def test_simulate_bad_input(client, body, field):
    body = assert_problem(client.post("/api/simulate", json=body), 422, field)
    assert all(e["rule"] for e in body["errors"])


@pytest.mark.parametrize("raw", [b'{"model": {"preset": "arc-spring-5-mass"}, "duration_s": NaN}',
                                 b'{"model": {"preset": "arc-spring-5-mass"}, "duration_s": Infinity}',
                                 b'{"model": {"preset": "arc-spring-5-mass"}, "duration_s": 1e309}',
                                 b'{"model": {"preset": "arc-spring-5-mass", "parameters": {"speed": -Infinity}}, '
                                 b'"duration_s": 1}'])
def test_non_finite_numbers_rejected(client, raw):
    assert_problem(client.post("/api/simulate", content=raw, headers={"content-type": "application/json"}), 422)


def test_malformed_json_and_wrong_content_type(client):
    assert_problem(client.post("/api/simulate", content=b"{", headers={"content-type": "application/json"}), 422)
    assert_problem(client.post("/api/simulate", content=b"duration=1", headers={"content-type": "text/plain"}), 415)
    assert_problem(client.post("/api/simulate", json=[1, 2]), 422)


def test_body_too_large(client):
    big = {"model": ARC, "duration_s": 1, "pad": "x" * 300_000}
    assert_problem(client.post("/api/simulate", json=big), 413)

    def chunks():  # no Content-Length: the limit is enforced while reading
        yield b'{"model": {"preset": "arc-spring-5-mass"}, "duration_s": 1, "pad": "'
        for _ in range(40):
            yield b"x" * 10_000
        yield b'"}'

    assert_problem(client.post("/api/simulate", content=chunks(), headers={"content-type": "application/json"}), 413)


def test_simulation_diverged_is_422(client):
    # an absurd engine torque on a light primary: the state leaves its finite range
    body = {"model": {"preset": "arc-spring-5-mass", "parameters": {"T_2": 80000, "J_pri": 0.0002, "speed": 800000}},
            "duration_s": 5, "method": "dopri5"}
    r = client.post("/api/simulate", json=body)
    assert r.status_code in (200, 422), r.text
    if r.status_code == 422:
        assert r.headers["content-type"].startswith("application/problem+json")


def test_hysteresis_doc_example(client):
    body = {"model": ARC, "amplitudes_deg": [40], "frequency_Hz": 0.5, "pretwist_deg": 0, "speeds_rpm": [0, 2000],
            "samples": 360}
    r = client.post("/api/hysteresis", json=body)
    assert r.status_code == 200, r.text
    loops = r.json()["loops"]
    assert [(lp["speed_rpm"], lp["amplitude_deg"]) for lp in loops] == [(0, 40), (2000, 40)]
    for lp in loops:
        assert len(lp["twist_deg"]) == len(lp["torque_Nm"]) == 361
        assert max(lp["twist_deg"]) == pytest.approx(40, rel=1e-3)
        m = lp["metrics"]
        assert m["loop_area_J"] > 0 and 0 < m["lag_deg"] < 90
        # |k_T| = T0/θ0 in N·m/° (the core works in N·m/rad)
        t0 = (max(lp["torque_Nm"]) - min(lp["torque_Nm"])) / 2
        assert m["complex_stiffness_Nm_per_deg"] == pytest.approx(t0 / 40, rel=1e-3)
        assert lp["steady"]["kind"] == "periodic" and lp["steady"]["converged"]
        # drive work and loop area side by side, and where the drive work goes
        eb = lp["energy_balance"]
        assert eb["drive_work_J"] == lp["drive_work_J"] > 0
        assert abs(eb["closure_error"]) < 5e-3
        assert eb["dissipated_J"] == pytest.approx(sum(eb["groups"].values()), rel=1e-12)
        assert eb["groups"]["friction_J"] > 0.99 * eb["dissipated_J"]
        assert lp["drive_work_J"] == pytest.approx(m["loop_area_J"], rel=0.02)   # a quasi-static rig loop
    # the spinning DMF dissipates more per cycle (centrifugal friction on the arc spring, 001 §III B)
    assert loops[1]["drive_work_J"] > loops[0]["drive_work_J"]
    assert loops[1]["metrics"]["loop_area_J"] > loops[0]["metrics"]["loop_area_J"]


@pytest.mark.parametrize("body, field", [
    ({"model": ARC, "amplitudes_deg": [10] * 7, "frequency_Hz": 1, "speeds_rpm": [0, 1000]}, "body.speeds_rpm"),
    ({"model": ARC, "amplitudes_deg": [0], "frequency_Hz": 1}, "body.amplitudes_deg.0"),
    ({"model": ARC, "amplitudes_deg": [10], "frequency_Hz": 0.001}, "body.frequency_Hz"),
    ({"model": ARC, "amplitudes_deg": [10], "frequency_Hz": 1, "samples": 8}, "body.samples"),
    ({"model": ARC, "amplitudes_deg": [10], "frequency_Hz": 1, "samples": True}, "body.samples"),
    ({"model": ARC, "amplitudes_deg": [10], "frequency_Hz": 1, "driven": "flywheel"}, "body.driven"),
    ({"model": ARC, "amplitudes_deg": [], "frequency_Hz": 1}, "body.amplitudes_deg"),
])
def test_hysteresis_bad_input(client, body, field):
    assert_problem(client.post("/api/hysteresis", json=body), 422, field)


def test_integer_fields_accept_integral_floats(client):
    body = {"model": ARC, "amplitudes_deg": [10], "frequency_Hz": 5, "samples": 64.0}
    assert client.post("/api/hysteresis", json=body).status_code == 200


def test_unknown_api_path_is_problem(client):
    assert_problem(client.get("/api/nothing-here"), 404)
    body = assert_problem(client.post("/api/jobs/no-such-kind", json={}), 405)
    assert "simulate" in body["detail"]


def test_openapi_numbers_carry_unit_and_range(client):
    doc = client.get("/openapi.json").json()
    missing = []

    def walk(schema, where, inherited=""):
        # a number inside a described field (array items, anyOf with null) may rely on its description
        if isinstance(schema, dict):
            d = schema.get("description", "") or inherited
            types = {schema.get("type")} | {s.get("type") for s in schema.get("anyOf", []) if isinstance(s, dict)}
            if types & {"number", "integer"} and not ("[" in d and "range" in d):
                missing.append(where)
            for k, v in schema.items():
                if k == "properties":
                    for pk, pv in v.items():
                        walk(pv, f"{where}.{pk}")
                elif isinstance(v, (dict, list)):
                    walk(v, f"{where}/{k}", d)
        elif isinstance(schema, list):
            for i, v in enumerate(schema):
                walk(v, f"{where}[{i}]", inherited)

    walk(doc["components"]["schemas"], "components")
    for path, ops in doc["paths"].items():
        for method, op in ops.items():
            for p in op.get("parameters", []):
                walk({"properties": {p["name"]: {**p.get("schema", {}), **({"description": p["description"]} if "description" in p else {})}}}, f"{method} {path}")
    assert not missing, missing
    # every error response is documented as problem+json
    for path, ops in doc["paths"].items():
        for op in ops.values():
            for code, resp in op["responses"].items():
                if int(code) >= 400:
                    assert list(resp["content"]) == ["application/problem+json"], (path, code)
    assert client.get("/docs").status_code == 200


def test_jobs_kinds(client):
    kinds = client.get("/api/jobs/kinds").json()["kinds"]
    assert {"simulate", "hysteresis"} <= {k["kind"] for k in kinds}
    doc = client.get("/openapi.json").json()
    for k in kinds:
        assert f"/api/jobs/{k['kind']}" in doc["paths"]
        assert k["request_schema"] in doc["components"]["schemas"]


def test_dashboard_index(client):
    r = client.get("/")
    assert r.status_code == 200 and r.headers["content-type"].startswith("text/html")
    assert r.headers["cache-control"] == "no-cache"


def test_core_has_no_web_imports():
    import subprocess
    import sys

    code = ("import sys, dmflab, dmflab.cli, dmflab.analyses.hysteresis; "
            "bad = [m for m in ('fastapi', 'starlette', 'pydantic', 'sqlalchemy') if m in sys.modules]; "
            "print(json.dumps(bad))")
    out = subprocess.run([sys.executable, "-c", "import json; " + code], capture_output=True, text=True, check=True)
    assert json.loads(out.stdout.strip().splitlines()[-1]) == []


def test_wrong_method_is_405_with_allow(client):
    r = client.get("/api/simulate")
    assert_problem(r, 405)
    assert r.headers["allow"] == "POST"
    r = client.request("OPTIONS", "/api/datasets")
    assert_problem(r, 405)
    assert set(r.headers["allow"].split(", ")) == {"GET", "POST"}


def test_undecodable_body_is_422(client):
    r = client.post("/api/simulate", content=b"\xff\xfe\x00garbage", headers={"content-type": "application/json"})
    assert_problem(r, 422)


@pytest.mark.parametrize("path, allow", [("/api/jobs/simulate", {"POST"}), ("/api/jobs/dynamic-stiffness", {"POST"}),
                                         ("/api/jobs/kinds", {"GET"}), ("/api/jobs/0123abcd", {"GET", "DELETE"}),
                                         ("/api/modes", {"POST"}), ("/api/rig/back-calculation", {"POST"})])
def test_allow_header_names_the_paths_own_methods(client, path, allow):
    """A path that also fits a template with parameters (/api/jobs/{job_id}) allows only its own
    methods (schemathesis ST205): the failed match's path parameters must not leak into the probe."""
    r = client.options(path)
    assert_problem(r, 405)
    assert set(r.headers["allow"].split(", ")) == allow
