"""`heavy-duty-sliding-shoe` and `heavy-duty-rig` — the truck DMF of Wramner et al. (000).

DMF (000 Fig 2, Table 1): primary j_p, spring cap 1 (j_1), sliding shoes (j_2, j_3), spring cap 2 (j_4),
secondary j_s. Each cap touches the lugs of both flywheels through one-sided contact springs b_1/b_5
with their gap angles; three spring packages in series, each two springs of slightly different
length (k_a engages at once, k_b after θ_b). Friction (Table 2, one spring set, translational): LuGre
on the sliding shoes with the normal force from spring compression and centrifugal action (§2.2),
viscous on the spring caps, viscous f_ps = 5 N·m·s/rad between the flywheels.

Friction per spring set (000 §2, Table 2): the model lumps the three parallel spring sets into one
(j_1…j_4 and the spring stiffnesses are the set total), while Table 2 gives σ0–σ2 "for one spring set
and for translational direction". The shoes' normal force below is the total of the three sets
(their whole mass, the total spring torque), so each set carries F_n/n_sets and the friction torque is
n_sets·r_f·F_set. LuGre (000 eq 1) is homogeneous in (σ0, σ1, σ2, F_c, F_s): with z the bristle state
of one set, n_sets·F_set(σ_i, F_n/n_sets) = F(n_sets·σ_i, F_n), so one element with n_sets·σ_i and the
total normal force is exact (`n_sets` = 3).

Readings and assumptions (marked "assumed" below):
* Shoe normal force: centrifugal m·r·Ω² with m = j/r² (centre of mass on the spring radius r) plus the
  radial components of the two adjacent straight spring packages, (T_left + T_right)·tan(α/2)/r
  (packages spanning α = 0.547 rad as chords of the circle of radius r).
* Cap viscous coefficient: n_sets·σ2·r_f² (Table 2 gives only the shoes' σ2, per set).
* Contact damping: 5 % of critical for the b-contact mode (000 gives no impact damping); at the rigid
  limit of these 3e9 N·m/rad contacts it is a coefficient of restitution e = 0.86 (one contact law,
  `assembly.contact_restitution`), so the caps rattle between the lugs.
* Default excitation: the primary turns at the rig speed with the 2nd-order motion of a rigid
  universal joint at joint angle β (000 §3; §4.2 "only the DMF, measured speed imposed"); the
  secondary is free (the rig's zero-mean-torque tests).

`heavy-duty-rig` adds the rig of Table 3 instead of the imposed primary motion: rig flywheel at
constant speed (belt and motor), a compliant universal joint (stiffness assumed), the propeller shaft,
torque meter with adapters and the support, with the lumped inertias of Table 3.
"""

from __future__ import annotations

import math

from ...units import DEG, RPM
from ..elements import (
    CardanJoint,
    ContactSpring,
    LuGreFriction,
    NormalForce,
    Spring,
    SpringTap,
    StagedSpring,
    ViscousDamper,
)
from ..excitations import CardanMotion, PrescribedMotion
from ..network import Inertia, Model
from ..parameters import ParameterSpec as P
from ..parameters import Preset

