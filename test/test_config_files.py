"""config/*.yaml mirror the parameters declared in the core, and load through the checks."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest
import yaml

from hexapod_common.params import from_mapping
from hexapod_common.robot_config import RobotConfig, load_robot_config
from hexapod_vmc.core.stance_controller import StanceGains
from hexapod_vmc.core.swing_controller import SwingGains

CONFIG = Path(__file__).resolve().parent.parent / "config"


def test_robot_yaml_mirrors_declared_defaults():
    data = yaml.safe_load((CONFIG / "robot.yaml").read_text())["robot"]
    assert set(data) == {f.name for f in dataclasses.fields(RobotConfig)}
    assert from_mapping(RobotConfig, data) == RobotConfig()


def ros_params(file: str, node: str) -> dict:
    return yaml.safe_load((CONFIG / file).read_text())["/**/" + node]["ros__parameters"]


def declared(cls, prefix: str = "") -> dict:
    return {prefix + f.name: list(f.default) if isinstance(f.default, tuple) else f.default
            for f in dataclasses.fields(cls)}


def test_controller_yaml_mirrors_declared_gains():
    params = ros_params("controller.yaml", "controller")
    from hexapod_vmc.core.admissible_distribution import DistributionParams
    from hexapod_vmc.core.body_hold import HoldGains
    from hexapod_vmc.core.gain_scaling import GainScaling
    from hexapod_vmc.core.pendulum_balance import BalanceParams

    expected = {**declared(StanceGains, "stance."), **declared(SwingGains, "swing."),
                **declared(HoldGains, "hold."), **declared(GainScaling, "scaling."),
                **declared(BalanceParams, "balance."),
                **declared(DistributionParams, "distribution."), "robot_config": "",
                "sync_tolerance": 0.0,
                "sched_priority": 50}
    assert params == expected


def test_state_estimator_yaml_mirrors_declared_params():
    from hexapod_vmc.core.state_estimator import EstimatorParams
    from hexapod_vmc.nodes.state_estimator_node import EstimatorNodeParams

    assert ros_params("state_estimator.yaml", "state_estimator") == {
        **declared(EstimatorParams, "estimator."), **declared(EstimatorNodeParams),
        "robot_config": "", "sched_priority": 50}


def test_gait_planner_yaml_mirrors_declared_params():
    from hexapod_vmc.core.body_pose import PoseParams
    from hexapod_vmc.core.fall_detector import FallParams
    from hexapod_vmc.core.gait_planner import GaitParams, TrackingParams
    from hexapod_vmc.core.posture import PostureParams
    from hexapod_vmc.nodes.gait_planner_node import ScheduleParams

    assert ros_params("gait_planner.yaml", "gait_planner") == {
        **declared(GaitParams), **declared(TrackingParams, "tracking."),
        **declared(ScheduleParams, "schedule."), **declared(FallParams, "fall."),
        **declared(PoseParams, "pose."), **declared(PostureParams, "posture."),
        "robot_config": "", "sched_priority": 45}


def test_robot_config_matches_thesis_numbers():
    cfg = load_robot_config(CONFIG / "robot.yaml")
    assert cfg.total_mass == pytest.approx(3.8, rel=0.02)     # "approximately 3.8 kg"
    assert cfg.thigh_length == cfg.shank_length == 0.10      # "Each leg link is 10.0 cm"
    assert cfg.body_length == 0.45 and cfg.body_width == 0.08
    assert cfg.nominal_height == 0.15
    assert cfg.tripod_a == ("LF", "RM", "LR")
    assert len(cfg.joint_names) == 18


def test_bad_robot_file_names_the_key(tmp_path):
    bad = tmp_path / "robot.yaml"
    bad.write_text("robot:\n  thigh_length: -0.1\n")
    with pytest.raises(ValueError, match="parameter 'thigh_length' = -0.1 is outside"):
        load_robot_config(bad)
    bad.write_text("robot:\n  tripod_a: [LF, RM, XX]\n")
    with pytest.raises(ValueError, match=r"'tripod_a' names unknown legs \['XX'\]"):
        load_robot_config(bad)


@pytest.mark.parametrize("text, message", [
    # A quoted number is text: it would skip the range check.
    ('robot:\n  torque_limit: "1e9"\n', r"'torque_limit' = '1e9' must be a number"),
    ('robot:\n  thigh_length: "0.1"\n', r"'thigh_length' = '0.1' must be a number"),
    ("robot:\n  torque_limit: true\n", r"'torque_limit' = True must be a number"),
    ("thigh_length: 0.1\n", r"the one key 'robot', got \['thigh_length'\]"),
    ("robot: {thigh_length: [}\n", r"robot.yaml: not valid YAML"),
])
def test_bad_robot_file_is_refused_naming_file_and_key(tmp_path, text, message):
    bad = tmp_path / "robot.yaml"
    bad.write_text(text)
    with pytest.raises(ValueError, match=message):
        load_robot_config(bad)
    with pytest.raises(ValueError, match=r"missing.yaml: cannot read: No such file"):
        load_robot_config(tmp_path / "missing.yaml")


def test_simulator_yaml_mirrors_declared_defaults():
    """simulator.yaml holds the node's declared defaults; the sensors' are a small robot's."""
    from hexapod_sim import sensors
    from hexapod_sim.simulator import SimConfig
    from hexapod_sim.simulator_node import SimNodeConfig

    params = yaml.safe_load((CONFIG / "simulator.yaml").read_text())
    params = params["/**/simulator"]["ros__parameters"]
    declared = {}
    for base, prefix in ((SimConfig(), ""), (SimNodeConfig(), ""),
                         (sensors.SMALL_ROBOT_IMU, "imu."),
                         (sensors.SMALL_ROBOT_ENCODERS, "encoders."),
                         (sensors.SMALL_ROBOT_FOOT_SWITCHES, "foot_switches.")):
        for f in dataclasses.fields(base):
            value = getattr(base, f.name)
            declared[prefix + f.name] = list(value) if isinstance(value, tuple) else value
    assert params["state_source"] == "estimator"
    assert params["encoders.enabled"] and params["foot_switches.enabled"]
    extra = {"robot_config": "", "model_path": "",
             "sched_priority": 50}
    assert params == {**declared, **extra}


