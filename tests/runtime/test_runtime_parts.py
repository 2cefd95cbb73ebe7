"""The runtime's parts in one process: motor model, watchdog, histograms, the messages'
wire format (and its equality with the CycloneDDS binding's), the state codec, the options,
and the commands without the extra.  Only the tests marked ``needs_dds`` need the
``[runtime]`` extra; the others run in the default ``.[dev]`` test run."""

from __future__ import annotations

import importlib.util
import subprocess
import sys

import numpy as np
import pytest

from anchorwbc.config import ConfigError
from anchorwbc.runtime.codec import PassthroughEstimator, StateEncoder, rotate_to_body
from anchorwbc.runtime.metrics import Histogram, Phases
from anchorwbc.runtime.modes import CMD_ACTIVE, CMD_DAMPING
from anchorwbc.runtime.motor import MotorModel, Watchdog
from anchorwbc.runtime.options import RuntimeConfig, resolve_runtime
from anchorwbc.runtime.wire import CommandReader, CommandWriter, StateReader

needs_dds = pytest.mark.skipif(importlib.util.find_spec("cyclonedds") is None,
                               reason="the DDS messages need the [runtime] extra (cyclonedds)")

BLOCK_DDS = "import sys; sys.modules['cyclonedds'] = None; sys.modules['cyclonedds.domain'] = None"


@pytest.mark.parametrize("argv", [["robot"], ["serve"], ["loopback"],
                                  ["bench", "--loopback", "500"]])
def test_commands_exit_2_naming_the_extra_without_it(argv, tmp_path):
    out = ["--json" if argv[0] == "bench" else "--out", str(tmp_path / "o")]
    code = (f"{BLOCK_DDS}; from anchorwbc.cli import main; "
            f"sys.exit(main({[*argv, *out]!r}))")
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=120)
    assert run.returncode == 2
    lines = run.stderr.strip().splitlines()
    assert len(lines) == 1 and "runtime extra" in lines[0] and "cyclonedds" in lines[0]
    assert not (tmp_path / "o").exists()


def test_other_commands_do_not_need_the_extra():
    code = (f"{BLOCK_DDS}; from anchorwbc.cli import build_parser; "
            "p = build_parser(); p.parse_args(['stand', '--out', 'x']); "
            "p.parse_args(['walk']); p.parse_args(['bench']); print('ok')")
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=120)
    assert run.returncode == 0 and run.stdout.strip() == "ok", run.stderr


def test_runtime_section_resolves_next_to_the_tree(tmp_path):
    from anchorwbc.cli import build_parser
    from anchorwbc.cli.runtime import resolve_runtime_tree

    spec = tmp_path / "run.yaml"
    spec.write_text("world: {friction: 0.5}\nruntime: {timeout: 0.02, domain: 3}\n")
    args = build_parser().parse_args([
        "serve", "--config", str(spec), "--controller", "standard", "--control-rate", "500",
        "--set", "runtime.domain=9", "--set", "world.friction=0.6", "--plan", "fast",
        "--lockstep"])
    tree, runtime = resolve_runtime_tree(args)
    assert tree.world.friction == 0.6 and tree.controllers["standard"].control_rate == 500.0
    assert tree.gait.single_support == 0.8  # the fast preset's plan
    assert (runtime.timeout, runtime.domain, runtime.lockstep) == (0.02, 9, True)
    assert "runtime" not in tree.to_dict()
    bad = build_parser().parse_args(["robot", "--set", "runtime.watchdog=1"])
    with pytest.raises(ConfigError, match="runtime.watchdog: unknown option"):
        resolve_runtime_tree(bad)


def test_runtime_options_are_validated_with_their_path():
    assert resolve_runtime([("x", {"timeout": 0.02})]).timeout == 0.02
    with pytest.raises(ConfigError, match="runtime.timout: unknown option"):
        resolve_runtime([("--set", {"timout": 0.02})])
    with pytest.raises(ConfigError, match="runtime.domain"):
        resolve_runtime([("--set", {"domain": 500})])
    with pytest.raises(ConfigError, match="runtime.fault_drop"):
        resolve_runtime([("--set", {"fault_drop": 1.0})])
    with pytest.raises(ConfigError, match="finite"):
        resolve_runtime([("--set", {"spin": float("nan")})])
    assert RuntimeConfig(topic_prefix="g1").command_topic == "g1_lowcmd"


