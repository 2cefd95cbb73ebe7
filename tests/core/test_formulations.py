"""The optimised QP (τ eliminated, 3-row (18), verified active-set warm start) against the
straightforward one (the paper's full (18) with τ and τ0, cold solves), on recorded states
of a walking run."""

from __future__ import annotations

import numpy as np
import pytest

from anchorwbc.controllers import ProposedConfig, StandardConfig, make_controller
from anchorwbc.model import NominalModel


def _torques(controller, states, x2_fixed=True):
    taus = []
    for q, v, t, ref, x2 in states:
        if x2_fixed and hasattr(controller, "com_model"):
            controller.com_model.x2 = x2.copy()
        out = controller.step(q, v, t, ref)
        assert out.ok and not out.fallback, out.status
        taus.append(out.tau)
    return np.array(taus)


def _fresh(robot, name, config):
    return make_controller(name, NominalModel(robot), config=config)


def _relative(a, b):
    return np.linalg.norm(a - b, axis=1) / np.linalg.norm(b, axis=1)


def test_optimised_equals_paper_formulation(robot, recorded):
    fast = _fresh(robot, "proposed", ProposedConfig())
    paper = _fresh(robot, "proposed", ProposedConfig(formulation="full", warm_start=False))
    for c in (fast, paper):
        c.reset(recorded[0][0], recorded[0][1])
    a, b = _torques(fast, recorded), _torques(paper, recorded)
    assert np.max(_relative(a, b)) < 1e-6
    assert any(len(ref.stance) == 1 for _, _, _, ref, _ in recorded)


@pytest.mark.parametrize("name, config", [
    ("proposed", ProposedConfig), ("standard", StandardConfig)])
def test_warm_and_cold_solves_agree(robot, recorded, name, config):
    warm = _fresh(robot, name, config())
    cold = _fresh(robot, name, config(warm_start=False))
    for c in (warm, cold):
        c.reset(recorded[0][0], recorded[0][1])
    a, b = _torques(warm, recorded), _torques(cold, recorded)
    assert np.max(_relative(a, b)) < 1e-6
    s = warm.solver  # the warm path was taken, not only the cold fallback
    print(name, s.warm_hits, s.corrected, s.cold_solves)
    assert s.warm_hits + s.corrected >= len(recorded) // 2


def test_eliminated_tau_equals_explicit_tau(robot, recorded):
    for name, config in (("proposed", ProposedConfig), ("standard", StandardConfig)):
        a = _fresh(robot, name, config(eliminate_tau=True, warm_start=False))
        b = _fresh(robot, name, config(eliminate_tau=False, warm_start=False))
        for c in (a, b):
            c.reset(recorded[0][0], recorded[0][1])
        assert np.max(_relative(_torques(a, recorded), _torques(b, recorded))) < 1e-6
