"""Bags recorded by our recorder, read back by independent readers.

Bags recorded by our recorder, read back by independent readers (mcap + mcap_ros2, and rosbags):
topics, types, counts and values; clean close on SIGINT; SIGKILL leaves the complete chunks
readable.
"""

from __future__ import annotations

from pathlib import Path
import textwrap

import numpy as np
import pytest
from ros_helpers import executable, ros_args, spin_until, start, stop, wait_for_log
import yaml

rclpy = pytest.importorskip("rclpy")
from rclpy.duration import Duration  # noqa: E402

from hexapod_msgs.msg import JointTorques, WalkCommand  # noqa: E402

pytestmark = pytest.mark.ros


def mcap_messages(path: Path):
    """(topic, schema name, decoded message) from the .mcap file, with mcap's reader."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    with open(next(path.glob("*.mcap")), "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        return [(ch.topic, sc.name, msg) for sc, ch, _, msg in reader.iter_decoded_messages()]


def mcap_stream_messages(path: Path):
    """Messages of a possibly truncated .mcap, read record by record until it breaks."""
    from mcap.records import Channel, Message, Schema
    from mcap.stream_reader import StreamReader
    from mcap_ros2.decoder import DecoderFactory

    schemas, channels, out = {}, {}, []
    factory = DecoderFactory()
    with open(next(path.glob("*.mcap")), "rb") as f:
        try:
            for rec in StreamReader(f).records:
                if isinstance(rec, Schema):
                    schemas[rec.id] = rec
                elif isinstance(rec, Channel):
                    channels[rec.id] = rec
                elif isinstance(rec, Message):
                    ch = channels[rec.channel_id]
                    schema = schemas[ch.schema_id]
                    decode = factory.decoder_for(ch.message_encoding, schema)
                    out.append((ch.topic, decode(rec.data)))
        except Exception:  # noqa: BLE001 - the truncated tail
            pass
    return out


def metadata_counts(path: Path) -> dict[str, int]:
    meta = yaml.safe_load((path / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["storage_identifier"] == "mcap"
    return {t["topic_metadata"]["name"]: t["message_count"]
            for t in meta["topics_with_message_count"]}


def test_bag_of_a_run_reads_back_with_mcap_and_rosbags(tmp_path):
    from rosbags.highlevel import AnyReader

    from hexapod_bringup.scenario.ros_backend import run_ros
    from hexapod_bringup.scenario.spec import load_scenario

    path = tmp_path / "bag_run.yaml"
    path.write_text(textwrap.dedent("""
        name: bag_run
        duration: 2.0
        settle_time: 0.5
        timeline:
          - {t: 0.0, speed: 0.3, heading: 0.0, turn_rate: 0.0}
    """))
    bag = tmp_path / "run" / "bag"
    metrics, arrays = run_ros(load_scenario(path), tmp_path / "run", bag=bag,
                              score_estimator=False)
    # Recording does not disturb the lockstep run: it equals the in-process one, the walk
    # states and commands exactly and the body's path to 1e-12 m. (Bit for bit it is not
    # always: on a fresh clone, whose nodes compile their kernels on the first run, y
    # differed in its last bits, at most 1.2e-18 m when read back from such a run's bag;
    # with the kernels cached it was equal.
    # A recording that disturbed the loop, a late or lost tick, moves the body by far more.)
    from hexapod_bringup.scenario.inprocess import run_inprocess

    _, inproc = run_inprocess(load_scenario(path), score_estimator=False)
    assert metrics["late_commands"] == 0
    for key in ("cmd_speed", "walk_state"):
        assert np.array_equal(arrays[key], inproc[key]), key
    for key in ("x", "y", "z"):
        assert arrays[key].shape == inproc[key].shape, key
        assert np.max(np.abs(arrays[key] - inproc[key])) <= 1e-12, key
    msgs = mcap_messages(bag)
    types = {topic: schema for topic, schema, _ in msgs}
    assert types["/odom"] == "nav_msgs/msg/Odometry"
    assert types["/joint_states"] == "sensor_msgs/msg/JointState"
    assert types["/hexapod/gait_command"] == "hexapod_msgs/msg/GaitCommand"
    assert types["/hexapod/joint_torques"] == "hexapod_msgs/msg/JointTorques"
    assert types["/hexapod/vmc_state"] == "hexapod_msgs/msg/VmcState"
    assert types["/hexapod/walk_command"] == "hexapod_msgs/msg/WalkCommand"
    counts = {}
    for topic, _, _ in msgs:
        counts[topic] = counts.get(topic, 0) + 1
    recorded = {k: v for k, v in metadata_counts(bag).items() if v}   # silent topics: 0
    assert recorded == counts
    # One odometry per control tick of the run (1000 ticks of 2 ms; the simulator's final
    # state after the last step may or may not make it into the bag before it stops).
    odom = {m.header.stamp.sec * 10**9 + m.header.stamp.nanosec: m
            for topic, _, m in msgs if topic == "/odom"}
    assert set(range(0, 2_000_000_000, 2_000_000)) <= set(odom)
    # Values: the driver's record of the last tick equals the bag's message of that stamp.
    last = odom[1_998_000_000].pose.pose.position
    assert (last.x, last.y, last.z) == (arrays["x"][-1], arrays["y"][-1], arrays["z"][-1])
    # What the controller did, as published: the produced wrench and what was missed of
    # eq. 5.1 (nothing when admissible), every foot inside its friction cone.
    vmc = [m for topic, _, m in msgs if topic == "/hexapod/vmc_state"]
    assert len(vmc) >= 900 and sum(m.admissible for m in vmc) >= 0.98 * len(vmc)
    for m in vmc:
        assert len(m.friction_use) == 6 and max(m.friction_use) <= 1.0 + 1e-6
        if m.admissible:
            e = m.wrench_error
            assert max(abs(e.force.x), abs(e.force.y), abs(e.force.z), abs(e.torque.x),
                       abs(e.torque.y), abs(e.torque.z)) < 1e-8
    # The thesis-layout plot is drawn from the bag: path, 3 + 3 time series, walk state.
    from hexapod_bringup.scenario.plots import plot_series, read_bag

    assert plot_series(read_bag(bag), tmp_path / "plot.png", "bag") == 8
    assert (tmp_path / "plot.png").stat().st_size > 20_000
    # rosbags reads the same bag, with the same counts.
    with AnyReader([bag]) as reader:
        rb_counts = {c.topic: c.msgcount for c in reader.connections if c.msgcount}
    assert rb_counts == counts
    check_metadata_and_compression(bag)
    check_robot_description_and_tf(msgs)


def check_metadata_and_compression(bag: Path) -> None:
    """metadata.yaml: the distro, each topic's offered QoS; the MCAP chunks zstd-compressed."""
    from mcap.reader import make_reader

    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["ros_distro"] == "jazzy"
    assert meta["custom_data"] == {"mcap_chunk_compression": "zstd"}
    assert meta["compression_mode"] == ""        # no rosbag2 file / message compression
    qos = {t["topic_metadata"]["name"]: t["topic_metadata"]["offered_qos_profiles"]
           for t in meta["topics_with_message_count"]}
    assert all(len(profiles) >= 1 for profiles in qos.values()), qos
    assert qos["/odom"][0]["reliability"] == "reliable"
    assert qos["/odom"][0]["durability"] == "volatile"
    for latched in ("/robot_description", "/tf_static"):
        assert qos[latched][0]["durability"] == "transient_local", latched
    with open(next(bag.glob("*.mcap")), "rb") as f:
        chunks = make_reader(f).get_summary().chunk_indexes
    assert chunks and {c.compression for c in chunks} == {"zstd"}
    ratio = (sum(c.uncompressed_size for c in chunks)
             / sum(c.compressed_size for c in chunks))
    assert ratio > 2.5, ratio           # 3.05 measured for this 2 s walk