def _cmd(n, seq, tau, kp=0.0, kd=0.0, q_des=0.0, mode=None):
    """A command through the wire format, as the robot receives it."""
    writer = CommandWriter(n)
    writer.kp[:], writer.kd[:], writer.q_des[:] = kp, kd, q_des
    data = writer.write(seq, 0, CMD_ACTIVE if mode is None else mode, np.asarray(tau, float))
    return CommandReader(n).read(bytes(data))


def test_torque_commands_pass_the_motor_bit_for_bit_and_are_clipped():
    rng = np.random.default_rng(3)
    limits = np.array([10.0, 20.0, 30.0])
    motor = MotorModel(limits, damping_kd=5.0)
    tau = rng.uniform(-9.0, 9.0, 3)
    motor.push(_cmd(3, 1, tau))  # through the wire format
    out = motor.torque(rng.normal(size=3), rng.normal(size=3), damping=False)
    assert np.array_equal(out, tau)
    motor.push(_cmd(3, 2, [100.0, -100.0, 1.0]))
    assert np.array_equal(motor.torque(np.zeros(3), np.zeros(3), False), [10.0, -20.0, 1.0])


def test_pd_damping_and_latency_of_the_motor_model():
    motor = MotorModel(np.full(2, 1e3), damping_kd=4.0, latency_ticks=2)
    q, dq = np.array([0.1, -0.2]), np.array([1.0, 2.0])
    first = _cmd(2, 1, [1.0, 1.0], kp=100.0, kd=10.0, q_des=0.5)
    assert motor.push(first) is None  # two ticks of latency: nothing yet
    assert motor.push(_cmd(2, 2, [0.0, 0.0])) is None
    assert motor.push(_cmd(2, 3, [0.0, 0.0])) is first
    expected = 100.0 * (0.5 - q) + 10.0 * (0.0 - dq) + 1.0
    assert np.allclose(motor.torque(q, dq, False), expected, rtol=1e-15)
    assert np.allclose(motor.torque(q, dq, True), -4.0 * dq, rtol=1e-15)
    motor.push(_cmd(2, 4, [5.0, 5.0], mode=CMD_DAMPING))
    motor.push(None)
    motor.push(None)  # the damping command is in use now
    assert np.allclose(motor.torque(q, dq, False), -4.0 * dq, rtol=1e-15)


def test_watchdog_trips_once_after_the_timeout_and_latches_unless_recovering():
    ms = 1_000_000
    for clock in ("both", "robot", "wall"):  # the robot on time: the clocks read alike
        dog = Watchdog(timeout_ns=10 * ms, clock=clock)
        assert not dog.check(5000 * ms, 5000 * ms, 0.0)  # not armed before the first command
        dog.fresh(0, 0)
        assert not dog.check(10 * ms, 10 * ms, 0.01)  # exactly the timeout: still fresh
        assert dog.check(10 * ms + 1, 10 * ms + 1, 0.0101, late_ns=4 * ms)  # tick 4 ms late
        assert len(dog.trips) == 1 and dog.trips[0].silence_s == pytest.approx(0.010000001)
        assert dog.trips[0].robot_late_s == pytest.approx(0.004)
        assert dog.trips[0].wall_silence_s == pytest.approx(0.010000001)
        assert dog.trips[0].robot_silence_s == pytest.approx(0.010000001)
        dog.fresh(20 * ms, 20 * ms)
        assert dog.check(20 * ms + 1, 20 * ms + 1, 0.02) and len(dog.trips) == 1  # latched
        assert dog.excused == 0
    soft = Watchdog(timeout_ns=10 * ms, recover=True)
    soft.fresh(0, 0)
    assert soft.check(11 * ms, 11 * ms, 0.011)
    soft.fresh(12 * ms, 12 * ms)
    assert not soft.check(13 * ms, 13 * ms, 0.013) and soft.recoveries == 1
    with pytest.raises(ValueError, match="both.*robot.*wall"):
        Watchdog(timeout_ns=ms, clock="sim")


