"""`arc-spring-5-mass` — the arc-spring DMF of Schaper et al. (001), Table I.

Primary and secondary flywheel, one arc spring cut into six segments with five lumped masses
(001 Fig 10, eqs 5–6). The spring ends are held by the stoppers of either flywheel or idle (eqs 7–8,
switching functions σ); every mass rubs on the primary's channel with Coulomb friction and Karnopp
stick (eqs 16–17) under the radial force of centrifugal action, spring redirection and bias
(eqs 9–15); sealing friction acts between the flywheels (eqs 3–4). As in 001, one spring is modelled
(the second acts symmetrically and is contained in the effective values of Table I).

Reading of Table I: Φ_nom,i = 155°/6 (spring free length 155°), n_W,i = 45/6 coils, c_i = 6·500 N·m/rad
(six segments in series give 500 N·m/rad), m_i = 0.5 kg/5, J_i = m_i·r² (Table I rounds it to 0.002).
With the stopper half widths of Table I the channel between the primary stoppers spans 160°, so the
spring has 5° of free play, which we centre at rest.

Default excitation (assumed, for the core's performance benchmark, benchmarks/bench_core.py): a mean engine torque with a 2nd-order
fluctuation on the primary at 6000 rpm; the secondary is held at the mean speed by a soft PI speed
controller standing for the vehicle behind the clutch.
"""

from __future__ import annotations

import math

from ...units import DEG, RPM
from ..elements import ArcSpringEnd, CoulombFriction, NormalForce, Spring, SpringTap
from ..excitations import OrderTorque, SpeedControl
from ..network import Inertia, Model
from ..parameters import ParameterSpec as P
from ..parameters import Preset

PARAMETERS = (
    P(name="J_pri", value=0.1, unit="kg·m²", low=0.02, high=0.5, source="001 Table I", description="primary flywheel inertia", group="inertias"),
    P(name="J_sec", value=0.01, unit="kg·m²", low=0.002, high=0.2, source="001 Table I", description="secondary flywheel inertia", group="inertias"),
    P(name="m_spring", value=0.5, unit="kg", low=0.1, high=2.0, source="001 Table I", description="arc spring mass (5 lumped masses of m/5)", group="spring"),
    P(name="r", value=0.15, unit="m", low=0.05, high=0.3, source="001 Table I", description="spring radius", group="spring"),
    P(name="c_spring", value=500.0, unit="N·m/rad", low=100.0, high=3000.0, source="001 Table I (c_i = 6·500)", description="spring stiffness; each of the 6 segments has 6× this", group="spring"),
    P(name="Phi_nom", value=155.0, unit="°", low=120.0, high=175.0, si_scale=DEG, source="001 Table I (Φ_nom,i = 155°/6)", description="spring free length (arc)", group="spring"),
    P(name="n_W", value=45.0, unit="coils", low=5.0, high=100.0, source="001 Table I (n_W,i = 45/6)", description="coils of the spring", group="spring"),
    P(name="Phi_PS", value=10.0, unit="°", low=1.0, high=20.0, si_scale=DEG, source="001 Table I", description="primary stopper half width", group="spring"),
    P(name="Phi_SS", value=6.0, unit="°", low=1.0, high=20.0, si_scale=DEG, source="001 Table I", description="secondary stopper half width", group="spring"),
    P(name="F_bias0", value=500.0, unit="N", low=0.0, high=5000.0, rule="nonnegative", source="001 Table I, eq 15", description="bias radial force on the outer masses", group="friction"),
    P(name="T_seal", value=10.0, unit="N·m", low=0.0, high=50.0, rule="nonnegative", source="001 Table I, eqs 3–4", description="sealing friction between the flywheels", group="friction"),
    P(name="mu", value=0.1, unit="-", low=0.0, high=0.4, rule="nonnegative", source="001 Table I, eq 16", description="coefficient of friction spring/channel", group="friction"),
    P(name="Phi_dot_min", value=0.5, unit="rad/s", low=0.01, high=5.0, source="001 §V", description="Karnopp stick band Φ̇_min", group="friction"),
    P(name="stick_time", value=5e-4, unit="s", low=1e-5, high=1e-2, source="assumed (continuous form of 001's velocity reset)", description="time constant driving the slip speed to zero while stuck", group="friction"),
    P(name="speed", value=6000.0, unit="rpm", low=0.0, high=8000.0, rule="nonnegative", si_scale=RPM, source="assumed (performance benchmark operating point)", description="mean engine speed", group="excitation"),
    P(name="T_mean", value=100.0, unit="N·m", low=-400.0, high=400.0, rule="any", source="assumed", description="mean engine torque", group="excitation"),
    P(name="T_2", value=100.0, unit="N·m", low=0.0, high=800.0, rule="nonnegative", source="assumed", description="2nd-order engine torque amplitude", group="excitation"),
    P(name="kp_load", value=2.0, unit="N·m·s/rad", low=0.1, high=100.0, source="assumed", description="vehicle-side speed controller, proportional gain", group="excitation"),
    P(name="ki_load", value=20.0, unit="N·m/rad", low=0.0, high=1000.0, rule="nonnegative", source="assumed", description="vehicle-side speed controller, integral gain", group="excitation"),
)


