"""The default constraint blocks' per-step entries in one compiled call
(anchorwbc.qp.fused_rows): the same rows, limits, bounds and torque map as the blocks' own
fill, bit for bit, and the blocks' fill wherever the fused one does not apply."""

from __future__ import annotations

import copy
import pickle

import numpy as np
import pytest

from anchorwbc import kernels
from anchorwbc.kernels import blas
from anchorwbc.qp.constraints import ContactConstraint, FrictionConstraint
from anchorwbc.qp.context import QPContext
from anchorwbc.qp.fused_rows import FusedRows

pytestmark = pytest.mark.skipif(not (kernels.ENABLED and blas.AVAILABLE),
                                reason="numba kernels off or NumPy's BLAS not found")


def _controller(name: str, **overrides):
    from anchorwbc.config import Layer, resolve_command
    from anchorwbc.scenarios.walk import build_walk

    layers = [Layer("test", {"controllers": {name: overrides}})] if overrides else []
    return build_walk(resolve_command("walk", [name], layers))[1]


def _assembled(ctrl, q, v, ref, fused: bool) -> tuple[np.ndarray, ...]:
    """(C, cl, cu, lb, ub, τ of a fixed x) of the step's QP, by the fused call or the
    blocks (the QP's first fill, which always uses the blocks, is done before)."""
    ctrl.model.update(q, v)
    targets, interface = ctrl.prepare(ref)
    qp = ctrl.qp_for(ref.stance)
    ctx = QPContext(ctrl.model, qp.layout, ref, targets, interface)
    if qp._first:
        qp.assemble(QPContext(ctrl.model, qp.layout, ref, targets, interface))
    plan = qp.fused_rows
    if not fused:
        qp.fused_rows = None
    try:
        p = qp.assemble(ctx)
    finally:
        qp.fused_rows = plan
    x = np.linspace(-1.0, 1.0, p.n)
    return p.C.copy(), p.cl.copy(), p.cu.copy(), p.lb.copy(), p.ub.copy(), ctx.torques(x)


@pytest.mark.parametrize("name", ["proposed", "standard", "passive"])
def test_fused_rows_equal_the_blocks_bit_for_bit(recorded, name):
    """On the recorded walk (double support, lift-off with the load ramp, single support)
    the fused call applies at every step and writes exactly the blocks' entries."""
    ctrl = _controller(name)
    q, v, t, *_ = recorded[0]
    ctrl.reset(q, v, t)
    loads = set()
    for q, v, _t, ref, _x2 in recorded:
        ctrl.model.update(q, v)
        targets, interface = ctrl.prepare(ref)
        qp = ctrl.qp_for(ref.stance)
        assert qp.fused_rows is not None
        if not qp._first:
            ctx = QPContext(ctrl.model, qp.layout, ref, targets, interface)
            assert qp.fused_rows.fill(ctx, qp.problem)
        for a, b in zip(_assembled(ctrl, q, v, ref, True), _assembled(ctrl, q, v, ref, False),
                        strict=True):
            assert np.array_equal(a, b)
        loads.update(round(x, 3) for x in ref.load.values())
    assert len(loads) > 2  # the contact blending ramps, not only 0 and 1


def test_changed_block_parameters_are_read_at_the_next_step(recorded):
    ctrl = _controller("standard")
    q, v, t, ref, _ = next(s for s in recorded if 0.0 < min(s[3].load.values(), default=1) < 1)
    ctrl.reset(q, v, t)
    before = _assembled(ctrl, q, v, ref, True)
    qp = ctrl.qp_for(ref.stance)
    for block in qp.bounds:
        if isinstance(block, FrictionConstraint):
            block.fz_min, block.fz_max, block.foot_force_factor = 5.0, 900.0, 0.4
        else:
            block.scale = 0.8
    after = _assembled(ctrl, q, v, ref, True)
    for a, b in zip(after, _assembled(ctrl, q, v, ref, False), strict=True):
        assert np.array_equal(a, b)
    assert not np.array_equal(before[1], after[1])  # torque limits scaled
    assert not np.array_equal(before[3], after[3])  # f_z bounds


def test_other_blocks_and_formulations_are_not_fused(monkeypatch):
    ctrl = _controller("standard")
    qp = ctrl.qp_for(("left", "right"))
    assert FusedRows.for_blocks(qp._blocks, qp.bounds, qp.layout) is not None

    class MyContacts(ContactConstraint):  # a subclass may redefine its fill
        pass

    blocks = [(MyContacts() if isinstance(c, ContactConstraint) else c, r)
              for c, r in qp._blocks]
    assert FusedRows.for_blocks(blocks, qp.bounds, qp.layout) is None
    assert FusedRows.for_blocks(qp._blocks, qp.bounds[:1], qp.layout) is None
    with_tau = _controller("standard", eliminate_tau=False).qp_for(("left", "right"))
    assert with_tau.fused_rows is None
    full = _controller("proposed", formulation="full").qp_for(("left", "right"))
    assert full.fused_rows is None
    passive = _controller("passive").qp_for(("left", "right"))
    assert passive.fused_rows is not None  # the reduced passivity row and its slack
    assert FusedRows.for_blocks(passive._blocks, qp.bounds, passive.layout) is None
    monkeypatch.setattr(kernels, "ENABLED", False)
    assert FusedRows.for_blocks(qp._blocks, qp.bounds, qp.layout) is None


@pytest.mark.parametrize("clone", [copy.deepcopy, lambda c: pickle.loads(pickle.dumps(c))])
def test_a_copy_drops_the_cached_views(recorded, clone):
    ctrl = _controller("proposed")
    q, v, t, ref, _ = recorded[-1]
    ctrl.reset(q, v, t)
    _assembled(ctrl, q, v, ref, True)
    qp = ctrl.qp_for(ref.stance)
    assert qp.fused_rows._fixed is not None
    twin = clone(qp.fused_rows)
    assert twin._fixed is None
    qp.fused_rows = twin
    for a, b in zip(_assembled(ctrl, q, v, ref, True), _assembled(ctrl, q, v, ref, False),
                    strict=True):
        assert np.array_equal(a, b)
