"""The controller's own nominal model of the robot: rigid-body quantities of eq. (5).

:class:`NominalModel` owns a separate ``MjModel``/``MjData`` (the ``world=False`` flavour of
:mod:`anchorwbc.robots.mjcf`: same bodies, no ground, no collisions) and never touches the
world's.  After :meth:`NominalModel.update` with a state (q, v) it holds, in MuJoCo's
convention (q: base position [m] and quaternion (w, x, y, z), joint angles; v: base linear
velocity in the world frame [m/s], base angular velocity in the base frame [rad/s], joint
rates [rad/s]):

* ``M`` — the (nv, nv) mass matrix M(q) of eq. (5), rotor armature included [kg, kg m, kg m^2],
* ``bias`` — C(q, v) v + τ_g [N, N m] (MuJoCo's ``qfrc_bias``),
* ``tau_g`` — τ_g = m g Jz^T, the gradient of the potential m g z_com [N, N m],
* ``damping`` — the joints' viscous friction D v [N m], a known passive force,
* ``com`` (= y1, eq. 6) [m] and ``J`` (3, nv) with d(com)/dt = J v,
* ``mass`` — the total mass m [kg],
* per foot: the sole frame's position [m], rotation, 6-D Jacobian (linear rows at the sole
  point, angular rows, both in world coordinates) and J̇ v [m/s^2, rad/s^2]; the four
  contact corners' point Jacobians J_c and J̇_c v (:meth:`NominalModel.corner_jacobians`,
  :meth:`NominalModel.corner_jdot_v`),
* the torso body's rotation, angular-velocity Jacobian and J̇ v,
* ``A_ang`` (3, nv) — the angular rows of the centroidal momentum matrix: the angular
  momentum about the CoM in world coordinates is ``A_ang @ v`` [kg m^2/s].

``A_ang`` follows from the base rows of M: ``M[0:3] v`` is the linear momentum p (world) and
``M[3:6] v`` the angular momentum about the base origin o in base coordinates, so
k_G = R M[3:6] v − (com − o) × p.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from anchorwbc.robots.description import SIDES, RobotDescription
from anchorwbc.robots.mjcf import build_model, joint_dof_indices, nominal_qpos

GRAVITY = 9.81


def skew(p: np.ndarray) -> np.ndarray:
    """Cross-product matrix: ``skew(a) @ b == np.cross(a, b)``."""
    return np.array([[0.0, -p[2], p[1]], [p[2], 0.0, -p[0]], [-p[1], p[0], 0.0]])


def _skews(points: np.ndarray) -> np.ndarray:
    """(k, 3, 3) cross-product matrices of points (k, 3)."""
    return skew_row(points).reshape(3, -1, 3).transpose(1, 0, 2)


def skew_row(points: np.ndarray) -> np.ndarray:
    """[skew(p_1) … skew(p_k)] as one (3, 3k) matrix for points (k, 3), vectorised."""
    k = points.shape[0]
    out = np.zeros((3, k, 3))
    x, y, z = points[:, 0], points[:, 1], points[:, 2]
    out[0, :, 1], out[0, :, 2] = -z, y
    out[1, :, 0], out[1, :, 2] = z, -x
    out[2, :, 0], out[2, :, 1] = -y, x
    return out.reshape(3, 3 * k)


@dataclass
class FrameTerms:
    """Kinematic terms of one frame, all in world coordinates (arrays updated in place)."""

    pos: np.ndarray  # (3,) m
    rot: np.ndarray  # (3, 3)
    jac: np.ndarray  # (6, nv): linear rows (at pos) then angular rows
    jdot_v: np.ndarray  # (6,) J̇ v
    vel: np.ndarray  # (6,) J v (linear, angular)

    @classmethod
    def empty(cls, nv: int) -> FrameTerms:
        return cls(np.zeros(3), np.eye(3), np.zeros((6, nv)), np.zeros(6), np.zeros(6))


class NominalModel:
    """Rigid-body quantities of the controller's nominal robot model (see module docstring)."""

    def __init__(self, desc: RobotDescription) -> None:
        self.desc = desc
        self.model = build_model(desc, world=False)
        self.model.opt.gravity[:] = (0.0, 0.0, -GRAVITY)
        self.data = mujoco.MjData(self.model)
        m = self.model
        self.nq, self.nv, self.nu = m.nq, m.nv, m.nu
        self.mass = float(np.sum(m.body_mass))
        self.root = m.body(desc.root).id
        self.torso_body = m.body(desc.torso).id
        self.sole_sites = {s: m.site(f"{s}_sole").id for s in SIDES}
        self.sole_bodies = {s: int(m.site_bodyid[self.sole_sites[s]]) for s in SIDES}
        self.joint_dofs = joint_dof_indices(m, desc)
        if not np.array_equal(self.joint_dofs, np.arange(6, self.nv)):
            raise ValueError("joint dofs are expected right after the 6 base dofs")
        self.damping_diag = m.dof_damping.copy()
        self.tau_max = desc.joint_array("effort")
        self.q_nominal = nominal_qpos(m, desc)
        # outputs (preallocated)
        nv = self.nv
        self.M = np.zeros((nv, nv))
        self.J = np.zeros((3, nv))
        self.A_ang = np.zeros((3, nv))
        self._jdot = np.zeros((6, nv))
        self.feet: dict[str, FrameTerms] = {s: FrameTerms.empty(nv) for s in SIDES}
        self.torso: FrameTerms = FrameTerms.empty(nv)
        self._frames = [(self.feet[s], self.sole_bodies[s], "site", self.sole_sites[s])
                        for s in SIDES] + [(self.torso, self.torso_body, "body", self.torso_body)]
        self.q = np.zeros(self.nq)
        self.v = np.zeros(nv)

    # -- update -------------------------------------------------------------------------
    def update(self, q: np.ndarray, v: np.ndarray) -> None:
        """Recompute every quantity at the state (q, v)."""
        m, d = self.model, self.data
        self.q[:] = q
        self.v[:] = v
        d.qpos[:] = q
        d.qvel[:] = v
        mujoco.mj_fwdPosition(m, d)
        mujoco.mj_fwdVelocity(m, d)
        mujoco.mj_fullM(m, d, self.M)
        mujoco.mj_jacSubtreeCom(m, d, self.J, self.root)
        for frame, body, kind, idx in self._frames:
            if kind == "site":
                self._frame_terms(frame, body, d.site_xpos[idx], d.site_xmat[idx])
            else:
                self._frame_terms(frame, body, d.xpos[idx], d.xmat[idx])
        rot = d.xmat[self.root].reshape(3, 3)
        r = self.com - d.xpos[self.root]
        self.A_ang[:] = rot @ self.M[3:6] - skew(r) @ self.M[0:3]

    def _frame_terms(self, frame: FrameTerms, body: int, pos: np.ndarray,
                     xmat: np.ndarray) -> None:
        m, d = self.model, self.data
        frame.pos[:] = pos
        frame.rot[:] = xmat.reshape(3, 3)
        mujoco.mj_jac(m, d, frame.jac[0:3], frame.jac[3:6], frame.pos, body)
        mujoco.mj_jacDot(m, d, self._jdot[0:3], self._jdot[3:6], frame.pos, body)
        np.dot(self._jdot, self.v, out=frame.jdot_v)
        np.dot(frame.jac, self.v, out=frame.vel)

    # -- contact points -----------------------------------------------------------------
    def corner_positions(self, side: str) -> np.ndarray:
        """(4, 3) world positions [m] of the sole's contact corners."""
        foot = self.feet[side]
        return foot.pos + self.desc.feet[side].corners @ foot.rot.T

    def corner_jacobians(self, side: str) -> np.ndarray:
        """(4, 3, nv) point Jacobians J_cj of the sole's corners: ṗ_cj = J_cj v."""
        foot = self.feet[side]
        offsets = self.corner_positions(side) - foot.pos
        jp, jr = foot.jac[0:3], foot.jac[3:6]
        return jp[None] - np.einsum("kij,jn->kin", _skews(offsets), jr)

    def corner_jdot_v(self, side: str) -> np.ndarray:
        """(4, 3) J̇_cj v [m/s²] of the corners: J̇_p v + α_v × r + ω × (ω × r)."""
        foot = self.feet[side]
        r = self.corner_positions(side) - foot.pos
        omega, alpha = foot.vel[3:6], foot.jdot_v[3:6]
        return foot.jdot_v[0:3] + np.cross(alpha, r) + np.cross(omega, np.cross(omega, r))

    # -- derived quantities -----------------------------------------------------------
    @property
    def bias(self) -> np.ndarray:
        """C(q, v) v + τ_g [N, N m]."""
        return self.data.qfrc_bias

    @property
    def damping(self) -> np.ndarray:
        """Viscous joint friction D v [N m] (opposes motion: the force on the robot is -D v)."""
        return self.damping_diag * self.v

    @property
    def tau_g(self) -> np.ndarray:
        """Gravity term τ_g = ∂(m g z_com)/∂q in velocity coordinates: m g J[2]^T."""
        return self.mass * GRAVITY * self.J[2]

    @property
    def com(self) -> np.ndarray:
        """CoM position x_com(q) [m] (y1 of eq. 6)."""
        return self.data.subtree_com[self.root]

    @property
    def com_vel(self) -> np.ndarray:
        return self.J @ self.v

    @property
    def angular_momentum(self) -> np.ndarray:
        """Centroidal angular momentum k_G [kg m^2/s] in world coordinates."""
        return self.A_ang @ self.v

    def solve_M(self, x: np.ndarray) -> np.ndarray:
        """M^{-1} x for a (nv,) vector or an (nv, k) matrix, by MuJoCo's sparse factor."""
        x2 = np.ascontiguousarray(np.atleast_2d(x.T))
        out = np.empty_like(x2)
        mujoco.mj_solveM(self.model, self.data, out, x2)
        return out.T if x.ndim == 2 else out[0]
