"""Run many independent simulations: on a local process pool, or on a Dask distributed cluster.

The multi-run studies (``table3``, ``turbulence --seeds``, ``figures``, ``sweep``) hand
:func:`run_tasks` a module-level function and a list of picklable task arguments; the results come
back in task order, whatever order the runs finish in, with one progress bar (:func:`task_bar`).
Every task is deterministic (a seeded simulation), so where it runs does not change its result:
the local pool and a Dask cluster give the same numbers, bit for bit.

- **Local** (default): ``jobs`` processes (:class:`concurrent.futures.ProcessPoolExecutor`);
  ``jobs=1`` runs the tasks one after the other in this process.
- **Dask distributed** (``scheduler="tcp://HOST:8786"``): every task is submitted to the cluster
  with ``pure=False`` (two equal tasks are two runs, never merged). A worker that dies mid-run
  takes no task with it: the scheduler re-runs the tasks that were on it elsewhere, up to its
  ``distributed.scheduler.allowed-failures`` (default 3) deaths per task; a task that killed more
  workers than that raises :class:`SchedulerError` rather than leaving a gap. ``retries`` of
  ``Client.submit`` only re-runs tasks that *raise*, which for a deterministic run only repeats the
  same exception, so it is not used: a physics failure (no trim, solver failure, tether through
  the ground) is caught inside the task function and comes back as a row with its error, exactly as
  on the local pool. Workers need ``tether_sim`` importable (the same version as the client).

dask and distributed are an optional extra (``pip install tether_sim[dask]``, pinned in
``requirements-dask.txt``): they are imported only when a scheduler address is given.
"""

from __future__ import annotations

import asyncio
import contextlib
import gc
import io
import os
import sys
import uuid
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from typing import Any, TypeVar

from tqdm import tqdm

__all__ = [
    "DASK_INSTALL_HINT",
    "DaskUnavailableError",
    "FractionBar",
    "SchedulerAddressError",
    "SchedulerError",
    "run_tasks",
    "task_bar",
]

T = TypeVar("T")
R = TypeVar("R")

DASK_INSTALL_HINT = "pip install 'tether_sim[dask]' (or: pip install -r requirements-dask.txt)"


class SchedulerError(RuntimeError):
    """The Dask scheduler cannot be reached, or a task could not be run (its workers died)."""


class DaskUnavailableError(SchedulerError):
    """A scheduler address was given but dask.distributed is not installed."""


class SchedulerAddressError(ValueError):
    """The scheduler address is malformed (no port, unknown scheme)."""


def _bar_enabled() -> bool:
    """Progress bars are drawn on a terminal only (stderr), never into logs or pipes."""
    return sys.stderr.isatty()


def task_bar(total: int, desc: str) -> tqdm:
    """The bar of a multi-run study: runs done of ``total``, runs per second, time left (stderr)."""
    return tqdm(total=total, desc=desc, unit="run", file=sys.stderr, disable=not _bar_enabled(),
                dynamic_ncols=True, smoothing=0.0)


class FractionBar:
    """The bar of one run, fed the fraction done (0..1) as a ``progress`` callback.

    ``span`` is what the whole run is (simulated seconds, by default), so the bar shows the
    simulated seconds done, the rate in simulated seconds per wall-clock second and the time left.
    It closes itself when the fraction reaches 1; :meth:`close` closes it earlier (on an error).
    """

    def __init__(self, desc: str, span: float = 1.0, unit: str = "sim s") -> None:
        self._span = float(span) if span > 0.0 else 1.0
        self._bar = tqdm(
            total=self._span, desc=desc, unit=unit, file=sys.stderr, disable=not _bar_enabled(), dynamic_ncols=True,
            bar_format="{desc}: {percentage:3.0f}%|{bar}| {n:.0f}/{total:.0f} {unit} [{elapsed}<{remaining}, "
                       "{rate_fmt}]",
        )
        self._closed = False

    def __call__(self, fraction: float) -> None:
        if self._closed:
            return
        done = self._span * min(max(float(fraction), 0.0), 1.0)
        if done > self._bar.n:
            self._bar.update(done - self._bar.n)
        if fraction >= 1.0:
            self.close()

    def close(self) -> None:
        if not self._closed:
            self._closed = True
            self._bar.close()


@contextlib.contextmanager
def fraction_bar(desc: str, span: float = 1.0, enabled: bool = True) -> Iterator[FractionBar | None]:
    """A :class:`FractionBar` closed on leaving the block (also on an error); None if not ``enabled``."""
    bar = FractionBar(desc, span) if enabled else None
    try:
        yield bar
    finally:
        if bar is not None:
            bar.close()


