"""The MuJoCo world's stepping shortcuts give the step-by-step results exactly: ``n`` steps
with pushes scheduled (run as one ``mj_step(nstep=n)`` while no push can act) and the fall
check's scan of non-foot contacts."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from anchorwbc.robots import load_robot
from anchorwbc.world import Push
from anchorwbc.world.mujoco_world import MujocoWorld
from anchorwbc.world.scene import WorldConfig


@pytest.fixture(scope="module")
def robot():
    return load_robot("valkyrie")


def _world(robot, pushes=()) -> MujocoWorld:
    return MujocoWorld(robot, WorldConfig(pushes=tuple(pushes)))


def _hold_torque(world: MujocoWorld) -> np.ndarray:
    return np.zeros(world.model.nu)


def test_n_steps_with_a_push_equal_one_step_at_a_time(robot):
    """A 0.05 s push from t = 0.1 s, 5 steps per call vs 1 per call: identical states (the
    push starts and ends inside a call, and the calls before and after it skip the loop)."""
    push = Push((0.0, 300.0, 0.0), 0.1, 0.05, "torso")
    batched, single = _world(robot, [push]), _world(robot, [push])
    tau = _hold_torque(batched)
    pushed = False
    for _ in range(60):  # 0.3 s
        batched.step(tau, 5)
        for _ in range(5):
            single.step(tau, 1)
        np.testing.assert_array_equal(batched.data.qpos, single.data.qpos)
        np.testing.assert_array_equal(batched.data.qvel, single.data.qvel)
        np.testing.assert_array_equal(batched.data.xfrc_applied, single.data.xfrc_applied)
        pushed |= bool(np.any(batched.data.xfrc_applied))
    assert pushed  # the push acted during the run
    assert not np.any(batched.data.xfrc_applied)  # and is over at its end
    # the push moved the robot: a world without it differs
    quiet = _world(robot)
    for _ in range(60):
        quiet.step(tau, 5)
    assert not np.array_equal(quiet.data.qvel, batched.data.qvel)


def test_push_may_act_only_around_its_window(robot):
    world = _world(robot, [Push((0.0, 100.0, 0.0), 1.0, 0.05, "torso")])
    dt = world.timestep
    assert not world._push_may_act(0.0, 5)
    assert world._push_may_act(1.0 - 5 * dt, 5)  # the push starts at the call's last step
    assert world._push_may_act(1.02, 5)
    assert world._push_may_act(1.05 - dt, 5)  # its last step
    assert not world._push_may_act(1.05, 5)  # over: start + duration <= t


def _scan_contacts(world: MujocoWorld) -> list[str]:
    """The contact scan as MuJoCo's contact structs give it, one by one."""
    sole = set().union(*world._sole_geoms.values())
    names = []
    for i in range(world.data.ncon):
        con = world.data.contact[i]
        g1, g2 = con.geom1, con.geom2
        body = world.model.geom_bodyid
        link = g2 if body[g1] == 0 else g1
        if body[link] != 0 and link not in sole:
            names.append(world.model.body(body[link]).name)
    return names


def test_non_foot_contacts_of_a_falling_robot_match_the_contact_structs(robot):
    """Unpowered, the robot collapses: the knees/hands/pelvis reach the ground."""
    world = _world(robot)
    tau = _hold_torque(world)
    seen = []
    for _ in range(400):  # 2 s
        world.step(tau, 5)
        names = world.non_foot_ground_contacts()
        assert names == _scan_contacts(world)
        seen.extend(names)
    assert seen  # some link other than a foot touched the ground
    assert world.data.ncon > 0
    mujoco.mj_forward(world.model, world.data)
    assert world.non_foot_ground_contacts() == _scan_contacts(world)


def _feet(contacts: dict) -> dict:
    return {side: (c.in_contact, c.num_points, c.normal_force,
                   None if c.sole_position is None else c.sole_position.tolist(), c.sole_yaw)
            for side, c in contacts.items()}


def test_compiled_contact_scan_equals_the_python_scan(robot, monkeypatch):
    """foot_contacts by the kernel (anchorwbc.kernels.contacts) and by the Python loop give
    the same counts, normal-force sums (bit for bit), sole poses and yaws: standing, then an
    unpowered collapse with the feet lifting and other links landing."""
    world = _world(robot)
    if not world._scan_compiled:
        pytest.skip("compiled kernels off")
    tau = _hold_torque(world)
    kinds = set()
    for _ in range(300):
        world.step(tau, 5)
        compiled = _feet(world.foot_contacts())
        monkeypatch.setattr(world, "_scan_compiled", False)
        assert compiled == _feet(world.foot_contacts())
        monkeypatch.setattr(world, "_scan_compiled", True)
        kinds.add(tuple(c[1] for c in compiled.values()))
    assert len(kinds) > 2  # several contact structures were compared
