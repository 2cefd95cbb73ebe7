"""Shared fixtures: one robot description and nominal model per test session."""

from __future__ import annotations

import anchorwbc  # noqa: F401 - first: sets single-threaded BLAS before numpy loads
import numpy as np
import pytest

from anchorwbc.model import NominalModel
from anchorwbc.robots.description import valkyrie


@pytest.fixture(scope="session")
def desc():
    return valkyrie()


@pytest.fixture()
def model(desc):
    return NominalModel(desc)


def random_state(model: NominalModel, rng: np.random.Generator, scale: float = 0.3):
    """A random configuration near the nominal posture and a random velocity."""
    q = model.q_nominal.copy()
    q[0:3] += rng.normal(0.0, 0.1, 3)
    quat = np.array([1.0, 0.0, 0.0, 0.0]) + rng.normal(0.0, 0.2, 4)
    q[3:7] = quat / np.linalg.norm(quat)
    q[7:] += rng.normal(0.0, scale, model.nu)
    v = rng.normal(0.0, 1.0, model.nv)
    return q, v


# -- QP task and constraint tests (tests/qp/): an independent MuJoCo reference ---------------
@pytest.fixture(scope="session")
def truth(desc):
    """MuJoCo's own frame data and dynamics of the robot (:mod:`mujoco_truth`)."""
    from mujoco_truth import Truth

    return Truth(desc)


@pytest.fixture(scope="session")
def nominal(desc):
    """One nominal model for the QP tests (each test updates it at its own state)."""
    return NominalModel(desc)


@pytest.fixture()
def make_ctx(nominal):
    """``make_ctx(q, v, refs, extras=None, **layout_options)``: a real QPContext at (q, v)."""
    from mujoco_truth import make_context

    return lambda q, v, refs, extras=None, **options: make_context(nominal, q, v, refs, extras,
                                                                   **options)