DMF_PARAMETERS = (
    P(name="j_p", value=1.8, unit="kg·m²", low=0.5, high=4.0, source="000 Table 1", description="primary flywheel", group="inertias"),
    P(name="j_1", value=0.0297, unit="kg·m²", low=0.005, high=0.1, source="000 Table 1", description="spring cap 1", group="inertias"),
    P(name="j_2", value=0.0426, unit="kg·m²", low=0.005, high=0.15, source="000 Table 1", description="sliding shoe 1", group="inertias"),
    P(name="j_3", value=0.0426, unit="kg·m²", low=0.005, high=0.15, source="000 Table 1", description="sliding shoe 2", group="inertias"),
    P(name="j_4", value=0.0297, unit="kg·m²", low=0.005, high=0.1, source="000 Table 1", description="spring cap 2", group="inertias"),
    P(name="j_s", value=0.9, unit="kg·m²", low=0.2, high=3.0, source="000 Table 1", description="secondary flywheel", group="inertias"),
    P(name="b_1", value=3.0e9, unit="N·m/rad", low=1e6, high=1e10, source="000 Table 1", description="contact stiffness, spring cap 1", group="contacts"),
    P(name="theta_1p", value=0.0, unit="rad", low=0.0, high=0.05, rule="nonnegative", source="000 Table 1", description="gap cap 1 – primary", group="contacts"),
    P(name="theta_1s", value=0.0, unit="rad", low=0.0, high=0.05, rule="nonnegative", source="000 Table 1", description="gap cap 1 – secondary", group="contacts"),
    P(name="b_5", value=3.0e9, unit="N·m/rad", low=1e6, high=1e10, source="000 Table 1", description="contact stiffness, spring cap 2", group="contacts"),
    P(name="theta_5p", value=0.0, unit="rad", low=0.0, high=0.05, rule="nonnegative", source="000 Table 1", description="gap cap 2 – primary", group="contacts"),
    P(name="theta_5s", value=0.0, unit="rad", low=0.0, high=0.05, rule="nonnegative", source="000 Table 1", description="gap cap 2 – secondary", group="contacts"),
    P(name="zeta_contact", value=0.05, unit="-", low=0.0, high=1.0, rule="fraction", source="assumed (000 gives no impact damping)", description="contact damping ratio of the b-contact mode", group="contacts"),
    P(name="k_2a", value=2.10e4, unit="N·m/rad", low=1e3, high=1e5, source="000 Table 1", description="package 1, spring a", group="springs"),
    P(name="k_2b", value=5.35e4, unit="N·m/rad", low=0.0, high=2e5, rule="nonnegative", source="000 Table 1", description="package 1, spring b", group="springs"),
    P(name="theta_2b", value=0.0070, unit="rad", low=0.0, high=0.05, rule="nonnegative", source="000 Table 1", description="clearance of spring 2b", group="springs"),
    P(name="k_3a", value=1.02e4, unit="N·m/rad", low=1e3, high=1e5, source="000 Table 1", description="package 2, spring a", group="springs"),
    P(name="k_3b", value=5.26e3, unit="N·m/rad", low=0.0, high=1e5, rule="nonnegative", source="000 Table 1", description="package 2, spring b", group="springs"),
    P(name="theta_3b", value=0.0030, unit="rad", low=0.0, high=0.05, rule="nonnegative", source="000 Table 1", description="clearance of spring 3b", group="springs"),
    P(name="k_4a", value=2.10e4, unit="N·m/rad", low=1e3, high=1e5, source="000 Table 1", description="package 3, spring a", group="springs"),
    P(name="k_4b", value=5.35e4, unit="N·m/rad", low=0.0, high=2e5, rule="nonnegative", source="000 Table 1", description="package 3, spring b", group="springs"),
    P(name="theta_4b", value=0.0070, unit="rad", low=0.0, high=0.05, rule="nonnegative", source="000 Table 1", description="clearance of spring 4b", group="springs"),
    P(name="n_sets", value=3.0, unit="-", low=1.0, high=6.0, source="000 §2 (three parallel spring sets; Table 2 per set)", description="spring sets lumped into the one modelled (multiplies σ0–σ2)", group="friction"),
    P(name="sigma0", value=1e5, unit="N/m", low=1e3, high=1e7, source="000 Table 2", description="LuGre bristle stiffness", group="friction"),
    P(name="sigma1", value=350.0, unit="N·s/m", low=0.0, high=5000.0, rule="nonnegative", source="000 Table 2", description="LuGre bristle damping", group="friction"),
    P(name="sigma2", value=120.0, unit="N·s/m", low=0.0, high=1000.0, rule="nonnegative", source="000 Table 2", description="LuGre viscous coefficient", group="friction"),
    P(name="mu_c", value=0.08, unit="-", low=0.0, high=0.3, rule="nonnegative", source="000 Table 2", description="kinetic coefficient of friction", group="friction"),
    P(name="mu_s", value=0.08, unit="-", low=0.0, high=0.3, rule="nonnegative", source="000 Table 2", description="static coefficient of friction", group="friction"),
    P(name="v_s", value=0.01, unit="m/s", low=1e-4, high=0.5, source="000 Table 2", description="Stribeck velocity", group="friction"),
    P(name="r", value=0.166, unit="m", low=0.05, high=0.3, source="000 Table 2", description="radial position of the springs", group="friction"),
    P(name="r_f", value=0.191, unit="m", low=0.05, high=0.3, source="000 Table 2", description="friction contact radius", group="friction"),
    P(name="alpha", value=0.547, unit="rad", low=0.1, high=1.2, source="000 Table 2", description="angle spanned by a spring package", group="friction"),
    P(name="f_ps", value=5.0, unit="N·m·s/rad", low=0.0, high=50.0, rule="nonnegative", source="000 §2.2", description="viscous friction primary–secondary (bearings)", group="friction"),
    P(name="c_cap", value=3 * 120.0 * 0.191 ** 2, unit="N·m·s/rad", low=0.0, high=50.0, rule="nonnegative", source="assumed (n_sets·σ2·r_f², 000 §2.2: caps only viscous)", description="viscous friction of each spring cap on the primary", group="friction"),
    P(name="speed", value=800.0, unit="rpm", low=0.0, high=2500.0, rule="nonnegative", si_scale=RPM, source="000 §3 (rig speeds up to 1200 rpm)", description="mean rig speed", group="excitation"),
    P(name="joint_angle", value=15.0, unit="°", low=0.0, high=30.0, rule="nonnegative", si_scale=DEG, source="000 §3 (3–15°)", description="propeller shaft joint angle β", group="excitation"),
    P(name="joint_phase", value=0.0, unit="°", low=-180.0, high=180.0, rule="any", si_scale=DEG, source="assumed", description="angular position of the universal joint", group="excitation"),
)

