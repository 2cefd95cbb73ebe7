"""One kernel for the whole structured cost of the default task set (issue #24: the glue).

``WholeBodyQP._assemble_cost`` (:mod:`anchorwbc.qp.problem`) asks every task for its term
w ‖A x[cols] − b‖² and writes √(2w) A into the rows R, √(2w) b's target and the identity
terms' −2w b into g, then g −= Rᵀ (√(2w) b).  On the default task set that is about 120 µs
of Python per step on the 2 GHz host of 2026-12-22 (eight tasks, each a handful of small
NumPy calls, ≈ 40 µs of which are the tasks' own residuals), for ≈ 5 µs of arithmetic.
:func:`cost_terms` does the same arithmetic for the default tasks in one call
(:mod:`anchorwbc.qp.fused_cost` decides when it applies and gathers its inputs):

* the CoM term: the standard controller's CoM acceleration (22), rows tile(I/m) on the
  forces and target ẍ_des + g (``com_row`` ≥ 0), or the proposed controller's CoM-model
  input (15), the identity on u2 with target u2_des (``u2_col`` ≥ 0);
* the swing foot (16), rows J_foot on v̇ and target
  a_ff + Kp (p_des − p) + Kd (v_des − v) − J̇v (linear), α_ff + Kp_r log(R_des Rᵀ)
  + Kd_r (ω_des − ω) − J̇v (angular) (``swing_row`` ≥ 0);
* the torso orientation, rows J_ω on v̇ and target Kp log(R_des Rᵀ) − (Kd ω + J̇_ω v);
* the angular momentum, rows [skew(r_1) … skew(r_k)] on the forces (k̇_G = Σ r_j × f_j)
  and target −K k_G (``am_row`` ≥ 0);
* the posture, the identity on the joints' v̇ with target Kp (q_nom − q) − Kd v;
* the passivity slack's penalty (the ``passive`` controller), the identity on the slack
  with its constant target (``slack_col`` ≥ 0).

Every entry is computed by the operations of the tasks' own forms in their order (products
through NumPy's BLAS, rotation errors through MuJoCo's functions,
:mod:`anchorwbc.kernels.blas`), so R, the target and g are bit-identical to the generic
path's (``tests/qp/test_fused_cost.py`` compares them on recorded walks).
"""

from __future__ import annotations

import numpy as np

from anchorwbc.kernels import blas, jit
from anchorwbc.kernels.tasks import orientation_acceleration_into, swing_acceleration_into

AVAILABLE = blas.AVAILABLE


