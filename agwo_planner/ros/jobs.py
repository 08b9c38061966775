# Copyright 2026 agwo_planner contributors
# SPDX-License-Identifier: Apache-2.0
"""
The threading model of the nodes: one worker thread per job, results on the executor.

:class:`JobRunner` runs ``work(job)`` in a new ``threading.Thread`` for every
:meth:`~JobRunner.start`; starting a job preempts the running one (its
``threading.Event`` is set, so a cooperative worker stops at its next check, and its
result is marked stale).  A worker hands its result (and any intermediate
:meth:`~JobRunner.post`) to a queue and calls ``wake()`` -- in a node the
``trigger()`` of a guard condition, whose callback runs :meth:`~JobRunner.drain` on
an executor thread and handles the events there.  So publishing, service responses
and the node's state change only on the executor, and the worker never touches ROS
entities.  Nothing here imports rclpy: tests pass a plain callable as ``wake`` and
call ``drain()`` themselves.
"""

from dataclasses import dataclass
import queue
import threading
import time
from typing import Any

#: Event kind of a finished job (its outcome is the payload).
DONE = 'done'
#: Seconds queued events may wait after a wake before :meth:`JobRunner.rewake` wakes again.
REWAKE_AFTER_S = 0.5


class Job:
    """
    One unit of work, its cancel event and timings.

    Parameters
    ----------
    number : int
        Sequence number given by the runner (1, 2, ...).
    request : object
        What to do (e.g. a ``PlanRequest``); read by ``work``.
    kind : str
        A label (e.g. ``plan`` or ``check``).

    Attributes
    ----------
    event : threading.Event
        Set when the job is cancelled or preempted; workers poll it.
    started, preempted_at, finished_at : float or None
        ``time.monotonic()`` stamps.

    """

    def __init__(self, number, request, kind=''):
        self.number = number
        self.request = request
        self.kind = kind
        self.event = threading.Event()
        self.thread = None
        self.started = time.monotonic()
        self.preempted_at = None
        self.finished_at = None

    @property
    def cancelled(self):
        """Return True once the job has been cancelled or preempted."""
        return self.event.is_set()

    def __repr__(self):
        return f'Job({self.number}, {self.kind!r})'


@dataclass(frozen=True)
class JobEvent:
    """
    A message from a worker, delivered by :meth:`JobRunner.drain`.

    Attributes
    ----------
    kind : str
        :data:`DONE` or the kind given to :meth:`JobRunner.post`.
    job : Job
        The job it belongs to.
    payload : object
        The outcome (``DONE``) or the posted payload.
    current : bool
        True if ``job`` was the runner's current job when the event was drained (a
        preempted job's events have ``current`` False).

    """

    kind: str
    job: Job
    payload: Any
    current: bool


class JobRunner:
    """
    Run jobs in worker threads, one current job at a time.

    Parameters
    ----------
    work : callable
        ``work(job) -> outcome``, run in the worker thread.  An exception becomes the
        outcome ``on_error(job, exc)``.
    wake : callable
        Called (from the worker) after each event is queued, e.g. a guard
        condition's ``trigger``; exceptions from it are ignored (node destroyed).
    on_error : callable
        ``on_error(job, exc) -> outcome`` for a worker that raised.
    name : str
        Prefix of the thread names.

    """

    def __init__(self, work, wake, on_error, *, name='agwo_job'):
        self._work = work
        self._wake = wake
        self._on_error = on_error
        self._name = name
        self._lock = threading.Lock()
        self._events = queue.Queue()
        self._current = None
        self._counter = 0
        self._threads = []
        self._last_wake = time.monotonic()
        self.rewakes = 0                  # see rewake()

    @property
    def current(self):
        """Return the running job, or None."""
        return self._current

    @property
    def pending(self):
        """Return True while events wait for :meth:`drain`."""
        return not self._events.empty()

    def start(self, request, kind=''):
        """
        Start a job, preempting (cancelling) the running one.

        Parameters
        ----------
        request : object
            The job's request.
        kind : str
            The job's label.

        Returns
        -------
        tuple
            ``(job, preempted)``: the new :class:`Job` and the preempted one (or None).

        """
        with self._lock:
            old = self._current
            if old is not None:
                old.event.set()
                old.preempted_at = time.monotonic()
            self._counter += 1
            job = Job(self._counter, request, kind)
            self._current = job
            job.thread = threading.Thread(target=self._run, args=(job,),
                                          name=f'{self._name}_{job.number}', daemon=True)
            self._threads = [t for t in self._threads if t.is_alive()] + [job.thread]
        job.thread.start()
        return job, old

    def cancel(self):
        """
        Cancel the running job (its result will arrive with ``current`` False).

        Returns
        -------
        Job or None
            The cancelled job.

        """
        with self._lock:
            job = self._current
            if job is not None:
                job.event.set()
                job.preempted_at = time.monotonic()
                self._current = None
        return job

    def post(self, job, kind, payload=None):
        """
        Queue an intermediate event from a worker and wake the executor.

        Parameters
        ----------
        job : Job
            The posting job.
        kind : str
            Event kind (not :data:`DONE`).
        payload : object
            Anything.

        """
        self._events.put((kind, job, payload))
        self._signal()

    def _signal(self):
        self._last_wake = time.monotonic()
        try:
            self._wake()
        except Exception:                 # noqa: B902 - the node is already destroyed
            pass

    def rewake(self, min_age_s=REWAKE_AFTER_S):
        """
        Wake the executor again if queued events have waited ``min_age_s`` since the last wake.

        A watchdog for a lost wakeup, called from a periodic timer: one wake per event
        must not be the only thing that can deliver a job's result.  Counted in
        :attr:`rewakes`.

        Parameters
        ----------
        min_age_s : float
            Seconds since the last wake before events count as forgotten.

        Returns
        -------
        bool
            True if it woke the executor.

        """
        if self._events.empty() or time.monotonic() - self._last_wake < min_age_s:
            return False
        self.rewakes += 1
        self._signal()
        return True

    def _run(self, job):
        try:
            outcome = self._work(job)
        except Exception as exc:          # noqa: B902 - report, never kill the node
            outcome = self._on_error(job, exc)
        job.finished_at = time.monotonic()
        self._events.put((DONE, job, outcome))
        self._signal()

    def drain(self):
        """
        Return the queued events, oldest first (call on the executor thread).

        A :data:`DONE` event of the current job clears :attr:`current`.

        Returns
        -------
        list of JobEvent
            The events; a preempted job's have ``current`` False.

        """
        out = []
        while True:
            try:
                kind, job, payload = self._events.get_nowait()
            except queue.Empty:
                return out
            with self._lock:
                current = job is self._current
                if current and kind == DONE:
                    self._current = None
            out.append(JobEvent(kind, job, payload, current))

    def join(self, timeout):
        """
        Wait for the worker threads (not the calling one).

        Parameters
        ----------
        timeout : float
            Seconds per thread.

        Returns
        -------
        list of str
            Names of the threads still alive.

        """
        with self._lock:
            threads = list(self._threads)
        for thread in threads:
            if thread is not threading.current_thread():
                thread.join(timeout)
        with self._lock:
            self._threads = [t for t in self._threads if t.is_alive()]
            return [t.name for t in self._threads if t is not threading.current_thread()]
