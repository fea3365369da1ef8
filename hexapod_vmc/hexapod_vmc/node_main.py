"""The shared ``main()`` of the project's nodes (ROS 2 demo pattern).

init / spin on one executor / finally on_shutdown, destroy and try_shutdown. SIGINT
(Ctrl-C) and SIGTERM stop the spin loop between callbacks and the node exits with status
0. A ValueError raised while the node starts (a bad parameter, a model that does not
match the config) is printed with the node's name and exits with status 2. A node may
define ``done`` (stop spinning when true) and ``on_shutdown()`` (called once at the end,
also after Ctrl-C, while the ROS context is still valid). ``HEXAPOD_PROFILE_DIR=DIR``
writes a cProfile of the node's run to ``DIR/<node>.prof``.
"""

from __future__ import annotations

import signal
import sys
from typing import Callable

import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions


def run_node(factory: Callable[[], Node], name: str, args: list[str] | None = None) -> None:
    import os
    prof_dir = os.environ.get("HEXAPOD_PROFILE_DIR")
    if prof_dir:
        import cProfile
        prof = cProfile.Profile()
        prof.enable()
        try:
            _run_node(factory, name, args)
        finally:
            prof.disable()
            prof.dump_stats(os.path.join(prof_dir, f"{name}.prof"))
        return
    _run_node(factory, name, args)


def _run_node(factory: Callable[[], Node], name: str, args: list[str] | None = None) -> None:
    # SIGINT / SIGTERM end the spin loop here, between callbacks, with the ROS context
    # still valid: a callback never publishes into a context that Ctrl-C already shut
    # down, and on_shutdown() can still log and close files.
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    stop = []
    previous = {sig: signal.signal(sig, lambda signum, frame: stop.append(signum))
                for sig in (signal.SIGINT, signal.SIGTERM)}
    node = None
    code = 0
    try:
        node = factory()
        # One executor for the node's life: rclpy.spin_once(node) would add and remove
        # the node (and rebuild its wait set) on every call.
        executor = make_executor()
        executor.add_node(node)
        while rclpy.ok() and not stop and not getattr(node, "done", False):
            executor.spin_once(timeout_sec=0.1)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except ValueError as err:
        print(f"{name}: {err}", file=sys.stderr, flush=True)
        code = 2
    finally:
        if node is not None:
            shutdown = getattr(node, "on_shutdown", None)
            if shutdown is not None:
                shutdown()
            node.destroy_node()
        rclpy.try_shutdown()
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    if code:
        raise SystemExit(code)


def uses_events_executor() -> bool:
    """Whether make_executor() gives the EventsExecutor (HEXAPOD_EXECUTOR unset or not
    "single"). It hands out every received message in arrival order; a node must then
    not take messages from a subscription itself (the executor would find the message
    gone and fail)."""
    import os
    return os.environ.get("HEXAPOD_EXECUTOR", "events") != "single"


def make_executor(context=None):
    """The executor the nodes spin on: rclpy's EventsExecutor (C++, event driven; it does
    not rebuild a wait set of every entity per callback, which costs ~150 us of Python per
    message with the SingleThreadedExecutor). HEXAPOD_EXECUTOR=single selects the
    SingleThreadedExecutor instead."""
    if not uses_events_executor():
        return SingleThreadedExecutor(context=context)
    from rclpy.experimental.events_executor import EventsExecutor
    return EventsExecutor(context=context)


def log_final(node: Node, text: str) -> None:
    """Log a closing line; after Ctrl-C the context is gone, so print it instead."""
    if rclpy.ok():
        node.get_logger().info(text)
    else:
        print(f"[INFO] [{node.get_name()}]: {text}", file=sys.stderr, flush=True)
