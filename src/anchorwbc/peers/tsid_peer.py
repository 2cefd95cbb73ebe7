"""The standard controller's QP formulated in TSID, for a like-for-like timing comparison.

TSID (Stack of Tasks, https://github.com/stack-of-tasks/tsid) is a C++ task-space
inverse-dynamics library on pinocchio with Python bindings.  This module

1. builds the robot in pinocchio from the *same* MJCF as our nominal model
   (``build_mjcf(valkyrie(), world=False)`` through ``pinocchio.buildModelFromMJCF``, which
   reads the free joint, inertias, joint armature (``model.armature``, added to the joint
   diagonal of the mass matrix by pinocchio's CRBA) and the sole/torso sites as frames), and
   checks it against :class:`~anchorwbc.model.NominalModel` numerically
   (:func:`check_equivalence`);
2. formulates the standard controller's QP (``anchorwbc.controllers.standard``) in
   ``tsid.InverseDynamicsFormulationAccForce`` (:class:`TsidStandardPeer`) with weights and
   gains read from a :class:`~anchorwbc.controllers.standard.StandardConfig`, solved by
   TSID's default solver ``SolverHQuadProgFast`` (eiquadprog, Goldfarb–Idnani dual active
   set, dense);
3. replays recorded closed-loop states through both (:func:`compare`).

Velocity conventions.  MuJoCo's free joint: q = [p, quat (w, x, y, z), joints], v = [ṗ
(world), ω (base frame), q̇_j].  Pinocchio's free flyer: q = [p, quat (x, y, z, w), joints],
v = [Rᵀ ṗ, ω, q̇_j] (base-frame linear velocity).  So v_pin = T v_mj with T = diag(Rᵀ, I, I),
M_mj = Tᵀ M_pin T (same kinetic energy), generalised forces f_mj = Tᵀ f_pin, and the base
acceleration maps as p̈ = R (v̇_pin,lin + ω × v_pin,lin).

How each term of our standard QP is represented in TSID (decision variables in TSID: v̇ and
the 12 corner forces per contact; τ is eliminated through the actuated rows of the
dynamics, as in our default formulation):

* dynamics (17): TSID's base rows M_u v̇ + h_u = J_uᵀ T f (hard).  TSID's dynamics have no
  joint damping; our τ = τ_TSID + D v (we pass torque bounds shifted by −D v so that the
  QPs coincide, and add D v back to TSID's τ);
* stance-sole 6-DoF acceleration = 0: ``Contact6d`` motion constraint with Kp = Kd = 0,
  priority 0 (hard); TSID uses the classical frame acceleration in the sole frame, which is
  zero exactly when ours (world frame) is;
* friction: ``Contact6d`` builds, per corner, |f·t1| ≤ μ f·n, |f·t2| ≤ μ f·n with the
  tangents t1 = n × x̂, t2 = n × t1, i.e. the pyramid *circumscribing* the Coulomb cone of
  its μ (not the inscribed one), in the *sole* frame (forces are in the sole frame because
  the contact Jacobian is TSID's LOCAL one).  We pass μ_TSID = μ/√2 so that its facets are
  those of our inscribed pyramid; the pyramids coincide when the sole is flat with zero yaw
  (the default straight walk), otherwise TSID's pyramid turns with the sole.  f·n ≥ 0 per
  corner follows from the facets as in ours.  Normal-force bounds: TSID has only one row
  per foot, f_min ≤ Σ f·n ≤ f_max; we use it for our per-foot blending bound
  F·load/(1 − load) (F = ``foot_force_factor`` m g) and our per-corner f_z ≥ f_min·load as
  4·f_min·load on the sum; our per-corner f_z ≤ ``fz_max`` is not representable (TSID's
  sum is capped at 4·``fz_max`` instead; the per-corner cap is never active in walking);
* CoM acceleration (weight 1e3): ``TaskComEquality`` with Kp = kp, Kd = kv and the LIP
  reference (p, v, a): J_com v̇ + J̇_com v = a_des, the same as our Σf/m + g = a_des under
  the dynamics (Newton);
* swing foot (weight 100) and torso orientation (weight 10): ``TaskSE3Equality`` with
  ``useLocalFrame(False)`` (errors, gains and references world-aligned as ours), the torso
  masked to its angular part.  TSID's position error is the linear part of log6(M⁻¹ M_ref),
  which equals our p_ref − p only up to the SE(3) coupling with the rotation error;
* angular momentum (weight 0.1, k̇_des = −K k): ``TaskAMEquality`` with Kp = K and a zero
  reference: A_ang v̇ + Ȧ_ang v = −K k.  Ours writes k̇ through the contact forces (Σ (p_c −
  x_com) × f_c); under the dynamics constraint the two are the same quantity, so the task is
  represented (no weight is set to zero in the comparison);
* posture (weight 1) and the v̇ regularisation (1e-4): ``TaskJointPosture``.  The
  regularisation of the 30 joint accelerations is folded into the posture task exactly
  (w_p‖a − a_des‖² + w_r‖a‖² = (w_p + w_r)‖a − w_p/(w_p + w_r) a_des‖² + const.); TSID has no
  task on the 6 base accelerations, so their 1e-4 regularisation is absent (TSID adds 1e-8 on
  every variable's Hessian diagonal instead);
* τ regularisation (1e-5): *not representable* through TSID's Python bindings (1.10.0:
  ``addActuationTask`` accepts only ``TaskActuationBounds``, not ``TaskActuationEquality``);
  :func:`compare` therefore runs our standard controller with ``reg_tau = 0`` and says so;
* force regularisation (1e-5): TSID's ``Contact6d`` regularises the foot's net *wrench*
  ‖diag(w) W‖², not each corner force as ours.  With w = 1/√diag(T Tᵀ)
  (:func:`wrench_regularisation_weights`) it equals ours minimised over the internal corner
  forces, so the wrenches coincide; the internal forces themselves are left to TSID's 1e-8
  Hessian regularisation (they change neither v̇ nor τ);
* torque limits: ``TaskActuationBounds`` (hard), shifted by −D v.
"""

