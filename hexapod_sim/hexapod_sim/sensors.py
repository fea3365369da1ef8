"""What a robot's onboard sensors would read, from the simulator's states (ROS-free).

An IMU at the body frame's origin. Ideal (``imu_reading``): the gyro reads the body's
angular rate in {B}; the accelerometer reads the specific force in {B},
f_B = R_WB^T (a_W + g e_z), with a_W the body origin's mean acceleration over the last
control tick (its velocity change over the tick), so at rest it reads +g along world up.
``Imu`` adds seeded constant biases and white noise (ImuParams). ``Encoders``: joint
angles with seeded white noise, quantised to the encoders' resolution, and joint rates
from their differences between readings, low-pass filtered (EncoderParams), as a small
servo's driver reports them. ``FootSwitches``: the simulator's contact (a normal force
above SimConfig.contact_threshold, the switch's threshold), each reading wrong with a
seeded probability (FootSwitchParams).

``RobotSensors`` reads all of them once per control tick, as the simulator node publishes
them and the in-process backend feeds them to the loop, each sensor with its own rate and
latency (``SampleHold``): a sensor samples every ``control_rate / rate_hz`` ticks, and
the reading available at tick k is its newest sample taken at or before tick
k - latency / control_period (its first sample before that). The messages go out every
control tick, stamped with the tick's time (when the reading is available to the robot's
computer), so the topics still join by stamp.
"""

from __future__ import annotations

from collections import deque
import dataclasses
from dataclasses import dataclass
import math

import numpy as np

from hexapod_common.params import from_mapping, param, validate

from .simulator import SimState

GRAVITY = 9.81  # [m/s^2], as the model's


def imu_reading(previous: SimState | None, state: SimState) -> tuple[np.ndarray, np.ndarray]:
    """Return (gyro w_B [rad/s], accelerometer f_B [m/s^2]) at ``state``, both (3,) in {B}.

    ``previous``: the state one control tick before (None at the first tick: the
    acceleration is taken as 0).
    """
    if previous is None or state.time <= previous.time:
        a_W = np.zeros(3)
    else:
        a_W = (state.v_W - previous.v_W) / (state.time - previous.time)
    f_B = state.R_WB.T @ (a_W + np.array([0.0, 0.0, GRAVITY]))
    return state.w_B.copy(), f_B


@dataclass(frozen=True)
class ImuParams:
    """Noise, bias, timing and resolution of a small robot's MEMS IMU.

    The defaults are of the order of a hobby-grade 6-axis IMU (e.g. the MPU-6000 family's
    data sheet: gyro 0.005 deg/s/sqrt(Hz), accelerometer 400 ug/sqrt(Hz) noise density,
    over a 250 Hz bandwidth) after a start-up calibration that leaves a small bias. Its
    rate, latency and resolution default to an IMU read every control tick, at once and
    unquantised; SMALL_ROBOT_IMU (the simulator node's defaults) has a small robot's.
    """

    gyro_noise: float = param(0.0015, "rad/s", 0.0, 1.0,
                              doc="white noise on each gyro axis (standard deviation)")
    gyro_bias: float = param(0.001, "rad/s", 0.0, 1.0,
                             doc="constant bias on each gyro axis, drawn once (standard "
                                 "deviation)")
    accel_noise: float = param(0.06, "m/s^2", 0.0, 10.0,
                               doc="white noise on each accelerometer axis (standard "
                                   "deviation)")
    accel_bias: float = param(0.05, "m/s^2", 0.0, 10.0,
                              doc="constant bias on each accelerometer axis, drawn once "
                                  "(standard deviation)")
    seed: int = param(0, "-", 0, 2**31 - 1, doc="seed of the noise and the biases")
    rate_hz: float = param(0.0, "Hz", 0.0, 1e5,
                           doc="sample rate, a divisor of the control rate (0: every "
                               "control tick); the reading is held between samples")
    latency: float = param(0.0, "s", 0.0, 1.0,
                           doc="age of the reading when it is available, a whole number "
                               "of control periods")
    gyro_resolution: float = param(0.0, "rad/s", 0.0, 1.0,
                                   doc="gyro quantisation step, one LSB (0: none)")
    accel_resolution: float = param(0.0, "m/s^2", 0.0, 10.0,
                                    doc="accelerometer quantisation step, one LSB (0: none)")

    def __post_init__(self) -> None:
        validate(self)


def quantise(x: np.ndarray, step: float) -> np.ndarray:
    """Round ``x`` to whole multiples of ``step`` (0: unchanged)."""
    return np.round(x / step) * step if step > 0.0 else x


