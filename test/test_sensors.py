"""The sensor models (hexapod_sim.sensors) and the thesis walks with a small robot's sensors.

Each model against its formula, from states of the real simulator (a robot falling
limp, so every reading changes): a sensor's rate and latency (SampleHold, RobotSensors),
the IMU's and the torques' quantisation, the encoders' counts, zero offsets and rates
from differences between samples, the foot switches' latency and wrong readings (their
count against the binomial law of error_probability); disabled models report the
simulator's exact state. Bad rates and latencies are refused naming the parameter, in
RobotSensors and in scenario files. Then every thesis scenario walks with
config/simulator_sensors.yaml, from the truth and from the state estimator fed by them,
and with actuator models (a 2 ms delay, a 1 ms lag, a 30 rad/s torque-speed line),
against its walk with exact sensors and ideal actuators (README, "Sensors", "Actuators").
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
import textwrap

import numpy as np
import pytest
import scenario_runs
import yaml

from hexapod_sim.sensors import (
    EncoderParams,
    FootSwitchParams,
    ImuParams,
    RobotSensors,
    SampleHold,
    imu_reading,
)
from hexapod_sim.simulator import HexapodSim

REPO = Path(__file__).resolve().parent.parent
SCENARIOS = REPO / "config" / "scenarios"
DT = 0.002      # the control period (SimConfig's default)
QUIET = dict(gyro_noise=0.0, gyro_bias=0.0, accel_noise=0.0, accel_bias=0.0)


@pytest.fixture(scope="module")
def states():
    """400 control ticks of the robot falling limp from its stance (zero torques)."""
    sim = HexapodSim()
    out = []
    for _ in range(400):
        out.append(sim.state())
        sim.step(np.zeros(18))
    return out


def sample_tick(k: int, every: int, delay: int) -> int:
    """Return the tick of the sample a sensor reports at tick k.

    The newest multiple of ``every`` at or before k - delay, or the first sample (tick 0)
    before there is one.
    """
    return max(0, (k - delay) // every * every)


def test_sample_hold_reports_the_newest_sample_old_enough():
    hold = SampleHold(every=3, delay=2)
    for k in range(40):
        if hold.due(k):
            hold.put(k, k)
        assert hold.get(k) == sample_tick(k, 3, 2), k
    assert [k for k in range(10) if hold.due(k)] == [0, 3, 6, 9]


def test_imu_rate_latency_and_resolution(states):
    """250 Hz, 4 ms late, quantised: the sample's reading rounded to whole LSBs."""
    p = ImuParams(**QUIET, rate_hz=250.0, latency=0.004, gyro_resolution=0.001,
                  accel_resolution=0.005)
    sensors = RobotSensors(DT, p)
    for k, s in enumerate(states):
        r = sensors.read(s)
        j = sample_tick(k, 2, 2)
        gyro, accel = imu_reading(states[j - 1] if j else None, states[j])
        np.testing.assert_allclose(r.gyro, np.round(gyro / 0.001) * 0.001, atol=1e-12)
        np.testing.assert_allclose(r.accel, np.round(accel / 0.005) * 0.005, atol=1e-12)
        assert np.all(np.abs(r.gyro - gyro) <= 0.0005 + 1e-12)
    assert np.ptp([sensors.read(s).gyro[0] for s in states[:2]]) == 0.0   # held


