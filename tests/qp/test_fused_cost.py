"""The default task set's cost in one compiled call (anchorwbc.qp.fused_cost): the same
R, target, g and diagonal as the tasks' own assembly, bit for bit, and the generic path
wherever the fused one does not apply."""

from __future__ import annotations

import copy
import pickle
from dataclasses import replace

import numpy as np
import pytest

from anchorwbc import kernels
from anchorwbc.kernels import cost as cost_kernels
from anchorwbc.qp.context import QPContext, SwingTarget
from anchorwbc.qp.fused_cost import FusedCost
from anchorwbc.qp.tasks import PostureTask

pytestmark = pytest.mark.skipif(not (kernels.ENABLED and cost_kernels.AVAILABLE),
                                reason="numba kernels off or NumPy's BLAS not found")


def _controller(name: str):
    from anchorwbc.config import walk_tree
    from anchorwbc.scenarios.walk import build_walk

    return build_walk(walk_tree(controller=name))[1]


def _costs(ctrl, q, v, ref, fused: bool) -> tuple[np.ndarray, ...]:
    """(g, R, D) of the step's QP by the fused path (``fused``) or the tasks."""
    ctrl.model.update(q, v)
    targets, interface = ctrl.prepare(ref)
    qp = ctrl.qp_for(ref.stance)
    ctx = QPContext(ctrl.model, qp.layout, ref, targets, interface)
    plan, p = qp.fused, qp.problem
    if not fused:
        qp.fused = None
    try:
        qp._assemble_cost(ctx, p)
    finally:
        qp.fused = plan
    return p.g.copy(), p.h_rows.copy(), p.h_diag.copy()


@pytest.mark.parametrize("name", ["proposed", "standard", "passive"])
def test_fused_cost_equals_the_tasks_bit_for_bit(recorded, name):
    """On the recorded walk (double support, a lift-off, single support with a swing
    target) the fused path applies at every step and writes the tasks' arrays exactly."""
    ctrl = _controller(name)
    q, v, t, *_ = recorded[0]
    ctrl.reset(q, v, t)
    stances = set()
    for q, v, _t, ref, _x2 in recorded:
        qp = ctrl.qp_for(ref.stance)
        assert qp.fused is not None
        ctrl.model.update(q, v)
        targets, interface = ctrl.prepare(ref)
        assert qp.fused.terms(QPContext(ctrl.model, qp.layout, ref, targets, interface))
        fused, tasks = _costs(ctrl, q, v, ref, True), _costs(ctrl, q, v, ref, False)
        for a, b in zip(fused, tasks, strict=True):
            assert np.array_equal(a, b)
        stances.add(ref.stance)
    assert len(stances) == 2  # both feet, then one foot with the other swinging


def _single_support(recorded):
    return next(s for s in recorded if len(s[3].stance) == 1)


def test_two_swing_feet_take_the_tasks_path(recorded):
    ctrl = _controller("standard")
    q, v, t, ref, _ = _single_support(recorded)
    ctrl.reset(q, v, t)
    (side, target), = ref.swing.items()
    other = "left" if side == "right" else "right"
    flight = replace(ref, stance=(), swing={side: target, other: target})
    ctrl.model.update(q, v)
    qp = ctrl.qp_for(())
    targets, interface = ctrl.prepare(flight)
    assert qp.fused.terms(QPContext(ctrl.model, qp.layout, flight, targets, interface)) is None
    g, rows, _ = _costs(ctrl, q, v, flight, True)
    assert rows.shape[0] == 3 + 12  # torso, then both feet's 6 rows
    assert np.all(np.isfinite(g))


def test_a_non_c_rotation_takes_the_tasks_path(recorded):
    ctrl = _controller("proposed")
    q, v, t, ref, _ = _single_support(recorded)
    ctrl.reset(q, v, t)
    (side, target), = ref.swing.items()
    f_order = np.asfortranarray(target.rot)
    assert not f_order.flags.c_contiguous
    odd = replace(ref, swing={side: SwingTarget(target.pos, target.vel, target.acc, f_order,
                                                target.ang_vel, target.ang_acc)})
    ctrl.model.update(q, v)
    qp = ctrl.qp_for(odd.stance)
    targets, interface = ctrl.prepare(odd)
    assert qp.fused.terms(QPContext(ctrl.model, qp.layout, odd, targets, interface)) is None
    # the tasks' NumPy form of the swing term gives the kernel's bits on the same values
    for a, b in zip(_costs(ctrl, q, v, odd, True), _costs(ctrl, q, v, ref, True), strict=True):
        assert np.allclose(a, b, rtol=1e-12, atol=1e-12)


def test_a_changed_weight_or_gain_is_read_at_the_next_step(recorded):
    """Weights fix the term structure (re-planned when they change); gains are read every
    step: both agree with the tasks after a change."""
    ctrl = _controller("standard")
    q, v, t, ref, _ = _single_support(recorded)
    ctrl.reset(q, v, t)
    before = _costs(ctrl, q, v, ref, True)
    weights = ctrl.config.weights
    weights.posture.weight, weights.swing.kp = 0.0, 123.0
    weights.torso.weight *= 3.0
    after, tasks = _costs(ctrl, q, v, ref, True), _costs(ctrl, q, v, ref, False)
    for a, b in zip(after, tasks, strict=True):
        assert np.array_equal(a, b)
    assert not np.array_equal(before[0], after[0])
    assert not np.array_equal(before[2], after[2])  # no posture term on the diagonal


def test_other_task_sets_and_kernels_off_are_not_fused(monkeypatch):
    ctrl = _controller("standard")
    qp = ctrl.qp_for(("left", "right"))
    assert FusedCost.for_tasks(qp.tasks, qp.layout) is not None

    class MyPosture(PostureTask):  # a subclass may redefine its residual
        pass

    tasks = [MyPosture() if isinstance(t, PostureTask) else t for t in qp.tasks]
    assert FusedCost.for_tasks(tasks, qp.layout) is None
    assert FusedCost.for_tasks([*qp.tasks, PostureTask()], qp.layout) is None  # two postures
    monkeypatch.setattr(kernels, "ENABLED", False)
    assert FusedCost.for_tasks(qp.tasks, qp.layout) is None


@pytest.mark.parametrize("clone", [copy.deepcopy, lambda c: pickle.loads(pickle.dumps(c))])
def test_a_copy_drops_the_cached_views(recorded, clone):
    """The fused path's cached arguments are views of one model's buffers: a copy of it
    starts without them and builds its own from the model it is given."""
    ctrl = _controller("standard")
    q, v, t, ref, _ = _single_support(recorded)
    ctrl.reset(q, v, t)
    _costs(ctrl, q, v, ref, True)
    qp = ctrl.qp_for(ref.stance)
    assert qp.fused._fixed_args
    twin = clone(qp.fused)
    assert not twin._fixed_args and not twin._plans
    other = _controller("standard")
    q2, v2, _, ref2, _ = recorded[-1]
    other.reset(q2, v2)
    other.qp_for(ref2.stance).fused = twin if ref2.stance == ref.stance else None
    for a, b in zip(_costs(other, q2, v2, ref2, True), _costs(other, q2, v2, ref2, False),
                    strict=True):
        assert np.array_equal(a, b)