def build(p) -> Model:
    n_seg = 6
    n_mass = 5
    seg_len = p["Phi_nom"] / n_seg
    seg_k = n_seg * p["c_spring"]
    coils = p["n_W"] / n_seg
    m_i = p["m_spring"] / n_mass
    r = p["r"]
    j_i = m_i * r ** 2
    channel = math.pi - 2 * p["Phi_PS"]
    slack = max(channel - p["Phi_nom"], 0.0)
    left = p["Phi_PS"] + slack / 2  # rest position of the spring's left end [rad]
    inertias = [Inertia(name="primary", inertia=p["J_pri"], description="primary flywheel (engine side)"),
                Inertia(name="secondary", inertia=p["J_sec"], description="secondary flywheel (clutch side)")]
    for i in range(1, n_mass + 1):
        inertias.append(Inertia(name=f"m{i}", inertia=j_i, angle0=left + i * seg_len,
                                description=f"arc spring mass {i} (angle in the primary's channel)"))
    elements = [ArcSpringEnd(name="S1", mass="m1", body_a="primary", body_b="secondary", stiffness=seg_k,
                             free_length=seg_len, side=+1, stop_a=p["Phi_PS"], stop_b=p["Phi_SS"])]
    for i in range(2, n_mass + 1):
        elements.append(Spring(name=f"S{i}", a=f"m{i - 1}", b=f"m{i}", stiffness=seg_k, offset=-seg_len))
    elements.append(ArcSpringEnd(name="S6", mass="m5", body_a="primary", body_b="secondary", stiffness=seg_k,
                                 free_length=seg_len, side=-1, stop_a=math.pi - p["Phi_PS"],
                                 stop_b=math.pi - p["Phi_SS"]))

    def tap(k, weight):
        return SpringTap(element=f"S{k}", kind="redirection", factor=r, coils=coils, weight=weight)

    for i in range(1, n_mass + 1):
        w_left = 1.0 if i == 1 else 0.5       # 001 eqs 12–14
        w_right = 1.0 if i == n_mass else 0.5
        bias = p["F_bias0"] if i in (1, n_mass) else 0.0
        normal = NormalForce(bias=bias, mass=m_i, radius=r, taps=(tap(i, w_left), tap(i + 1, w_right)))
        elements.append(CoulombFriction(name=f"F{i}", a=f"m{i}", b="primary", mu=p["mu"], radius=r,
                                        v_min=p["Phi_dot_min"], stick_time=p["stick_time"], normal=normal))
    elements.append(CoulombFriction.constant_torque(name="seal", a="primary", b="secondary", torque=p["T_seal"],
                                                    v_min=p["Phi_dot_min"], stick_time=p["stick_time"]))
    torques = [OrderTorque(node="primary", mean=p["T_mean"], orders=(2.0,), amplitudes=(p["T_2"],))]
    torques.append(SpeedControl(node="secondary", kp=p["kp_load"], ki=p["ki_load"], feedforward=-p["T_mean"]))
    return Model(name="arc-spring-5-mass", inertias=tuple(inertias), elements=tuple(elements),
                 torques=tuple(torques), speed=p["speed"], root="primary",
                 description="001: arc-spring DMF, 5 masses, 6 segments, Karnopp friction")


PRESET = Preset(
    name="arc-spring-5-mass",
    title="Arc-spring DMF, 5 masses and 6 segments (Schaper et al.)",
    source="001: Schaper, Sawodny, Mahl, Blessing — Table I, eqs 1–17",
    description=__doc__.strip(),
    parameters=PARAMETERS,
    builder=build,
    signals=("primary.speed", "secondary.speed", "S1.torque", "S6.torque", "F1.capacity"),
)
