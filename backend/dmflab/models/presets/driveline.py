"""`driveline-4cyl` — the front-wheel-drive 4-cylinder Diesel driveline of paper 003 on its rig.

Engine (4 cylinders, firing order 1-3-4-2, gas and mass torques by cylinder, throttle) on the DMF
primary; DMF with a two-stage arc-spring characteristic (003 Fig 2a) plus hysteresis (Coulomb) and
viscous parts; a centrifugal pendulum absorber on the secondary (003 §2: pendulums whose centre of
gravity follows a curve — elements.CentrifugalPendulum, epicycloidal path, overtuned to order 2.05,
end stops at ±40°, viscous and Coulomb damping along the path, all assumed); a stiff mechanical
clutch; the gearbox input shaft; the 4th-gear mesh and the final drive with arctangent backlash
(003 Fig 2b); differential and ring gear (overall ratio 2.95 from the crankshaft, 003 Table 1); two
driveshafts; the rig's inertias at the driveshaft ends, held at speed by the brake generator's speed
controller (003 §3).

003 gives few numbers. From the paper: the ratio 2.95 (Table 1), the arc-spring stiffness levels
6 and 26 N·m/° and rig inertia 10 kg·m² (Table 2), the pickups' pulses (Table 1, used by the order
tracking), order-2 absorber tuning (4 cylinders). Everything else is marked "assumed": plausible values
for a 1.6 L Diesel driveline. The knee of the two-stage spring is assumed at 15°, so that 003's high
load (40 % throttle, ≈100 N·m mean) works on the stiff stage and the low load (20 %) on the soft one;
003 reports its knee near 40° for its own (higher-torque) application. The nominal model's
fundamental torsional mode (primary against the driveline on the soft stage) lies near 7 Hz, i.e.
below 800 rpm in every engine order, as 003 §3 says it is placed.

Four assumed values were chosen, with the former linear absorber (order 2.0, undamped, no travel
limit), so that the model showed 003 §5's finding (2026-12-15): full-load imep 26 bar
(mean engine torque 41/92 N·m → 56/122 N·m at 20/40 % throttle, so that the high load works past
the 15° knee, 90 N·m, and the low load below it), J_secondary 0.06 kg·m², DMF damping 3 N·m·s/rad and
driveshaft damping 10 N·m·s/rad. A later review found that this resonance came from the absorber: its mode,
tuned exactly to order 2, swung 55–85° of equivalent pendulum angle. The values were not re-tuned
for the nonlinear absorber.

Campbell diagram with the absorber (analyses.linear.campbell, 40 % throttle, static equilibrium
under the mean loads, DMF friction sliding, tangent stiffness, 800–2000 rpm; measured 2026-12-17):
* pendulums locked (absorber = 0): the stiff-stage DMF mode (secondary against primary and clutch)
  lies at 31.7 Hz for scale 1 (2nd order at 950 rpm) and 50.4 Hz for scale 3.4 (1510 rpm), damping
  ratio 0.11–0.17; at 20 % the DMF works on its soft stage, 23.1 Hz, below the 2nd order's 26.7 Hz at
  800 rpm: no 2nd-order crossing at any scale.
* with the absorber, linearised at rest in its path (its small-swing limit, m·r0² = 0.0079 kg·m²,
  order 2.05): the absorber's mode follows ≈ 2.05 orders, just above the 2nd-order line, and splits
  the DMF mode; the 2nd-order line meets the lower branch at 909 rpm (30.3 Hz, scale 1) and 1379 rpm
  (46.0 Hz, scale 3.4); the coupled modes' damping ratios are 0.17–0.33; at 20 % again no crossing.
Order tracks in the nonlinear steady states (examples/study_003_absorber.py, 800–2000 rpm in 50 rpm
steps, scale 1, 1.5, 2, 2.5, 3.4, both loads, primary, input shaft, ring gear): no 2nd-order
resonance (largest interior peak of the periodic points ≥ 2× the median, in 1000–1500 rpm) in any
case, with or without the absorber. Every track falls from 800 rpm, where the pendulum works at its
stops (2nd-order swing 36–40°); above ≈ 1000 rpm the absorber lowers the input-shaft amplitude
2.4–3.5× (40 %, 1250 rpm: 9.5 against 32.9 rpm locked at scale 1, 20.5 against 48.8 at scale
3.4). At 40 % and scale ≥ 2 the steady states between 1000 and 1450 rpm are irregular (period-2
or non-periodic; 5–8 of 25 points), with and without the absorber, not for scale 1–1.5: the
dependence on scale that 003 §5 reports, but as irregular response, not as a resonance peak.
Locked, scale 3.4 shows a 1.7× bump at 1250 rpm at the input shaft and the ring gear between
irregular points, below the resonance test's 2×.
"""

