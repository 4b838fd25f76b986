"""Effect library of the discrepancy workflow and the torsion-rig model they compose.

A rig model is "a linear spring plus a set of effects" between the driven side (primary) and the
held side (secondary) of a DMF on the torsion rig (002 §4.1, 001 §III). Each effect is an element of
the core (dmflab.models.elements) with its parameters in engineering units:

    viscous_damping           T += c·δ̇                                      ViscousDamper
    coulomb_friction          T += T_c·sign(δ̇)                              CoulombFriction (001 eqs 16–17)
    centrifugal_friction      T += T_1000·(Ω/1000 rpm)²·sign(δ̇)            CoulombFriction, normal force m·r·Ω²
                                                                            (001 eq 10, 002 T_f2)
    angle_dependent_friction  T += (p1/k)·|T_spring|·sign(δ̇) = p1·|δ|·sign(δ̇)  CoulombFriction, normal force
                                                                            from the spring torque (001 eqs 11–14
                                                                            redirection, 002 T_f1 = p1·θ)
    clearance                 T_spring = k·sign(δ)·max(0, |δ| − g)          StagedSpring, symmetric (000)
    stiffening_stage          T += k2·sign(δ)·max(0, |δ| − δ_knee)          StagedSpring (000 Table 1, 003 Fig 2a)
    stiction                  the Coulomb friction becomes LuGre with breakaway T_s = T_c + ΔT and
                              Stribeck speed v_s (000 eq 1):  g(v) = T_c + ΔT·exp(−(v/v_s)²)
    fractional_damping        T += b·D^β δ  (002 eq 18), steady state b·ω^β·A·sin(ωt + βπ/2)

with δ the twist (driven − held) [rad], δ̇ its rate, Ω the DMF speed. The torque is the one measured
at the held side (+T on the held node, elements.py sign convention).

For the fits, `rig_torque` evaluates the steady-state torque of such a model directly: with both
sides prescribed the torque is an explicit function of the prescribed twist for every element
except LuGre (one state, integrated here with an exact exponential step for frozen speed) and the
fractional damper (whose periodic steady state is the closed form above). `rig_model` builds the
same model for the core; tests/diagnosis/test_effects.py checks the two agree (the core's
simulate / periodic steady state) to far below measurement noise.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
from numba import njit

from ..errors import ParameterError
from ..models import (
    CoulombFriction,
    FractionalDamper,
    Inertia,
    JenkinsFriction,
    LuGreFriction,
    Model,
    NormalForce,
    Spring,
    SpringTap,
    StagedSpring,
    ViscousDamper,
)
from ..units import DEG, RPM

OMEGA_1000 = 1000.0 * RPM
#: LuGre pre-sliding twist (bristle deflection at breakaway) used for stiction [rad]: small enough that
#: the loop corners are those of Coulomb friction, large enough to keep the bristle state resolvable
PRESLIDE = 0.01 * DEG
#: Karnopp band of the rig's Coulomb elements [rad/s]: with both sides prescribed the core ramps the
#: friction torque linearly over |δ̇| < Φ̇_min (kernel: "the motion is imposed anyway"); 1e-6 rad/s keeps
#: that ramp (here 6e-5 °/s) away from every sample of a rig test, and rig_torque reproduces it exactly
V_MIN = 1e-6


@dataclass(frozen=True)
class Param:
    name: str  # e.g. "torque_Nm"
    unit: str  # engineering unit shown to the user
    description: str


@dataclass(frozen=True)
class Effect:
    """One candidate of the library: a vocabulary name, its parameters, where it shows in a loop."""

    name: str
    title: str
    params: tuple[Param, ...]
    description: str
    source: str
    signature: str  # where/how it shows (localisation vocabulary)
    requires: tuple[str, ...] = ()  # effects it builds on (added with it when missing)
    needs: str = ""  # what the test plan must vary for it to be identifiable

    def keys(self) -> list[str]:
        return [f"{self.name}.{p.name}" for p in self.params]

    def as_dict(self):
        return dict(
            name=self.name,
            title=self.title,
            description=self.description,
            source=self.source,
            signature=self.signature,
            requires=list(self.requires),
            parameters=[dict(name=p.name, unit=p.unit, description=p.description) for p in self.params],
        )


SPRING = Effect(
    name="spring",
    title="linear spring",
    params=(Param("stiffness_Nm_per_deg", "N·m/°", "spring rate"),),
    description="the arc springs as one linear torsional spring",
    source="002 eq 16 (k)",
    signature="slope of the loop",
)

EFFECTS: dict[str, Effect] = {
    e.name: e
    for e in (
        Effect(
            name="viscous_damping",
            title="viscous damping",
            params=(Param("damping_Nms_per_deg", "N·m·s/°", "viscous coefficient c"),),
            description="torque proportional to the twist rate: the loop area grows with frequency and with amplitude²",
            source="000 (f_ps), 002 eq 16 (c)",
            signature="loop area ∝ frequency·amplitude²",
            needs="frequency",
        ),
        Effect(
            name="coulomb_friction",
            title="Coulomb friction",
            params=(Param("torque_Nm", "N·m", "friction torque T_c"),),
            description="constant friction torque opposing the twist rate: a loop of constant width, area ∝ amplitude",
            source="001 eqs 16–17",
            signature="constant loop width",
        ),
        Effect(
            name="centrifugal_friction",
            title="centrifugal friction",
            params=(Param("torque_at_1000rpm_Nm", "N·m", "friction torque at 1000 rpm (∝ speed²)"),),
            description="arc springs pressed outward by centrifugal force: friction torque ∝ speed²",
            source="001 eq 10, 002 T_f2 (eqs 9–11)",
            signature="loop width ∝ speed²",
            needs="speed",
        ),
        Effect(
            name="angle_dependent_friction",
            title="angle-dependent friction",
            params=(Param("p1_Nm_per_deg", "N·m/°", "friction torque per degree of twist p1"),),
            description="friction growing with the spring torque (spring redirection forces): T_f1 = p1·|θ|",
            source="001 eqs 11–14, 002 T_f1 = p1·θ (eqs 1–8)",
            signature="loop width grows with twist, pinched at zero twist",
        ),
        Effect(
            name="clearance",
            title="clearance (free play)",
            params=(Param("clearance_deg", "°", "half free play g around zero twist"),),
            description="free play around zero twist: no spring torque for |θ| < g",
            source="000 (gap angles θ1p, θ1s, spring-package clearances)",
            signature="flat zone near zero twist",
        ),
        Effect(
            name="stiffening_stage",
            title="stiffening stage",
            params=(
                Param("stiffness_Nm_per_deg", "N·m/°", "added stiffness of the second stage k2"),
                Param("knee_deg", "°", "twist where the second stage engages"),
            ),
            description="a second, stiffer spring stage beyond a twist angle",
            source="000 Table 1 (staged springs), 003 Fig 2a (two-stage arc spring)",
            signature="slope rises at large twist",
        ),
        Effect(
            name="stiction",
            title="stiction (breakaway)",
            params=(
                Param("breakaway_excess_Nm", "N·m", "breakaway torque above the sliding friction ΔT = T_s − T_c"),
                Param("stribeck_speed_deg_s", "°/s", "Stribeck speed v_s"),
            ),
            description="breakaway friction above the sliding friction (Stribeck/LuGre): a torque overshoot after each reversal",
            source="000 eq 1 (LuGre), Table 2",
            signature="torque overshoot just after each reversal",
            requires=("coulomb_friction",),
        ),
        Effect(
            name="fractional_damping",
            title="fractional-derivative damping",
            params=(
                Param("coefficient_1Hz_Nm_per_deg", "N·m/°", "|b·(iω)^β| at 1 Hz"),
                Param("order", "-", "derivative order β"),
            ),
            description="viscoelastic damping b·D^β θ: loop area ∝ frequency^β and a stiffness rising with frequency",
            source="002 eqs 16–23",
            signature="loop area ∝ frequency^β, β ≠ 1",
            needs="frequency",
        ),
        Effect(
            name="spring_mass",
            title="arc-spring mass (missing inertia)",
            params=(Param("inertia_kgm2", "kg·m²", "inertia of the arc springs between the two sides"),),
            description="the springs' own inertia between primary and secondary (the spring split in two halves of 2k "
            "around it): the torque at the held side grows as 1/(1 − ω²/ω_m²), ω_m² = 4k/J — the "
            "stiffness rises with frequency² without adding loss",
            source="001 (arc springs as lumped masses between segments, eqs 6–8)",
            signature="dynamic stiffness ∝ 1/(1 − (f/f_m)²), no added loss",
            needs="frequency",
        ),
    )
}

#: the presliding compliance every friction effect carries: one contact law for the
#: rig's whole friction torque, Dahl's (1968) in its general form
#:     dT_f/dθ = σ0·|e|^α·sgn e,   e = 1 − T_f·sgn(θ̇)/g,   σ0 = 1/C
#: g the friction capacity (the sum of the friction effects' torques, with stiction's Stribeck term),
#: C the compliance [°/(N·m)] (C = 0: rigid stick, Coulomb's jump), α the shape: α = 0 is Jenkins'
#: elasto-plastic element (stick spring σ0 in series with a slider, a sharp corner at saturation),
#: α = 1 the exponential approach of Dahl's model and of LuGre's bristles with σ1 = σ2 = 0 (000 eq 1).
FRICTION = Effect(
    name="friction",
    title="presliding compliance of the friction",
    params=(
        Param(
            "compliance_deg_per_Nm",
            "°/(N·m)",
            "presliding compliance C = 1/σ0: twist per N·m of friction before sliding (0: rigid stick, Coulomb's jump)",
        ),
        Param(
            "dahl_exponent",
            "-",
            "shape α of Dahl's law: 0 Jenkins (linear stick, sharp saturation), 1 exponential (Dahl, LuGre bristles)",
        ),
    ),
    description="the friction's stick compliance: a reversal rounds over C·2g of twist instead of jumping",
    source="Dahl 1968 (general form), 000 eq 1 (LuGre σ0), Jenkins elasto-plastic element",
    signature="rounded friction reversal",
)
#: a torsion rig's angle-sensor offset [°]: the true twist is the measured one minus
#: it; fitted only with effects that depend on the twist itself (for the others it is a constant
#: torque per test, which the per-test torque offsets already carry)
NUISANCE = Effect(
    name="nuisance",
    title="sensor offsets",
    params=(Param("angle_offset_deg", "°", "angle-sensor offset: measured − true twist"),),
    description="angle-sensor offset",
    source="rig practice",
    signature="a shift of the loop along the twist",
)
FRICTION_EFFECTS = ("coulomb_friction", "centrifugal_friction", "angle_dependent_friction", "stiction")
ANGLE_EFFECTS = ("clearance", "stiffening_stage", "angle_dependent_friction")

#: the workflow's vocabulary; EFFECTS adds spring_mass ("a missing inertia")
ISSUE_VOCABULARY = (
    "viscous_damping",
    "coulomb_friction",
    "centrifugal_friction",
    "angle_dependent_friction",
    "clearance",
    "stiffening_stage",
    "stiction",
    "fractional_damping",
)
VOCABULARY = tuple(EFFECTS)
#: pairs the closed-form evaluation does not combine (the spring mass splits a linear spring)
EXCLUSIVE = {"spring_mass": ("clearance", "stiffening_stage")}


def compatible(effects) -> tuple[bool, str]:
    s = set(effects)
    for a, others in EXCLUSIVE.items():
        for b in others:
            if a in s and b in s:
                return False, f"{a} and {b} are not combined (the spring mass splits a linear spring)"
    return True, ""


def effect(name: str) -> Effect:
    if name == SPRING.name:
        return SPRING
    if name in (FRICTION.name, NUISANCE.name):
        return {FRICTION.name: FRICTION, NUISANCE.name: NUISANCE}[name]
    try:
        return EFFECTS[name]
    except KeyError:
        raise ParameterError(
            "effect", f"unknown effect {name!r}; the vocabulary is {', '.join(VOCABULARY)}", name
        ) from None


def parse_effects(text) -> tuple[str, ...]:
    """'coulomb_friction,viscous_damping' (or a list) → canonical, validated tuple (library order)."""
    if text is None:
        return ()
    items = [s.strip() for s in (text.split(",") if isinstance(text, str) else text)]
    items = [s for s in items if s and s not in ("none", "spring", "linear_spring")]
    for s in items:
        effect(s)
    with_req = set(items)
    for s in items:
        with_req.update(EFFECTS[s].requires)
    ok, why = compatible(with_req)
    if not ok:
        raise ParameterError("effects", why, ",".join(items))
    return tuple(n for n in VOCABULARY if n in with_req)


def model_keys(effects, *, presliding: bool = False, angle_offset: bool = False) -> list[str]:
    """Parameter keys of "a spring plus `effects`": with presliding, the friction's compliance and
    Dahl exponent whenever a friction effect is present; with angle_offset, the angle-sensor offset
    whenever an effect depends on the twist itself (ANGLE_EFFECTS)."""
    keys = SPRING.keys()
    for n in effects:
        keys += EFFECTS[n].keys()
    if presliding and any(n in FRICTION_EFFECTS for n in effects):
        keys += FRICTION.keys()
    if angle_offset and any(n in ANGLE_EFFECTS for n in effects):
        keys += NUISANCE.keys()
    return keys


# --------------------------------------------------------------------------------------------- grids
@dataclass(frozen=True)
class RigGrid:
    """Prescribed twist of n tests over one period on `m` uniform phases φ_j = (j + ½)/m [rad, rad/s]."""

    phase: np.ndarray  # (m,)
    theta: np.ndarray  # (n, m) twist [rad]
    rate: np.ndarray  # (n, m) twist rate [rad/s]
    omega_rig: np.ndarray  # (n, 1) 2πf [rad/s]
    amplitude: np.ndarray  # (n, 1) [rad]
    pretwist: np.ndarray  # (n, 1) [rad]
    speed: np.ndarray  # (n, 1) DMF speed Ω [rad/s]
    frequency: np.ndarray = field(default=None)  # (n, 1) [Hz]

    @staticmethod
    def build(*, pretwist, amplitude, frequency, speed, m: int) -> RigGrid:
        """Grid from per-test arrays [rad, rad, Hz, rad/s]."""
        col = lambda x: np.asarray(x, float).reshape(-1, 1)  # noqa: E731
        th0, a, f, s = col(pretwist), col(amplitude), col(frequency), col(speed)
        ph = (np.arange(m) + 0.5) / m
        w = 2 * math.pi * f
        theta = th0 + a * np.sin(2 * math.pi * ph)[None, :]
        rate = a * w * np.cos(2 * math.pi * ph)[None, :]
        return RigGrid(phase=ph, theta=theta, rate=rate, omega_rig=w, amplitude=a, pretwist=th0, speed=s, frequency=f)

    @cached_property
    def substeps(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Half-phase substeps of the presliding friction (`_presliding_friction`): (twist increments
        (n, 2m) [rad], twist at the substep midpoints (n, 2m) [rad], rate there (n, 2m) [rad/s]); the
        grid is fixed for a fit, so these are computed once."""
        m = self.phase.size
        pb = np.arange(2 * m + 1) / (2 * m)
        pm = (np.arange(2 * m) + 0.5) / (2 * m)
        dth = np.ascontiguousarray(np.diff(self.pretwist + self.amplitude * np.sin(2 * math.pi * pb)[None, :], axis=1))
        th_m = self.pretwist + self.amplitude * np.sin(2 * math.pi * pm)[None, :]
        rate_m = self.amplitude * self.omega_rig * np.cos(2 * math.pi * pm)[None, :]
        return dth, th_m, rate_m

    def subset(self, idx) -> RigGrid:
        idx = np.asarray(idx)
        return RigGrid(
            phase=self.phase,
            theta=self.theta[idx],
            rate=self.rate[idx],
            omega_rig=self.omega_rig[idx],
            amplitude=self.amplitude[idx],
            pretwist=self.pretwist[idx],
            speed=self.speed[idx],
            frequency=self.frequency[idx],
        )


