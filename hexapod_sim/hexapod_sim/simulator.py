"""ROS-free MuJoCo simulator of the hexapod: load, check, reset, step, read state.

One control tick is ``control_period / timestep`` physics steps with the joint torques held
constant (zero-order hold). Frames: world frame "odom" {W} (z up), body frame {B}
("base_link", x forward, y left, z up). MuJoCo quaternions are w-first; this class gives
both the quaternion (w, x, y, z) and the rotation matrix R_WB, and the ROS nodes convert
to ROS order in one place (hexapod_common.conversions).

Initial pose (:meth:`HexapodSim.reset`): body level at the nominal height plus the foot
radius, heading +x at the origin, joints at the inverse kinematics of the nominal stance
(config/robot.yaml), all feet touching the ground, zero velocity; ``initial_drop`` lifts
the whole robot by that much. With ``start_posture: lying`` the body instead lies level on
its belly (its centre half the body's height up) with every leg folded
(``FOLDED_LEG``: the thigh raised, the shank folded under it, the foot just clear of the
ground), for a stand-up (hexapod_vmc/core/posture.py).
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass
import math

import mujoco
import numpy as np

from hexapod_common.jit import kernel
from hexapod_common.kinematics import LegKinematics
from hexapod_common.params import param, validate
from hexapod_common.robot_config import RobotConfig

from .model import BASE_BODY, build_model, check_model
from .terrain import TERRAINS, start_attitude, start_height


@kernel
def foot_forces_kernel(geom1, geom2, efc_address, dim, friction, frame, efc_force,
                       leg_of_geom, forces_W):  # pragma: no cover (compiled)
    """Sum the ground reaction force on each foot in {W} [N] over its contacts.

    Ground reaction force on each foot in {W} [N], summed over its contacts, into ``forces_W`` (6,
    3); returns False (and leaves the rest to the caller) if a foot contact is not a condim-3
    contact.

    The contact-frame force is decoded from the four pyramid-edge forces in efc_force
    (pyramidal cone: edges n +- mu_i t_i, so normal = their sum and tangential_i =
    mu_i (f_2i - f_2i+1)), as mj_contactForce does; ``frame`` rows are the contact axes
    (normal first) in {W}. The normal points from geom1 to geom2, so the force on geom1
    is minus it. A contact beyond its margin (no constraint rows) carries no force.
    """
    forces_W[:] = 0.0
    for i in range(geom1.shape[0]):
        leg1, leg2 = leg_of_geom[geom1[i]], leg_of_geom[geom2[i]]
        if leg1 < 0 and leg2 < 0:
            continue
        if dim[i] != 3:
            return False
        a = efc_address[i]
        if a < 0:
            continue
        f0, f1, f2, f3 = efc_force[a], efc_force[a + 1], efc_force[a + 2], efc_force[a + 3]
        fn = f0 + f1 + f2 + f3
        ft1 = friction[i, 0] * (f0 - f1)
        ft2 = friction[i, 1] * (f2 - f3)
        leg, sign = (leg1, -1.0) if leg1 >= 0 else (leg2, 1.0)
        for j in range(3):
            forces_W[leg, j] += sign * (fn * frame[i, j] + ft1 * frame[i, 3 + j]
                                        + ft2 * frame[i, 6 + j])
    return True


@kernel
def all_finite_kernel(values):  # pragma: no cover (compiled)
    """Return whether every value of the 1-D array ``values`` is finite."""
    for i in range(values.shape[0]):
        if not math.isfinite(values[i]):
            return False
    return True


@kernel
def state_sound_kernel(qpos, qvel, runaway_speed):  # pragma: no cover (compiled)
    """Return whether a state is sound: qpos and qvel finite and no rate above runaway_speed."""
    for i in range(qpos.shape[0]):
        if not math.isfinite(qpos[i]):
            return False
    for i in range(qvel.shape[0]):
        v = qvel[i]
        if not math.isfinite(v) or abs(v) > runaway_speed:
            return False
    return True


def state_layout(n_joints: int, n_feet: int) -> tuple[tuple[str, int, tuple], ...]:
    """SimState's arrays in the one buffer state() fills per tick: (field, offset, shape).

    The joints' angles, rates and torques, then the body's position, quaternion, rotation
    matrix and velocities, then the feet's positions (read_state_kernel's order).
    """
    shapes = (("q", (n_joints,)), ("qd", (n_joints,)), ("tau", (n_joints,)), ("p_WB", (3,)),
              ("quat_WB", (4,)), ("R_WB", (3, 3)), ("v_W", (3,)), ("w_W", (3,)),
              ("v_B", (3,)), ("w_B", (3,)), ("p_WF", (n_feet, 3)))
    layout, offset = [], 0
    for name, shape in shapes:
        layout.append((name, offset, shape))
        offset += math.prod(shape)
    return tuple(layout)


@kernel
def read_state_kernel(qpos, qvel, xmat, actuator_force, site_xpos, q_adr, qd_adr, act_ids,
                      foot_sites, base_id, root_qpos, root_qvel,
                      out):  # pragma: no cover (compiled)
    """Fill ``out`` with the state's arrays in state_layout's order.

    The joints' angles, rates and applied torques at ``q_adr``, ``qd_adr``, ``act_ids``;
    the free joint's position and quaternion at ``root_qpos``, its velocities at
    ``root_qvel`` (linear in {W}, angular in {B}); the base body's rotation matrix; the
    angular velocity in {W} and the linear one in {B}; the foot sites' positions.
    """
    n = q_adr.shape[0]
    for i in range(n):
        out[i] = qpos[q_adr[i]]
        out[n + i] = qvel[qd_adr[i]]
        out[2 * n + i] = actuator_force[act_ids[i]]
    b = 3 * n               # p_WB, quat_WB at b, b + 3; R_WB at b + 7; v_W, w_W, v_B, w_B
    for j in range(3):
        out[b + j] = qpos[root_qpos + j]
        out[b + 16 + j] = qvel[root_qvel + j]
        out[b + 25 + j] = qvel[root_qvel + 3 + j]
    for j in range(4):
        out[b + 3 + j] = qpos[root_qpos + 3 + j]
    r = b + 7
    for j in range(9):
        out[r + j] = xmat[base_id, j]
    for i in range(3):      # w_W = R_WB w_B, v_B = R_WB^T v_W
        out[b + 19 + i] = (out[r + 3 * i] * out[b + 25] + out[r + 3 * i + 1] * out[b + 26]
                           + out[r + 3 * i + 2] * out[b + 27])
        out[b + 22 + i] = (out[r + i] * out[b + 16] + out[r + 3 + i] * out[b + 17]
                           + out[r + 6 + i] * out[b + 18])
    f = b + 28
    for k in range(foot_sites.shape[0]):
        for j in range(3):
            out[f + 3 * k + j] = site_xpos[foot_sites[k], j]


TARGET_PATHS = ("none", "static", "circle", "line", "figure_eight", "stop_go")
START_POSTURES = ("standing", "lying")
#: A folded leg's joint angles (hip_z, hip_x, knee) [rad] when lying: the thigh raised
#: 1 rad, the shank folded 2.4 rad under it (the foot 15 mm below the hip).
FOLDED_LEG = (0.0, 1.0, -2.4)


@dataclass(frozen=True)
class SimConfig:
    """Simulator parameters (mirrored in config/simulator.yaml)."""

    timestep: float = param(0.001, "s", 1e-5, 0.01, doc="physics timestep")
    control_period: float = param(0.002, "s", 1e-4, 0.1,
                                  doc="control tick (500 Hz); a whole multiple of timestep")
    friction: float = param(1.0, "-", 0.0, 5.0,
                            doc="sliding friction coefficient of the feet and the ground")
    contact_threshold: float = param(0.2, "N", 0.0, 100.0,
                                     doc="normal force above which a foot switch reads contact")
    initial_drop: float = param(0.0, "m", 0.0, 1.0, doc="lift of the initial pose")
    start_posture: str = param("standing", "-",
                               doc="the initial pose: standing (on the nominal stance) or "
                                   "lying (on the belly, legs folded: stand it up with the "
                                   "planner's stand service)")
    pendulum: bool = param(False, "-", doc="add the §6.1 pendulum on the back")
    pendulum_length: float = param(0.30, "m", 0.01, 2.0, doc="pendulum length (thesis: 30 cm)")
    pendulum_mass: float = param(0.18, "kg", 0.001, 5.0, doc="pendulum mass (thesis: 0.18 kg)")
    pendulum_initial_angle: float = param(0.0, "rad", -1.0, 1.0,
                                          doc="initial pendulum angle about body y")
    target_path: str = param("none", "-",
                             doc="target object path: none, static, circle, line, "
                                 "figure_eight (a lemniscate of Gerono, target_radius wide "
                                 "each side, its phase advancing target_speed / "
                                 "target_radius rad/s) or stop_go (a line, moving "
                                 "target_move_time then standing target_stop_time, "
                                 "repeated)")
    target_center: tuple = param((1.0, 0.0), "m", -100.0, 100.0,
                                 doc="circle or figure-eight centre, or line start (x, y) "
                                     "in the world")
    target_radius: float = param(0.5, "m", 0.0, 100.0, doc="circle or figure-eight radius")
    target_speed: float = param(0.1, "m/s", -10.0, 10.0, doc="speed along the path")
    target_heading: float = param(0.0, "rad", -7.0, 7.0,
                                  doc="direction of a line or stop_go path")
    target_move_time: float = param(4.0, "s", 0.01, 1000.0,
                                    doc="stop_go: how long the target moves each time")
    target_stop_time: float = param(3.0, "s", 0.0, 1000.0,
                                    doc="stop_go: how long it then stands")
    target_height: float = param(0.15, "m", 0.0, 10.0, doc="target height")
    runaway_speed: float = param(300.0, "rad/s", 1.0, 1e9,
                                 doc="a joint rate or body rate [rad/s, m/s] above this "
                                     "counts as diverged physics (walking: below 50)")
    terrain_boxes: tuple = param((), "m", -100.0, 100.0,
                                 doc="static boxes (x, y, z, half_x, half_y, half_z); "
                                     "flat ground when empty", inner=6)
    terrain: str = param("flat", "-",
                         doc="a course ahead of the robot (hexapod_sim.terrain): flat, "
                             "step_up, step_down, stairs, obstacle, slope, cross_slope or "
                             "rough")
    terrain_start: float = param(0.6, "m", -10.0, 100.0,
                                 doc="x where the course begins (the robot starts at 0)")
    terrain_height: float = param(0.04, "m", 0.0, 0.5,
                                  doc="step, stair riser or obstacle height; rough ground's "
                                      "amplitude (+- about its mean level)")
    terrain_length: float = param(3.0, "m", 0.01, 100.0,
                                  doc="step_up plateau, stair tread, obstacle depth, slope "
                                      "ramp (along it), cross slope (from terrain_start) "
                                      "or rough ground length")
    terrain_width: float = param(2.0, "m", 0.1, 100.0, doc="course width, centred on y = 0")
    terrain_steps: int = param(3, "-", 1, 100, doc="stairs: number of steps")
    terrain_angle: float = param(0.2618, "rad", 0.0, 0.8,
                                 doc="slope or cross slope angle (15 deg)")
    terrain_correlation: float = param(0.05, "m", 0.0, 10.0,
                                       doc="rough ground: correlation length (the filter's "
                                           "sigma)")
    terrain_seed: int = param(0, "-", 0, 2 ** 31 - 1, doc="rough ground: random seed")
    actuator_delay: float = param(0.0, "s", 0.0, 1.0,
                                  doc="transport delay of the torque commands (a whole "
                                      "number of control periods; 0: none)")
    actuator_time_constant: float = param(0.0, "s", 0.0, 1.0,
                                          doc="first-order lag of the applied torque behind "
                                              "the (delayed) command, per physics step (0: "
                                              "none)")
    actuator_no_load_speed: float = param(0.0, "rad/s", 0.0, 1e4,
                                          doc="torque-speed curve: a joint driven in its "
                                              "direction of motion gets at most torque_limit "
                                              "* (1 - |rate| / this) (a DC motor's line; "
                                              "braking keeps the full limit; 0: no curve)")
    # Faults of the command link, injected on purpose (deterministic: seeded, by tick). A
    # lost command leaves the actuators on the last command that arrived, as a late or
    # missing command does in realtime.
    command_loss_rate: float = param(0.0, "-", 0.0, 1.0,
                                     doc="share of the control ticks whose torque command "
                                         "is lost (drawn per tick from command_fault_seed; "
                                         "0: none)")
    command_stall_period: float = param(0.0, "s", 0.0, 1e4,
                                        doc="once every this long the link stalls: the "
                                            "commands of command_stall_time in a row are "
                                            "lost (0: never)")
    command_stall_time: float = param(0.02, "s", 0.0, 10.0,
                                      doc="length of each stall of command_stall_period")
    command_fault_seed: int = param(0, "-", 0, 2 ** 31 - 1,
                                    doc="seed of command_loss_rate's draws")

    def __post_init__(self) -> None:
        ratio = self.control_period / self.timestep
        if abs(ratio - round(ratio)) > 1e-9 or round(ratio) < 1:
            raise ValueError(f"parameter 'control_period' = {self.control_period} must be a "
                             f"whole multiple of 'timestep' = {self.timestep}")
        for name in ("actuator_delay", "command_stall_period", "command_stall_time"):
            ticks = getattr(self, name) / self.control_period
            if abs(ticks - round(ticks)) > 1e-9:
                raise ValueError(f"parameter '{name}' = {getattr(self, name)} must be a whole "
                                 f"multiple of 'control_period' = {self.control_period}")
        if self.command_stall_period and self.command_stall_time >= self.command_stall_period:
            raise ValueError(f"parameter 'command_stall_time' = {self.command_stall_time} s "
                             "must be shorter than 'command_stall_period' = "
                             f"{self.command_stall_period} s")
        if self.target_path not in TARGET_PATHS:
            raise ValueError(f"parameter 'target_path' = {self.target_path!r} must be one of "
                             + ", ".join(TARGET_PATHS))
        if self.start_posture not in START_POSTURES:
            raise ValueError(f"parameter 'start_posture' = {self.start_posture!r} must be one "
                             "of " + ", ".join(START_POSTURES))
        if self.terrain not in TERRAINS:
            raise ValueError(f"parameter 'terrain' = {self.terrain!r} must be one of "
                             + ", ".join(TERRAINS))
        for i, box in enumerate(self.terrain_boxes):
            if len(box) != 6:
                raise ValueError(f"parameter 'terrain_boxes[{i}]' = {box!r} needs 6 values")

    @property
    def substeps(self) -> int:
        return int(round(self.control_period / self.timestep))

    @property
    def delay_ticks(self) -> int:
        """The actuator delay in control ticks."""
        return int(round(self.actuator_delay / self.control_period))


@dataclass(frozen=True)
class SimState:
    """Everything the simulator measures at one instant (arrays are copies).

    Attributes:
        time: simulation time [s] (MuJoCo's, a sum of timesteps: it drifts from the tick
            grid, by 0.5 ns at 180.964 s and 275 ns after an hour).
        tick: control ticks since reset.
        stamp_ns: the tick's time in integer nanoseconds, tick x control_period, exact at
            any length of run: what the messages are stamped with.
        q, qd, tau: (18,) joint angles [rad], rates [rad/s], applied torques [N*m],
            in config joint order.
        p_WB: (3,) body position in {W} [m].
        quat_WB: (4,) body orientation, MuJoCo order (w, x, y, z).
        R_WB: (3, 3) body orientation.
        v_W, w_W: (3,) body linear [m/s] and angular [rad/s] velocity in {W}.
        v_B, w_B: (3,) the same in {B} (REP 105 odometry twist).
        p_WF: (6, 3) foot positions in {W} [m].
        contact: (6,) foot switch readings.
        f_contact_W: (6, 3) ground reaction force on each foot in {W} [N].
        pendulum_angle, pendulum_rate: about body y [rad], [rad/s] (NaN without pendulum).
        p_W_target: (3,) target position [m] (NaN without target).
    """

    time: float
    tick: int
    stamp_ns: int
    q: np.ndarray
    qd: np.ndarray
    tau: np.ndarray
    p_WB: np.ndarray
    quat_WB: np.ndarray
    R_WB: np.ndarray
    v_W: np.ndarray
    w_W: np.ndarray
    v_B: np.ndarray
    w_B: np.ndarray
    p_WF: np.ndarray
    contact: np.ndarray
    f_contact_W: np.ndarray
    pendulum_angle: float
    pendulum_rate: float
    p_W_target: np.ndarray


def _as_index(ids: np.ndarray) -> slice | np.ndarray:
    """``ids`` as a slice when they are consecutive, else the array itself."""
    ids = np.asarray(ids)
    if ids.size and np.array_equal(ids, np.arange(ids[0], ids[0] + ids.size)):
        return slice(int(ids[0]), int(ids[0]) + ids.size)
    return ids


class HexapodSim:
    """MuJoCo hexapod. ``step(tau)`` advances one control tick; ``state()`` reads it out.

    Args:
        robot: robot description; the model is checked against it at construction.
        config: simulator parameters.
        model_path: MJCF file of one's own; by default the model is generated from
            ``robot`` (hexapod_sim.robot_model).
    """

    def __init__(self, robot: RobotConfig | None = None, config: SimConfig | None = None,
                 model_path: str | None = None) -> None:
        self.robot = robot or RobotConfig()
        self.config = config or SimConfig()
        validate(self.config)
        #: The control period in integer nanoseconds: SimState.stamp_ns is tick x this.
        self.period_ns = int(round(self.config.control_period * 1e9))
        self.model = build_model(self.config, model_path, self.robot)
        check_model(self.model, self.robot)
        # A diverging step must not silently restart the simulation at t = 0 (MuJoCo's
        # auto-reset): step() detects it and restores the tick's start instead.
        self.model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_AUTORESET
        self.data = mujoco.MjData(self.model)
        # MuJoCo's unstable-acceleration warning counter (a view into self.data, read
        # twice a tick: looked up once).
        self._bad_qacc = self.data.warning[mujoco.mjtWarning.mjWARN_BADQACC]
        m = self.model
        names = self.robot.joint_names
        self.qpos_adr = np.array([m.jnt_qposadr[m.joint(n).id] for n in names])
        self.qvel_adr = np.array([m.jnt_dofadr[m.joint(n).id] for n in names])
        self.actuator_ids = np.array([m.actuator(n).id for n in names])
        # The same as slices when the ids are consecutive (they are in the packaged
        # model): slicing is cheaper than fancy indexing, per tick.
        self._q_index = _as_index(self.qpos_adr)
        self._qd_index = _as_index(self.qvel_adr)
        self._act_index = _as_index(self.actuator_ids)
        self.base_id = m.body(BASE_BODY).id
        root = m.body(BASE_BODY).jntadr[0]
        self.root_qpos = m.jnt_qposadr[root]
        self.root_qvel = m.jnt_dofadr[root]
        legs = self.robot.leg_names
        self.foot_geoms = np.array([m.geom(f"{leg}_foot").id for leg in legs])
        self.foot_sites = np.array([m.site(f"{leg}_foot").id for leg in legs])
        # geom id -> leg index, -1 for geoms that are not feet (vectorised lookup).
        self._leg_of_geom = np.full(self.model.ngeom, -1, dtype=int)
        self._leg_of_geom[self.foot_geoms] = np.arange(len(self.foot_geoms))
        self._pyramidal = self.model.opt.cone == mujoco.mjtCone.mjCONE_PYRAMIDAL
        self._warm_up_foot_forces()
        all_finite_kernel(np.zeros(len(self.actuator_ids)))   # step()'s checks, loaded now
        layout = state_layout(len(self.qpos_adr), len(self.foot_sites))
        self._state_size = sum(math.prod(shape) for _, _, shape in layout)
        self._state_views = tuple((slice(i, i + math.prod(shape)),
                                   shape if len(shape) > 1 else None) for _, i, shape in layout)
        self._no_target = np.full(3, np.nan)
        self._state_index = (np.asarray(self.qpos_adr, np.int64),
                             np.asarray(self.qvel_adr, np.int64),
                             np.asarray(self.actuator_ids, np.int64),
                             np.asarray(self.foot_sites, np.int64), int(self.base_id),
                             int(self.root_qpos), int(self.root_qvel))
        state_sound_kernel(self.data.qpos, self.data.qvel, 1.0)
        self.pendulum_joint = m.joint("pendulum").id if self.config.pendulum else None
        self.target_mocap = (m.body_mocapid[m.body("target").id]
                             if self.config.target_path != "none" else None)
        self.torque_limit = self.robot.torque_limit
        self.kinematics = LegKinematics.from_config(self.robot)
        self._push_until = -1.0
        self._push_wrench = np.zeros(6)
        #: (time [s], reason) of every control tick whose physics diverged (step()).
        self.divergences: list[tuple[float, str]] = []
        #: (time [s], leg, horizontal foot speed [m/s]) of every touchdown, when logged
        #: (log_touchdowns); None otherwise.
        self.touchdowns: list[tuple[float, int, float]] | None = None
        self._touching = np.zeros(len(self.foot_geoms), dtype=bool)
        self.reset()

    # Set-up ----------------------------------------------------------------------------
    def nominal_joint_angles(self) -> np.ndarray:
        """(18,) joint angles of the nominal stance (inverse kinematics)."""
        return self.kinematics.inverse(np.array(self.robot.nominal_foot_positions)).reshape(-1)

    def initial_joint_angles(self) -> np.ndarray:
        """(18,) joint angles of the initial pose (start_posture: standing or lying)."""
        if self.config.start_posture == "lying":
            return np.tile(np.array(FOLDED_LEG, dtype=float), self.robot.num_legs)
        return self.nominal_joint_angles()

    def reset(self, q: np.ndarray | None = None) -> SimState:
        """Back to the documented initial pose (or joint angles ``q``, (18,))."""
        m, d = self.model, self.data
        mujoco.mj_resetData(m, d)
        q0 = self.initial_joint_angles() if q is None else np.asarray(q, dtype=float)
        if q0.shape != (len(self.qpos_adr),) or not np.all(np.isfinite(q0)):
            raise ValueError(f"q must be {len(self.qpos_adr)} finite joint angles, got {q0!r}")
        feet = self.kinematics.foot_positions(q0.reshape(-1, 3))
        quat = start_attitude(self.config)
        tilt = 1.0 - 2.0 * (quat[1] ** 2 + quat[2] ** 2)        # cos of the tilt from level
        lowest = -feet[:, 2].min() + self.robot.foot_radius
        if self.config.start_posture == "lying":    # on the belly (feet clear of the ground)
            lowest = max(lowest, 0.5 * self.robot.body_height + 1e-4)
        height = ((lowest + self.config.initial_drop) / tilt + start_height(self.config))
        d.qpos[self.root_qpos:self.root_qpos + 7] = [0, 0, height, *quat]
        d.qpos[self.qpos_adr] = q0
        if self.pendulum_joint is not None:
            d.qpos[m.jnt_qposadr[self.pendulum_joint]] = self.config.pendulum_initial_angle
        self.tick = 0
        self._delayed: deque[np.ndarray] = deque()  # commands in transit (actuator_delay)
        self._arrived: np.ndarray | None = None     # the last command not lost (command_*)
        self._fault_rng = np.random.default_rng(self.config.command_fault_seed)
        #: Commands lost to the injected link faults (SimConfig.command_*) since the reset.
        self.lost_commands = 0
        self._applied: np.ndarray | None = None     # the lagged torques (actuator_time_constant)
        self._diverged_in_a_row = 0
        self._push_until = -1.0
        self._pushing = False           # mj_resetData cleared xfrc_applied
        self._update_target()
        mujoco.mj_forward(m, d)
        return self.state()

    # Stepping --------------------------------------------------------------------------
    def step(self, tau: np.ndarray) -> None:
        """Hold joint torques ``tau`` (18,) [N*m] for one control tick.

        Torques beyond the actuator limit are saturated by the actuators (ctrlrange).
        With the actuator options (SimConfig.actuator_*), what is applied is the command
        of ``actuator_delay`` before (the first command stands in for the ones before it),
        lagging behind it with ``actuator_time_constant`` and limited by the torque-speed
        curve, each physics step.
        Raises ValueError for a wrong length or non-finite values (the node rejects such
        commands before they get here). A tick whose physics diverges (MuJoCo's unstable
        acceleration warning, or a non-finite state) is undone: the state and time of its
        start are restored, a push is cancelled, and ``divergences`` records it; MuJoCo's
        own auto-reset to t = 0 is off.
        """
        tau = np.asarray(tau, dtype=float)
        if tau.shape != (len(self.actuator_ids),):
            raise ValueError(f"tau must have {len(self.actuator_ids)} values, got {tau.shape}")
        if not all_finite_kernel(tau):
            raise ValueError(f"tau holds non-finite values: {tau.tolist()}")
        m, d = self.model, self.data
        c = self.config
        t0, q0, v0 = d.time, d.qpos.copy(), d.qvel.copy()
        bad_qacc = self._bad_qacc.number
        if c.command_loss_rate > 0.0 or c.command_stall_period > 0.0:
            tau = self._through_link(tau)
        if c.delay_ticks:           # the command of delay_ticks ticks ago
            if not self._delayed:
                self._delayed.extend([tau.copy()] * c.delay_ticks)
            self._delayed.append(tau.copy())
            tau = self._delayed.popleft()
        lag = c.actuator_time_constant > 0.0
        curve = c.actuator_no_load_speed > 0.0
        if not (lag or curve):
            d.ctrl[self._act_index] = tau
        if lag and self._applied is None:
            self._applied = tau.copy()
        for _ in range(self.config.substeps):
            if lag or curve:
                self._actuate(tau)
            if d.time < self._push_until:
                d.xfrc_applied[self.base_id] = self._push_wrench
                self._pushing = True
            elif self._pushing:
                d.xfrc_applied[self.base_id] = 0.0
                self._pushing = False
            if self.target_mocap is not None:
                self._update_target()
            mujoco.mj_step(m, d)
            if self.touchdowns is not None:
                self._log_touchdowns()
        if (self._bad_qacc.number != bad_qacc
                or not state_sound_kernel(d.qpos, d.qvel, c.runaway_speed)):
            self._recover(t0, q0, v0)
            return
        self._diverged_in_a_row = 0
        # mj_step leaves the positions derived from qpos (xmat, site_xpos) at the state
        # before its last integration; bring them up to the new qpos for state().
        mujoco.mj_kinematics(m, d)
        self.tick += 1

    def _through_link(self, tau: np.ndarray) -> np.ndarray:
        """Return the command that reaches the actuators this tick under the link faults.

        A lost one (a command_loss_rate draw, or a tick of a stall) leaves the last command
        that arrived; the first command always arrives. One draw per tick, in tick order,
        so a run is the same in-process and through the nodes.
        """
        c = self.config
        lost = c.command_loss_rate > 0.0 and self._fault_rng.random() < c.command_loss_rate
        period = int(round(c.command_stall_period / c.control_period))
        if period and self.tick >= period:
            lost |= self.tick % period < int(round(c.command_stall_time / c.control_period))
        if lost and self._arrived is not None:
            self.lost_commands += 1
            return self._arrived
        self._arrived = tau.copy()
        return tau

    def _actuate(self, command: np.ndarray) -> None:
        """Write one physics step's applied torques: the lag, then the torque-speed curve."""
        c, d = self.config, self.data
        if c.actuator_time_constant > 0.0:
            a = -math.expm1(-self.model.opt.timestep / c.actuator_time_constant)
            self._applied += a * (command - self._applied)
            tau = self._applied.copy()
        else:
            tau = command.copy()
        if c.actuator_no_load_speed > 0.0:
            qd = d.qvel[self._qd_index]
            limit = self.robot.torque_limit * np.clip(
                1.0 - np.abs(qd) / c.actuator_no_load_speed, 0.0, 1.0)
            driving = tau * qd > 0.0
            tau[driving] = np.clip(tau[driving], -limit[driving], limit[driving])
        d.ctrl[self._act_index] = tau

    def _recover(self, t0: float, q0: np.ndarray, v0: np.ndarray) -> None:
        """Undo a diverged control tick; time is kept and a push cancelled.

        Diverged: MuJoCo's unstable-acceleration warning, a non-finite state, or a rate above
        ``runaway_speed``. The divergence is recorded in ``divergences`` (the node reports it
        at ERROR). A push is the usual cause (the only unbounded input a model can get); it
        ends here. What is restored depends on how many ticks in a row diverged: the first,
        the tick's start (positions and velocities); the second, its positions at rest (the
        start was already running away, e.g. a robot tumbling with its legs spinning, and
        its velocities would diverge again on every retry, freezing the simulation at that
        time); a third and later, the initial pose (``reset``) at the current time.
        """
        m, d = self.model, self.data
        if not (np.isfinite(d.qpos).all() and np.isfinite(d.qvel).all()):
            reason = "non-finite state"
        elif np.abs(d.qvel).max() > self.config.runaway_speed:
            reason = f"a rate above runaway_speed = {self.config.runaway_speed:g}"
        else:
            reason = "MuJoCo: unstable acceleration (mjWARN_BADQACC)"
        self._diverged_in_a_row += 1
        if self._diverged_in_a_row >= 3:
            tick = self.tick
            self.reset()
            self.tick = tick
            d.time = t0
            reason += "; back to the initial pose"
        else:
            d.qpos[:], d.time = q0, t0
            d.qvel[:] = v0 if self._diverged_in_a_row == 1 else 0.0
            if self._diverged_in_a_row == 2:
                reason += "; at rest"
        d.qacc_warmstart[:] = 0.0
        d.xfrc_applied[:] = 0.0
        self._push_until, self._pushing = -1.0, False
        mujoco.mj_forward(m, d)
        self.divergences.append((float(t0), reason))

    def log_touchdowns(self) -> None:
        """Record each foot's speed over the ground at the start of every contact from now on.

        Per physics step, from MuJoCo: a foot geom that is in contact and was not at the step
        before touches down; its site's horizontal velocity in {W} at that instant (before
        the contact's first impulse) is appended to ``touchdowns``. Costs a little per step,
        so it is off unless asked for.
        """
        self.touchdowns = []
        self._touching = self._feet_in_contact()

    def _feet_in_contact(self) -> np.ndarray:
        d = self.data
        touching = np.zeros(len(self.foot_geoms), dtype=bool)
        if d.ncon:
            con = d.contact
            for legs in (self._leg_of_geom[con.geom1], self._leg_of_geom[con.geom2]):
                touching[legs[legs >= 0]] = True
        return touching

    def _log_touchdowns(self) -> None:
        # After mj_step, d.contact and d.cvel both belong to the positions at the start of
        # that step: the velocity is the one the foot arrived with.
        touching = self._feet_in_contact()
        new = np.flatnonzero(touching & ~self._touching)
        self._touching = touching
        if new.size:
            vel = np.empty(6)
            for leg in new.tolist():
                mujoco.mj_objectVelocity(self.model, self.data, mujoco.mjtObj.mjOBJ_SITE,
                                         int(self.foot_sites[leg]), vel, 0)
                self.touchdowns.append((float(self.data.time), leg, math.hypot(vel[3], vel[4])))

    def push(self, force_W: np.ndarray, torque_W: np.ndarray, duration: float) -> None:
        """Push the body for a while.

        Apply a constant force [N] and torque [N*m] (world frame) at the body's centre of mass for
        ``duration`` [s] from now.
        """
        f = np.asarray(force_W, dtype=float).reshape(3)
        t = np.asarray(torque_W, dtype=float).reshape(3)
        if not (np.all(np.isfinite(f)) and np.all(np.isfinite(t))):
            raise ValueError(f"push force {f.tolist()} / torque {t.tolist()} must be finite")
        if not (math.isfinite(duration) and duration > 0):
            raise ValueError(f"push duration must be > 0 s, got {duration!r}")
        self._push_wrench = np.concatenate([f, t])
        self._push_until = self.data.time + duration

    def _update_target(self) -> None:
        if self.target_mocap is None:
            return
        c = self.config
        t = self.data.time
        cx, cy = c.target_center
        if c.target_path == "circle" and c.target_radius > 0:
            phase = c.target_speed * t / c.target_radius
            pos = [cx + c.target_radius * math.cos(phase), cy + c.target_radius * math.sin(phase)]
        elif c.target_path == "figure_eight" and c.target_radius > 0:
            phase = c.target_speed * t / c.target_radius
            pos = [cx + c.target_radius * math.sin(phase),
                   cy + 0.5 * c.target_radius * math.sin(2.0 * phase)]
        elif c.target_path in ("line", "stop_go"):
            moved = t
            if c.target_path == "stop_go":      # time spent moving so far
                cycle = c.target_move_time + c.target_stop_time
                n, rest = divmod(t, cycle)
                moved = n * c.target_move_time + min(rest, c.target_move_time)
            pos = [cx + c.target_speed * moved * math.cos(c.target_heading),
                   cy + c.target_speed * moved * math.sin(c.target_heading)]
        else:
            pos = [cx, cy]
        self.data.mocap_pos[self.target_mocap] = [*pos, c.target_height]

    # Reading ---------------------------------------------------------------------------
    def ground_below_body(self) -> float:
        """Height [m] of the ground under the body's centre: 0 on flat ground.

        With a terrain course or boxes, a ray cast down from just below the body (its own
        geom excluded; the legs are not below its centre while it stands).
        """
        c = self.config
        if c.terrain == "flat" and not c.terrain_boxes:
            return 0.0
        p = self.data.xpos[self.base_id]
        hit = np.zeros(1, np.int32)
        dist = mujoco.mj_ray(self.model, self.data, np.array([p[0], p[1], p[2] - 0.02]),
                             np.array([0.0, 0.0, -1.0]), None, 1, self.base_id, hit)
        return float(p[2] - 0.02 - dist) if dist >= 0 else 0.0

    def foot_contacts(self) -> tuple[np.ndarray, np.ndarray]:
        """(6,) contact flags and (6, 3) ground reaction forces on the feet in {W} [N]."""
        d = self.data
        forces = np.zeros((len(self.foot_geoms), 3))
        if d.ncon:
            con = d.contact
            if not (self._pyramidal and foot_forces_kernel(
                    con.geom1, con.geom2, con.efc_address, con.dim, con.friction, con.frame,
                    d.efc_force, self._leg_of_geom, forces)):
                forces = self._foot_forces_general()
        normal = forces[:, 2]
        return normal > self.config.contact_threshold, forces

    def _warm_up_foot_forces(self) -> None:
        """Load the compiled foot-force kernel now, not in the first tick.

        MuJoCo's contact fields are strided views (one contact: contiguous), so both layouts are
        loaded, on dummy contacts with no constraint rows (they add nothing).
        """
        forces = np.zeros((len(self.foot_geoms), 3))
        for n in (1, 2):
            ints = np.zeros((n, 2), dtype=np.int32)[:, 0]         # strided like d.contact
            adr = np.full((n, 2), -1, dtype=np.int32)[:, 0]
            dim = np.full((n, 2), 3, dtype=np.int32)[:, 0]
            rows = np.zeros((n, 16))
            foot_forces_kernel(ints, ints, adr, dim, rows[:, :5], rows[:, 5:14],
                               self.data.efc_force, self._leg_of_geom, forces)

    def _foot_forces_general(self) -> np.ndarray:
        """Compute the foot forces with mj_contactForce per contact.

        foot_contacts' forces through mj_contactForce per contact (any cone and condim; the
        reference the compiled decoding is tested against).
        """
        m, d = self.model, self.data
        forces = np.zeros((len(self.foot_geoms), 3))
        con = d.contact
        leg1, leg2 = self._leg_of_geom[con.geom1], self._leg_of_geom[con.geom2]
        rows = np.flatnonzero((leg1 >= 0) | (leg2 >= 0))
        if rows.size:
            f6 = np.empty((rows.size, 6))
            for k, i in enumerate(rows.tolist()):
                mujoco.mj_contactForce(m, d, i, f6[k])
            # The normal points from geom1 to geom2: the force on geom1 is minus it.
            on_geom1 = leg1[rows] >= 0
            legs = np.where(on_geom1, leg1[rows], leg2[rows])
            sign = np.where(on_geom1, -1.0, 1.0)
            f_W = np.einsum("ki,kij->kj", f6[:, :3], con.frame[rows].reshape(-1, 3, 3))
            np.add.at(forces, legs, sign[:, None] * f_W)
        return forces

    def state(self) -> SimState:
        m, d = self.model, self.data
        buf = np.empty(self._state_size)  # a fresh buffer: SimState's arrays are copies
        read_state_kernel(d.qpos, d.qvel, d.xmat, d.actuator_force, d.site_xpos,
                          *self._state_index, buf)
        contact, forces = self.foot_contacts()
        if self.pendulum_joint is not None:
            pa = float(d.qpos[m.jnt_qposadr[self.pendulum_joint]])
            pr = float(d.qvel[m.jnt_dofadr[self.pendulum_joint]])
        else:
            pa = pr = float("nan")
        target = (d.mocap_pos[self.target_mocap].copy() if self.target_mocap is not None
                  else self._no_target.copy())
        views = [buf[span] if shape is None else buf[span].reshape(shape)
                 for span, shape in self._state_views]
        # state_layout's fields are SimState's from q to p_WF, in its order.
        return SimState(float(d.time), self.tick, self.stamp_ns, *views, contact, forces, pa, pr,
                        target)

    @property
    def stamp_ns(self) -> int:
        """The tick's time in whole nanoseconds, tick x control_period (SimState.stamp_ns)."""
        return self.tick * self.period_ns

    def energy(self) -> float:
        """Kinetic plus potential energy [J] (for dissipation checks)."""
        mujoco.mj_energyPos(self.model, self.data)
        mujoco.mj_energyVel(self.model, self.data)
        return float(self.data.energy[0] + self.data.energy[1])