RIG_PARAMETERS = (
    P(name="j_rig", value=40.0, unit="kg·m²", low=1.0, high=200.0, source="000 Table 3", description="rig flywheel (turns at constant speed)", group="rig"),
    P(name="j_joint", value=0.064, unit="kg·m²", low=0.005, high=1.0, source="000 Table 3", description="half propeller shaft at the joint", group="rig"),
    P(name="k_prop", value=356000.0, unit="N·m/rad", low=1e4, high=5e6, source="000 Table 3", description="propeller shaft", group="rig"),
    P(name="j_prop", value=0.4654, unit="kg·m²", low=0.05, high=2.0, source="000 Table 3", description="half shaft, adapters 1–2, half torque meter, bolts", group="rig"),
    P(name="k_tm", value=5997256.0, unit="N·m/rad", low=1e5, high=5e7, source="000 Table 3", description="torque meter and adapter", group="rig"),
    P(name="j_tm", value=0.7025, unit="kg·m²", low=0.05, high=3.0, source="000 Table 3", description="half torque meter, adapters 3–4, bolts", group="rig"),
    P(name="k_fw1", value=853000.0, unit="N·m/rad", low=1e4, high=1e7, source="000 Table 3", description="support (to the primary flywheel)", group="rig"),
    P(name="k_joint", value=1.0e6, unit="N·m/rad", low=1e4, high=1e8, source="assumed (000 §4.2: the joint is compliant and has free play)", description="torsional stiffness of the universal joint", group="rig"),
    P(name="zeta_rig", value=0.02, unit="-", low=0.0, high=0.2, rule="fraction", source="assumed (000's rig model is undamped; without damping its 200–740 Hz modes, rung by every contact impact, never settle)", description="damping ratio of each rig shaft", group="rig"),
)


def _dmf(p, *, primary_motion: bool):
    inertias = [Inertia(name="primary", inertia=p["j_p"], description="primary flywheel"),
                Inertia(name="cap1", inertia=p["j_1"], description="spring cap 1"),
                Inertia(name="shoe1", inertia=p["j_2"], description="sliding shoe 1"),
                Inertia(name="shoe2", inertia=p["j_3"], description="sliding shoe 2"),
                Inertia(name="cap2", inertia=p["j_4"], description="spring cap 2"),
                Inertia(name="secondary", inertia=p["j_s"], description="secondary flywheel")]
    cd1 = 2 * p["zeta_contact"] * math.sqrt(p["b_1"] * p["j_1"])
    cd5 = 2 * p["zeta_contact"] * math.sqrt(p["b_5"] * p["j_4"])
    el = [
        ContactSpring(name="b1p", a="primary", b="cap1", stiffness=p["b_1"], gap=p["theta_1p"], damping=cd1),
        ContactSpring(name="b1s", a="secondary", b="cap1", stiffness=p["b_1"], gap=p["theta_1s"], damping=cd1),
        StagedSpring(name="k2", a="cap1", b="shoe1", stiffnesses=(p["k_2a"], p["k_2b"]), gaps=(0.0, p["theta_2b"])),
        StagedSpring(name="k3", a="shoe1", b="shoe2", stiffnesses=(p["k_3a"], p["k_3b"]), gaps=(0.0, p["theta_3b"])),
        StagedSpring(name="k4", a="shoe2", b="cap2", stiffnesses=(p["k_4a"], p["k_4b"]), gaps=(0.0, p["theta_4b"])),
        ContactSpring(name="b5p", a="cap2", b="primary", stiffness=p["b_5"], gap=p["theta_5p"], damping=cd5),
        ContactSpring(name="b5s", a="cap2", b="secondary", stiffness=p["b_5"], gap=p["theta_5s"], damping=cd5),
        ViscousDamper(name="f1", a="cap1", b="primary", damping=p["c_cap"]),
        ViscousDamper(name="f4", a="cap2", b="primary", damping=p["c_cap"]),
        ViscousDamper(name="f_ps", a="primary", b="secondary", damping=p["f_ps"]),
    ]
    factor = math.tan(p["alpha"] / 2) / p["r"]
    for shoe, j, left, right, name in (("shoe1", p["j_2"], "k2", "k3", "f2"), ("shoe2", p["j_3"], "k3", "k4", "f3")):
        normal = NormalForce(mass=j / p["r"] ** 2, radius=p["r"],
                             taps=(SpringTap(element=left, kind="linear", factor=factor),
                                   SpringTap(element=right, kind="linear", factor=factor)))
        # Table 2's σ are per spring set, the normal force the total of n_sets (see the docstring)
        sets = p["n_sets"]
        el.append(LuGreFriction(name=name, a=shoe, b="primary", sigma0=sets * p["sigma0"], sigma1=sets * p["sigma1"],
                                sigma2=sets * p["sigma2"], mu_c=p["mu_c"], mu_s=p["mu_s"], v_s=p["v_s"],
                                radius=p["r_f"], normal=normal))
    motions = []
    if primary_motion:
        motions.append(PrescribedMotion(node="primary", components=(
            CardanMotion(joint_angle=p["joint_angle"], phase=p["joint_phase"]),)))
    return inertias, el, motions