def run_tasks(
    fn: Callable[[T], R],
    tasks: Sequence[T],
    *,
    jobs: int | None = None,
    scheduler: str | None = None,
    desc: str = "runs",
    progress: bool = True,
    connect_timeout: float | None = None,
) -> list[R]:
    """``[fn(task) for task in tasks]``, in parallel; results in task order.

    ``fn`` must be a module-level function and the tasks picklable (they travel to other processes,
    or machines). ``jobs``: local processes (default: the number of cores; 1 runs in this process).
    ``scheduler``: the address of a Dask distributed scheduler (``tcp://host:8786``); then ``jobs``
    is not used. ``connect_timeout`` (s): how long to try to reach the scheduler (default: dask's
    ``distributed.comm.timeouts.connect``, 30 s; settable by ``DASK_DISTRIBUTED__COMM__TIMEOUTS__CONNECT``).

    An exception raised by ``fn`` is raised here (the first one met), as its own type; functions
    that must not abort the batch catch their expected failures and return them as data.
    Raises :class:`DaskUnavailableError` (no distributed), :class:`SchedulerError` (scheduler
    unreachable, a task lost with its workers, a local worker process killed),
    :class:`SchedulerAddressError` (a malformed address) and ``ValueError`` (``jobs`` < 1).
    """
    tasks = list(tasks)
    if jobs is not None and jobs < 1:
        raise ValueError(f"jobs = {jobs}: expected at least 1 process")
    with task_bar(len(tasks), desc) if progress else contextlib.nullcontext() as bar:
        def done() -> None:
            if bar is not None:
                bar.update(1)

        if scheduler is not None:
            return _run_distributed(fn, tasks, scheduler, done, connect_timeout)
        return _run_local(fn, tasks, jobs or os.cpu_count() or 1, done)


def _run_local(fn: Callable[[T], R], tasks: list[T], jobs: int, done: Callable[[], None]) -> list[R]:
    results: dict[int, R] = {}
    if jobs == 1 or len(tasks) <= 1:
        for i, task in enumerate(tasks):
            results[i] = fn(task)
            done()
    else:
        try:
            with ProcessPoolExecutor(max_workers=min(jobs, len(tasks))) as pool:
                futures = {pool.submit(fn, task): i for i, task in enumerate(tasks)}
                for future in as_completed(futures):
                    results[futures[future]] = future.result()
                    done()
        except BrokenProcessPool as exc:
            raise SchedulerError(f"a local worker process died ({exc}); nothing was kept of the unfinished runs") \
                from None
    return [results[i] for i in range(len(tasks))]


def _import_distributed() -> Any:
    try:
        import distributed
    except ImportError:
        raise DaskUnavailableError(
            f"--scheduler needs dask.distributed, which is not installed: {DASK_INSTALL_HINT}"
        ) from None
    return distributed


async def _probe(address: str, timeout: float) -> None:
    from distributed.comm import connect

    comm = await connect(address, timeout=timeout)
    await comm.close()


def _connect(distributed: Any, address: str, timeout: float | None) -> Any:
    """A Client of the scheduler at ``address``; one-line errors, no traceback, no stray output."""
    import dask

    if timeout is None:
        timeout = dask.utils.parse_timedelta(dask.config.get("distributed.comm.timeouts.connect"), default="s")
    try:
        # a bare connection first: a Client that fails to connect leaves an object whose finaliser
        # prints a traceback at exit; the probe fails cleanly
        asyncio.run(_probe(address, timeout))
    except ValueError as exc:
        raise SchedulerAddressError(f"--scheduler {address}: not a scheduler address ({exc})") from None
    except (OSError, asyncio.TimeoutError) as exc:
        raise SchedulerError(f"--scheduler {address}: cannot reach the Dask scheduler ({exc})") from None
    try:
        return distributed.Client(address, timeout=timeout, set_as_default=False)
    except (OSError, asyncio.TimeoutError, ValueError) as exc:
        with contextlib.redirect_stderr(io.StringIO()):
            gc.collect()
        raise SchedulerError(f"--scheduler {address}: cannot reach the Dask scheduler ({exc})") from None


def _run_distributed(fn: Callable[[T], R], tasks: list[T], address: str, done: Callable[[], None],
                     timeout: float | None) -> list[R]:
    distributed = _import_distributed()
    client = _connect(distributed, address, timeout)
    results: dict[int, R] = {}
    with client:
        batch = uuid.uuid4().hex[:8]
        name = getattr(fn, "__name__", "task").strip("_")
        futures = [
            client.submit(fn, task, key=f"{name}-{batch}-{i}", pure=False, retries=0) for i, task in enumerate(tasks)
        ]
        index = {future.key: i for i, future in enumerate(futures)}
        try:
            for future in distributed.as_completed(futures, loop=client.loop):
                try:
                    results[index[future.key]] = future.result()
                except distributed.KilledWorker as exc:
                    raise SchedulerError(
                        f"run {index[future.key] + 1} of {len(tasks)} was lost: {exc}"
                    ) from None
                done()
        finally:
            client.cancel([f for f in futures if not f.done()])
    return [results[i] for i in range(len(tasks))]
