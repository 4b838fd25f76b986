"""A body pressed onto a rigid stop by a constant torque: the Zeno bounce sequence in closed form.

Under a constant pressing acceleration a = T/J a body that hits the stop at v rebounds at e·v,
flies 2·e·v/a and hits again at e·v. From a drop through h0 (impact speed v0 = sqrt(2·a·h0) at
t1 = sqrt(2·h0/a)) the impacts accumulate at

    t_rest = t1 + Σ_k 2·eᵏ·v0/a = t1·(1 + e)/(1 − e),

after which the body rests on the stop; the impacts dissipate the whole drop, T·h0 (the torque's
work over each up-and-down flight is zero). kernel.apply_impacts ends the sequence with the plastic
impact once the rest of it would be over within the contact's settle time τ (its Zeno limit), so
the last impact falls within τ before t_rest and the loss is exact.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from dmflab.models.elements import GROUND, ContactSpring
from dmflab.models.excitations import ConstantTorque
from dmflab.models.network import Inertia, Model
from dmflab.solvers import layout as L
from dmflab.solvers.assembly import assemble, contact_restitution
from dmflab.solvers.simulate import integrate

J, T, H0, ZETA, B = 0.03, 3.0, 0.005, 0.05, 1e10  # [kg·m², N·m, rad, -, N·m/rad]
# capture band ε [rad] (the default): for both τ below the lowest bounce speed ε/τ and the compliant
# lift-off speed T/sqrt(b·J) = 1.7e-4 rad/s lie below the Zeno limit's speed, so the Zeno limit ends
# the sequence
EPS = 1e-6
E = contact_restitution(ZETA)
A = T / J
V0 = math.sqrt(2 * A * H0)
T_REST = math.sqrt(2 * H0 / A) * (1 + E) / (1 - E)  # 0.1316 s


def _pressed(tau):
    c = 2 * ZETA * math.sqrt(B * J)
    m = Model(
        name="pressed",
        inertias=(Inertia(name="m", inertia=J),),
        elements=(
            ContactSpring(
                name="stop", a="m", b=GROUND, stiffness=B, damping=c, rigid=True, settle_time=tau, capture=EPS
            ),
        ),
        torques=(ConstantTorque(node="m", torque=T),),
    )
    asm = assemble(m)
    assert asm.ip[asm.ip[L.H_ELEM_OFF]] == L.ET_RIGID
    t_out = np.linspace(0.0, 0.2, 201)
    y_out, y_end, st, _ = integrate(asm, np.array([-H0, 0.0]), 0.0, 0.2, t_out, rtol=1e-8, event_log=1000)
    return y_end, st


def _n_zeno(tau):
    """Impacts until the rebound's remaining sequence 2·e·v/(a·(1 − e)) is shorter than τ."""
    v_end = tau * A * (1 - E) / (2 * E)
    assert v_end > max(EPS / tau, T * math.sqrt((1 / J) / B))
    k_last = math.ceil(math.log(v_end / V0) / math.log(E))  # first k with V0·eᵏ < v_end: plastic
    return k_last + 1


@pytest.fixture(scope="module")
def runs():
    return {tau: _pressed(tau) for tau in (1e-3, 5e-4)}


def test_last_impact_within_tau_before_the_accumulation_point(runs):
    for tau, (y_end, st) in runs.items():
        t_last = max(t for t, _, _ in st.event_log)
        assert T_REST - tau <= t_last <= T_REST + 1e-9
        assert st.impacts == _n_zeno(tau)
        assert y_end[0] == pytest.approx(0.0, abs=2 * EPS)  # resting on the stop
        assert abs(y_end[1]) < 1e-6
    # a shorter τ resolves more of the sequence and ends closer to the accumulation point
    assert runs[5e-4][1].impacts > runs[1e-3][1].impacts


def test_sequence_dissipates_the_drop(runs):
    """Σ of the resolved impacts' ½·J·(1 − e²)·v² plus the closing plastic impact = T·(h0 − ε): the
    impacts happen at the edge of the capture band ε (the stabilisation settles the last ε)."""
    for _, st in runs.values():
        assert st.impact_loss == pytest.approx(T * (H0 - EPS), rel=1e-7)