class Imu:
    """An IMU at the body origin: ``imu_reading`` plus seeded biases and white noise."""

    def __init__(self, params: ImuParams | None = None) -> None:
        self.params = p = params or ImuParams()
        self.rng = np.random.default_rng(p.seed)
        self.gyro_bias_B = self.rng.normal(0.0, p.gyro_bias, 3) if p.gyro_bias else np.zeros(3)
        self.accel_bias_B = (self.rng.normal(0.0, p.accel_bias, 3) if p.accel_bias
                             else np.zeros(3))

    def read(self, previous: SimState | None, state: SimState
             ) -> tuple[np.ndarray, np.ndarray]:
        """Return the noisy (gyro [rad/s], accelerometer [m/s^2]) at ``state``, (3,) in {B}."""
        p = self.params
        gyro, accel = imu_reading(previous, state)
        gyro = gyro + self.gyro_bias_B + self.rng.normal(0.0, p.gyro_noise, 3)
        accel = accel + self.accel_bias_B + self.rng.normal(0.0, p.accel_noise, 3)
        return quantise(gyro, p.gyro_resolution), quantise(accel, p.accel_resolution)


@dataclass(frozen=True)
class EncoderParams:
    """Joint encoders of a small robot's servos (e.g. a 12-bit magnetic encoder, 4096 counts).

    ``enabled`` chooses what RobotSensors reports: these encoders, or the simulator's
    exact joint angles and rates (this class's default; the simulator node's
    /joint_states defaults to SMALL_ROBOT_ENCODERS); ``Encoders`` itself always models
    them.
    """

    enabled: bool = param(False, "-",
                          doc="report the encoders' readings (false: the exact joint angles, "
                              "rates and torques)")
    counts_per_rev: int = param(4096, "-", 0, 2**30,
                                doc="encoder resolution in counts per revolution (0: the "
                                    "exact angle)")
    velocity_time_constant: float = param(0.004, "s", 0.0, 1.0,
                                          doc="joint rates: the read angles' differences "
                                              "over each control tick, through a first-order "
                                              "low-pass of this time constant (0: the raw "
                                              "difference)")
    noise: float = param(0.0, "rad", 0.0, 1.0,
                         doc="white noise on each angle before quantisation (standard "
                             "deviation)")
    bias: float = param(0.0, "rad", 0.0, 1.0,
                        doc="constant offset of each joint's zero (a calibration error), "
                            "drawn once (standard deviation)")
    seed: int = param(0, "-", 0, 2**31 - 1, doc="seed of the noise and the offsets")
    rate_hz: float = param(0.0, "Hz", 0.0, 1e5,
                           doc="sample rate, a divisor of the control rate (0: every "
                               "control tick); rates are differences between samples")
    latency: float = param(0.0, "s", 0.0, 1.0,
                           doc="age of the reading when it is available, a whole number "
                               "of control periods")
    effort_resolution: float = param(0.0, "N*m", 0.0, 10.0,
                                     doc="quantisation step of the reported joint torques "
                                         "(a current sense; 0: none)")

    def __post_init__(self) -> None:
        validate(self)


class Encoders:
    """Joint angles and rates as encoders give them (EncoderParams), one reading per call."""

    def __init__(self, params: EncoderParams | None = None) -> None:
        self.params = p = params or EncoderParams()
        self.rng = np.random.default_rng(p.seed)
        #: constant offsets of the joints' zeros [rad], one per joint (bias), drawn at the
        #: first reading.
        self.offset: np.ndarray | None = None
        self.reset()

    def reset(self) -> None:
        """Forget the previous reading (the next one's rates are zero)."""
        self._time: float | None = None
        self._q: np.ndarray | None = None
        self._qd: np.ndarray | None = None

    def read(self, state: SimState) -> tuple[np.ndarray, np.ndarray]:
        """Return (angles [rad], rates [rad/s]), (18,) each, at ``state``."""
        p = self.params
        q = np.array(state.q, dtype=float)
        if self.offset is None:
            self.offset = (self.rng.normal(0.0, p.bias, q.shape) if p.bias
                           else np.zeros_like(q))
        q = q + self.offset
        if p.noise > 0.0:
            q = q + self.rng.normal(0.0, p.noise, q.shape)
        if p.counts_per_rev:
            q = quantise(q, 2.0 * math.pi / p.counts_per_rev)
        if self._q is None or state.time <= self._time:
            qd = np.zeros_like(q)
        else:
            dt = state.time - self._time
            raw = (q - self._q) / dt
            if p.velocity_time_constant > 0.0:
                a = -math.expm1(-dt / p.velocity_time_constant)
                qd = self._qd + a * (raw - self._qd)
            else:
                qd = raw
        self._time, self._q, self._qd = float(state.time), q, qd
        return q.copy(), qd.copy()


