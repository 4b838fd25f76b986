"""One contact law across the whole stiffness range.

A ContactSpring is compliant (Kelvin–Voigt, force clipped at zero) below assembly.RIGID_CONTACT_RATE
and a unilateral constraint with impacts above it; the rigid contact's restitution is the compliant
contact's, e(ζ) = exp(−2ζ·arccos ζ/sqrt(1 − ζ²)) (assembly.contact_restitution), so results do
not jump where the regime switches and ζ acts in both regimes.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from dmflab.analyses.hysteresis import running_loop
from dmflab.models import build_preset
from dmflab.models.elements import GROUND, ContactSpring
from dmflab.models.network import Inertia, Model
from dmflab.solvers import layout as L
from dmflab.solvers.assembly import RIGID_CONTACT_RATE, assemble, contact_restitution
from dmflab.solvers.simulate import simulate

ZETAS = (0.05, 0.3, 1 / math.sqrt(2), 1.0, 2.0)


def _drop(zeta, rigid, *, J=0.03, b=1e6, v0=1.0):
    """A body at speed v0 hitting a stop (ground) with a Kelvin–Voigt contact of damping ratio ζ."""
    c = 2 * zeta * math.sqrt(b * J)
    m = Model(
        name="drop",
        inertias=(Inertia(name="m", inertia=J),),
        elements=(ContactSpring(name="stop", a="m", b=GROUND, stiffness=b, damping=c, rigid=rigid),),
    )
    return simulate(m, duration=0.05, initial_state=np.array([-0.01, v0]), rtol=1e-9, n_output=11)


def test_restitution_closed_form_limits():
    assert contact_restitution(0.0) == 1.0
    # one analytic function through ζ = 1 (e = e^-2 there)
    assert contact_restitution(1.0 - 1e-5) == pytest.approx(math.exp(-2.0), rel=1e-4)
    assert contact_restitution(1.0 + 1e-5) == pytest.approx(math.exp(-2.0), rel=1e-4)
    # the clipped dashpot never sticks: e → 1/(4ζ²), not 0
    assert contact_restitution(100.0) == pytest.approx(1 / (4 * 100.0**2), rel=2e-3)
    z = np.linspace(0.0, 3.0, 61)
    e = [contact_restitution(x) for x in z]
    assert np.all(np.diff(e) < 0)
    # small damping: the classic exp(−ζπ) to first order
    assert contact_restitution(0.01) == pytest.approx(math.exp(-0.01 * math.pi), rel=1e-3)


@pytest.mark.parametrize("zeta", ZETAS)
def test_compliant_contact_rebounds_with_e_of_zeta(zeta):
    """A body dropping on a Kelvin–Voigt stop leaves it with −e(ζ)·v0 (closed form above)."""
    r = _drop(zeta, rigid=False)
    assert -r.states[-1, 1] == pytest.approx(contact_restitution(zeta), rel=1e-5)


@pytest.mark.parametrize("zeta", ZETAS)
def test_rigid_contact_rebounds_with_the_same_e(zeta):
    """The rigid limit of the same contact: one impact, rebound −e(ζ)·v0, and the stats hold the loss
    ½·J·(v0² − v⁺²)."""
    J = 0.03
    r = _drop(zeta, rigid=True, J=J)
    e = contact_restitution(zeta)
    assert -r.states[-1, 1] == pytest.approx(e, rel=1e-9)
    assert r.stats.impacts == 1
    assert r.stats.impact_loss == pytest.approx(0.5 * J * (1 - e * e), rel=1e-9)


def test_two_free_bodies_conserve_momentum_and_restitute():
    """Free–free impact: momentum kept, relative speed reversed with e, loss ½·J_eff·(1 − e²)·v²."""
    j1, j2, b, zeta = 0.02, 0.05, 1e9, 0.2
    jeff = j1 * j2 / (j1 + j2)
    c = 2 * zeta * math.sqrt(b * jeff)
    m = Model(
        name="pair",
        inertias=(Inertia(name="a", inertia=j1), Inertia(name="b", inertia=j2)),
        elements=(ContactSpring(name="c", a="a", b="b", stiffness=b, damping=c, gap=0.01),),
    )
    asm = assemble(m)
    assert asm.ip[asm.ip[L.H_ELEM_OFF]] == L.ET_RIGID
    r = simulate(asm, duration=0.05, initial_state=np.array([0.0, 0.0, 1.0, 0.0]), rtol=1e-9, n_output=5)
    va, vb = r.states[-1, 2:]
    e = contact_restitution(zeta)
    assert j1 * va + j2 * vb == pytest.approx(j1 * 1.0, rel=1e-12)
    assert va - vb == pytest.approx(-e, rel=1e-9)
    assert r.stats.impact_loss == pytest.approx(0.5 * jeff * (1 - e * e), rel=1e-9)


def _heavy(b, zeta, rigid=None):
    m = build_preset("heavy-duty-sliding-shoe", {"b_1": b, "b_5": b, "zeta_contact": zeta})
    if rigid is not None:
        m = dataclasses.replace(
            m,
            elements=tuple(
                dataclasses.replace(e, rigid=rigid) if isinstance(e, ContactSpring) else e for e in m.elements
            ),
        )
    return m


def _is_rigid(model):
    asm = assemble(model)
    off = asm.ip[L.H_ELEM_OFF]
    return {
        asm.element_names[k]: int(asm.ip[off + L.ELEM_ISTRIDE * k]) == L.ET_RIGID
        for k in range(len(asm.element_names))
        if asm.element_names[k].startswith("b")
    }


def test_heavy_duty_drive_work_continuous_across_the_old_switch():
    """heavy-duty at 800 rpm: the drive work per revolution below the switch (compliant, b = 1.0e8)
    and above it (rigid, b = 1.2e8 and 3e9) agree to 0.5 % at ζ = 0.3 (measured: 20.49 / 20.55 /
    20.55 J; before, the rigid side had plastic impacts whatever ζ)."""
    j1, jp = 0.0297, 1.8
    b_switch = RIGID_CONTACT_RATE**2 / (1 / j1 + 1 / jp)
    assert 1.0e8 < b_switch < 1.2e8
    works = {}
    for b in (1.0e8, 1.2e8, 3e9):
        m = _heavy(b, 0.3)
        assert all(_is_rigid(m).values()) == (b > b_switch)
        loop = running_loop(m)
        assert loop.steady_kind == "periodic"
        works[b] = loop.drive_work
    ref = works[1.0e8]
    for w in works.values():
        assert w == pytest.approx(ref, rel=5e-3)


def test_zeta_acts_in_the_stiff_regime():
    """Rigid contacts (b = 3e9): ζ = 0.05 (e = 0.86) and ζ = 0.9 (e = 0.16) give other drive work,
    impact counts and impact losses (measured 20.72 J / 388 impacts vs 20.53 J / 40 impacts)."""
    lo = running_loop(_heavy(3e9, 0.05))
    hi = running_loop(_heavy(3e9, 0.9))
    assert abs(lo.drive_work - hi.drive_work) > 3e-3 * hi.drive_work
    assert lo.energy.impacts > 3 * hi.energy.impacts
    assert lo.energy.impact_loss != pytest.approx(hi.energy.impact_loss, rel=0.05)


def test_rigid_limit_matches_the_compliant_contact_at_the_presets_stiffness():
    """b = 3e9 N·m/rad (000 Table 1), ζ = 0.05: rigid contacts with restitution vs the same contacts
    integrated compliant (50–70 kHz contact mode): drive work within 0.5 % (measured 20.72 / 20.72 J)."""
    rigid = running_loop(_heavy(3e9, 0.05))
    compliant = running_loop(_heavy(3e9, 0.05, rigid=False))
    assert compliant.energy.impacts == 0 and rigid.energy.impacts > 0
    assert rigid.drive_work == pytest.approx(compliant.drive_work, rel=5e-3)
