"""Energy balance of a periodic steady state per element group.

Over one period T of a periodic response every stored energy returns to its value — the kinetic
energy ½·Σ J·φ̇² (rotating frame), the springs' potential, the LuGre bristles' and the Jenkins
spring's elastic energy, the fractional damper's internal states — so the work that enters the
network equals what its elements dissipate:

    W_in = Σ_prescribed ∮ −T_elem,i dφ_i + Σ_free ∮ T_applied,i dφ_i + W_ground + W_impulse
         = Σ_e ∮ T_e·δ̇_e dt + E_impacts

T_elem,i the element torques on node i (its `.torque` signal without the applied torques), φ_i the
deviation from the mean rotation (a rigid mean rotation at constant speed stores no energy),
T_e·δ̇_e the power an element absorbs (torque on a: −T_e/r, on b: +T_e), W_ground the work of the
ground reaction in the rotating frame (elements to ground at speed: ∮ T_e·n_a·Ω/r dt) and
W_impulse / E_impacts the impulses' work at prescribed nodes and the loss of the rigid-contact
impacts, summed by the integrator (kernel.apply_impacts). The period is integrated once more from the
steady state with dense outputs and every power summed by the trapezoid rule on as many of them as
step halving shows are needed (energy_balance); each group's value is then the dissipation in that
group. Springs ("conservative") must come out near zero: their net is
the quadrature error.

Groups: friction (LuGre, Jenkins, Coulomb), viscous (viscous dampers), contacts (compliant contacts,
end stops, backlash, rigid contacts incl. impacts), fractional, conservative (springs, staged and
tabulated springs, arc-spring ends), other (absorbers, Cardan joints, pendulums: their share of the
mean-rotation energy exchange).

A Cardan joint's kinematic error e(θ) moves energy between the mean rotation and the vibration:
its twist rate δ̇ = (1 + e′)·φ̇_a − φ̇_b + e′·n_a·Ω holds the term e′·n_a·Ω that no node's deviation
carries, so ∮ T·e′·n_a·Ω dt is an input (the drive's, when node a is the driven node: a rig motor
at constant speed drives through the joint, 000 Table 3) and ∮ T·δ̇ dt the joint's dissipation.
A centrifugal pendulum (elements.CentrifugalPendulum, carrier a only) stores its energy in the
absolute frame: over a period it dissipates ∮ T·θ̇_a dt at the carrier's absolute speed, of which
∮ T·n_a·Ω dt is drawn from the mean rotation (an input, "other"); its dissipation is in "other".
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import ParameterError
from ..models.elements import (
    ArcSpringEnd,
    Backlash,
    CardanJoint,
    CentrifugalPendulum,
    ContactSpring,
    CoulombFriction,
    EndStop,
    FractionalDamper,
    JenkinsFriction,
    LuGreFriction,
    Spring,
    StagedSpring,
    TabulatedSpring,
    ViscousDamper,
)
from ..solvers import layout as L
from ..solvers.assembly import AssembledModel
from ..solvers.kernel import cardan_error, evaluate_samples
from ..solvers.simulate import integrate, sample_signals

GROUPS = ("friction", "viscous", "contacts", "fractional", "conservative", "other")


def element_group(element) -> str:
    """Energy group of an element (see the module docstring)."""
    if isinstance(element, (LuGreFriction, JenkinsFriction, CoulombFriction)):
        return "friction"
    if isinstance(element, ViscousDamper):
        return "viscous"
    if isinstance(element, (ContactSpring, EndStop, Backlash)):
        return "contacts"
    if isinstance(element, FractionalDamper):
        return "fractional"
    if isinstance(element, (Spring, StagedSpring, TabulatedSpring, ArcSpringEnd)):
        return "conservative"
    return "other"


@dataclass(frozen=True)
class EnergyBalance:
    """Work into the network and dissipation per element group over one steady-state period [J]."""

    drive_work: float  # ∮ T_in dφ_in of the driven (input) node, its impulses included [J]
    other_input_work: float  # every other input: further prescribed nodes, applied torques, ground [J]
    groups: dict  # group -> ∮ Σ T_e·δ̇_e dt over the group's elements [J]
    elements: dict  # element -> ∮ T_e·δ̇_e dt [J]
    impact_loss: float  # rigid-contact impacts (included in groups["contacts"]) [J]
    impacts: int  # number of impacts in the period
    samples: int

    @property
    def input_work(self) -> float:
        return self.drive_work + self.other_input_work

    @property
    def dissipated(self) -> float:
        """Σ groups: the energy dissipated per period [J]."""
        return float(sum(self.groups.values()))

    @property
    def closure_error(self) -> float:
        """(W_in − Σ groups) / |W_in|: how well the balance closes [-]."""
        w = self.input_work
        return (w - self.dissipated) / abs(w) if w != 0 else math.nan

    def as_dict(self):
        return dict(
            drive_work_J=self.drive_work,
            other_input_work_J=self.other_input_work,
            input_work_J=self.input_work,
            dissipated_J=self.dissipated,
            groups_J={k: float(v) for k, v in self.groups.items()},
            elements_J={k: float(v) for k, v in self.elements.items()},
            impact_loss_J=self.impact_loss,
            impacts=self.impacts,
            closure_error=self.closure_error,
            samples=self.samples,
        )


def _trapz(y, x):
    return float(np.sum(0.5 * (y[1:] + y[:-1]) * np.diff(x)))


def _applied_torques(asm: AssembledModel, t: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Applied (excitation) torque on every node at the samples [N·m]: the kernel's node torques with
    the element loop emptied (same arrays, no element evaluated)."""
    ip = asm.ip.copy()
    ip[L.H_NELEM] = 0
    ip[L.H_NPASS1] = 0
    ip[L.H_NCOULOMB0] = 0
    if hasattr(L, "H_NCPVA"):
        ip[L.H_NCPVA] = 0
    nn = len(asm.node_names)
    out = np.zeros((t.size, 4 * nn))
    evaluate_samples(np.ascontiguousarray(t, float), np.ascontiguousarray(y, float), ip, asm.fp, asm.work(), out)
    return out[:, 3 * nn : 4 * nn]


