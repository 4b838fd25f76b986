"""Schemathesis over the whole OpenAPI document against a real server on 127.0.0.1: no 5xx, responses
conform to their schemas, status codes and content types are documented, wrong methods get 405.

Two checks are left out on purpose:
* positive_data_acceptance — some valid-looking requests are rightly refused with 422 for reasons a
  JSON Schema cannot state: an upload's file content, signal and node names that depend on the chosen
  preset, the product rule (speeds × amplitudes ≤ 12, samples × signals), a model the core rejects.
* use_after_free — docs/api.md: DELETE of a queued or running job cancels it and returns the record
  (status "cancelled"); only a second DELETE removes it. The record being visible is the contract.
Bounded: a handful of examples per operation, short compute limits on the server.
"""

from __future__ import annotations

import shutil
import subprocess
import sys

import pytest

pytestmark = pytest.mark.slow


def test_schemathesis_whole_api(live_server_factory, tmp_path):
    pytest.importorskip("schemathesis")
    exe = shutil.which("schemathesis", path=str(__import__("pathlib").Path(sys.executable).parent)) \
        or shutil.which("schemathesis")
    assert exe, "schemathesis CLI not installed (test extra)"
    server = live_server_factory(tmp_path / "data", DMFLAB_MAX_QUEUED="4", DMFLAB_JOB_TIMEOUT_S="3",
                                 DMFLAB_SYNC_TIMEOUT_S="2", DMFLAB_ANALYSIS_WORKERS="2").start()
    cmd = [exe, "run", f"{server.url}/openapi.json", "--max-examples", "8", "--seed", "20261214",
           "--request-timeout", "30", "--exclude-checks", "positive_data_acceptance,use_after_free",
           "--report-junit-path", str(tmp_path / "junit.xml"), "--no-color"]
    out = subprocess.run(cmd, capture_output=True, text=True, timeout=240)
    tail = "\n".join(out.stdout.splitlines()[-60:])
    assert out.returncode == 0, f"schemathesis found failures:\n{tail}\n{out.stderr[-2000:]}"
    assert "Server error" not in out.stdout