def test_encoders_counts_offsets_rates_and_latency(states):
    """Encoders at 250 Hz, 4 ms late, with zero offsets.

    Angles: (true + offset) in whole counts; rates: the difference of two samples over
    their 4 ms; torques in whole 0.01 N*m; the offsets drawn once, seeded.
    """
    counts, every = 16384, 2
    step = 2 * math.pi / counts
    p = EncoderParams(enabled=True, counts_per_rev=counts, velocity_time_constant=0.0,
                      bias=0.01, seed=3, rate_hz=250.0, latency=0.004,
                      effort_resolution=0.01)
    sensors = RobotSensors(DT, ImuParams(**QUIET), p)
    first = sensors.read(states[0])
    offset = sensors.encoders.offset        # drawn at the first reading
    assert np.all(np.abs(first.q - states[0].q - offset) <= step / 2 + 1e-12)
    assert np.all(np.abs(offset) < 5 * 0.01) and np.std(offset) > 0.002     # drawn, ~0.01
    again = RobotSensors(DT, ImuParams(**QUIET), p).read(states[0])
    np.testing.assert_array_equal(again.q, first.q)                         # seeded
    other = RobotSensors(DT, ImuParams(**QUIET), dataclasses.replace(p, seed=4))
    assert not np.allclose(other.read(states[0]).q, first.q)
    for k, s in enumerate(states[1:], start=1):
        r = sensors.read(s)
        j = sample_tick(k, every, 2)
        q_j = np.round((states[j].q + offset) / step) * step
        np.testing.assert_allclose(r.q, q_j, atol=1e-9)
        if j >= every:
            q_prev = np.round((states[j - every].q + offset) / step) * step
            np.testing.assert_allclose(r.qd, (q_j - q_prev) / (every * DT), atol=1e-6)
        np.testing.assert_allclose(r.tau, np.round(states[j].tau / 0.01) * 0.01, atol=1e-12)
    moved = np.abs(states[-1].q - states[0].q).max()
    assert moved > 0.1      # the readings above were of a moving robot


def test_encoder_rate_filter_and_noise():
    """The first-order filter's step, and white noise with its standard deviation."""
    from hexapod_sim.sensors import Encoders

    enc = Encoders(EncoderParams(counts_per_rev=0, velocity_time_constant=0.004, noise=0.0))
    s0 = _state(0, np.zeros(18))
    s1 = _state(1, np.full(18, 0.002))
    enc.read(s0)
    _, qd = enc.read(s1)
    np.testing.assert_allclose(qd, (1 - math.exp(-DT / 0.004)) * 0.002 / DT, rtol=1e-12)
    noisy = Encoders(EncoderParams(counts_per_rev=0, noise=0.001, seed=1))
    q = np.array([noisy.read(_state(k, np.zeros(18)))[0] for k in range(500)])
    assert np.std(q) == pytest.approx(0.001, rel=0.05)


def _state(tick: int, q: np.ndarray):
    """Return a SimState with joint angles q at tick (other fields from a fresh simulator)."""
    s = HexapodSim().state() if not hasattr(_state, "base") else _state.base
    _state.base = s
    return dataclasses.replace(s, tick=tick, time=tick * DT, q=q, qd=np.zeros_like(q))


def test_foot_switches_latency_and_wrong_readings(states):
    """Foot switches 4 ms late, and wrong with error_probability 0.05.

    The wrong readings of 6 x 400 are as many as the binomial law allows (mean 120, within
    5 standard deviations), and seeded.
    """
    late = RobotSensors(DT, None, None, FootSwitchParams(enabled=True, latency=0.004))
    for k, s in enumerate(states):
        np.testing.assert_array_equal(late.read(s).contact, states[max(0, k - 2)].contact)
    contact = np.array([s.contact for s in states])
    assert 0 < contact.sum() < contact.size     # some feet touch, some do not

    def wrong(seed):
        noisy = RobotSensors(DT, None, None, FootSwitchParams(enabled=True,
                                                              error_probability=0.05,
                                                              seed=seed))
        return np.array([noisy.read(s).contact for s in states]) != contact
    n, p = contact.size, 0.05
    count = wrong(0).sum()
    assert abs(count - n * p) <= 5 * math.sqrt(n * p * (1 - p)), count
    np.testing.assert_array_equal(wrong(0), wrong(0))
    assert not np.array_equal(wrong(0), wrong(1))


