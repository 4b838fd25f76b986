"""The `dmflab` command: every analysis prints one JSON object; bad input exits 2 naming the
parameter (issues 2 and 3)."""

import json
import subprocess
import sys

import pytest


def run(*args, ok=True):
    p = subprocess.run([sys.executable, "-m", "dmflab.cli", *args], capture_output=True, text=True, timeout=300)
    if ok:
        assert p.returncode == 0, p.stderr
    return p


def test_models_json_lists_presets_with_metadata():
    out = json.loads(run("models", "--json").stdout)
    names = {m["name"] for m in out["models"]}
    assert {"arc-spring-5-mass", "heavy-duty-sliding-shoe", "heavy-duty-rig", "equivalent-fractional",
            "driveline-4cyl"} <= names
    p = out["models"][0]["parameters"][0]
    assert {"name", "value", "unit", "low", "high", "source"} <= set(p)


def test_simulate_json():
    out = json.loads(run("simulate", "--model", "arc-spring-5-mass", "--set", "speed=2000", "--duration", "0.05",
                         "--signals", "primary.speed,S6.torque", "--json").stdout)
    assert len(out["time_s"]) == len(out["signals"]["primary.speed"]) == 1001
    assert out["parameters"]["speed"] == 2000


@pytest.mark.parametrize("args, param", [
    (["--set", "J_pri=-1"], "J_pri"),
    (["--set", "no_such=1"], "no_such"),
    (["--set", "mu=nan"], "mu"),
    (["--set", "speed=800deg"], "speed"),
])
def test_bad_parameters_exit_2_naming_the_parameter(args, param):
    p = run("simulate", "--model", "arc-spring-5-mass", "--duration", "0.01", *args, "--json", ok=False)
    assert p.returncode == 2
    err = json.loads(p.stdout)["error"]
    assert err["parameter"] == param and err["rule"]


def test_analysis_commands_print_json():
    loop = json.loads(run("hysteresis", "--model", "arc-spring-5-mass", "--amplitude-deg", "30", "--frequency-hz", "2",
                          "--speed-rpm", "0,2000", "--json").stdout)
    assert len(loop["loops"]) == 2 and loop["loops"][1]["metrics"]["loop_area_J"] > 0
    modes = json.loads(run("modes", "--model", "driveline-4cyl", "--json").stdout)
    assert modes["modal_frequencies_Hz"] and len(modes["damped_frequencies_Hz"]) == len(modes["modal_frequencies_Hz"])
    ds = json.loads(run("dynamic-stiffness", "--model", "equivalent-fractional", "--frequencies-hz", "2,10,20",
                        "--amplitudes-deg", "2.5", "--json").stdout)
    assert ds["method"] == "receptance" and len(ds["k_dyn_Nm_per_deg"][0][0]) == 3   # linear preset: fast path
    ot = json.loads(run("order-track", "--model", "heavy-duty-sliding-shoe", "--speeds-rpm", "350:450:50",
                        "--signals", "primary.angle - secondary.angle", "--json").stdout)
    assert len(ot["speeds_rpm"]) == 3
