"""The in-process backend: simulator, gait planner and controller in one loop, no ROS.

Each tick does what the three nodes do, in the same order and on the same numbers (the
stamp is rounded to nanoseconds and the orientation goes through the ROS quaternion, as
in the messages), so the ``ros`` backend in lockstep gives the same behaviour.
"""

from __future__ import annotations

from collections.abc import Callable
import time

import numpy as np

from hexapod_common.conversions import quat_wxyz_to_xyzw, quat_xyzw_from_rotation
from hexapod_common.robot_config import RobotConfig
from hexapod_sim.sensors import RobotSensors
from hexapod_sim.simulator import HexapodSim, SimState
from hexapod_vmc.core.admissible_distribution import DistributionParams
from hexapod_vmc.core.body_hold import HoldGains
from hexapod_vmc.core.gain_scaling import GainScaling
from hexapod_vmc.core.gait_planner import GaitPlanner, TrackingParams
from hexapod_vmc.core.measurement import measurement_from_state
from hexapod_vmc.core.pendulum_balance import BalanceParams
from hexapod_vmc.core.stance_controller import StanceGains
from hexapod_vmc.core.state_estimator import Estimate
from hexapod_vmc.core.swing_controller import SwingGains
from hexapod_vmc.core.walking_controller import WalkingController, warm_up_kernels

from .metrics import Recorder, compute_metrics
from .spec import Scenario


