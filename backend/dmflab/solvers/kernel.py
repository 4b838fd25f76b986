"""The compiled right-hand side of an assembled torsional network.

One numba function evaluates every element type from the flat arrays built by assembly.py; no Python
runs per step. The equations are those of the element docstrings (models/elements.py). The state is
    y = [φ_free (n_f), φ̇_free (n_f), extra element states]
with φ the deviation of each node from its mean rotation n·θ_ref(t) (a rotating frame: relative
angles stay exact and the tolerances act on the vibration, not on hundreds of radians of rotation).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .layout import (
    CP_CIRCULAR,
    ELEM_ISTRIDE,
    ET_ARCEND,
    ET_BACKLASH,
    ET_CARDAN,
    ET_CONTACT,
    ET_COULOMB,
    ET_CPVA,
    ET_ENDSTOP,
    ET_FRACTIONAL,
    ET_LUGRE,
    ET_POLY,
    ET_RIGID,
    ET_SPRING,
    ET_STAGED,
    ET_TABLE,
    ET_VISCOUS,
    F_ALPHA,
    F_CENTRIFUGAL_ABS,
    F_NODE_OFF,
    F_OMEGA0,
    F_THETA0,
    H_ELEM_OFF,
    H_MOTION_OFF,
    H_NCOULOMB0,
    H_NCPVA,
    H_NELEM,
    H_NFREE,
    H_NNODE,
    H_NODE_OFF,
    H_NPASS1,
    H_NTORQUE,
    H_TORQUE_OFF,
    MC_CARDAN,
    MC_HARMONIC,
    MC_ORDER,
    MOTION_ISTRIDE,
    NODE_FSTRIDE,
    NODE_ISTRIDE,
    S_IMPACT_LOSS,
    S_IMPULSE_WORK,
    S_NIMPACT,
    TORQUE_ISTRIDE,
    TQ_CONST,
    TQ_ENGINE_START,
    TQ_HARMONIC,
    TQ_ORDERS,
    TQ_SERIES,
    TQ_SPEEDCTRL,
    TQ_SPEEDLOAD,
    added_inertia_offset,
    aux_offset,
    elem_torque_offset,
    flag_offset,
    lock_offset,
    node_acc_offset,
    node_angle_offset,
    node_speed_offset,
    node_torque_offset,
    scratch_offset,
    status_offset,
    tag_offset,
    twist_offset,
    twist_rate_offset,
    violation_offset,
)

_PI = math.pi


@njit(cache=True, inline="always")
def _sign(x):
    if x > 0.0:
        return 1.0
    if x < 0.0:
        return -1.0
    return 0.0


@njit(cache=True)
def cardan_error(theta, beta):
    """Output-angle error e(θ) of a rigid Cardan joint and its first two derivatives in θ."""
    s = math.sin(theta)
    c = math.cos(theta)
    cb = math.cos(beta)
    sb2 = 1.0 - cb * cb
    e = math.atan2(s * c * (1.0 - cb), cb * c * c + s * s)
    den = 1.0 - sb2 * c * c
    e1 = cb / den - 1.0
    e2 = -2.0 * cb * sb2 * s * c / (den * den)
    return e, e1, e2


@njit(cache=True)
def _hermite(t, ts, ys, vs, n):
    """Cubic Hermite interpolation of (ts, ys, slopes vs): value, slope, curvature; held beyond."""
    if t <= ts[0]:
        return ys[0] + vs[0] * (t - ts[0]), vs[0], 0.0
    if t >= ts[n - 1]:
        return ys[n - 1] + vs[n - 1] * (t - ts[n - 1]), vs[n - 1], 0.0
    lo = 0
    hi = n - 1
    while hi - lo > 1:
        mid = (lo + hi) >> 1
        if ts[mid] <= t:
            lo = mid
        else:
            hi = mid
    h = ts[hi] - ts[lo]
    s = (t - ts[lo]) / h
    y0 = ys[lo]
    y1 = ys[hi]
    m0 = vs[lo] * h
    m1 = vs[hi] * h
    s2 = s * s
    s3 = s2 * s
    val = (2 * s3 - 3 * s2 + 1) * y0 + (s3 - 2 * s2 + s) * m0 + (-2 * s3 + 3 * s2) * y1 + (s3 - s2) * m1
    d1 = ((6 * s2 - 6 * s) * y0 + (3 * s2 - 4 * s + 1) * m0 + (-6 * s2 + 6 * s) * y1 + (3 * s2 - 2 * s) * m1) / h
    d2 = ((12 * s - 6) * y0 + (6 * s - 4) * m0 + (-12 * s + 6) * y1 + (6 * s - 2) * m1) / (h * h)
    return val, d1, d2


@njit(cache=True)
def _linear(t, ts, ys, n):
    if t <= ts[0]:
        return ys[0]
    if t >= ts[n - 1]:
        return ys[n - 1]
    lo = 0
    hi = n - 1
    while hi - lo > 1:
        mid = (lo + hi) >> 1
        if ts[mid] <= t:
            lo = mid
        else:
            hi = mid
    w = (t - ts[lo]) / (ts[hi] - ts[lo])
    return ys[lo] + w * (ys[hi] - ys[lo])


@njit(cache=True)
def _motion(fp, foff, ncomp, t, theta_ref, omega, alpha, ratio):
    """Prescribed deviation φ, φ̇, φ̈ of a node: offset + Σ components."""
    phi = fp[foff]
    dphi = 0.0
    ddphi = 0.0
    p = foff + 1
    for _ in range(ncomp):
        kind = int(fp[p])
        if kind == MC_HARMONIC:
            a = fp[p + 1]
            w = fp[p + 2]
            arg = w * t + fp[p + 3]
            s = math.sin(arg)
            phi += a * s
            dphi += a * w * math.cos(arg)
            ddphi -= a * w * w * s
            p += 4
        elif kind == MC_ORDER:
            q = fp[p + 1]
            a = fp[p + 2]
            arg = q * theta_ref + fp[p + 3]
            s = math.sin(arg)
            c = math.cos(arg)
            phi += a * c
            dphi -= a * q * omega * s
            ddphi -= a * (q * omega) * (q * omega) * c + a * q * alpha * s
            p += 4
        elif kind == MC_CARDAN:
            th = ratio * theta_ref + fp[p + 2]
            e, e1, e2 = cardan_error(th, fp[p + 1])
            w_in = ratio * omega
            phi += e
            dphi += e1 * w_in
            ddphi += e2 * w_in * w_in + e1 * ratio * alpha
            p += 3
        else:  # MC_SERIES
            n = int(fp[p + 1])
            ts = fp[p + 2 : p + 2 + n]
            ys = fp[p + 2 + n : p + 2 + 2 * n]
            vs = fp[p + 2 + 2 * n : p + 2 + 3 * n]
            val, d1, d2 = _hermite(t, ts, ys, vs, n)
            phi += val
            dphi += d1
            ddphi += d2
            p += 2 + 3 * n
    return phi, dphi, ddphi


@njit(cache=True)
def _normal_force(fp, off, work, o_et, o_ed, omega_node):
    """F_n = |F0 + m·r·Ω² + Σ taps| (elements.NormalForce); returns the index after the block too."""
    f = fp[off] + fp[off + 1] * omega_node * omega_node
    nt = int(fp[off + 2])
    base = off + 3
    for _ in range(nt):
        k = int(fp[base])
        kind = int(fp[base + 1])
        w = fp[base + 2]
        torque = work[o_et + k]
        if kind == 0:
            f += w * torque
        else:
            r = fp[base + 3]
            nw = fp[base + 4]
            x = -work[o_ed + k] / (2.0 * nw)
            if abs(x) < 0.2:  # 2n·sin(span/2n) by its series: error below 3e-9 relative, 5× cheaper
                x2 = x * x
                sx = x * (1.0 - x2 / 6.0 * (1.0 - x2 / 20.0 * (1.0 - x2 / 42.0)))
            else:
                sx = math.sin(x)
            f += w * (torque / r) * 2.0 * nw * sx
        base += 5
    return abs(f)


@njit(cache=True, inline="always")
def _added_inertia_off(ip):
    """Offset of the per-node added inertia in `work` (layout.added_inertia_offset)."""
    return added_inertia_offset(ip[H_NNODE], ip[H_NELEM])


@njit(cache=True, inline="always")
def _inertia(ip, fp, work, node_f, i):
    """Inertia of node i as its acceleration sees it: J_i plus what centrifugal pendulums add (m·G'²/4)."""
    j = fp[node_f + NODE_FSTRIDE * i]
    if ip[H_NCPVA] > 0:
        j += work[_added_inertia_off(ip) + i]
    return j


@njit(cache=True)
def _cpva_path(fp, off, s):
    """(G [m²], G' [m], h [m], h' [-]) of a centrifugal pendulum's path at the arc s [m]
    (elements.CentrifugalPendulum)."""
    r0 = fp[off + 3]
    n2 = fp[off + 4] * fp[off + 4]
    if int(fp[off + 1]) == CP_CIRCULAR:
        ell = r0 / (1.0 + n2)
        R = r0 - ell
        phi = s / ell
        c = math.cos(phi)
        sn = math.sin(phi)
        return R * R + ell * ell + 2.0 * R * ell * c, -2.0 * R * sn, ell + R * c, -R / ell * sn
    q = n2 * (1.0 + n2)
    h2 = r0 * r0 - q * s * s
    if h2 <= 0.0:  # beyond the cusp the path does not exist; the validated stops keep s well inside
        return r0 * r0 - n2 * s * s, -2.0 * n2 * s, 0.0, 0.0
    h = math.sqrt(h2)
    return r0 * r0 - n2 * s * s, -2.0 * n2 * s, h, -q * s / h


@njit(cache=True)
def _cpva_force(fp, off, s, sd):
    """Generalised force Q [N] on a centrifugal pendulum's arc (damping, friction, stops) and the
    stop flag (±1 at a stop)."""
    smax = fp[off + 5]
    q = -fp[off + 6] * sd
    fc = fp[off + 7]
    if fc > 0.0:
        q -= fc * math.tanh(sd / fp[off + 8])
    flag = 0.0
    if s > smax:
        f = fp[off + 9] * (s - smax) + fp[off + 10] * sd
        if f > 0.0:
            q -= f
        flag = 1.0
    elif s < -smax:
        f = fp[off + 9] * (s + smax) + fp[off + 10] * sd
        if f < 0.0:
            q -= f
        flag = -1.0
    return q, flag


@njit(cache=True, inline="always")
def _abs_acc(ip, fp, work, node_i, node_f, i, alpha, o_acc):
    """Absolute acceleration of a prescribed node (deviation + n·α)."""
    return work[o_acc + i] + fp[node_f + NODE_FSTRIDE * i + 1] * alpha


@njit(cache=True)
def _pair_need(ip, fp, work, node_i, node_f, na, nb, ratio_a, alpha, o_T, o_acc):
    """Torque a friction contact a→b must carry for equal accelerations, from the other torques on a
    and b only (exact for an isolated pair)."""
    pa = ip[node_i + NODE_ISTRIDE * na] < 0
    ja = _inertia(ip, fp, work, node_f, na)
    fa = work[o_T + na]
    if nb >= 0:
        pb = ip[node_i + NODE_ISTRIDE * nb] < 0
        jb = _inertia(ip, fp, work, node_f, nb)
        fb = work[o_T + nb]
    else:
        pb = True
        jb = 1.0
        fb = 0.0
    if pa and pb:
        return 0.0
    if pa:
        return jb * _abs_acc(ip, fp, work, node_i, node_f, na, alpha, o_acc) - fb
    if pb:
        ab = _abs_acc(ip, fp, work, node_i, node_f, nb, alpha, o_acc) if nb >= 0 else 0.0
        return fa - ja * ab
    return (jb * fa - ja * fb) / (ja + jb)


@njit(cache=True, inline="always")
def _find(work, o_par, i):
    while True:
        p = int(work[o_par + i])
        if p == i:
            return i
        gp = int(work[o_par + p])
        work[o_par + i] = gp
        i = gp


@njit(cache=True)
def _j_eff(ip, fp, work, node_i, node_f, na, nb):
    pa = ip[node_i + NODE_ISTRIDE * na] < 0
    ja = _inertia(ip, fp, work, node_f, na)
    if nb >= 0:
        pb = ip[node_i + NODE_ISTRIDE * nb] < 0
        jb = _inertia(ip, fp, work, node_f, nb)
    else:
        pb = True
        jb = 1.0
    if pa and pb:
        return 0.0
    if pa:
        return jb
    if pb:
        return ja
    return ja * jb / (ja + jb)


@njit(cache=True, inline="always")
def _rigid_rebounding(fp, off, d, dd):
    """A rigid contact (record at fp[off]: [ratio, g, τ, ε, e, ε/τ, ...]) inside its capture band
    δ ≥ g − ε but separating faster than half its lowest bounce speed ε/τ: it has just rebounded.
    Such a contact stays open (kernel.natural_modes): were it closed, the stabilisation
    −(2δ̇/τ + (δ − g)/τ²) would push on it until it leaves the band, a force jump that the step
    control resolves only with ~10 rejected steps per impact. The rule applies only to a contact
    that was open before the evaluation (natural_modes, a locked-open contact in _constraints), so a
    resting contact settling inside its band is never affected."""
    return d - fp[off + 1] >= -fp[off + 3] and dd < -0.5 * fp[off + 5]


@njit(cache=True)
def _constraints(ip, fp, work, nn, ne, ncoul0, node_i, node_f, el_i, omega, alpha):
    """Karnopp friction (elements.CoulombFriction) and rigid contacts (elements.ContactSpring, rigid)
    solved together as constraints on the relative acceleration.

    Candidates: Coulomb contacts with |v| < Φ̇_min (stick), rigid contacts with δ ≥ g − ε (closed).
    Each candidate demands a relative acceleration δ̈* that also removes drift: −δ̇/τ for stuck
    friction (the continuous form of 001's velocity reset), −(2δ̇/τ + (δ − g)/τ²) for contacts
    (critically damped). Candidates join bodies into clusters. A breadth-first order of each
    cluster's spanning tree, from its root (a prescribed or ground member if there is one), fixes
    every body's acceleration relative to the root through the targets; the root's follows from the
    cluster's momentum balance (or is imposed). Peeling the tree in reverse order gives each
    candidate's torque. A friction torque beyond the capacity breaks away at the capacity (Karnopp's
    second case), a contact that would pull opens, and the clusters are solved again. Loop-closing
    candidates are statically indeterminate: friction carries nothing (admissible), a contact keeps
    its pairwise stabilisation. Solving contacts one at a time instead would mis-estimate the
    acceleration of a body shared by several (001: five spring masses on one primary) and leave stuck
    masses creeping or caps between two lugs catapulted.
    Status per element: 0 sliding/open, 1 candidate, 2/3 broken away (±capacity), 4 released contact.
    Tree tag per element: 0 not in a tree, 1 tree edge, 2 chord.
    """
    o_phi = node_angle_offset(nn, ne)
    o_w = node_speed_offset(nn, ne)
    o_acc = node_acc_offset(nn, ne)
    o_T = node_torque_offset(nn, ne)
    o_et = elem_torque_offset(nn, ne)
    o_ed = twist_offset(nn, ne)
    o_edd = twist_rate_offset(nn, ne)
    o_aux = aux_offset(nn, ne)
    o_s = scratch_offset(nn, ne)
    n1 = nn + 1
    o_F = o_s  # effective torque on each body
    o_par = o_s + n1  # union-find parent
    o_in = o_s + 2 * n1  # body touched by a tree edge
    o_off = o_s + 3 * n1  # acceleration offset from the cluster root
    o_kn = o_s + 4 * n1  # reached by the breadth-first order
    o_ac = o_s + 5 * n1  # per cluster representative: root acceleration
    o_rn = o_s + 6 * n1  # per representative: root node + 1 (0: none yet)
    o_rp = o_s + 7 * n1  # per representative: the root is prescribed/ground
    o_on = o_s + 8 * n1  # breadth-first order: node
    o_oe = o_s + 9 * n1  # breadth-first order: edge that reached it
    o_st = status_offset(nn, ne)
    o_tg = tag_offset(nn, ne)
    o_lock = lock_offset(nn, ne)
    o_flag = flag_offset(nn, ne)
    o_viol = violation_offset(nn, ne)  # the freeze flag follows it
    frozen = work[o_viol + 1] > 0.5
    n_cand = 0
    for e in range(ncoul0, ne):
        rec = el_i + ELEM_ISTRIDE * e
        typ = ip[rec]
        na = ip[rec + 1]
        nb = ip[rec + 2]
        off = ip[rec + 4]
        ratio_a = fp[node_f + NODE_FSTRIDE * na + 1]
        if nb >= 0:
            d = work[o_phi + na] - work[o_phi + nb]
            dd = work[o_w + na] - work[o_w + nb]
            pb = ip[node_i + NODE_ISTRIDE * nb] < 0
        else:
            d = work[o_phi + na]
            dd = ratio_a * omega + work[o_w + na]
            pb = True
        pa = ip[node_i + NODE_ISTRIDE * na] < 0
        work[o_ed + e] = d
        work[o_edd + e] = dd
        if typ == ET_COULOMB:
            w_n = ratio_a * omega + fp[F_CENTRIFUGAL_ABS] * work[o_w + na]
            work[o_aux + e] = fp[off + 1] * _normal_force(fp, off + 4, work, o_et, o_ed, w_n)
        else:
            work[o_aux + e] = 0.0
        if frozen:
            if work[o_st + e] == 1.0:
                n_cand += 1
            continue
        lk = work[o_lock + e]
        if typ == ET_COULOMB:
            if pa and pb:
                cand = False
            elif lk == 1.0:
                cand = True  # locked stuck for this step
            elif lk == 2.0 or lk == 3.0:
                work[o_st + e] = lk  # locked sliding at ±capacity for this step
                # the state would enter the stick band or reverse: the integrator must look here
                if abs(dd) < fp[off + 2] or (lk == 2.0 and dd < 0.0) or (lk == 3.0 and dd > 0.0):
                    work[o_viol] = 1.0
                continue
            else:
                cand = abs(dd) < fp[off + 2]
        else:
            closed = d - fp[off + 1] >= -fp[off + 3]
            if lk > 0.5 and closed and not _rigid_rebounding(fp, off, d, dd):
                work[o_viol] = 1.0  # a locked-open contact closes here
            cand = closed and not (pa and pb) and lk < 0.5
        if cand:
            work[o_st + e] = 1.0
            n_cand += 1
        else:
            work[o_st + e] = 0.0

    for _ in range(ne - ncoul0 + 1):
        for i in range(nn):
            work[o_F + i] = work[o_T + i]
        work[o_F + nn] = 0.0
        # sliding friction and broken-away contacts at their capacity; open contacts carry nothing
        for e in range(ncoul0, ne):
            st = work[o_st + e]
            if st == 1.0:
                continue
            rec = el_i + ELEM_ISTRIDE * e
            if ip[rec] == ET_RIGID:
                work[o_et + e] = 0.0
                continue
            na = ip[rec + 1]
            nb = ip[rec + 2]
            off = ip[rec + 4]
            cap = work[o_aux + e]
            dd = work[o_edd + e]
            if st == 0.0:
                vmin = fp[off + 2]
                if abs(dd) < vmin:
                    tq = cap * dd / vmin  # both sides prescribed: the motion is imposed anyway
                else:
                    tq = cap * _sign(dd)
            elif st == 2.0:
                tq = cap
            else:
                tq = -cap
            work[o_et + e] = tq
            work[o_F + na] -= tq
            if nb >= 0:
                work[o_F + nb] += tq
        if n_cand == 0:
            break
        # spanning forest of the candidates (index nn = ground)
        for i in range(n1):
            work[o_par + i] = i
            work[o_in + i] = 0.0
            work[o_kn + i] = 0.0
            work[o_off + i] = 0.0
            work[o_rn + i] = 0.0
            work[o_rp + i] = 0.0
            work[o_ac + i] = 0.0
        for e in range(ncoul0, ne):
            work[o_tg + e] = 0.0
            if work[o_st + e] != 1.0:
                continue
            rec = el_i + ELEM_ISTRIDE * e
            na = ip[rec + 1]
            nb = ip[rec + 2]
            bi = nb if nb >= 0 else nn
            ra = _find(work, o_par, na)
            rb = _find(work, o_par, bi)
            if ra != rb:
                work[o_par + ra] = rb
                work[o_in + na] = 1.0
                work[o_in + bi] = 1.0
                work[o_tg + e] = 1.0
            else:
                # closes a loop: statically indeterminate; carrying nothing is an admissible choice
                # (T = 0 obeys both |T| ≤ capacity and T ≥ 0), the tree carries the load
                work[o_tg + e] = 2.0
                work[o_et + e] = 0.0
        # roots: ground or a prescribed member if any, else the first member met
        for i in range(n1):
            if work[o_in + i] == 0.0:
                continue
            r = _find(work, o_par, i)
            presc = i == nn or ip[node_i + NODE_ISTRIDE * i] < 0
            if presc and work[o_rp + r] == 0.0:
                work[o_rn + r] = i + 1.0
                work[o_rp + r] = 1.0
            elif work[o_rn + r] == 0.0:
                work[o_rn + r] = i + 1.0
        n_order = 0
        for i in range(n1):
            if work[o_in + i] > 0.0 and int(work[o_par + i]) == i:
                root = int(work[o_rn + i]) - 1
                work[o_kn + root] = 1.0
                work[o_on + n_order] = root
                work[o_oe + n_order] = -1.0
                n_order += 1
        # breadth-first discovery along tree edges: a_b = a_a − δ̈*
        head = 0
        while head < n_order:
            k = int(work[o_on + head])
            head += 1
            for e in range(ncoul0, ne):
                if work[o_tg + e] != 1.0:
                    continue
                rec = el_i + ELEM_ISTRIDE * e
                na = ip[rec + 1]
                nb = ip[rec + 2]
                bi = nb if nb >= 0 else nn
                if na == k and work[o_kn + bi] == 0.0:
                    other = bi
                elif bi == k and work[o_kn + na] == 0.0:
                    other = na
                else:
                    continue
                off = ip[rec + 4]
                if ip[rec] == ET_COULOMB:
                    target = -work[o_edd + e] / fp[off + 3]
                else:
                    tau = fp[off + 2]
                    target = -(2.0 * work[o_edd + e] / tau + (work[o_ed + e] - fp[off + 1]) / (tau * tau))
                if other == bi:
                    work[o_off + bi] = work[o_off + na] - target
                else:
                    work[o_off + na] = work[o_off + bi] + target
                work[o_kn + other] = 1.0
                work[o_on + n_order] = other
                work[o_oe + n_order] = e
                n_order += 1
        # root accelerations: imposed, or from the cluster's momentum balance Σ J_i·(a_r + off_i) = Σ F_i
        # (o_kn is free again after the breadth-first pass: it now collects each cluster's inertia)
        for j in range(n_order):
            work[o_kn + _find(work, o_par, int(work[o_on + j]))] = 0.0
        for j in range(n_order):
            i = int(work[o_on + j])
            r = _find(work, o_par, i)
            if work[o_rp + r] == 1.0:
                if int(work[o_oe + j]) == -1:
                    work[o_ac + r] = 0.0 if i == nn else _abs_acc(ip, fp, work, node_i, node_f, i, alpha, o_acc)
                    work[o_ac + r] -= work[o_off + i]
            else:
                ji = _inertia(ip, fp, work, node_f, i)
                work[o_ac + r] += work[o_F + i] - ji * work[o_off + i]
                work[o_kn + r] += ji
        for j in range(n_order):
            if int(work[o_oe + j]) == -1:
                r = _find(work, o_par, int(work[o_on + j]))
                if work[o_rp + r] == 0.0 and work[o_kn + r] > 0.0:
                    work[o_ac + r] = work[o_ac + r] / work[o_kn + r]
        # peel in reverse order: each body's residual goes through the edge that reached it
        for j in range(n_order - 1, -1, -1):
            e = int(work[o_oe + j])
            if e < 0:
                continue
            k = int(work[o_on + j])
            if k == nn or ip[node_i + NODE_ISTRIDE * k] < 0:
                # a second prescribed body in the cluster: its edge gets the isolated-pair estimate
                rec = el_i + ELEM_ISTRIDE * e
                na = ip[rec + 1]
                nb = ip[rec + 2]
                work[o_et + e] = _pair_need(
                    ip, fp, work, node_i, node_f, na, nb, fp[node_f + NODE_FSTRIDE * na + 1], alpha, o_F, o_acc
                )
                continue
            rec = el_i + ELEM_ISTRIDE * e
            na = ip[rec + 1]
            nb = ip[rec + 2]
            bi = nb if nb >= 0 else nn
            a_k = work[o_ac + _find(work, o_par, k)] + work[o_off + k]
            resid = work[o_F + k] - _inertia(ip, fp, work, node_f, k) * a_k
            if na == k:
                tq = resid  # −T on a
                work[o_F + bi] += tq
            else:
                tq = -resid  # +T on b
                work[o_F + na] += resid
            work[o_F + k] -= resid
            work[o_et + e] = tq
        changed = False
        for e in range(ncoul0, ne):
            if work[o_st + e] != 1.0:
                continue
            rec = el_i + ELEM_ISTRIDE * e
            typ = ip[rec]
            if work[o_tg + e] == 2.0 and typ == ET_RIGID:
                na = ip[rec + 1]
                nb = ip[rec + 2]
                off = ip[rec + 4]
                tau = fp[off + 2]
                je = _j_eff(ip, fp, work, node_i, node_f, na, nb)
                tq = je * (2.0 * work[o_edd + e] / tau + (work[o_ed + e] - fp[off + 1]) / (tau * tau))
                work[o_et + e] = tq if tq > 0.0 else 0.0
            if frozen:
                continue
            tq = work[o_et + e]
            if typ == ET_RIGID:
                if tq < 0.0:
                    work[o_st + e] = 4.0
                    n_cand -= 1
                    changed = True
            elif abs(tq) > work[o_aux + e]:
                if work[o_lock + e] == 1.0:
                    # a contact locked stuck for this step stays stuck; its breakaway is an event
                    work[o_viol] = 1.0
                else:
                    work[o_st + e] = 2.0 if tq > 0 else 3.0
                    n_cand -= 1
                    changed = True
        if not changed or frozen:
            break

    for e in range(ncoul0, ne):
        rec = el_i + ELEM_ISTRIDE * e
        na = ip[rec + 1]
        nb = ip[rec + 2]
        tq = work[o_et + e]
        st = work[o_st + e]
        if ip[rec] == ET_RIGID and tq < 0.0:
            tq = 0.0
        work[o_et + e] = tq
        work[o_flag + e] = 1.0 if st == 1.0 else 0.0
        work[o_T + na] -= tq
        if nb >= 0:
            work[o_T + nb] += tq


@njit(cache=True)
def rigid_gaps(ip, fp, work, x):
    """After an rhs call: x[e] = δ − g + ε for every rigid contact e (≥ 0 means closed), 1.0 otherwise."""
    nn = ip[H_NNODE]
    ne = ip[H_NELEM]
    el_i = ip[H_ELEM_OFF]
    o_ed = twist_offset(nn, ne)
    for e in range(ne):
        rec = el_i + ELEM_ISTRIDE * e
        if ip[rec] == ET_RIGID:
            off = ip[rec + 4]
            x[e] = work[o_ed + e] - fp[off + 1] + fp[off + 3]
        else:
            x[e] = 1.0


@njit(cache=True)
def natural_modes(t, y, ip, fp, work, dy, modes):
    """Constraint modes the model takes by itself at (t, y), without locks (the locks are cleared):
    rigid contact 1 = open (x < 0, or open before and rebounding out of its capture band, see
    _rigid_rebounding), 0 = closed; Coulomb friction 1 = stuck, 2 = sliding +, 3 = sliding −; 0 for
    every other element. On entry `modes` holds the modes locked for the step (the "before"). Leaves
    `work` holding this unlocked evaluation."""
    nn = ip[H_NNODE]
    ne = ip[H_NELEM]
    el_i = ip[H_ELEM_OFF]
    node_i = ip[H_NODE_OFF]
    o_lock = lock_offset(nn, ne)
    o_st = status_offset(nn, ne)
    o_ed = twist_offset(nn, ne)
    o_edd = twist_rate_offset(nn, ne)
    for e in range(ne):
        work[o_lock + e] = 0.0
    rhs(t, y, ip, fp, work, dy)
    for e in range(ne):
        rec = el_i + ELEM_ISTRIDE * e
        typ = ip[rec]
        if typ == ET_RIGID:
            off = ip[rec + 4]
            d = work[o_ed + e]
            if d - fp[off + 1] + fp[off + 3] < 0.0:
                modes[e] = 1.0
            elif modes[e] == 1.0 and _rigid_rebounding(fp, off, d, work[o_edd + e]):
                modes[e] = 1.0  # open before and rebounding out of the capture band: still open
            else:
                modes[e] = 0.0
        elif typ == ET_COULOMB:
            na = ip[rec + 1]
            nb = ip[rec + 2]
            pa = ip[node_i + NODE_ISTRIDE * na] < 0
            pb = nb < 0 or ip[node_i + NODE_ISTRIDE * nb] < 0
            st = work[o_st + e]
            if pa and pb:
                modes[e] = 0.0
            elif st == 1.0:
                modes[e] = 1.0
            elif st == 2.0 or st == 3.0:
                modes[e] = st
            else:
                modes[e] = 2.0 if work[o_edd + e] >= 0.0 else 3.0
        else:
            modes[e] = 0.0


@njit(cache=True)
def apply_locks(ip, work, modes):
    """Lock the constraint modes for the coming step (see natural_modes for the codes)."""
    nn = ip[H_NNODE]
    ne = ip[H_NELEM]
    o_lock = lock_offset(nn, ne)
    for e in range(ne):
        work[o_lock + e] = modes[e]


@njit(cache=True)
def clear_locks(ip, work):
    nn = ip[H_NNODE]
    ne = ip[H_NELEM]
    o_lock = lock_offset(nn, ne)
    for e in range(ne):
        work[o_lock + e] = 0.0


@njit(cache=True)
def mode_event(ip, locked, modes):
    """0: no event; 1: a locked-open rigid contact closed (an impact); 2: a friction mode changed.
    (A contact opening is no event: the constraint releases smoothly inside the step.)"""
    ev = 0
    for e in range(locked.size):
        rec = ip[H_ELEM_OFF] + ELEM_ISTRIDE * e
        typ = ip[rec]
        if typ == ET_RIGID:
            if locked[e] == 1.0 and modes[e] == 0.0:
                return 1
        elif typ == ET_COULOMB:
            if locked[e] != modes[e]:
                ev = 2
    return ev


@njit(cache=True, inline="always")
def _lift_off_speed(fp, off, t_c):
    """Closing speed [rad/s] above which a rigid contact (record at fp[off]: [ratio, g, τ, ε, e, ε/τ,
    1/sqrt(b·J_eff), 1/J_eff]) pressed with T_c [N·m] after the plastic impact rebounds; below it the
    impact stays plastic. The largest of: the lowest bounce speed ε/τ; T_c/sqrt(b·J_eff), below which
    the compliant Kelvin–Voigt contact's oscillation about its static penetration T_c/b never reaches
    zero force; and the Zeno limit below.

    Zeno limit: under a pressing acceleration a = T_c/J_eff a rebound at e·v flies 2·e·v/a, the next
    impact is at e·v again, so the whole remaining bounce sequence lasts Σ 2·eᵏ·v/a = 2·e·v/(a·(1 − e))
    and ends at rest, having dissipated ½·J_eff·v² (the pressing torque's work over each up-and-down
    flight is zero): exactly the loss of the plastic impact. A sequence that would be over within the
    contact's settle time τ — the time over which its own stabilisation settles a closing contact, the
    resolution of the rigid model — is therefore replaced by the plastic impact at its start, a
    difference confined to that window (a property of the contact, not of the step size, so the
    results converge with the tolerance)."""
    v_lift = fp[off + 5]
    if t_c * fp[off + 6] > v_lift:
        v_lift = t_c * fp[off + 6]
    ee = fp[off + 4]
    if ee < 1.0 and t_c > 0.0:
        v_zeno = t_c * fp[off + 7] * (1.0 - ee) * fp[off + 2] / (2.0 * ee) if ee > 0.0 else 0.0
        if v_zeno > v_lift:
            v_lift = v_zeno
    return v_lift


@njit(cache=True)
def apply_impacts(t, y, ip, fp, work, x, dy, stats):
    """Impact of the rigid contacts closed at (t, y) (x[e] ≥ 0, see rigid_gaps), with the
    restitution of the compliant contact they stand for (assembly.contact_restitution).

    Velocity-level analogue of the constraint solve: closed contacts join bodies into clusters whose
    perfectly inelastic impact leaves them with one common speed v_c (momentum conserved; a prescribed
    or ground member imposes its speed); the impulses follow from peeling each cluster's tree; a
    contact whose impulse would pull is released and the clusters are solved again. Restitution then
    scales the impulses by (1 + e) (see below). Friction transmits no impulse. Modifies the speed
    states of y in place; adds the impact loss, the prescribed nodes' impulse work and the impact count
    to `stats` (layout.S_IMPACT_LOSS ...); returns the number of contacts that carry an impulse.
    """
    nn = ip[H_NNODE]
    nf = ip[H_NFREE]
    ne = ip[H_NELEM]
    node_i = ip[H_NODE_OFF]
    node_f = int(fp[F_NODE_OFF])
    el_i = ip[H_ELEM_OFF]
    o_w = nn
    o_imp = aux_offset(nn, ne)  # aux region: impulses
    o_et = elem_torque_offset(nn, ne)  # element torques (the lift-off probe's pressing torques)
    n1 = nn + 1
    o_s = scratch_offset(nn, ne)
    o_P = o_s  # momentum of each body
    o_par = o_s + n1
    o_deg = o_s + 2 * n1
    o_in = o_s + 3 * n1  # body belongs to a cluster
    o_J = o_s + 4 * n1
    o_v = o_s + 5 * n1  # cluster speed
    o_pre = o_s + 6 * n1
    o_st = status_offset(nn, ne)
    o_tg = tag_offset(nn, ne)
    omega = fp[F_OMEGA0] + fp[F_ALPHA] * t
    rhs(t, y, ip, fp, work, dy)  # speeds of the prescribed bodies
    n_cand = 0
    for e in range(ne):
        work[o_st + e] = 0.0
        rec = el_i + ELEM_ISTRIDE * e
        if ip[rec] == ET_RIGID and x[e] >= 0.0:
            na = ip[rec + 1]
            nb = ip[rec + 2]
            pa = ip[node_i + NODE_ISTRIDE * na] < 0
            pb = nb < 0 or ip[node_i + NODE_ISTRIDE * nb] < 0
            if not (pa and pb):
                work[o_st + e] = 1.0
                n_cand += 1
    for _ in range(ne + 1):
        if n_cand == 0:
            return 0
        for i in range(nn):
            work[o_P + i] = _inertia(ip, fp, work, node_f, i) * work[o_w + i]
        work[o_P + nn] = 0.0
        for i in range(n1):
            work[o_par + i] = i
            work[o_deg + i] = 0.0
            work[o_in + i] = 0.0
            work[o_J + i] = 0.0
            work[o_v + i] = 0.0
            work[o_pre + i] = 0.0
        for e in range(ne):
            work[o_tg + e] = 0.0
            work[o_imp + e] = 0.0
            if work[o_st + e] != 1.0:
                continue
            rec = el_i + ELEM_ISTRIDE * e
            na = ip[rec + 1]
            nb = ip[rec + 2]
            bi = nb if nb >= 0 else nn
            ra = _find(work, o_par, na)
            rb = _find(work, o_par, bi)
            if ra != rb:
                work[o_par + ra] = rb
                work[o_deg + na] += 1.0
                work[o_deg + bi] += 1.0
                work[o_in + na] = 1.0
                work[o_in + bi] = 1.0
                work[o_tg + e] = 1.0
        # imposed speeds: ground (deviation −n·Ω) and prescribed members
        for e in range(ne):
            if work[o_tg + e] == 1.0:
                rec = el_i + ELEM_ISTRIDE * e
                if ip[rec + 2] < 0:
                    r = _find(work, o_par, nn)
                    work[o_pre + r] = 1.0
                    work[o_v + r] = -fp[node_f + NODE_FSTRIDE * ip[rec + 1] + 1] * omega
        for i in range(nn):
            if work[o_in + i] > 0.0 and ip[node_i + NODE_ISTRIDE * i] < 0:
                r = _find(work, o_par, i)
                work[o_pre + r] = 1.0
                work[o_v + r] = work[o_w + i]
        for i in range(nn):
            if work[o_in + i] > 0.0 and ip[node_i + NODE_ISTRIDE * i] >= 0:
                r = _find(work, o_par, i)
                if work[o_pre + r] == 0.0:
                    work[o_J + r] += _inertia(ip, fp, work, node_f, i)
                    work[o_v + r] += work[o_P + i]
        for i in range(n1):
            if int(work[o_par + i]) == i and work[o_pre + i] == 0.0 and work[o_J + i] > 0.0:
                work[o_v + i] = work[o_v + i] / work[o_J + i]
        # peel leaves: each free leaf leaves the impact at its cluster's speed
        progress = True
        while progress:
            progress = False
            for k in range(nn):
                if work[o_deg + k] != 1.0 or ip[node_i + NODE_ISTRIDE * k] < 0:
                    continue
                for e in range(ne):
                    if work[o_tg + e] != 1.0:
                        continue
                    rec = el_i + ELEM_ISTRIDE * e
                    na = ip[rec + 1]
                    nb = ip[rec + 2]
                    bi = nb if nb >= 0 else nn
                    if na != k and bi != k:
                        continue
                    v_c = work[o_v + _find(work, o_par, k)]
                    resid = work[o_P + k] - _inertia(ip, fp, work, node_f, k) * v_c
                    if na == k:
                        imp = resid  # −imp on a
                        other = bi
                        work[o_P + bi] += imp
                    else:
                        imp = -resid  # +imp on b
                        other = na
                        work[o_P + na] += resid
                    work[o_P + k] -= resid
                    work[o_imp + e] = imp
                    work[o_tg + e] = 3.0
                    work[o_deg + k] = 0.0
                    work[o_deg + other] -= 1.0
                    progress = True
                    break
        changed = False
        for e in range(ne):
            if work[o_st + e] == 1.0 and work[o_imp + e] < 0.0:
                work[o_st + e] = 0.0  # would pull: this contact opens
                n_cand -= 1
                changed = True
        if not changed:
            carried = 0
            # restitution: Newton's law at every closed contact through Poisson's hypothesis — the
            # inelastic impulses times (1 + e), v⁺ = v⁻ + (1 + e)·(v_c − v⁻) for each free body, so
            # every closed contact of a cluster leaves with δ̇⁺ = −e·δ̇⁻ (resting ones stay at rest).
            # e per cluster: the smallest of its contacts that lift off again; none does: e = 0.
            # Lift-off as in the compliant law: a contact pressed with T_c after the plastic impact
            # (its constraint torque) stays on unless it closed faster than T_c/sqrt(b·J_eff) (the
            # Kelvin–Voigt contact's oscillation about its static penetration T_c/b must reach zero
            # force), and never below ε/τ. This ends the bounce sequence of a body pressed on a stop
            # where the compliant contact ends it.
            wv = np.empty(nn)
            vc = np.empty(nn)
            rep = np.empty(n1, np.int64)
            for i in range(n1):
                rep[i] = _find(work, o_par, i)
            for i in range(nn):
                wv[i] = work[o_w + i]
                free_in = ip[node_i + NODE_ISTRIDE * i] >= 0 and work[o_in + i] > 0.0
                vc[i] = work[o_v + rep[i]] if free_in else wv[i]
            cand = np.empty(ne)
            impc = np.empty(ne)
            for e in range(ne):
                cand[e] = work[o_st + e]
                impc[e] = work[o_imp + e]
            # probe: the plastic state with these contacts closed gives their pressing torques
            o_lock = lock_offset(nn, ne)
            lk = np.empty(ne)
            yp = y.copy()
            for i in range(nn):
                fi = ip[node_i + NODE_ISTRIDE * i]
                if fi >= 0:
                    yp[nf + fi] = vc[i]
            for e in range(ne):
                lk[e] = work[o_lock + e]
                if cand[e] == 1.0:
                    work[o_lock + e] = 0.0
            rhs(t, yp, ip, fp, work, dy)
            t_c = np.empty(ne)
            for e in range(ne):
                t_c[e] = work[o_et + e] if cand[e] == 1.0 else 0.0
                work[o_lock + e] = lk[e]
            ecl = np.full(n1, -1.0)
            for e in range(ne):
                if cand[e] != 1.0:
                    continue
                rec = el_i + ELEM_ISTRIDE * e
                na = ip[rec + 1]
                nb = ip[rec + 2]
                off = ip[rec + 4]
                vb = wv[nb] if nb >= 0 else -fp[node_f + NODE_FSTRIDE * na + 1] * omega
                v_lift = _lift_off_speed(fp, off, t_c[e])
                if wv[na] - vb > v_lift:
                    r = rep[na]
                    if ecl[r] < 0.0 or fp[off + 4] < ecl[r]:
                        ecl[r] = fp[off + 4]
            for i in range(n1):
                if ecl[i] < 0.0:
                    ecl[i] = 0.0
            # losses Σ p·(δ̇⁻ + δ̇⁺)/2 and the impulse work of prescribed nodes and the ground
            loss = 0.0
            imp_work = 0.0
            for e in range(ne):
                if cand[e] != 1.0:
                    continue
                rec = el_i + ELEM_ISTRIDE * e
                na = ip[rec + 1]
                nb = ip[rec + 2]
                q = 1.0 + ecl[rep[na]]
                pimp = q * impc[e]
                work[o_imp + e] = pimp
                va = wv[na]
                vap = va + q * (vc[na] - va)
                if nb >= 0:
                    vb = wv[nb]
                    vbp = vb + q * (vc[nb] - vb)
                    if ip[node_i + NODE_ISTRIDE * nb] < 0:
                        imp_work -= pimp * vb
                else:
                    vb = -fp[node_f + NODE_FSTRIDE * na + 1] * omega
                    vbp = vb
                    imp_work -= pimp * vb
                if ip[node_i + NODE_ISTRIDE * na] < 0:
                    imp_work += pimp * va
                loss += 0.5 * pimp * ((va - vb) + (vap - vbp))
            stats[S_IMPACT_LOSS] += loss
            stats[S_IMPULSE_WORK] += imp_work
            if ip[H_NCPVA] > 0:
                # a pendulum keeps its momentum m·(ṡ + h·θ̇) through the carrier's impact
                for e in range(ne):
                    rec = el_i + ELEM_ISTRIDE * e
                    if ip[rec] != ET_CPVA:
                        continue
                    na = ip[rec + 1]
                    fi = ip[node_i + NODE_ISTRIDE * na]
                    if fi >= 0 and vc[na] != wv[na]:
                        soff = ip[rec + 5]
                        _, _, h, _ = _cpva_path(fp, ip[rec + 4], y[soff])
                        y[soff + 1] -= h * (1.0 + ecl[rep[na]]) * (vc[na] - wv[na])
            for i in range(nn):
                fi = ip[node_i + NODE_ISTRIDE * i]
                if fi >= 0:
                    y[nf + fi] = wv[i] + (1.0 + ecl[rep[i]]) * (vc[i] - wv[i])
            for e in range(ne):
                if cand[e] == 1.0:
                    carried += 1
            if carried > 0:
                stats[S_NIMPACT] += 1.0
            return carried
    return 0


@njit(cache=True)
def rhs(t, y, ip, fp, work, dy):
    """dy = f(t, y) for the assembled model; fills `work` with node/element quantities on the way."""
    nn = ip[H_NNODE]
    nf = ip[H_NFREE]
    ne = ip[H_NELEM]
    npass1 = ip[H_NPASS1]
    ncoul0 = ip[H_NCOULOMB0]
    node_i = ip[H_NODE_OFF]
    node_f = int(fp[F_NODE_OFF])
    o_phi = node_angle_offset(nn, ne)
    o_w = node_speed_offset(nn, ne)
    o_acc = node_acc_offset(nn, ne)
    o_T = node_torque_offset(nn, ne)
    o_et = elem_torque_offset(nn, ne)
    o_ed = twist_offset(nn, ne)
    o_edd = twist_rate_offset(nn, ne)
    o_aux = aux_offset(nn, ne)
    o_flag = flag_offset(nn, ne)
    ncpva = ip[H_NCPVA]
    o_add = _added_inertia_off(ip)
    if ncpva > 0:
        for i in range(nn):
            work[o_add + i] = 0.0

    omega0 = fp[F_OMEGA0]
    alpha = fp[F_ALPHA]
    omega = omega0 + alpha * t
    theta_ref = fp[F_THETA0] + omega0 * t + 0.5 * alpha * t * t

    # ---- node kinematics
    mot_i = ip[H_MOTION_OFF]
    for i in range(nn):
        fi = ip[node_i + NODE_ISTRIDE * i]
        if fi >= 0:
            work[o_phi + i] = y[fi]
            work[o_w + i] = y[nf + fi]
            work[o_acc + i] = 0.0
        else:
            mi = ip[node_i + NODE_ISTRIDE * i + 1]
            rec = mot_i + MOTION_ISTRIDE * mi
            ratio = fp[node_f + NODE_FSTRIDE * i + 1]
            phi, dphi, ddphi = _motion(fp, ip[rec + 2], ip[rec + 1], t, theta_ref, omega, alpha, ratio)
            work[o_phi + i] = phi
            work[o_w + i] = dphi
            work[o_acc + i] = ddphi
        work[o_T + i] = 0.0

    # ---- applied torques
    tq_i = ip[H_TORQUE_OFF]
    for j in range(ip[H_NTORQUE]):
        rec = tq_i + TORQUE_ISTRIDE * j
        kind = ip[rec]
        node = ip[rec + 1]
        off = ip[rec + 2]
        ratio = fp[node_f + NODE_FSTRIDE * node + 1]
        phi = work[o_phi + node]
        w_abs = ratio * omega + work[o_w + node]
        if kind == TQ_CONST:
            tq = fp[off]
        elif kind == TQ_ORDERS:
            theta = ratio * theta_ref + phi
            tq = fp[off]
            nq = int(fp[off + 1])
            for q in range(nq):
                b = off + 2 + 3 * q
                tq += fp[b + 1] * math.cos(fp[b] * theta + fp[b + 2])
        elif kind == TQ_HARMONIC:
            tq = fp[off] + fp[off + 1] * math.cos(2.0 * _PI * fp[off + 2] * t + fp[off + 3])
        elif kind == TQ_SPEEDLOAD:
            tq = -(fp[off] * _sign(w_abs) + fp[off + 1] * w_abs + fp[off + 2] * w_abs * abs(w_abs))
        elif kind == TQ_SPEEDCTRL:
            tq = fp[off + 2] - fp[off] * work[o_w + node] - fp[off + 1] * (phi - fp[off + 3])
        elif kind == TQ_SERIES:
            n = int(fp[off])
            tq = _linear(t, fp[off + 1 : off + 1 + n], fp[off + 1 + n : off + 1 + 2 * n], n)
        elif kind == TQ_ENGINE_START:
            # excitations.StartingEngine: motored + u·combustion + ω²·mass series, starter, friction
            theta = ratio * theta_ref + phi
            nk = int(fp[off])
            a = off + 1
            half = 0.5 * theta
            c1 = math.cos(half)
            s1 = math.sin(half)
            ck = 1.0
            sk = 0.0
            w2 = w_abs * w_abs
            t_mot = 0.0
            t_comb = 0.0
            for k in range(nk):
                t_mot += (fp[a + k] + w2 * fp[a + 4 * nk + k]) * ck + (fp[a + nk + k] + w2 * fp[a + 5 * nk + k]) * sk
                t_comb += fp[a + 2 * nk + k] * ck + fp[a + 3 * nk + k] * sk
                ck, sk = ck * c1 - sk * s1, sk * c1 + ck * s1
            c = a + 6 * nk
            u = 0.0
            if fp[c + 3] <= t < fp[c + 4]:
                u = fp[c + 7] + fp[c + 6] * (fp[c + 5] - w_abs)
                u = min(max(u, 0.0), fp[c + 8])
            t_st = 0.0
            if t < fp[c + 2]:
                t_st = fp[c] * max(0.0, 1.0 - w_abs / fp[c + 1]) * min(1.0, t / fp[c + 12])
            tq = t_mot + u * t_comb + t_st - fp[c + 9] * math.tanh(w_abs / fp[c + 11]) - fp[c + 10] * w_abs
        else:  # TQ_ENGINE: half-order Fourier series, gas part + ω²·mass part
            theta = ratio * theta_ref + phi
            nk = int(fp[off])
            a = off + 1
            half = 0.5 * theta
            c1 = math.cos(half)
            s1 = math.sin(half)
            ck = 1.0
            sk = 0.0
            w2 = w_abs * w_abs
            tq = 0.0
            for k in range(nk):
                tq += (fp[a + k] + w2 * fp[a + 2 * nk + k]) * ck + (fp[a + nk + k] + w2 * fp[a + 3 * nk + k]) * sk
                ck, sk = ck * c1 - sk * s1, sk * c1 + ck * s1
        work[o_T + node] += tq

    # ---- elements
    el_i = ip[H_ELEM_OFF]
    for e in range(ne):
        rec = el_i + ELEM_ISTRIDE * e
        typ = ip[rec]
        na = ip[rec + 1]
        nb = ip[rec + 2]
        off = ip[rec + 4]
        soff = ip[rec + 5]
        flag = 0.0
        aux = 0.0
        if typ == ET_CPVA:
            # centrifugal pendulum (elements.CentrifugalPendulum): the torque on the carrier without
            # its added-inertia part, which joins the carrier's inertia; s̈ follows after the accelerations
            w_a = fp[node_f + NODE_FSTRIDE * na + 1] * omega + work[o_w + na]
            sp = y[soff]
            sd = y[soff + 1]
            _, g1, h, h1 = _cpva_path(fp, off, sp)
            m = fp[off + 2]
            q, flag = _cpva_force(fp, off, sp, sd)
            tq = m * g1 * sd * w_a + m * h1 * sd * sd + 0.5 * m * h * g1 * w_a * w_a + h * q
            work[o_T + na] -= tq
            work[o_add + na] += 0.25 * m * g1 * g1
            ell = fp[off + 3] / (1.0 + fp[off + 4] * fp[off + 4])
            work[o_et + e] = tq
            work[o_ed + e] = sp / ell
            work[o_edd + e] = sd / ell
            work[o_aux + e] = sp
            work[o_flag + e] = flag
            dy[soff] = sd
            continue
        if typ == ET_ARCEND:
            nc = ip[rec + 3]
            c = fp[off]
            L = fp[off + 1]
            side = fp[off + 2]
            pm = work[o_phi + na]
            ea = work[o_phi + nb] + fp[off + 3]
            eb = work[o_phi + nc] + fp[off + 4]
            if side > 0:
                if ea >= eb:
                    edge = ea
                    act = nb
                    flag = 1.0
                else:
                    edge = eb
                    act = nc
                    flag = 2.0
                span = pm - edge
            else:
                if ea <= eb:
                    edge = ea
                    act = nb
                    flag = 1.0
                else:
                    edge = eb
                    act = nc
                    flag = 2.0
                span = edge - pm
            if span < L:
                tq = c * (L - span)
                work[o_T + na] += side * tq
                work[o_T + act] -= side * tq
            else:
                tq = 0.0
                span = L
                flag = 0.0
            work[o_et + e] = tq
            work[o_ed + e] = -span
            work[o_edd + e] = 0.0
            work[o_aux + e] = 0.0
            work[o_flag + e] = flag
            continue

        # two-node kinematics: δ = φ_a/r − φ_b (ground: absolute angle 0)
        ratio_a = fp[node_f + NODE_FSTRIDE * na + 1]
        if typ == ET_CARDAN:
            r = 1.0
        else:
            r = fp[off]
        if nb >= 0:
            d = work[o_phi + na] / r - work[o_phi + nb]
            dd = work[o_w + na] / r - work[o_w + nb]
        else:
            d = (ratio_a * theta_ref + work[o_phi + na]) / r
            dd = (ratio_a * omega + work[o_w + na]) / r
        ta_factor = 1.0 / r  # torque on a is −T·ta_factor

        if e < npass1:
            if typ == ET_SPRING:
                tq = fp[off + 1] * (d - fp[off + 2])
            elif typ == ET_POLY:
                tq = d * (fp[off + 1] + d * (fp[off + 2] + d * fp[off + 3]))
            elif typ == ET_VISCOUS:
                tq = fp[off + 1] * dd
            elif typ == ET_STAGED:
                comp_only = fp[off + 1]
                ns = int(fp[off + 2])
                tq = 0.0
                if comp_only > 0.5:
                    for j in range(ns):
                        x = d - fp[off + 3 + 2 * j]
                        if x > 0.0:
                            tq += fp[off + 4 + 2 * j] * x
                else:
                    ad = abs(d)
                    for j in range(ns):
                        x = ad - fp[off + 3 + 2 * j]
                        if x > 0.0:
                            tq += fp[off + 4 + 2 * j] * x
                    tq *= _sign(d)
            elif typ == ET_CONTACT:
                x = d - fp[off + 2]
                if x > 0.0:
                    tq = fp[off + 1] * x + fp[off + 3] * dd
                    if tq < 0.0:
                        tq = 0.0
                    flag = 1.0
                else:
                    tq = 0.0
            elif typ == ET_ENDSTOP:
                th = fp[off + 1]
                if d > th:
                    tq = fp[off + 2] * (d - th) + fp[off + 3] * dd
                    if tq < 0.0:
                        tq = 0.0
                    flag = 1.0
                elif d < -th:
                    tq = fp[off + 2] * (d + th) + fp[off + 3] * dd
                    if tq > 0.0:
                        tq = 0.0
                    flag = -1.0
                else:
                    tq = 0.0
            elif typ == ET_BACKLASH:
                k = fp[off + 1]
                g = fp[off + 2]
                s = fp[off + 3]
                x1 = d - g
                x2 = -d - g
                r1 = x1 * (0.5 + math.atan(s * x1 / g) / _PI)
                r2 = x2 * (0.5 + math.atan(s * x2 / g) / _PI)
                engage = 0.5 + math.atan(s * (abs(d) - g) / g) / _PI
                tq = k * (r1 - r2) + fp[off + 4] * dd * engage
                flag = engage
            elif typ == ET_TABLE:
                n = int(fp[off + 1])
                xs = fp[off + 2 : off + 2 + n]
                ys = fp[off + 2 + n : off + 2 + 2 * n]
                if d <= xs[0]:
                    tq = ys[0] + (ys[1] - ys[0]) / (xs[1] - xs[0]) * (d - xs[0])
                elif d >= xs[n - 1]:
                    tq = ys[n - 1] + (ys[n - 1] - ys[n - 2]) / (xs[n - 1] - xs[n - 2]) * (d - xs[n - 1])
                else:
                    lo = 0
                    hi = n - 1
                    while hi - lo > 1:
                        mid = (lo + hi) >> 1
                        if xs[mid] <= d:
                            lo = mid
                        else:
                            hi = mid
                    tq = ys[lo] + (ys[hi] - ys[lo]) * (d - xs[lo]) / (xs[hi] - xs[lo])
            elif typ == ET_FRACTIONAL:
                b = fp[off + 1]
                u = dd if fp[off + 2] > 0.5 else d
                nt = int(fp[off + 3])
                acc = 0.0
                for k in range(nt):
                    wk = fp[off + 4 + k]
                    pk = fp[off + 4 + nt + k]
                    xk = y[soff + k]
                    rate = u - pk * xk
                    acc += wk * rate
                    dy[soff + k] = rate
                tq = b * acc
            elif typ == ET_CARDAN:
                th = ratio_a * theta_ref + work[o_phi + na] + fp[off + 3]
                err, e1, _ = cardan_error(th, fp[off + 2])
                w_in = ratio_a * omega + work[o_w + na]
                d = work[o_phi + na] + err - (work[o_phi + nb] if nb >= 0 else -ratio_a * theta_ref)
                dd = (1.0 + e1) * w_in - ratio_a * omega - (work[o_w + nb] if nb >= 0 else -ratio_a * omega)
                tq = fp[off] * d + fp[off + 1] * dd
                ta_factor = 1.0 + e1
            else:  # ET_ABSORBER
                w_a = ratio_a * omega + work[o_w + na]
                tq = fp[off + 1] * w_a * w_a * d + fp[off + 2] * dd
        elif e < ncoul0:
            # ---- pass 2a: state-based friction (LuGre, Jenkins); T_need only caps LuGre's F_s
            t_need = _pair_need(ip, fp, work, node_i, node_f, na, nb, ratio_a, alpha, o_T, o_acc)
            omega_node = ratio_a * omega + fp[F_CENTRIFUGAL_ABS] * work[o_w + na]
            if typ == ET_LUGRE:
                s0 = fp[off + 1]
                s1 = fp[off + 2]
                s2 = fp[off + 3]
                rf = fp[off + 7]
                fn = _normal_force(fp, off + 8, work, o_et, o_ed, omega_node)
                fc = fp[off + 4] * fn
                fs = fp[off + 5] * fn
                both_prescribed = ip[node_i + NODE_ISTRIDE * na] < 0 and (nb < 0 or ip[node_i + NODE_ISTRIDE * nb] < 0)
                if not both_prescribed:  # F_s = min(μ_s·F_n, F_t); F_t is undefined for a driven contact
                    ft = abs(t_need) / rf
                    if ft < fs:
                        fs = ft
                vt = rf * dd
                vr = vt / fp[off + 6]
                g = fc + (fs - fc) * math.exp(-vr * vr)
                gmin = 1e-3 * fc + s0 * 1e-6  # bristle deflection floor 1 µm
                if g < gmin:
                    g = gmin
                z = y[soff]
                zdot = vt - s0 * abs(vt) * z / g
                dy[soff] = zdot
                tq = rf * (s0 * z + s1 * zdot + s2 * vt)
                aux = fc * rf
                flag = 1.0 if abs(s0 * z) < 0.99 * g else 0.0
            else:  # ET_JENKINS
                kj = fp[off + 1]
                t_cap = fp[off + 2] * _normal_force(fp, off + 4, work, o_et, o_ed, omega_node)
                ej = y[soff]
                tel = kj * ej
                if abs(tel) >= t_cap and ej * dd >= 0.0:
                    rate = 0.0
                else:
                    rate = dd
                    flag = 1.0
                if abs(tel) > t_cap:
                    excess = tel - t_cap * _sign(tel)
                    rate -= excess / (kj * fp[off + 3])
                    tq = t_cap * _sign(tel)
                else:
                    tq = tel
                dy[soff] = rate
                aux = t_cap
        else:
            break  # constraint elements (Karnopp friction, rigid contacts) are solved together below

        work[o_et + e] = tq
        work[o_ed + e] = d
        work[o_edd + e] = dd
        work[o_aux + e] = aux
        work[o_flag + e] = flag
        work[o_T + na] -= tq * ta_factor
        if nb >= 0:
            work[o_T + nb] += tq

    if ncoul0 < ne:
        _constraints(ip, fp, work, nn, ne, ncoul0, node_i, node_f, el_i, omega, alpha)

    _node_accelerations(y, ip, fp, work, dy, nn, nf, node_i, node_f, o_T, o_acc, alpha)
    if ncpva > 0:
        _cpva_reactions(y, ip, fp, work, dy, npass1, el_i, node_f, o_w, o_acc, o_et, o_T, omega, alpha)


@njit(cache=True, inline="always")
def _node_accelerations(y, ip, fp, work, dy, nn, nf, node_i, node_f, o_T, o_acc, alpha):
    """Accelerations of the free nodes in the rotating frame, φ̈ = T/J − n·α [rad/s²], J including
    the pendulums' added inertia (_inertia); dy gets φ̇ and φ̈."""
    for i in range(nn):
        fi = ip[node_i + NODE_ISTRIDE * i]
        if fi >= 0:
            ratio = fp[node_f + NODE_FSTRIDE * i + 1]
            acc = work[o_T + i] / _inertia(ip, fp, work, node_f, i) - ratio * alpha
            work[o_acc + i] = acc
            dy[fi] = y[nf + fi]
            dy[nf + fi] = acc


@njit(cache=True, inline="always")
def _cpva_reactions(y, ip, fp, work, dy, npass1, el_i, node_f, o_w, o_acc, o_et, o_T, omega, alpha):
    """Centrifugal pendulums (003 §2): s̈ from the carrier's acceleration θ̈ and speed θ̇,
    s̈ = Q/m − h·θ̈ + ½·G'·θ̇²; the added-inertia torque m·G'²/4·θ̈ joins the element torque (then the
    whole reaction) and leaves the node torque (then J_a·θ̈) [rad/s², N·m]."""
    for e in range(npass1):
        rec = el_i + ELEM_ISTRIDE * e
        if ip[rec] != ET_CPVA:
            continue
        na = ip[rec + 1]
        off = ip[rec + 4]
        soff = ip[rec + 5]
        ratio_a = fp[node_f + NODE_FSTRIDE * na + 1]
        w_a = ratio_a * omega + work[o_w + na]
        th_dd = work[o_acc + na] + ratio_a * alpha
        sp = y[soff]
        _, g1, h, _ = _cpva_path(fp, off, sp)
        m = fp[off + 2]
        q, _ = _cpva_force(fp, off, sp, y[soff + 1])
        dy[soff + 1] = q / m - h * th_dd + 0.5 * g1 * w_a * w_a
        extra = 0.25 * m * g1 * g1 * th_dd
        work[o_et + e] += extra
        work[o_T + na] -= extra


@njit(cache=True, nogil=True)
def evaluate_samples(ts, ys, ip, fp, work, out):
    """Re-evaluate the RHS at each sample and record everything an analysis may ask for.

    out[:, :] columns: node φ (n), node absolute speed n·Ω+φ̇ (n), node φ̈ (n), node net torque (n),
    element T, δ, δ̇, aux, flag (e each), then the state derivatives are discarded.
    """
    nn = ip[H_NNODE]
    ne = ip[H_NELEM]
    node_f = int(fp[F_NODE_OFF])
    dy = np.empty(ys.shape[1])
    for s in range(ts.size):
        t = ts[s]
        rhs(t, ys[s], ip, fp, work, dy)
        omega = fp[F_OMEGA0] + fp[F_ALPHA] * t
        # signal columns: the node and element regions of `work` in their order, absolute speeds
        for i in range(nn):
            out[s, i] = work[node_angle_offset(nn, ne) + i]
            out[s, nn + i] = fp[node_f + NODE_FSTRIDE * i + 1] * omega + work[node_speed_offset(nn, ne) + i]
            out[s, 2 * nn + i] = work[node_acc_offset(nn, ne) + i]
            out[s, 3 * nn + i] = work[node_torque_offset(nn, ne) + i]
        base = elem_torque_offset(nn, ne)
        for k in range(5 * ne):  # element torque, twist, twist rate, aux, flag
            out[s, 4 * nn + k] = work[base + k]
