"""Issue 4 items 1, 4, 5 on driveline-4cyl: the 003 resonance finding, calibration on the input shaft
with validation on the ring gear, and the Table 2 factorial mode study."""

from concurrent.futures import ProcessPoolExecutor

import numpy as np
import pytest

import dmflab
from dmflab.calibration.driveline import (calibrate_and_validate, driveline_tracks, factorial_mode_study,
                                          resonance_near)

pytestmark = pytest.mark.slow
SPEEDS = np.linspace(800, 2000, 25)       # the part of 003's 800-4000 rpm sweep around 1250 rpm


@pytest.fixture(scope="module")
def pool():
    with ProcessPoolExecutor(2, initializer=dmflab.warmup) as ex:
        yield ex


@pytest.mark.parametrize("scale, load, expected", [
    # 003 §5: the calibrated model resonates near 1250 rpm at high load — not reproduced since the preset
    # carries the nonlinear pendulum absorber (issue 15: no 2nd-order resonance at any scale or load; the
    # bump existed only with a linear, exactly tuned, unlimited absorber; docs/gallery.md 003 rows) ...
    (3.4, "high", False),
    (3.4, "low", False),      # ... but not at low load,
    (1.0, "high", False),     # the nominal model does not,
    (1.5, "high", False),     # nor do scale factors below about 2
])
def test_003_second_order_resonance_near_1250_rpm(pool, scale, load, expected):
    tr = driveline_tracks({"stiff_scale": scale}, speeds_rpm=SPEEDS, loads={load: {"low": 0.2, "high": 0.4}[load]},
                          pickups=("input_shaft", "ring_gear"), executor=pool)
    for pickup in ("input_shaft", "ring_gear"):
        found = resonance_near(tr.normalised(load, pickup), window=(1150.0, 1350.0))
        assert found["resonance"] is expected, (pickup, found, np.round(tr.amplitude_rpm[(load, pickup)], 2))


def test_executor_gives_the_serial_tracks(pool):
    sp = np.array([900.0, 1500.0, 2500.0])
    serial = driveline_tracks({}, speeds_rpm=sp, loads={"low": 0.2}, pickups=("ring_gear",))
    parallel = driveline_tracks({}, speeds_rpm=sp, loads={"low": 0.2}, pickups=("ring_gear",), executor=pool)
    assert np.allclose(serial.amplitude_rpm[("low", "ring_gear")], parallel.amplitude_rpm[("low", "ring_gear")],
                       rtol=1e-9)


def test_calibrate_on_input_shaft_validate_on_ring_gear(pool):
    sp = np.linspace(900, 1700, 9)
    measured = driveline_tracks({"stiff_scale": 3.4}, speeds_rpm=sp, pickups=("input_shaft", "ring_gear"),
                                executor=pool)
    rep = calibrate_and_validate(measured, parameters={"stiff_scale": (1.0, 5.0)}, x0={"stiff_scale": 2.5},
                                 executor=pool, scan_points=6, max_nfev=4)
    assert rep.calibration_before == pytest.approx(1.0)          # 003: φ = 1 for the nominal model
    assert rep.validation_before == pytest.approx(1.0)
    assert rep.calibration_after < 0.5
    assert rep.validation_after < 1.0                            # the other pickup improves too
    assert rep.parameters["stiff_scale"][1] == pytest.approx(3.4, rel=0.15)
    d = rep.as_dict()
    assert d["objective"]["validation"]["after"] == rep.validation_after


def test_factorial_mode_study_main_effects():
    st = factorial_mode_study()
    assert st.frequencies.shape[0] == 8
    eff = st.effects
    # 003 §4: the arc-spring stiffness dominates the DMF (second torsional) mode ...
    dmf_mode = int(np.argmax(np.abs(eff["arc_spring_stiffness"])))
    assert abs(eff["arc_spring_stiffness"][dmf_mode]) > 2 * abs(eff["input_shaft_stiffness"][dmf_mode])
    # ... and the gearbox input-shaft stiffness the highest torsional mode
    top = st.frequencies.shape[1] - 1
    assert abs(eff["input_shaft_stiffness"][top]) > abs(eff["arc_spring_stiffness"][top])
    # every frequency rises with stiffness (no factor softens a mode)
    for k in ("arc_spring_stiffness", "input_shaft_stiffness", "driveshaft_stiffness"):
        assert np.all(eff[k] > -0.5), (k, eff[k])
