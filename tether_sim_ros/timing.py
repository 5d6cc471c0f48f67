"""Real-time pacing of a fixed-step simulation, with the overrun bookkeeping it reports.

Step ``k`` (to simulated time ``k dt``) is due when the wall clock reaches ``t0 + k dt`` (its *slot*),
and is never taken before: simulated time never runs ahead of the wall clock. Its *start lateness*
is how late after its slot it began, its *latency* how much later its outputs were ready. A step whose
latency exceeds one ``dt`` is an *overrun* (a deadline missed by a whole step). When the simulation
falls more than ``max_catchup`` steps behind, the schedule itself is moved (a *slip*): the simulator
never bursts through a backlog, so its outputs stay close to the wall clock. The *real-time factor*
is the simulated time advanced over the wall time elapsed since :meth:`RealTimePacer.start`
(1 when every step is on time; below 1 after slips). No ROS import.
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass

__all__ = ["ON_TIME_S", "SLOT_ROUNDOFF", "RealTimeLoop", "RealTimePacer"]

SLOT_ROUNDOFF = 1.0e-9
"""Fraction of a step by which ``now - t0`` may fall short of a slot and still reach it: the round-off of
``t0 + k dt`` in floating point (``(100.1 - 100.0) / 0.1`` is 0.99999999999994)."""

ON_TIME_S = 0.005
"""A step that starts within this (s) of its slot is on time (the share of such steps is reported)."""


@dataclass
class RealTimePacer:
    """Which steps are due now, and the latency statistics of the steps taken."""

    dt: float
    max_catchup: int = 3
    t0: float | None = None  # monotonic time (s) of step 0
    steps: int = 0  # steps taken since t0
    overruns: int = 0
    slips: int = 0
    slipped_s: float = 0.0
    latency_max_s: float = 0.0
    latency_sum_s: float = 0.0
    compute_max_s: float = 0.0
    compute_sum_s: float = 0.0
    on_time: int = 0  # steps that started within ON_TIME_S of their slot
    start_late_max_s: float = 0.0
    early: int = 0  # steps started before their slot: none, by construction (checked, reported)
    started_at: float | None = None  # monotonic time (s) of start(), for the real-time factor
    last_record_s: float | None = None  # monotonic time (s) the last step ended

    def start(self, now: float | None = None) -> None:
        """Step 0 is now."""
        self.t0 = time.monotonic() if now is None else now
        self.started_at = self.t0
        self.steps = 0

    def due(self, now: float | None = None) -> int:
        """How many steps to take now (0 .. max_catchup); moves the schedule if further behind."""
        if self.t0 is None:
            return 0
        now = time.monotonic() if now is None else now
        # only the steps whose slot has come: simulated time never runs ahead of the wall clock (by more than the
        # round-off of the slot's time, a billionth of a step)
        wanted = math.floor((now - self.t0) / self.dt + SLOT_ROUNDOFF) - self.steps
        if wanted > self.max_catchup:
            skipped = wanted - self.max_catchup
            self.t0 += skipped * self.dt
            self.slips += 1
            self.slipped_s += skipped * self.dt
            wanted = self.max_catchup
        return max(0, wanted)

    def record(self, compute_s: float, now: float | None = None, started: float | None = None) -> float:
        """Book one step just finished (it took ``compute_s``, and began at ``started``, monotonic s: default
        ``now - compute_s``); returns its latency (s)."""
        now = time.monotonic() if now is None else now
        started = now - compute_s if started is None else started
        self.steps += 1
        slot = (self.t0 or now) + self.steps * self.dt
        lateness = started - slot
        if lateness < -SLOT_ROUNDOFF * self.dt:
            self.early += 1
        if lateness <= ON_TIME_S:
            self.on_time += 1
        self.start_late_max_s = max(self.start_late_max_s, lateness)
        self.last_record_s = now
        latency = max(0.0, now - slot)
        self.latency_max_s = max(self.latency_max_s, latency)
        self.latency_sum_s += latency
        self.compute_max_s = max(self.compute_max_s, compute_s)
        self.compute_sum_s += compute_s
        if latency > self.dt:
            self.overruns += 1
        return latency

    def real_time_factor(self, now: float | None = None) -> float:
        """Simulated time advanced over wall time elapsed since :meth:`start` (0 before the first step)."""
        now = time.monotonic() if now is None else now
        if self.started_at is None or now <= self.started_at:
            return 0.0
        return self.steps * self.dt / (now - self.started_at)

    def summary(self) -> dict[str, str]:
        """The figures for /diagnostics (strings)."""
        n = max(1, self.steps)
        return {
            "steps": str(self.steps),
            "real_time_factor": f"{self.real_time_factor():.4f}",
            "steps_started_on_time": str(self.on_time),
            "started_on_time_fraction": f"{self.on_time / n:.5f}",
            "on_time_window_ms": f"{1e3 * ON_TIME_S:g}",
            "start_late_max_ms": f"{1e3 * self.start_late_max_s:.2f}",
            "steps_started_early": str(self.early),
            "overruns": str(self.overruns),
            "overrun_fraction": f"{self.overruns / n:.4f}",
            "latency_mean_ms": f"{1e3 * self.latency_sum_s / n:.2f}",
            "latency_max_ms": f"{1e3 * self.latency_max_s:.2f}",
            "step_compute_mean_ms": f"{1e3 * self.compute_sum_s / n:.2f}",
            "step_compute_max_ms": f"{1e3 * self.compute_max_s:.2f}",
            "slips": str(self.slips),
            "slipped_s": f"{self.slipped_s:.2f}",
        }


class RealTimeLoop:
    """A thread that takes the steps of a :class:`RealTimePacer` as they fall due, sleeping in between.

    ``take_step()`` takes one step and returns False to stop taking the steps due now; ``running()``
    says whether to step at all (started, not failed or finished); ``before()`` (optional) runs at
    every wake-up, stepping or not (the node takes its inputs there); ``after()`` runs after each
    batch. All run with ``lock`` held, the lock the owner's other callbacks hold too.

    The thread cannot die of an exception: one raised by any of them goes to ``failed(exc)`` (with
    the lock held; by default it is re-raised, ending the thread), and the thread carries on, so a
    ``running()`` that turns False on the failure holds the simulator until its owner resets it. The thread wakes
    at the next step's time (or when :meth:`wake` is called), never on a fixed poll, so a node's
    executor is woken only by what arrives (at 50 Hz its wake-ups alone would cost several per cent
    of a core).
    """

    def __init__(self, pacer: Callable[[], RealTimePacer], lock: threading.RLock, running: Callable[[], bool],
                 take_step: Callable[[], bool], after: Callable[[], object], alive: Callable[[], bool],
                 before: Callable[[], object] | None = None,
                 failed: Callable[[Exception], object] | None = None) -> None:
        self._pacer, self._lock, self._running, self._take_step = pacer, lock, running, take_step
        self._after, self._alive, self._before, self._failed = after, alive, before, failed
        self._halt = threading.Event()
        # the wake-up signal, a plain lock used as a binary semaphore: held = not signalled. Waiting on it
        # with a timeout (one futex wait) costs less CPU per wake-up than threading.Event.wait, whose
        # Condition allocates and juggles a lock each time (measured: 94 against 122 us per 20 ms wait here,
        # and the thread waits once a step)
        self._signal = threading.Lock()
        self._signal.acquire()
        self._thread = self._new_thread()

    def _new_thread(self) -> threading.Thread:
        return threading.Thread(target=self._run, name="real-time steps", daemon=True)

    def start(self) -> None:
        """Start the thread (again, if it has ended); it steps whenever ``running()``."""
        if not self._thread.is_alive():
            if self._thread.ident is not None:  # ended: a thread runs once
                self._thread = self._new_thread()
            self._halt.clear()
            self._thread.start()
        self.wake()

    def wake(self) -> None:
        """Look at the schedule now (after a start or a reset)."""
        try:
            self._signal.release()
        except RuntimeError:  # already signalled: one wake-up is pending, which is all a wake asks for
            pass

    def stop(self, timeout: float = 2.0) -> None:
        """End the thread and wait for it."""
        self._halt.set()
        self.wake()
        if self._thread.is_alive():
            self._thread.join(timeout=timeout)

    def _run(self) -> None:
        while not self._halt.is_set() and self._alive():
            with self._lock:
                try:
                    pause = self._wake_up()
                except Exception as exc:  # any fault: the owner's failure (class docstring), not a dead thread
                    if self._failed is None:
                        raise
                    self._failed(exc)
                    pause = 0.5
            # returns at the timeout (the lock stays held: not signalled) or at a wake-up (taking the lock back)
            self._signal.acquire(timeout=min(max(pause, 0.0), 0.5))

    def _wake_up(self) -> float:
        """One wake-up (lock held): the inputs, the steps due, the after-batch call; the time (s) to the next step."""
        if self._before is not None:
            self._before()
        if not self._running():
            return 0.5
        pacer = self._pacer()
        for _ in range(pacer.due()):
            started = time.monotonic()
            if not self._take_step():
                break
            finished = time.monotonic()
            pacer.record(finished - started, finished, started)
        self._after()
        return (pacer.t0 or 0.0) + (pacer.steps + 1) * pacer.dt - time.monotonic()