def _cardan_rate(asm: AssembledModel, k: int, e, t: np.ndarray, phi_a: np.ndarray) -> np.ndarray:
    """e′(θ_a)·n_a·Ω of a Cardan joint at the samples (the kernel's joint angle θ_a) [rad/s]."""
    fp = asm.fp
    off = int(asm.ip[int(asm.ip[L.H_ELEM_OFF]) + L.ELEM_ISTRIDE * k + 4])
    n_a = asm.ratios[e.a]
    omega0, alpha = fp[L.F_OMEGA0], fp[L.F_ALPHA]
    theta_ref = fp[L.F_THETA0] + omega0 * t + 0.5 * alpha * t * t
    out = np.empty(t.size)
    for j in range(t.size):
        _, e1, _ = cardan_error(n_a * theta_ref[j] + phi_a[j] + fp[off + 3], fp[off + 2])
        out[j] = e1 * n_a * (omega0 + alpha * t[j])
    return out


#: the adaptive quadrature starts from this many samples per period and doubles them (at most 2**17)
ADAPTIVE_START = 4096
#: accept the trapezoid sums at N samples when they differ from those at N/2 by at most this fraction of the
#: largest input or dissipation. The trapezoid's error is O(h²) where the powers are smooth (the N-sample
#: sums then lie within about a third of the difference, Richardson) and O(h) across friction's stick–slip
#: jumps (within about the difference: arc-spring-5-mass on the rig at 2000 rpm halves its difference with
#: each doubling, 2.7e-4 → 1.4e-4 → 6.8e-5 from 8192 to 32768 samples). A tenth of the 0.5 % closure every
#: preset must meet: a group's energy is reported to ±0.05 % of the largest term
ADAPTIVE_TOL = 5e-4


