"""The simulator's watchdog holds the robot standing when the torque commands stop.

In-process (deterministic): the controller walks the robot at 0.4 and 0.8 m/s and is cut
at two moments of the gait each; the stand hold (hexapod_sim.watchdog) brings the legs to
the nominal stance and holds the body up, then lowers it gently to its sitting height.
As processes (lockstep): the simulator alone holds the stance while the controller is still
starting; a controller killed with SIGKILL mid-walk leaves the robot standing, and a new
controller walks it on.
"""

from __future__ import annotations

import os
import signal

import numpy as np
import pytest
from ros_helpers import TRUTH, executable, ros_args, spin_until, start, stop
from scenario_runs import fetch, prefetch

from hexapod_common.conversions import quat_wxyz_to_xyzw, roll_pitch_yaw
from hexapod_common.robot_config import RobotConfig
from hexapod_sim.simulator import HexapodSim, SimConfig
from hexapod_sim.watchdog import HoldParams, StandHold
from hexapod_vmc.core.gait_planner import GaitPlanner
from hexapod_vmc.core.measurement import measurement_from_state
from hexapod_vmc.core.walking_controller import WalkingController

PERIOD = 0.002
#: The environment of a node restarted into a running graph: rclpy's SingleThreadedExecutor.
#: On the EventsExecutor (the nodes' default) a planner restarted while the simulator and
#: the controller ran missed a subscription's messages for good in 6 of 38 restarts
#: (its walk commands, or its joint states: the callback never ran, though the publisher
#: had matched it); in 14 of 14 with the SingleThreadedExecutor it received them
#: (README, "Running the nodes"). Later, on the SingleThreadedExecutor too, 2 of 27
#: restarts never heard a walk command: Fast DDS's shared memory (the restarted planner
#: mapped its port's segment as deleted), which every process now leaves out
#: (hexapod_common.ros.transport; test_dds_transport).
RESTARTED = {"HEXAPOD_EXECUTOR": "single"}


def control_tick(s, planner: GaitPlanner, controller: WalkingController, previous,
                 speed: float):
    """One tick of the loop at ``speed`` straight on: (torques, plan).

    The controller uses the previous tick's plan (the nodes' plan latency), this tick's at
    the first tick (``previous`` None).
    """
    meas = measurement_from_state(s.time, s.q, s.qd, s.p_WB[2], quat_wxyz_to_xyzw(s.quat_WB),
                                  s.v_B, s.w_B, s.contact, s.p_WB[:2],
                                  (s.pendulum_angle, s.pendulum_rate), s.p_W_target[:2])
    planner.set_command(speed, 0.0, 0.0, s.time)
    plan = planner.update(meas)
    return controller.update(meas, plan if previous is None else previous).torques, plan