def test_disabled_models_report_the_exact_state_once_per_tick(states):
    sensors = RobotSensors(DT, ImuParams())
    for s in states[:20]:
        r = sensors.read(s)
        assert r is sensors.read(s)         # a lockstep re-send: no second noise draw
        np.testing.assert_array_equal(r.q, s.q)
        np.testing.assert_array_equal(r.qd, s.qd)
        np.testing.assert_array_equal(r.tau, s.tau)
        np.testing.assert_array_equal(r.contact, s.contact)
    ideal = RobotSensors(DT, None)
    r = ideal.read(states[0]), ideal.read(states[1])
    np.testing.assert_array_equal(r[1].gyro, imu_reading(states[0], states[1])[0])


@pytest.mark.parametrize("kwargs, message", [
    (dict(imu=ImuParams(latency=0.003)),
     "parameter 'imu.latency' = 0.003 s must be a whole number of control periods"),
    (dict(encoders=EncoderParams(rate_hz=300.0)),
     "parameter 'encoders.rate_hz' = 300.0 Hz must divide the control rate 500 Hz"),
    (dict(switches=FootSwitchParams(rate_hz=1000.0)),
     "parameter 'foot_switches.rate_hz' = 1000.0 Hz must divide the control rate 500 Hz"),
])
def test_bad_rate_or_latency_is_refused_with_its_name(kwargs, message):
    with pytest.raises(ValueError, match=message.replace(".", r"\.")):
        RobotSensors(DT, **kwargs)
    with pytest.raises(ValueError, match="error_probability"):
        FootSwitchParams(error_probability=1.5)


@pytest.mark.parametrize("section, message", [
    ("{imu: {latency: 0.003}}", "parameter 'imu.latency' = 0.003 s"),
    ("{gps: {}}", "'sensors.gps': unknown key"),
    ("{encoders: {counts_per_rev: -1}}", "sensors.encoders"),
])
def test_bad_sensors_section_names_the_file_and_key(tmp_path, section, message):
    from hexapod_bringup.scenario.spec import ScenarioError, load_scenario

    path = tmp_path / "bad.yaml"
    path.write_text(textwrap.dedent(f"""
        duration: 1.0
        settle_time: 0.5
        timeline:
          - {{t: 0.0, speed: 0.1}}
        sensors: {section}
    """))
    with pytest.raises(ScenarioError, match=r"bad\.yaml") as err:
        load_scenario(path)
    assert message in str(err.value)


#: Every thesis scenario (test_walking's and test_pendulum's).
WALKING = ["fig6_1_sideways", "fig6_1_backward", "fig6_1_diagonal", "fig6_1_arc",
           "fig6_1_turn_on_spot", "fig6_2_straight_steps", "fig6_3_circle_facing_centre",
           "top_speed", "fig6_5_pendulum_straight", "fig6_6_pendulum_diamond",
           "fig6_7_pendulum_complex", "tracking_circle_pendulum"]
scenario_runs.need(*WALKING, sources=("truth", "robot_sensors", "robot_sensors_estimator",
                                      "actuators"))
#: Issue 37's walks with a 4 ms actuator delay.
DELAYED = ["top_speed", "fig6_1_sideways"]
scenario_runs.need(*DELAYED, sources=("delay_4ms",))


def assert_walks_as_the_exact_walk(name: str, source: str) -> dict:
    """Assert run(name, source) walks as the exact sensors' and actuators' walk; its metrics.

    No fall; mean speed within 10 % (0.01 m/s near zero) and mean turn rate within 5 %
    (0.01 rad/s near zero) of run(name, "truth"); pendulum peak <= 0.055 rad; and not that
    walk bit for bit (the models were in the loop).
    """
    run, ref = scenario_runs.run(name, source), scenario_runs.run(name, "truth")
    m, r = run["metrics"], ref["metrics"]
    assert not m["fell"], m["fell_at"]
    assert m["speed_mean"] == pytest.approx(r["speed_mean"],
                                            abs=max(0.01, 0.1 * r["speed_mean"]))
    assert m["turn_rate_mean"] == pytest.approx(
        r["turn_rate_mean"], abs=max(0.01, 0.05 * abs(r["turn_rate_mean"])))
    if r["pendulum_peak"] is not None:
        assert m["pendulum_peak"] <= 0.055
    assert not np.array_equal(run["arrays"]["x"], ref["arrays"]["x"])
    return m