# ------------------------------------------------------------------------------------ fast evaluation
@njit(cache=True)
def _lugre_periodic(phase, amp, w, fc, fs, vs, sigma0, substeps):
    """Steady-state LuGre torque σ0·z (σ1 = σ2 = 0) for twist rates A·ω·cos(2πφ) of n tests on the
    phases of one period. The integration starts at phase 0 (the fastest sliding, far from the
    reversals) on the steady sliding deflection z = sign(v)·g(v)/σ0, which is the periodic state
    there to within exp(−A/pre-sliding twist); each substep uses the exact solution of
    ż = v − σ0·|v|·z/g(v) for frozen v (000 eq 1)."""
    n = amp.shape[0]
    m = phase.shape[0]
    out = np.empty((n, m))
    for i in range(n):
        period = 2.0 * math.pi / w[i]
        dt = period / m / substeps
        gmin = 1e-3 * fc[i] + sigma0[i] * 1e-6
        v0 = amp[i] * w[i] * math.cos(-math.pi / m)
        g0 = fc[i] + (fs[i] - fc[i]) * math.exp(-((v0 / vs[i]) ** 2))
        z = (1.0 if v0 > 0 else -1.0) * max(g0, gmin) / sigma0[i]
        for rep in range(1, 2):
            for j in range(m):
                for s in range(substeps):
                    # from phase (j − ½)/m to (j + ½)/m
                    ph = (j - 0.5 + (s + 0.5) / substeps) / m
                    v = amp[i] * w[i] * math.cos(2.0 * math.pi * ph)
                    g = fc[i] + (fs[i] - fc[i]) * math.exp(-((v / vs[i]) ** 2))
                    if g < gmin:
                        g = gmin
                    a = sigma0[i] * abs(v) / g
                    if a > 0.0:
                        zs = v / a
                        z = zs + (z - zs) * math.exp(-a * dt)
                    else:
                        z += v * dt
                if rep == 1:
                    out[i, j] = sigma0[i] * z
    return out


