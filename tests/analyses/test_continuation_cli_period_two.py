"""`dmflab frequency-response --continuation --period-two`: the period-2 branches born at the period
doublings come out as their own branches (period 2, label "period 2"), on a model with doublings —
the centrifugal pendulum absorber with a fluctuating carrier speed of
test_continuation_period_two_model.py, registered as a preset for the test only."""

import json

import pytest
from test_continuation_period_two_model import cpva_model

from dmflab.cli import main
from dmflab.models.parameters import Preset
from dmflab.models.presets import PRESETS


@pytest.fixture
def cpva_preset(monkeypatch):
    preset = Preset(
        name="cpva-parametric-test",
        title="test",
        source="test",
        description="test",
        parameters=(),
        builder=lambda p: cpva_model(),
    )
    monkeypatch.setitem(PRESETS, preset.name, preset)
    return preset.name


def _run(capsys, *argv):
    rc = main(["frequency-response", *argv, "--json"])
    return rc, json.loads(capsys.readouterr().out)


def test_period_two_branches_in_the_cli(capsys, cpva_preset):
    rc, out = _run(
        capsys,
        "--model",
        cpva_preset,
        "--signal",
        "absorber.twist",
        "--from-hz",
        "26",
        "--to-hz",
        "38",
        "--continuation",
        "--period-two",
        "--harmonics",
        "3",
    )
    assert rc == 0
    assert [b["period"] for b in out["branches"]] == [1, 2, 2]
    assert [b["label"] for b in out["branches"]] == ["period 1", "period 2", "period 2"]
    pds = sorted(x["frequency_Hz"] for x in out["branches"][0]["bifurcations"] if x["kind"] == "period_doubling")
    starts = sorted(b["points"][0]["frequency_Hz"] for b in out["branches"][1:])
    assert starts == pytest.approx(pds, abs=2e-3)  # each period-2 branch starts at its doubling
    # one stable (from the lower edge) and one unstable (from the upper edge) period-2 branch
    stab = {
        round(b["points"][0]["frequency_Hz"], 1): [p["stable"] for p in b["points"][1:]] for b in out["branches"][1:]
    }
    lo, hi = sorted(stab)
    assert all(stab[lo]) and not any(stab[hi])


def test_period_two_needs_continuation(capsys):
    rc, out = _run(
        capsys, "--model", "duffing", "--signal", "rotor.angle", "--from-hz", "25", "--to-hz", "45", "--period-two"
    )
    assert rc == 2 and out["error"]["parameter"] == "--period-two"


def test_no_doubling_says_so(capsys):
    rc, out = _run(
        capsys,
        "--model",
        "duffing",
        "--signal",
        "rotor.angle",
        "--from-hz",
        "25",
        "--to-hz",
        "45",
        "--continuation",
        "--period-two",
        "--harmonics",
        "1",
    )
    assert rc == 0 and len(out["branches"]) == 1 and out["branches"][0]["period"] == 1
    assert any("no period doubling" in n for n in out["notes"])
