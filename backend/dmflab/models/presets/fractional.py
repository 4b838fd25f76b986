"""`equivalent-fractional` — the equivalent DMF model of Chen et al. (002), eqs 16–23.

    T = b·D^β(θ) + (c + c_eq)·θ̇ + k_e·(θ − θ′)
    m_e·R²·θ̈′ + (c_e + c_ef2)·θ̇′ + k_e·(2θ′ − θ) + p1·θ′ = 0
with θ the twist imposed by the torsion rig (the primary driven, the secondary clamped, 002 §4.1) and
θ′ the equivalent arc-spring mass. Eq 22 prints p1·θ in the second line, but eq 23 (the complex
stiffness the paper uses) follows from p1·θ′; we use p1·θ′ so that the time-domain model and K*(iω)
agree — the friction of the arc spring then acts as a spring p1 from θ′ to the clamped side.

Unit reading (002 gives no units for Table 4 and for C, p1): Table 4 in SI per radian — b [N·m·s^β/rad],
c = C, c_eq, c_e [N·m·s/rad]; k_e = 6.7 N·m/° (Table 3) converted to N·m/rad; p1 = 0.5619 read per
degree like k_e (= 32.2 N·m/rad): eq 8 fits the friction torque of eqs 5–7 against the twist in
degrees (Fig 6's axis), and the discrete arc spring of eqs 1–7 (analyses/discrete_arc_spring.py) gives
0.28 N·m/° for μ = 0.1 and 0.5619 N·m/° for μ ≈ 0.21 (10 elements on an assumed 140° arc),
plausible for a greased steel spring in its channel (0.05–0.25); read per radian it would need
μ ≈ 0.004. With this reading the b·s^β term (β = 1.9, nearly an inertia of 0.12 kg·m², about J1 of Table 1) cancels
the stiffness near 8 Hz: the lag angle passes 90° there, close to the ≈10 Hz resonance 002 reports.
c_ef2 = 0 (the tests run at standstill, 002 §4.3). Table 1's friction disc torque M0 = 10 N·m, static
arc-spring stiffness k = 3.7 N·m/° and maximum angle 60° are not parameters: eq 22 does not use
them (the disc enters through Table 4's constant c_eq; eq 20's 4·M0/(π·ω·θ) would make it depend on
frequency and amplitude, which the identified c_eq does not). `TABLE_1_M0` keeps M0 for eq 20. Default excitation: 002 Table 2, Θ = 20°,
θ0 = 2.5°, 10 Hz. The torque is measured at the clamped side (`secondary.torque`); T of eq 22 is the
torque into the driven side.
"""

from __future__ import annotations

from ...units import DEG, NM_PER_DEG
from ..elements import FractionalDamper, Spring, ViscousDamper
from ..excitations import Harmonic, PrescribedMotion
from ..network import Inertia, Model
from ..parameters import ParameterSpec as P
from ..parameters import Preset

#: 002 Table 1: friction disc torque [N·m] (eq 20; not a parameter of the equivalent model)
TABLE_1_M0 = 10.0

