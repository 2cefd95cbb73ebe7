"""Independent reference of the QP task and constraint tests (tests/qp/).

:class:`Truth` (fixture ``truth`` in conftest.py) is the reference for the expectations:
MuJoCo's own kinematics and dynamics of the world's robot model (a separate
``MjModel``/``MjData``, constraints disabled), read through ``mj_jacSite``/``mj_jacBody``/
``mj_jacSubtreeCom``, ``mj_applyFT``, ``mj_forward`` and central differences along a
trajectory -- never through the nominal model's stacked buffers or the task/constraint
under test.  :func:`make_context` builds a real :class:`~anchorwbc.qp.context.QPContext`
the way the controllers do (fixture ``make_ctx``).

A plain module, not a conftest.py: a conftest in a sub-directory would shadow the module
name ``conftest`` that tests import ``random_state`` from.
"""

from __future__ import annotations

import mujoco
import numpy as np

from anchorwbc.controllers.base import ControlReference
from anchorwbc.model import NominalModel
from anchorwbc.qp.context import QPContext, StepTargets, SwingTarget
from anchorwbc.qp.layout import VariableLayout
from anchorwbc.robots.mjcf import build_model

SIDES = ("left", "right")
FD_STEP = 1e-6  # s, central differences along a trajectory


class Truth:
    """MuJoCo's own frame data and dynamics of the robot at a state (q, v)."""

    def __init__(self, desc) -> None:
        self.desc = desc
        self.m = m = build_model(desc, world=True)
        m.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONSTRAINT)  # no ground, limits
        self.d = mujoco.MjData(m)
        self.nq, self.nv, self.nu = m.nq, m.nv, m.nu
        self.mass = float(np.sum(m.body_mass))
        self.gravity = m.opt.gravity.copy()  # (0, 0, -g)
        self.root = m.body(desc.root).id
        self.torso = m.body(desc.torso).id
        self.site = {s: m.site(f"{s}_sole").id for s in SIDES}
        self.site_body = {s: int(m.site_bodyid[self.site[s]]) for s in SIDES}
        self.effort = np.array([m.actuator_forcerange[m.actuator(j.name).id, 1]
                                if _has_actuator(m, j.name) else np.nan
                                for j in desc.joints])
        self.q_nominal = np.zeros(self.nq)
        self.q_nominal[2] = 1.0
        self.q_nominal[3] = 1.0
        for name, value in desc.nominal_joint_positions.items():
            self.q_nominal[m.joint(name).qposadr[0]] = value

    # -- state ----------------------------------------------------------------------------
    def set(self, q: np.ndarray, v: np.ndarray) -> None:
        self.d.qpos[:] = q
        self.d.qvel[:] = v
        self.d.qacc[:] = 0.0
        self.d.qfrc_applied[:] = 0.0
        self.d.ctrl[:] = 0.0
        mujoco.mj_forward(self.m, self.d)
        mujoco.mj_subtreeVel(self.m, self.d)

    # -- frames (at the state of the last set) ----------------------------------------------
    def site_pose(self, side: str) -> tuple[np.ndarray, np.ndarray]:
        s = self.site[side]
        return self.d.site_xpos[s].copy(), self.d.site_xmat[s].reshape(3, 3).copy()

    def site_jac(self, side: str) -> np.ndarray:
        jp, jr = np.zeros((3, self.nv)), np.zeros((3, self.nv))
        mujoco.mj_jacSite(self.m, self.d, jp, jr, self.site[side])
        return np.vstack([jp, jr])

    def torso_rot(self) -> np.ndarray:
        return self.d.xmat[self.torso].reshape(3, 3).copy()

    def torso_jac(self) -> np.ndarray:
        jp, jr = np.zeros((3, self.nv)), np.zeros((3, self.nv))
        mujoco.mj_jacBody(self.m, self.d, jp, jr, self.torso)
        return np.vstack([jp, jr])

    def com(self) -> np.ndarray:
        return self.d.subtree_com[self.root].copy()

    def com_jac(self) -> np.ndarray:
        jp = np.zeros((3, self.nv))
        mujoco.mj_jacSubtreeCom(self.m, self.d, jp, self.root)
        return jp

    def angular_momentum(self) -> np.ndarray:
        """Centroidal angular momentum [kg m²/s], world frame (MuJoCo's subtree_angmom)."""
        return self.d.subtree_angmom[self.root].copy()

    def corner_points(self, side: str) -> np.ndarray:
        """(4, 3) world positions of the sole's contact corners (description's corners in
        MuJoCo's sole-site frame)."""
        pos, rot = self.site_pose(side)
        return pos + np.asarray(self.desc.feet[side].corners, dtype=float) @ rot.T

    def corner_jacs(self, side: str) -> np.ndarray:
        """(4, 3, nv) point Jacobians of the corners (mj_jac at the corner points)."""
        out = np.zeros((4, 3, self.nv))
        for j, p in enumerate(self.corner_points(side)):
            mujoco.mj_jac(self.m, self.d, out[j], None, p, self.site_body[side])
        return out

    # -- dynamics ---------------------------------------------------------------------------
    def mass_matrix(self) -> np.ndarray:
        out = np.zeros((self.nv, self.nv))
        mujoco.mj_fullM(self.m, self.d, out)
        return out

    def passive(self) -> np.ndarray:
        """h + D v: MuJoCo's qfrc_bias minus its passive (viscous) force."""
        return self.d.qfrc_bias - self.d.qfrc_passive

    def contact_generalized(self, stance, forces: np.ndarray) -> np.ndarray:
        """Σ J_cᵀ f [N, N m] of corner forces (one (4, 3) block per stance foot, in order),
        by mj_applyFT at the corner points."""
        out = np.zeros(self.nv)
        forces = np.asarray(forces, dtype=float).reshape(len(stance), 4, 3)
        for side, fs in zip(stance, forces, strict=True):
            for p, f in zip(self.corner_points(side), fs, strict=True):
                mujoco.mj_applyFT(self.m, self.d, f, np.zeros(3), p, self.site_body[side], out)
        return out

    def forward(self, q, v, tau, stance=(), forces=None) -> np.ndarray:
        """MuJoCo's forward dynamics: v̇ with joint torques τ and corner forces f applied."""
        self.set(q, v)
        applied = np.zeros(self.nv)
        applied[6:] = tau
        if stance:
            applied += self.contact_generalized(stance, forces)
        self.d.qfrc_applied[:] = applied
        mujoco.mj_forward(self.m, self.d)
        qacc = self.d.qacc.copy()
        self.set(q, v)
        return qacc

    def rate(self, fn, q, v, qacc=None, h: float = FD_STEP) -> np.ndarray:
        """d/dt fn() along q̇ = v, v̇ = qacc (default 0) by central differences."""
        qacc = np.zeros(self.nv) if qacc is None else qacc
        vals = []
        for sgn in (1.0, -1.0):
            qs = np.array(q, dtype=float)
            mujoco.mj_integratePos(self.m, qs, sgn * np.asarray(v) + 0.5 * h * qacc, h)
            self.set(qs, np.asarray(v) + sgn * h * qacc)
            vals.append(np.asarray(fn(), dtype=float).copy())
        self.set(q, v)
        return (vals[0] - vals[1]) / (2.0 * h)

    def jdot_v(self, jac_fn, q, v) -> np.ndarray:
        """J̇ v of a Jacobian function (d/dt (J v) at v̇ = 0)."""
        return self.rate(lambda: jac_fn() @ np.asarray(v), q, v)