def run_inprocess(scenario: Scenario, robot: RobotConfig | None = None,
                  stance: StanceGains | None = None, swing: SwingGains | None = None,
                  progress=None, frames: list | None = None, fps: float = 30.0,
                  sim_out: list | None = None,
                  distribution: DistributionParams | None = None,
                  touchdowns: bool = False,
                  hold: HoldGains | None = None,
                  on_state: Callable[[SimState], None] | None = None,
                  estimate: Callable[[SimState], Estimate] | None = None,
                  score_estimator: bool = True,
                  scaling: GainScaling | None = None) -> tuple[dict, dict]:
    """Run a scenario; returns (metrics, recorded arrays).

    The simulator and the planner take the scenario's ``simulator`` and ``planner``
    sections; ``stance`` and ``swing`` gains default to the declared ones. The controller is
    told the simulator's friction coefficient (``distribution`` overrides its parameters);
    ``hold``: the heading hold and path spring gains (declared defaults when None);
    ``scaling``: whether the stance and hold gains scale with the robot (core/gain_scaling;
    the declared default, on, when None).

    With ``touchdowns``, the feet's speeds over the ground at touchdown are logged
    (HexapodSim.log_touchdowns; a cost per physics step) into arrays["touchdowns"], and the
    legs the controller swung each tick (not in stance in the plan it applied) into
    arrays["swinging"] ((k, legs) bool, at arrays["t"]): swing_touchdown_slip's inputs.

    With ``frames`` (a list), the robot's qpos is appended at ``fps`` frames per second of
    simulated time, for render_video; ``sim_out`` receives the simulator (its model) and then
    the gait planner (e.g. its ``reflexes`` counters).
    ``on_state`` is called with every tick's simulator state before the control tick (an
    observer, e.g. a state estimator run beside the loop; the loop uses the true state).
    The scenario's ``sensors`` section (hexapod_sim.sensors.RobotSensors, as the simulator
    node publishes them) gives the loop its joint readings and foot switches: the exact
    ones unless its encoders or foot switches are enabled.
    With ``estimate`` (called with every tick's state, after ``on_state``; e.g.
    scenario.estimation.EstimatorBeside) the planner and the controller measure the body
    from what it returns, as a robot would: its attitude R_WB, twist v_B and w_B, height
    and position p_xy replace the simulator's, and its joint angles and rates (``q``,
    ``qd``) when it has them; the pendulum and target still come from the simulator. The
    recorded arrays and the metrics stay the simulator's truth. A scenario with
    ``options.estimator`` and no ``estimate`` given runs from an EstimatorBeside fed by the
    scenario's sensors (the IMU's default noise, seed 0, as the simulator node's ``imu.*``
    defaults); its figures are then in the metrics (``estimation``:
    estimation.EstimatorBeside.figures). A run from the truth (no ``estimate`` given) scores
    the same estimator run beside the loop (read-only) into ``estimation`` too, unless
    ``score_estimator`` is False.
    """
    robot = robot or scenario.robot_config()
    in_loop = beside = None
    # The sensors as the simulator node publishes them (the scenario's sensors section).
    sensors = RobotSensors(scenario.simulator.control_period, scenario.imu,
                           scenario.encoders, scenario.foot_switches)
    exact = sensors.exact_joints and sensors.exact_contact
    if estimate is None:
        from .estimation import EstimatorBeside
        if scenario.estimator:
            estimate = in_loop = EstimatorBeside(robot, sensors=sensors)
        elif score_estimator:
            beside = EstimatorBeside(robot, sensors=sensors)
    sim = HexapodSim(robot, scenario.simulator)
    planner = GaitPlanner(robot, scenario.planner, TrackingParams(enabled=scenario.track))
    balance = BalanceParams(enabled=scenario.balance) if scenario.balance else None
    distribution = distribution or DistributionParams(
        friction_coefficient=scenario.simulator.friction)
    controller = WalkingController(robot, stance, swing, balance, distribution, hold,
                                   scaling)
    timeline = scenario.timeline()
    pushes = sorted((p for p in scenario.pushes if p.walk_state is None), key=lambda p: p.t)
    # Pushes at a gait phase: applied from the first tick from their t whose plan is in
    # their walk state (before that tick's physics step).
    phased = sorted((p for p in scenario.pushes if p.walk_state is not None),
                    key=lambda p: p.t)
    push_log = []       # (start [s], duration [s]) of every push applied

    def apply(push, t: float) -> None:
        sim.push(push.force, push.torque, push.duration)
        push_log.append((t, push.duration))
    period = sim.config.control_period
    ticks = int(round(scenario.duration / period))
    rec = Recorder()
    frame_every = max(1, int(round(1.0 / (fps * period))))
    if sim_out is not None:
        sim_out.extend((sim, planner))
    if touchdowns:
        sim.log_touchdowns()
    previous_plan = None
    postures = [(seg.t, seg.posture) for seg in scenario.segments if seg.posture]
    legs = [(seg.t, name, back) for seg in scenario.segments for name, back in seg.legs]
    last_pose = None                # the timeline's pose last sent (a BodyPose)
    swinging: list[np.ndarray] = []
    fallen: list[bool] = []         # the planner's fall detection, per tick
    refused_requests: list = []     # (t, request, why): stand, sit and leg requests refused
    torque_max: list[float] = []    # the largest joint torque commanded, per tick
    warm_up_kernels(robot)      # as the nodes do at start-up: not timed
    wall0 = time.perf_counter()
    for k in range(ticks):
        s = sim.state()
        if on_state is not None:
            on_state(s)
        if beside is not None:
            beside(s)
        t = s.stamp_ns * 1e-9      # the time as the messages carry it (the tick's stamp)
        while pushes and pushes[0].t <= t + 1e-12:
            apply(pushes.pop(0), t)
        quat = quat_wxyz_to_xyzw(s.quat_WB)
        # The joints and the foot switches as /joint_states and /hexapod/foot_contacts
        # carry them (the exact ones unless the scenario enables their models).
        if exact:
            q, qd, contact = s.q, s.qd, s.contact
        else:
            r = sensors.read(s)
            q, qd, contact = r.q, r.qd, r.contact
        meas = measurement_from_state(t, q, qd, s.p_WB[2], quat, s.v_B, s.w_B, contact,
                                      s.p_WB[:2], (s.pendulum_angle, s.pendulum_rate),
                                      s.p_W_target[:2])
        if estimate is not None:    # through the quaternion, as the estimator node's /odom
            e = estimate(s)
            if e.q is not None:     # the joint readings it was made from
                q, qd = e.q, e.qd
            meas = measurement_from_state(t, q, qd, e.height,
                                          quat_xyzw_from_rotation(e.R_WB), e.v_B, e.w_B,
                                          contact, e.p_xy, (s.pendulum_angle,
                                                              s.pendulum_rate),
                                          s.p_W_target[:2])
        gait = timeline.gait(t)
        if gait and gait != planner.requested:     # WalkCommand.gait, as the ros backend
            planner.set_gait(gait)
        while postures and postures[0][0] <= t + 1e-12:     # the stand / sit services
            what = postures.pop(0)[1]
            why = planner.stand(t) if what == "stand" else planner.sit()
            if why:
                refused_requests.append((t, what, why))
        while legs and legs[0][0] <= t + 1e-12:            # the leg service
            _, name, back = legs.pop(0)
            why = planner.set_leg_service(name, back, t)
            if why:
                refused_requests.append((t, f"leg {'in' if back else 'out'} {name}", why))
        pose = timeline.pose(t)
        if pose != last_pose:       # sent when it changes, as the ros backend
            planner.set_pose(pose)
        last_pose = pose
        planner.set_command(*timeline.command(t), t)
        plan = planner.update(meas)
        while phased and phased[0].t <= t + 1e-12 and int(plan.walk_state) == phased[0].walk_state:
            apply(phased.pop(0), t)
        # Plan latency as in the ROS graph (controller_node): the controller applies the
        # plan made from the previous state (this one's on the first tick).
        applied = plan if previous_plan is None else previous_plan
        out = controller.update(meas, applied)
        previous_plan = plan
        fallen.append(plan.fallen)
        torque_max.append(float(np.abs(out.torques).max()))
        if touchdowns:
            swinging.append(~np.asarray(applied.stance, dtype=bool))
        rec.add(t, s.p_WB, quat, s.v_B, s.w_B, planner.command, int(plan.walk_state),
                plan.cycles, s.pendulum_angle, s.p_W_target[:2], sim.ground_below_body(),
                int(plan.posture))
        if frames is not None and k % frame_every == 0:
            frames.append(sim.data.qpos.copy())
        sim.step(out.torques)
        if progress is not None and k % 250 == 0:
            progress(k / ticks)
    wall = time.perf_counter() - wall0
    arrays = rec.arrays()
    arrays["pushes"] = np.array(push_log, dtype=float).reshape(-1, 2)
    arrays["fallen"] = np.array(fallen, dtype=bool)     # in-process only, like touchdowns
    arrays["torque_max"] = np.array(torque_max, dtype=float)
    arrays["refused_requests"] = refused_requests
    # In-process only (MuJoCo's foot velocities; not in metrics.json, which both backends
    # write alike): (time [s], leg, speed over the ground [m/s]) of every touchdown.
    if touchdowns:
        arrays["touchdowns"] = np.array(sim.touchdowns, dtype=float).reshape(-1, 3)
        arrays["swinging"] = np.array(swinging, dtype=bool).reshape(-1, robot.num_legs)
    metrics = compute_metrics(arrays, scenario, wall, planner.params.body_height)
    if in_loop is not None or beside is not None:
        metrics["estimation"] = (in_loop or beside).figures(scenario.settle_time)
    return metrics, arrays


