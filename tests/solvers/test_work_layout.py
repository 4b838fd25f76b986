"""The work array's named regions (solvers/layout.py) tile it, and the kernel writes where they say.

For every preset: the regions follow each other without gap or overlap from 0 to work_size; after
an rhs evaluation the node-angle, node-speed and node-acceleration regions hold the state's angles
and speeds and the derivative's accelerations of the free nodes; apply_locks writes the lock region
and nothing else; the two flags are the last two floats.
"""

from __future__ import annotations

import numpy as np
import pytest

from dmflab.models import PRESETS, build_preset
from dmflab.solvers import layout as L
from dmflab.solvers.assembly import assemble
from dmflab.solvers.kernel import apply_locks, clear_locks, rhs


@pytest.fixture(scope="module", params=list(PRESETS))
def asm(request):
    return assemble(build_preset(request.param))


def test_regions_tile_the_work_array(asm):
    nn, ne = int(asm.ip[L.H_NNODE]), int(asm.ip[L.H_NELEM])
    regions = L.work_regions(nn, ne)
    pos = 0
    for name, off, length in regions:
        assert off == pos, f"{name} starts at {off}, the previous region ends at {pos}"
        assert length >= 0
        pos += length
    assert pos == L.work_size(nn, ne) == asm.work().size
    assert L.violation_offset(nn, ne) == pos - 2 and L.freeze_offset(nn, ne) == pos - 1


def test_kernel_writes_the_node_regions(asm):
    nn, ne, nf = int(asm.ip[L.H_NNODE]), int(asm.ip[L.H_NELEM]), int(asm.ip[L.H_NFREE])
    rng = np.random.default_rng(3)
    y = asm.y0 + rng.standard_normal(asm.n_state) * asm.state_scale
    work = asm.work()
    dy = np.zeros(asm.n_state)
    rhs(0.01, y, asm.ip, asm.fp, work, dy)
    node_i = asm.ip[L.H_NODE_OFF]
    for i in range(nn):
        fi = asm.ip[node_i + L.NODE_ISTRIDE * i]
        if fi < 0:
            continue
        assert work[L.node_angle_offset(nn, ne) + i] == y[fi]
        assert work[L.node_speed_offset(nn, ne) + i] == y[nf + fi]
        assert work[L.node_acc_offset(nn, ne) + i] == dy[nf + fi]


def test_locks_write_only_the_lock_region(asm):
    nn, ne = int(asm.ip[L.H_NNODE]), int(asm.ip[L.H_NELEM])
    work = asm.work()
    rhs(0.0, asm.y0, asm.ip, asm.fp, work, np.zeros(asm.n_state))
    before = work.copy()
    modes = np.arange(1, ne + 1, dtype=float)
    apply_locks(asm.ip, work, modes)
    o = L.lock_offset(nn, ne)
    np.testing.assert_array_equal(work[o : o + ne], modes)
    changed = np.nonzero(work != before)[0]
    assert np.all((changed >= o) & (changed < o + ne))
    clear_locks(asm.ip, work)
    assert not np.any(work[o : o + ne])
