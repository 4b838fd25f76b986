"""`dmflab modes` / `dmflab campbell`: the three named frequencies, the friction state
with twist amplitudes in degrees, and bad friction options exit 2 naming the option."""

import json
import subprocess
import sys

import pytest


def run(*args, ok=True):
    p = subprocess.run([sys.executable, "-m", "dmflab.cli", *args], capture_output=True, text=True, timeout=300)
    if ok:
        assert p.returncode == 0, p.stderr
    return p


def test_modes_equivalent_with_per_element_amplitude():
    out = json.loads(run("modes", "--model", "arc-spring-5-mass", "--speed-rpm", "2000", "--friction", "equivalent",
                         "--amplitude-deg", "20", "--element-amplitude", "seal=5", "--json").stdout)
    assert out["friction"] == "equivalent"
    assert out["amplitudes_deg"]["seal"] == pytest.approx(5) and out["amplitudes_deg"]["F1"] == pytest.approx(20)
    modal, damped = out["modal_frequencies_Hz"], out["damped_frequencies_Hz"]
    assert len(modal) == len(damped) == len(out["damping_ratios"]) and all(d <= m for d, m in zip(damped, modal))
    assert any(30 < f < 35 for f in modal)          # the DMF mode survives at 20° (friction slips)


def test_campbell_sliding_names_its_frequencies():
    out = json.loads(run("campbell", "--model", "arc-spring-5-mass", "--speeds-rpm", "1000,2000", "--friction",
                         "sliding", "--json").stdout)
    assert "modal_frequencies_Hz" in out and "damped_frequencies_Hz" in out and "frequencies_Hz" not in out
    assert all("modal_frequency_Hz" in c for c in out["crossings"])


@pytest.mark.parametrize("args, param", [
    (["--friction", "equivalent"], "--amplitude-deg"),
    (["--friction", "sliding", "--amplitude-deg", "2"], "--amplitude-deg"),
    (["--friction", "equivalent", "--element-amplitude", "F1"], "--element-amplitude"),
    (["--friction", "equivalent", "--amplitude-deg", "2", "--element-amplitude", "S2=3"], "--element-amplitude"),
    (["--friction", "equivalent", "--element-amplitude", "F1=0"], "--element-amplitude"),
    (["--friction", "equivalent", "--amplitude-deg", "-2"], "--amplitude-deg"),
])
def test_bad_friction_options_exit_2_naming_the_option(args, param):
    p = run("modes", "--model", "arc-spring-5-mass", *args, "--json", ok=False)
    assert p.returncode == 2, p.stderr
    err = json.loads(p.stdout)["error"]
    assert err["parameter"] == param and err["rule"]