@dataclass(frozen=True)
class FootSwitchParams:
    """Foot switches: the simulator's contact (normal force above SimConfig.contact_threshold).

    ``enabled`` chooses what RobotSensors reports: these switches, or the simulator's
    contact as it is (this class's default; the simulator node's
    /hexapod/foot_contacts defaults to SMALL_ROBOT_FOOT_SWITCHES).
    """

    enabled: bool = param(False, "-",
                          doc="report the switches' readings (false: the simulator's "
                              "contact as it is)")
    error_probability: float = param(0.0, "-", 0.0, 1.0,
                                     doc="chance that one switch's reading is wrong (each "
                                         "switch, each sample, independently)")
    seed: int = param(0, "-", 0, 2**31 - 1, doc="seed of the wrong readings")
    rate_hz: float = param(0.0, "Hz", 0.0, 1e5,
                           doc="sample rate, a divisor of the control rate (0: every "
                               "control tick)")
    latency: float = param(0.0, "s", 0.0, 1.0,
                           doc="age of the reading when it is available (a debounce, the "
                               "bus), a whole number of control periods")

    def __post_init__(self) -> None:
        validate(self)


class FootSwitches:
    """The switches' readings: the contact, each reading flipped with error_probability."""

    def __init__(self, params: FootSwitchParams | None = None) -> None:
        self.params = params or FootSwitchParams()
        self.rng = np.random.default_rng(self.params.seed)

    def read(self, state: SimState) -> np.ndarray:
        """Return the (6,) readings at ``state``."""
        contact = np.array(state.contact, dtype=bool)
        p = self.params.error_probability
        if p > 0.0:
            contact ^= self.rng.random(contact.shape) < p
        return contact


def control_ticks(name: str, seconds: float, control_period: float) -> int:
    """Return ``seconds`` as whole control ticks; ValueError naming ``name`` otherwise."""
    n = seconds / control_period
    if abs(n - round(n)) > 1e-6:
        raise ValueError(f"parameter '{name}' = {seconds} s must be a whole number of "
                         f"control periods ({control_period} s)")
    return int(round(n))


def sample_ticks(name: str, rate_hz: float, control_period: float) -> int:
    """Return the ticks between samples of a sensor at ``rate_hz`` (0: every tick, 1)."""
    if rate_hz == 0.0:
        return 1
    div = 1.0 / (rate_hz * control_period)
    if abs(div - round(div)) > 1e-6 or round(div) < 1:
        raise ValueError(f"parameter '{name}' = {rate_hz} Hz must divide the control rate "
                         f"{1.0 / control_period:g} Hz")
    return int(round(div))


class SampleHold:
    """A sensor's sampling and latency in control ticks.

    The sensor samples at ticks that are whole multiples of ``every``; ``get(tick)`` is the
    newest sample taken at or before ``tick - delay`` (the first sample before there is one).
    """

    def __init__(self, every: int, delay: int) -> None:
        self.every, self.delay = int(every), int(delay)
        self.reset()

    def reset(self) -> None:
        self.samples: deque[tuple[int, object]] = deque()

    def due(self, tick: int) -> bool:
        """Whether the sensor samples at ``tick``."""
        return tick % self.every == 0

    def put(self, tick: int, value) -> None:
        self.samples.append((tick, value))

    def get(self, tick: int):
        s = self.samples
        while len(s) > 1 and s[1][0] <= tick - self.delay:
            s.popleft()
        return s[0][1]


@dataclass(frozen=True)
class SensorReadings:
    """One control tick's readings, as the simulator node publishes them.

    Attributes:
        tick: the control tick. q, qd, tau: (18,) joint angles [rad], rates [rad/s], torques
        [N*m] (/joint_states). contact: (6,) foot switches. gyro [rad/s], accel [m/s^2]:
        (3,) in {B} (/imu).
    """

    tick: int
    q: np.ndarray
    qd: np.ndarray
    tau: np.ndarray
    contact: np.ndarray
    gyro: np.ndarray
    accel: np.ndarray


