import os
import pathlib

import numpy as np
import pytest

ARTIFACTS = pathlib.Path(os.environ.get("DMFLAB_ARTIFACTS", pathlib.Path(__file__).resolve().parents[1] / "artifacts"))


@pytest.fixture(scope="session")
def artifacts_dir():
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    return ARTIFACTS


def rms(x):
    return float(np.sqrt(np.mean(np.square(x))))


#: suites that skip themselves on a developer machine without the tool; in CI (DMFLAB_CI=1, set by
#: .ci/run after installing chromium, podman and mmdebstrap) such a skip would hide a broken set-up
_TOOL_SUITES = ("browser", "container", "frontend")
_TOOL_MISSING = ("not installed", "no chromium", "not importable")


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    outcome = yield
    report = outcome.get_result()
    if not (os.environ.get("DMFLAB_CI") and report.skipped):
        return
    suite = pathlib.Path(str(item.fspath)).parent.name
    reason = report.longrepr[-1] if isinstance(report.longrepr, tuple) else str(report.longrepr)
    # only skips for a missing tool: a test may still skip for a feature the server does not have yet
    if suite in _TOOL_SUITES and any(s in reason for s in _TOOL_MISSING):
        report.outcome = "failed"
        report.longrepr = f"CI requires the {suite} suite to run, but it was skipped: {reason}"
