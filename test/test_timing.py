"""Real-time pacing (tether_sim_ros.timing, no ROS): which steps are due, and the thread that takes them."""

from __future__ import annotations

import threading
import time

import pytest

from tether_sim_ros.timing import SLOT_ROUNDOFF, RealTimeLoop, RealTimePacer


def test_pacer_counts_due_steps_and_slips_instead_of_bursting():
    pacer = RealTimePacer(dt=0.1, max_catchup=3)
    pacer.start(now=100.0)
    assert pacer.due(now=100.05) == 0
    assert pacer.due(now=100.1) == 1  # step 1 falls due at t0 + dt
    pacer.record(0.001, now=100.1)
    assert pacer.due(now=101.0) == 3  # 9 due, 3 taken at once, the schedule moves by the other 6
    assert pacer.slips == 1 and abs(pacer.slipped_s - 0.6) < 1e-9


def test_pacer_books_start_lateness_on_time_share_and_real_time_factor():
    """Three steps of 0.1 s: on time (1 ms late), late (20 ms: beyond the 5 ms window), on time; the real-time
    factor is simulated over wall time since the start (0.3 s in 0.32 s)."""
    pacer = RealTimePacer(dt=0.1, max_catchup=3)
    pacer.start(now=50.0)
    assert pacer.due(now=50.0999) == 0  # a hair before its slot: not yet
    for slot, late in ((50.1, 0.001), (50.2, 0.020), (50.3, 0.002)):
        assert pacer.due(now=slot + late) == 1
        pacer.record(0.004, now=slot + late + 0.004, started=slot + late)
    summary = pacer.summary()
    assert pacer.on_time == 2 and pacer.early == 0
    assert abs(pacer.start_late_max_s - 0.020) < 1e-9
    assert summary["started_on_time_fraction"] == "0.66667"
    assert abs(pacer.real_time_factor(now=50.32) - 0.3 / 0.32) < 1e-12
    assert summary["steps_started_early"] == "0"


def test_loop_takes_each_step_when_due_and_sleeps_in_between():
    # 20 steps of 10 ms: taken one at a time at their times (never early), from a thread, under the lock
    pacer = RealTimePacer(dt=0.01, max_catchup=3)
    lock = threading.RLock()
    taken: list[float] = []
    done = threading.Event()

    def step() -> bool:
        assert lock._is_owned()  # type: ignore[attr-defined]
        taken.append(time.monotonic())
        if len(taken) == 20:
            done.set()
        return len(taken) < 20

    woken: list[int] = []

    def before() -> None:  # the node takes its inputs here: at every wake-up, under the lock, before the steps
        assert lock._is_owned()  # type: ignore[attr-defined]
        woken.append(len(taken))

    loop = RealTimeLoop(lambda: pacer, lock, lambda: not done.is_set(), step, lambda: None, lambda: True,
                        before=before)
    pacer.start()
    loop.start()
    try:
        assert done.wait(timeout=10.0)
    finally:
        loop.stop()
    assert len(taken) == 20
    for k, when in enumerate(taken, start=1):
        # never before its time, so never a burst ahead of the schedule (a thread that starts late on a
        # loaded machine may catch up on a few steps at once: that is the pacer's max_catchup, not a fault)
        # simulated time never runs ahead of the wall clock (but for the slot time's float round-off)
        assert when >= pacer.t0 + k * pacer.dt - SLOT_ROUNDOFF * pacer.dt
    assert pacer.early == 0
    assert len(woken) >= 10 and woken == sorted(woken)  # woken for the steps, before each batch


@pytest.mark.filterwarnings("ignore::pytest.PytestUnhandledThreadExceptionWarning")  # the bare loop's, wanted
def test_an_exception_in_the_loop_is_a_failure_and_stepping_resumes_after_it_is_cleared():
    """A step that raises: ``failed`` gets the exception (lock held), the thread lives on and, while the owner
    holds the failure (``running()`` False), takes no step; once cleared (a reset) it steps again. Without a
    ``failed`` handler the exception ends the thread, and :meth:`RealTimeLoop.start` starts a new one."""
    pacer = RealTimePacer(dt=0.01, max_catchup=3)
    lock = threading.RLock()
    failures: list[Exception] = []
    taken: list[int] = []
    resumed = threading.Event()

    def step() -> bool:
        taken.append(len(taken))
        if len(taken) == 5:
            raise ZeroDivisionError("injected")
        if failures and len(taken) >= 10:
            resumed.set()
        return True

    def failed(exc: Exception) -> None:
        assert lock._is_owned()  # type: ignore[attr-defined]
        failures.append(exc)

    holding = threading.Event()
    loop = RealTimeLoop(lambda: pacer, lock, lambda: not failures or not holding.is_set(), step, lambda: None,
                        lambda: True, failed=failed)
    holding.set()
    pacer.start()
    loop.start()
    try:
        deadline = time.monotonic() + 10.0
        while not failures and time.monotonic() < deadline:
            time.sleep(0.01)
        assert len(failures) == 1 and isinstance(failures[0], ZeroDivisionError)
        time.sleep(0.1)  # ten steps' time: none is taken while the failure is held
        assert len(taken) == 5 and loop._thread.is_alive()
        holding.clear()  # the owner's reset
        loop.wake()
        assert resumed.wait(timeout=10.0)
    finally:
        loop.stop()

    calls = []
    bare = RealTimeLoop(lambda: pacer, lock, lambda: True, lambda: calls.append(1) or 1 / 0, lambda: None,
                        lambda: True)
    pacer.start()
    bare.start()
    bare._thread.join(timeout=10.0)
    assert not bare._thread.is_alive() and calls == [1]  # no handler: the exception ended the thread
    first = bare._thread
    bare.start()  # a thread runs once: start makes a new one
    bare._thread.join(timeout=10.0)
    assert bare._thread is not first and calls == [1, 1]
