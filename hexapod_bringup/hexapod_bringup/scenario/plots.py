"""Plots in the layout of the thesis' ch. 6 figures, drawn from a bag.

Any rosbag2 bag (MCAP or sqlite3) with /odom and /hexapod/gait_command can be plotted;
/hexapod/pendulum adds the pendulum panel. The bag is read with rosbags' AnyReader,
which takes the message definitions from the bag itself.

Panels (Fig. 6-2 layout): x-y path; desired (dashed) and actual speed, direction of
travel and turn rate on the left; desired and actual z, roll and pitch on the right;
walk state over time at the bottom; pendulum angle where present.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np


def read_bag(path: str | Path) -> dict[str, np.ndarray]:
    """Time series from a bag: odometry, gait commands, pendulum (by header stamp)."""
    from rosbags.highlevel import AnyReader

    odom, gait, pend = [], [], []
    with AnyReader([Path(path)]) as reader:
        wanted = [c for c in reader.connections
                  if c.topic in ("/odom", "/hexapod/gait_command", "/hexapod/pendulum")]
        for conn, _, raw in reader.messages(connections=wanted):
            msg = reader.deserialize(raw, conn.msgtype)
            t = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
            if conn.topic == "/odom":
                p, o = msg.pose.pose.position, msg.pose.pose.orientation
                v, w = msg.twist.twist.linear, msg.twist.twist.angular
                odom.append([t, p.x, p.y, p.z, o.x, o.y, o.z, o.w, v.x, v.y, v.z, w.x, w.y, w.z])
            elif conn.topic == "/hexapod/gait_command":
                c = msg.command
                gait.append([t, c.speed, c.heading, c.turn_rate, msg.body_height,
                             msg.body_roll, msg.body_pitch, msg.walk_state])
            else:
                pend.append([t, msg.position[0]])
    if not odom:
        raise ValueError(f"bag '{path}' has no /odom messages")
    o = np.unique(np.array(odom), axis=0)
    g = np.unique(np.array(gait), axis=0) if gait else np.zeros((0, 8))
    return {"odom": o, "gait": g, "pendulum": np.unique(np.array(pend), axis=0) if pend
            else np.zeros((0, 2))}


def _euler_and_twist(o: np.ndarray):
    """roll, pitch, yaw, speed, direction, turn rate of odometry rows (metrics' definitions)."""
    from .metrics import derived

    cols = ("t", "x", "y", "z", "qx", "qy", "qz", "qw", "vx", "vy", "vz", "wx", "wy", "wz")
    d = derived({k: o[:, i] for i, k in enumerate(cols)})
    return d["roll"], d["pitch"], d["yaw"], d["speed"], d["direction"], d["turn"]


def series_from_arrays(arrays: dict, body_height: float = 0.15) -> dict[str, np.ndarray]:
    """Give a run's recorded arrays the read_bag() layout (scenario/metrics.py FIELDS)."""
    t = arrays["t"]
    odom = np.column_stack([t, arrays["x"], arrays["y"], arrays["z"], arrays["qx"],
                            arrays["qy"], arrays["qz"], arrays["qw"], arrays["vx"],
                            arrays["vy"], arrays["vz"], arrays["wx"], arrays["wy"], arrays["wz"]])
    gait = np.column_stack([t, arrays["cmd_speed"], arrays["cmd_heading"], arrays["cmd_turn"],
                            np.full_like(t, body_height), np.zeros_like(t), np.zeros_like(t),
                            arrays["walk_state"]])
    finite = np.isfinite(arrays["pendulum"])
    pend = np.column_stack([t[finite], arrays["pendulum"][finite]])
    return {"odom": odom, "gait": gait, "pendulum": pend}


def plot_bag(bag: str | Path, png: str | Path, title: str = "") -> Path:
    """Draw the thesis-style figure of a bag into ``png``; returns its path."""
    plot_series(read_bag(bag), png, title or Path(bag).name)
    return Path(png)


def plot_series(data: dict, png: str | Path, title: str = "") -> int:
    """Draw the thesis-style figure of a series into ``png``; returns the panel count."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    o, g, pend = data["odom"], data["gait"], data["pendulum"]
    t = o[:, 0]
    roll, pitch, yaw, speed, direction, turn = _euler_and_twist(o)
    has_pend = pend.shape[0] > 0
    fig = plt.figure(figsize=(12, 11 if has_pend else 10))
    grid = fig.add_gridspec(5, 2, height_ratios=[2.2, 1, 1, 1, 0.9])
    ax = fig.add_subplot(grid[0, 0])
    ax.plot(o[:, 1], o[:, 2], "k-", lw=1.2)
    ax.plot(o[0, 1], o[0, 2], "go", label="start")
    ax.plot(o[-1, 1], o[-1, 2], "rs", label="end")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title("path")
    ax.legend(loc="best", fontsize=8)
    axp = fig.add_subplot(grid[0, 1])
    if has_pend:
        axp.plot(pend[:, 0], pend[:, 1], "b-", lw=1)
        axp.set_ylabel("pendulum angle [rad]")
        axp.set_title("pendulum")
    else:
        axp.axis("off")
        axp.text(0.05, 0.5, title, fontsize=12, va="center", wrap=True)
    gt = g[:, 0] if g.shape[0] else np.zeros(0)
    left = [("speed [m/s]", speed, g[:, 1] if g.shape[0] else None),
            ("direction [rad]", direction, g[:, 2] if g.shape[0] else None),
            ("turn rate [rad/s]", turn, g[:, 3] if g.shape[0] else None)]
    right = [("z [m]", o[:, 3], g[:, 4] if g.shape[0] else None),
             ("roll [rad]", roll, g[:, 5] if g.shape[0] else None),
             ("pitch [rad]", pitch, g[:, 6] if g.shape[0] else None)]
    for row, ((ln, la, ld), (rn, ra, rd)) in enumerate(zip(left, right), start=1):
        for col, (name, actual, desired) in enumerate(((ln, la, ld), (rn, ra, rd))):
            a = fig.add_subplot(grid[row, col])
            a.plot(t, actual, "k-", lw=0.8, label="actual")
            if desired is not None:
                a.plot(gt, desired, "r--", lw=1.2, label="desired")
            a.set_ylabel(name)
            a.grid(alpha=0.3)
            if row == 1 and col == 0:
                a.legend(loc="best", fontsize=8)
    a = fig.add_subplot(grid[4, :])
    if g.shape[0]:
        a.step(gt, g[:, 7], "b-", where="post", lw=0.8)
    a.set_yticks(range(7))
    a.set_yticklabels(["DS", "B lift", "B swing", "B down", "A lift", "A swing", "A down"],
                      fontsize=7)
    a.set_xlabel("time [s]")
    a.set_ylabel("walk state")
    a.grid(alpha=0.3)
    fig.suptitle(title)
    fig.tight_layout()
    png = Path(png)
    png.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(png, dpi=90)
    panels = sum(1 for ax in fig.axes if ax.axison)
    plt.close(fig)
    return panels