def quat_matrix(q) -> np.ndarray:
    x, y, z, w = q.x, q.y, q.z, q.w
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def check_robot_description_and_tf(msgs) -> None:
    """Check that the bag shows the robot in 3D: its URDF, and /tf + /tf_static place every link.

    Composing the recorded transforms from odom to each foot gives the foot positions
    the simulator reports on /hexapod/foot_contacts (MuJoCo's foot sites) at that stamp.
    """
    import xml.etree.ElementTree as ET

    urdf = [m.data for topic, _, m in msgs if topic == "/robot_description"]
    assert len(urdf) == 1
    robot = ET.fromstring(urdf[0])
    links = {link.get("name") for link in robot.iter("link")}
    joints = [j.get("name") for j in robot.iter("joint") if j.get("type") == "revolute"]
    names = next(m.name for topic, _, m in msgs if topic == "/joint_states")
    assert joints == list(names)          # the URDF's joints are /joint_states' joints
    static = [t for topic, _, m in msgs if topic == "/tf_static" for t in m.transforms]
    assert {t.child_frame_id for t in static} == {f"{leg}_foot" for leg in
                                                  ("LF", "LM", "LR", "RF", "RM", "RR")}

    def stamp(header) -> int:
        return header.stamp.sec * 10**9 + header.stamp.nanosec

    tf = {}
    for topic, _, m in msgs:
        if topic == "/tf":
            tf.setdefault(stamp(m.transforms[0].header), []).extend(m.transforms)
    contacts = {stamp(m.header): m for topic, _, m in msgs if topic == "/hexapod/foot_contacts"}
    common = sorted(set(tf) & set(contacts))
    assert len(common) >= 90            # /tf at 50 Hz over the 2 s
    frames = {t.child_frame_id for t in tf[common[0]]} | {t.child_frame_id for t in static}
    assert frames | {"base_link"} == links
    for ns in common[::10]:
        edges = {t.child_frame_id: t for t in tf[ns] + static}
        contact = contacts[ns]
        for i, leg in enumerate(contact.leg_names):
            frame, pos, rot = f"{leg}_foot", np.zeros(3), np.eye(3)
            chain = []
            while frame != "odom":
                chain.append(edges[frame])
                frame = edges[frame].header.frame_id
            for t in reversed(chain):       # odom -> base_link -> ... -> foot
                tr = t.transform.translation
                pos = pos + rot @ np.array([tr.x, tr.y, tr.z])
                rot = rot @ quat_matrix(t.transform.rotation)
            p = contact.position[i]
            assert np.allclose(pos, [p.x, p.y, p.z], atol=1e-9), (leg, ns)