@pytest.mark.parametrize("source", ["robot_sensors", "robot_sensors_estimator"])
@pytest.mark.parametrize("name", WALKING)
def test_thesis_walks_with_a_small_robots_sensors(name, source):
    """A thesis walk with config/simulator_sensors.yaml, against it with exact sensors.

    No fall; mean speed within 10 % (0.01 m/s near zero) and mean turn rate within 5 %
    (0.01 rad/s near zero) of the exact sensors' walk from the truth; pendulum peak <= 0.055
    rad; from the estimator, attitude RMS <= 0.015 rad and velocity RMS <= 0.06 m/s
    (measured at most 0.0102 rad and 0.049 m/s, at top speed), and Fig. 6-2 within issue
    16's figures.
    """
    m = assert_walks_as_the_exact_walk(name, source)
    if source.endswith("estimator"):
        assert m["estimation"]["attitude_rms"] <= 0.015
        assert m["estimation"]["velocity_rms"] <= 0.06
        if name == "fig6_2_straight_steps":     # issue 16's figures
            e = m["estimation"]
            assert e["attitude_rms"] <= 0.01 and e["velocity_rms"] <= 0.03
            assert e["drift_per_distance"] <= 0.05


def test_robot_sensors_file_reaches_the_scenario():
    """with_robot_sensors gives the file's values (so the walks above used them)."""
    from hexapod_bringup.scenario.spec import load_scenario

    sc = scenario_runs.with_robot_sensors(load_scenario(SCENARIOS / "fig6_1_arc.yaml"), True)
    params = yaml.safe_load(scenario_runs.SENSOR_FILE.read_text())
    for name, value in params["/**/simulator"]["ros__parameters"].items():
        group, _, field = name.partition(".")
        assert getattr(getattr(sc, group), field) == value, name
    assert sc.estimator and sc.imu.gyro_noise == ImuParams().gyro_noise


@pytest.mark.parametrize("name", WALKING)
def test_thesis_walks_with_actuator_models(name):
    """Every thesis walk with a 2 ms torque delay, a 1 ms lag and a 30 rad/s speed line.

    (scenario_runs.ACTUATORS, SimConfig's actuator options.) Against the walk without
    them: no fall, speed within 10 % (0.01 m/s near zero), turn rate within 5 % (0.01
    rad/s), pendulum peak <= 0.055 rad. Measured by hand on 2026-12-25 with the swing
    damper's limit: a 4 ms delay with the same lag and speed line fells Fig. 6-1 sideways
    at 4.6 s (test_a_4_ms_actuator_delay_fells_no_thesis_walk has the delay alone).
    """
    assert_walks_as_the_exact_walk(name, "actuators")


@pytest.mark.parametrize("name", DELAYED)
def test_a_4_ms_actuator_delay_fells_neither_the_top_speed_walk_nor_fig6_1_sideways(name):
    """The top-speed walk and Fig. 6-1 sideways with a 4 ms transport delay (issue 37).

    (scenario_runs.DELAY_4MS.) As the walk without it: no fall, speed within 10 %, turn
    rate within 0.01 rad/s. The swing damper's limit (SwingGains.damper_min_time) holds
    them: without it (2026-12-25, by hand) the top-speed walk fell at 1.4 s, and Fig. 6-1
    sideways at the defaults (without the thesis profile) at 1.9 s. Measured by hand the
    same day with the limit: of the 12 thesis walks and mu06_top_speed, Fig. 6-3 falls at
    8.7 s, the others walk.
    """
    assert_walks_as_the_exact_walk(name, "delay_4ms")
