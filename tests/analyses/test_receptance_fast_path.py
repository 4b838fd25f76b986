"""Linear fast path (analyses/receptance.py): the receptance X = (K − ω²M + iωC)⁻¹F against a closed
form, against DMF Lab's own time-integrated steady states, and against the independent `opentorsion`
package; dispatch by method="auto"."""

import math

import numpy as np
import pytest

from dmflab.analyses.dynamic_stiffness import dynamic_stiffness_sweep
from dmflab.analyses.linear import complex_stiffness_002, linearize, modes
from dmflab.analyses.order_tracking import order_track
from dmflab.analyses.receptance import (
    frequency_response,
    is_linear,
    linear_network,
    linearised_order_track,
    nonlinear_parts,
    order_track_receptance,
    receptance,
)
from dmflab.errors import ModelError
from dmflab.models.elements import FractionalDamper, Spring, ViscousDamper
from dmflab.models.excitations import OrderTorque, SpeedControl
from dmflab.models.network import Inertia, Model
from dmflab.models.presets import build_preset, get_preset

DEG = math.pi / 180


def _chain(n: int, *, speed: float = 100.0, forced: bool = True) -> Model:
    """n inertias in a row, springs and dampers between neighbours; order-2 torque on the first,
    a PI speed controller (which holds the rigid-body mode) on the last."""
    names = ["primary"] + [f"m{i}" for i in range(1, n - 1)] + ["secondary"]
    J = [0.12, 0.03, 0.05][: n - 1] + [0.08]
    els = []
    for i in range(n - 1):
        els += [Spring(name=f"k{i + 1}", a=names[i], b=names[i + 1], stiffness=(600.0, 900.0)[i % 2]),
                ViscousDamper(name=f"c{i + 1}", a=names[i], b=names[i + 1], damping=(0.6, 0.3)[i % 2])]
    tq = ((OrderTorque(node="primary", mean=20.0, orders=(2.0,), amplitudes=(0.5,), phases=(0.3,)),
           SpeedControl(node="secondary", kp=2.0, ki=40.0, feedforward=-20.0)) if forced else ())
    return Model(name=f"chain{n}", inertias=tuple(Inertia(name=x, inertia=j) for x, j in zip(names, J)),
                 elements=tuple(els), torques=tq, speed=speed)


def test_one_dof_receptance_equals_closed_form():
    """J·φ̈ + c·φ̇ + k·φ = F·cos ωt: |X| = F/√((k − Jω²)² + (cω)²), arg X = −atan2(cω, k − Jω²)
    (Rao, Mechanical Vibrations, ch. 3: damped response to a harmonic force); the speed is iω·X and the spring torque k·X."""
    J, k, c, F = 0.02, 800.0, 0.4, 3.0
    m = Model(name="sdof", inertias=(Inertia(name="rotor", inertia=J),),
              elements=(Spring(name="s", a="rotor", b="ground", stiffness=k),
                        ViscousDamper(name="d", a="rotor", b="ground", damping=c)))
    f = np.linspace(0.5, 60.0, 237)
    w = 2 * np.pi * f
    fr = frequency_response(m, frequencies=f, node="rotor", torque=F,
                            signals=("rotor.angle", "rotor.speed", "s.torque", "d.torque"))
    amp = F / np.sqrt((k - J * w ** 2) ** 2 + (c * w) ** 2)
    np.testing.assert_allclose(fr.amplitude("rotor.angle"), amp, rtol=1e-12)
    np.testing.assert_allclose(fr.phase("rotor.angle"), -np.arctan2(c * w, k - J * w ** 2), atol=1e-12)
    np.testing.assert_allclose(fr.amplitude("rotor.speed"), w * amp, rtol=1e-12)
    np.testing.assert_allclose(fr.amplitude("s.torque"), k * amp, rtol=1e-12)
    np.testing.assert_allclose(fr.amplitude("d.torque"), c * w * amp, rtol=1e-12)
    assert fr.method == "receptance"


SIGNALS = ("secondary.speed", "k1.torque", "primary.angle - secondary.angle", "primary.torque", "k1.twist_rate")