def build_dmf(p) -> Model:
    inertias, el, motions = _dmf(p, primary_motion=True)
    return Model(name="heavy-duty-sliding-shoe", inertias=tuple(inertias), elements=tuple(el),
                 motions=tuple(motions), speed=p["speed"], root="primary",
                 description="000: heavy-duty sliding-shoe DMF, primary driven by the rig's joint motion")


def build_rig(p) -> Model:
    inertias, el, _ = _dmf(p, primary_motion=False)
    inertias = [Inertia(name="rig", inertia=p["j_rig"], description="rig flywheel"),
                Inertia(name="joint", inertia=p["j_joint"], description="half propeller shaft at the joint"),
                Inertia(name="prop", inertia=p["j_prop"], description="propeller shaft end, adapters, half torque meter"),
                Inertia(name="tm", inertia=p["j_tm"], description="torque meter half, adapters 3–4")] + inertias
    def damped(name, a, b, k, ja, jb):
        c = 2 * p["zeta_rig"] * math.sqrt(k * ja * jb / (ja + jb))
        return [Spring(name=name, a=a, b=b, stiffness=k), ViscousDamper(name=f"{name}_damping", a=a, b=b, damping=c)]

    el = ([CardanJoint(name="ujoint", a="rig", b="joint", stiffness=p["k_joint"], joint_angle=p["joint_angle"],
                       phase=p["joint_phase"],
                       damping=2 * p["zeta_rig"] * math.sqrt(p["k_joint"] * p["j_joint"]))]
          + damped("k_prop", "joint", "prop", p["k_prop"], p["j_joint"], p["j_prop"])
          + damped("k_tm", "prop", "tm", p["k_tm"], p["j_prop"], p["j_tm"])
          + damped("k_fw1", "tm", "primary", p["k_fw1"], p["j_tm"], p["j_p"]) + el)
    motions = [PrescribedMotion(node="rig")]
    return Model(name="heavy-duty-rig", inertias=tuple(inertias), elements=tuple(el), motions=tuple(motions),
                 speed=p["speed"], root="rig",
                 description="000: heavy-duty DMF on the rig of Table 3 (rig flywheel, universal joint, propeller shaft, torque meter, support)")


PRESET_DMF = Preset(
    name="heavy-duty-sliding-shoe",
    title="Heavy-duty sliding-shoe DMF (Wramner et al.)",
    source="000: Wramner, Berbyuk, Johansson — Tables 1–2, eq 1",
    description=__doc__.strip(),
    parameters=DMF_PARAMETERS,
    builder=build_dmf,
    signals=("primary.speed", "secondary.speed", "k3.twist", "f2.torque"),
)

PRESET_RIG = Preset(
    name="heavy-duty-rig",
    title="Heavy-duty DMF on its test rig (Wramner et al.)",
    source="000: Tables 1–3",
    description=__doc__.strip(),
    parameters=DMF_PARAMETERS + RIG_PARAMETERS,
    builder=build_rig,
    signals=("primary.speed", "secondary.speed", "k_tm.torque"),
)
