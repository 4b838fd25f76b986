"""Reference path: the same equations in plain Python, integrated by scipy.integrate.solve_ivp.

Written independently of the compiled kernel: it walks the Model's element objects (not the flat
arrays), evaluates each element from its docstring equation, and solves the constraint elements
(Karnopp stick, rigid contacts) as one KKT system with numpy (least-norm torques in loops) instead of
the kernel's tree peeling. Agreement between the two paths is a test of the kernel, its assembly and
its integrators (tests/solvers/test_reference.py); the speed ratio is quoted in BENCHMARKS.md.
Only the state layout (which node is which state) is shared with assembly.
"""

from __future__ import annotations

import math

import numpy as np

from ..models.elements import (
    GROUND,
    ArcSpringEnd,
    Backlash,
    CardanJoint,
    CentrifugalPendulum,
    ContactSpring,
    CoulombFriction,
    EndStop,
    FractionalDamper,
    LuGreFriction,
    NormalForce,
    PendulumAbsorber,
    PolynomialSpring,
    Spring,
    StagedSpring,
    TabulatedSpring,
    ViscousDamper,
)
from ..models.excitations import (
    CardanMotion,
    ConstantTorque,
    EngineTorque,
    Harmonic,
    HarmonicTorque,
    MotionSeries,
    OrderMotion,
    OrderTorque,
    SpeedControl,
    SpeedLoad,
    StartingEngine,
    TorqueSeries,
)
from ..models.network import Model
from .assembly import RIGID_CONTACT_RATE, AssembledModel, assemble, contact_restitution, fractional_fit


def _cardan(theta, beta):
    s, c, cb = math.sin(theta), math.cos(theta), math.cos(beta)
    sb2 = math.sin(beta) ** 2
    e = math.atan2(s * c * (1 - cb), cb * c * c + s * s)
    den = 1 - sb2 * c * c
    return e, cb / den - 1, -2 * cb * sb2 * s * c / den**2


def _ramp(x):
    return x if x > 0 else 0.0