@pytest.fixture(scope="module", params=[2, 3], ids=["2-inertia", "3-inertia"])
def tracks(request):
    m = _chain(request.param)
    speeds = np.array([300.0, 600.0, 900.0]) * math.pi / 30
    fast = order_track(m, speeds=speeds, orders=(2.0,), signals=SIGNALS)
    slow = order_track(m, speeds=speeds, orders=(2.0,), signals=SIGNALS, method="integration")
    return fast, slow


def test_auto_order_track_of_a_linear_chain_takes_the_receptance_path(tracks):
    fast, slow = tracks
    assert fast.method == "receptance" and np.all(fast.periods == 0)
    assert slow.method.startswith("stepped steady state") and np.all(slow.periods > 0)
    assert list(fast.kinds) == ["periodic"] * 3


def test_receptance_order_track_equals_integrated_steady_state(tracks):
    """Amplitude and phase of every signal agree with the integrated periodic steady state (tol 1e-5,
    rtol of the integrator from steady_state.default_rtol): measured ≤ 2e-6 relative in amplitude and
    ≤ 1.2e-5 rad in phase, so 2e-5 and 1e-4 rad leave room for the integrator's tolerance without
    admitting an error in a matrix (a 1 % wrong stiffness moves the 2nd order by far more). The
    order torque's phase modulation q·φ̃ that the receptance drops is ~1e-4 rad here, its effect
    ~1e-8."""
    fast, slow = tracks
    for s in SIGNALS:
        np.testing.assert_allclose(fast.amplitudes[s], slow.amplitudes[s], rtol=2e-5, err_msg=s)
        dphi = np.angle(np.exp(1j * (fast.phases[s] - slow.phases[s])))
        assert np.max(np.abs(dphi)) < 1e-4, s
    # means: the static state (speeds absolute); the integrated means carry the steady-state residual
    np.testing.assert_allclose(fast.means["secondary.speed"], slow.means["secondary.speed"], rtol=1e-7)
    np.testing.assert_allclose(fast.means["k1.torque"], 20.0, rtol=1e-12)   # carries the mean load
    np.testing.assert_allclose(slow.means["k1.torque"], 20.0, rtol=2e-5)


@pytest.mark.parametrize("n", [2, 3])
def test_order_track_receptance_dissipation_balance(n):
    """An invariant the integrator does not enter: at steady state the input power of the order
    torque ½·Re(F̄·iωX) equals the mean power the dampers and the controller dissipate,
    ½·Σ c·ω²·|gᵀX|² + ½·k_p·ω²·|X_sec|²."""
    m = _chain(n)
    net = linear_network(m)
    w = np.array([20.0, 63.0, 140.0])
    F = np.zeros((w.size, len(net.nodes)), complex)
    F[:, 0] = 0.5 * np.exp(0.3j)
    X = net.solve(w, F)
    p_in = 0.5 * np.real(np.conj(F[:, 0]) * 1j * w * X[:, 0])
    twist = X @ net.G.T
    p_out = 0.5 * (w ** 2) * (np.abs(twist) ** 2 @ net.c_el) + 0.5 * 2.0 * w ** 2 * np.abs(X[:, -1]) ** 2
    np.testing.assert_allclose(p_in, p_out, rtol=1e-10)


@pytest.fixture(scope="module")
def rig_sweeps():
    m = _chain(3)
    kw = dict(frequencies=[3.0, 12.0], amplitudes=[0.01, 0.02], pretwists=[0.05], speed=0.0)
    return dynamic_stiffness_sweep(m, **kw), dynamic_stiffness_sweep(m, **kw, method="integration")


