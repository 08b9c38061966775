# Copyright 2026 agwo_planner contributors
# SPDX-License-Identifier: Apache-2.0
"""What the package's nodes share about their lifetime: the base class and the ``main`` loop."""

import logging
import signal
import threading

import rclpy
from rclpy.exceptions import InvalidHandle
from rclpy.executors import ExternalShutdownException, MultiThreadedExecutor
from rclpy.lifecycle import LifecycleNode
from rclpy.signals import SignalHandlerOptions

#: Signals that end the process cleanly (``ros2 launch`` sends SIGINT, then SIGTERM).
STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)
#: Seconds to wait for the spin thread once the executor is shut down.
SPIN_JOIN_TIMEOUT_S = 10.0
#: Seconds between two looks of the main thread at the stop flag.
STOP_POLL_S = 0.1

_log = logging.getLogger('agwo_planner')


class ManagedNode(LifecycleNode):
    """
    A ``rclpy.lifecycle.LifecycleNode`` that leaves the ROS graph when destroyed.

    rclpy 7.1's ``destroy_node`` leaves the lifecycle state machine alive, and with it
    the node and its ``~/change_state``, ``~/get_state`` ... services, until the Python
    object is garbage-collected: a second node of the same name in the same process
    (a restarted node, the next test) then shares the graph with a stale copy whose
    services answer nothing.  Here the state machine is destroyed with the node.
    """

    def destroy_node(self):
        """Destroy the node and its lifecycle state machine."""
        super().destroy_node()
        self._state_machine.destroy_when_not_in_use()


def spin_until_shutdown(make_node, args=None):
    """
    Create a node, spin it on a multi-threaded executor until SIGINT/SIGTERM, and clean up.

    The signals are handled here rather than by rclpy: rclpy 7.1's signal thread
    triggers the executors' guard conditions while the main thread, woken by the first
    of them, may already be destroying the others.  That was a segfault at Ctrl-C (seen
    in about 1 of 50 interrupted uploads under load).  Here the first signal only sets
    a flag (no lock is taken in the handler); the main thread, which looks at it every
    :data:`STOP_POLL_S`, then shuts the executor down, joins the spin thread and
    destroys the node.  A second signal gets the default behaviour (forced exit).

    Parameters
    ----------
    make_node : callable
        Builds the node (called after ``rclpy.init``).
    args : list of str, optional
        Command line (``--ros-args ...``); default ``sys.argv``.

    Returns
    -------
    int
        0 after a clean shutdown.

    """
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    signalled = []                          # appended to by the signal handler
    previous = _install_stop_handlers(signalled)
    node = None
    executor = MultiThreadedExecutor()
    closing = threading.Event()
    failures = []                           # what ended the spin thread, re-raised here

    def spin():
        try:
            executor.spin()
        except ExternalShutdownException:
            pass
        except InvalidHandle as exc:
            # rclpy 7.1: shutdown() does not wait for callbacks in flight, whose
            # completion then triggers the executor's destroyed guard condition
            if not closing.is_set():
                failures.append(exc)
        except BaseException as exc:      # noqa: B902 - re-raised on the main thread
            failures.append(exc)

    spinner = threading.Thread(target=spin, name='ros_spin')
    try:
        node = make_node()
        executor.add_node(node)
        spinner.start()
        while spinner.is_alive() and not signalled:
            spinner.join(STOP_POLL_S)
    finally:
        closing.set()
        executor.shutdown()
        if spinner.is_alive():
            spinner.join(SPIN_JOIN_TIMEOUT_S)
        # rclpy 7.1's MultiThreadedExecutor.shutdown() leaves its thread pool running until
        # interpreter exit; stop it here so that no thread outlives main().
        pool = getattr(executor, '_executor', None)
        if pool is not None:
            pool.shutdown(wait=True)
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
        _restore_handlers(previous)
    if failures:
        raise failures[0]
    leftover = [t.name for t in threading.enumerate()
                if t is not threading.main_thread() and t.is_alive()]
    if leftover:
        _log.warning('threads still alive at exit: %s', leftover)
    return 0


def _install_stop_handlers(signalled):
    """Make the first SIGINT/SIGTERM append to ``signalled``; return the handlers replaced."""
    if threading.current_thread() is not threading.main_thread():
        return {}                          # signal.signal works on the main thread only
    previous = {sig: signal.getsignal(sig) for sig in STOP_SIGNALS}

    def on_signal(signum, frame):
        _restore_handlers(previous)        # a second signal forces the exit
        signalled.append(signum)

    for sig in STOP_SIGNALS:
        signal.signal(sig, on_signal)
    return previous


def _restore_handlers(previous):
    for sig, handler in previous.items():
        signal.signal(sig, handler if handler is not None else signal.SIG_DFL)