from __future__ import annotations

from ...units import DEG, NM_PER_DEG, RPM
from ..elements import (
    Backlash,
    CentrifugalPendulum,
    CoulombFriction,
    PendulumAbsorber,
    Spring,
    TabulatedSpring,
    ViscousDamper,
)
from ..excitations import EngineGeometry, EngineTorque, SpeedControl
from ..network import Inertia, Model
from ..parameters import ParameterSpec as P
from ..parameters import Preset

PARAMETERS = (
    P(name="speed", value=1250.0, unit="rpm", low=600.0, high=4500.0, si_scale=RPM, source="003 §3 (sweeps 800–4000 rpm)", description="engine speed", group="excitation"),
    P(name="throttle", value=0.4, unit="-", low=0.0, high=1.0, rule="fraction", source="003 §3 (20 % and 40 %)", description="throttle (fuel) position", group="excitation"),
    P(name="full_load_imep", value=26.0, unit="bar", low=5.0, high=30.0, si_scale=1e5, source="assumed (chosen with J_secondary, c_dmf, c_shaft: see the docstring)", description="indicated mean effective pressure at full throttle", group="engine"),
    P(name="engine_friction", value=10.0, unit="N·m", low=0.0, high=50.0, rule="nonnegative", source="assumed", description="mean engine friction torque", group="engine"),
    P(name="misfire", value=0.0, unit="-", low=0.0, high=4.0, rule="nonnegative", source="assumed (0 = all cylinders fire)", description="misfiring cylinder 1–4 (its fuel cut: it only compresses and expands; orders 0.5, 1, 1.5 appear), 0 = none", group="engine"),
    P(name="imep_factor_1", value=1.0, unit="-", low=0.9, high=1.1, rule="nonnegative", source="assumed (cylinder-to-cylinder IMEP variation of a passenger-car Diesel, ±2–10 %)", description="heat released in cylinder 1 relative to the others (half orders when ≠ 1)", group="engine"),
    P(name="imep_factor_2", value=1.0, unit="-", low=0.9, high=1.1, rule="nonnegative", source="assumed (as imep_factor_1)", description="heat released in cylinder 2", group="engine"),
    P(name="imep_factor_3", value=1.0, unit="-", low=0.9, high=1.1, rule="nonnegative", source="assumed (as imep_factor_1)", description="heat released in cylinder 3", group="engine"),
    P(name="imep_factor_4", value=1.0, unit="-", low=0.9, high=1.1, rule="nonnegative", source="assumed (as imep_factor_1)", description="heat released in cylinder 4", group="engine"),
    P(name="J_primary", value=0.17, unit="kg·m²", low=0.05, high=0.5, source="assumed", description="crankshaft, pulley and DMF primary", group="inertias"),
    P(name="J_secondary", value=0.06, unit="kg·m²", low=0.02, high=0.3, source="assumed (chosen: see the docstring)", description="DMF secondary and clutch cover", group="inertias"),
    P(name="absorber", value=2.0, unit="-", low=0.0, high=2.0, rule="nonnegative", source="003 §2 (2: pendulums whose centre of gravity follows a curve); 1 and 0 for comparison", description="absorber model: 2 = centrifugal pendulum with its path kinematics, stops and damping; 1 = its small-swing limit (linear, J_absorber, c_absorber); 0 = pendulums locked to the secondary (their inertia m·r0² kept, no absorption)", group="absorber"),
    P(name="absorber_mass", value=1.1, unit="kg", low=0.2, high=4.0, source="assumed (passenger-car DMF absorbers: 2–4 pendulums of 150–400 g, 0.5–1.5 kg in all; 1.1 kg gives m·r0² = 0.0079 kg·m², the former linear J_absorber)", description="pendulum mass, all pendulums together", group="absorber"),
    P(name="absorber_radius", value=85.0, unit="mm", low=30.0, high=150.0, si_scale=1e-3, source="assumed (70–100 mm: the pendulums sit inside the arc springs on the secondary)", description="radius of the pendulums' centre of gravity at the path vertex, r0", group="absorber"),
    P(name="absorber_order", value=2.05, unit="-", low=0.5, high=6.0, source="003 §2 (order 2 for 4 cylinders); overtuning assumed (2.02–2.1: production absorbers are tuned a few % above the order they cancel, so that their swing stays stable and away from the stops at large amplitude)", description="small-swing tuning order n", group="absorber"),
    P(name="absorber_path", value=1.0, unit="-", low=0.0, high=1.0, rule="nonnegative", source="assumed (production roller-track absorbers use near-tautochronic, epicycloid-like paths; 0 = circular path, the hinged rod, whose order falls with swing)", description="path: 1 = epicycloid (order constant with swing), 0 = circular (order falls with swing)", group="absorber"),
    P(name="absorber_travel", value=40.0, unit="°", low=10.0, high=60.0, si_scale=DEG, source="assumed (±30–60° pendulum angle; 40° at n = 2.05 and r0 = 85 mm is ±11 mm of arc)", description="pendulum angle at the end stops", group="absorber"),
    P(name="absorber_damping", value=3.0, unit="N·s/m", low=0.0, high=50.0, rule="nonnegative", source="assumed (ζ ≈ 0.5 % of the absorber mode at 1200 rpm; lubricated rollers, 0.2–2 %)", description="viscous damping along the path", group="absorber"),
    P(name="absorber_friction", value=2.0, unit="N", low=0.0, high=30.0, rule="nonnegative", source="assumed (rolling friction 0.001–0.003 of the centrifugal force, 1.5–4.5 N at 1200 rpm; taken constant, regularised over 0.01 m/s)", description="Coulomb friction along the path", group="absorber"),
    P(name="absorber_stop_stiffness", value=2e6, unit="N/m", low=1e4, high=1e8, source="assumed (elastomer end-stop bumpers, 1e5–1e7 N/m)", description="end-stop contact stiffness", group="absorber"),
    P(name="absorber_stop_damping", value=0.3, unit="-", low=0.0, high=2.0, rule="nonnegative", source="assumed (elastomer, 0.1–0.5 of critical)", description="end-stop damping ratio", group="absorber"),
    P(name="J_absorber", value=0.008, unit="kg·m²", low=0.0005, high=0.05, source="assumed", description="linear absorber (absorber = 1): equivalent inertia", group="absorber"),
    P(name="c_absorber", value=0.02, unit="N·m·s/rad", low=0.0, high=1.0, rule="nonnegative", source="assumed", description="linear absorber (absorber = 1): damping", group="absorber"),
    P(name="k1_arc", value=6.0, unit="N·m/°", low=1.0, high=30.0, si_scale=NM_PER_DEG, source="003 Table 2 (low level)", description="arc spring, soft stage", group="dmf"),
    P(name="k2_arc", value=26.0, unit="N·m/°", low=5.0, high=150.0, si_scale=NM_PER_DEG, source="003 Table 2 (high level)", description="arc spring, stiff stage", group="dmf"),
    P(name="stiff_scale", value=1.0, unit="-", low=0.2, high=6.0, source="003 §5 (3.4 in the calibrated model)", description="scale factor of the stiff stage", group="dmf"),
    P(name="knee", value=15.0, unit="°", low=2.0, high=60.0, si_scale=DEG, source="assumed (003 Fig 2a shows ~40° for its DMF)", description="twist where the stiff stage begins", group="dmf"),
    P(name="max_twist", value=70.0, unit="°", low=20.0, high=120.0, si_scale=DEG, source="assumed", description="end of the tabulated characteristic (extended linearly)", group="dmf"),
    P(name="T_hyst", value=8.0, unit="N·m", low=0.0, high=60.0, rule="nonnegative", source="assumed", description="DMF hysteresis (friction) torque", group="dmf"),
    P(name="c_dmf", value=3.0, unit="N·m·s/rad", low=0.0, high=10.0, rule="nonnegative", source="assumed (chosen: see the docstring)", description="DMF viscous damping", group="dmf"),
    P(name="k_clutch", value=1.2e4, unit="N·m/rad", low=1e3, high=1e5, source="assumed (stiff mechanical clutch, 003 §3)", description="clutch disc stiffness", group="driveline"),
    P(name="J_clutch", value=0.004, unit="kg·m²", low=0.001, high=0.02, source="assumed", description="clutch disc and hub", group="driveline"),
    P(name="k_input", value=1.5e4, unit="N·m/rad", low=2e3, high=1e5, source="assumed (nominal E, 003 Table 2 ±25 %)", description="gearbox input shaft", group="driveline"),
    P(name="J_input_gear", value=0.004, unit="kg·m²", low=0.001, high=0.02, source="assumed", description="4th and 6th pinions on the input shaft", group="driveline"),
    P(name="ratio_gear", value=0.97, unit="-", low=0.5, high=4.0, source="assumed (ratio_gear × ratio_final = 2.95, 003 Table 1)", description="4th gear ratio", group="driveline"),
    P(name="k_mesh", value=3.0e5, unit="N·m/rad", low=1e4, high=3e6, source="assumed", description="4th gear mesh stiffness (output side)", group="driveline"),
    P(name="lash_gear", value=0.002, unit="rad", low=1e-4, high=0.02, source="assumed", description="4th gear half backlash", group="driveline"),
    P(name="J_output", value=0.006, unit="kg·m²", low=0.001, high=0.05, source="assumed", description="output shaft and final drive pinion", group="driveline"),
    P(name="ratio_final", value=2.95 / 0.97, unit="-", low=2.0, high=5.0, source="assumed (overall 2.95, 003 Table 1)", description="final drive ratio", group="driveline"),
    P(name="k_final", value=1.2e6, unit="N·m/rad", low=1e4, high=1e7, source="assumed", description="final drive mesh stiffness (ring gear side)", group="driveline"),
    P(name="lash_final", value=0.003, unit="rad", low=1e-4, high=0.02, source="assumed", description="final drive half backlash", group="driveline"),
    P(name="sharpness", value=20.0, unit="-", low=1.0, high=500.0, source="assumed (003 Fig 2b)", description="arctangent sharpness factor of both meshes", group="driveline"),
    P(name="J_ring", value=0.06, unit="kg·m²", low=0.01, high=0.3, source="assumed", description="ring gear and differential", group="driveline"),
    P(name="k_ds_left", value=9000.0, unit="N·m/rad", low=1e3, high=5e4, source="assumed (nominal E, 003 Table 2 ±25 %)", description="left driveshaft", group="driveline"),
    P(name="k_ds_right", value=6000.0, unit="N·m/rad", low=1e3, high=5e4, source="assumed", description="right driveshaft (longer)", group="driveline"),
    P(name="c_shaft", value=10.0, unit="N·m·s/rad", low=0.0, high=50.0, rule="nonnegative", source="assumed (chosen: see the docstring; 003 §5: the model probably has too little damping)", description="damping of each driveshaft", group="driveline"),
    P(name="J_rig", value=10.0, unit="kg·m²", low=0.5, high=50.0, source="003 Table 2 (high level)", description="rig inertia at each driveshaft end", group="rig"),
    P(name="kp_brake", value=300.0, unit="N·m·s/rad", low=1.0, high=5000.0, source="assumed", description="brake generator speed control, proportional", group="rig"),
    P(name="ki_brake", value=3000.0, unit="N·m/rad", low=0.0, high=5e4, rule="nonnegative", source="assumed", description="brake generator speed control, integral", group="rig"),
)