def test_dynamic_stiffness_receptance_equals_integrated_loops(rig_sweeps):
    """3-inertia chain on the torsion rig (primary driven, secondary held, m1 free): the loop metrics
    of the integrated loops (sweep tol 1e-4, 256 samples per loop, trapezoid area) agree with the
    receptance ellipse within 1e-3 (measured ≤ 2e-4; the integrated loop converges to 1e-4)."""
    fast, slow = rig_sweeps
    assert fast.method == "receptance" and slow.method == "integration"
    for attr in ("complex_stiffness", "dynamic_stiffness", "storage_stiffness", "loop_area", "drive_work"):
        np.testing.assert_allclose(getattr(fast, attr), getattr(slow, attr), rtol=1e-3, err_msg=attr)
    np.testing.assert_allclose(fast.phase, slow.phase, atol=1e-3)
    np.testing.assert_allclose(fast.lag_angle, slow.lag_angle, atol=1e-3)
    # a linear loop scales with θ0²: area and work, not the stiffnesses
    np.testing.assert_allclose(fast.loop_area[0, 1], 4 * fast.loop_area[0, 0], rtol=1e-12)
    np.testing.assert_allclose(fast.complex_stiffness[0, 1], fast.complex_stiffness[0, 0], rtol=1e-12)


def test_auto_picks_receptance_for_the_linear_002_preset_exactly():
    """equivalent-fractional (002) is linear by construction, fractional damper included: auto takes
    the receptance path and returns 002 eq 23 in closed form (the exact (iω)^β, to rounding)."""
    model = build_preset("equivalent-fractional")
    assert is_linear(model)
    p = get_preset("equivalent-fractional").si_values()
    f = np.arange(1.0, 31.0)
    sw = dynamic_stiffness_sweep(model, frequencies=f, amplitudes=[2.5 * DEG], pretwists=[20 * DEG])
    assert sw.method == "receptance"
    K = complex_stiffness_002(f, b=p["b"], beta=p["beta"], c=p["C"], c_eq=p["c_eq"], k_e=p["k_e"], m_e=p["m_e"],
                              R=p["R"], c_e=p["c_e"], p1=p["p1"], side="held")
    np.testing.assert_allclose(sw.complex_stiffness[0, 0], np.abs(K), rtol=1e-10)
    np.testing.assert_allclose(sw.phase[0, 0], np.angle(K), atol=1e-10)
    np.testing.assert_allclose(sw.analytic, K, rtol=1e-10)
    Kd = complex_stiffness_002(f, b=p["b"], beta=p["beta"], c=p["C"], c_eq=p["c_eq"], k_e=p["k_e"], m_e=p["m_e"],
                               R=p["R"], c_e=p["c_e"], p1=p["p1"], side="driven")
    np.testing.assert_allclose(sw.drive_work[0, 0], math.pi * (2.5 * DEG) ** 2 * Kd.imag, rtol=1e-10)


def test_nonsmooth_presets_refuse_the_fast_path():
    """Friction, end stops and contacts keep auto on the integrating/HB path; forcing the fast path
    is an error that names the element."""
    arc = build_preset("arc-spring-5-mass")
    why = nonlinear_parts(arc)
    assert any("CoulombFriction" in w for w in why) and not is_linear(arc)
    with pytest.raises(ModelError, match="CoulombFriction"):
        order_track(arc, speeds=[100.0], orders=(2.0,), method="receptance")
    with pytest.raises(ModelError, match="not linear"):
        dynamic_stiffness_sweep(arc, frequencies=[5.0], amplitudes=[DEG], method="receptance")
    hd = build_preset("heavy-duty-sliding-shoe")
    assert any("ContactSpring" in w for w in nonlinear_parts(hd))
    # a spring to ground on a spinning model winds up: refused although every element is linear
    m = _chain(2).with_elements(Spring(name="tie", a="primary", b="ground", stiffness=10.0))
    assert any("winds up" in w for w in nonlinear_parts(m))


def test_large_order_torque_modulation_falls_back_to_integration():
    """OrderTorque's phase depends on the node's angle: when q·|φ̃| exceeds the limit the fast path is
    refused (strict) and auto integrates instead."""
    m = _chain(2, speed=100.0)
    big = m.replace(torques=(OrderTorque(node="primary", mean=20.0, orders=(2.0,), amplitudes=(400.0,)),
                             m.torques[1]))
    with pytest.raises(ModelError, match="phase modulation"):
        order_track(big, speeds=[60.0], orders=(2.0,), method="receptance")


