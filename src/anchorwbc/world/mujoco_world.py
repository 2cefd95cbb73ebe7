"""The MuJoCo world: MuJoCo simulation of the *true* robot in its scene, one implementation
of the :class:`~anchorwbc.world.protocol.World` protocol.

The world owns its own ``MjModel``/``MjData`` built from a robot
(:meth:`anchorwbc.robots.Robot.world_model`).  The controller never sees these objects: it
reads a :class:`~anchorwbc.world.protocol.RobotState` (copies of q, v in MuJoCo's convention, plus
contact flags) and writes joint torques, which pass through the motors' force limits.

Defaults: time step 1 ms, implicit-fast integration, elliptic friction cones, foot-ground
friction μ = 0.7, contact time constant 5 ms (critically damped).  Foot contact is MuJoCo's
box-plane contact of each sole box, which produces up to four contact points at the
corners of the sole's bottom face (or, for a spec with ``contact: corners``, four spheres at
those corners).  On Valkyrie every other link has a capsule or box geom that also collides
with the ground (never with the robot itself), so a fall can be detected by a non-foot
contact; robots from a model file collide with their soles only (falls are detected by the
pelvis height and torso tilt).
"""

from __future__ import annotations

import mujoco
import numpy as np

from anchorwbc import kernels
from anchorwbc.kernels import contacts as _contact_kernels
from anchorwbc.robots.description import SIDES
from anchorwbc.robots.mjcf import nominal_qpos
from anchorwbc.robots.robot import Robot
from anchorwbc.world.protocol import FootContact, RobotState
from anchorwbc.world.scene import WorldConfig, push_force

__all__ = ["MujocoWorld"]