def record(tmp_path, topic: str):
    bag = tmp_path / "bag"
    proc = start([executable("recorder"), *ros_args({"output": bag, "topics": f'["{topic}"]'})],
                 tmp_path / "recorder.log")
    return proc, bag


@pytest.mark.parametrize("signame", ["SIGINT", "SIGTERM"])
def test_signal_closes_the_bag_with_matching_counts(tmp_path, ros_node, signame):
    import os
    import signal

    proc, bag = record(tmp_path, "/hexapod/walk_command")
    pub = ros_node.create_publisher(WalkCommand, "/hexapod/walk_command", 1000)
    try:
        assert spin_until(ros_node, lambda: pub.get_subscription_count() >= 1, 60)
        for i in range(300):
            pub.publish(WalkCommand(speed=i * 0.001, heading=-0.5, turn_rate=0.25))
        # The recorder's reader holds them all (acknowledged); the signal may come before
        # its callbacks have run: it writes what it received before closing the bag.
        assert pub.wait_for_all_acked(Duration(seconds=60))
    finally:
        os.killpg(proc.pid, getattr(signal, signame))
        assert proc.wait(timeout=30) == 0, (tmp_path / "recorder.log").read_text()
        ros_node.destroy_publisher(pub)
    assert metadata_counts(bag) == {"/hexapod/walk_command": 300}
    msgs = mcap_messages(bag)
    assert [m.speed for _, _, m in msgs] == [i * 0.001 for i in range(300)]
    assert all(m.heading == -0.5 and m.turn_rate == 0.25 for _, _, m in msgs)
    assert "bag closed" in (tmp_path / "recorder.log").read_text()


def test_shutdown_writes_what_arrived_but_was_not_handed_out(tmp_path, ros_node):
    """Messages received but not yet handed out are written at shutdown.

    Messages DDS has delivered to the recorder but its executor has not run yet are written at
    shutdown, not lost: here its executor never runs at all.
    """
    from rclpy.parameter import Parameter

    from hexapod_bringup.recorder_node import RecorderNode

    bag = tmp_path / "bag"
    rec = RecorderNode(parameter_overrides=[
        Parameter("output", value=str(bag)),
        Parameter("topics", value=["/hexapod/walk_command"])])
    pub = ros_node.create_publisher(WalkCommand, "/hexapod/walk_command", 1000)
    try:
        assert spin_until(ros_node, lambda: pub.get_subscription_count() >= 1, 60)
        for i in range(50):
            pub.publish(WalkCommand(speed=i * 0.01))
        assert pub.wait_for_all_acked(Duration(seconds=60))
        assert rec.bag.counts.get("/hexapod/walk_command", 0) == 0    # none handed out yet
        rec.on_shutdown()
    finally:
        rec.destroy_node()
        ros_node.destroy_publisher(pub)
    assert metadata_counts(bag) == {"/hexapod/walk_command": 50}
    assert [m.speed for _, _, m in mcap_messages(bag)] == [i * 0.01 for i in range(50)]


def test_sigkill_leaves_complete_chunks_readable(tmp_path, ros_node):
    import os
    import signal

    proc, bag = record(tmp_path, "/hexapod/joint_torques")
    pub = ros_node.create_publisher(JointTorques, "/hexapod/joint_torques", 1000)
    names = [f"joint_number_{j:02d}" for j in range(18)]
    n = 8000                                     # ~3 MiB: at least two 1 MiB chunks
    try:
        assert spin_until(ros_node, lambda: pub.get_subscription_count() >= 1, 60)
        for i in range(n):
            pub.publish(JointTorques(name=names, effort=[float(i)] * 18))
            if i % 200 == 199:                   # paced: the recorder keeps up
                spin_until(ros_node, lambda: False, 0.1)
        spin_until(ros_node, lambda: False, 2.0)  # recorder drains and flushes (0.5 s)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
        ros_node.destroy_publisher(pub)
    assert not (bag / "metadata.yaml").exists()  # no clean close happened
    got = mcap_stream_messages(bag)
    assert len(got) >= 3000                      # at least the complete chunks
    values = [m.effort[0] for _, m in got]
    assert values == [float(i) for i in range(len(values))]   # what was published, in order
    assert all(list(m.name) == names for _, m in got)


