"""The containerised deployment, built and run for real: `.ci/container-check.sh`.

The script lints docker/Dockerfile (hadolint), validates docker/compose.yaml, makes a Debian base
image (mmdebstrap + podman import: no registry is reachable from these machines), builds the image,
runs it on 127.0.0.1, probes /api/health and POST /api/simulate, runs the compose file's Dask
scheduler and two workers, and removes everything again. Its log is kept in
artifacts/container-check.log; the timings are printed.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
SCRIPT = REPO / ".ci" / "container-check.sh"

pytestmark = pytest.mark.container


@pytest.mark.timeout(1800)
def test_container_build_run_and_probe(capsys):
    missing = [tool for tool in ("podman", "mmdebstrap") if shutil.which(tool) is None]
    if missing:
        pytest.skip(f"{' and '.join(missing)} not installed: the container check needs podman and mmdebstrap "
                    "(apt-get install podman mmdebstrap runc; .ci/run installs them)")
    env = dict(os.environ)
    # hadolint, check-jsonschema and compose-go live in the test environment's bin directory
    env["PATH"] = f"{Path(sys.executable).parent}{os.pathsep}{env.get('PATH', '')}"
    log = REPO / "artifacts" / "container-check.log"
    log.parent.mkdir(exist_ok=True)
    with log.open("w") as out:
        proc = subprocess.run(["bash", str(SCRIPT)], cwd=REPO, env=env, stdout=out, stderr=subprocess.STDOUT,
                              stdin=subprocess.DEVNULL, timeout=1750)
    text = log.read_text(errors="replace")
    summary = text[text.rfind("=== container-check timings ==="):] if "container-check timings" in text else text[-3000:]
    with capsys.disabled():
        print(f"\n{summary.rstrip()}\n(full log: {log.relative_to(REPO)})")
    assert proc.returncode == 0, f"container check failed (exit {proc.returncode}):\n{text[-6000:]}"
