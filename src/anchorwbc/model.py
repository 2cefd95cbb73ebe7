"""The controller's own nominal model of the robot: rigid-body quantities of eq. (5).

:class:`NominalModel` owns a separate ``MjModel``/``MjData`` (the robot's nominal model,
:meth:`anchorwbc.robots.Robot.nominal_model`: same bodies, no ground, no collisions) and
never touches the world's.  After :meth:`NominalModel.update` with a state (q, v) it holds,
in MuJoCo's convention (q: base position [m] and quaternion (w, x, y, z), joint angles;
v: base linear velocity in the world frame [m/s], base angular velocity in the base frame
[rad/s], joint rates [rad/s]):

* ``M`` — the (nv, nv) mass matrix M(q) of eq. (5), rotor armature included [kg, kg m, kg m^2],
* ``bias`` — C(q, v) v + τ_g [N, N m] (MuJoCo's ``qfrc_bias``),
* ``tau_g`` — τ_g = m g Jz^T, the gradient of the potential m g z_com [N, N m],
* ``damping`` — the joints' viscous friction D v [N m], a known passive force,
* ``com`` (= y1, eq. 6) [m] and ``J`` (3, nv) with d(com)/dt = J v,
* ``mass`` — the total mass m [kg],
* per foot: the sole frame's position [m], rotation, 6-D Jacobian (linear rows at the sole
  point, angular rows, both in world coordinates) and J̇ v [m/s^2, rad/s^2]; the n contact
  corners' world-frame offsets from the sole point (``corner_offsets[side]``, (n, 3) [m];
  n = ``points_per_foot``, 4 by default, from the robot's feet) and stacked point Jacobians
  (``contact_jac[side]``, (3n, nv): ṗ_cj = J_cj v,
  so ``contact_jac[side].T`` maps the corner forces to generalized forces), and the
  corners' J̇_c v (:meth:`NominalModel.corner_jdot_v`),
* the torso body's rotation, angular-velocity Jacobian and J̇ v,
* ``A_ang`` (3, nv) — the angular rows of the centroidal momentum matrix: the angular
  momentum about the CoM in world coordinates is ``A_ang @ v`` [kg m^2/s].

``J`` and ``A_ang`` follow from the base rows of M: ``M[0:3] v`` is the linear momentum
p = m J v (world), so J = M[0:3] / m, and ``M[3:6] v`` is the angular momentum about the base
origin o in base coordinates, so k_G = R M[3:6] v − (com − o) × p.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import mujoco
import numpy as np

from anchorwbc import kernels
from anchorwbc.constants import GRAVITY, SIDES
from anchorwbc.kernels import model_terms as _terms
from anchorwbc.robots.mjcf import joint_dof_indices, nominal_qpos
from anchorwbc.robots.robot import Robot


def skew(p: np.ndarray) -> np.ndarray:
    """Cross-product matrix: ``skew(a) @ b == np.cross(a, b)``."""
    return np.array([[0.0, -p[2], p[1]], [p[2], 0.0, -p[0]], [-p[1], p[0], 0.0]])


def skew_row(points: np.ndarray) -> np.ndarray:
    """[skew(p_1) … skew(p_k)] as one (3, 3k) matrix for points (k, 3), vectorised."""
    k = points.shape[0]
    return _skew_map(k).dot(points.reshape(-1)).reshape(3, 3 * k)


@functools.cache
def _skew_map(k: int) -> np.ndarray:
    """Constant E (9k, 3k) with vec(skew_row(P)) = E vec(P) (row-major vecs): each row of E
    has at most one entry ±1, so the product is exact."""
    e = np.zeros((3, k, 3, k, 3))
    for j in range(k):
        for row, col, comp, sign in ((0, 1, 2, -1.0), (0, 2, 1, 1.0), (1, 0, 2, 1.0),
                                     (1, 2, 0, -1.0), (2, 0, 1, -1.0), (2, 1, 0, 1.0)):
            e[row, j, col, j, comp] = sign
    return e.reshape(9 * k, 3 * k)


def _angular_map_selection() -> np.ndarray:
    """Constant S (18, 12) with vec([−skew(r) | R]) = S [r; vec(R)] (row-major vec, (3, 6)).

    Every row of S has at most one entry ±1, so the product is exact.
    """
    sel = np.zeros((3, 6, 12))
    for (i, j), (k, sign) in {(0, 1): (2, 1.0), (0, 2): (1, -1.0), (1, 0): (2, -1.0),
                              (1, 2): (0, 1.0), (2, 0): (1, 1.0), (2, 1): (0, -1.0)}.items():
        sel[i, j, k] = sign
    for i in range(3):
        for j in range(3):
            sel[i, 3 + j, 3 + 3 * i + j] = 1.0
    return sel.reshape(18, 12)


@dataclass
class FrameTerms:
    """Kinematic terms of one frame, all in world coordinates (arrays updated in place).

    In :class:`NominalModel`, ``pos``/``rot`` are views of its ``MjData`` (site or body pose)
    and ``jac``/``jdot_v``/``vel`` views of stacked buffers: treat them as read-only.
    """

    pos: np.ndarray  # (3,) m
    rot: np.ndarray  # (3, 3)
    jac: np.ndarray  # (6, nv): linear rows (at pos) then angular rows
    jdot_v: np.ndarray  # (6,) J̇ v
    vel: np.ndarray  # (6,) J v (linear, angular)

    @classmethod
    def empty(cls, nv: int) -> FrameTerms:
        return cls(np.zeros(3), np.eye(3), np.zeros((6, nv)), np.zeros(6), np.zeros(6))


class NominalModel:
    """Rigid-body quantities of the controller's nominal robot model (see module docstring).

    For speed, several outputs are views that :meth:`update` refreshes in place: ``com``,
    ``bias`` and every frame's ``pos``/``rot`` are views of the model's own ``MjData``; the
    frames' ``jac``/``jdot_v``/``vel`` are row blocks of stacked buffers.  Copies and pickles
    rebuild these links (``__setstate__``).
    """

    def __init__(self, robot: Robot) -> None:
        model = robot.nominal_model()
        model.opt.gravity[:] = (0.0, 0.0, -GRAVITY)
        self._setup(robot, model)

    def _setup(self, robot: Robot, model: mujoco.MjModel) -> None:
        """Allocate the data, outputs and the views the update writes through."""
        self.robot = desc = robot
        self.model = model
        self.data = d = mujoco.MjData(model)
        m = model
        self.nq, self.nv, self.nu = m.nq, m.nv, m.nu
        self.mass = float(np.sum(m.body_mass))
        self.root = m.body(desc.root).id
        self.torso_body = m.body(desc.torso).id
        self.sole_sites = {s: m.site(f"{s}_sole").id for s in SIDES}
        self.sole_bodies = {s: int(m.site_bodyid[self.sole_sites[s]]) for s in SIDES}
        self.joint_dofs = joint_dof_indices(m, desc)
        if not np.array_equal(self.joint_dofs, np.arange(6, self.nv)):
            raise ValueError("joint dofs are expected right after the 6 base dofs")
        root_joint = m.body_jntadr[self.root]
        if (m.body_jntnum[self.root] != 1 or m.jnt_type[root_joint] != mujoco.mjtJoint.mjJNT_FREE
                or m.jnt_dofadr[root_joint] != 0 or np.any(m.dof_armature[0:3])):
            # J = M[0:3] / m (module docstring) needs world-frame base translations, no armature
            raise ValueError("the root is expected to have a free joint without armature")
        self.damping_diag = m.dof_damping.copy()
        self.tau_max = np.array(desc.effort, dtype=float)
        self.q_nominal = nominal_qpos(m, desc)
        nv = self.nv
        self.M = np.zeros((nv, nv))
        self.q = np.zeros(self.nq)
        self.v = np.zeros(nv)
        # Frames (left sole, right sole, torso): their pose is read in place from MjData
        # (the sole sites' and the torso body's xpos/xmat); their Jacobians J_i (6, nv) and
        # J̇_i are the row blocks of one stacked (12 n, nv) matrix [J_1; …; J_n; J̇_1; …; J̇_n]
        # so that all J_i v and J̇_i v come from a single matrix-vector product.
        # poses: (pos, xmat, body, Jacobian function at the frame origin, its object id)
        poses = [(d.site_xpos[site], d.site_xmat[site], self.sole_bodies[s], mujoco.mj_jacSite,
                  site) for s, site in self.sole_sites.items()]
        poses.append((d.xpos[self.torso_body], d.xmat[self.torso_body], self.torso_body,
                      mujoco.mj_jacBody, self.torso_body))
        n = len(poses)
        self._kin = np.zeros((12 * n, nv))
        self._kin_v = np.zeros(12 * n)
        frames, args = [], []
        for i, (pos, xmat, body, jac_fn, obj) in enumerate(poses):
            jac, jdot = self._kin[6 * i:6 * i + 6], self._kin[6 * (n + i):6 * (n + i) + 6]
            frames.append(FrameTerms(pos, xmat.reshape(3, 3), jac,
                                     self._kin_v[6 * (n + i):6 * (n + i) + 6],
                                     self._kin_v[6 * i:6 * i + 6]))
            args.append((jac_fn, obj, jac[0:3], jac[3:6], jdot[0:3], jdot[3:6], pos, body))
        self._frame_args = tuple(args)
        self.feet: dict[str, FrameTerms] = dict(zip(SIDES, frames[:-1], strict=True))
        self.torso: FrameTerms = frames[-1]
        # J and A_ang are the row blocks of [J; A_ang] = C M[0:6] (6, nv) with the (6, 6) map
        # C = [[I/m, 0], [−skew(r), R]], r = com − o (module docstring).  C's lower rows are
        # filled by one product with a constant 0/±1 selection matrix S:
        # vec([−skew(r) | R]) = S [r; vec(R)].
        self._centroidal = np.zeros((6, nv))
        self.J, self.A_ang = self._centroidal[0:3], self._centroidal[3:6]
        self._momenta = np.zeros(6)  # [J v; A_ang v]: CoM velocity, centroidal ang. momentum
        self._tau_g = np.zeros(nv)
        self._damping = np.zeros(nv)
        self._setup_contacts(nv)
        self._cmap = np.zeros((6, 6))
        self._cmap[0:3, 0:3] = np.eye(3) / self.mass
        self._cmap_lower = self._cmap[3:6].reshape(18)
        self._cmap_select = _angular_map_selection()
        self._r_rot = np.zeros(12)  # [r; vec(R)]
        self._r, self._rot = self._r_rot[0:3], self._r_rot[3:12]
        self._M_base = self.M[0:6]
        # views of MjData inputs and outputs used by update()
        self._qpos, self._qvel, self._qfrc_bias = d.qpos, d.qvel, d.qfrc_bias
        self._com = d.subtree_com[self.root]
        self._root_pos, self._root_xmat = d.xpos[self.root], d.xmat[self.root]
        self._tail_args = self._kernel_args()

    def _kernel_args(self) -> tuple | None:
        """The arguments of :func:`anchorwbc.kernels.model_terms.model_tail` (views updated
        in place), or None where NumPy does the update's last stage (kernels off, or one
        contact point per foot: NumPy multiplies a row by another path)."""
        if not (kernels.ENABLED and _terms.AVAILABLE and self.points_per_foot > 1
                and len(self._corners_local) == 2):
            return None
        (c0, r0), (c1, r1) = self._corners_local
        return (self.v, self._kin, self._kin_v, self._com, self._root_pos, self._root_xmat,
                self._r_rot, self._cmap_select, self._cmap, self._M_base, self._centroidal,
                self._momenta, self.mass * GRAVITY, self._tau_g, self.damping_diag,
                self._damping, c0, r0, c1, r1, self._offsets, self._corner_map, self._cm_idx,
                self._cm_src, self._cm_sign, self._sole_jacs, self._corner_jac)

    def _setup_contacts(self, nv: int) -> None:
        """Buffers of the soles' contact corners.

        Per foot: the n corners' world-frame offsets o_j from the sole point (n, 3) and
        their stacked point Jacobians [J_c1; …; J_cn] (3n, nv) with J_cj = J_p − skew(o_j) J_r
        = [I, −skew(o_j)] J_sole (n = 4 by default).  For all feet at once this is one
        product of the block-diagonal map of the rows [I, −skew(o_j)] (3n per foot, 6
        columns per foot) with the stacked sole Jacobians; its −skew entries are written by
        one scatter."""
        nf = len(SIDES)
        self._corners_local = [(np.asarray(self.robot.feet[s].corners, dtype=float),
                                self.feet[s].rot) for s in SIDES]
        counts = {len(c) for c, _ in self._corners_local}
        if len(counts) != 1:
            raise ValueError(f"the feet have different numbers of contact points {counts}")
        #: contact points per foot (the layout's force block -- 3 per point)
        self.points_per_foot = n = counts.pop()
        self._offsets = np.zeros((n * nf, 3))
        self.corner_offsets = {s: self._offsets[n * k:n * k + n] for k, s in enumerate(SIDES)}
        # the stack and each foot's rows in it (for the kernels of anchorwbc.kernels)
        self.corner_offsets_stack = self._offsets
        self.corner_rows = {s: (n * k, n * k + n) for k, s in enumerate(SIDES)}
        self._corner_map = np.zeros((3 * n * nf, 6 * nf))
        idx, src, sign = [], [], []
        for k in range(nf):
            for j in range(n):
                r0, c0, corner = 3 * n * k + 3 * j, 6 * k, n * k + j
                self._corner_map[r0:r0 + 3, c0:c0 + 3] = np.eye(3)
                # −skew(o) = [[0, o_z, −o_y], [−o_z, 0, o_x], [o_y, −o_x, 0]]
                for row, col, comp, sgn in ((0, 1, 2, 1.0), (0, 2, 1, -1.0), (1, 0, 2, -1.0),
                                            (1, 2, 0, 1.0), (2, 0, 1, 1.0), (2, 1, 0, -1.0)):
                    idx.append((r0 + row) * 6 * nf + c0 + 3 + col)
                    src.append(3 * corner + comp)
                    sign.append(sgn)
        self._cm_idx, self._cm_src = np.array(idx), np.array(src)
        self._cm_sign = np.array(sign)
        self._corner_jac = np.zeros((3 * n * nf, nv))
        self.contact_jac = {s: self._corner_jac[3 * n * k:3 * n * (k + 1)]
                            for k, s in enumerate(SIDES)}
        # each foot's rows in the stack ``corner_jac`` (for the kernels of anchorwbc.kernels)
        self.corner_jac = self._corner_jac
        self.contact_rows = {s: (3 * n * k, 3 * n * (k + 1)) for k, s in enumerate(SIDES)}
        self._sole_jacs = self._kin[0:6 * nf]  # the feet are the first frames

    def __getstate__(self) -> dict:
        """Pickle/copy state: the views into ``MjData`` and the stacked buffers would not
        survive a copy, so only what rebuilds them is kept."""
        return {"robot": self.robot, "model": self.model, "q": self.q, "v": self.v}

    def __setstate__(self, state: dict) -> None:
        """Rebuild (views included) from the model; recompute the outputs if ever updated."""
        self._setup(state["robot"], state["model"])
        if np.any(state["q"]):
            self.update(state["q"], state["v"])

    # -- update -------------------------------------------------------------------------
    def update(self, q: np.ndarray, v: np.ndarray) -> None:
        """Recompute every quantity at the state (q, v).

        Runs only the MuJoCo stages the outputs need.  They are the ones ``mj_fwdPosition``
        + ``mj_fwdVelocity`` would run for them (with the same results); those also do camera/
        light, tendon, collision, constraint, actuator and passive-force work, unused here.

        * ``mj_kinematics`` — body and site poses (xpos, xmat, site_xpos, site_xmat, xipos),
        * ``mj_comPos`` — subtree CoMs, body inertias cinert and dof motion axes cdof,
        * ``mj_makeM`` + ``mj_factorM`` — M(q) by the composite-rigid-body algorithm and its
          sparse L^T D L factor (for :meth:`solve_M`),
        * ``mj_comVel`` — body velocities cvel and cdof_dot (used by ``mj_jacDot``, ``mj_rne``),
        * ``mj_rne(flg_acc=0)`` — qfrc_bias = C(q, v) v + τ_g by recursive Newton-Euler.
        """
        m, d = self.model, self.data
        copyto, dot = np.copyto, np.dot
        copyto(self.q, q)
        copyto(self.v, v)
        copyto(self._qpos, q)
        copyto(self._qvel, v)
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        mujoco.mj_makeM(m, d)
        mujoco.mj_factorM(m, d)
        mujoco.mj_comVel(m, d)
        mujoco.mj_rne(m, d, 0, self._qfrc_bias)
        mujoco.mj_fullM(m, d, self.M)
        jac_dot = mujoco.mj_jacDot
        for jac, obj, jacp, jacr, jdotp, jdotr, point, body in self._frame_args:
            jac(m, d, jacp, jacr, obj)  # mj_jacSite / mj_jacBody: mj_jac at the frame origin
            jac_dot(m, d, jdotp, jdotr, point, body)
        if self._tail_args is not None:  # the rest in one kernel call, bit-identical
            _terms.model_tail(*self._tail_args)
            return
        dot(self._kin, self.v, out=self._kin_v)  # every frame's J v and J̇ v
        np.subtract(self._com, self._root_pos, out=self._r)
        copyto(self._rot, self._root_xmat)
        dot(self._cmap_select, self._r_rot, out=self._cmap_lower)
        dot(self._cmap, self._M_base, out=self._centroidal)  # [J; A_ang]
        dot(self._centroidal, self.v, out=self._momenta)
        np.multiply(self.J[2], self.mass * GRAVITY, out=self._tau_g)
        np.multiply(self.damping_diag, self.v, out=self._damping)
        n = self.points_per_foot
        for k, (corners, rot) in enumerate(self._corners_local):
            dot(corners, rot.T, out=self._offsets[n * k:n * k + n])
        self._corner_map.flat[self._cm_idx] = self._cm_sign * self._offsets.reshape(-1)[
            self._cm_src]
        dot(self._corner_map, self._sole_jacs, out=self._corner_jac)

    # -- contact points -----------------------------------------------------------------
    def corner_positions(self, side: str) -> np.ndarray:
        """(n, 3) world positions [m] of the sole's contact points (n = 4 corners by default)."""
        foot = self.feet[side]
        return foot.pos + self.robot.feet[side].corners @ foot.rot.T

    def corner_jacobians(self, side: str) -> np.ndarray:
        """(n, 3, nv) point Jacobians J_cj of the sole's contact points: ṗ_cj = J_cj v (a copy
        of ``contact_jac[side]``, the (3n, nv) stack updated in place)."""
        return self.contact_jac[side].reshape(self.points_per_foot, 3, self.nv).copy()

    def corner_jdot_v(self, side: str) -> np.ndarray:
        """(n, 3) J̇_cj v [m/s²] of the contact points: J̇_p v + α_v × r + ω × (ω × r)."""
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
        """Viscous joint friction D v [N m] (opposes motion -- the force on the robot is -D v)."""
        return self._damping

    @property
    def tau_g(self) -> np.ndarray:
        """Gravity term τ_g = ∂(m g z_com)/∂q in velocity coordinates -- m g J[2]^T."""
        return self._tau_g

    @property
    def com(self) -> np.ndarray:
        """CoM position x_com(q) [m] (y1 of eq. 6)."""
        return self.data.subtree_com[self.root]

    @property
    def com_vel(self) -> np.ndarray:
        """CoM velocity J v [m/s]."""
        return self._momenta[0:3]

    @property
    def angular_momentum(self) -> np.ndarray:
        """Centroidal angular momentum k_G [kg m^2/s] in world coordinates."""
        return self._momenta[3:6]

    def solve_M(self, x: np.ndarray) -> np.ndarray:
        """M^{-1} x for a (nv,) vector or an (nv, k) matrix, by MuJoCo's sparse factor."""
        x2 = np.ascontiguousarray(np.atleast_2d(x.T))
        out = np.empty_like(x2)
        mujoco.mj_solveM(self.model, self.data, out, x2)
        return out.T if x.ndim == 2 else out[0]
