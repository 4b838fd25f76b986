"""Rig back-calculation round trip (000 §3.1, eqs 2–8), universal-joint kinematics, and the torque
observer of 001 §VI (eqs 18a–d)."""

import math

import numpy as np
import pytest

from dmflab.analyses.observer import launch_demo, torque_observer
from dmflab.analyses.order_tracking import least_squares_orders
from dmflab.analyses.rig import rig_back_calculation, universal_joint_speed
from dmflab.analyses.steady_state import periodic_steady_state
from dmflab.models import Inertia, Model, Spring, build_preset, get_preset
from dmflab.models.excitations import TorqueSeries
from dmflab.solvers.assembly import assemble
from dmflab.solvers.simulate import simulate


def test_back_calculation_round_trips_on_simulated_rig():
    """Steady state of heavy-duty-rig (lightly damped shafts): from the torque meter and the primary
    speed alone, eqs 2–8 give back the simulated torque-meter, joint and propeller-shaft motion
    (2nd order within 0.1 %, 4th within 1 %; the residue is the shafts' damping, which eqs 2–8
    neglect)."""
    over = {"speed": 800, "zeta_rig": 0.003}
    model = build_preset("heavy-duty-rig", over)
    # 1024 samples per revolution: the cap contacts' restituting impacts put sharp
    # steps into the primary speed, which eqs 2–8 differentiate; at 256 samples the 4th order of the
    # joint angle came out 2.9 % off, at 1024 0.3 %
    ss = periodic_steady_state(assemble(model), 2 * math.pi / model.speed, tol=1e-5, samples=1024,
                               observe=["k_tm.torque", "primary.speed"])
    assert ss.kind == "periodic"
    p = get_preset("heavy-duty-rig").si_values(over)
    t = ss.time[:-1]
    bc = rig_back_calculation(t, ss.signal("k_tm.torque")[:-1], ss.signal("primary.speed")[:-1], mean_speed=model.speed,
                              j_tm=p["j_tm"], k_fw1=p["k_fw1"], k_tm=p["k_tm"], j_prop=p["j_prop"], k_prop=p["k_prop"])
    for sim, est in ((ss.signal("tm.angle")[:-1], bc.phi_tm), (ss.signal("prop.angle")[:-1], bc.phi_prop),
                     (ss.signal("joint.angle")[:-1], bc.phi_joint), (ss.signal("k_prop.torque")[:-1], bc.tau_prop)):
        a_sim, ph_sim, _ = least_squares_orders(t, sim, speed=model.speed, orders=(2.0, 4.0))
        a_est, ph_est, _ = least_squares_orders(t, est, speed=model.speed, orders=(2.0, 4.0))
        assert a_est[0] == pytest.approx(a_sim[0], rel=1e-3)
        assert ph_est[0] == pytest.approx(ph_sim[0], abs=1e-3)
        assert a_est[1] == pytest.approx(a_sim[1], rel=1e-2)


def test_universal_joint_output_speed():
    beta = math.radians(12)
    th = np.linspace(0, 2 * math.pi, 361)
    w = universal_joint_speed(np.full(th.shape, 100.0), beta, input_angle=th)
    assert w.max() == pytest.approx(100 / math.cos(beta), rel=1e-12)
    assert w.min() == pytest.approx(100 * math.cos(beta), rel=1e-12)


def test_observer_converges_on_its_linear_plant():
    """The plant is eq 18's own model: the estimate reaches the true torques after each step."""
    Jp, Js, c = 0.1, 0.01, 500.0
    t_tab = np.linspace(0, 2, 2001)
    Te = np.where(t_tab < 1.0, 50.0, 120.0)
    Tc = np.where(t_tab < 0.5, 40.0, 100.0)
    m = Model(name="lin", inertias=(Inertia(name="primary", inertia=Jp), Inertia(name="secondary", inertia=Js)),
              elements=(Spring(name="k", a="secondary", b="primary", stiffness=c),),
              torques=(TorqueSeries(node="primary", time=tuple(t_tab), torque=tuple(Te)),
                       TorqueSeries(node="secondary", time=tuple(t_tab), torque=tuple(-Tc))), speed=100.0)
    r = simulate(m, duration=2.0, output_step=1e-3, rtol=1e-10)
    obs = torque_observer(J_pri=Jp, J_sec=Js, c=c, dt=1e-3)
    est = obs.estimate(r.angle("secondary") - r.angle("primary"), r.speed("primary"), r.speed("secondary"))
    for k, te, tc in ((450, 50.0, 40.0), (950, 50.0, 100.0), (1950, 120.0, 100.0)):
        assert est[k, 0] == pytest.approx(te, rel=1e-3)
        assert est[k, 1] == pytest.approx(tc, rel=1e-3)
    # the filter gain is the measurement-update gain, not the predictor gain A·K
    np.testing.assert_allclose(obs.K_predictor, obs.A @ obs.K)
    assert not np.allclose(obs.K, obs.K_predictor)


def test_launch_demo_reports_error_by_speed():
    run = launch_demo(build_preset("arc-spring-5-mass"), duration=2.0, end_rpm=3500.0)
    assert len(run.error_by_speed) >= 4
    assert all(np.isfinite(e) and e > 0 for _, _, e, _ in run.error_by_speed)
    assert run.rms_error_clutch < 0.5 * np.max(np.abs(run.true_clutch))
    # friction stiffens the small-cycle response with speed (001 §VI): the reason it degrades
    k = [s for _, s in run.stiffness_by_speed]
    assert k[-1] > k[0]