def _dogs() -> dict[str, Watchdog]:
    dogs = {c: Watchdog(timeout_ns=10_000_000, clock=c) for c in ("both", "robot", "wall")}
    for dog in dogs.values():
        dog.fresh(0, 0)
    return dogs


def test_a_long_stall_of_the_robots_own_process_trips_only_the_wall_clock():
    """The robot's process stalls 25 ms of wall time between two ticks 0.5 ms apart on its
    own clock (its pacer re-anchors): silent 0.5 ms on the robot's clock, 25.5 ms on the
    wall clock.  Only the wall-clock watchdog trips; the default counts the excused
    silence once."""
    ms = 1_000_000
    dogs = _dogs()
    tripped = {c: d.check(25 * ms + ms // 2, ms // 2, 0.0005, late_ns=25 * ms)
               for c, d in dogs.items()}
    assert tripped == {"both": False, "robot": False, "wall": True}
    assert dogs["wall"].trips[0].silence_s == pytest.approx(0.0255)
    assert not dogs["both"].check(26 * ms, ms, 0.001)
    assert dogs["both"].excused == 0  # counted when the silence ends, once
    dogs["both"].fresh(26 * ms, ms)
    assert dogs["both"].excused == 1 and not dogs["both"].trips


def test_a_catch_up_burst_of_the_robot_trips_only_the_robot_clock():
    """The robot's process stalls 4 ms, then runs the missed ticks back to back: 9.5 ms of
    wall time after the last command its clock reads 10.5 ms.  Only the robot-clock watchdog
    trips; then the controller goes silent with the robot on time and the default trips."""
    ms = 1_000_000
    dogs = _dogs()
    tripped = {c: d.check(9 * ms + ms // 2, 10 * ms + ms // 2, 0.0105) for c, d in dogs.items()}
    assert tripped == {"both": False, "robot": True, "wall": False}
    both = dogs["both"]
    both.fresh(10 * ms, 11 * ms)  # the controller answers; then it is silent
    assert both.excused == 1
    assert not both.check(20 * ms, 21 * ms + 1, 0.021)  # over on the robot's clock first
    assert both.check(20 * ms + 1, 21 * ms + 1, 0.021)  # then on both: a trip
    assert both.trips[0].silence_s == pytest.approx(0.010000001)
    both.fresh(22 * ms, 23 * ms)
    assert both.excused == 1  # the silence that tripped is not excused


def test_histogram_percentiles_to_the_microsecond():
    h = Histogram(cap_us=1000)
    for us in range(1, 101):  # 1 ... 100 µs, one each
        h.add(us * 1000 + 500)
    h.add(5_000_000)  # 5 ms: the overflow bin, its max kept
    f = h.figures()
    assert f["n"] == 101 and f["p50_us"] == 52.0 and f["max_us"] == 5000.0
    assert h.percentile_us(100.0) == 5000.0 and h.count_above(99) == 3  # 99.5, 100.5 µs and 5 ms


def test_rotation_into_the_body_frame():
    angle = 0.7
    quat = np.array([np.cos(angle / 2), 0.0, 0.0, np.sin(angle / 2)])  # about z
    out = rotate_to_body(quat, (1.0, 0.0, 0.0))
    assert np.allclose(out, [np.cos(angle), -np.sin(angle), 0.0], atol=1e-15)


def _world_state():
    """A Valkyrie world at rest on the ground (contacts and forces), and its state."""
    from anchorwbc.robots import load_robot
    from anchorwbc.world import make_world

    world = make_world(load_robot("valkyrie"))
    return world, world.state()


def test_state_message_rebuilds_the_world_state_exactly():
    world, _ = _world_state()
    enc = StateEncoder(30, world.timestep)
    enc.observe(world.state())
    enc.observe(world.state())  # at rest: the accelerometer reads +g along the pelvis z
    assert np.allclose(enc.acc, [0.0, 0.0, 9.81], atol=0.2)
    world.step(np.zeros(30), 5)  # onto the ground: contacts and forces
    state = world.state()
    tau = np.linspace(-1.0, 1.0, 30)
    wire = StateReader(30).read(bytes(enc.encode(7, 123, state, tau, cmd_seq=5)))
    truth, seen = PassthroughEstimator(_perfect(), 30)(wire)
    assert seen is truth and truth.t == state.t
    assert np.array_equal(truth.q, state.q) and np.array_equal(truth.v, state.v)
    assert all(
        truth.feet[s].in_contact == state.feet[s].in_contact
        and truth.feet[s].num_points == state.feet[s].num_points
        and truth.feet[s].normal_force == state.feet[s].normal_force
        and np.array_equal(truth.feet[s].sole_position, state.feet[s].sole_position)
        and truth.feet[s].sole_yaw == state.feet[s].sole_yaw for s in ("left", "right"))
    assert state.feet["left"].in_contact and wire.foot_force[0] > 50.0
    assert np.array_equal(wire.joint_tau, tau) and (wire.seq, wire.stamp_ns, wire.cmd_seq) == (
        7, 123, 5)
    wire.sim_truth = ()
    with pytest.raises(RuntimeError, match="sim_truth"):
        PassthroughEstimator(_perfect(), 30)(wire)


def test_wire_readers_refuse_another_shape():
    world, state = _world_state()
    enc = StateEncoder(30, world.timestep)
    data = bytes(enc.encode(1, 2, state, np.zeros(30)))
    assert StateReader(29).read(data) is None  # another joint count
    no_truth = StateEncoder(30, world.timestep, truth=False)
    assert StateReader(30).read(bytes(no_truth.encode(1, 2, state, np.zeros(30)))) is None
    assert StateReader(30).read(b"\x00\x00" + data[2:]) is None  # big-endian
    assert CommandReader(12).read(bytes(CommandWriter(30).write(1, 0, CMD_ACTIVE, None))) is None


@needs_dds
def test_wire_bytes_equal_the_binding_s_serialisation():
    from anchorwbc.runtime.messages import LowCmd, LowState

    world, state = _world_state()
    world.step(np.zeros(30), 5)
    state = world.state()
    rng = np.random.default_rng(5)
    for truth in (True, False):
        enc = StateEncoder(30, world.timestep, truth=truth)
        enc.observe(state)
        data = bytes(enc.encode(9, 77, state, rng.normal(size=30), 2, 3, 4))
        msg = LowState.deserialize(data)  # the binding reads our bytes...
        assert (msg.seq, msg.stamp_ns, msg.mode, msg.run_state, msg.cmd_seq) == (9, 77, 2, 3, 4)
        assert msg.joint_q == state.q[7:].tolist() and len(msg.sim_truth) == int(truth)
        assert _padded(msg.serialize()) == data  # ...and writes exactly them
        if truth:
            rebuilt, _ = PassthroughEstimator(_perfect(), 30)(msg)
            assert np.array_equal(rebuilt.q, state.q) and np.array_equal(rebuilt.v, state.v)
    writer = CommandWriter(30)
    writer.kp[:], writer.kd[:] = rng.uniform(0, 100, 30), rng.uniform(0, 10, 30)
    writer.q_des[:], writer.dq_des[:] = rng.normal(size=30), rng.normal(size=30)
    data = bytes(writer.write(11, 10, CMD_DAMPING, rng.normal(size=30)))
    cmd = LowCmd.deserialize(data)
    assert _padded(cmd.serialize()) == data and (cmd.seq, cmd.state_seq, cmd.mode) == (
        11, 10, CMD_DAMPING)
    read = CommandReader(30).read(_padded(cmd.serialize()))
    assert all(np.array_equal(getattr(read, k), getattr(cmd, k)) for k in (
        "q_des", "dq_des", "kp", "kd", "tau_ff"))


def _padded(data: bytes) -> bytes:
    """As ``DataWriter.write`` sends a serialised sample: padded to 4 bytes."""
    return data.ljust((len(data) + 3) & ~3, b"\0")


def test_phases_time_each_step_part():
    phases = Phases(("a", "b"))
    for us in (10, 20, 30):
        phases.add(0, us * 1000)
    phases.add(1, 5_000)
    f = phases.figures()
    assert list(f) == ["a", "b"] and f["a"]["n"] == 3 and f["a"]["p50_us"] == 21.0
    assert f["b"]["max_us"] == 5.0


def _perfect():
    from anchorwbc.estimation import EstimatorConfig

    return EstimatorConfig()