def test_linearised_model_receptance_equals_state_space_solve():
    """receptance() on linearize()'s LinearModel (arc-spring DMF, friction stuck and 'equivalent'):
    the second-order solve (K − ω²M + iωC + iH)⁻¹ equals the first-order one (iω·I − A)⁻¹ of the
    state matrix, with the loss term H/ω in A's velocity block (linear.py)."""
    arc = build_preset("arc-spring-5-mass")
    for kw in (dict(friction="stuck"), dict(friction="equivalent", amplitude=2 * DEG)):
        lin = linearize(arc, **kw)
        nf = len(lin.free_nodes)
        f = np.array([3.0, 17.0, 55.0])
        F = np.zeros(nf)
        F[0] = 1.0
        X = receptance(lin.M, lin.C, lin.K, f, F, H=lin.H)
        for i, fi in enumerate(f):
            w = 2 * np.pi * fi
            A = lin.A[:2 * nf, :2 * nf].copy()
            if lin.H is not None:
                A[nf:, nf:] -= np.linalg.solve(lin.M, lin.H) / w
            b = np.zeros(2 * nf)
            b[nf:] = np.linalg.solve(lin.M, F)
            y = np.linalg.solve(1j * w * np.eye(2 * nf) - A, b)
            np.testing.assert_allclose(X[i], y[:nf], rtol=1e-9, atol=1e-12 * np.max(np.abs(y[:nf])))


# ------------------------------------------------------------------ opentorsion cross-check


def _opentorsion_chain(n):
    ot = pytest.importorskip("opentorsion")
    J = np.linspace(0.05, 0.2, n)
    k = np.linspace(400.0, 1500.0, n - 1)
    c = np.linspace(0.2, 1.0, n - 1)
    disks = [ot.Disk(i, I=float(J[i])) for i in range(n)]
    shafts = [ot.Shaft(i, i + 1, k=float(k[i]), c=float(c[i]), I=0.0) for i in range(n - 1)]
    asm = ot.Assembly(shafts, disk_elements=disks)
    names = [f"n{i}" for i in range(n)]
    els = []
    for i in range(n - 1):
        els += [Spring(name=f"k{i}", a=names[i], b=names[i + 1], stiffness=float(k[i])),
                ViscousDamper(name=f"c{i}", a=names[i], b=names[i + 1], damping=float(c[i]))]
    model = Model(name=f"ot{n}", inertias=tuple(Inertia(name=x, inertia=float(j)) for x, j in zip(names, J)),
                  elements=tuple(els))
    return asm, model


@pytest.mark.parametrize("n", [3, 10])
def test_frequency_response_matches_opentorsion(n):
    """Same free–free chain in both libraries, unit torque at the first node, 200 frequencies: the
    complex angle responses agree to 1e-9 relative (both solve the same 2nd-order system; the
    difference is rounding of LAPACK's solve vs opentorsion's explicit inverse)."""
    asm, model = _opentorsion_chain(n)
    f = np.linspace(0.5, 80.0, 200)
    w = 2 * np.pi * f
    U = np.zeros((n, f.size), complex)
    U[0] = 1.0
    q, _ = asm.ss_response(U, w)
    fr = frequency_response(model, frequencies=f, node="n0")
    X = np.array([fr.responses[f"n{i}.angle"] for i in range(n)])
    scale = np.max(np.abs(q), axis=0)
    assert np.max(np.abs(X - q) / scale) < 1e-9
    # natural frequencies: opentorsion's eig(K, M) against DMF Lab's modes of the kernel's linearisation
    lam, _ = asm.undamped_modal_analysis()
    lam = np.sort(lam.real)
    ot_f = np.sqrt(lam[lam > 1e-6 * lam.max()]) / (2 * np.pi)
    ours = modes(linearize(model)).undamped_frequencies
    np.testing.assert_allclose(ours, ot_f, rtol=1e-9)


def test_fractional_damper_enters_with_its_exact_complex_stiffness():
    """T = b·D^β(δ): the element contributes b·(iω)^β (002 eq 18), so a rotor on a fractional damper
    to ground has X = F/(k − Jω² + b·(iω)^β) exactly."""
    J, k, b, beta = 0.01, 300.0, 2.0, 0.6
    m = Model(name="frac", inertias=(Inertia(name="r", inertia=J),),
              elements=(Spring(name="s", a="r", b="ground", stiffness=k),
                        FractionalDamper(name="fd", a="r", b="ground", coefficient=b, order=beta)))
    f = np.linspace(1.0, 50.0, 50)
    s = 2j * np.pi * f
    fr = frequency_response(m, frequencies=f, node="r", signals=("r.angle", "fd.torque"))
    X = 1.0 / (k + J * s ** 2 + b * s ** beta)
    np.testing.assert_allclose(fr.responses["r.angle"], X, rtol=1e-12)
    np.testing.assert_allclose(fr.responses["fd.torque"], b * s ** beta * X, rtol=1e-12)


