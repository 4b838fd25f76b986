"""Re-packing a rig's motion on an assembled model (sweeps change only the driven side's frequency)."""

import math

import numpy as np

from dmflab.analyses.rig import rig_sides, torsion_rig
from dmflab.models import build_preset, get_preset
from dmflab.solvers.assembly import assemble, with_motions

DEG = math.pi / 180


def _rig(model, **kw):
    driven, held = rig_sides(model, None, None)
    return torsion_rig(model, driven=driven, held=held, speed=0.0, **kw)


def test_with_motions_equals_a_full_assembly():
    for name in ("equivalent-fractional", "arc-spring-5-mass", "heavy-duty-sliding-shoe"):
        model = build_preset(name)
        asm0 = assemble(_rig(model, amplitude=3 * DEG, frequency=2.0, pretwist=0.1))
        rig = _rig(model, amplitude=5 * DEG, frequency=7.0, pretwist=0.2)
        quick, full = with_motions(asm0, rig), assemble(rig)
        assert np.array_equal(quick.fp, full.fp) and np.array_equal(quick.ip, full.ip), name
        assert quick.model == full.model
        assert not np.array_equal(quick.fp, asm0.fp)  # the record did change (asm0 is untouched)


def test_with_motions_reassembles_when_more_than_the_motions_differs():
    model = build_preset("equivalent-fractional")
    asm0 = assemble(_rig(model, amplitude=3 * DEG, frequency=2.0))
    stiffer = build_preset("equivalent-fractional", {"k_e": 2 * get_preset("equivalent-fractional").defaults()["k_e"]})
    # another element parameter, and a motion without its harmonic component (amplitude 0)
    for rig in (_rig(stiffer, amplitude=3 * DEG, frequency=4.0), _rig(model, amplitude=0.0, frequency=4.0)):
        quick, full = with_motions(asm0, rig), assemble(rig)
        assert np.array_equal(quick.fp, full.fp) and np.array_equal(quick.ip, full.ip)
        assert quick.model == rig