PARAMETERS = (
    P(name="J1", value=0.121, unit="kg·m²", low=0.01, high=1.0, source="002 Table 1", description="first mass inertia (driven by the rig)", group="inertias"),
    P(name="J2", value=0.036, unit="kg·m²", low=0.005, high=0.5, source="002 Table 1", description="second mass inertia (clamped)", group="inertias"),
    P(name="m_e", value=0.6, unit="kg", low=0.05, high=3.0, source="002 Table 3", description="equivalent arc spring mass", group="spring"),
    P(name="R", value=0.12, unit="m", low=0.05, high=0.3, source="002 Table 3", description="arc spring distribution radius", group="spring"),
    P(name="C", value=0.02, unit="N·m·s/rad", low=0.0, high=10.0, rule="nonnegative", source="002 Table 3 (unit assumed)", description="flywheel viscous damping c", group="damping"),
    P(name="k_e", value=6.7, unit="N·m/°", low=0.5, high=50.0, si_scale=NM_PER_DEG, source="002 Table 3", description="equivalent arc spring stiffness", group="spring"),
    P(name="p1", value=0.5619, unit="N·m/°", low=0.0, high=5.0, rule="nonnegative", si_scale=NM_PER_DEG, source="002 Table 3, eq 8 (no unit given; read per degree, see the docstring)", description="friction-angle coefficient T_f1 = p1·θ", group="friction"),
    P(name="b", value=0.12, unit="N·m·s^β/rad", low=0.0, high=2.0, rule="nonnegative", source="002 Table 4 (unit assumed)", description="viscoelastic torque coefficient", group="damping"),
    P(name="beta", value=1.9, unit="-", low=0.05, high=1.95, source="002 Table 4", description="fractional derivative order", group="damping"),
    P(name="c_eq", value=1.579, unit="N·m·s/rad", low=0.0, high=20.0, rule="nonnegative", source="002 Table 4 (unit assumed)", description="equivalent damping of the friction disc", group="damping"),
    P(name="c_e", value=0.56, unit="N·m·s/rad", low=0.0, high=20.0, rule="nonnegative", source="002 Table 4 (unit assumed)", description="equivalent damping of the arc spring mass", group="damping"),
    P(name="c_ef2", value=0.0, unit="N·m·s/rad", low=0.0, high=20.0, rule="nonnegative", source="002 eq 10, §4.3 (0 at standstill)", description="centrifugal friction equivalent damping", group="damping"),
    P(name="pretwist", value=20.0, unit="°", low=-60.0, high=60.0, rule="any", si_scale=DEG, source="002 Table 2", description="pretwist Θ", group="excitation"),
    P(name="amplitude", value=2.5, unit="°", low=0.0, high=20.0, rule="nonnegative", si_scale=DEG, source="002 Table 2", description="excitation amplitude θ0", group="excitation"),
    P(name="frequency", value=10.0, unit="Hz", low=0.1, high=100.0, source="002 Table 2 (1–30 Hz)", description="excitation frequency", group="excitation"),
    P(name="band_low", value=0.05, unit="Hz", low=1e-3, high=1.0, source="assumed (memory ≈ 1/(2π·band_low/10) ≈ 32 s)", description="fractional damper: lowest frequency fitted", group="numerics"),
    P(name="band_high", value=500.0, unit="Hz", low=50.0, high=5000.0, source="assumed", description="fractional damper: highest frequency fitted", group="numerics"),
)


def build(p) -> Model:
    j_spring = p["m_e"] * p["R"] ** 2
    inertias = (Inertia(name="primary", inertia=p["J1"], description="first mass, driven by the torsion actuator"),
                Inertia(name="arc_spring", inertia=j_spring, description="equivalent arc spring mass θ′ (m_e·R²)"),
                Inertia(name="secondary", inertia=p["J2"], description="second mass, clamped"))
    el = (
        FractionalDamper(name="fractional", a="primary", b="secondary", coefficient=p["b"], order=p["beta"],
                         band_low=p["band_low"], band_high=p["band_high"]),
        ViscousDamper(name="viscous", a="primary", b="secondary", damping=p["C"] + p["c_eq"]),
        Spring(name="k_e_in", a="primary", b="arc_spring", stiffness=p["k_e"]),
        Spring(name="k_e_out", a="arc_spring", b="secondary", stiffness=p["k_e"]),
        ViscousDamper(name="c_e", a="arc_spring", b="secondary", damping=p["c_e"] + p["c_ef2"]),
        Spring(name="p1", a="arc_spring", b="secondary", stiffness=p["p1"]),
    )
    comps = (Harmonic(amplitude=p["amplitude"], frequency=p["frequency"]),) if p["amplitude"] > 0 else ()
    motions = (PrescribedMotion(node="primary", offset=p["pretwist"], components=comps),
               PrescribedMotion(node="secondary"))
    return Model(name="equivalent-fractional", inertias=inertias, elements=el, motions=motions, speed=0.0,
                 root="primary", description="002: equivalent model with fractional damping, eq 22 (p1·θ′ reading)")


PRESET = Preset(
    name="equivalent-fractional",
    title="Equivalent DMF model with fractional damping (Chen et al.)",
    source="002: Tables 1, 3, 4; eqs 16–23",
    description=__doc__.strip(),
    parameters=PARAMETERS,
    builder=build,
    signals=("primary.angle", "secondary.torque", "arc_spring.angle"),
)