from __future__ import annotations

import importlib.util
import os
import tempfile
import time
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np

from anchorwbc.controllers.base import ControlReference
from anchorwbc.controllers.standard import StandardConfig
from anchorwbc.model import GRAVITY, NominalModel
from anchorwbc.peers import PeerUnavailable
from anchorwbc.qp.constraints import FrictionConstraint
from anchorwbc.robots.description import SIDES
from anchorwbc.robots.mjcf import TableSource, build_mjcf
from anchorwbc.robots.robot import Robot
from anchorwbc.timing import percentile_header, percentile_row, percentiles

INSTALL_HINT = (
    "the TSID peer needs the optional packages tsid and pin (pinocchio): "
    "pip install -e .[peers]  (libtsid is built from source; see docs/performance.md for "
    "the two-step install that works offline)")


def available() -> bool:
    """Whether tsid and pinocchio are installed and import."""
    if any(importlib.util.find_spec(m) is None for m in ("tsid", "pinocchio")):
        return False
    try:
        _modules()
    except PeerUnavailable:
        return False
    return True


def _modules() -> tuple[Any, Any]:
    try:
        with warnings.catch_warnings():
            # the bindings register one boost.python converter twice; harmless
            warnings.simplefilter("ignore", RuntimeWarning)
            import pinocchio  # noqa: PLC0415
            import tsid  # noqa: PLC0415
    except ImportError as exc:
        raise PeerUnavailable(f"{INSTALL_HINT} ({exc})") from exc
    return pinocchio, tsid


def require() -> None:
    """Raise :class:`~anchorwbc.peers.PeerUnavailable` unless TSID is importable."""
    _modules()


# -- the pinocchio model and the velocity conventions --------------------------------------
def pinocchio_model(robot: Robot) -> Any:
    """The robot as a pinocchio ``Model``, parsed from our nominal MJCF (``world=False``);
    Valkyrie (a robot from a figures table) only."""
    pin, _ = _modules()
    if not isinstance(robot.source, TableSource):
        raise PeerUnavailable(f"the TSID peer runs on Valkyrie only, not {robot.name}")
    xml = build_mjcf(robot.source.desc, world=False)
    fd, path = tempfile.mkstemp(suffix=".xml", prefix="anchorwbc_")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(xml)
        model = pin.buildModelFromMJCF(path)
    finally:
        os.unlink(path)
    # MJCF sites become OP_FRAMEs; the "torso" site shares its body's name, which pinocchio
    # (and TSID's frame look-up by name) rejects as ambiguous: rename such sites.
    bodies = {f.name for f in model.frames if f.type == pin.FrameType.BODY}
    for i, frame in enumerate(model.frames):
        if frame.type == pin.FrameType.OP_FRAME and frame.name in bodies:
            frame.name = f"{frame.name}_site"
            model.frames[i] = frame
    model.gravity.linear = np.array([0.0, 0.0, -GRAVITY])
    return model


def base_rotation(q: np.ndarray) -> np.ndarray:
    """World rotation of the base for a MuJoCo configuration q."""
    rot = np.zeros(9)
    mujoco.mju_quat2Mat(rot, np.asarray(q[3:7], dtype=float))
    return rot.reshape(3, 3)


