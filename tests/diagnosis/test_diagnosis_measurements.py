"""Measurement formats of the workflow: reduction and errors naming row and column."""

import math

import numpy as np
import pytest

from dmflab.diagnosis.measurements import (
    detect_kind,
    read_dynamic_stiffness,
    read_order_tracks,
    read_rig_tests,
    robust_noise,
)
from dmflab.errors import MeasurementError

HEADER = "test_id,speed_rpm,pretwist_deg,amplitude_deg,frequency_Hz,time_s,angle_deg,torque_Nm\n"


def rig_csv(tests=(("A", 0.0, 0.0, 10.0, 1.0),), cycles=2.0, n=400, noise=0.5, seed=0):
    rng = np.random.default_rng(seed)
    rows = [HEADER]
    for tid, rpm, th0, a, f in tests:
        t = np.linspace(0.0, cycles / f, n, endpoint=False) + 0.0123
        ang = th0 + a * np.sin(2 * math.pi * f * t)
        tq = 8.0 * ang + 5.0 * np.sign(np.cos(2 * math.pi * f * t)) + rng.normal(0, noise, n)
        rows += [
            f"{tid},{rpm},{th0},{a},{f},{t[j]:.6f},{ang[j] + rng.normal(0, 0.01):.5f},{tq[j]:.4f}\n" for j in range(n)
        ]
    return "".join(rows)


def test_reduction_recovers_loop_and_noise():
    d = read_rig_tests(rig_csv(n=2000, noise=0.5), bins=64)
    t = d.tests[0]
    assert t.amplitude_deg == pytest.approx(10.0, abs=0.01) and t.cycles == pytest.approx(2.0, abs=0.01)
    assert t.torque_noise == pytest.approx(0.5, rel=0.15)  # the loop and its friction jumps do not count
    assert t.angle_noise == pytest.approx(0.01, rel=0.2)
    assert d.tests[0].counts.sum() <= 2000 and np.all(t.counts > 0)


def test_robust_noise_white():
    y = np.sin(np.linspace(0, 20, 5000)) * 100 + np.random.default_rng(1).normal(0, 2.0, 5000)
    assert robust_noise(y) == pytest.approx(2.0, rel=0.05)


@pytest.mark.parametrize(
    "edit, row, column, msg",
    [
        (lambda s: s.replace("torque_Nm", "torque"), 1, None, "missing column"),
        (lambda s: s.replace("\nA,0.0,0.0,10.0,1.0,0.0", "\nA,0.0,0.0,10.0,1.0,zero", 1), 2, "time_s", "not a number"),
        (lambda s: _nth_line(s, 5, lambda l: l.replace("A,0.0,", "A,100.0,", 1)), 5, "speed_rpm", "changes speed_rpm"),
        (
            lambda s: _nth_line(s, 7, lambda l: ",".join(l.split(",")[:5] + ["0.0"] + l.split(",")[6:])),
            7,
            "time_s",
            "time must increase",
        ),
    ],
)
def test_rig_errors_name_row_and_column(edit, row, column, msg):
    with pytest.raises(MeasurementError, match=msg) as ei:
        read_rig_tests(edit(rig_csv()))
    assert ei.value.row == row and ei.value.column == column


def _nth_line(text, n, fn):
    lines = text.split("\n")
    lines[n - 1] = fn(lines[n - 1])
    return "\n".join(lines)


def test_less_than_one_cycle_names_first_row_of_the_test():
    text = (
        rig_csv(tests=(("A", 0.0, 0.0, 10.0, 1.0),))
        + rig_csv(tests=(("B", 0.0, 0.0, 10.0, 1.0),), cycles=0.8)[len(HEADER) :]
    )
    with pytest.raises(MeasurementError, match="'B' covers 0.8 cycles") as ei:
        read_rig_tests(text)
    assert ei.value.row == 402 and ei.value.column == "time_s"


def test_bins_rule():
    from dmflab.errors import ParameterError

    with pytest.raises(ParameterError, match="multiple of 4"):
        read_rig_tests(rig_csv(), bins=30)


def test_dynamic_table_errors_and_replicate_noise():
    good = "frequency_Hz,pretwist_deg,amplitude_deg,k_dyn_Nm_per_deg,lag_deg\n" + "".join(
        f"{f},0,5,{8 + 0.08 * s},{5 + 0.3 * s}\n" for f in (1, 2, 5) for s in (-1, 1)
    )
    tb = read_dynamic_stiffness(good)
    assert "replicates" in tb.noise_source and tb.lag_std[0] == pytest.approx(0.3 * math.sqrt(2), rel=1e-6)
    with pytest.raises(MeasurementError) as ei:
        read_dynamic_stiffness(good.replace("\n5,0,5,", "\n5,0,x,", 1))
    assert ei.value.column == "amplitude_deg" and ei.value.row == 6
    with pytest.raises(MeasurementError) as ei:
        read_dynamic_stiffness(good.replace("k_dyn_Nm_per_deg", "k"))
    assert ei.value.row == 1
    with pytest.raises(MeasurementError, match=r"\[0, 90\]") as ei:
        read_dynamic_stiffness(good.replace(",5.3\n", ",95\n", 1))
    assert ei.value.column == "lag_deg"


def test_order_tracks_reader_and_kind_detection():
    text = "load,signal,order,speed_rpm,amplitude\n0.4,secondary.speed,2,1500,3.1\n0.4,secondary.speed,2,-5,3.0\n"
    with pytest.raises(MeasurementError) as ei:
        read_order_tracks(text)
    assert ei.value.row == 3 and ei.value.column == "speed_rpm"
    assert detect_kind(text) == "order_tracks"
    assert detect_kind(rig_csv()) == "torsion_rig"
    assert (
        detect_kind("frequency_Hz,pretwist_deg,amplitude_deg,k_dyn_Nm_per_deg,lag_deg\n1,0,5,8,5\n")
        == "dynamic_stiffness"
    )
    with pytest.raises(MeasurementError, match="cannot tell"):
        detect_kind("a,b\n1,2\n")


def test_order_tracks_need_a_preset_and_no_baseline():
    from dmflab.diagnosis import diagnose
    from dmflab.errors import ParameterError

    text = "load,signal,order,speed_rpm,amplitude\n0.4,secondary.speed,2,1500,3.1\n"
    with pytest.raises(ParameterError, match="--model"):
        diagnose(text)
    with pytest.raises(ParameterError, match="baseline is the preset"):
        diagnose(text, model="driveline-4cyl", baseline="viscous_damping")