@jit
def cost_terms(g: np.ndarray, rows: np.ndarray, target: np.ndarray, scale: np.ndarray,
               com_acc: np.ndarray, u2_des: np.ndarray, s_pos: np.ndarray, s_vel: np.ndarray,
               s_acc: np.ndarray, s_rot: np.ndarray, s_ang_vel: np.ndarray,
               s_ang_acc: np.ndarray, torso_rot_des: np.ndarray, s_kp: float, s_kd: float,
               s_kp_rot: float, s_kd_rot: float, t_kp: float, t_kd: float, am_gain: float,
               p_kp: float, p_kd: float, slack_wb: float,
               com_row: int, f0: int, u2_col: int, u2_w2: float, swing_row: int, qdd0: int,
               torso_row: int, am_row: int, post_col: int, post_w2: float, slack_col: int,
               com_a: np.ndarray, g_up: np.ndarray, foot_pos: np.ndarray,
               foot_rot: np.ndarray, foot_vel: np.ndarray, foot_jdot_v: np.ndarray,
               foot_jac: np.ndarray, torso_rot: np.ndarray, torso_vel: np.ndarray,
               torso_jdot_v: np.ndarray, torso_jac: np.ndarray, offsets: np.ndarray,
               arm_rows: np.ndarray, site_pos: np.ndarray, stance_sites: np.ndarray,
               com: np.ndarray, ang_mom: np.ndarray, q_nom: np.ndarray, q: np.ndarray,
               v: np.ndarray) -> None:
    """Write R (``rows``), the target and g of the default task set in place (module
    docstring).

    The arguments after the buffers: this step's references (CoM acceleration or u2_des,
    the swing target, the torso orientation) and the tasks' gains; then the term structure
    (each term's first row or column, −1 when it is absent, and the identity terms' 2w);
    then the model's arrays, which :meth:`~anchorwbc.model.NominalModel.update` refreshes
    in place (``site_pos``: every site's position, the stance soles' at ``stance_sites``).
    ``g`` must be zero on entry; ``rows`` keeps zeros outside the terms' blocks (the
    buffers of the problem's term structure); ``scale`` is √(2w) per row."""
    nv = foot_jac.shape[1]
    # identity terms first, in task order (disjoint columns: u2, the slack, the joints' v̇)
    if u2_col >= 0:
        for i in range(3):
            g[u2_col + i] -= u2_w2 * u2_des[i]
    if slack_col >= 0:  # the passivity slack's penalty: 2w b = ``slack_wb``
        g[slack_col] -= slack_wb
    if post_col >= 0:
        nj = v.shape[0] - 6
        for i in range(nj):
            acc = p_kp * (q_nom[7 + i] - q[7 + i]) - p_kd * v[6 + i]
            g[post_col + i] -= post_w2 * acc
    if com_row >= 0:
        sw = scale[com_row]
        for i in range(3):
            for c in range(com_a.shape[1]):
                rows[com_row + i, f0 + c] = com_a[i, c] * sw
            target[com_row + i] = com_acc[i] + g_up[i]
    if swing_row >= 0:
        sw = scale[swing_row]
        for i in range(6):
            for c in range(nv):
                rows[swing_row + i, qdd0 + c] = foot_jac[i, c] * sw
        swing_acceleration_into(target[swing_row:swing_row + 6], s_pos, s_vel, s_acc, s_rot,
                                s_ang_vel, s_ang_acc, foot_pos, foot_rot, foot_vel,
                                foot_jdot_v, s_kp, s_kd, s_kp_rot, s_kd_rot)
    if torso_row >= 0:
        sw = scale[torso_row]
        for i in range(3):
            for c in range(nv):
                rows[torso_row + i, qdd0 + c] = torso_jac[3 + i, c] * sw
        orientation_acceleration_into(target[torso_row:torso_row + 3], torso_rot_des,
                                      torso_rot, torso_vel[3:6], torso_jdot_v[3:6], t_kp, t_kd)
    if am_row >= 0:
        _moment_rows(rows, am_row, f0, scale[am_row], offsets, arm_rows, site_pos,
                     stance_sites, com)
        for i in range(3):
            target[am_row + i] = -am_gain * ang_mom[i]
    r = rows.shape[0]
    weighted = np.empty(r)
    for i in range(r):
        weighted[i] = scale[i] * target[i]
    gr = blas.mtv(rows, weighted)  # Rᵀ (√(2w) b): NumPy's rows.T.dot
    for i in range(g.shape[0]):
        g[i] -= gr[i]


@jit
def _moment_rows(rows: np.ndarray, r0: int, f0: int, sw: float, offsets: np.ndarray,
                 arm_rows: np.ndarray, site_pos: np.ndarray, stance_sites: np.ndarray,
                 com: np.ndarray) -> None:
    """√(2w) [skew(r_1) … skew(r_k)] into ``rows[r0:r0+3, f0:]``, entry by entry as
    :func:`anchorwbc.kernels.tasks.contact_moment_rows` then the product by √(2w)."""
    c = 0
    for j in range(arm_rows.shape[0]):
        site = stance_sites[j]
        t0 = site_pos[site, 0] - com[0]
        t1 = site_pos[site, 1] - com[1]
        t2 = site_pos[site, 2] - com[2]
        for i in range(arm_rows[j, 0], arm_rows[j, 1]):
            px, py, pz = offsets[i, 0] + t0, offsets[i, 1] + t1, offsets[i, 2] + t2
            col = f0 + 3 * c
            rows[r0, col] = 0.0 * sw
            rows[r0, col + 1] = -pz * sw
            rows[r0, col + 2] = py * sw
            rows[r0 + 1, col] = pz * sw
            rows[r0 + 1, col + 1] = 0.0 * sw
            rows[r0 + 1, col + 2] = -px * sw
            rows[r0 + 2, col] = -py * sw
            rows[r0 + 2, col + 1] = px * sw
            rows[r0 + 2, col + 2] = 0.0 * sw
            c += 1


def warmup() -> None:
    if not AVAILABLE:
        return
    e, z3, z6 = np.eye(3), np.zeros(3), np.zeros(6)
    nv = 8
    rows, jac = np.zeros((15, nv + 12)), np.zeros((6, nv))
    cost_terms(np.zeros(nv + 12), rows, np.zeros(15), np.ones(15), z3, z3, z3, z3, z3, e, z3,
               z3, e, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 0.0,
               0, nv, -1, 0.0, 3, 0, 9, 12, 6, 1.0, -1,
               np.ones((3, 12)), z3, z3, e, z6, z6, jac, e, z6, z6, jac, np.zeros((4, 3)),
               np.array([[0, 4]]), np.zeros((2, 3)), np.array([1]), z3, z3,
               np.zeros(nv + 1), np.zeros(nv + 1), np.zeros(nv))