def to_pinocchio(q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(q, v) in MuJoCo's convention → pinocchio's (see module docstring)."""
    rot = base_rotation(q)
    qp = np.concatenate([q[0:3], q[4:7], q[3:4], q[7:]])
    vp = np.concatenate([rot.T @ v[0:3], v[3:6], v[6:]])
    return qp, vp


def velocity_map(q: np.ndarray, nv: int) -> np.ndarray:
    """T with v_pin = T v_mj (so M_mj = Tᵀ M_pin T)."""
    t = np.eye(nv)
    t[0:3, 0:3] = base_rotation(q).T
    return t


def acceleration_to_mujoco(q: np.ndarray, v: np.ndarray, dv_pin: np.ndarray) -> np.ndarray:
    """Pinocchio's v̇ → MuJoCo's qacc at the state (q, v) (MuJoCo convention)."""
    rot = base_rotation(q)
    v_lin = rot.T @ v[0:3]
    out = np.array(dv_pin, dtype=float)
    out[0:3] = rot @ (dv_pin[0:3] + np.cross(v[3:6], v_lin))
    return out


def _symmetric(m: np.ndarray) -> np.ndarray:
    upper = np.triu(m)
    return upper + np.triu(m, 1).T


def random_state(nominal: NominalModel, rng: np.random.Generator,
                 scale: float = 0.3) -> tuple[np.ndarray, np.ndarray]:
    """A random configuration near the nominal posture and a random velocity (MuJoCo)."""
    q = nominal.q_nominal.copy()
    q[0:3] += rng.normal(0.0, 0.1, 3)
    quat = np.array([1.0, 0.0, 0.0, 0.0]) + rng.normal(0.0, 0.2, 4)
    q[3:7] = quat / np.linalg.norm(quat)
    q[7:] += rng.normal(0.0, scale, nominal.nu)
    return q, rng.normal(0.0, 1.0, nominal.nv)


def check_equivalence(nominal: NominalModel, n_states: int = 8, seed: int = 0) -> dict:
    """Compare the pinocchio model with our nominal model at random states.

    Returns the worst relative errors of the total mass, the mass matrix (M_mj vs Tᵀ M_pin
    T, relative to max |M|), the kinetic energy ½ vᵀ M v, the bias forces C v + g (which
    transform as h_mj = Tᵀ (h_pin + M_pin Ṫ v_mj) because T depends on q), and the worst
    absolute errors of the CoM [m] and the sole/torso frame positions [m]."""
    pin, _ = _modules()
    pm = pinocchio_model(nominal.robot)
    pd = pm.createData()
    rng = np.random.default_rng(seed)
    mass_pin = float(pin.computeTotalMass(pm))
    out = {"mass_pin_kg": mass_pin, "mass_ours_kg": nominal.mass,
           "mass_rel": abs(mass_pin - nominal.mass) / nominal.mass,
           "mass_matrix_rel": 0.0, "kinetic_energy_rel": 0.0, "bias_rel": 0.0,
           "com_abs_m": 0.0, "frame_pos_abs_m": 0.0, "n_states": n_states}
    frames = {f"{s}_sole": None for s in SIDES}
    frames[nominal.robot.torso] = None
    for name in frames:
        frames[name] = pm.getFrameId(name)
    for _ in range(n_states):
        q, v = random_state(nominal, rng)
        nominal.update(q, v)
        qp, vp = to_pinocchio(q, v)
        t = velocity_map(q, nominal.nv)
        m_pin = _symmetric(pin.crba(pm, pd, qp))
        m_mj = t.T @ m_pin @ t
        out["mass_matrix_rel"] = max(out["mass_matrix_rel"], float(
            np.abs(m_mj - nominal.M).max() / np.abs(nominal.M).max()))
        ke_pin = 0.5 * vp @ m_pin @ vp
        ke_ours = 0.5 * v @ nominal.M @ v
        out["kinetic_energy_rel"] = max(out["kinetic_energy_rel"],
                                        abs(ke_pin - ke_ours) / abs(ke_ours))
        # h_mj = Tᵀ (h_pin + M_pin Ṫ v_mj), Ṫ v_mj = (−ω × v_pin,lin, 0, 0)
        tdot_v = np.zeros(nominal.nv)
        tdot_v[0:3] = -np.cross(vp[3:6], vp[0:3])
        nle = pin.nonLinearEffects(pm, pd, qp, vp) + m_pin @ tdot_v
        out["bias_rel"] = max(out["bias_rel"], float(
            np.abs(t.T @ nle - nominal.bias).max() / np.abs(nominal.bias).max()))
        com = pin.centerOfMass(pm, pd, qp)
        out["com_abs_m"] = max(out["com_abs_m"], float(np.abs(com - nominal.com).max()))
        pin.framesForwardKinematics(pm, pd, qp)
        for name, fid in frames.items():
            ours = (nominal.feet[name[:-5]].pos if name.endswith("_sole")
                    else nominal.torso.pos)
            out["frame_pos_abs_m"] = max(out["frame_pos_abs_m"], float(
                np.abs(pd.oMf[fid].translation - ours).max()))
    return out


# -- the QP in TSID --------------------------------------------------------------------------
def wrench_regularisation_weights(points: np.ndarray) -> np.ndarray:
    """Weights w of TSID's per-foot regularisation ‖diag(w) W‖² (W = T f the foot's wrench in
    the sole frame) equal to our per-corner regularisation Σ‖f_i‖² minimised over the
    internal corner forces: min_{T f = W} ‖f‖² = Wᵀ (T Tᵀ)⁻¹ W, and T Tᵀ = diag(k I,
    Σ(|r|² I − r rᵀ)) is diagonal for corners symmetric about the sole origin, so
    w = 1/√diag(T Tᵀ)."""
    pts = np.asarray(points, dtype=float).T  # (k, 3)
    k = pts.shape[0]
    moment = sum(float(r @ r) * np.eye(3) - np.outer(r, r) for r in pts)
    ttt = np.zeros((6, 6))
    ttt[0:3, 0:3] = k * np.eye(3)
    ttt[3:6, 3:6] = moment
    cross = sum(np.array([[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]])
                for r in pts)
    ttt[3:6, 0:3] = cross
    ttt[0:3, 3:6] = cross.T
    if np.abs(ttt - np.diag(np.diag(ttt))).max() > 1e-12 * np.abs(ttt).max():
        raise ValueError("sole corners are not symmetric about the sole origin")
    return 1.0 / np.sqrt(np.diag(ttt))


@dataclass
class TsidOutput:
    """One TSID step in our conventions: τ [N m] (damping added back), MuJoCo qacc, and the
    corner forces [N] per stance foot in the world frame (4 × 3, our corner order)."""

    tau: np.ndarray
    qacc: np.ndarray
    forces: dict[str, np.ndarray]
    ok: bool
    status: int
    timing: dict[str, float]


class TsidStandardPeer:
    """The standard controller's QP in TSID (mapping of every term: module docstring)."""

    def __init__(self, nominal: NominalModel, config: StandardConfig | None = None) -> None:
        pin, tsid = _modules()
        self._pin, self._tsid = pin, tsid
        self.nominal = nominal
        self.config = config = config or StandardConfig()
        desc = nominal.robot
        self.pin_model = pinocchio_model(desc)
        self.robot = tsid.RobotWrapper(self.pin_model, False)
        self.formulation = tsid.InverseDynamicsFormulationAccForce("anchorwbc", self.robot,
                                                                   False)
        qp, vp = to_pinocchio(nominal.q_nominal, np.zeros(nominal.nv))
        self.formulation.computeProblemData(0.0, qp, vp)
        w = config.weights
        self.damping = nominal.damping_diag[6:].copy()
        self.tau_max = config.torque_scale * nominal.tau_max
        # CoM acceleration (22)
        self.com_task = tsid.TaskComEquality("com", self.robot)
        self.com_task.setKp(config.kp * np.ones(3))
        self.com_task.setKd(config.kv * np.ones(3))
        self.formulation.addMotionTask(self.com_task, config.com_weight, 1, 0.0)
        self._com_ref = tsid.TrajectorySample(3)
        # torso orientation
        self.torso_task = tsid.TaskSE3Equality("torso", self.robot, desc.torso)
        self.torso_task.setMask(np.array([0.0, 0.0, 0.0, 1.0, 1.0, 1.0]))
        self.torso_task.useLocalFrame(False)
        self.torso_task.setKp(w.torso.kp * np.ones(6))
        self.torso_task.setKd(w.torso.kd * np.ones(6))
        self.formulation.addMotionTask(self.torso_task, w.torso.weight, 1, 0.0)
        self._torso_ref = tsid.TrajectorySample(12, 6)
        # angular momentum
        self.am_task = tsid.TaskAMEquality("angular-momentum", self.robot)
        self.am_task.setKp(w.angular_momentum.gain * np.ones(3))
        self.am_task.setKd(np.zeros(3))
        self.am_task.setReference(tsid.TrajectorySample(3))
        if w.angular_momentum.weight > 0.0:
            self.formulation.addMotionTask(self.am_task, w.angular_momentum.weight, 1, 0.0)
        # posture with the joint-acceleration regularisation folded in (exact)
        w_total = w.posture.weight + w.reg_qdd
        share = w.posture.weight / w_total
        self.posture_task = tsid.TaskJointPosture("posture", self.robot)
        self.posture_task.setKp(share * w.posture.kp * np.ones(nominal.nu))
        self.posture_task.setKd(share * w.posture.kd * np.ones(nominal.nu))
        posture_ref = tsid.TrajectorySample(nominal.nu)
        posture_ref.value(nominal.q_nominal[7:].copy())
        self.posture_task.setReference(posture_ref)
        self.formulation.addMotionTask(self.posture_task, w_total, 1, 0.0)
        # torque regularisation: TaskActuationEquality exists in C++, but the Python
        # bindings' addActuationTask accepts only TaskActuationBounds (TSID 1.10.0)
        self.tau_reg = tsid.TaskActuationEquality("tau-regularisation", self.robot)
        self.tau_reg.setReference(np.zeros(nominal.nu))
        self.represents_tau_regularisation = False
        if w.reg_tau > 0.0:
            try:
                self.formulation.addActuationTask(self.tau_reg, w.reg_tau, 1, 0.0)
                self.represents_tau_regularisation = True
            except TypeError:  # Boost.Python.ArgumentError
                pass
        # torque limits, shifted by the damping (see module docstring)
        self.tau_bounds = tsid.TaskActuationBounds("torque-limits", self.robot)
        self.tau_bounds.setBounds(-self.tau_max, self.tau_max)
        self.formulation.addActuationTask(self.tau_bounds, 1.0, 0, 0.0)
        # swing-foot tasks (added while a foot swings)
        self.swing_tasks = {}
        for side in SIDES:
            task = tsid.TaskSE3Equality(f"swing-{side}", self.robot, f"{side}_sole")
            task.useLocalFrame(False)
            task.setKp(np.array([w.swing.kp] * 3 + [w.swing.kp_rot] * 3))
            task.setKd(np.array([w.swing.kd] * 3 + [w.swing.kd_rot] * 3))
            self.swing_tasks[side] = task
        self._swing_ref = tsid.TrajectorySample(12, 6)
        self._swinging: set[str] = set()
        # contacts
        self.friction = friction = FrictionConstraint(config.mu, config.fz_min)
        self.mu_tsid = friction.mu / np.sqrt(2.0) if friction.inscribed else friction.mu
        self.foot_force = getattr(friction, "foot_force_factor", 0.5) * nominal.mass * GRAVITY
        self.contacts = {}
        for side in SIDES:
            points = np.ascontiguousarray(desc.feet[side].corners.T)  # (3, 4), sole frame
            contact = tsid.Contact6d(f"contact-{side}", self.robot, f"{side}_sole", points,
                                     np.array([0.0, 0.0, 1.0]), self.mu_tsid, 0.0,
                                     4.0 * friction.fz_max)
            contact.setKp(np.zeros(6))
            contact.setKd(np.zeros(6))
            contact.setRegularizationTaskWeightVector(wrench_regularisation_weights(points))
            self.contacts[side] = contact
        self._stance: tuple[str, ...] = ()
        self.solver = tsid.SolverHQuadProgFast("eiquadprog-fast")
        self._resize()

    def _resize(self) -> None:
        f = self.formulation
        self.solver.resize(f.nVar, f.nEq, f.nIn)

    def _set_stance(self, stance: tuple[str, ...]) -> None:
        if stance == self._stance:
            return
        f = self.formulation
        for side in self._stance:
            if side not in stance:
                f.removeRigidContact(self.contacts[side].name, 0.0)
        for side in stance:
            if side not in self._stance:
                f.addRigidContact(self.contacts[side], self.config.weights.reg_f, 1.0, 0)
        self._stance = tuple(stance)
        self._resize()

    def _set_swing(self, ref: ControlReference) -> None:
        f = self.formulation
        swing = {s: t for s, t in ref.swing.items() if s not in ref.stance}
        for side in list(self._swinging):
            if side not in swing:
                f.removeTask(self.swing_tasks[side].name, 0.0)
                self._swinging.discard(side)
        for side, target in swing.items():
            sample = self._swing_ref
            sample.value(np.concatenate([target.pos, np.asarray(target.rot).ravel(order="F")]))
            sample.derivative(np.concatenate([target.vel, target.ang_vel]))
            sample.second_derivative(np.concatenate([target.acc, target.ang_acc]))
            self.swing_tasks[side].setReference(sample)
            if side not in self._swinging:
                f.addMotionTask(self.swing_tasks[side], self.config.weights.swing.weight, 1,
                                0.0)
                self._swinging.add(side)

    def _foot_bounds(self, ref: ControlReference) -> None:
        fz_max_total = 4.0 * self.friction.fz_max
        for side in ref.stance:
            load = float(np.clip(ref.load.get(side, 1.0), 0.0, 1.0))
            f_max = self.foot_force * load / (1.0 - load) if load < 1.0 else fz_max_total
            contact = self.contacts[side]
            contact.setMaxNormalForce(min(f_max, fz_max_total))
            f_min = 4.0 * self.friction.fz_min * load
            if f_min > 0.0:
                contact.setMinNormalForce(f_min)

    def step(self, q: np.ndarray, v: np.ndarray, t: float, ref: ControlReference) -> TsidOutput:
        """Set the references of one control step, build TSID's problem data and solve.

        ``timing`` [µs]: ``update_us`` (state conversion and references, Python),
        ``problem_us`` (``computeProblemData``: pinocchio terms and task matrices),
        ``solve_us`` (eiquadprog), ``decode_us`` (τ, v̇, forces out), ``step_us`` (all)."""
        clock = time.perf_counter
        t0 = clock()
        qp, vp = to_pinocchio(q, v)
        self._set_stance(tuple(ref.stance))
        self._foot_bounds(ref)
        self._set_swing(ref)
        self._com_ref.value(np.asarray(ref.p_lip, dtype=float))
        self._com_ref.derivative(np.asarray(ref.v_lip, dtype=float))
        self._com_ref.second_derivative(np.asarray(ref.a_lip, dtype=float))
        self.com_task.setReference(self._com_ref)
        rot = np.asarray(ref.torso_rot, dtype=float)
        self._torso_ref.value(np.concatenate([np.zeros(3), rot.ravel(order="F")]))
        self.torso_task.setReference(self._torso_ref)
        dv = self.damping * v[6:]
        if self.represents_tau_regularisation:
            self.tau_reg.setReference(-dv)
        self.tau_bounds.setBounds(-self.tau_max - dv, self.tau_max - dv)
        t1 = clock()
        hqp = self.formulation.computeProblemData(t, qp, vp)
        t2 = clock()
        sol = self.solver.solve(hqp)
        t3 = clock()
        f = self.formulation
        tau = f.getActuatorForces(sol) + dv
        dv_pin = f.getAccelerations(sol)
        local = {s: f.getContactForce(self.contacts[s].name, sol) for s in self._stance}
        t4 = clock()
        data = f.data()
        forces = {}
        for side, fl in local.items():
            rot_sole = data.oMf[self.pin_model.getFrameId(f"{side}_sole")].rotation
            forces[side] = fl.reshape(4, 3) @ rot_sole.T
        status = int(sol.status)
        timing = {"update_us": (t1 - t0) * 1e6, "problem_us": (t2 - t1) * 1e6,
                  "solve_us": (t3 - t2) * 1e6, "decode_us": (t4 - t3) * 1e6,
                  "step_us": (t4 - t0) * 1e6}
        self._last = (qp, vp, dv_pin, tau - dv, local)
        return TsidOutput(tau, acceleration_to_mujoco(q, v, dv_pin), forces, status == 0,
                          status, timing)

    def own_dynamics_residual(self) -> float:
        """max |M v̇ + h − Sᵀτ − Σ J_cᵀ T f| / max |h| of the last solution, in TSID's own
        model (pinocchio's terms, LOCAL contact Jacobians, TSID's force generator matrix)."""
        pin = self._pin
        qp, vp, dv_pin, tau, local = self._last
        pm = self.pin_model
        pd = pm.createData()
        pin.computeAllTerms(pm, pd, qp, vp)
        m = _symmetric(pd.M)
        h = pd.nle
        r = m @ dv_pin + h
        r[6:] -= tau
        for side, fl in local.items():
            jac = pin.getFrameJacobian(pm, pd, pm.getFrameId(f"{side}_sole"), pin.LOCAL)
            r -= jac.T @ (self.contacts[side].getForceGeneratorMatrix @ fl)
        return float(np.abs(r).max() / np.abs(h).max())


