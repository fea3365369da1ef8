"""Videos of runs with MuJoCo's off-screen renderer (MUJOCO_GL=egl; no display needed).

Frames are rendered from recorded robot configurations: either collected during an
in-process run, or rebuilt from a bag's /odom and /joint_states (so any bag with our
topics can be rendered). A camera tracks the body. MP4 (H.264, via imageio's ffmpeg
wheel) or GIF by the file suffix.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np


def render_video(model, configurations: list[np.ndarray], path: str | Path, fps: float,
                 width: int = 640, height: int = 360) -> int:
    """Render one frame per qpos in ``configurations`` into ``path``; returns the count."""
    os.environ.setdefault("MUJOCO_GL", "egl")
    import imageio.v2 as imageio
    import mujoco

    data = mujoco.MjData(model)
    cam = mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_TRACKING
    cam.trackbodyid = model.body("base_link").id
    cam.distance, cam.elevation, cam.azimuth = 1.4, -25.0, 135.0
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    kwargs = {"fps": fps}
    if path.suffix == ".mp4":
        kwargs.update(codec="libx264", quality=7, macro_block_size=8)
    else:
        kwargs = {"duration": 1.0 / fps, "loop": 0}
    count = 0
    with mujoco.Renderer(model, height, width) as renderer, \
            imageio.get_writer(path, **kwargs) as writer:
        for qpos in configurations:
            data.qpos[:] = qpos
            mujoco.mj_forward(model, data)
            renderer.update_scene(data, camera=cam)
            writer.append_data(renderer.render())
            count += 1
    return count


def configurations_from_bag(bag: str | Path, sim, fps: float) -> list[np.ndarray]:
    """Return qpos per frame (at ``fps`` of simulation time) from a bag's /odom, /joint_states."""
    from rosbags.highlevel import AnyReader

    odom, joints = {}, {}
    with AnyReader([Path(bag)]) as reader:
        wanted = [c for c in reader.connections if c.topic in ("/odom", "/joint_states")]
        for conn, _, raw in reader.messages(connections=wanted):
            msg = reader.deserialize(raw, conn.msgtype)
            ns = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
            if conn.topic == "/odom":
                p, o = msg.pose.pose.position, msg.pose.pose.orientation
                odom[ns] = (p.x, p.y, p.z, o.w, o.x, o.y, o.z)      # to MuJoCo's w-first
            else:
                joints[ns] = (list(msg.name), np.array(msg.position))
    stamps = sorted(set(odom) & set(joints))
    if not stamps:
        raise ValueError(f"bag '{bag}' has no /odom and /joint_states of the same stamps")
    step = int(round(1e9 / fps))
    frames = []
    next_ns = stamps[0]
    qpos0 = sim.data.qpos.copy()
    names = list(sim.robot.joint_names)
    for ns in stamps:
        if ns < next_ns:
            continue
        next_ns += step
        qpos = qpos0.copy()
        qpos[sim.root_qpos:sim.root_qpos + 7] = odom[ns]
        jnames, pos = joints[ns]
        if jnames and jnames != names:
            raise ValueError("joint names in the bag differ from the robot's joint order")
        qpos[sim.qpos_adr] = pos
        frames.append(qpos)
    return frames