def walk_then_hold(speed: float, cut: float, lower: bool = True) -> np.ndarray:
    """Walk at ``speed`` until ``cut`` [s], then the stand hold; rows (t, z, vz, roll, pitch)."""
    robot = RobotConfig()
    sim = HexapodSim(robot, SimConfig())
    planner, controller = GaitPlanner(robot), WalkingController(robot)
    hold = StandHold(robot)
    p = hold.params
    previous, rows = None, []
    for _ in range(int(round((cut + p.engage_ramp + p.hold_time + p.lower_time + 1.0)
                             / PERIOD))):
        s = sim.state()
        if s.time < cut - 1e-9:
            tau, previous = control_tick(s, planner, controller, previous, speed)
        else:
            if hold.engaged_at is None:
                hold.engage(s.time, s.q, lower=lower)
            tau = hold.torques(s.time, s.q, s.qd)
        sim.step(tau)
        s = sim.state()
        w, x, y, z = s.quat_WB
        R = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                      [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                      [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
        roll, pitch, _ = roll_pitch_yaw(R)
        rows.append((s.time, s.p_WB[2], sim.data.qvel[2], roll, pitch))
    return np.array(rows)


def window(rows, t0, t1):
    return rows[(rows[:, 0] >= t0) & (rows[:, 0] < t1)]


@pytest.mark.parametrize("speed,cut", [(0.4, 2.0), (0.4, 2.13), (0.8, 2.0), (0.8, 2.07)])
def test_the_hold_stands_the_robot_then_lowers_it_gently(speed, cut):
    rows = walk_then_hold(speed, cut)
    p = HoldParams()
    settle = window(rows, cut, cut + 0.5)
    held = window(rows, cut + 0.5, cut + p.hold_time)
    lowering = window(rows, cut + p.hold_time, cut + p.hold_time + p.lower_time)
    sat = window(rows, cut + p.hold_time + p.lower_time + 0.5, 1e9)
    # Legs settle into the stance: the body stays up (measured 0.139-0.167 m).
    assert 0.13 <= settle[:, 1].min() and settle[:, 1].max() <= 0.175
    assert np.abs(settle[:, 3:]).max() < 0.15                # no tipping (rad)
    # Holds standing, still.
    assert 0.145 <= held[:, 1].min() and held[:, 1].max() <= 0.16
    assert np.abs(held[-250:, 2]).max() < 0.01
    # Lowers gently (measured 0.060 m/s at most) to the sitting height, level.
    assert np.abs(lowering[:, 2]).max() < 0.07
    assert np.abs(lowering[:, 3:]).max() < 0.05
    assert abs(sat[:, 1].mean() - p.sit_height) < 0.01


def test_before_the_first_command_the_hold_never_lowers():
    rows = walk_then_hold(0.0, 0.0, lower=False)
    p = HoldParams()
    late = window(rows, p.hold_time + p.lower_time, 1e9)
    assert 0.145 <= late[:, 1].min() and late[:, 1].max() <= 0.16


class Probe:
    """The test's node: the robot's odometry, and 0.3 m/s walk commands while it waits."""

    def __init__(self, name: str) -> None:
        from nav_msgs.msg import Odometry
        import rclpy

        from hexapod_msgs.msg import WalkCommand

        rclpy.init()
        self.node = rclpy.create_node(name)
        self.odom: list = []
        self.node.create_subscription(Odometry, "/odom", self.odom.append, 100)
        self.pub = self.node.create_publisher(WalkCommand, "/hexapod/walk_command", 10)
        self.command = WalkCommand(speed=0.3)

    def t(self) -> float:
        """Return the simulated time of the newest odometry [s] (-1 before the first)."""
        s = self.odom[-1].header.stamp if self.odom else None
        return -1.0 if s is None else s.sec + s.nanosec * 1e-9

    def x(self) -> float:
        return self.odom[-1].pose.pose.position.x

    def z_since(self, t0: float) -> list[float]:
        return [m.pose.pose.position.z for m in self.odom
                if m.header.stamp.sec + m.header.stamp.nanosec * 1e-9 >= t0]

    def wait(self, predicate, timeout: float) -> bool:
        return spin_until(self.node, predicate, timeout)

    def walk_until(self, predicate, timeout: float) -> bool:
        """Publish the walk command every 0.1 s of simulated time until ``predicate()``."""
        last = [-1.0]

        def check():
            if abs(self.t() - last[0]) >= 0.1 or last[0] < 0:
                self.pub.publish(self.command)
                last[0] = max(self.t(), 0.0)
            return predicate()
        return spin_until(self.node, check, timeout)

    def close(self) -> None:
        import rclpy

        self.node.destroy_node()
        rclpy.try_shutdown()


def walk_reset_walk(args: tuple[float, float, float]) -> dict:
    """Walk ``speed`` until ``t_reset``, reset everything, walk ``after`` s more; figures.

    The reset is what the nodes do when the simulator is reset (/hexapod/reset) under a
    walking command: the simulator goes back to its initial pose at t = 0, and the planner
    and the controller, seeing the clock go back, start afresh (GaitPlanner.reset,
    WalkingController.reset); the command stays.
    """
    speed, t_reset, after = args
    robot = RobotConfig()
    sim = HexapodSim(robot, SimConfig())
    planner, controller = GaitPlanner(robot), WalkingController(robot)
    previous, reset, z_min, fell_at = None, False, np.inf, None
    while True:
        s = sim.state()
        if not reset and s.time >= t_reset - 1e-9:
            sim.reset()
            planner.reset(0.0)
            controller.reset()
            previous, reset, s = None, True, sim.state()
        tau, previous = control_tick(s, planner, controller, previous, speed)
        sim.step(tau)
        s = sim.state()
        if reset:
            z_min = min(z_min, float(s.p_WB[2]))
            if fell_at is None and s.p_WB[2] < 0.08:
                fell_at = s.time
            if s.time >= after - 1e-9:
                return {"z_min": z_min, "fell_at": fell_at, "x": float(s.p_WB[0]),
                        "t": s.time}


# 30 s after a reset at 0.3 m/s, in the session's background pool (scenario_runs).
prefetch("resets", walk_reset_walk, {(0.3, t): (0.3, t, 30.0) for t in (2.0, 2.13)},
         seconds=32.0)


@pytest.mark.walk
@pytest.mark.parametrize("t_reset", [2.0, 2.13])
def test_after_a_reset_under_a_walk_command_the_robot_walks_30_s(t_reset):
    """Reset at two moments of the gait while walking 0.3 m/s: 30 s more, no fall, at speed."""
    r = fetch("resets")[(0.3, t_reset)]
    assert r["fell_at"] is None and r["z_min"] >= 0.13, r
    assert r["x"] >= 0.9 * 0.3 * (r["t"] - 1.0), r         # less the start's ramp


@pytest.mark.ros
def test_a_reset_under_a_walk_command_through_the_nodes_walks_on(tmp_path):
    """/hexapod/reset while the three nodes walk 0.3 m/s (lockstep): it walks on.

    The simulator goes back to t = 0; the planner and the controller take the clock going
    back as a reset, and the walk command, still sent, walks the robot again from its
    initial pose: 6 s without a fall, at least 0.9 of the command's distance after the
    first second's ramp.
    """
    from std_srvs.srv import Trigger

    probe = Probe("reset_probe")
    commands = {
        "simulator": [executable("simulator"), *ros_args(TRUTH)],
        "gait_planner": [executable("gait_planner"), *ros_args({"command_timeout": 60.0})],
        "controller": [executable("controller")],
    }
    procs = {name: start(cmd, tmp_path / f"{name}.log") for name, cmd in commands.items()}
    t, x = probe.t, probe.x
    try:
        assert probe.wait(lambda: t() >= 0.0, 120), (tmp_path / "simulator.log").read_text()
        # Reset under walking: once the robot walks (on a loaded machine the planner may
        # come up seconds after the simulator, whose watchdog holds the robot meanwhile).
        assert probe.walk_until(lambda: t() >= 2.0 and x() >= 0.3, 300), \
            (tmp_path / "simulator.log").read_text()
        client = probe.node.create_client(Trigger, "/hexapod/reset")
        assert client.wait_for_service(timeout_sec=30)
        # Counted before the request: the new run's first odometry may arrive while the
        # probe waits for the reply, and in lockstep its clock may pass 1 s meanwhile.
        n = len(probe.odom)
        future = client.call_async(Trigger.Request())
        assert probe.walk_until(future.done, 30) and future.result().success
        # The new run: stamps from 0 again.
        assert probe.walk_until(
            lambda: any(m.header.stamp.sec == 0 for m in probe.odom[n:]), 60)
        first = next(i for i in range(n, len(probe.odom))
                     if probe.odom[i].header.stamp.sec == 0)
        assert probe.walk_until(lambda: t() >= 6.0 and t() < 100.0, 300), \
            (tmp_path / "controller.log").read_text()[-3000:]
        after = probe.odom[first:]
        z = [m.pose.pose.position.z for m in after]
        assert min(z) >= 0.13, min(z)
        at_1 = next(m for m in after if m.header.stamp.sec >= 1)
        walked = x() - at_1.pose.pose.position.x
        # On failure: the walk after the reset every 0.5 s, and what the nodes said.
        trace = [(round(m.header.stamp.sec + m.header.stamp.nanosec * 1e-9, 3),
                  round(m.pose.pose.position.x, 3)) for m in after[::250]]
        logs = {n: (tmp_path / f"{n}.log").read_text()[-1500:] for n in commands}
        assert walked >= 0.9 * 0.3 * (t() - 1.0), (walked, trace, logs)
        for name, proc in procs.items():
            assert proc.poll() is None, name
    finally:
        for proc in procs.values():
            stop(proc)
        probe.close()


@pytest.mark.ros
def test_a_killed_controller_leaves_the_robot_standing_and_a_new_one_walks_it(tmp_path):
    """Hold the stance without a controller, after a SIGKILLed one; a new one walks on.

    The simulator alone holds the stance (a controller still starting), a SIGKILLed
    controller leaves the robot standing, and a restarted one walks it on.
    """
    pytest.importorskip("rclpy")
    probe = Probe("watchdog_probe")
    procs = {"simulator": start([executable("simulator"), *ros_args(
        {**TRUTH, "watchdog_timeout": 0.3, "watchdog_hold_time": 600.0})],
        tmp_path / "sim.log")}
    t, x = probe.t, probe.x
    try:
        # No controller yet: the watchdog steps the simulation and holds the stance.
        assert probe.wait(lambda: t() >= 1.5, 120), (tmp_path / "sim.log").read_text()
        assert min(probe.z_since(0.0)) >= 0.14
        procs["gait_planner"] = start([executable("gait_planner"), *ros_args(
            {"command_timeout": 60.0})], tmp_path / "planner.log")
        procs["controller"] = start([executable("controller")], tmp_path / "controller.log")
        x0 = x()
        assert probe.walk_until(lambda: x() - x0 >= 0.3, 300), \
            (tmp_path / "controller.log").read_text()
        # Kill the controller mid-walk: the robot stays standing.
        os.killpg(procs["controller"].pid, signal.SIGKILL)
        procs["controller"].wait()
        t_kill = t()
        assert probe.wait(lambda: t() >= t_kill + 2.5, 120)
        assert min(probe.z_since(t_kill)) >= 0.13, min(probe.z_since(t_kill))
        x_held = x()
        assert probe.wait(lambda: t() >= t_kill + 3.5, 120)
        assert abs(x() - x_held) < 0.02                     # standing still
        # A new controller takes over and walks it on (on the SingleThreadedExecutor:
        # RESTARTED).
        procs["controller"] = start([executable("controller")], tmp_path / "controller2.log",
                                    **RESTARTED)
        assert probe.walk_until(lambda: x() - x_held >= 0.3, 300), \
            (tmp_path / "controller2.log").read_text()
        assert min(probe.z_since(t() - 0.5)) >= 0.12
    finally:
        for proc in procs.values():
            stop(proc)
        probe.close()


@pytest.mark.ros
def test_a_robot_on_its_belly_stays_down_without_commands_and_after_its_controller_dies(
        tmp_path):
    """A robot that sat down stays down: lying, sitting, and after its controller dies.

    Lying (start_posture lying), the watchdog holds it folded, not stood up; the planner
    starts it sitting (the controller sends zero torques); after the controller is killed,
    the watchdog holds the resting body where it is.
    """
    pytest.importorskip("rclpy")
    probe = Probe("watchdog_probe")
    procs = {"simulator": start([executable("simulator"), *ros_args(
        {**TRUTH, "start_posture": "lying", "watchdog_timeout": 0.3,
         "watchdog_hold_time": 600.0})], tmp_path / "sim.log")}
    t = probe.t
    rest = 0.5 * RobotConfig().body_height
    try:
        # No controller yet: held as it lies.
        assert probe.wait(lambda: t() >= 1.0, 120), (tmp_path / "sim.log").read_text()
        assert max(probe.z_since(0.0)) < rest + 0.005
        procs["gait_planner"] = start([executable("gait_planner")], tmp_path / "planner.log")
        procs["controller"] = start([executable("controller")], tmp_path / "controller.log")
        t0 = t()
        assert probe.wait(lambda: t() >= t0 + 1.5, 120), \
            (tmp_path / "controller.log").read_text()
        assert max(probe.z_since(t0)) < rest + 0.005          # sitting: legs relaxed
        os.killpg(procs["controller"].pid, signal.SIGKILL)
        procs["controller"].wait()
        t_kill = t()
        assert probe.wait(lambda: t() >= t_kill + 2.5, 120)
        assert max(probe.z_since(t_kill)) < rest + 0.005      # not stood up
        assert "the body rests on its belly" in (tmp_path / "sim.log").read_text()
    finally:
        for proc in procs.values():
            stop(proc)
        probe.close()


@pytest.mark.ros
@pytest.mark.parametrize("victim", ["gait_planner", "simulator"])
def test_a_killed_planner_or_simulator_restarted_and_the_robot_walks_on(tmp_path, victim):
    """Kill the planner or the simulator with SIGKILL, restart it: the robot walks on.

    Without the planner the robot stands (the controller has no plans; the simulator's
    watchdog holds it). A new simulator starts at t = 0: the planner and the controller
    take it as a reset.
    """
    pytest.importorskip("rclpy")
    probe = Probe("restart_probe")
    commands = {
        "simulator": [executable("simulator"), *ros_args({**TRUTH, "watchdog_timeout": 0.5,
                                                          "watchdog_hold_time": 600.0})],
        "gait_planner": [executable("gait_planner"), *ros_args({"command_timeout": 60.0})],
        "controller": [executable("controller")],
    }
    procs = {name: start(cmd, tmp_path / f"{name}.log") for name, cmd in commands.items()}
    t, x = probe.t, probe.x
    try:
        assert probe.wait(lambda: t() >= 0.0, 120)
        x0 = x()
        assert probe.walk_until(lambda: x() - x0 >= 0.3, 300), \
            (tmp_path / "simulator.log").read_text()
        os.killpg(procs[victim].pid, signal.SIGKILL)
        procs[victim].wait()
        if victim == "gait_planner":
            t_kill = t()
            assert probe.wait(lambda: t() >= t_kill + 2.0, 120)
            held = probe.z_since(t_kill)
            assert min(held) >= 0.13, min(held)             # standing, held by the watchdog
        probe.odom.clear()
        procs[victim] = start(commands[victim], tmp_path / f"{victim}_2.log", **RESTARTED)
        assert probe.wait(lambda: bool(probe.odom), 120)
        x1 = x()
        assert probe.walk_until(lambda: x() - x1 >= 0.3, 300), \
            (tmp_path / f"{victim}_2.log").read_text()[-3000:]
        assert probe.odom[-1].pose.pose.position.z >= 0.12
        if victim == "simulator":
            assert t() < 10.0                               # the new run's time, from 0
    finally:
        for proc in procs.values():
            stop(proc)
        probe.close()


def test_the_realtime_soaks_planned_resets_come_under_the_forward_walking_command():
    """bench/soak_realtime.py --reset-period: each reset falls while 0.3 m/s forward is sent.

    Checked against the soak's own command pattern, for periods shorter and longer than a
    round: one reset per period at most, none before the first period, and every one
    under the walking command, so the robot restarts into a walk.
    """
    import importlib.util
    from pathlib import Path

    path = Path(__file__).resolve().parent.parent / "bench" / "soak_realtime.py"
    spec = importlib.util.spec_from_file_location("soak_realtime", path)
    soak = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(soak)
    assert not any(soak.reset_due(0.1 * k, 0.0, 0) for k in range(20000))
    for period in (30.0, 60.0, 120.0, 150.0):
        times = []
        for k in range(int(1200.0 / 0.1)):          # 20 minutes in 0.1 s steps, as the soak
            t = 0.1 * k
            if soak.reset_due(t, period, len(times)):
                times.append(t)
        assert times, period
        assert times[0] >= period
        assert all(b - a >= min(period, soak.ROUND) - 1e-9 for a, b in zip(times, times[1:]))
        assert len(times) <= 1200.0 / max(period, soak.ROUND)
        for t in times:
            assert soak.command_at(t) == (0.3, 0.0, 0.0), (period, t)
