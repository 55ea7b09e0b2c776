"""Where a batch runs: serially in this process, in local worker processes or on a Dask cluster.

:func:`make_pool` gives a :class:`Pool`; :func:`completed` submits runs to it with a bounded number in
flight and yields each as it finishes; :func:`run_many` runs specs and returns their records in order.
Results do not depend on the pool: every run carries its own seed.

Plug-ins registered at run time (``REGISTRY.register`` in a script) live in the parent process only;
every worker (local process or Dask worker) restores them when it starts, from a snapshot of the
registries named in :data:`REGISTRIES` (``"module:attribute"`` of a :class:`core.plugins.PluginRegistry`).
"""

from __future__ import annotations

import concurrent.futures as cf
import concurrent.futures.process as cf_process
import contextlib
import functools
import multiprocessing
import os
import threading
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass

from weaver_sandbox.core.errors import MAX_CAUSE_CHARS, MAX_QUOTED_CHARS, InputError, one_line
from weaver_sandbox.core.plugins import import_target
from weaver_sandbox.studies.batch.eta import expected_work_s, longest_first
from weaver_sandbox.studies.batch.spec import RunRecord, RunSpec, execute_run
from weaver_sandbox.studies.batch.workers import WorkerPoolExecutor, init_worker

#: The plug-in registries whose run-time registrations every worker restores (add one per line).
REGISTRIES = (
    "weaver_sandbox.core.controllers.registry:REGISTRY",
)
#: Runs in flight on a Dask cluster (the scheduler queues them; finished runs stream back).
DASK_WINDOW = 10_000


def registry_snapshots(registries: Sequence[str] = REGISTRIES) -> dict[str, dict[str, str]]:
    """``{"module:attribute": snapshot}`` of this process's run-time registrations."""
    return {target: import_target(target, what="plug-in registry").snapshot() for target in registries}


def restore_registrations(snapshots: Mapping[str, Mapping[str, str]]) -> None:
    """Register in this process every registration of :func:`registry_snapshots` (a worker's start)."""
    for target, snapshot in snapshots.items():
        import_target(target, what="plug-in registry").restore(snapshot)


class SerialExecutor(cf.Executor):
    """Runs each task when it is submitted, in this process (``--workers 1``)."""

    def submit(self, fn, /, *args, **kwargs):
        future: cf.Future = cf.Future()
        try:
            future.set_result(fn(*args, **kwargs))
        except BaseException as exc:  # noqa: BLE001 -- handed to the caller like a pool would
            if isinstance(exc, KeyboardInterrupt):
                raise
            future.set_exception(exc)
        return future


class PoolError(InputError):
    """A pool that cannot start (one line): the Dask extra is missing or its scheduler unreachable --
    bad input the user fixes (``key`` is ``--scheduler``)."""


class DaskExtraMissing(PoolError):
    """``--scheduler`` without the optional Dask dependency."""


@dataclass
class Pool:
    """An executor, its one-line description, how many runs it keeps in flight, and how to stop it:
    ``close()`` after the work, ``abort()`` after an interruption or error (abandons runs in flight)."""

    executor: cf.Executor
    description: str
    window: int
    close: Callable[[], None]
    abort: Callable[[], None]