class MujocoWorld:
    """MuJoCo simulation of a robot on the ground, with the scene's terrain, pushes and mass
    errors (:class:`~anchorwbc.world.protocol.World`)."""

    engine = "mujoco"

    def __init__(self, robot: Robot, config: WorldConfig | None = None,
                 visual: bool = False) -> None:
        """``visual``: draw the robot's meshes (for videos and the viewer; same dynamics)."""
        self.robot = robot
        self.config = config or WorldConfig()
        self.model = robot.world_model(timestep=self.config.timestep,
                                       contact=self.config.contact, terrain=self.config.terrain,
                                       visual=visual)
        self.data = mujoco.MjData(self.model)
        self._perturb_masses(self.config.link_masses)
        self._push_bodies = {p.body: self.model.body(self.body_name(p.body)).id
                             for p in self.config.pushes}
        self._sole_geoms = {s: frozenset(self.model.geom(g).id for g in robot.sole_geoms[s])
                            for s in SIDES}
        # (side, geom ids) pairs for the per-step contact scan
        self._sole_items = tuple(self._sole_geoms.items())
        # every sole geom, and each geom's body id as a tuple (fixed after construction; the
        # per-step fall check scans the few active contacts in Python)
        self._sole_all = frozenset().union(*self._sole_geoms.values())
        self._geom_body = tuple(self.model.geom_bodyid.tolist())
        # friction cone type of the model (fixed after construction): with elliptic cones
        # a contact's normal force is its first efc_force row (mj_contactForce copies it),
        # pyramidal ones need mj_contactForce's decoding
        self._elliptic = self.model.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC
        # views of MjData's fixed buffers (state() copies them each control step)
        self._qpos, self._qvel = self.data.qpos, self.data.qvel
        self._sole_site = {s: self.model.site(f"{s}_sole").id for s in SIDES}
        self._site_xpos, self._site_xmat = self.data.site_xpos, self.data.site_xmat
        # the compiled contact scan (elliptic cones): each geom's side index (-1: not a
        # sole) and its outputs, per side in SIDES order
        self._scan_compiled = kernels.ENABLED and self._elliptic
        self._geom_side = np.full(self.model.ngeom, -1, dtype=np.int64)
        for k, (_side, gids) in enumerate(self._sole_items):
            self._geom_side[list(gids)] = k
        self._counts = np.zeros(len(self._sole_items), dtype=np.int64)
        self._forces = np.zeros(len(self._sole_items))
        self._root = self.model.body(robot.root).id
        self._torso = self.model.body(robot.torso).id
        self._force6 = np.zeros(6)
        self.reset()

    def body_name(self, name: str) -> str:
        """The model's name of body ``name``: ``"torso"`` is the robot's torso body."""
        return self.robot.torso if name == "torso" else name

    def _perturb_masses(self, masses: dict[str, float]) -> None:
        for name, mass in masses.items():
            if mass <= 0.0:
                raise ValueError(f"link mass of {name!r} must be positive, got {mass}")
            bid = self.model.body(name).id
            scale = mass / self.model.body_mass[bid]
            self.model.body_mass[bid] = mass
            self.model.body_inertia[bid] *= scale
        if masses:
            mujoco.mj_setConst(self.model, self.data)  # subtree masses etc.

    @property
    def total_mass(self) -> float:
        """True total mass [kg] of the simulated robot."""
        return float(np.sum(self.model.body_mass))

    # -- state ------------------------------------------------------------------------
    def reset(self, qpos: np.ndarray | None = None) -> None:
        """Put the robot at rest in ``qpos`` (default: the nominal standing posture)."""
        mujoco.mj_resetData(self.model, self.data)
        self.data.qpos[:] = nominal_qpos(self.model, self.robot) if qpos is None else qpos
        mujoco.mj_forward(self.model, self.data)

    @property
    def time(self) -> float:
        """Simulated time [s]."""
        return float(self.data.time)

    @property
    def timestep(self) -> float:
        """The simulation's time step [s] (the model's)."""
        return float(self.model.opt.timestep)

    def state_is_finite(self) -> bool:
        """Whether qpos and qvel are finite."""
        return bool(np.isfinite(self._qpos).all() and np.isfinite(self._qvel).all())

    def divergence(self) -> str | None:
        """``"non-finite state"`` when qpos or qvel is not finite, else ``None``."""
        return None if self.state_is_finite() else "non-finite state"

    def scene(self) -> tuple[mujoco.MjModel, mujoco.MjData]:
        """The simulation's own model and data (for rendering and the viewer)."""
        return self.model, self.data

    def state(self) -> RobotState:
        """The controller's read-out: (q, v) and the feet's contact state."""
        return RobotState(float(self.data.time), self._qpos.copy(), self._qvel.copy(),
                          self.foot_contacts())

    def foot_contacts(self) -> dict[str, FootContact]:
        """Number of contact points and summed normal force [N] of each sole on the ground.

        The active contacts' geom pairs and constraint addresses are read once as lists
        (a handful of contacts); each foot's normal forces are summed in contact order, the
        values and order of :func:`mujoco.mj_contactForce` contact by contact."""
        if not self._elliptic:
            return self._foot_contacts_decoded()
        if self._scan_compiled:
            return self._foot_contacts_compiled()
        data = self.data
        contact = data.contact  # the ncon active contacts
        pairs = contact.geom.tolist()
        addresses = contact.efc_address.tolist()  # -1: not in the constraint set
        efc_force = data.efc_force  # elliptic cones: the normal force is the first row
        out = {}
        for side, gids in self._sole_items:
            count, force = 0, 0.0
            for (g1, g2), adr in zip(pairs, addresses, strict=True):
                if g1 in gids or g2 in gids:
                    count += 1
                    force += efc_force.item(adr) if adr >= 0 else 0.0
            out[side] = self._contact(side, count, force)
        return out

    def _foot_contacts_compiled(self) -> dict[str, FootContact]:
        """:meth:`foot_contacts` by :func:`anchorwbc.kernels.contacts.sole_loads` (the same
        sums, bit for bit)."""
        contact = self.data.contact
        counts, forces = self._counts, self._forces
        _contact_kernels.sole_loads(contact.geom, contact.efc_address, self.data.efc_force,
                                    self._geom_side, counts, forces)
        return {side: self._contact(side, int(counts[k]), float(forces[k]))
                for k, (side, _gids) in enumerate(self._sole_items)}

    def _contact(self, side: str, count: int, force: float) -> FootContact:
        if not count:
            return FootContact(False, 0, force)
        sid = self._sole_site[side]
        rot = self._site_xmat[sid]  # row-major 3x3: R[1,0] = [3], R[0,0] = [0]
        return FootContact(True, count, force, self._site_xpos[sid].copy(),
                           float(np.arctan2(rot[3], rot[0])))

    def _foot_contacts_decoded(self) -> dict[str, FootContact]:
        """:meth:`foot_contacts` with :func:`mujoco.mj_contactForce` (pyramidal cones)."""
        pairs = self.data.contact.geom.tolist()
        out = {}
        for side, gids in self._sole_items:
            count, force = 0, 0.0
            for i, (g1, g2) in enumerate(pairs):
                if g1 in gids or g2 in gids:
                    mujoco.mj_contactForce(self.model, self.data, i, self._force6)
                    count += 1
                    force += float(self._force6[0])
            out[side] = self._contact(side, count, force)
        return out

    def non_foot_ground_contacts(self) -> list[str]:
        """Names of robot bodies other than the feet that touch the ground or terrain."""
        sole, body = self._sole_all, self._geom_body
        names = []
        for g1, g2 in self.data.contact.geom.tolist():  # the ncon active contacts
            robot = g2 if body[g1] == 0 else g1
            if body[robot] != 0 and robot not in sole:
                names.append(self.model.body(body[robot]).name)
        return names

    def com(self) -> np.ndarray:
        """True whole-body centre of mass [m] in world (the paper's y1 = x_com(q), eq. 6)."""
        return self.data.subtree_com[self._root].copy()

    def pelvis_position(self) -> np.ndarray:
        """True position [m] of the root (pelvis) frame."""
        return self.data.xpos[self._root].copy()

    def torso_up(self) -> np.ndarray:
        """The torso frame's z axis in world coordinates (for tilt checks)."""
        return self.data.xmat[self._torso].reshape(3, 3)[:, 2].copy()

    def sole_pose(self, side: str) -> tuple[np.ndarray, np.ndarray]:
        """True sole-frame position [m] and rotation matrix of one foot."""
        sid = self._sole_site[side]
        return self.data.site_xpos[sid].copy(), self.data.site_xmat[sid].reshape(3, 3).copy()

    # -- stepping ---------------------------------------------------------------------
    def step(self, tau: np.ndarray, n: int = 1) -> None:
        """Apply joint torques ``tau`` [N m] (table joint order, clipped to the motors'
        limits) and advance ``n`` time steps; scheduled pushes act on the exact steps.

        Steps during which no push can act (every push ended by now or starts after the
        ``n`` steps) run as one ``mj_step(nstep=n)`` with no applied force, as the step-by-step
        loop would run them."""
        self.data.ctrl[:] = tau
        if not self.config.pushes:
            mujoco.mj_step(self.model, self.data, nstep=n)
            return
        if not self._push_may_act(self.data.time, n):
            self.data.xfrc_applied[:] = 0.0
            mujoco.mj_step(self.model, self.data, nstep=n)
            return
        for _ in range(n):
            self._apply_pushes(self.data.time)
            mujoco.mj_step(self.model, self.data)
        self._apply_pushes(self.data.time)

    def _push_may_act(self, t: float, n: int) -> bool:
        """Whether a push can be active at one of the times of the next ``n`` steps from ``t``
        [s] (t .. t + n dt; bounded above by t + (n + 1) dt, far beyond the rounding of the
        simulated time)."""
        end = t + (n + 1) * self.model.opt.timestep
        return any(p.start + p.duration > t and p.start <= end for p in self.config.pushes)

    def _apply_pushes(self, t: float) -> None:
        xfrc = self.data.xfrc_applied
        xfrc[:] = 0.0
        for push in self.config.pushes:
            if push.active(t):
                xfrc[self._push_bodies[push.body], 0:3] += push.force

    def push_force(self, t: float | None = None) -> np.ndarray:
        """Total external push force [N] acting at time t (default: now)."""
        return push_force(self.config.pushes, self.time if t is None else t)
