"""`duffing` — the Duffing oscillator as a one-inertia torsional benchmark for nonlinear frequency response.

    J·φ̈ + c·φ̇ + k·φ + k3·φ³ = F·cos ωt
one inertia `rotor` on a hardening cubic spring to ground (elements.PolynomialSpring, k1 = k, k3) and a
viscous damper to ground, driven by a harmonic torque at the swept frequency ω = 2π·f. The values are a
benchmark definition (not a paper's table): linear natural frequency sqrt(k/J)/2π = 31.8 Hz, damping
ratio c/(2·sqrt(k·J)) = 2.5 %, and a forcing that bends the resonance enough to give two folds (jump-up
≈ 33 Hz, jump-down ≈ 37 Hz) inside the 25–45 Hz sweep. Single-harmonic balance (Nayfeh & Mook,
*Nonlinear Oscillations*, 1979, §4.1) gives the response amplitude A from
    [(k − J·ω² + ¾·k3·A²)² + (c·ω)²]·A² = F²
and the backbone ω² = (k + ¾·k3·A²)/J.
"""

from __future__ import annotations

from ..elements import PolynomialSpring, ViscousDamper
from ..excitations import HarmonicTorque
from ..network import Inertia, Model
from ..parameters import ParameterSpec as P
from ..parameters import Preset

PARAMETERS = (
    P(name="J", value=0.01, unit="kg·m²", low=1e-4, high=1.0, source="benchmark definition", description="rotor inertia", group="inertias"),
    P(name="k", value=400.0, unit="N·m/rad", low=1.0, high=1e5, source="benchmark definition", description="linear spring stiffness k1", group="spring"),
    P(name="k3", value=4e5, unit="N·m/rad³", low=-1e7, high=1e8, rule="any", source="benchmark definition", description="cubic spring stiffness (> 0 hardening)", group="spring"),
    P(name="c", value=0.1, unit="N·m·s/rad", low=0.0, high=100.0, rule="nonnegative", source="benchmark definition", description="viscous damping to ground", group="damping"),
    P(name="F", value=0.5, unit="N·m", low=0.0, high=100.0, rule="nonnegative", source="benchmark definition", description="harmonic torque amplitude", group="excitation"),
    P(name="frequency", value=30.0, unit="Hz", low=0.1, high=1000.0, source="benchmark definition (the swept frequency; 25–45 Hz)", description="excitation frequency f = ω/2π", group="excitation"),
)


def build(p) -> Model:
    inertias = (Inertia(name="rotor", inertia=p["J"], description="the oscillating inertia"),)
    el = (PolynomialSpring(name="spring", a="rotor", b="ground", k1=p["k"], k3=p["k3"]),
          ViscousDamper(name="damper", a="rotor", b="ground", damping=p["c"]))
    torques = (HarmonicTorque(node="rotor", amplitude=p["F"], frequency=p["frequency"]),)
    return Model(name="duffing", inertias=inertias, elements=el, torques=torques, speed=0.0,
                 description="Duffing oscillator: J·φ̈ + c·φ̇ + k·φ + k3·φ³ = F·cos ωt")


PRESET = Preset(
    name="duffing",
    title="Duffing oscillator (nonlinear frequency-response benchmark)",
    source="benchmark definition (Nayfeh & Mook 1979, ch. 4 for the equation)",
    description=__doc__.strip(),
    parameters=PARAMETERS,
    builder=build,
    signals=("rotor.angle", "spring.torque"),
)