def _has_actuator(m, name: str) -> bool:
    try:
        m.actuator(name)
    except KeyError:
        return False
    return True


def perturbed_state(truth: Truth, seed: int, q_scale: float = 0.05, v_scale: float = 0.3):
    """A seeded state near the nominal posture: base displaced and tilted, joints moved,
    every velocity non-zero."""
    rng = np.random.default_rng(seed)
    q = truth.q_nominal.copy()
    q[0:3] += rng.normal(0.0, 0.02, 3)
    quat = np.array([1.0, 0.0, 0.0, 0.0]) + rng.normal(0.0, 0.05, 4)
    q[3:7] = quat / np.linalg.norm(quat)
    q[7:] += rng.normal(0.0, q_scale, truth.nu)
    v = rng.normal(0.0, v_scale, truth.nv)
    return q, v


StepInput = tuple[ControlReference, StepTargets]


def reference(stance: tuple[str, ...], *, u2_des: np.ndarray | None = None,
              com_acc_des: np.ndarray | None = None,
              swing: dict[str, SwingTarget] | None = None, load: dict[str, float] | None = None,
              torso_rot: np.ndarray | None = None) -> StepInput:
    """A planner reference (LIP state at rest at the origin: the tasks under test do not
    read it) with ``stance``, ``swing``, ``load``, ``torso_rot``, and the controller's
    targets ``u2_des`` / ``com_acc_des``."""
    ref = ControlReference(p_lip=np.zeros(3), v_lip=np.zeros(3), a_lip=np.zeros(3),
                           stance=stance, swing=swing or {}, load=load or {},
                           torso_rot=np.eye(3) if torso_rot is None else torso_rot)
    return ref, StepTargets(u2_des=u2_des, com_acc_des=com_acc_des)


def make_context(nominal: NominalModel, q, v, step: StepInput,
                 **layout_options) -> QPContext:
    """A QPContext of ``nominal`` updated at (q, v), with its layout for the reference's
    stance (``step`` from :func:`reference`)."""
    ref, targets = step
    nominal.update(q, v)
    layout = VariableLayout(nominal.nv, nominal.nu, ref.stance, **layout_options)
    return QPContext(nominal, layout, ref, targets)


def rotvec_matrix(theta: np.ndarray) -> np.ndarray:
    """Exp(θ): rotation by the world-frame rotation vector θ [rad] (Rodrigues)."""
    angle = float(np.linalg.norm(theta))
    if angle == 0.0:
        return np.eye(3)
    k = np.asarray(theta) / angle
    kx = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + np.sin(angle) * kx + (1.0 - np.cos(angle)) * kx @ kx


def rotvec_of(r: np.ndarray) -> np.ndarray:
    """Log(R) as a rotation vector [rad] (angle < π)."""
    angle = np.arccos(np.clip((np.trace(r) - 1.0) / 2.0, -1.0, 1.0))
    if angle < 1e-12:
        return np.zeros(3)
    w = np.array([r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1]])
    return angle / (2.0 * np.sin(angle)) * w


def term_value(term, x: np.ndarray, weight: float = 1.0) -> float:
    """w ‖A x[cols] − b‖² of a task term (A None: identity; b None: 0)."""
    cols, a, b = term
    y = x[cols] if a is None else a @ x[cols]
    r = y if b is None else y - b
    return float(weight * r @ r)