@njit(cache=True)
def _dahl_periodic(dtheta, cap, sigma0, alpha):
    """Periodic friction torque [N·m] of Dahl's law (module FRICTION) under a prescribed twist.

    dtheta (n, B): twist increments of B substeps covering one period [rad]; cap (n, B): the capacity g
    at each substep's midpoint [N·m]; sigma0: stick stiffness 1/C [N·m/rad] (inf: rigid stick);
    alpha: Dahl's exponent. For frozen g the law has an exact solution over a substep of twist h:
        α = 1:  e ← e·exp(−σ0·h/g);   α ≠ 1:  |e|^(1−α) ← |e|^(1−α) − (1−α)·σ0·h/g   (floored at 0)
    (Jenkins, α = 0: e falls linearly — the stick spring — and stops at 0, sliding). The state starts
    sliding backward (T_f = −g) at the twist minimum, phase ¾ — the end of a whole half-stroke 2A of
    sliding, exact once the presliding twist is below 2A — and runs the last quarter period; then it
    repeats the period that is returned until its end state is its start state to 1e-10·g (once for
    a presliding twist below 2A; the exponential law's memory exp(−4A·σ0/g) per period needs a few
    more where C·g is comparable with A). Returns T_f after each substep of that period (n, B)."""
    n, B = dtheta.shape
    out = np.empty((n, B))
    b_min = (3 * B) // 4  # substep starting at phase ¾, the twist minimum
    for i in range(n):
        F = -cap[i, b_min]
        F_start = F
        for rep in range(12):
            if rep == 1:
                F_start = F
            elif rep > 1:
                if abs(F - F_start) <= 1e-10 * max(abs(cap[i, 0]), 1e-12):
                    break
                F_start = F
            for b in range(b_min if rep == 0 else 0, B):
                dth = dtheta[i, b]
                g = max(cap[i, b], 1e-12)
                if dth != 0.0:
                    s = 1.0 if dth > 0.0 else -1.0
                    e = 1.0 - s * F / g
                    if not math.isfinite(sigma0) or abs(e) < 1e-15:
                        e = 0.0  # sliding at the capacity (most of a cycle): nothing to step
                    else:
                        h = sigma0 * abs(dth) / g
                        mag = abs(e)
                        if abs(alpha - 1.0) < 1e-9:
                            mag = mag * math.exp(-h)
                        elif alpha == 0.0:
                            mag = mag - h if mag > h else 0.0
                        elif alpha < 1.0:
                            u = math.exp((1.0 - alpha) * math.log(mag)) - (1.0 - alpha) * h
                            mag = math.exp(math.log(u) / (1.0 - alpha)) if u > 0.0 else 0.0
                        else:
                            mag = (math.exp((1.0 - alpha) * math.log(mag)) + (alpha - 1.0) * h) ** (
                                -1.0 / (alpha - 1.0)
                            )
                        if mag < 1e-12:
                            mag = 0.0  # at the capacity to 1e-12 of it: sliding (no long tail to step)
                        e = mag if e >= 0.0 else -mag
                    F = s * g * (1.0 - e)
                if rep >= 1:
                    out[i, b] = F
    return out