def nominal_dynamics_residual(nominal: NominalModel, q: np.ndarray, v: np.ndarray,
                              out: TsidOutput) -> float:
    """max |M qacc + h + D v − Sᵀτ − Σ J_cᵀ G f| / max |h| of a TSID solution in *our*
    nominal model (MuJoCo terms, world-frame corner forces): TSID's solution must satisfy
    our dynamics (17) if the two models and conventions agree."""
    nominal.update(q, v)
    r = nominal.M @ out.qacc + nominal.bias + nominal.damping
    r[6:] -= out.tau
    for side, f in out.forces.items():
        foot = nominal.feet[side]
        corners = nominal.robot.feet[side].corners @ foot.rot.T
        wrench = np.concatenate([f.sum(axis=0), np.cross(corners, f).sum(axis=0)])
        r -= foot.jac.T @ wrench
    return float(np.abs(r).max() / np.abs(nominal.bias).max())


# -- replay and comparison ---------------------------------------------------------------------
def compare(states: Sequence, config: StandardConfig,
            progress: Callable[[str], None] | None = None, block: int = 250) -> dict:
    """Replay recorded standard-controller states through a fresh standard controller and
    the TSID peer; timings [µs] and agreement of the solutions.

    Two passes over the same states: *interleaved* (our step, then TSID's, state by state:
    each runs right after the other has evicted its data from the caches, the colder case)
    and *blocked* (alternating runs of ``block`` consecutive states through each, with
    fresh instances: each runs with warm caches, as in a loop that does nothing else; the
    alternation cancels slow drifts of the machine's load between the two).

    ``states``: objects with ``q``, ``v``, ``t`` and ``ref`` (``bench.RecordedState``);
    ``config``: the standard controller's section of the tree (its rate, gains, weights)."""
    from dataclasses import replace  # noqa: PLC0415

    from anchorwbc.controllers import make_controller  # noqa: PLC0415
    from anchorwbc.robots import load_robot  # noqa: PLC0415

    desc = load_robot("valkyrie")
    nominal = NominalModel(desc)
    equivalence = check_equivalence(nominal)
    peer = TsidStandardPeer(NominalModel(desc), config)
    zeroed = []
    if not peer.represents_tau_regularisation and config.weights.reg_tau > 0.0:
        # common subset: our standard QP without the task TSID cannot represent
        config = replace(config, weights=replace(config.weights, reg_tau=0.0))
        zeroed.append("τ regularisation (reg_tau = 0 in our standard controller)")
    ours = make_controller("standard", NominalModel(desc), config)
    n = len(states)
    keys = ("update_us", "problem_us", "solve_us", "decode_us", "step_us")
    tsid_t = {k: np.full(n, np.nan) for k in keys}
    ours_t = {k: np.full(n, np.nan) for k in ("model_us", "assembly_us", "solve_us", "step_us")}
    tau_diff, tau_rel, acc_diff = np.full(n, np.nan), np.full(n, np.nan), np.full(n, np.nan)
    n_stance = np.array([len(s.ref.stance) for s in states], dtype=int)
    failures, residual_own, residual_ours = 0, 0.0, 0.0
    if n:
        ours.reset(states[0].q, states[0].v, states[0].t)
    for i, s in enumerate(states):
        out = ours.step(s.q, s.v, s.t, s.ref)
        for k in ours_t:
            ours_t[k][i] = ours.timing[k]
        res = peer.step(s.q, s.v, s.t, s.ref)
        for k in keys:
            tsid_t[k][i] = res.timing[k]
        if not res.ok:
            failures += 1
            continue
        tau_diff[i] = np.abs(out.tau - res.tau).max()
        tau_rel[i] = np.linalg.norm(out.tau - res.tau) / max(np.linalg.norm(out.tau), 1e-9)
        f_ours = out.forces.reshape(-1, 3).sum(axis=0)
        f_tsid = sum(f.sum(axis=0) for f in res.forces.values())
        acc_diff[i] = np.abs(f_ours - f_tsid).max() / nominal.mass
        if i % max(1, n // 8) == 0:  # a few full dynamics checks (outside the timings)
            residual_own = max(residual_own, peer.own_dynamics_residual())
            residual_ours = max(residual_ours, nominal_dynamics_residual(nominal, s.q, s.v, res))
    ours_step = percentiles(ours_t["step_us"])
    tsid_step = percentiles(tsid_t["step_us"])
    blocked = _blocked_replay(states, ours.config, block)
    out_dict = {
        "states": n,
        "step_us": tsid_step,
        **{k: percentiles(tsid_t[k]) for k in keys if k != "step_us"},
        "standard_replay": {k: percentiles(v) for k, v in ours_t.items()},
        "ratio_standard_over_tsid": ours_step["median"] / tsid_step["median"],
        "blocked": blocked,
        "qp_failures": failures,
        "agreement": {
            **{key: {"single_support": percentiles(val[np.isfinite(val) & (n_stance == 1)]),
                     "double_support": percentiles(val[np.isfinite(val) & (n_stance == 2)])}
               for key, val in (("tau_max_abs_diff_nm", tau_diff), ("tau_rel_diff", tau_rel),
                                ("com_acc_abs_diff_ms2", acc_diff))},
            "dynamics_residual_own_rel": residual_own,
            "dynamics_residual_nominal_rel": residual_ours},
        "equivalence": equivalence,
        "formulation": {
            "solver": "SolverHQuadProgFast (eiquadprog)",
            "variables_double_support": int(peer.pin_model.nv + 24),
            "mu_tsid": peer.mu_tsid,
            "angular_momentum_task": "TaskAMEquality (represented; not zeroed)",
            "zeroed_in_ours": zeroed,
            "not_represented": [
                "v̇ regularisation of the 6 base dofs (TSID: 1e-8 Hessian regularisation)",
                "per-corner force regularisation (TSID: each foot's net wrench, weighted to "
                "the same minimum over internal forces)",
                "per-corner f_z upper bound (TSID bounds the foot's total normal force)",
                "swing-foot position error (TSID: linear part of log6, coupled with the "
                "rotation error)",
                "friction pyramid axes (TSID: sole frame; ours: world frame)"],
        },
    }
    if progress is not None:
        progress(f"tsid: {n} states replayed")
    return out_dict


def _blocked_replay(states: Sequence, config, block: int) -> dict:
    """Step timings [µs] of the blocked pass of :func:`compare` (fresh instances)."""
    from anchorwbc.controllers import make_controller  # noqa: PLC0415
    from anchorwbc.robots import load_robot  # noqa: PLC0415

    desc = load_robot("valkyrie")
    ours = make_controller("standard", NominalModel(desc), config)
    peer = TsidStandardPeer(NominalModel(desc), config)
    n = len(states)
    ours_us, tsid_us = np.full(n, np.nan), np.full(n, np.nan)
    if n:
        ours.reset(states[0].q, states[0].v, states[0].t)
    for start in range(0, n, max(1, block)):
        chunk = range(start, min(n, start + max(1, block)))
        for i in chunk:
            s = states[i]
            ours.step(s.q, s.v, s.t, s.ref)
            ours_us[i] = ours.timing["step_us"]
        for i in chunk:
            s = states[i]
            tsid_us[i] = peer.step(s.q, s.v, s.t, s.ref).timing["step_us"]
    o, t = percentiles(ours_us), percentiles(tsid_us)
    return {"block": block, "ours_step_us": o, "tsid_step_us": t,
            "ratio_standard_over_tsid": o["median"] / t["median"]}


def _blocked_lines(blocked: dict | None, row: Callable[[str, dict], str]) -> list[str]:
    if not blocked:
        return []
    return [f"  blocked replay (alternating runs of {blocked['block']} states through each, "
            "warm caches):",
            row("ours: standard step", blocked["ours_step_us"]),
            row("TSID: whole step", blocked["tsid_step_us"]),
            f"  ratio standard / TSID, blocked (step medians): "
            f"{blocked['ratio_standard_over_tsid']:.2f}"]


def format_comparison(peer: dict) -> list[str]:
    """Printable lines of :func:`compare`'s result."""
    eq, ag, st = peer["equivalence"], peer["agreement"], peer["standard_replay"]


    def row(label: str, p: dict) -> str:
        return percentile_row(label, p, width=28)

    return [
        f"TSID peer: the standard QP in TSID, {peer['states']} recorded standard-controller "
        f"states replayed through both (interleaved step by step), {peer['qp_failures']} "
        "TSID failures",
        f"  model equivalence (pinocchio from our MJCF): mass rel {eq['mass_rel']:.1e}, "
        f"M rel {eq['mass_matrix_rel']:.1e}, kinetic energy rel "
        f"{eq['kinetic_energy_rel']:.1e}, bias rel {eq['bias_rel']:.1e}, CoM "
        f"{eq['com_abs_m']:.1e} m, frames {eq['frame_pos_abs_m']:.1e} m "
        f"({eq['n_states']} random states)",
        percentile_header(28),
        row("ours: standard step", st["step_us"]),
        row("ours: model terms", st["model_us"]),
        row("ours: QP assembly", st["assembly_us"]),
        row("ours: QP solve", st["solve_us"]),
        row("TSID: whole step", peer["step_us"]),
        row("TSID: references (Python)", peer["update_us"]),
        row("TSID: computeProblemData", peer["problem_us"]),
        row("TSID: solve (eiquadprog)", peer["solve_us"]),
        row("TSID: decode", peer["decode_us"]),
        f"  ratio standard / TSID (step medians): {peer['ratio_standard_over_tsid']:.2f}",
        *_blocked_lines(peer.get("blocked"), row),
        *(f"  agreement, {phase.replace('_', ' ')}: max |τ_ours − τ_TSID| median "
          f"{ag['tau_max_abs_diff_nm'][phase]['median']:.1e} N m "
          f"(p99 {ag['tau_max_abs_diff_nm'][phase]['p99']:.1e}), ‖Δτ‖/‖τ‖ median "
          f"{ag['tau_rel_diff'][phase]['median']:.1e}, CoM acc. diff median "
          f"{ag['com_acc_abs_diff_ms2'][phase]['median']:.1e} m/s²"
          for phase in ("single_support", "double_support")),
        f"  TSID's solutions satisfy its own dynamics to {ag['dynamics_residual_own_rel']:.1e}"
        f" and our nominal model's to {ag['dynamics_residual_nominal_rel']:.1e} (relative)",
        "  angular momentum task represented by TaskAMEquality (on v̇, equal to ours on f "
        "under the dynamics); weight set to 0 for the comparison because TSID's Python API "
        "cannot represent it: " + ("; ".join(peer["formulation"]["zeroed_in_ours"]) or "none"),
        "  approximated differently in TSID: "
        + "; ".join(peer["formulation"]["not_represented"]),
    ]
