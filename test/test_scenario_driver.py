"""Parts of the scenario driver and of the nodes' start-up.

Parts of the ros backend's scenario driver and of the nodes' start-up that the closed-loop tests do
not isolate: the stamp read from serialized messages, the command keep-alive, the kernel warm-up,
and the frozen start-up objects.
"""

from __future__ import annotations

import os
import pstats
import subprocess
import sys
import textwrap

import pytest

rclpy = pytest.importorskip("rclpy")
from geometry_msgs.msg import PointStamped  # noqa: E402
from nav_msgs.msg import Odometry  # noqa: E402
from rclpy.serialization import serialize_message  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402

from hexapod_bringup.scenario.ros_backend import keepalive_ticks, raw_stamp_ns  # noqa: E402
from hexapod_bringup.scenario.spec import load_scenario  # noqa: E402
from hexapod_msgs.msg import GaitCommand  # noqa: E402


@pytest.mark.parametrize("msg_type", [Odometry, GaitCommand, JointState, PointStamped])
@pytest.mark.parametrize("sec, nanosec", [(0, 0), (0, 2_000_000), (17, 999_999_999),
                                          (2**31 - 1, 123)])
def test_raw_stamp_is_the_header_stamp(msg_type, sec, nanosec):
    """The stamp read from serialized bytes equals rclpy's.

    The stamp read from the serialized bytes equals the one rclpy serialized, with variable-length
    fields (frame ids, names) present.
    """
    msg = msg_type()
    msg.header.stamp.sec, msg.header.stamp.nanosec = sec, nanosec
    msg.header.frame_id = "odom" * 7
    if msg_type is JointState:
        msg.name = ["a", "bb"]
        msg.position = [1.0, 2.0]
    assert raw_stamp_ns(serialize_message(msg)) == sec * 1_000_000_000 + nanosec


def test_raw_stamp_refuses_other_encodings():
    data = bytearray(serialize_message(Odometry()))
    data[1] = 0x00          # big-endian CDR
    with pytest.raises(ValueError, match="little-endian CDR"):
        raw_stamp_ns(bytes(data))
    with pytest.raises(ValueError, match="little-endian CDR"):
        raw_stamp_ns(b"\x00\x01\x00")


def test_keepalive_stays_well_inside_the_command_timeout(tmp_path):
    def scenario(extra: str = ""):
        path = tmp_path / "s.yaml"
        path.write_text(textwrap.dedent(f"""
            name: k
            duration: 1.0
            settle_time: 0.5
            timeline:
              - {{t: 0.0, speed: 0.3, heading: 0.0, turn_rate: 0.0}}
            {extra}
        """))
        return load_scenario(path)

    assert keepalive_ticks(scenario(), 0.002) == 50              # default timeout 0.5 s
    small = scenario("planner: {command_timeout: 0.02}")
    assert keepalive_ticks(small, 0.002) * 0.002 <= 0.02 / 4 + 1e-12
    tiny = scenario("planner: {command_timeout: 0.01}")
    assert keepalive_ticks(tiny, 0.002) == 1


PER_TICK_KERNELS = {
    "hexapod_common.kinematics": ["foot_kinematics_kernel"],
    "hexapod_vmc.core.gait_planner": ["lag_kernel", "ground_velocity_kernel",
                                      "capture_offset_kernel"],
    "hexapod_vmc.core.tripod_tick": ["tripod_tick_kernel"],
    "hexapod_vmc.core.gait_state_machine": ["machine_share_a_kernel"],
    "hexapod_vmc.core.fall_detector": ["tilt_and_height_kernel"],
    "hexapod_vmc.core.support_plane": ["support_plane_kernel", "dead_band"],
    "hexapod_vmc.core.gait_engine": ["engine_clock_kernel", "stance_legs_kernel",
                                     "engine_feet_kernel", "half_stride_kernel"],
    "hexapod_vmc.core.swing_controller": ["careful_landing"],
    "hexapod_vmc.core.walking_controller": ["control_tick_kernel"]}