def test_the_sensor_files_are_the_node_defaults_and_the_exact_sensors():
    """simulator_sensors.yaml equals the node's sensor defaults; the exact file undoes them.

    Over simulator.yaml (the node's defaults), simulator_sensors.yaml changes nothing, and
    simulator_exact_sensors.yaml gives back every sensor class's own default (the exact joint
    state and contact, the IMU at once and unquantised, its noise and biases kept), the
    values scenario files start from.
    """
    from hexapod_sim.sensors import (
        SMALL_ROBOT_ENCODERS,
        SMALL_ROBOT_FOOT_SWITCHES,
        SMALL_ROBOT_IMU,
        EncoderParams,
        FootSwitchParams,
        ImuParams,
        sensor_params,
    )

    def load(name):
        return yaml.safe_load((CONFIG / name).read_text())["/**/simulator"]["ros__parameters"]

    defaults = load("simulator.yaml")
    small = (SMALL_ROBOT_IMU, SMALL_ROBOT_ENCODERS, SMALL_ROBOT_FOOT_SWITCHES)
    assert sensor_params(defaults) == small
    assert sensor_params({**defaults, **load("simulator_sensors.yaml")}) == small
    assert sensor_params({**defaults, **load("simulator_exact_sensors.yaml")}) == (
        ImuParams(), EncoderParams(), FootSwitchParams())
    assert sensor_params(load("simulator_sensors.yaml")) == small


def test_simulator_sensors_yaml_sets_only_declared_sensor_parameters():
    """config/simulator_sensors.yaml: declared sensor names, valid values, models enabled."""
    from hexapod_sim.sensors import EncoderParams, FootSwitchParams, ImuParams, RobotSensors
    from hexapod_sim.simulator import SimConfig

    params = yaml.safe_load((CONFIG / "simulator_sensors.yaml").read_text())
    params = params["/**/simulator"]["ros__parameters"]
    classes = {"imu": ImuParams, "encoders": EncoderParams, "foot_switches": FootSwitchParams}
    groups = {k: {} for k in classes}
    for name, value in params.items():
        prefix, _, field = name.partition(".")
        assert prefix in classes and field in {f.name for f in dataclasses.fields(
            classes[prefix])}, name
        groups[prefix][field] = value
    built = {k: classes[k](**v) for k, v in groups.items()}     # the declared checks
    RobotSensors(SimConfig().control_period, built["imu"], built["encoders"],
                 built["foot_switches"])                       # rates and latencies
    assert built["encoders"].enabled and built["foot_switches"].enabled