def engine_of(p) -> EngineTorque:
    misfire = int(round(p.get("misfire", 0.0)))
    factors = tuple(p.get(f"imep_factor_{c}", 1.0) for c in range(1, 5))
    return EngineTorque(node="primary", cylinders=4, firing_order=(1, 3, 4, 2), throttle=p["throttle"],
                        geometry=EngineGeometry(full_load_imep=p["full_load_imep"]),
                        friction_torque=p["engine_friction"], max_order=12.0,
                        cylinder_factors=() if all(f == 1.0 for f in factors) else factors,
                        misfire=misfire or None)


def _with_absorber(p, inertias, el):
    """The absorber on the secondary as the `absorber` parameter chooses (see its description)."""
    kind = int(round(p["absorber"]))
    if kind == 2:
        cpva = CentrifugalPendulum(
            name="cpva", a="secondary", mass=p["absorber_mass"], radius=p["absorber_radius"],
            order=p["absorber_order"], path="epicycloid" if p["absorber_path"] >= 0.5 else "circular",
            travel=p["absorber_travel"], damping=p["absorber_damping"], friction=p["absorber_friction"],
            stop_stiffness=p["absorber_stop_stiffness"], stop_damping_ratio=p["absorber_stop_damping"])
        return inertias, el[:3] + (cpva,) + el[3:]
    if kind == 1:
        ab = Inertia(name="absorber", inertia=p["J_absorber"], description="centrifugal pendulum absorber (linear)")
        lin = PendulumAbsorber(name="cpva", a="secondary", b="absorber", order=p["absorber_order"],
                               damping=p["c_absorber"])
        return inertias[:2] + (ab,) + inertias[2:], el[:3] + (lin,) + el[3:]
    locked = p["absorber_mass"] * p["absorber_radius"] ** 2
    sec = inertias[1]
    return (inertias[0], Inertia(name=sec.name, inertia=sec.inertia + locked, description=sec.description
                                 + " with the absorber's pendulums locked")) + inertias[2:], el


