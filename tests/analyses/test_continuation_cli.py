"""`dmflab frequency-response` prints the contract's JSON: branches with points {frequency_Hz, amplitude,
stable} and folds {frequency_Hz, amplitude}; bad input is an error naming the option."""

import json

import pytest

from dmflab.cli import main


def _run(capsys, *argv):
    rc = main(["frequency-response", *argv, "--json"])
    return rc, json.loads(capsys.readouterr().out)


def test_duffing_contract(capsys):
    rc, out = _run(capsys, "--model", "duffing", "--signal", "rotor.angle", "--from-hz", "25", "--to-hz", "45",
                   "--continuation", "--harmonics", "3")
    assert rc == 0
    assert isinstance(out["branches"], list) and len(out["branches"]) == 1
    pts = out["branches"][0]["points"]
    assert {"frequency_Hz", "amplitude", "stable"} <= set(pts[0])
    assert pts[0]["frequency_Hz"] == pytest.approx(25.0) and pts[-1]["frequency_Hz"] == pytest.approx(45.0)
    assert any(not p["stable"] for p in pts) and isinstance(pts[0]["stable"], bool)
    folds = sorted(out["folds"], key=lambda f: f["frequency_Hz"])
    assert len(folds) == 2 and {"frequency_Hz", "amplitude"} <= set(folds[0])
    # the single-harmonic folds are 34.685 and 36.981 Hz; 3 harmonics move them by < 0.1 Hz
    assert folds[0]["frequency_Hz"] == pytest.approx(34.685, abs=0.1)
    assert folds[1]["frequency_Hz"] == pytest.approx(36.981, abs=0.1)
    assert 0.02 < max(p["amplitude"] for p in pts) < 0.023       # [rad]


def test_plain_sweep_has_no_folds_and_jumps(capsys):
    rc, out = _run(capsys, "--model", "duffing", "--signal", "spring.torque", "--from-hz", "30", "--to-hz", "40",
                   "--points", "51", "--harmonics", "3")
    assert rc == 0 and out["method"] == "sweep" and out["folds"] == []
    amp = [p["amplitude"] for p in out["branches"][0]["points"]]
    assert len(amp) == 51
    assert min(b / a for a, b in zip(amp, amp[1:])) < 0.5        # the jump down past the upper fold


@pytest.mark.parametrize("argv, parameter", [
    (["--model", "duffing", "--signal", "rotor.nope", "--from-hz", "25", "--to-hz", "45"], "signal"),
    (["--model", "duffing", "--signal", "rotor.angle", "--from-hz", "45", "--to-hz", "25"], "--from-hz"),
    (["--model", "duffing", "--signal", "rotor.angle"], "--from-hz"),
    (["--model", "duffing", "--signal", "rotor.angle", "--parameter", "zz", "--from-value", "1", "--to-value", "2"],
     "--parameter"),
    (["--model", "duffing", "--signal", "rotor.angle", "--parameter", "c", "--from-value", "-1", "--to-value", "2"],
     "c"),
    (["--model", "arc-spring-5-mass", "--signal", "primary.angle", "--from-hz", "20", "--to-hz", "40",
      "--speed-rpm", "1000"], "--speed-rpm"),
])
def test_bad_input_names_the_option(capsys, argv, parameter):
    rc, out = _run(capsys, *argv)
    assert rc == 2 and out["error"]["parameter"] == parameter


def test_non_smooth_model_names_its_elements_and_shooting(capsys):
    rc, out = _run(capsys, "--model", "arc-spring-5-mass", "--signal", "primary.angle", "--from-hz", "20",
                   "--to-hz", "40")
    assert rc == 2 and out["error"]["type"] == "ModelError"
    assert "F1" in out["error"]["message"] and "shooting" in out["error"]["message"]
