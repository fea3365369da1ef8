"""The shared ``main()`` of the project's nodes (ROS 2 demo pattern).

init / spin on one executor / finally on_shutdown, destroy and try_shutdown. SIGINT
(Ctrl-C) and SIGTERM stop the spin loop between callbacks and the node exits with status
0. A ValueError raised while the node starts (a bad parameter, a model that does not
match the config) is printed with the node's name and exits with status 2. A node may
define ``done`` (stop spinning when true) and ``on_shutdown()`` (called once at the end,
also after Ctrl-C, while the ROS context is still valid). ``HEXAPOD_PROFILE_DIR=DIR``
writes a cProfile of the node's run to ``DIR/<node>.prof``; with
``HEXAPOD_PROFILE_CLOCK=thread`` it counts the Python thread's CPU time (time.thread_time)
instead of wall time, so time spent waiting, preempted or in the middleware's own threads
is left out.

Every node also declares ``sched_priority`` (int, [0, 99]): above 0 its threads (the
Python thread and the DDS middleware's) run under SCHED_FIFO with that priority, as
real-time control loops do (ROS 2 real-time guidance; ros2_control's controller manager
does the same by default); 0 keeps normal scheduling. The control loop's nodes default to
real-time scheduling (DEFAULT_SCHED_PRIORITY: simulator and controller 50, gait planner
45); the recorder to 0. It needs CAP_SYS_NICE (root) or an rtprio limit; without it the
node warns and goes on under normal scheduling. A value outside [0, 99] stops the node
before anything else (each node declares it first).

Every node leaves Fast DDS's shared-memory transport out (transport.default_dds_transport,
before rclpy.init): with it a node killed with SIGKILL and restarted could stay deaf to a
publisher for good.

Parameters given to a node that it does not declare (a misspelt name in ``-p`` or a
parameter file) are named in a warning at start-up with the closest declared names;
rclpy itself ignores them silently.
"""

from __future__ import annotations

from collections.abc import Callable
import gc
import math
import os
import signal
import sys
import time

from rcl_interfaces.msg import IntegerRange, ParameterDescriptor
import rclpy
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions

from .params import READ_ONLY, refuse_retired
from .transport import default_dds_transport  # noqa: F401 (part of this module's API)

#: Default ``sched_priority`` of the control loop's nodes (SCHED_FIFO where permitted):
#: the simulator and the controller are the loop's critical path; the planner's plan is
#: needed one tick later. Measured (bench/soak_realtime.py, README "Benchmarks"): with two
#: busy loops on the two cores, normal scheduling fell 17 times in a minute, these none.
DEFAULT_SCHED_PRIORITY = {"simulator": 50, "controller": 50, "gait_planner": 45,
                          "state_estimator": 50}


def run_node(factory: Callable[[], Node | list[Node]], name: str,
             args: list[str] | None = None) -> None:
    """Run the node ``factory()`` makes until Ctrl-C (module docstring); ``name``: for messages.

    A factory may make several nodes (a composed process, nodes/onboard.py): they spin on one
    executor; a parameter given to the process is unknown only if none of them declares it;
    the process runs under the highest of their ``sched_priority``; it stops when one of them
    is ``done``, and each is shut down.
    """
    prof_dir = os.environ.get("HEXAPOD_PROFILE_DIR")
    if prof_dir:
        import cProfile
        clock = os.environ.get("HEXAPOD_PROFILE_CLOCK", "wall")
        if clock not in ("wall", "thread"):
            raise SystemExit(f"HEXAPOD_PROFILE_CLOCK = {clock!r}: must be 'wall' or 'thread'")
        prof = cProfile.Profile(time.thread_time) if clock == "thread" else cProfile.Profile()
        prof.enable()
        try:
            _run_node(factory, name, args)
        finally:
            prof.disable()
            prof.dump_stats(os.path.join(prof_dir, f"{name}.prof"))
        return
    _run_node(factory, name, args)


