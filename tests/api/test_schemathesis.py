"""Schemathesis over the whole OpenAPI document against a real server on 127.0.0.1: no 5xx, responses
conform to their schemas, status codes and content types are documented, wrong methods get 405.

One check is left out on purpose:
* positive_data_acceptance — some valid-looking requests are rightly refused with 422 for reasons a
  JSON Schema cannot state: an upload's file content, signal and node names that depend on the chosen
  preset, the product rule (speeds × amplitudes ≤ 12, samples × signals), a model the core rejects,
  and a synchronous request whose estimated cost sends it to its job route (422 too-much-work).
use_after_free runs: DELETE removes a job at once (a running one is cancelled first; cancel is
POST /api/jobs/{id}/cancel), so nothing is visible after it (issue 18 item 9).

Two runs, both bounded (short compute limits on the server):
1. every operation: explicit examples, fuzzing (8 examples per operation) and the stateful links;
2. the coverage phase (boundary values of every field) on every operation except the synchronous
   analyses whose cost the fuzzed model parameters make unbounded: a preset parameter at its hard
   bound (100× outside the plausible range) can make one period of a rig loop (hysteresis,
   back-calculation) or a Campbell sweep take minutes, which the server answers correctly — 422
   too-much-work after its 2 s limit, the worker stopped — but at one such answer every few seconds
   for the hundreds of boundary combinations of five presets' parameters, the run took well over
   half an hour on a loaded machine. Those operations get the fuzzing of run 1, boundary values
   included by chance.
"""

from __future__ import annotations

import shutil
import subprocess
import sys

import pytest

pytestmark = pytest.mark.slow

#: time budget of each run [s]
BUDGET_S = 600
EXPENSIVE = ["/api/hysteresis", "/api/rig/back-calculation", "/api/campbell"]


def _run(exe, server, tmp_path, name, extra):
    cmd = [exe, "run", f"{server.url}/openapi.json", "--max-examples", "8", "--seed", "20261214",
           "--request-timeout", "30", "--exclude-checks", "positive_data_acceptance",
           "--report-junit-path", str(tmp_path / f"junit-{name}.xml"), "--no-color", *extra]
    try:
        out = subprocess.run(cmd, capture_output=True, text=True, timeout=BUDGET_S)
    except subprocess.TimeoutExpired as exc:
        text = exc.stdout.decode(errors="replace") if isinstance(exc.stdout, bytes) else (exc.stdout or "")
        pytest.fail(f"schemathesis ({name}) did not finish within {BUDGET_S} s:\n" + "\n".join(text.splitlines()[-40:]))
    tail = "\n".join(out.stdout.splitlines()[-60:])
    assert out.returncode == 0, f"schemathesis ({name}) found failures:\n{tail}\n{out.stderr[-2000:]}"
    assert "Server error" not in out.stdout


def test_schemathesis_whole_api(live_server_factory, tmp_path):
    pytest.importorskip("schemathesis")
    exe = shutil.which("schemathesis", path=str(__import__("pathlib").Path(sys.executable).parent)) \
        or shutil.which("schemathesis")
    assert exe, "schemathesis CLI not installed (test extra)"
    server = live_server_factory(tmp_path / "data", DMFLAB_MAX_QUEUED="4", DMFLAB_JOB_TIMEOUT_S="3",
                                 DMFLAB_SYNC_TIMEOUT_S="2", DMFLAB_ANALYSIS_WORKERS="2").start()
    _run(exe, server, tmp_path, "fuzzing", ["--phases", "examples,fuzzing,stateful"])
    skip = [a for p in EXPENSIVE for a in ("--exclude-path", p)]
    _run(exe, server, tmp_path, "coverage", ["--phases", "coverage", *skip])