def _presliding_friction(grid, cap_fn, p, stribeck):
    """Dahl friction (FRICTION) on the grid's phases: substeps at every half phase interval, so that the
    twist extremes (phases ¼ and ¾, multiples of 1/m for m a multiple of 4) are substep ends.
    cap_fn(theta, rate) → capacity without stiction [N·m] (n, ·); stribeck: (ΔT, v_s [rad/s]) or None."""
    dth, th_m, rate_m = grid.substeps
    g = cap_fn(th_m, rate_m)
    if stribeck is not None:
        dT, vs = stribeck
        g = g + dT * np.exp(-((rate_m / vs) ** 2))
    g = np.ascontiguousarray(np.broadcast_to(g, dth.shape), dtype=float)
    c = p.get("friction.compliance_deg_per_Nm", 0.0) * DEG
    sigma0 = 1.0 / c if c > 0 else math.inf
    F = _dahl_periodic(dth, g, sigma0, float(p.get("friction.dahl_exponent", 1.0)))
    # substep b ends at phase (b + 1)/(2m): the grid's phases (j + ½)/m are the ends of b = 2j
    return F[:, 0::2]


def _spring_torque(effects, p, grid, th=None):
    k = p["spring.stiffness_Nm_per_deg"] / DEG
    th = grid.theta if th is None else th
    if "clearance" in effects:
        g = p["clearance.clearance_deg"] * DEG
        return k * np.sign(th) * np.maximum(0.0, np.abs(th) - g)
    return k * th