def test_linearised_order_track_of_a_linear_chain_equals_the_direct_assembly():
    """Two assemblies that share no code: linearize's central-difference Jacobian of the compiled
    kernel (M, C, K of the LinearModel) and receptance.linear_network's element matrices give the same
    order track of a linear chain, to the Jacobian's rounding (h = 1e-6 of the state scale: ~1e-9)."""
    m = _chain(3)
    sp = np.array([300.0, 600.0, 900.0]) * math.pi / 30
    sig = ("secondary.speed", "primary.angle - secondary.angle", "m1.acceleration")
    a = linearised_order_track(m, speeds=sp, orders=(2.0,), signals=sig)
    b = order_track_receptance(m, speeds=sp, orders=(2.0,), signals=sig)
    assert a.method.startswith("receptance, linearised")
    for s in sig:
        np.testing.assert_allclose(a.amplitudes[s], b.amplitudes[s], rtol=1e-7, err_msg=s)
        np.testing.assert_allclose(a.phases[s], b.phases[s], atol=1e-7, err_msg=s)
        np.testing.assert_allclose(a.means[s], b.means[s], rtol=1e-7, atol=1e-12, err_msg=s)


def test_geared_chain_with_speed_load_matches_integration():
    """Transmission ratio (δ = θ_a/r − θ_b, torque −T/r on a: the kernel's convention), a damper to
    ground on the spinning wheel (its mean torque c·n·Ω) and a linear speed load: the receptance
    order track equals the integrated steady state at 1000 rpm (steady-state tol 1e-5; measured
    ≤ 5e-7 relative in amplitude, so 1e-5 is the integrator's own bound)."""
    from dmflab.models.excitations import SpeedLoad
    m = Model(name="geared", inertias=(Inertia(name="primary", inertia=0.1), Inertia(name="out", inertia=0.4),
                                       Inertia(name="wheel", inertia=0.2)),
              elements=(Spring(name="g", a="primary", b="out", ratio=2.5, stiffness=800.0),
                        ViscousDamper(name="gd", a="primary", b="out", ratio=2.5, damping=0.4),
                        Spring(name="s2", a="out", b="wheel", stiffness=300.0),
                        ViscousDamper(name="d2", a="out", b="wheel", damping=0.2),
                        ViscousDamper(name="drag", a="wheel", b="ground", damping=0.05)),
              torques=(OrderTorque(node="primary", mean=10.0, orders=(2.0,), amplitudes=(0.3,), phases=(0.2,)),
                       SpeedLoad(node="wheel", c0=1.0, c1=0.02), SpeedControl(node="out", kp=1.0, ki=10.0)),
              speed=150.0)
    sig = ("wheel.speed", "g.torque", "g.twist", "primary.angle - out.angle", "out.torque", "drag.torque")
    sp = [1000 * math.pi / 30]
    fast = order_track(m, speeds=sp, orders=(2.0,), signals=sig)
    slow = order_track(m, speeds=sp, orders=(2.0,), signals=sig, method="integration")
    assert fast.method == "receptance" and slow.kinds[0] == "periodic"
    for s in sig:
        np.testing.assert_allclose(fast.amplitudes[s], slow.amplitudes[s], rtol=1e-5, err_msg=s)
        assert abs(np.angle(np.exp(1j * (fast.phases[s][0, 0] - slow.phases[s][0, 0])))) < 1e-4, s
    assert fast.means["g.torque"][0] == pytest.approx(25.0, rel=1e-12)   # 10 N·m through the 2.5 ratio
    assert fast.means["drag.torque"][0] == pytest.approx(0.05 * 0.4 * sp[0], rel=1e-12)
