"""Schemathesis over the whole OpenAPI document against a real server on 127.0.0.1, every check on:
no 5xx, responses conform to their schemas, status codes and content types are documented, wrong
methods get 405, nothing is visible after DELETE (use_after_free), and positive data acceptance:
a request generated from the schema is accepted (2xx, or 401/403/404/409/429 — ids that do not
exist, a busy queue).

Positive data acceptance holds exactly on every operation but those in CROSS_FIELD: their requests
obey rules a JSON Schema cannot state (the rule is in the field's description and docs/api.md), so a
schema-valid request may rightly be refused with 422 naming the field and the rule. For those
operations, and only those, 422 counts as an accepted answer. Rules a schema can state are published
instead (`multipleOf` of the diagnosis bins, the JSON Schema bounds of every field, the presets an
analysis is defined for as a `oneOf` of their model schemas, "exactly one of dataset and csv" as a
`oneOf` of required fields); tests/api/test_schema_rules.py checks that each published rule and the
server's validation agree.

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

#: (method, path) -> the rules beyond the JSON Schema for which a schema-valid request gets 422.
#: Why each kind of rule is left here:
#: - an order or arithmetic between values ("to_rpm > from_rpm", "speeds strictly increasing",
#:   "speeds × amplitudes ≤ 12", "initial within low … high", a sample count set by `harmonics`): JSON
#:   Schema compares a value with constants only, never with another value of the instance;
#: - the estimated cost: computed from several fields and a cost learnt at run time;
#: - what exists on the server (dataset ids, the file's content), and Unicode categories in names (no
#:   portable pattern for category C*);
#: - names of the chosen preset (nodes, signals, parameters): expressible as one if/then per preset
#:   (`if model.preset = X then node ∈ nodes(X)`), not done yet: those fields are in the hysteresis,
#:   linear and sweep schemas, and the if/then blocks would repeat every preset's node list in each.
CROSS_FIELD = {
    ("POST", "/api/datasets"): "the file must parse as CSV or MDF4 with the chosen options and channels",
    ("PATCH", "/api/datasets/{dataset_id}"): "names without Unicode control, format, private or unassigned "
    "characters (category C*: no portable JSON Schema pattern)",
    ("POST", "/api/workspaces"): "names as for datasets; the dashboard state's names and ids",
    ("PUT", "/api/workspaces/{workspace_id}"): "as POST /api/workspaces",
    ("PATCH", "/api/workspaces/{workspace_id}"): "as POST /api/workspaces",
    ("POST", "/api/simulate"): "signal names of the chosen preset (GET /api/presets/{name}/signals); "
    "the estimated cost (422 too-much-work naming the job route)",
    ("POST", "/api/hysteresis"): "driven/held nodes of the chosen preset; speeds × amplitudes ≤ 12; the cost",
    ("POST", "/api/modes"): "amplitude_deg only with friction='equivalent'; nodes of the preset",
    ("POST", "/api/campbell"): "speeds strictly increasing; the cost",
    # the rig preset is in the schema (model: heavy-duty-rig only); left: a sample count that depends on
    # `harmonics` (time_s needs at least 4·harmonics + 2 samples: a bound on one field set by another
    # field's value, which JSON Schema cannot compute) and the estimated cost
    ("POST", "/api/rig/back-calculation"): "measurement.time_s has at least 4·harmonics + 2 samples; the cost",
    ("POST", "/api/jobs/hysteresis"): "speeds × amplitudes ≤ 60 loops; nodes of the preset",
    ("POST", "/api/jobs/dynamic-stiffness"): "pretwists × amplitudes ≤ 40 series; nodes of the preset",
    ("POST", "/api/jobs/calibration"): "each parameter's initial value within its low … high; names of the preset",
    # "exactly one of dataset and csv" is in the schema (oneOf); left: the content of the data (a dataset
    # id that exists and is the caller's, CSV text that parses as one of the three formats)
    ("POST", "/api/jobs/diagnose"): "the data's content: a dataset that exists, CSV in one of the formats",
    # engine-start: its presets are in the schema (model: a oneOf of the two presets): no rule left
    ("POST", "/api/jobs/observer"): "to_rpm > from_rpm; signals of the preset",
    ("POST", "/api/jobs/run-up"): "to_rpm > from_rpm; signals of the preset",
    ("POST", "/api/jobs/parameter-study"): "at least one factor; parameter names of the preset",
    ("POST", "/api/jobs/frequency-response"): "from_Hz < to_Hz, or a parameter of the preset with from_value < "
    "to_value within its rule",
    ("POST", "/api/jobs/coexisting-loops"): "driven/held nodes of the chosen preset",
}
#: schemathesis' own accepted answers of positive data (config/_checks.py) plus 422
_ACCEPTED = ["2xx", "3xx", "401", "403", "404", "409", "429", "5xx"]


def _config(tmp_path):
    """A schemathesis.toml: 422 is an accepted answer for CROSS_FIELD's operations only."""
    lines = []
    for (method, path), _why in sorted(CROSS_FIELD.items(), key=lambda kv: kv[0][1]):
        lines += [
            "[[operations]]",
            f'include-path = "{path}"',
            f'include-method = "{method}"',
            "checks.positive_data_acceptance.expected-statuses = "
            + "["
            + ", ".join(f'"{x}"' for x in [*_ACCEPTED, "422"])
            + "]",
            "",
        ]
    path = tmp_path / "schemathesis.toml"
    path.write_text("\n".join(lines))
    return path