class ReferenceRHS:
    """f(t, y) of `model` in plain Python. Also records element torques of the last call."""

    def __init__(self, model: Model, asm: AssembledModel | None = None):
        self.model = model
        self.asm = asm or assemble(model)
        self.nodes = list(model.node_names)
        self.J = {i.name: i.inertia for i in model.inertias}
        self.angle0 = {i.name: i.angle0 for i in model.inertias}
        self.ratio = model.speed_ratios()
        self.motion = {m.node: m for m in model.motions}
        self.free = list(self.asm.free_nodes)
        self.nf = len(self.free)
        # extra-state offsets by element name, from the shared layout
        self.soff = {}
        for i, name in enumerate(self.asm.state_names[2 * self.nf :]):
            el = name.rsplit(".", 1)[0]
            self.soff.setdefault(el, 2 * self.nf + i)
        self.elements = list(model.elements)
        self.frac = {}
        for e in self.elements:
            if isinstance(e, FractionalDamper):
                alpha = e.order - 1 if e.order > 1 else e.order
                self.frac[e.name] = fractional_fit(alpha, e.band_low, e.band_high, e.n_terms)
        self.engine = {id(t): t.fourier_series() for t in model.torques if isinstance(t, EngineTorque)}
        self.rigid = {e.name for e in self.elements if isinstance(e, ContactSpring) and self._is_rigid(e)}
        self.locked: set[str] = set()  # rigid contacts open at the segment start (close by event only)
        self._by_name = {e.name: e for e in self.elements}
        self.last_torque = {}
        self.last_kin = ({}, {})

    def _is_rigid(self, e):
        if e.ratio != 1.0:
            return False
        if e.rigid is not None:
            return e.rigid
        inv = sum(0.0 if (n == GROUND or n in self.motion) else 1.0 / self.J[n] for n in (e.a, e.b))
        return math.sqrt(e.stiffness * inv) > RIGID_CONTACT_RATE

    # ----------------------------------------------------------------- kinematics
    def _motion(self, m, t, th_ref, om, al, ratio):
        phi, dphi, ddphi = m.offset + self.angle0[m.node], 0.0, 0.0
        for c in m.components:
            if isinstance(c, Harmonic):
                w = 2 * math.pi * c.frequency
                arg = w * t + c.phase
                phi += c.amplitude * math.sin(arg)
                dphi += c.amplitude * w * math.cos(arg)
                ddphi -= c.amplitude * w * w * math.sin(arg)
            elif isinstance(c, OrderMotion):
                arg = c.order * th_ref + c.phase
                phi += c.amplitude * math.cos(arg)
                dphi -= c.amplitude * c.order * om * math.sin(arg)
                ddphi -= c.amplitude * ((c.order * om) ** 2 * math.cos(arg) + c.order * al * math.sin(arg))
            elif isinstance(c, CardanMotion):
                e, e1, e2 = _cardan(ratio * th_ref + c.phase, c.joint_angle)
                phi += e
                dphi += e1 * ratio * om
                ddphi += e2 * (ratio * om) ** 2 + e1 * ratio * al
            elif isinstance(c, MotionSeries):
                ts, ys, vs = np.asarray(c.time), np.asarray(c.angle), np.asarray(c.speed)
                if t <= ts[0] or t >= ts[-1]:
                    k = 0 if t <= ts[0] else -1
                    phi += ys[k] + vs[k] * (t - ts[k])
                    dphi += vs[k]
                else:
                    j = int(np.searchsorted(ts, t, side="right")) - 1
                    h = ts[j + 1] - ts[j]
                    s = (t - ts[j]) / h
                    h00, h10, h01, h11 = 2 * s**3 - 3 * s**2 + 1, s**3 - 2 * s**2 + s, -2 * s**3 + 3 * s**2, s**3 - s**2
                    phi += h00 * ys[j] + h10 * h * vs[j] + h01 * ys[j + 1] + h11 * h * vs[j + 1]
                    d00, d10, d01, d11 = 6 * s**2 - 6 * s, 3 * s**2 - 4 * s + 1, -6 * s**2 + 6 * s, 3 * s**2 - 2 * s
                    dphi += (d00 * ys[j] + d10 * h * vs[j] + d01 * ys[j + 1] + d11 * h * vs[j + 1]) / h
                    e00, e10, e01, e11 = 12 * s - 6, 6 * s - 4, -12 * s + 6, 6 * s - 2
                    ddphi += (e00 * ys[j] + e10 * h * vs[j] + e01 * ys[j + 1] + e11 * h * vs[j + 1]) / h**2
        return phi, dphi, ddphi

    def __call__(self, t, y):
        m = self.model
        om = m.speed + m.speed_ramp * t
        al = m.speed_ramp
        th = m.speed * t + 0.5 * al * t * t
        phi, w, acc = {}, {}, {}
        for k, n in enumerate(self.free):
            phi[n], w[n] = y[k], y[self.nf + k]
        for n, mo in self.motion.items():
            phi[n], w[n], acc[n] = self._motion(mo, t, th, om, al, self.ratio[n])
        torque = {n: 0.0 for n in self.nodes}
        dy = np.zeros_like(y)
        self.last_torque = {}
        # inertia as the accelerations see it: J plus the pendulums' m·G'²/4 (elements.CentrifugalPendulum)
        J = dict(self.J)
        pendulums = []

        # ---- applied torques
        for tq in m.torques:
            n = tq.node
            r = self.ratio[n]
            w_abs = r * om + w[n]
            if isinstance(tq, ConstantTorque):
                val = tq.torque
            elif isinstance(tq, OrderTorque):
                theta = r * th + phi[n]
                val = tq.mean + sum(a * math.cos(q * theta + p) for q, a, p in zip(tq.orders, tq.amplitudes, tq.phases))
            elif isinstance(tq, HarmonicTorque):
                val = tq.mean + tq.amplitude * math.cos(2 * math.pi * tq.frequency * t + tq.phase)
            elif isinstance(tq, SpeedLoad):
                val = -(tq.c0 * np.sign(w_abs) + tq.c1 * w_abs + tq.c2 * w_abs * abs(w_abs))
            elif isinstance(tq, SpeedControl):
                val = tq.feedforward - tq.kp * w[n] - tq.ki * (phi[n] - self.angle0[n])
            elif isinstance(tq, TorqueSeries):
                val = float(np.interp(t, tq.time, tq.torque))
            elif isinstance(tq, EngineTorque):
                k, ga, gb, ma, mb = self.engine[id(tq)]
                theta = r * th + phi[n]
                c, s = np.cos(k * theta / 2), np.sin(k * theta / 2)
                val = float(np.dot(ga + w_abs**2 * ma, c) + np.dot(gb + w_abs**2 * mb, s))
            elif isinstance(tq, StartingEngine):
                val = float(tq.torque(t, r * th + phi[n], w_abs))
            else:
                raise TypeError(type(tq))
            torque[n] += val

        # ---- springs, dampers, couplings
        spring_T, spring_d = {}, {}
        for e in self.elements:
            if e.is_friction or e.name in self.rigid:
                continue
            if isinstance(e, ArcSpringEnd):
                pm = phi[e.mass]
                ea = phi[e.body_a] + e.stop_a
                eb = phi[e.body_b] + e.stop_b
                if e.side > 0:
                    edge, act = (ea, e.body_a) if ea >= eb else (eb, e.body_b)
                    span = pm - edge
                else:
                    edge, act = (ea, e.body_a) if ea <= eb else (eb, e.body_b)
                    span = edge - pm
                val = e.stiffness * (e.free_length - span) if span < e.free_length else 0.0
                torque[e.mass] += e.side * val
                torque[act] -= e.side * val
                spring_T[e.name] = val
                spring_d[e.name] = -min(span, e.free_length)
                continue
            if isinstance(e, CentrifugalPendulum):
                o = self.soff[e.name]
                s_, sd = y[o], y[o + 1]
                G, G1, h, h1 = e.path_terms(s_)
                wa = self.ratio[e.a] * om + w[e.a]
                Q = -e.damping * sd - e.friction * math.tanh(sd / e.friction_velocity)
                smax = e.stop_arc
                c_stop = 2 * e.stop_damping_ratio * math.sqrt(e.stop_stiffness * e.mass)
                if abs(s_) > smax:
                    f = e.stop_stiffness * (s_ - math.copysign(smax, s_)) + c_stop * sd
                    if f * s_ > 0:
                        Q -= f
                m_ = e.mass
                val = m_ * G1 * sd * wa + m_ * h1 * sd * sd + 0.5 * m_ * h * G1 * wa * wa + h * Q
                torque[e.a] -= val
                J[e.a] += 0.25 * m_ * G1 * G1
                pendulums.append((e, o, Q, G1, h, wa))
                dy[o] = sd
                spring_T[e.name] = val
                spring_d[e.name] = s_ / e.length
                continue
            a, b, r = e.a, e.b, e.ratio
            if b == GROUND:
                d = (self.ratio[a] * th + phi[a]) / r
                dd = (self.ratio[a] * om + w[a]) / r
            else:
                d = phi[a] / r - phi[b]
                dd = w[a] / r - w[b]
            fa = 1.0 / r
            if isinstance(e, Spring):
                val = e.stiffness * (d - e.offset)
            elif isinstance(e, PolynomialSpring):
                val = e.k1 * d + e.k2 * d**2 + e.k3 * d**3
            elif isinstance(e, ViscousDamper):
                val = e.damping * dd
            elif isinstance(e, StagedSpring):
                if e.compression_only:
                    val = sum(k * _ramp(d - g) for k, g in zip(e.stiffnesses, e.gaps))
                else:
                    val = np.sign(d) * sum(k * _ramp(abs(d) - g) for k, g in zip(e.stiffnesses, e.gaps))
            elif isinstance(e, ContactSpring):
                val = max(0.0, e.stiffness * (d - e.gap) + e.damping * dd) if d > e.gap else 0.0
            elif isinstance(e, EndStop):
                if d > e.stop_angle:
                    val = max(0.0, e.stiffness * (d - e.stop_angle) + e.damping * dd)
                elif d < -e.stop_angle:
                    val = min(0.0, e.stiffness * (d + e.stop_angle) + e.damping * dd)
                else:
                    val = 0.0
            elif isinstance(e, Backlash):
                g, s = e.half_gap, e.sharpness

                def rho(x, s=s, g=g):  # bound now: the closure is called within this iteration only
                    return x * (0.5 + math.atan(s * x / g) / math.pi)

                val = e.stiffness * (rho(d - g) - rho(-d - g)) + e.damping * dd * (
                    0.5 + math.atan(s * (abs(d) - g) / g) / math.pi
                )
            elif isinstance(e, TabulatedSpring):
                x, yv = e.twist, e.torque
                if d <= x[0]:
                    val = yv[0] + (yv[1] - yv[0]) / (x[1] - x[0]) * (d - x[0])
                elif d >= x[-1]:
                    val = yv[-1] + (yv[-1] - yv[-2]) / (x[-1] - x[-2]) * (d - x[-1])
                else:
                    val = float(np.interp(d, x, yv))
            elif isinstance(e, FractionalDamper):
                poles, weights = self.frac[e.name]
                u = dd if e.order > 1 else d
                o = self.soff[e.name]
                acc_d = 0.0
                for k, (pk, wk) in enumerate(zip(poles, weights)):
                    rate = u - pk * y[o + k]
                    dy[o + k] = rate
                    acc_d += wk * rate
                val = e.coefficient * acc_d
            elif isinstance(e, CardanJoint):
                th_a = self.ratio[a] * th + phi[a] + e.phase
                err, e1, _ = _cardan(th_a, e.joint_angle)
                w_in = self.ratio[a] * om + w[a]
                d = phi[a] + err - phi[b]
                dd = (1 + e1) * w_in - self.ratio[a] * om - w[b]
                val = e.stiffness * d + e.damping * dd
                fa = 1 + e1
            elif isinstance(e, PendulumAbsorber):
                w_a = self.ratio[a] * om + w[a]
                val = self.J[b] * e.order**2 * w_a**2 * d + e.damping * dd
            else:
                raise TypeError(type(e))
            torque[a] -= val * fa
            if b != GROUND:
                torque[b] += val
            spring_T[e.name] = val
            spring_d[e.name] = d
        self.last_torque.update(spring_T)

        def normal_force(nf: NormalForce, node):
            w_n = self.ratio[node] * om + (w[node] if m.centrifugal == "absolute" else 0.0)
            f = nf.bias + nf.mass * nf.radius * w_n**2
            for tap in nf.taps:
                T = spring_T[tap.element]
                if tap.kind == "linear":
                    f += tap.weight * tap.factor * T
                else:
                    span = -spring_d[tap.element]
                    f += tap.weight * (T / tap.factor) * 2 * tap.coils * math.sin(span / (2 * tap.coils))
            return abs(f)

        def is_presc(n):
            return n == GROUND or n in self.motion

        def abs_acc(n):
            return 0.0 if n == GROUND else acc[n] + self.ratio[n] * al

        def pair_need(a, b):
            fa_, fb_ = torque[a], (0.0 if b == GROUND else torque[b])
            if is_presc(a) and is_presc(b):
                return 0.0
            if is_presc(a):
                return J[b] * abs_acc(a) - fb_
            if is_presc(b):
                return fa_ - J[a] * abs_acc(b)
            ja, jb = J[a], J[b]
            return (jb * fa_ - ja * fb_) / (ja + jb)

        def rel(e):
            if e.b == GROUND:
                return phi[e.a], self.ratio[e.a] * om + w[e.a]
            return phi[e.a] - phi[e.b], w[e.a] - w[e.b]

        # ---- state-based friction
        for e in self.elements:
            if not e.is_friction or isinstance(e, CoulombFriction):
                continue
            d, dd = rel(e)
            if isinstance(e, LuGreFriction):
                fn = normal_force(e.normal, e.a)
                fc = e.mu_c * fn
                fs = e.mu_s * fn
                if not (is_presc(e.a) and is_presc(e.b)):
                    fs = min(fs, abs(pair_need(e.a, e.b)) / e.radius)
                vt = e.radius * dd
                g = max(fc + (fs - fc) * math.exp(-((vt / e.v_s) ** 2)), 1e-3 * fc + e.sigma0 * 1e-6)
                o = self.soff[e.name]
                z = y[o]
                zdot = vt - e.sigma0 * abs(vt) * z / g
                dy[o] = zdot
                val = e.radius * (e.sigma0 * z + e.sigma1 * zdot + e.sigma2 * vt)
            else:  # Jenkins
                cap = e.mu * e.radius * normal_force(e.normal, e.a)
                o = self.soff[e.name]
                ej = y[o]
                tel = e.stiffness * ej
                rate = 0.0 if (abs(tel) >= cap and ej * dd >= 0) else dd
                if abs(tel) > cap:
                    rate -= (tel - cap * np.sign(tel)) / (e.stiffness * e.stick_time)
                    val = cap * np.sign(tel)
                else:
                    val = tel
                dy[o] = rate
            torque[e.a] -= val
            if e.b != GROUND:
                torque[e.b] += val
            self.last_torque[e.name] = val

        # ---- constraints: Karnopp stick and rigid contacts as one KKT system
        cons = [e for e in self.elements if isinstance(e, CoulombFriction) or e.name in self.rigid]
        state, info = {}, {}
        for e in cons:
            d, dd = rel(e)
            both = is_presc(e.a) and is_presc(e.b)
            if isinstance(e, CoulombFriction):
                cap = e.mu * e.radius * normal_force(e.normal, e.a)
                info[e.name] = (d, dd, cap)
                state[e.name] = "cand" if (abs(dd) < e.v_min and not both) else "slide"
            else:
                info[e.name] = (d, dd, math.inf)
                closed = d - e.gap >= -e.capture and e.name not in self.locked
                state[e.name] = "cand" if (closed and not both) else "open"
        result = {}
        for _ in range(len(cons) + 1):
            F = dict(torque)
            for e in cons:
                st = state[e.name]
                d, dd, cap = info[e.name]
                if st == "cand":
                    continue
                if st in ("open", "released"):
                    val = 0.0
                elif st == "slide":
                    val = (
                        cap * dd / e.v_min
                        if (is_presc(e.a) and is_presc(e.b) and abs(dd) < e.v_min)
                        else cap * np.sign(dd)
                    )
                else:
                    val = cap if st == "+cap" else -cap
                result[e.name] = val
                F[e.a] -= val
                if e.b != GROUND:
                    F[e.b] += val
            cand = [e for e in cons if state[e.name] == "cand"]
            if not cand:
                break
            bodies = sorted({n for e in cand for n in (e.a, e.b) if not is_presc(n)})
            bi = {n: k for k, n in enumerate(bodies)}
            nb, nc = len(bodies), len(cand)
            K = np.zeros((nb + nc, nb + nc))
            rhs_v = np.zeros(nb + nc)
            for n, k in bi.items():
                K[k, k] = J[n]
                rhs_v[k] = F[n]
            for c, e in enumerate(cand):
                d, dd, _ = info[e.name]
                if isinstance(e, CoulombFriction):
                    target = -dd / e.stick_time
                else:
                    target = -(2 * dd / e.settle_time + (d - e.gap) / e.settle_time**2)
                row = nb + c
                rhs_v[row] = target
                # J a = F + Σ G λ; λ acts +on b, −on a;   a_a − a_b = target
                if e.a in bi:
                    K[bi[e.a], row] = 1.0  # moved to the left side: J a − G λ = F  ⇒ −(−1) = +1 on a
                    K[row, bi[e.a]] = 1.0
                else:
                    rhs_v[row] -= abs_acc(e.a)
                if e.b != GROUND and e.b in bi:
                    K[bi[e.b], row] = -1.0
                    K[row, bi[e.b]] = -1.0
                else:
                    rhs_v[row] += abs_acc(e.b)
            sol = np.linalg.lstsq(K, rhs_v, rcond=None)[0]
            changed = False
            for c, e in enumerate(cand):
                lam = float(sol[nb + c])
                result[e.name] = lam
                cap = info[e.name][2]
                if e.name in self.rigid:
                    if lam < 0:
                        state[e.name] = "released"
                        changed = True
                elif abs(lam) > cap:
                    state[e.name] = "+cap" if lam > 0 else "-cap"
                    changed = True
            if not changed:
                break
        for e in cons:
            val = result.get(e.name, 0.0)
            if e.name in self.rigid and val < 0:
                val = 0.0
            torque[e.a] -= val
            if e.b != GROUND:
                torque[e.b] += val
            self.last_torque[e.name] = val

        for k, n in enumerate(self.free):
            dy[k] = w[n]
            dy[self.nf + k] = torque[n] / J[n] - self.ratio[n] * al
            acc[n] = dy[self.nf + k]
        for e, o, Q, G1, h, wa in pendulums:
            th_dd = acc[e.a] + self.ratio[e.a] * al
            dy[o + 1] = Q / e.mass - h * th_dd + 0.5 * G1 * wa * wa
            self.last_torque[e.name] = spring_T[e.name] + 0.25 * e.mass * G1 * G1 * th_dd
        self.last_kin = (phi, w)
        self.last_inertia = J
        return dy

    # ----------------------------------------------------------------- rigid-contact impacts
    def _angles(self, t, y):
        m = self.model
        om = m.speed + m.speed_ramp * t
        th = m.speed * t + 0.5 * m.speed_ramp * t * t
        phi = {n: y[k] for k, n in enumerate(self.free)}
        for n, mo in self.motion.items():
            phi[n] = self._motion(mo, t, th, om, m.speed_ramp, self.ratio[n])[0]
        return phi

    def contact_gap(self, name, t, y):
        """δ − g + ε of rigid contact `name` at (t, y): ≥ 0 closed."""
        phi = self._angles(t, y)
        e = self._by_name[name]
        d = phi[e.a] - (0.0 if e.b == GROUND else phi[e.b])
        return d - e.gap + e.capture

    def contact_rebounding(self, name, t, y):
        """Rigid contact `name` inside its capture band but separating faster than ½·ε/τ: it has just
        rebounded and stays open (kernel._rigid_rebounding)."""
        if self.contact_gap(name, t, y) < 0.0:
            return False
        m = self.model
        om = m.speed + m.speed_ramp * t
        th = m.speed * t + 0.5 * m.speed_ramp * t * t
        e = self._by_name[name]

        def speed(n):
            if n in self.motion:
                return self._motion(self.motion[n], t, th, om, m.speed_ramp, self.ratio[n])[1]
            return y[self.nf + self.free.index(n)]

        rate = speed(e.a) - (-self.ratio[e.a] * om if e.b == GROUND else speed(e.b))
        return rate < -0.5 * e.capture / e.settle_time

    def _restitution_factors(self, t, y, closed, w, om, sol, bi):
        """1 + e per free body of the closed contacts: bodies joined by closed contacts share the
        smallest e of those that lift off again (Poisson's hypothesis, as the kernel), 0 if none. A
        contact lifts off when it closed faster than max(ε/τ, T_c/sqrt(b·J_eff)), T_c its pressing
        torque in the plastic state (the compliant law's oscillation about its static penetration)."""
        yp = np.array(y, dtype=float)
        for n, k in bi.items():
            yp[self.nf + self.free.index(n)] = sol[k]
        inv_j = {
            e.name: sum(1.0 / self.last_inertia[n] for n in (e.a, e.b) if n != GROUND and n not in self.motion)
            for e in closed
        }
        saved = self.locked
        self.locked = saved - {e.name for e in closed}
        self(t, yp)
        t_c = {e.name: self.last_torque.get(e.name, 0.0) for e in closed}
        self.locked = saved
        parent = {}

        def find(n):
            while parent.setdefault(n, n) != n:
                n = parent[n]
            return n

        for e in closed:
            parent[find(e.a)] = find(e.b)
        e_of = {}
        for e in closed:
            inv = inv_j[e.name]
            zeta = e.damping * math.sqrt(inv) / (2.0 * math.sqrt(e.stiffness)) if inv > 0 and e.stiffness > 0 else 0.0
            vb = -self.ratio[e.a] * om if e.b == GROUND else w[e.b]
            lift = t_c[e.name] * math.sqrt(inv / e.stiffness) if inv > 0 and e.stiffness > 0 else 0.0
            res = contact_restitution(zeta)
            if 0.0 < res < 1.0 and t_c[e.name] > 0.0:
                # the Zeno limit: the rest of the bounce sequence, 2·e·v/(a·(1 − e)) with a = T_c/J_eff,
                # would be over within the settle time τ (kernel.apply_impacts)
                lift = max(lift, t_c[e.name] * inv * (1.0 - res) * e.settle_time / (2.0 * res))
            if w[e.a] - vb > max(e.capture / e.settle_time, lift):
                r = find(e.a)
                e_of[r] = min(e_of.get(r, 1.0), contact_restitution(zeta))
        return {n: 1.0 + e_of.get(find(n), 0.0) for e in closed for n in (e.a, e.b)}

    def impact(self, t, y, closing: str | None = None):
        """Impact of the closed rigid contacts (and of `closing`, located by the event to within the
        root finder's tolerance): velocity-level KKT for the plastic impulses, contacts that would
        pull are released; then the impulses times 1 + e (assembly.contact_restitution). Returns the
        new state."""
        self(t, y)
        phi, w = self.last_kin
        om = self.model.speed + self.model.speed_ramp * t
        rig = [e for e in self.elements if e.name in self.rigid]
        closed = [
            e
            for e in rig
            if (e.name == closing or phi[e.a] - (0.0 if e.b == GROUND else phi[e.b]) - e.gap + e.capture >= 0.0)
            and not ((e.b == GROUND or e.b in self.motion) and e.a in self.motion)
        ]
        y = np.array(y, dtype=float)
        while closed:
            bodies = sorted({n for e in closed for n in (e.a, e.b) if n != GROUND and n not in self.motion})
            bi = {n: k for k, n in enumerate(bodies)}
            nb, nc = len(bodies), len(closed)
            K = np.zeros((nb + nc, nb + nc))
            r = np.zeros(nb + nc)
            Ji = self.last_inertia
            for n, k in bi.items():
                K[k, k] = Ji[n]
                r[k] = Ji[n] * w[n]
            for c, e in enumerate(closed):
                row = nb + c
                if e.a in bi:
                    K[bi[e.a], row] = K[row, bi[e.a]] = 1.0
                else:
                    r[row] -= w[e.a]
                if e.b != GROUND and e.b in bi:
                    K[bi[e.b], row] = K[row, bi[e.b]] = -1.0
                else:
                    r[row] += (-self.ratio[e.a] * om) if e.b == GROUND else w[e.b]
            sol = np.linalg.lstsq(K, r, rcond=None)[0]
            imp = sol[nb:]
            if np.all(imp >= -1e-14):
                q = self._restitution_factors(t, y, closed, w, om, sol, bi)
                for e in self.elements:  # a pendulum keeps its momentum m·(ṡ + h·θ̇) through the impact
                    if isinstance(e, CentrifugalPendulum) and e.a in bi:
                        o = self.soff[e.name]
                        y[o + 1] -= e.path_terms(y[o])[2] * q[e.a] * (sol[bi[e.a]] - w[e.a])
                for n, k in bi.items():
                    y[self.nf + self.free.index(n)] = w[n] + q[n] * (sol[k] - w[n])
                break
            closed = [e for e, p in zip(closed, imp) if p >= -1e-14]
        return y