def _run_node(factory: Callable[[], Node | list[Node]], name: str,
              args: list[str] | None = None) -> None:
    # Start up under normal scheduling even when started from a SCHED_FIFO process (a
    # child inherits it): a BLAS thread pool that spins while it waits (LQR gains, kernel
    # warm-up) would otherwise starve its own workers. The node's own sched_priority is
    # applied once it has started.
    try:
        apply_sched_priority(0)
    except PermissionError:
        pass                                # nothing to leave: normal scheduling already
    # SIGINT / SIGTERM end the spin loop here, between callbacks, with the ROS context
    # still valid: a callback never publishes into a context that Ctrl-C already shut
    # down, and on_shutdown() can still log and close files.
    default_dds_transport()
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    stop = []
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda signum, frame: stop.append(signum))
    nodes: list[Node] = []
    code = 0
    try:
        made = factory()
        nodes = list(made) if isinstance(made, (list, tuple)) else [made]
        declared = set().union(*(set(n._parameters) for n in nodes))
        for node in nodes:
            warn_unknown_parameters(node, declared)
        # The scheduling is the process's: the highest priority of its nodes.
        start_sched_priority(max(nodes, key=declare_sched_priority))
        # One executor for the node's life: rclpy.spin_once(node) would add and remove
        # the node (and rebuild its wait set) on every call.
        executor = make_executor()
        for node in nodes:
            executor.add_node(node)
        # Everything made at start-up (modules, compiled kernels, the node) is long-lived:
        # keep it out of the garbage collector's full passes, which would otherwise walk
        # all of it in the middle of a control tick.
        gc.freeze()
        while rclpy.ok() and not stop and not any(getattr(n, "done", False) for n in nodes):
            executor.spin_once(timeout_sec=0.1)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except ValueError as err:
        print(f"{name}: {err}", file=sys.stderr, flush=True)
        code = 2
    finally:
        # From here to the process's end (run_node is a node executable's last step) SIGINT
        # and SIGTERM are ignored: a second one while the node stops (a terminal's Ctrl-C
        # signals the whole process group, and ros2 launch signals each node again) would
        # otherwise raise KeyboardInterrupt inside rclpy's destructors (the simulator
        # aborted in pybind11) or, once Python has restored the default handlers at exit,
        # kill the process (status -2). SIG_IGN is the one handler Python keeps at exit.
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, signal.SIG_IGN)
        for node in nodes:
            shutdown = getattr(node, "on_shutdown", None)
            if shutdown is not None:
                shutdown()
            node.destroy_node()
        rclpy.try_shutdown()
    for node in nodes:
        if not code:
            code = getattr(node, "exit_code", 0)  # a node that stopped itself on a failure
    if code:
        raise SystemExit(code)


def apply_sched_priority(priority: int) -> None:
    """Run every thread of this process under SCHED_FIFO, or normal scheduling.

    ``priority`` 1-99 is SCHED_FIFO at that priority, 0 normal scheduling. Threads started
    later inherit it. Raises ValueError for a priority outside [0, 99] and PermissionError
    without CAP_SYS_NICE.
    """
    if not (isinstance(priority, int) and 0 <= priority <= 99):
        raise ValueError(f"parameter 'sched_priority' = {priority!r} must be an integer in "
                         "[0, 99] (0: normal scheduling)")
    policy = os.SCHED_FIFO if priority > 0 else os.SCHED_OTHER
    for tid in os.listdir("/proc/self/task"):
        try:
            os.sched_setscheduler(int(tid), policy, os.sched_param(priority))
        except ProcessLookupError:
            pass                            # the thread ended meanwhile


def sched_fifo_permitted() -> bool:
    """Whether this process may use SCHED_FIFO (CAP_SYS_NICE); leaves it as it was."""
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(1))
    except PermissionError:
        return False
    os.sched_setscheduler(0, os.SCHED_OTHER, os.sched_param(0))
    return True


def declare_sched_priority(node: Node, default: int = 0) -> int:
    """Declare the node's ``sched_priority`` parameter and return it (module docstring).

    Raises ValueError naming it when the value is not an integer in [0, 99]. A node calls
    this first in its constructor, so a bad value stops it before anything else (before
    "ready"); run_node calls it again (then it only reads the value) and applies it.
    """
    if node.has_parameter("sched_priority"):
        return node.get_parameter("sched_priority").value
    try:
        return node.declare_parameter("sched_priority", default, ParameterDescriptor(
            description="SCHED_FIFO priority of the node's threads [-, range [0, 99]]; "
                        "0 = normal scheduling; needs CAP_SYS_NICE" + READ_ONLY, read_only=True,
            integer_range=[IntegerRange(from_value=0, to_value=99, step=1)])).value
    except (InvalidParameterValueException, InvalidParameterTypeException) as err:
        raise ValueError(f"parameter 'sched_priority': {err} (an integer in [0, 99], "
                         "0: normal scheduling)") from None