def test_an_output_the_bag_cannot_be_written_to_is_named_with_the_reason(tmp_path):
    """A parent that is a file: exit 2 naming the path and why, no traceback."""
    import subprocess

    (tmp_path / "file").write_text("not a folder")
    bag = tmp_path / "file" / "bag"
    proc = subprocess.run([executable("recorder"), *ros_args({"output": bag})],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2, proc.stdout + proc.stderr
    assert (f"parameter 'output' = '{bag}': cannot create the bag there: Not a directory"
            in proc.stderr), proc.stderr
    assert "Traceback" not in proc.stderr


def test_a_topic_that_never_appears_is_reported(tmp_path):
    """A requested topic of unknown type that nobody publishes: a warning, then the bag."""
    log = tmp_path / "recorder.log"
    bag = tmp_path / "bag"
    proc = start([executable("recorder"),
                  *ros_args({"output": bag, "topics": '["/hexapod/walk_command", "/nope"]'})],
                 log)
    try:
        text = wait_for_log(log, "not recording /nope", proc)
        assert "not recording /nope: no such topic has appeared in 5 s" in text, text
    finally:
        assert stop(proc) == 0
    assert "never recorded (never appeared): /nope" in log.read_text(), log.read_text()
    assert (bag / "metadata.yaml").is_file()


def full_disk(tmp_path, size: str):
    """Mount a tmpfs of ``size`` at tmp_path/disk (root only; skips otherwise)."""
    import os
    import subprocess

    if os.geteuid() != 0:
        pytest.skip("mounting a small tmpfs needs root")
    disk = tmp_path / "disk"
    disk.mkdir()
    done = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(disk)],
                          capture_output=True, text=True)
    if done.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here: {done.stderr.strip()}")
    return disk


def flood(ros_node, proc, seconds_cap: float = 120.0) -> int:
    """Publish random joint states (~0.7 kB each, incompressible) until ``proc`` ends."""
    import time

    from sensor_msgs.msg import JointState

    pub = ros_node.create_publisher(JointState, "/joint_states", 1000)
    rng = np.random.default_rng(3)
    msg = JointState()
    msg.name = [f"joint_{i}" for i in range(18)]
    sent, deadline = 0, time.monotonic() + seconds_cap
    while proc.poll() is None and time.monotonic() < deadline:
        msg.position, msg.velocity, msg.effort = (rng.normal(size=18).tolist()
                                                  for _ in range(3))
        pub.publish(msg)
        sent += 1
        if sent % 50 == 0:
            rclpy.spin_once(ros_node, timeout_sec=0.0)
    ros_node.destroy_publisher(pub)
    return sent


@pytest.mark.parametrize("min_free", [4.0, 0.0], ids=["stops_before_full", "write_fails"])
def test_a_full_disk_ends_the_recording_with_a_message_and_a_readable_bag(tmp_path, ros_node,
                                                                          min_free):
    """An 8 MB filesystem: the recorder stops on its own (exit 1), naming the bag and why.

    With min_free_space (4 MiB, the default) it stops before the disk is full and closes
    the bag with its metadata: the counts match the file. With 0 it records until a write
    fails: the error names the bag and the reason, and every message of the complete
    chunks reads back.
    """
    disk = full_disk(tmp_path, "8m")
    bag = disk / "bag"
    try:
        proc = start([executable("recorder"), *ros_args(
            {"output": bag, "topics": '["/joint_states"]', "min_free_space": min_free})],
            tmp_path / "recorder.log")
        wait_for_log(tmp_path / "recorder.log", "recording", proc)
        sent = flood(ros_node, proc)
        assert proc.wait(timeout=60) == 1, (tmp_path / "recorder.log").read_text()
        log = (tmp_path / "recorder.log").read_text()
        assert "Traceback" not in log, log
        if min_free:
            assert f"free on the filesystem of {bag}" in log and "stopped recording" in log
            counts = metadata_counts(bag)
            msgs = mcap_messages(bag)
            assert counts == {"/joint_states": len(msgs)} and len(msgs) > 500, (counts, sent)
        else:
            assert f"cannot write to the bag {bag}: No space left on device" in log, log
            msgs = mcap_stream_messages(bag)
            assert len(msgs) > 500 and {topic for topic, _ in msgs} == {"/joint_states"}
    finally:
        import subprocess

        subprocess.run(["umount", str(disk)], capture_output=True)
