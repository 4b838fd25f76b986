"""`dmflab modes --friction equivalent --amplitude steady-state`: amplitudes per element from the
operating point's periodic steady state, reported in degrees with the steady state's kind; bad
combinations exit 2 naming the option."""

import json
import subprocess
import sys

import pytest


def run(*args, ok=True):
    p = subprocess.run([sys.executable, "-m", "dmflab.cli", *args], capture_output=True, text=True, timeout=300)
    if ok:
        assert p.returncode == 0, p.stderr
    return p


def test_modes_with_steady_state_amplitudes():
    """arc-spring-5-mass with a large 2nd order (T_2 = 400 N·m) at 1500 rpm: F1 sticks, the others slide,
    and the amplitudes used are the steady state's half ranges."""
    out = json.loads(
        run(
            "modes",
            "--model",
            "arc-spring-5-mass",
            "--set",
            "T_2=400",
            "--set",
            "T_mean=50",
            "--speed-rpm",
            "1500",
            "--friction",
            "equivalent",
            "--amplitude",
            "steady-state",
            "--f-max-hz",
            "200",
            "--json",
        ).stdout
    )
    ss = out["steady_state"]
    assert ss["kind"] == "periodic" and ss["measure"] == "half-range" and ss["speed_rpm"] == pytest.approx(1500)
    assert ss["elements"]["F1"]["stuck"] and not ss["elements"]["F5"]["stuck"]
    for name, amp in out["amplitudes_deg"].items():
        if not ss["elements"][name]["stuck"]:
            assert amp == pytest.approx(ss["elements"][name]["half_range_deg"])
    assert out["amplitudes_deg"]["F5"] > out["amplitudes_deg"]["F2"]


@pytest.mark.parametrize(
    "args, param",
    [
        (["--friction", "sliding", "--amplitude", "steady-state"], "--amplitude"),
        (["--friction", "equivalent", "--amplitude", "steady-state", "--amplitude-deg", "2"], "--amplitude-deg"),
        (
            ["--friction", "equivalent", "--amplitude-deg", "2", "--amplitude-measure", "first-harmonic"],
            "--amplitude-measure",
        ),
    ],
)
def test_bad_steady_state_options_exit_2_naming_the_option(args, param):
    p = run("modes", "--model", "arc-spring-5-mass", *args, "--json", ok=False)
    assert p.returncode == 2, p.stderr
    err = json.loads(p.stdout)["error"]
    assert err["parameter"] == param and err["rule"]