def default_workers() -> int:
    """The CPUs this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not on Linux
        return max(1, os.cpu_count() or 1)


def make_pool(workers: int | None = None, scheduler: str | None = None, *,
              registries: Sequence[str] = REGISTRIES) -> Pool:
    """A Dask cluster when ``scheduler`` (an address such as ``tcp://host:8786``) is given, else
    ``workers`` local processes (default: :func:`default_workers`; 1: serially in this process)."""
    snapshots = registry_snapshots(registries)
    if scheduler:
        return _dask_pool(scheduler, snapshots)
    workers = workers or default_workers()
    if workers == 1:
        return Pool(SerialExecutor(), "1 process (serial)", 1, lambda: None, lambda: None)
    # spawn: the parent may hold threads (progress bar) and imported state; workers start clean, deaf
    # to Ctrl-C (the parent's to handle) and die with the parent (workers.py).
    pool = WorkerPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("spawn"),
                              initializer=init_worker, initargs=(os.getpid(), snapshots))
    return Pool(pool, f"{workers} local worker processes", max(4, 2 * workers),
                functools.partial(stop_pool, pool), functools.partial(stop_pool, pool, interrupted=True))


def _dask_pool(scheduler: str, snapshots: Mapping[str, Mapping[str, str]]) -> Pool:
    try:
        from dask.distributed import Client
    except ImportError:
        raise DaskExtraMissing("needs the optional Dask dependency: pip install 'weaver-sandbox[dask]'",
                               key="--scheduler") from None
    try:
        client = Client(scheduler, timeout="20s")
    except OSError as exc:  # unreachable (TimeoutError is an OSError)
        raise PoolError(f"cannot connect: {exc}", key=f"--scheduler {one_line(scheduler, MAX_QUOTED_CHARS)}") from None
    except (ValueError, TypeError) as exc:  # not an address: 'notaurl', 'tcp://host' without a port
        raise PoolError(f"not a scheduler address such as tcp://host:8786 ({one_line(exc, MAX_CAUSE_CHARS)})",
                        key=f"--scheduler {one_line(scheduler, MAX_CAUSE_CHARS)!r}") from None
    # every current and future worker restores the registrations before it runs anything
    client.register_worker_callbacks(functools.partial(restore_registrations, snapshots))
    n = sum(w.get("nthreads", 1) for w in client.scheduler_info().get("workers", {}).values())
    return Pool(client.get_executor(pure=False), f"Dask cluster at {scheduler} ({n} worker threads)", DASK_WINDOW,
                client.close, client.close)


def stop_pool(pool: cf.ProcessPoolExecutor, *, interrupted: bool = False) -> None:
    """Shut a process pool down; after an interruption its workers are terminated (their runs are
    abandoned) instead of waiting for the runs in flight."""
    if not interrupted:
        pool.shutdown(wait=True, cancel_futures=True)
        return
    with _cancelled_future_race_silenced():
        terminate = getattr(pool, "terminate_workers", None)  # Python >= 3.14
        if terminate is not None:
            terminate()
        else:
            for proc in list(getattr(pool, "_processes", {}).values()):
                proc.terminate()
        pool.shutdown(wait=True, cancel_futures=True)  # joins the pool's manager thread


@contextlib.contextmanager
def _cancelled_future_race_silenced() -> Iterator[None]:
    """Drop the one harmless error a pool's manager thread raises when its workers die while some of
    its futures are already cancelled (CPython gh-107219, fixed from 3.12): it marks them broken,
    ``InvalidStateError: CANCELLED``, and Python printed that thread's traceback under the user's
    one-line "terminated" message. Any other thread exception is reported as before."""
    manager = getattr(cf_process, "_ExecutorManagerThread", ())
    previous = threading.excepthook

    def hook(args: threading.ExceptHookArgs) -> None:
        if not (args.exc_type is cf.InvalidStateError and isinstance(args.thread, manager)):
            previous(args)

    threading.excepthook = hook
    try:
        yield
    finally:
        threading.excepthook = previous


@contextlib.contextmanager
def running(pool: Pool) -> Iterator[Pool]:
    """``pool`` closed after the block, aborted if the block raises (Ctrl-C included)."""
    try:
        yield pool
    except BaseException:
        with contextlib.suppress(KeyboardInterrupt):
            pool.abort()
        raise
    pool.close()


def completed(pool: Pool, specs: Sequence[RunSpec], *, run_fn: Callable[[RunSpec], RunRecord] = execute_run,
              limit: int | None = None) -> Iterator[tuple[int, cf.Future]]:
    """Submit ``run_fn(spec)`` for ``specs`` in order, at most ``pool.window`` in flight and at most
    ``limit`` in all; yield ``(index in specs, finished future)`` as each run finishes."""
    pending: dict[cf.Future, int] = {}
    queue = iter(enumerate(specs))
    submitted = 0

    def fill() -> None:
        nonlocal submitted
        while len(pending) < pool.window and (limit is None or submitted < limit):
            item = next(queue, None)
            if item is None:
                return
            pending[pool.executor.submit(run_fn, item[1])] = item[0]
            submitted += 1

    try:
        fill()
        while pending:
            done, _ = cf.wait(pending, return_when=cf.FIRST_COMPLETED)
            for future in done:
                yield pending.pop(future), future
            fill()
    finally:
        for future in pending:
            future.cancel()


def run_many(specs: Sequence[RunSpec], *, workers: int = 1, scheduler: str | None = None,
             on_done: Callable[[RunRecord], None] | None = None,
             run_fn: Callable[[RunSpec], RunRecord] = execute_run,
             work_s: Sequence[float] | None = None) -> list[RunRecord]:
    """Perform ``specs`` on ``workers`` local processes (or the Dask cluster at ``scheduler``), submitted
    longest expected run first (:func:`.eta.longest_first`), and return their records in the order of
    ``specs``; ``work_s``: each spec's expected simulated seconds if the caller has them
    (:func:`.eta.expected_work_s`). ``on_done(record)`` as each run finishes
    (progress bars); the first run that raises stops the batch with its exception."""
    if workers < 1:
        raise ValueError(f"workers must be >= 1, got {workers}")
    records: list[RunRecord | None] = [None] * len(specs)
    work = list(work_s) if work_s is not None else [expected_work_s(s) for s in specs]
    order = longest_first(work)  # long runs first: a shorter batch and an honest ETA
    with running(make_pool(min(workers, max(1, len(specs))), scheduler)) as pool:
        for j, future in completed(pool, [specs[i] for i in order], run_fn=run_fn):
            records[order[j]] = record = future.result()
            if on_done is not None:
                on_done(record)
    done = [r for r in records if r is not None]
    assert len(done) == len(specs)  # completed() yields every spec's future, or the first failure raised
    return done