def swing_touchdown_slip(touchdowns: np.ndarray, times: np.ndarray, swinging: np.ndarray,
                         settle_time: float, grace: float = 0.004) -> dict:
    """Median, 90th percentile and count of each swing's first contact speed over the ground.

    ``touchdowns``: run_inprocess's (n, 3) array (time, leg, speed [m/s]: every contact
    start, HexapodSim.log_touchdowns); ``times`` (k,) and ``swinging`` (k, legs) bool: the
    control ticks and the legs the controller swung in each (not in stance). A swing is a
    leg's run of swinging ticks from t0 to t1; its first contact is the leg's first contact
    start after t0 and at most ``grace`` after t1 (a foot that is down is handed to the
    stance distribution at the tick its switch reads contact). Swings that start before
    ``settle_time`` are left out; a swing without a contact adds nothing. Contacts of stance
    feet (a foot that slid off, a bounce, an unloaded foot's contact flicker) are not
    touchdowns here: touchdown_slip counts every contact start.
    """
    times = np.asarray(times, dtype=float)
    swinging = np.asarray(swinging, dtype=bool)
    speeds = []
    for leg in range(swinging.shape[1]):
        s = swinging[:, leg]
        starts = np.flatnonzero(s & ~np.r_[False, s[:-1]])
        ends = np.flatnonzero(s & ~np.r_[s[1:], False])
        ev = touchdowns[touchdowns[:, 1] == leg]
        for a, b in zip(starts, ends):
            t0, t1 = times[a], times[b] + grace
            if t0 < settle_time:
                continue
            hit = ev[(ev[:, 0] > t0) & (ev[:, 0] <= t1)]
            if len(hit):
                speeds.append(hit[0, 2])
    v = np.array(speeds)
    if not v.size:
        return {"median": None, "p90": None, "count": 0}
    return {"median": float(np.median(v)), "p90": float(np.percentile(v, 90)),
            "count": int(v.size)}


def touchdown_slip(touchdowns: np.ndarray, settle_time: float) -> dict:
    """Median, 90th percentile and count of the feet's speeds over the ground at touchdown.

    ``touchdowns``: run_inprocess's (n, 3) array; those after ``settle_time`` count [m/s].
    """
    v = touchdowns[touchdowns[:, 0] >= settle_time, 2]
    if not v.size:
        return {"median": None, "p90": None, "count": 0}
    return {"median": float(np.median(v)), "p90": float(np.percentile(v, 90)),
            "count": int(v.size)}