def energy_balance(
    asm: AssembledModel,
    y0: np.ndarray,
    t0: float,
    period: float,
    *,
    driven: str | None = None,
    samples: int | None = None,
    method: str = "auto",
    rtol: float = 1e-7,
) -> EnergyBalance:
    """Energy balance of the period [t0, t0 + period] started from the steady state y0 [s].

    `driven`: the input node whose work is `drive_work` (default: the first prescribed node).
    `samples`: the trapezoid's samples per period, used as given. Default (None): the period is
    integrated once with outputs at N_max = 4096·2^k ≥ 32/(2π) per period of the fastest element rate
    (at most 2**17: the trapezoid must resolve a compliant contact's pulse, measured on heavy-duty with
    b = 1.1e8 N·m/rad, ζ = 0.9: 1.2 % closure error at 4096 samples per revolution), and the integrals
    are evaluated on every (N_max/N)-th output for N = 4096, 8192, … until the sums at N and N/2 agree
    within ADAPTIVE_TOL of the largest term (step halving of the composite trapezoid rule: error O(h²)
    where the powers are smooth, O(h) across stick–slip transitions and impacts);
    evaluating the signals at every output costs ~4× the integration on the arc-spring rig.
    """
    adaptive = samples is None
    if samples is None:
        need = int(min(max(ADAPTIVE_START, 32 * period * asm.stiffness_estimate), 2**17))
        samples = ADAPTIVE_START
        while samples < need:
            samples *= 2
    elif int(samples) < 2:
        raise ParameterError("samples", "must be >= 2 samples per period", samples)
    t_all = np.linspace(t0, t0 + period, int(samples) + 1)
    # outputs from the dense interpolant, not by landing on each: the steps follow the dynamics
    y_all, _, st, _ = integrate(
        asm, np.asarray(y0, float), t0, t0 + period, t_all, method=method, rtol=rtol, land_on_output=False
    )
    if not adaptive:
        return _balance(asm, t_all, y_all, st, driven)
    n = min(ADAPTIVE_START, int(samples))
    prev = _balance(asm, t_all[:: int(samples) // n], y_all[:: int(samples) // n], st, driven)
    while n < samples:
        n *= 2
        cur = _balance(asm, t_all[:: int(samples) // n], y_all[:: int(samples) // n], st, driven)
        if _agree(prev, cur):
            return cur
        prev = cur
    return prev


def _terms(eb: EnergyBalance) -> np.ndarray:
    return np.array([eb.drive_work, eb.other_input_work, *eb.elements.values()])


def _agree(coarse: EnergyBalance, fine: EnergyBalance) -> bool:
    a, b = _terms(coarse), _terms(fine)
    scale = max(float(np.max(np.abs(b))), 1e-300)
    return bool(np.max(np.abs(b - a)) <= ADAPTIVE_TOL * scale)


def _balance(asm: AssembledModel, t: np.ndarray, y_out: np.ndarray, st, driven: str | None) -> EnergyBalance:
    """The balance's trapezoid sums over the outputs (t, y_out) of one period; `st` the integrator's
    statistics of that period (impulse work, impact loss)."""
    model = asm.model
    samples = t.size - 1
    sig = sample_signals(asm, t, y_out)
    col = {c: i for i, c in enumerate(asm.signal_columns())}
    omega = asm.fp[L.F_OMEGA0] + asm.fp[L.F_ALPHA] * t
    ratios = asm.ratios
    prescribed = [m.node for m in model.motions]
    if driven is None:
        driven = prescribed[0] if prescribed else None

    # ---- inputs
    applied = _applied_torques(asm, t, y_out)
    drive = 0.0
    other = 0.0
    for i, n in enumerate(asm.node_names):
        dphi = sig[:, col[f"{n}.speed"]] - ratios[n] * omega
        if n in prescribed:
            t_elem = sig[:, col[f"{n}.torque"]] - applied[:, i]
            w = _trapz(-t_elem * dphi, t)
        else:
            w = _trapz(applied[:, i] * dphi, t)
        if n == driven:
            drive += w
        else:
            other += w
    # impulses act at prescribed nodes; a held side turns at constant speed (φ̇ = 0) and takes none
    drive += st.impulse_work

    # ---- dissipation per element
    by_name = {e.name: e for e in model.elements}
    elements = {}
    groups = {g: 0.0 for g in GROUPS}
    for k, name in enumerate(asm.element_names):
        e = by_name[name]
        tq = sig[:, col[f"{name}.torque"]]
        grounded = getattr(e, "b", None) == "ground" and not isinstance(e, CardanJoint)
        if isinstance(e, CentrifugalPendulum):
            # the pendulum takes tq·θ̇_a from its carrier (−tq acts on a) at the absolute speed θ̇_a; over a
            # period its own energy (kinetic, in the absolute frame) returns, so ∮ tq·θ̇_a dt is its
            # dissipation (damping, friction, stops); the part ∮ tq·n_a·Ω dt comes from the mean
            # rotation, an input no deviation φ̇ carries (as the ground reaction below)
            w_abs = sig[:, col[f"{e.a}.speed"]]
            d = _trapz(tq * w_abs, t)
            other += _trapz(tq * ratios[e.a] * omega, t)
        elif not grounded:
            # ∮ T dδ along the twist, which stays continuous where impacts make δ̇ jump (the trapezoid
            # of T·δ̇ across a jump leaves ~1e-3 of the drive work in the springs on heavy-duty); for
            # a spring T(δ) it closes to round-off. Arc-spring ends record δ = −span and no rate.
            d = _trapz(tq, sig[:, col[f"{name}.twist"]])
            if isinstance(e, CardanJoint):
                w_kin = _trapz(tq * _cardan_rate(asm, k, e, t, sig[:, col[f"{e.a}.angle"]]), t)
                if e.a == driven:
                    drive += w_kin
                else:
                    other += w_kin
        else:
            d = _trapz(tq * sig[:, col[f"{name}.twist_rate"]], t)
            # the ground turns at −n·Ω in the rotating frame: its reaction's work is an input
            other += _trapz(tq * ratios[e.a] * omega / e.ratio, t)
        elements[name] = d
        groups[element_group(e)] += d
    groups["contacts"] += st.impact_loss
    return EnergyBalance(
        drive_work=drive,
        other_input_work=other,
        groups=groups,
        elements=elements,
        impact_loss=st.impact_loss,
        impacts=st.impacts,
        samples=int(samples),
    )