def loaded_kernels(warm_up_call: str) -> dict:
    """Return {kernel: compiled signatures} in a new process after ``warm_up_call``."""
    code = textwrap.dedent(f"""
        import importlib
        from hexapod_common.robot_config import RobotConfig
        from hexapod_vmc.core import walking_controller
        walking_controller.{warm_up_call}
        for mod, names in {PER_TICK_KERNELS!r}.items():
            for name in names:
                print(name, len(getattr(importlib.import_module(mod), name).signatures))
    """)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout
    return {name: int(n) for name, n in (line.split() for line in out.splitlines())}


def test_warm_up_loads_every_per_tick_kernel():
    """After warm_up_kernels every per-tick kernel is compiled.

    After warm_up_kernels, a new process has a compiled signature for every kernel the planner and
    the controller call from Python per tick (walking and pendulum balancing alike): none is loaded
    in the first tick. The gait planner node's warm-up (``controller=False``) loads the
    planner's and leaves the controller's tick unloaded (it never runs there).
    """
    counts = loaded_kernels("warm_up_kernels(RobotConfig())")
    assert len(counts) == 15 and all(n >= 1 for n in counts.values()), counts
    planner_only = loaded_kernels("warm_up_kernels(RobotConfig(), controller=False)")
    assert planner_only.pop("control_tick_kernel") == 0
    assert all(n >= 1 for n in planner_only.values()), planner_only


def test_nodes_keep_start_up_objects_out_of_full_collections(tmp_path):
    """A node's full garbage collection does not walk its start-up objects.

    run_node freezes what start-up made before it spins: a full garbage collection in a running
    node does not walk the modules, kernels and node (~25 ms otherwise).
    """
    code = textwrap.dedent("""
        import gc
        from rclpy.node import Node
        from hexapod_common.ros.node_main import run_node

        class Probe(Node):
            def __init__(self):
                super().__init__("gc_probe")
                self.done = False
                self.create_timer(0.01, self.check)

            def check(self):
                gc.collect()
                print("frozen", gc.get_freeze_count(), "tracked", len(gc.get_objects()))
                self.done = True

        run_node(Probe, "gc_probe")
    """)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, timeout=120).stdout.split()
    frozen, tracked = int(out[1]), int(out[3])
    assert frozen > 10_000 and tracked < frozen / 100, out


@pytest.mark.parametrize("clock", ["wall", "thread"])
def test_a_nodes_profile_counts_wall_or_its_threads_cpu_time(tmp_path, clock):
    """HEXAPOD_PROFILE_DIR writes the profile; HEXAPOD_PROFILE_CLOCK=thread leaves waits out.

    The probe sleeps 0.4 s in one function: the wall-clock profile counts it, the thread-CPU
    one does not.
    """
    code = textwrap.dedent("""
        import time
        from rclpy.node import Node
        from hexapod_common.ros.node_main import run_node

        def nap():
            time.sleep(0.4)

        class Probe(Node):
            def __init__(self):
                super().__init__("profile_probe")
                nap()
                self.done = True

        run_node(Probe, "profile_probe")
    """)
    env = {**os.environ, "HEXAPOD_PROFILE_DIR": str(tmp_path), "HEXAPOD_PROFILE_CLOCK": clock}
    subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                   timeout=120, env=env)
    stats = pstats.Stats(str(tmp_path / "profile_probe.prof")).stats
    (napped,) = [v[3] for (_, _, name), v in stats.items() if name == "nap"]
    if clock == "wall":
        assert napped >= 0.4
    else:
        assert napped < 0.1


def test_a_bad_profile_clock_stops_the_node_naming_it(tmp_path):
    env = {**os.environ, "HEXAPOD_PROFILE_DIR": str(tmp_path), "HEXAPOD_PROFILE_CLOCK": "cpu"}
    code = "from hexapod_common.ros.node_main import run_node; run_node(None, 'x')"
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                       timeout=120, env=env)
    assert r.returncode != 0
    assert "HEXAPOD_PROFILE_CLOCK = 'cpu': must be 'wall' or 'thread'" in r.stderr
