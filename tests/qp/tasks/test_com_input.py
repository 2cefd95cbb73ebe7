"""Primary cost (15): w1 ‖u2 − u2_des‖², an identity term on the u2 block of x."""

from __future__ import annotations

import numpy as np
import pytest
from mujoco_truth import perturbed_state, reference, term_value

from anchorwbc.qp.tasks import ComInputTask

U2_DES = np.array([0.12, -0.05, 0.03])  # m/s


def test_identity_on_u2_with_target_u2_des(truth, make_ctx):
    q, v = perturbed_state(truth, seed=23)
    ctx = make_ctx(q, v, reference(stance=("left", "right"), u2_des=U2_DES),
                   with_tau=False)
    cols, a, b = ComInputTask(weight=3.0).residual(ctx)
    assert a is None
    assert cols == ctx.layout.u2 and cols.stop - cols.start == 3
    np.testing.assert_array_equal(b, U2_DES)
    # the term vanishes exactly at u2 = u2_des and grows as w1 ‖u2 − u2_des‖² elsewhere,
    # whatever the other variables are
    x = np.random.default_rng(24).normal(size=ctx.layout.n)
    x[ctx.layout.u2] = U2_DES
    assert term_value((cols, a, b), x) == 0.0
    dx = np.array([0.01, 0.02, -0.03])
    x[ctx.layout.u2] += dx
    assert term_value((cols, a, b), x, weight=3.0) == pytest.approx(3.0 * dx @ dx,
                                                                         rel=1e-9)


def test_inactive_without_u2_or_target(truth, make_ctx):
    q, v = perturbed_state(truth, seed=25)
    task = ComInputTask()
    assert task.residual(make_ctx(q, v, reference(stance=("left",)))) is None
    refs = reference(stance=("left",), u2_des=U2_DES)
    assert task.residual(make_ctx(q, v, refs, with_u2=False)) is None