def start_sched_priority(node: Node) -> int:
    """Apply the node's ``sched_priority`` once it has started; returns the one in force."""
    value = declare_sched_priority(node)
    if value:
        try:
            apply_sched_priority(value)
        except PermissionError:
            node.get_logger().warning(f"sched_priority {value}: SCHED_FIFO refused by the "
                                      "system (needs CAP_SYS_NICE or an rtprio limit, e.g. "
                                      "in /etc/security/limits.conf); running under normal "
                                      "scheduling, where a busy CPU delays the control loop")
            return 0
        node.get_logger().info(f"threads run under SCHED_FIFO, priority {value}")
    return value


def warn_unknown_parameters(node: Node, declared: set[str] | None = None) -> list[str]:
    """Warn about parameters given to the node that it does not declare (a misspelt name).

    A parameter that is gone (hexapod_common.params.RETIRED) raises ValueError instead,
    saying what became of it: start-up stops with that message.

    rclpy ignores them silently. Each is named with the closest declared names; returns
    the unknown names. (use_sim_time is rclpy's own and always declared.) ``declared``: the
    names known in the process (a composed process: every node's), default the node's.
    """
    import difflib

    if declared is None:
        declared = set(node._parameters)            # rclpy: the declared parameters
    given = set(getattr(node, "_parameter_overrides", {}))   # from -p and --params-file
    unknown = sorted(given - declared)
    refuse_retired(node)        # (declare_config did already, for a node that calls it)
    for name in unknown:
        close = difflib.get_close_matches(name, sorted(declared), n=3, cutoff=0.6)
        hint = f"; did you mean {', '.join(repr(c) for c in close)}?" if close else ""
        node.get_logger().warning(f"parameter '{name}' is not a parameter of "
                                  f"{node.get_name()} and is ignored{hint}")
    return unknown


def uses_events_executor() -> bool:
    """Whether make_executor() gives the EventsExecutor (HEXAPOD_EXECUTOR unset or not "single").

    It hands out every received message in arrival order; a node must then not take messages from a
    subscription itself (the executor would find the message gone and fail).
    """
    return os.environ.get("HEXAPOD_EXECUTOR", "events") != "single"


def make_executor(context=None):
    """Make the executor the nodes spin on.

    The executor the nodes spin on: rclpy's EventsExecutor (C++, event driven; it does not rebuild
    a wait set of every entity per callback as the SingleThreadedExecutor does).
    HEXAPOD_EXECUTOR=single selects the SingleThreadedExecutor instead.
    """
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


class KeyedThrottle:
    """Allow at most one report per key and ``period`` [s] (wall time).

    Each kind of problem is then reported, although another kind fills the same log
    call's throttle.
    """

    def __init__(self, period: float = 1.0) -> None:
        self.period = period
        self.last: dict[str, float] = {}

    def ready(self, key: str, period: float | None = None) -> bool:
        """Tell whether a report under ``key`` is due now (and count it as made).

        ``period`` [s]: this key's, instead of the throttle's own.
        """
        now = time.monotonic()
        if now - self.last.get(key, -math.inf) < (self.period if period is None else period):
            return False
        self.last[key] = now
        return True


class ThrottledLogger:
    """A logger's warning and error at most once per key and period, decided before logging.

    What rclpy's ``throttle_duration_sec`` does, without its cost: rclpy's logger looks up
    its caller's source line (``inspect``) before it throttles, about 0.4 ms a call
    (docs/performance.md), so a flood of bad messages, each refused with a throttled log
    call, cost the nodes milliseconds a message. Here a call that is not due returns at
    once. Each call site passes its own key (rclpy throttles per call site).
    """

    def __init__(self, logger) -> None:
        self.logger = logger
        self.gate = KeyedThrottle()

    def warning(self, key: str, text: str, period: float = 1.0) -> bool:
        """Log ``text`` at WARN unless ``key`` was logged less than ``period`` [s] ago."""
        if not self.gate.ready(key, period):
            return False
        self.logger.warning(text)
        return True

    def error(self, key: str, text: str, period: float = 1.0) -> bool:
        """Log ``text`` at ERROR unless ``key`` was logged less than ``period`` [s] ago."""
        if not self.gate.ready(key, period):
            return False
        self.logger.error(text)
        return True