def _tap_torque(effects, p, grid, th):
    """The spring torque a redirection tap reads at twist th [rad] (the driven half with a spring mass)."""
    ts = _spring_torque(effects, p, grid, th)
    if "spring_mass" in effects:
        k = p["spring.stiffness_Nm_per_deg"] / DEG
        r = 1.0 / (1.0 - p["spring_mass.inertia_kgm2"] * grid.omega_rig**2 / (4.0 * k))
        ts = k * grid.pretwist + (2.0 - r) * k * (th - grid.pretwist)
    return ts


def rig_torque(effects, p: dict, grid: RigGrid, *, lugre_substeps: int = 2) -> np.ndarray:
    """Steady-state torque at the held side [N·m], shape (n tests, m phases), of the spring plus
    `effects` with parameter values `p` (keys "<effect>.<param>", engineering units).

    With "friction.compliance_deg_per_Nm" in p the whole friction torque — Coulomb, centrifugal,
    angle-dependent and stiction's Stribeck term summed into one capacity g — follows Dahl's law with
    that compliance and "friction.dahl_exponent" (FRICTION, `_dahl_periodic`); without it friction is
    rigid-plastic (Coulomb's jump) and stiction a LuGre element of pre-sliding twist PRESLIDE, the
    model the project's own synthetic data use. "nuisance.angle_offset_deg" shifts the twist the
    elastic and angle-dependent terms see (true = measured − offset)."""
    effects = set(effects)
    ok, why = compatible(effects)
    if not ok:
        raise ParameterError("effects", why)
    a0 = p.get("nuisance.angle_offset_deg", 0.0) * DEG
    th = grid.theta - a0 if a0 else grid.theta
    ts = _spring_torque(effects, p, grid, th)
    if "spring_mass" in effects:
        # halves of stiffness 2k around the mass J: steady state of the linear 1-DOF middle node
        k = p["spring.stiffness_Nm_per_deg"] / DEG
        r = 1.0 / (1.0 - p["spring_mass.inertia_kgm2"] * grid.omega_rig**2 / (4.0 * k))
        dyn = k * (grid.theta - grid.pretwist)
        T = k * (grid.pretwist - a0) + r * dyn
        ts = _tap_torque(effects, p, grid, th)
    else:
        T = ts.copy()
    if "viscous_damping" in effects:
        T += (p["viscous_damping.damping_Nms_per_deg"] / DEG) * grid.rate
    if "stiffening_stage" in effects:
        k2 = p["stiffening_stage.stiffness_Nm_per_deg"] / DEG
        knee = p["stiffening_stage.knee_deg"] * DEG
        T += k2 * np.sign(th) * np.maximum(0.0, np.abs(th) - knee)
    tc = p.get("coulomb_friction.torque_Nm", 0.0) if "coulomb_friction" in effects else 0.0
    t1000 = p["centrifugal_friction.torque_at_1000rpm_Nm"] if "centrifugal_friction" in effects else 0.0
    q = (
        (p["angle_dependent_friction.p1_Nm_per_deg"] / DEG) / (p["spring.stiffness_Nm_per_deg"] / DEG)
        if "angle_dependent_friction" in effects
        else 0.0
    )
    if "friction.compliance_deg_per_Nm" in p and any(e in effects for e in FRICTION_EFFECTS):
        base = tc + t1000 * (grid.speed / OMEGA_1000) ** 2  # (n, 1)

        def cap_fn(theta, rate):
            return base + (q * np.abs(_tap_torque(effects, p, grid, theta - a0)) if q else 0.0)

        stribeck = (
            (p["stiction.breakaway_excess_Nm"], p["stiction.stribeck_speed_deg_s"] * DEG)
            if "stiction" in effects
            else None
        )
        T += _presliding_friction(grid, cap_fn, p, stribeck)
    else:
        sgn = np.clip(grid.rate / V_MIN, -1.0, 1.0)
        cap = t1000 * (grid.speed / OMEGA_1000) ** 2 + q * np.abs(ts)
        if "stiction" in effects:
            n = grid.theta.shape[0]
            dT = p["stiction.breakaway_excess_Nm"]
            vs = p["stiction.stribeck_speed_deg_s"] * DEG
            fs = tc + dT
            full = lambda x: np.full(n, float(x))  # noqa: E731
            T += _lugre_periodic(
                grid.phase,
                grid.amplitude[:, 0],
                grid.omega_rig[:, 0],
                full(tc),
                full(fs),
                full(vs),
                full(max(fs, 1e-9) / PRESLIDE),
                lugre_substeps,
            )
        else:
            cap = cap + tc
        T += cap * sgn
    if "fractional_damping" in effects:
        beta = p["fractional_damping.order"]
        b = p["fractional_damping.coefficient_1Hz_Nm_per_deg"] / DEG / (2 * math.pi) ** beta
        T += b * grid.omega_rig**beta * grid.amplitude * np.sin(2 * math.pi * grid.phase[None, :] + beta * math.pi / 2)
    return T