def simulate_reference(
    model: Model,
    *,
    duration: float,
    t_eval: np.ndarray | None = None,
    method: str = "RK45",
    rtol: float = 1e-6,
    atol=None,
    y0=None,
    max_step: float = np.inf,
):
    """Integrate `model` with one of scipy's solve_ivp solvers (RK45, DOP853, Radau, BDF, LSODA) on
    the plain-Python RHS, step by step through scipy's OdeSolver interface: returns (t, Y, info).

    Rigid contacts follow the kernel's semantics: a contact open at the start of a step is locked for
    that step; if it is closed at the step's end, the closing is located on the solver's dense output
    (bisection), the impact (with the compliant contact's restitution) is applied and the solver
    restarts there."""
    from scipy.integrate import BDF, DOP853, LSODA, RK45, Radau

    solvers = {"RK45": RK45, "DOP853": DOP853, "Radau": Radau, "BDF": BDF, "LSODA": LSODA}
    if method not in solvers:
        raise ValueError(f"method must be one of {', '.join(solvers)}")
    asm = assemble(model)
    f = ReferenceRHS(model, asm)
    y = asm.y0.copy() if y0 is None else np.asarray(y0, float).copy()
    if atol is None:
        atol = rtol * asm.state_scale
    t_eval = np.linspace(0.0, duration, 101) if t_eval is None else np.asarray(t_eval, float)
    rigid = sorted(f.rigid)
    out_y = np.zeros((t_eval.size, y.size))
    filled = np.zeros(t_eval.size, dtype=bool)
    nfev = 0
    impacts = 0

    def emit(dense, t_lo, t_hi):
        sel = (t_eval >= t_lo) & (t_eval <= t_hi) & ~filled
        if np.any(sel):
            out_y[sel] = dense(t_eval[sel]).T
            filled[sel] = True

    def closed_locked(t, yy):
        return [n for n in f.locked if f.contact_gap(n, t, yy) >= 0.0 and not f.contact_rebounding(n, t, yy)]

    def still_open(t, yy, was_locked):
        return {
            n for n in rigid if f.contact_gap(n, t, yy) < 0.0 or (n in was_locked and f.contact_rebounding(n, t, yy))
        }

    t = 0.0
    if t_eval.size and t_eval[0] <= t:
        out_y[t_eval <= t] = y
        filled[t_eval <= t] = True
    f.locked = {n for n in rigid if f.contact_gap(n, t, y) < 0.0}
    solver = solvers[method](f, t, y, duration, rtol=rtol, atol=atol, max_step=max_step)
    while solver.status == "running":
        msg = solver.step()
        if solver.status == "failed":
            raise RuntimeError(f"{method} failed at t = {solver.t}: {msg}")
        t_old, t_new = solver.t_old, solver.t
        dense = solver.dense_output()
        hit = closed_locked(t_new, solver.y) if f.locked else []
        if hit:
            lo, hi = t_old, t_new
            for _ in range(60):
                if hi - lo < 1e-12 * max(1.0, abs(hi)):
                    break
                mid = 0.5 * (lo + hi)
                if closed_locked(mid, dense(mid)):
                    hi = mid
                else:
                    lo = mid
            emit(dense, t_old, hi)
            y_e = dense(hi)
            names = closed_locked(hi, y_e)
            was_locked = set(f.locked)
            f.locked -= set(names)
            y_e = f.impact(hi, y_e, closing=names[0] if names else None)
            impacts += 1
            nfev += solver.nfev
            f.locked = still_open(hi, y_e, was_locked)
            solver = solvers[method](f, hi, y_e, duration, rtol=rtol, atol=atol, max_step=max_step)
            continue
        emit(dense, t_old, t_new)
        f.locked = still_open(t_new, solver.y, f.locked)
    nfev += solver.nfev
    if not np.all(filled):
        raise RuntimeError("reference integration did not reach every output time")
    return t_eval.copy(), out_y, {"nfev": nfev, "impacts": impacts}
