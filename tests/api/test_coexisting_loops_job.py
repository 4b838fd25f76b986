"""Job `coexisting-loops`: every steady rig loop of the multi-start search (hysteresis.coexisting_loops,
docs/coexisting-solutions.md) through the API. The result equals the core's (the rig at the requested
speed, 0 rpm by default); every loop spans the prescribed twist ±amplitude and its reported area equals
the closed-contour integral ∮T dθ of its own points (shoelace formula, an independent computation),
which is ≥ 0 for a passive DMF; bad input is a 422 naming the field."""

from __future__ import annotations

import math

import pytest

from dmflab.analyses.hysteresis import coexisting_loops
from dmflab.models import build_preset

from .conftest import assert_problem, wait_job

ARC = {"preset": "arc-spring-5-mass"}


@pytest.fixture(scope="module")
def arc_result(client):
    body = {"model": ARC, "amplitude_deg": 5.0, "frequency_Hz": 20.0}
    r = client.post("/api/jobs/coexisting-loops", json=body)
    assert r.status_code == 202, r.text
    rec = wait_job(client, r.json()["id"], 120.0)
    assert rec["status"] == "succeeded", rec
    return client.get(f"/api/jobs/{rec['id']}/result").json()


def test_coexisting_loops_job_matches_the_core(arc_result):
    ref = coexisting_loops(build_preset("arc-spring-5-mass"), amplitude=math.radians(5.0), frequency=20.0, speed=0.0)
    got = arc_result["loops"]
    assert len(got) == len(ref) >= 2          # the free angle: more than one steady loop at ±5°, 20 Hz
    for g, r in zip(got, ref):
        assert g["stable"] == r.stable and g["neutral"] == r.neutral and g["starts"] == list(r.starts)
        assert g["torque_Nm"] == pytest.approx(list(r.torque), rel=1e-9, abs=1e-9)
        assert g["twist_deg"] == pytest.approx([math.degrees(x) for x in r.twist], rel=1e-9, abs=1e-9)
    assert arc_result["driven"] and arc_result["held"]


def test_each_loop_spans_the_prescribed_twist_and_its_area_is_the_contour_integral(arc_result):
    for lp in arc_result["loops"]:
        th = [math.radians(x) for x in lp["twist_deg"]]
        tq = lp["torque_Nm"]
        assert min(lp["twist_deg"]) == pytest.approx(-5.0, abs=1e-6) and max(lp["twist_deg"]) == pytest.approx(5.0, abs=1e-6)
        # ∮T dθ over one period, the sampled loop closed on itself (trapezoids of the polygon)
        n = len(th)
        area = sum(0.5 * (tq[i] + tq[(i + 1) % n]) * (th[(i + 1) % n] - th[i]) for i in range(n))
        assert abs(area) == pytest.approx(lp["metrics"]["loop_area_J"], rel=2e-2)
        assert lp["metrics"]["loop_area_J"] >= 0


@pytest.mark.parametrize("body, field", [
    ({"model": ARC, "amplitude_deg": 0, "frequency_Hz": 20.0}, "body.amplitude_deg"),
    ({"model": ARC, "amplitude_deg": 5.0, "frequency_Hz": 0}, "body.frequency_Hz"),
    ({"model": ARC, "amplitude_deg": 5.0}, "body.frequency_Hz"),
])
def test_coexisting_loops_validation(client, body, field):
    assert_problem(client.post("/api/jobs/coexisting-loops", json=body), 422, field)
