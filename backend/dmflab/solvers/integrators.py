"""Compiled time integrators for the assembled network (numba).

dopri5  — explicit Dormand–Prince 5(4) with the PI step control and 4th-order dense output of Hairer,
          Nørsett & Wanner (Solving ODEs I, §II.5/II.6). For models without very stiff parts.
rodas4  — linearly implicit Rosenbrock method RODAS (Hairer & Wanner, Solving ODEs II, §VI.4),
          order 4(3), L-stable and stiffly accurate, 3rd-order dense output. The Jacobian is built
          by finite differences each step and factorised once. Stiff contact modes (the 50–70 kHz
          contact mode of 000's b1/b5 springs), LuGre's fast bristle relaxation and the diffusive states
          of the fractional damper are integrated without the step following them.
Both run adaptive (error per step ≤ rtol·|y| + atol, RMS norm) or with a fixed step (`fixed=True`:
every step of size h0 is accepted). Output is sampled at the requested times by dense output, or, with
`land=True`, the steps land on the output times: the dense output of stiff components (the fast
diffusive states of a fractional damper) is not accurate enough between steps, and those states
enter the torque multiplied by their large rates.

Status codes and stats layout are in layout.py. A step that produces a non-finite or out-of-range
state stops the run with ST_DIVERGED and the index of the offending state.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .kernel import apply_impacts, apply_locks, clear_locks, mode_event, natural_modes, rhs, rigid_gaps
from .layout import (
    ELEM_ISTRIDE,
    ET_COULOMB,
    ET_RIGID,
    H_ELEM_OFF,
    H_NELEM,
    H_NNODE,
    S_BADSTATE,
    S_H,
    S_NCHATTER,
    S_NEVENT,
    S_NFEV,
    S_NJAC,
    S_NLOG,
    S_NREJ,
    S_NSTEP,
    S_T,
    ST_DIVERGED,
    ST_MAXSTEPS,
    ST_OK,
    ST_STEPSIZE,
    freeze_offset,
    violation_offset,
)

#: consecutive located mode events, each cutting its step to < 1 %, after which a step is taken whole
#: with its modes switched at the end (chattering guard; IntegrationStats.chattering_steps counts them)
CHATTER_EVENTS = 16

# ---- Dormand–Prince 5(4)
_C2, _C3, _C4, _C5 = 1 / 5, 3 / 10, 4 / 5, 8 / 9
_A21 = 1 / 5
_A31, _A32 = 3 / 40, 9 / 40
_A41, _A42, _A43 = 44 / 45, -56 / 15, 32 / 9
_A51, _A52, _A53, _A54 = 19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729
_A61, _A62, _A63, _A64, _A65 = 9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656
_A71, _A73, _A74, _A75, _A76 = 35 / 384, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84
_E1, _E3, _E4, _E5, _E6, _E7 = 71 / 57600, -71 / 16695, 71 / 1920, -17253 / 339200, 22 / 525, -1 / 40
_D1 = -12715105075 / 11282082432
_D3 = 87487479700 / 32700410799
_D4 = -10690763975 / 1880347072
_D5 = 701980252875 / 199316789632
_D6 = -1453857185 / 822651844
_D7 = 69997945 / 29380423

# ---- RODAS (order 4, Hairer–Wanner)
_G = 0.25
_RA21 = 1.544
_RA31, _RA32 = 0.9466785280815826, 0.2557011698983284
_RA41, _RA42, _RA43 = 3.314825187068521, 2.896124015972201, 0.9986419139977817
_RA51, _RA52, _RA53, _RA54 = 1.221224509226641, 6.019134481288629, 12.53708332932087, -0.6878860361058950
_RC21 = -5.6688
_RC31, _RC32 = -2.430093356833875, -0.2063599157091915
_RC41, _RC42, _RC43 = -0.1073529058151375, -9.594562251023355, -20.47028614809616
_RC51, _RC52, _RC53, _RC54 = 7.496443313967647, -10.24680431464352, -33.99990352819905, 11.70890893206160
_RC61, _RC62, _RC63, _RC64, _RC65 = (
    8.083246795921522,
    -7.981132988064893,
    -31.52159432874371,
    16.31930543123136,
    -6.058818238834054,
)
_RCC2, _RCC3, _RCC4 = 0.386, 0.21, 0.63
_RD1, _RD2, _RD3, _RD4 = 0.25, -0.1043, 0.1035, -0.03620000000000023
_RH21, _RH22, _RH23, _RH24, _RH25 = (
    10.12623508344586,
    -7.487995877610167,
    -34.80091861555747,
    -7.992771707568823,
    1.025137723295662,
)
_RH31, _RH32, _RH33, _RH34, _RH35 = (
    -0.6762803392801253,
    6.087714651680015,
    16.43084320892478,
    24.76722511418386,
    -6.594389125716872,
)

_UROUND = 2.220446049250313e-16


@njit(cache=True)
def _n_constraints(ip):
    """Number of elements with modes (rigid contacts, Coulomb friction) handled by events."""
    n = 0
    for e in range(ip[H_NELEM]):
        typ = ip[ip[H_ELEM_OFF] + ELEM_ISTRIDE * e]
        if typ == ET_RIGID or typ == ET_COULOMB:
            n += 1
    return n


@njit(cache=True, inline="always")
def _modes_at(t, y, ip, fp, work, scratch, locked, nat):
    """nat = the natural modes at (t, y) given the modes locked for this step (kernel.natural_modes)."""
    for e in range(locked.size):
        nat[e] = locked[e]
    natural_modes(t, y, ip, fp, work, scratch, nat)


@njit(cache=True, inline="always")
def _violation_at(ip):
    """Offset of the "violation" flag in `work` (layout.violation_offset)."""
    return violation_offset(ip[H_NNODE], ip[H_NELEM])


@njit(cache=True, inline="always")
def _freeze_at(ip):
    """Offset of the "freeze" flag in `work` (layout.freeze_offset)."""
    return freeze_offset(ip[H_NNODE], ip[H_NELEM])


@njit(cache=True, inline="always")
def _stage_violation(work, o_viol, viol, theta):
    """Keep the smallest stage θ at which a locked evaluation flagged a mode violation."""
    if work[o_viol] > 0.5:
        work[o_viol] = 0.0
        if theta < viol:
            return theta
    return viol


@njit(cache=True)
def _log_events(evlog, stats, t, locked, nat):
    """Append (t, element, new mode) for every mode that changes at an event (while room is left)."""
    for e in range(locked.size):
        if locked[e] != nat[e]:
            k = int(stats[S_NLOG])
            if k < evlog.shape[0]:
                evlog[k, 0] = t
                evlog[k, 1] = e
                evlog[k, 2] = nat[e]
            stats[S_NLOG] = k + 1


@njit(cache=True)
def _dense_dopri(r1, r2, r3, r4, r5, th, out):
    th1 = 1.0 - th
    for i in range(out.size):
        out[i] = r1[i] + th * (r2[i] + th1 * (r3[i] + th * (r4[i] + th1 * r5[i])))


@njit(cache=True)
def _dense_rodas(y, ynew, c3, c4, th, out):
    th1 = 1.0 - th
    for i in range(out.size):
        out[i] = th1 * y[i] + th * (ynew[i] + th1 * (c3[i] + th * c4[i]))


@njit(cache=True)
def _check_state(y, ylim):
    for i in range(y.size):
        v = y[i]
        if not (abs(v) <= ylim[i]):  # also catches NaN
            return i
    return -1


@njit(cache=True)
def _err_norm(err, y, ynew, rtol, atol):
    s = 0.0
    n = y.size
    for i in range(n):
        sc = atol[i] + rtol * max(abs(y[i]), abs(ynew[i]))
        q = err[i] / sc
        s += q * q
    return math.sqrt(s / n)


@njit(cache=True)
def _initial_step(ip, fp, work, t, y, f0, rtol, atol, hmax, tmp, f1):
    n = y.size
    d0 = 0.0
    d1 = 0.0
    for i in range(n):
        sc = atol[i] + rtol * abs(y[i])
        d0 += (y[i] / sc) ** 2
        d1 += (f0[i] / sc) ** 2
    d0 = math.sqrt(d0 / n)
    d1 = math.sqrt(d1 / n)
    if d0 < 1e-5 or d1 < 1e-5:
        h0 = 1e-6
    else:
        h0 = 0.01 * d0 / d1
    h0 = min(h0, hmax)
    for i in range(n):
        tmp[i] = y[i] + h0 * f0[i]
    rhs(t + h0, tmp, ip, fp, work, f1)
    d2 = 0.0
    for i in range(n):
        sc = atol[i] + rtol * abs(y[i])
        d2 += ((f1[i] - f0[i]) / sc) ** 2
    d2 = math.sqrt(d2 / n) / h0
    if max(d1, d2) <= 1e-15:
        h1 = max(1e-6, h0 * 1e-3)
    else:
        h1 = (0.01 / max(d1, d2)) ** 0.2
    return min(100 * h0, h1, hmax)


@njit(cache=True, nogil=True)  # releases the GIL: loops of one request run on threads
def dopri5(ip, fp, work, t0, t_end, y0, t_out, rtol, atol, h0, hmax, max_steps, fixed, y_out, stats, ylim, land, evlog):
    """Integrate from t0 to t_end; y_out[j] = y(t_out[j]). Returns (status, y(t_reached))."""
    n = y0.size
    y = y0.copy()
    ynew = np.empty(n)
    tmp = np.empty(n)
    k1 = np.empty(n)
    k2 = np.empty(n)
    k3 = np.empty(n)
    k4 = np.empty(n)
    k5 = np.empty(n)
    k6 = np.empty(n)
    k7 = np.empty(n)
    err = np.empty(n)
    r1 = np.empty(n)
    r2 = np.empty(n)
    r3 = np.empty(n)
    r4 = np.empty(n)
    r5 = np.empty(n)
    ne = ip[H_NELEM]
    o_viol = _violation_at(ip)
    locked = np.zeros(ne)  # constraint modes locked for the current step (kernel.natural_modes)
    nat = np.zeros(ne)
    xg = np.ones(ne)
    scratch = np.empty(n)
    has_modes = _n_constraints(ip) > 0
    nevent = 0
    nchain = 0  # consecutive located events that cut their step short
    # events are located to a fraction 10·rtol of the step (at least 0.1 ns): a timing error δθ·h
    # perturbs the state by about δθ times the step's own change, below the local error allowed
    ev_theta = 10.0 * rtol
    nforced = 0  # steps taken whole because of chattering
    t = t0
    nfev = 1
    if has_modes:
        natural_modes(t, y, ip, fp, work, scratch, locked)
        apply_locks(ip, work, locked)
        nfev += 1
    rhs(t, y, ip, fp, work, k1)
    nout = t_out.size
    iout = 0
    while iout < nout and t_out[iout] <= t:
        y_out[iout, :] = y
        iout += 1
    if h0 <= 0.0:
        h = _initial_step(ip, fp, work, t, y, k1, rtol, atol, hmax, tmp, k2)
        nfev += 1
    else:
        h = min(h0, hmax)
    facold = 1e-4
    nstep = 0
    nrej = 0
    status = ST_OK
    last_rejected = False
    while t < t_end:
        if nstep + nrej >= max_steps:
            status = ST_MAXSTEPS
            break
        if t + h >= t_end or t + 1.01 * h >= t_end:
            h = t_end - t
        if land and iout < nout and t + 1.01 * h >= t_out[iout] > t:
            h = t_out[iout] - t  # land on the output: stiff states are exact only at step ends
        viol = 2.0  # θ of the first stage whose locked evaluation flagged a mode violation
        work[o_viol] = 0.0
        for i in range(n):
            tmp[i] = y[i] + h * _A21 * k1[i]
        rhs(t + _C2 * h, tmp, ip, fp, work, k2)
        viol = _stage_violation(work, o_viol, viol, _C2)
        for i in range(n):
            tmp[i] = y[i] + h * (_A31 * k1[i] + _A32 * k2[i])
        rhs(t + _C3 * h, tmp, ip, fp, work, k3)
        viol = _stage_violation(work, o_viol, viol, _C3)
        for i in range(n):
            tmp[i] = y[i] + h * (_A41 * k1[i] + _A42 * k2[i] + _A43 * k3[i])
        rhs(t + _C4 * h, tmp, ip, fp, work, k4)
        viol = _stage_violation(work, o_viol, viol, _C4)
        for i in range(n):
            tmp[i] = y[i] + h * (_A51 * k1[i] + _A52 * k2[i] + _A53 * k3[i] + _A54 * k4[i])
        rhs(t + _C5 * h, tmp, ip, fp, work, k5)
        viol = _stage_violation(work, o_viol, viol, _C5)
        for i in range(n):
            tmp[i] = y[i] + h * (_A61 * k1[i] + _A62 * k2[i] + _A63 * k3[i] + _A64 * k4[i] + _A65 * k5[i])
        rhs(t + h, tmp, ip, fp, work, k6)
        viol = _stage_violation(work, o_viol, viol, 1.0)
        for i in range(n):
            ynew[i] = y[i] + h * (_A71 * k1[i] + _A73 * k3[i] + _A74 * k4[i] + _A75 * k5[i] + _A76 * k6[i])
        rhs(t + h, ynew, ip, fp, work, k7)
        viol = _stage_violation(work, o_viol, viol, 1.0)
        nfev += 6
        for i in range(n):
            err[i] = h * (_E1 * k1[i] + _E3 * k3[i] + _E4 * k4[i] + _E5 * k5[i] + _E6 * k6[i] + _E7 * k7[i])
        en = 0.0 if fixed else _err_norm(err, y, ynew, rtol, atol)
        if en <= 1.0 or fixed:
            bad = _check_state(ynew, ylim)
            if bad >= 0:
                status = ST_DIVERGED
                stats[S_BADSTATE] = bad
                t = t + h
                break
            tnew = t + h
            th_end = 1.0
            event = 0
            if has_modes:
                _modes_at(tnew, ynew, ip, fp, work, scratch, locked, nat)
                nfev += 1
                event = mode_event(ip, locked, nat)
            th_hi = 1.0
            if event or viol < 1.5 or (iout < nout and t_out[iout] <= tnew):
                for i in range(n):
                    ydiff = ynew[i] - y[i]
                    bspl = h * k1[i] - ydiff
                    r1[i] = y[i]
                    r2[i] = ydiff
                    r3[i] = bspl
                    r4[i] = ydiff - h * k7[i] - bspl
                    r5[i] = h * (_D1 * k1[i] + _D3 * k3[i] + _D4 * k4[i] + _D5 * k5[i] + _D6 * k6[i] + _D7 * k7[i])
            if not event and viol < 1.5:
                # a locked evaluation inside the step left its mode (a brief slip, stick or contact
                # that is over by the step's end): look at the natural modes there
                _dense_dopri(r1, r2, r3, r4, r5, viol, tmp)
                _modes_at(t + viol * h, tmp, ip, fp, work, scratch, locked, nat)
                nfev += 1
                event = mode_event(ip, locked, nat)
                th_hi = viol
            if event and nchain >= CHATTER_EVENTS:
                # Zeno-like chattering (stick, slip, stick ... with every step cut short at a mode
                # change): take this step whole and switch the modes at its end, as Karnopp's
                # velocity band would, so that time advances at the step size of the dynamics
                nchain = -1
                nforced += 1
            elif event:
                # locate the first mode change on the dense output (bisection on θ ∈ (0, θ_hi])
                lo = 0.0
                hi = th_hi
                for _ in range(40):
                    if (hi - lo) < ev_theta or (hi - lo) * h < 1e-10 * max(1.0, abs(t)):
                        break
                    mid = 0.5 * (lo + hi)
                    _dense_dopri(r1, r2, r3, r4, r5, mid, tmp)
                    _modes_at(t + mid * h, tmp, ip, fp, work, scratch, locked, nat)
                    nfev += 1
                    if mode_event(ip, locked, nat):
                        hi = mid
                    else:
                        lo = mid
                th_end = hi
                tnew = t + hi * h
                _dense_dopri(r1, r2, r3, r4, r5, hi, ynew)
            if iout < nout and t_out[iout] <= tnew:
                while iout < nout and t_out[iout] <= tnew:
                    th = (t_out[iout] - t) / h
                    th1 = 1.0 - th
                    if th >= th_end:
                        for i in range(n):
                            y_out[iout, i] = ynew[i]
                    else:
                        for i in range(n):
                            y_out[iout, i] = r1[i] + th * (r2[i] + th1 * (r3[i] + th * (r4[i] + th1 * r5[i])))
                    iout += 1
            t = tnew
            for i in range(n):
                y[i] = ynew[i]
                k1[i] = k7[i]
            if event:
                nevent += 1
                # a located event that cut the step to under 1 % counts towards chattering
                nchain = nchain + 1 if th_end < 0.01 else 0
                _modes_at(t, y, ip, fp, work, scratch, locked, nat)
                if mode_event(ip, locked, nat) == 1:  # a contact closed: impact with restitution
                    rigid_gaps(ip, fp, work, xg)
                    apply_impacts(t, y, ip, fp, work, xg, k2, stats)
                    _modes_at(t, y, ip, fp, work, scratch, locked, nat)
                    nfev += 2
                _log_events(evlog, stats, t, locked, nat)
                for e in range(ne):
                    locked[e] = nat[e]
                apply_locks(ip, work, locked)
                rhs(t, y, ip, fp, work, k1)
                nfev += 2
            elif has_modes:
                # no event: the modes at the step end are those locked (a contact may have opened)
                for e in range(ne):
                    locked[e] = nat[e]
                apply_locks(ip, work, locked)
            nstep += 1
            if not fixed:
                fac11 = en**0.17 if en > 0 else 0.0
                fac = fac11 / facold**0.04
                fac = max(0.1, min(5.0, fac / 0.9)) if fac11 > 0 else 0.1
                hnew = h / fac
                if last_rejected:
                    hnew = min(hnew, h)
                facold = max(en, 1e-4)
                h = min(hnew, hmax)
            last_rejected = False
        else:
            fac11 = en**0.17
            h = h / min(5.0, fac11 / 0.9)
            nrej += 1
            last_rejected = True
            if h < 1e-14 * max(1.0, abs(t)):
                status = ST_STEPSIZE
                break
    if has_modes:
        clear_locks(ip, work)
    stats[S_NSTEP] += nstep
    stats[S_NREJ] += nrej
    stats[S_NFEV] += nfev
    stats[S_NEVENT] += nevent
    stats[S_NCHATTER] += nforced
    stats[S_T] = t
    stats[S_H] = h
    return status, y


@njit(cache=True)
def _lu_factor(a, piv, n):
    """In-place LU with partial pivoting; returns False if singular."""
    for k in range(n):
        p = k
        big = abs(a[k, k])
        for i in range(k + 1, n):
            v = abs(a[i, k])
            if v > big:
                big = v
                p = i
        piv[k] = p
        if big == 0.0:
            return False
        if p != k:
            for j in range(n):
                tmp = a[k, j]
                a[k, j] = a[p, j]
                a[p, j] = tmp
        inv = 1.0 / a[k, k]
        for i in range(k + 1, n):
            a[i, k] *= inv
            m = a[i, k]
            if m != 0.0:
                for j in range(k + 1, n):
                    a[i, j] -= m * a[k, j]
    return True


@njit(cache=True)
def _lu_solve(a, piv, b, n):
    for k in range(n):
        p = piv[k]
        if p != k:
            tmp = b[k]
            b[k] = b[p]
            b[p] = tmp
    for i in range(1, n):
        s = b[i]
        for j in range(i):
            s -= a[i, j] * b[j]
        b[i] = s
    for i in range(n - 1, -1, -1):
        s = b[i]
        for j in range(i + 1, n):
            s -= a[i, j] * b[j]
        b[i] = s / a[i, i]


@njit(cache=True)
def jacobian_fd(ip, fp, work, t, y, f0, scale, jac, tmp, ftmp):
    """Forward-difference Jacobian ∂f/∂y; perturbation √u·max(|y_j|, scale_j)."""
    n = y.size
    for i in range(n):
        tmp[i] = y[i]
    # freeze the constraint modes (stick/slip, contact open/closed) of the base point: a Jacobian
    # across a mode switch would be meaningless
    rhs(t, y, ip, fp, work, ftmp)
    o_freeze = _freeze_at(ip)
    work[o_freeze] = 1.0
    for j in range(n):
        d = math.sqrt(_UROUND) * max(abs(y[j]), scale[j])
        tmp[j] = y[j] + d
        d = tmp[j] - y[j]
        rhs(t, tmp, ip, fp, work, ftmp)
        for i in range(n):
            jac[i, j] = (ftmp[i] - f0[i]) / d
        tmp[j] = y[j]
    work[o_freeze] = 0.0


@njit(cache=True, nogil=True)
def rodas4(ip, fp, work, t0, t_end, y0, t_out, rtol, atol, h0, hmax, max_steps, fixed, y_out, stats, ylim, land, evlog):
    """Integrate with RODAS from t0 to t_end; same contract as dopri5."""
    n = y0.size
    y = y0.copy()
    ynew = np.empty(n)
    u = np.empty(n)
    f0 = np.empty(n)
    fu = np.empty(n)
    ft = np.empty(n)
    tmp = np.empty(n)
    k1 = np.empty(n)
    k2 = np.empty(n)
    k3 = np.empty(n)
    k4 = np.empty(n)
    k5 = np.empty(n)
    k6 = np.empty(n)
    c3 = np.empty(n)
    c4 = np.empty(n)
    jac = np.empty((n, n))
    mat = np.empty((n, n))
    piv = np.empty(n, dtype=np.int64)
    scale = np.empty(n)
    for i in range(n):
        scale[i] = max(atol[i] / rtol, 1e-10)
    ne = ip[H_NELEM]
    o_viol = _violation_at(ip)
    locked = np.zeros(ne)  # constraint modes locked for the current step (kernel.natural_modes)
    nat = np.zeros(ne)
    xg = np.ones(ne)
    scratch = np.empty(n)
    has_modes = _n_constraints(ip) > 0
    nevent = 0
    nchain = 0  # consecutive located events that cut their step short
    # events are located to a fraction 10·rtol of the step (at least 0.1 ns): a timing error δθ·h
    # perturbs the state by about δθ times the step's own change, below the local error allowed
    ev_theta = 10.0 * rtol
    nforced = 0  # steps taken whole because of chattering
    t = t0
    nfev = 1
    if has_modes:
        natural_modes(t, y, ip, fp, work, scratch, locked)
        apply_locks(ip, work, locked)
        nfev += 1
    rhs(t, y, ip, fp, work, f0)
    njac = 0
    nout = t_out.size
    iout = 0
    while iout < nout and t_out[iout] <= t:
        y_out[iout, :] = y
        iout += 1
    if h0 <= 0.0:
        h = _initial_step(ip, fp, work, t, y, f0, rtol, atol, hmax, tmp, fu)
        nfev += 1
    else:
        h = min(h0, hmax)
    nstep = 0
    nrej = 0
    status = ST_OK
    need_jac = True
    last_rejected = False
    hacc = h
    erracc = 1.0
    while t < t_end:
        if nstep + nrej >= max_steps:
            status = ST_MAXSTEPS
            break
        if t + h >= t_end or t + 1.01 * h >= t_end:
            h = t_end - t
        if land and iout < nout and t + 1.01 * h >= t_out[iout] > t:
            h = t_out[iout] - t  # land on the output: stiff states are exact only at step ends
        if need_jac:
            jacobian_fd(ip, fp, work, t, y, f0, scale, jac, tmp, fu)
            dt = math.sqrt(_UROUND) * max(abs(t), 1e-5)
            rhs(t, y, ip, fp, work, fu)
            work[_freeze_at(ip)] = 1.0
            rhs(t + dt, y, ip, fp, work, ft)
            work[_freeze_at(ip)] = 0.0
            for i in range(n):
                ft[i] = (ft[i] - f0[i]) / dt
            nfev += n + 3
            njac += 1
            need_jac = False
        fac = 1.0 / (h * _G)
        for i in range(n):
            for j in range(n):
                mat[i, j] = -jac[i, j]
            mat[i, i] += fac
        if not _lu_factor(mat, piv, n):
            h *= 0.5
            nrej += 1
            if h < 1e-14 * max(1.0, abs(t)):
                status = ST_STEPSIZE
                break
            continue
        # stage 1
        viol = 2.0
        work[o_viol] = 0.0
        for i in range(n):
            k1[i] = f0[i] + h * _RD1 * ft[i]
        _lu_solve(mat, piv, k1, n)
        # stage 2
        for i in range(n):
            u[i] = y[i] + _RA21 * k1[i]
        rhs(t + _RCC2 * h, u, ip, fp, work, fu)
        viol = _stage_violation(work, o_viol, viol, _RCC2)
        for i in range(n):
            k2[i] = fu[i] + _RC21 * k1[i] / h + h * _RD2 * ft[i]
        _lu_solve(mat, piv, k2, n)
        # stage 3
        for i in range(n):
            u[i] = y[i] + _RA31 * k1[i] + _RA32 * k2[i]
        rhs(t + _RCC3 * h, u, ip, fp, work, fu)
        viol = _stage_violation(work, o_viol, viol, _RCC3)
        for i in range(n):
            k3[i] = fu[i] + (_RC31 * k1[i] + _RC32 * k2[i]) / h + h * _RD3 * ft[i]
        _lu_solve(mat, piv, k3, n)
        # stage 4
        for i in range(n):
            u[i] = y[i] + _RA41 * k1[i] + _RA42 * k2[i] + _RA43 * k3[i]
        rhs(t + _RCC4 * h, u, ip, fp, work, fu)
        viol = _stage_violation(work, o_viol, viol, _RCC4)
        for i in range(n):
            k4[i] = fu[i] + (_RC41 * k1[i] + _RC42 * k2[i] + _RC43 * k3[i]) / h + h * _RD4 * ft[i]
        _lu_solve(mat, piv, k4, n)
        # stage 5
        for i in range(n):
            u[i] = y[i] + _RA51 * k1[i] + _RA52 * k2[i] + _RA53 * k3[i] + _RA54 * k4[i]
        rhs(t + h, u, ip, fp, work, fu)
        viol = _stage_violation(work, o_viol, viol, 1.0)
        for i in range(n):
            k5[i] = fu[i] + (_RC51 * k1[i] + _RC52 * k2[i] + _RC53 * k3[i] + _RC54 * k4[i]) / h
        _lu_solve(mat, piv, k5, n)
        # stage 6 (embedded solution is u + k5)
        for i in range(n):
            u[i] += k5[i]
        rhs(t + h, u, ip, fp, work, fu)
        for i in range(n):
            k6[i] = fu[i] + (_RC61 * k1[i] + _RC62 * k2[i] + _RC63 * k3[i] + _RC64 * k4[i] + _RC65 * k5[i]) / h
        _lu_solve(mat, piv, k6, n)
        for i in range(n):
            ynew[i] = u[i] + k6[i]
        nfev += 5
        en = 0.0 if fixed else _err_norm(k6, y, ynew, rtol, atol)
        if en <= 1.0 or fixed:
            bad = _check_state(ynew, ylim)
            if bad >= 0:
                status = ST_DIVERGED
                stats[S_BADSTATE] = bad
                t = t + h
                break
            tnew = t + h
            th_end = 1.0
            event = 0
            if has_modes:
                _modes_at(tnew, ynew, ip, fp, work, scratch, locked, nat)
                nfev += 1
                event = mode_event(ip, locked, nat)
            th_hi = 1.0
            if event or viol < 1.5 or (iout < nout and t_out[iout] <= tnew):
                for i in range(n):
                    c3[i] = _RH21 * k1[i] + _RH22 * k2[i] + _RH23 * k3[i] + _RH24 * k4[i] + _RH25 * k5[i]
                    c4[i] = _RH31 * k1[i] + _RH32 * k2[i] + _RH33 * k3[i] + _RH34 * k4[i] + _RH35 * k5[i]
            if not event and viol < 1.5:
                _dense_rodas(y, ynew, c3, c4, viol, tmp)
                _modes_at(t + viol * h, tmp, ip, fp, work, scratch, locked, nat)
                nfev += 1
                event = mode_event(ip, locked, nat)
                th_hi = viol
            if event and nchain >= CHATTER_EVENTS:
                nchain = -1  # chattering: the step is taken whole (see dopri5)
                nforced += 1
            elif event:
                lo = 0.0
                hi = th_hi
                for _ in range(40):
                    if (hi - lo) < ev_theta or (hi - lo) * h < 1e-10 * max(1.0, abs(t)):
                        break
                    mid = 0.5 * (lo + hi)
                    _dense_rodas(y, ynew, c3, c4, mid, tmp)
                    _modes_at(t + mid * h, tmp, ip, fp, work, scratch, locked, nat)
                    nfev += 1
                    if mode_event(ip, locked, nat):
                        hi = mid
                    else:
                        lo = mid
                th_end = hi
                tnew = t + hi * h
                _dense_rodas(y, ynew, c3, c4, hi, u)
                for i in range(n):
                    ynew[i] = u[i]
            if iout < nout and t_out[iout] <= tnew:
                while iout < nout and t_out[iout] <= tnew:
                    th = (t_out[iout] - t) / h
                    th1 = 1.0 - th
                    if th >= th_end:
                        for i in range(n):
                            y_out[iout, i] = ynew[i]
                    else:
                        for i in range(n):
                            y_out[iout, i] = th1 * y[i] + th * (ynew[i] + th1 * (c3[i] + th * c4[i]))
                    iout += 1
            t = tnew
            for i in range(n):
                y[i] = ynew[i]
            if event:
                nevent += 1
                nchain = nchain + 1 if th_end < 0.01 else 0
                _modes_at(t, y, ip, fp, work, scratch, locked, nat)
                if mode_event(ip, locked, nat) == 1:  # a contact closed: impact with restitution
                    rigid_gaps(ip, fp, work, xg)
                    apply_impacts(t, y, ip, fp, work, xg, fu, stats)
                    _modes_at(t, y, ip, fp, work, scratch, locked, nat)
                    nfev += 2
                _log_events(evlog, stats, t, locked, nat)
            if has_modes:
                for e in range(ne):
                    locked[e] = nat[e]
                apply_locks(ip, work, locked)
            rhs(t, y, ip, fp, work, f0)
            nfev += 1
            nstep += 1
            need_jac = True
            if not fixed:
                # predictive (Gustafsson) controller as in Hairer's RODAS
                fac = max(0.2, min(6.0, (max(en, 1e-10) ** 0.25) / 0.9))
                hnew = h / fac
                if nstep > 1:
                    facgus = (hacc / h) * (max(en, 1e-10) ** 2 / erracc) ** 0.25 / 0.9
                    facgus = max(0.2, min(6.0, facgus))
                    fac = max(fac, facgus)
                    hnew = h / fac
                hacc = h
                erracc = max(1e-2, en)
                if last_rejected:
                    hnew = min(hnew, h)
                h = min(hnew, hmax)
            last_rejected = False
        else:
            fac = max(0.2, min(6.0, (en**0.25) / 0.9))
            h = h / fac
            nrej += 1
            last_rejected = True
            if h < 1e-14 * max(1.0, abs(t)):
                status = ST_STEPSIZE
                break
    if has_modes:
        clear_locks(ip, work)
    stats[S_NSTEP] += nstep
    stats[S_NREJ] += nrej
    stats[S_NFEV] += nfev
    stats[S_NJAC] += njac
    stats[S_NEVENT] += nevent
    stats[S_NCHATTER] += nforced
    stats[S_T] = t
    stats[S_H] = h
    return status, y