# -------------------------------------------------------------------------------------- core model
def fractional_coefficient_si(p) -> float:
    """002's b [N·m·s^β/rad] from the fitted |b·(iω)^β| at 1 Hz [N·m/°]."""
    beta = p["fractional_damping.order"]
    return p["fractional_damping.coefficient_1Hz_Nm_per_deg"] / DEG / (2 * math.pi) ** beta


def _friction_normal(effects, p, k, tc) -> NormalForce:
    """One normal force carrying the whole friction capacity (radius 1 m: force = torque)."""
    t1000 = p["centrifugal_friction.torque_at_1000rpm_Nm"] if "centrifugal_friction" in effects else 0.0
    taps = ()
    if "angle_dependent_friction" in effects:
        taps = (
            SpringTap(element="spring", kind="linear", factor=(p["angle_dependent_friction.p1_Nm_per_deg"] / DEG) / k),
        )
    return NormalForce(bias=tc, mass=t1000 / OMEGA_1000**2, radius=1.0, taps=taps)


def _presliding_element(effects, p, k, tc):
    """The core element of Dahl's law (FRICTION): α = 1 is LuGreFriction with σ1 = σ2 = 0 (000 eq 1),
    α = 0 JenkinsFriction; stiction's Stribeck term needs LuGre. The core's LuGre scales the breakaway
    with the normal force (F_s = μ_s·F_n): exact for stiction on Coulomb friction alone (F_n constant)."""
    alpha = float(p.get("friction.dahl_exponent", 1.0))
    c = p["friction.compliance_deg_per_Nm"] * DEG
    normal = _friction_normal(effects, p, k, tc)
    if "stiction" in effects or abs(alpha - 1.0) < 1e-9:
        fs_ratio = 1.0
        if "stiction" in effects:
            fs_ratio = 1.0 + p["stiction.breakaway_excess_Nm"] / max(tc, 1e-12)
        if abs(alpha - 1.0) > 1e-9:
            raise ParameterError(
                "friction.dahl_exponent", "stiction's Stribeck term is a LuGre element in the core: α must be 1", alpha
            )
        sigma0 = 1.0 / c if c > 0 else (tc + p.get("stiction.breakaway_excess_Nm", 0.0)) / PRESLIDE
        return LuGreFriction(
            name="coulomb",
            a="primary",
            b="secondary",
            sigma0=sigma0,
            sigma1=0.0,
            sigma2=0.0,
            mu_c=1.0 / fs_ratio,
            mu_s=1.0,
            v_s=p["stiction.stribeck_speed_deg_s"] * DEG if "stiction" in effects else 1.0,
            radius=1.0,
            normal=NormalForce(
                bias=normal.bias * fs_ratio,
                mass=normal.mass * fs_ratio,
                radius=1.0,
                taps=tuple(SpringTap(element=t.element, kind=t.kind, factor=t.factor * fs_ratio) for t in normal.taps),
            ),
        )
    if alpha == 0.0 and c > 0:
        return JenkinsFriction(
            name="coulomb", a="primary", b="secondary", stiffness=1.0 / c, mu=1.0, radius=1.0, normal=normal
        )
    raise ParameterError(
        "friction.dahl_exponent",
        "the core has Dahl's law for α = 0 (JenkinsFriction, compliance > 0) "
        "and α = 1 (LuGreFriction) only; the fast rig evaluation takes any α",
        alpha,
    )


