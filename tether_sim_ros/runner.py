"""``main()`` for the suite's nodes: init, spin, orderly Ctrl-C / SIGTERM handling, exit status.

Exit status: 0 after Ctrl-C, SIGTERM or a node that finished its run (``duration``); 2 for an
invalid parameter at start (:class:`~tether_sim_ros.parameters.StartupParameterError`, one line on
stderr naming it); 1 when the node cannot start for another reason (:class:`StartupError`).
``-h``/``--help`` before ``--ros-args`` prints the node's parameters and exits 0 (:mod:`.node_help`).
SIGUSR1 prints every thread's Python stack to stderr (:mod:`faulthandler`), for a node that seems hung.
"""

from __future__ import annotations

import faulthandler
import signal
import sys
from collections.abc import Callable, Sequence
from typing import Any

import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions
from rclpy.task import Future

from .node_help import help_requested, help_text
from .parameters import StartupParameterError

__all__ = ["STOP_TIMEOUT_S", "StartupError", "run_node"]

STOP_TIMEOUT_S = 10.0
"""Longest wall time (s) a stopping node's ROS teardown may take before the process ends with its stacks printed."""


class StartupError(Exception):
    """The node cannot start (not a parameter problem: e.g. no trim); exit status 1."""


def _spin_until_done(executor: SingleThreadedExecutor, done: Future) -> None:
    """Spin until ``done`` completes (or the context shuts down), without growing memory.

    Not ``executor.spin_until_future_complete(done)``: in rclpy 7.1 (Jazzy) it adds a done-callback
    to the future at every wake-up (``spin_once_until_future_complete``), and a future that stays
    pending for the whole run keeps them all, about 0.2 kB per callback the executor runs. A
    recorder runs one per message (measured: +86 MB per simulated hour in a fast-mode suite run).
    Here the future wakes the executor once, when it completes.
    """
    done.add_done_callback(lambda _: executor.wake())
    while executor.context.ok() and not done.done():
        executor.spin_once()


def run_node(
    factory: Callable[[], Node],
    name: str,
    args: Sequence[str] | None = None,
    own_signals: bool = False,
    usage: Callable[[], str] | None = None,
) -> int:
    """Create the node from ``factory`` and spin it until it is done or stopped; returns the exit status.

    A node with a ``done`` future (``rclpy.task.Future``) is spun until that completes. With
    ``own_signals`` (the recorder, which must close its file) rclpy's SIGINT/SIGTERM handlers are
    not installed: the signals complete ``node.done`` instead, and the node's ``close()`` runs
    before shutdown. ``-h``/``--help`` (before ``--ros-args``) prints ``usage()`` (a node's own text) or,
    without it, the node's parameters (:func:`.node_help.help_text`), and returns 0 without starting anything.
    """
    if help_requested(args):  # --help: the node's parameters, and exit 0 without starting ROS
        text = usage() + "\n" if usage is not None else help_text(sys.modules[factory.__module__], name)
        print(text, end="", flush=True)
        return 0
    options = SignalHandlerOptions.NO if own_signals else SignalHandlerOptions.ALL
    if hasattr(signal, "SIGUSR1"):  # a hung node prints every thread's Python stack to stderr on SIGUSR1
        faulthandler.register(signal.SIGUSR1, all_threads=True)
    rclpy.init(args=None if args is None else list(args), signal_handler_options=options)
    node: Any = None
    executor = SingleThreadedExecutor()
    try:
        try:
            node = factory()
        except StartupParameterError as exc:
            print(f"{name}: error: {exc}", file=sys.stderr, flush=True)
            return 2
        except StartupError as exc:
            print(f"{name}: error: {exc}", file=sys.stderr, flush=True)
            return 1
        done = getattr(node, "done", None)
        if own_signals:

            def stop(signum: int, _frame: Any) -> None:
                if done is not None and not done.done():
                    done.set_result(0)

            signal.signal(signal.SIGINT, stop)
            signal.signal(signal.SIGTERM, stop)
        executor.add_node(node)
        if done is None:
            executor.spin()
        else:
            _spin_until_done(executor, done)
        return int(done.result() or 0) if done is not None and done.done() else 0
    except (KeyboardInterrupt, ExternalShutdownException):
        return 0
    except Exception:
        # SIGINT/SIGTERM shut the context down while the node was being built (its endpoints then fail to be
        # created, whatever the entity): the stop the user asked for, not a fault of the node
        if not rclpy.ok():
            return 0
        raise
    finally:
        if node is not None:
            close = getattr(node, "close", None)
            if close is not None:
                close()  # the node's own ending (the recorder closes its file) is never cut short
        # a node asked to stop must stop: should the DDS teardown hang (seen: a node that did not exit for over a
        # minute after SIGTERM, about one stop in twenty), print every thread's stack and end the process
        faulthandler.dump_traceback_later(STOP_TIMEOUT_S, exit=True)
        if node is not None:
            executor.shutdown(timeout_sec=1.0)
            node.destroy_node()
        rclpy.try_shutdown()
        faulthandler.cancel_dump_traceback_later()