def build(p) -> Model:
    rg = p["ratio_gear"]
    rf = p["ratio_final"]
    inertias = (
        Inertia(name="primary", inertia=p["J_primary"], description="crankshaft + DMF primary (pickup: starter ring, 144 pulses)"),
        Inertia(name="secondary", inertia=p["J_secondary"], description="DMF secondary"),
        Inertia(name="clutch", inertia=p["J_clutch"], description="clutch disc"),
        Inertia(name="input_gear", inertia=p["J_input_gear"], description="gearbox input shaft end (pickup: 6th pinion, 37 pulses)"),
        Inertia(name="output", inertia=p["J_output"], description="gearbox output shaft"),
        Inertia(name="ring_gear", inertia=p["J_ring"], description="differential and ring gear (pickup: 82 pulses)"),
        Inertia(name="rig_left", inertia=p["J_rig"], description="rig inertia, left driveshaft"),
        Inertia(name="rig_right", inertia=p["J_rig"], description="rig inertia, right driveshaft"),
    )
    k1 = p["k1_arc"]
    k2 = p["k2_arc"] * p["stiff_scale"]
    el = (
        TabulatedSpring.two_stage(name="arc_spring", a="primary", b="secondary", k1=k1, k2=k2, knee=p["knee"],
                                  max_twist=p["max_twist"]),
        CoulombFriction.constant_torque(name="dmf_hysteresis", a="primary", b="secondary", torque=p["T_hyst"],
                                        v_min=0.05),
        ViscousDamper(name="dmf_viscous", a="primary", b="secondary", damping=p["c_dmf"]),
        Spring(name="clutch_spring", a="secondary", b="clutch", stiffness=p["k_clutch"]),
        Spring(name="input_shaft", a="clutch", b="input_gear", stiffness=p["k_input"]),
        Backlash(name="gear_mesh", a="input_gear", b="output", ratio=rg, stiffness=p["k_mesh"],
                 half_gap=p["lash_gear"], sharpness=p["sharpness"], damping=0.002 * p["k_mesh"] ** 0.5),
        Backlash(name="final_drive", a="output", b="ring_gear", ratio=rf, stiffness=p["k_final"],
                 half_gap=p["lash_final"], sharpness=p["sharpness"], damping=0.002 * p["k_final"] ** 0.5),
        Spring(name="driveshaft_left", a="ring_gear", b="rig_left", stiffness=p["k_ds_left"]),
        ViscousDamper(name="ds_damping_left", a="ring_gear", b="rig_left", damping=p["c_shaft"]),
        Spring(name="driveshaft_right", a="ring_gear", b="rig_right", stiffness=p["k_ds_right"]),
        ViscousDamper(name="ds_damping_right", a="ring_gear", b="rig_right", damping=p["c_shaft"]),
    )
    inertias, el = _with_absorber(p, inertias, el)
    engine = engine_of(p)
    from ..excitations import engine_mean_torque
    t_mean = engine_mean_torque(engine)
    # each rig side absorbs half the mean torque, reflected to the wheel by the overall ratio
    t_side = -0.5 * t_mean * rg * rf
    torques = (engine,
               SpeedControl(node="rig_left", kp=p["kp_brake"], ki=p["ki_brake"], feedforward=t_side),
               SpeedControl(node="rig_right", kp=p["kp_brake"], ki=p["ki_brake"], feedforward=t_side))
    return Model(name="driveline-4cyl", inertias=inertias, elements=el, torques=torques, speed=p["speed"],
                 root="primary", description="003: 4-cylinder Diesel driveline with DMF, CPVA, gearbox and rig")


PRESET = Preset(
    name="driveline-4cyl",
    title="4-cylinder Diesel driveline on a rig (paper 003)",
    source="003: Tables 1–2, Figs 2–4; values marked assumed elsewhere",
    description=__doc__.strip(),
    parameters=PARAMETERS,
    builder=build,
    signals=("primary.speed", "input_gear.speed", "ring_gear.speed", "arc_spring.twist"),
)