def rigid_friction_elements(effects, p, k, tc, *, spring="spring", v_min=V_MIN, prefix=""):
    """Coulomb's jump (Karnopp band v_min [rad/s]) per friction effect between "primary" and
    "secondary"; stiction as LuGre of pre-sliding twist PRESLIDE. k [N·m/rad]: the rate of the
    element `spring` whose torque presses the angle-dependent friction; tc [N·m]: the Coulomb level
    (stiction's sliding level). prefix: of the element names (the order-track diagnosis adds these to
    a preset's DMF, diagnosis/orders.py)."""
    a, b = "primary", "secondary"
    els = []
    if "stiction" in effects:
        fs = tc + p["stiction.breakaway_excess_Nm"]
        els.append(
            LuGreFriction(
                name=prefix + "coulomb",
                a=a,
                b=b,
                sigma0=max(fs, 1e-9) / PRESLIDE,
                sigma1=0.0,
                sigma2=0.0,
                mu_c=tc / fs if fs > 0 else 0.0,
                mu_s=1.0,
                v_s=p["stiction.stribeck_speed_deg_s"] * DEG,
                radius=1.0,
                normal=NormalForce(bias=fs),
            )
        )
    elif "coulomb_friction" in effects:
        els.append(CoulombFriction.constant_torque(name=prefix + "coulomb", a=a, b=b, torque=tc, v_min=v_min))
    if "centrifugal_friction" in effects:
        els.append(
            CoulombFriction(
                name=prefix + "centrifugal",
                a=a,
                b=b,
                mu=1.0,
                radius=1.0,
                v_min=v_min,
                normal=NormalForce(mass=p["centrifugal_friction.torque_at_1000rpm_Nm"] / OMEGA_1000**2, radius=1.0),
            )
        )
    if "angle_dependent_friction" in effects:
        els.append(
            CoulombFriction(
                name=prefix + "angle_friction",
                a=a,
                b=b,
                mu=1.0,
                radius=1.0,
                v_min=v_min,
                normal=NormalForce(
                    taps=(
                        SpringTap(
                            element=spring,
                            kind="linear",
                            factor=(p["angle_dependent_friction.p1_Nm_per_deg"] / DEG) / k,
                        ),
                    )
                ),
            )
        )
    return els