def _run(exe, server, tmp_path, name, extra):
    cmd = [
        exe,
        "--config-file",
        str(_config(tmp_path)),
        "run",
        f"{server.url}/openapi.json",
        "--max-examples",
        "8",
        "--seed",
        "20261214",
        "--request-timeout",
        "30",
        "--report-junit-path",
        str(tmp_path / f"junit-{name}.xml"),
        "--no-color",
        *extra,
    ]
    try:
        out = subprocess.run(cmd, capture_output=True, text=True, timeout=BUDGET_S)
    except subprocess.TimeoutExpired as exc:
        text = exc.stdout.decode(errors="replace") if isinstance(exc.stdout, bytes) else (exc.stdout or "")
        pytest.fail(f"schemathesis ({name}) did not finish within {BUDGET_S} s:\n" + "\n".join(text.splitlines()[-40:]))
    tail = "\n".join(out.stdout.splitlines()[-60:])
    # the failing operations with their answers and curl lines come before the summary
    failures = (
        out.stdout[out.stdout.find("FAILURES") : out.stdout.find("SUMMARY")][:8000] if "FAILURES" in out.stdout else ""
    )
    assert out.returncode == 0, f"schemathesis ({name}) found failures:\n{failures}\n{tail}\n{out.stderr[-2000:]}"
    assert "Server error" not in out.stdout


def test_schemathesis_whole_api(live_server_factory, tmp_path):
    pytest.importorskip("schemathesis")
    exe = shutil.which("schemathesis", path=str(__import__("pathlib").Path(sys.executable).parent)) or shutil.which(
        "schemathesis"
    )
    assert exe, "schemathesis CLI not installed (test extra)"
    server = live_server_factory(
        tmp_path / "data",
        DMFLAB_MAX_QUEUED="4",
        DMFLAB_JOB_TIMEOUT_S="3",
        DMFLAB_SYNC_TIMEOUT_S="2",
        DMFLAB_ANALYSIS_WORKERS="2",
    ).start()
    _run(exe, server, tmp_path, "fuzzing", ["--phases", "examples,fuzzing,stateful"])
    skip = [a for p in EXPENSIVE for a in ("--exclude-path", p)]
    _run(exe, server, tmp_path, "coverage", ["--phases", "coverage", *skip])