class RobotSensors:
    """The IMU, the joint encoders and the foot switches, read once per control tick.

    ``imu`` None: an ideal IMU (imu_reading) read every tick. Encoders and foot switches
    report their models only when their ``enabled`` is set; otherwise the simulator's exact
    joint state and contact. Each sensor samples at its ``rate_hz`` with its ``latency``
    (SampleHold); ValueError naming the parameter for a rate that does not divide the
    control rate or a latency that is not whole control periods.
    """

    def __init__(self, control_period: float, imu: ImuParams | None = None,
                 encoders: EncoderParams | None = None,
                 switches: FootSwitchParams | None = None) -> None:
        self.imu_params = imu
        self.encoder_params = encoders or EncoderParams()
        self.switch_params = switches or FootSwitchParams()
        dt = control_period

        def timing(prefix: str, p) -> SampleHold:
            return SampleHold(sample_ticks(f"{prefix}rate_hz", p.rate_hz, dt),
                              control_ticks(f"{prefix}latency", p.latency, dt))
        self.imu_timing = timing("imu.", imu) if imu is not None else SampleHold(1, 0)
        self.encoder_timing = timing("encoders.", self.encoder_params)
        self.switch_timing = timing("foot_switches.", self.switch_params)
        self.reset()

    @property
    def exact_joints(self) -> bool:
        """Whether the joint readings are the simulator's exact ones (encoders not enabled)."""
        return not self.encoder_params.enabled

    @property
    def exact_contact(self) -> bool:
        """Whether the foot switches read the simulator's contact as it is."""
        return not self.switch_params.enabled

    def reset(self) -> None:
        """Start afresh (a simulator reset): new noise streams, no earlier samples."""
        self.imu = Imu(self.imu_params) if self.imu_params is not None else None
        self.encoders = Encoders(self.encoder_params)
        self.switches = FootSwitches(self.switch_params)
        for timing in (self.imu_timing, self.encoder_timing, self.switch_timing):
            timing.reset()
        self.previous: SimState | None = None
        self.last: SensorReadings | None = None

    def read(self, state: SimState) -> SensorReadings:
        """Return the readings at ``state``; the same ones again for the same tick."""
        tick = state.tick
        if self.last is not None and self.last.tick == tick:
            return self.last
        it = self.imu_timing
        if it.due(tick):
            read = self.imu.read if self.imu is not None else imu_reading
            it.put(tick, read(self.previous, state))
        self.previous = state
        gyro, accel = it.get(tick)
        if self.encoder_params.enabled:
            et = self.encoder_timing
            if et.due(tick):
                q, qd = self.encoders.read(state)
                et.put(tick, (q, qd, quantise(np.array(state.tau, dtype=float),
                                              self.encoder_params.effort_resolution)))
            q, qd, tau = et.get(tick)
        else:
            q, qd, tau = state.q, state.qd, state.tau
        if self.switch_params.enabled:
            st = self.switch_timing
            if st.due(tick):
                st.put(tick, self.switches.read(state))
            contact = st.get(tick)
        else:
            contact = state.contact
        self.last = SensorReadings(tick, q, qd, tau, contact, gyro, accel)
        return self.last


#: A small robot's sensors: the simulator node's declared defaults (its imu.*, encoders.* and
#: foot_switches.* parameters; README, "Sensors"); config/simulator_sensors.yaml holds the same
#: values for scenario files and benches, whose own defaults are the classes' (the exact joint
#: state and contact, the IMU at once and unquantised). The IMU: an MPU-6000-class part read
#: every control tick, one tick late (its digital low-pass and the bus), at +-2000 deg/s and
#: +-16 g full scale over 16 bits, with ImuParams' noise and biases. The joint encoders:
#: 14-bit magnetic encoders on the servos read over SPI at the start of each control tick
#: (no latency), rates from their differences through a 2 ms low-pass, torques from a
#: current sense to 0.01 N*m. The foot switches: read every tick, each reading wrong once in
#: 1000 (about 3 wrong readings a second over six feet).
SMALL_ROBOT_IMU = ImuParams(latency=0.002, gyro_resolution=0.00106, accel_resolution=0.0048)
SMALL_ROBOT_ENCODERS = EncoderParams(enabled=True, counts_per_rev=16384,
                                     velocity_time_constant=0.002, effort_resolution=0.01)
SMALL_ROBOT_FOOT_SWITCHES = FootSwitchParams(enabled=True, error_probability=0.001)

#: The simulator node's parameter prefixes of the sensor models.
SENSOR_PREFIXES = {"imu.": ImuParams, "encoders.": EncoderParams,
                   "foot_switches.": FootSwitchParams}


def sensor_params(parameters: dict, base: tuple | None = None
                  ) -> tuple[ImuParams, EncoderParams, FootSwitchParams]:
    """Return (imu, encoders, foot switches) from the simulator's ROS parameters.

    ``parameters``: names as the simulator node declares them (``imu.latency``, e.g. a
    parameter file's ``ros__parameters``); other names are ignored, an unknown name under a
    sensor's prefix is a ValueError naming it. ``base``: the values the names override
    (default: the sensor classes' own defaults, the exact sensors, as scenario files start
    from; the simulator node declares SMALL_ROBOT_* instead).
    """
    base = base or tuple(cls() for cls in SENSOR_PREFIXES.values())
    out = []
    for (prefix, cls), start in zip(SENSOR_PREFIXES.items(), base):
        values = {k[len(prefix):]: v for k, v in parameters.items() if k.startswith(prefix)}
        current = {f.name: getattr(start, f.name) for f in dataclasses.fields(cls)}
        out.append(from_mapping(cls, {**current, **values}, where=prefix))
    return tuple(out)