def rig_model(effects, p: dict, *, name: str = "diagnosis-rig", band_low: float = 0.05, inertias=(0.1, 0.05)) -> Model:
    """The same model as `rig_torque`, built from the core's elements (primary driven, secondary held on
    dmflab.analyses.rig.torsion_rig). band_low [Hz]: lower edge of the fractional damper's band."""
    effects = set(effects)
    a, b = "primary", "secondary"
    k = p["spring.stiffness_Nm_per_deg"] / DEG
    if "clearance" in effects:
        spring = StagedSpring(
            name="spring",
            a=a,
            b=b,
            stiffnesses=(k,),
            gaps=(p["clearance.clearance_deg"] * DEG,),
            compression_only=False,
        )
    else:
        spring = Spring(name="spring", a=a, b=b, stiffness=k)
    els = [spring]
    nodes = [Inertia(name=a, inertia=inertias[0]), Inertia(name=b, inertia=inertias[1])]
    if "spring_mass" in effects:
        nodes.insert(1, Inertia(name="arc_springs", inertia=p["spring_mass.inertia_kgm2"]))
        els = [
            Spring(name="spring", a=a, b="arc_springs", stiffness=2 * k),
            Spring(name="spring_b", a="arc_springs", b=b, stiffness=2 * k),
        ]
    if "viscous_damping" in effects:
        els.append(ViscousDamper(name="viscous", a=a, b=b, damping=p["viscous_damping.damping_Nms_per_deg"] / DEG))
    if "stiffening_stage" in effects:
        els.append(
            StagedSpring(
                name="stage2",
                a=a,
                b=b,
                stiffnesses=(p["stiffening_stage.stiffness_Nm_per_deg"] / DEG,),
                gaps=(p["stiffening_stage.knee_deg"] * DEG,),
                compression_only=False,
            )
        )
    tc = p.get("coulomb_friction.torque_Nm", 0.0) if "coulomb_friction" in effects else 0.0
    if "friction.compliance_deg_per_Nm" in p and any(e in effects for e in FRICTION_EFFECTS):
        els.append(_presliding_element(effects, p, k, tc))
    else:
        els += rigid_friction_elements(effects, p, k, tc)
    if "fractional_damping" in effects:
        els.append(
            FractionalDamper(
                name="fractional",
                a=a,
                b=b,
                coefficient=fractional_coefficient_si(p),
                order=p["fractional_damping.order"],
                band_low=band_low,
            )
        )
    ok, why = compatible(effects)
    if not ok:
        raise ParameterError("effects", why)
    return Model(
        name=name,
        inertias=tuple(nodes),
        elements=tuple(els),
        description="linear spring plus " + (", ".join(sorted(effects)) or "nothing"),
    )


def core_rig_torque(
    model: Model,
    *,
    pretwist: float,
    amplitude: float,
    frequency: float,
    speed: float,
    samples: int = 1024,
    tol: float = 1e-6,
) -> tuple[np.ndarray, np.ndarray]:
    """Steady-state torque at the held side over one period from the core [rad, rad, Hz, rad/s]:
    (phases (samples + 1,) from 0 to 1, torque [N·m]). Stateless rigs are simulated over one period
    (their torque is periodic at once); rigs with states (LuGre, fractional) go through the periodic
    steady state of dmflab.analyses.hysteresis.rig_loop."""
    from ..analyses.hysteresis import rig_loop
    from ..analyses.rig import torsion_rig
    from ..solvers.assembly import assemble
    from ..solvers.simulate import simulate

    rig = torsion_rig(
        model,
        amplitude=amplitude,
        frequency=frequency,
        pretwist=pretwist,
        speed=speed,
        driven="primary",
        held="secondary",
    )
    asm = assemble(rig)
    if asm.y0.size == 0:
        res = simulate(asm, duration=1.0 / frequency, n_output=samples + 1, rtol=1e-8)
        return np.linspace(0.0, 1.0, samples + 1), res.signal("secondary.torque").copy()
    loop = rig_loop(
        asm,
        driven="primary",
        held="secondary",
        amplitude=amplitude,
        frequency=frequency,
        pretwist=pretwist,
        speed=speed,
        samples=samples,
        tol=tol,
    )
    return (loop.time - loop.time[0]) * frequency, loop.torque.copy()
