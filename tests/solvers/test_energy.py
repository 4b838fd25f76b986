"""Energy balance over a run with friction: input work = stored + dissipated within 0.5 %."""

import numpy as np
import pytest
from scipy.integrate import cumulative_trapezoid

from dmflab.models import (
    CoulombFriction,
    Inertia,
    LuGreFriction,
    Model,
    NormalForce,
    OrderTorque,
    Spring,
    StagedSpring,
    ViscousDamper,
)
from dmflab.solvers.simulate import simulate


def test_energy_balance_with_friction_and_damping():
    J = {"p": 0.2, "m": 0.02, "s": 0.05}
    k1, k2 = 800.0, 1200.0
    st_k, st_g = (300.0, 900.0), (0.0, 0.01)
    c = 0.4
    m = Model(
        name="energy",
        inertias=tuple(Inertia(name=n, inertia=v) for n, v in J.items()),
        elements=(
            Spring(name="k1", a="p", b="m", stiffness=k1),
            StagedSpring(name="ks", a="m", b="s", stiffnesses=st_k, gaps=st_g, compression_only=False),
            Spring(name="k2", a="m", b="s", stiffness=k2),
            ViscousDamper(name="c", a="p", b="s", damping=c),
            CoulombFriction.constant_torque(name="fc", a="m", b="p", torque=3.0),
            LuGreFriction(
                name="fl",
                a="s",
                b="p",
                sigma0=1e5,
                sigma1=100.0,
                sigma2=50.0,
                mu_c=0.1,
                mu_s=0.12,
                v_s=0.01,
                radius=0.1,
                normal=NormalForce(bias=200.0),
            ),
        ),
        torques=(OrderTorque(node="p", orders=(1.0,), amplitudes=(40.0,)),),
        speed=0.0,
    )
    # at standstill "orders" of a standing rotor would not excite; give it a harmonic in time instead
    from dmflab.models.excitations import TorqueSeries

    t_tab = np.linspace(0, 2.0, 4001)
    m = m.replace(
        torques=(TorqueSeries(node="p", time=tuple(t_tab), torque=tuple(40 * np.sin(2 * np.pi * 9 * t_tab))),)
    )
    res = simulate(m, duration=2.0, output_step=2e-5, rtol=1e-9)
    t = res.time
    w = {n: res.speed(n) for n in J}
    kinetic = sum(0.5 * J[n] * w[n] ** 2 for n in J)
    d1 = res.twist("k1")
    d2 = res.twist("k2")
    ds = res.twist("ks")
    potential = (
        0.5 * k1 * d1**2
        + 0.5 * k2 * d2**2
        + sum(0.5 * kk * np.maximum(np.abs(ds) - g, 0) ** 2 for kk, g in zip(st_k, st_g))
    )
    z = res.states[:, res.state_names.index("fl.z")]
    bristle = 0.5 * 1e5 * z**2
    p_in = res.node_torque("p") * 0 + 40 * np.sin(2 * np.pi * 9 * t) * w["p"]
    w_in = cumulative_trapezoid(p_in, t, initial=0)[-1]
    p_diss = (
        c * res.signal("c.twist_rate") ** 2
        + res.torque("fc") * res.signal("fc.twist_rate")
        + res.torque("fl") * res.signal("fl.twist_rate")
    )
    w_fric = cumulative_trapezoid(p_diss, t, initial=0)[-1]
    dissipated = w_fric - (bristle[-1] - bristle[0])  # friction work minus what the bristles store
    stored = (kinetic[-1] - kinetic[0]) + (potential[-1] - potential[0]) + (bristle[-1] - bristle[0])
    assert w_in > 1.0
    assert dissipated > 0.2 * w_in
    assert stored + dissipated == pytest.approx(w_in, rel=5e-3)
