"""The execution layer of the studies: work units on dask.distributed.

Every study that runs many independent solves or episodes (the feasibility atlas, the Monte
Carlo of the robustness study) hands its work units to :func:`run`, which runs them

- on a ``LocalCluster`` of one single-threaded worker *process* per core by default
  (``workers=N`` to choose; processes, because CasADi/IPOPT and MuJoCo hold the GIL in places
  and because one crash must not take the others with it), or
- on an existing cluster given by its scheduler address (``tcp://host:8786``), started with
  ``dask scheduler`` and ``dask worker tcp://host:8786 --nworkers N --nthreads 1``.

Every unit runs through :class:`InWorker`, which first sets the worker's heap for compute
(:func:`keep_heap`): dask's nanny starts each worker with ``MALLOC_TRIM_THRESHOLD_=65536``
(``distributed.nanny.pre-spawn-environ``), which also pins glibc's mmap threshold at 128 KiB,
so every large block an IPOPT iteration allocates (MUMPS's factorization workspace) is mapped
and unmapped again and faults its pages in anew.

A LocalCluster starts with :data:`COMPUTE_CONFIG`: dask's monitors (the statistical profiler at
100 Hz, the event-loop tick at 50 Hz, the memory and system monitors) are tuned for many small
tasks watched on the dashboard. With every core computing, each wake-up takes the GIL and the
core from a unit: on a LocalCluster of 2 workers their compute threads got 0.88-0.92 of a core
with the defaults and 0.98-0.99 with this configuration. Workers started by ``dask worker``
read it from their environment (:func:`compute_environ`).

Results come back as they finish (not in submission order), each to ``on_result`` before the
next is awaited, so a caller can store it at once (resumable studies lose no finished unit).
dask is an optional extra (``pip install 'brachiation_mj[sweep]'``); this module imports it
only when called, so the core package imports without it.
"""

from __future__ import annotations

import asyncio
import contextlib
import ctypes
import functools
import logging
import os
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from typing import Any

from brachiation_mj.checks import Progress, check_int, check_positive, report
from brachiation_mj.errors import BrachiationError, ParameterError
from brachiation_mj.planning.overrides import with_overrides


class EngineError(BrachiationError, RuntimeError):
    """The execution engine cannot start, cannot reach its scheduler, or lost its workers."""


#: Seconds to wait for a scheduler before giving up with a clear error.
CONNECT_TIMEOUT_S: float = 10.0

#: dask configuration of a LocalCluster (scheduler, nannies and workers) for long compute units:
#: no statistical profiler (dask samples the compute thread's stack every 10 ms on the worker's
#: event loop), and the event-loop tick, the system monitor and the memory monitor at 1, 5 and
#: 1 s instead of dask's 20 ms, 500 ms and 100 ms, so that the compute threads keep their cores
#: to themselves. The dashboard still works; its profile page stays empty and its system plots
#: update every 5 s.
COMPUTE_CONFIG: dict[str, Any] = {
    "distributed.worker.profile.enabled": False,
    "distributed.admin.tick.interval": "1s",
    "distributed.admin.system-monitor.interval": "5s",
    "distributed.worker.memory.monitor-interval": "1s",
}


#: The level of the ``distributed`` loggers in a LocalCluster's worker processes (set through
#: ``distributed.nanny.pre-spawn-environ``, so before they import dask). dask's
#: ``silence_logs`` quiets only the handlers of the ``distributed`` logger, and something the
#: workers import (absl, logging once) gives the root logger a handler, and each worker's start
#: and stop would come to stderr as ``INFO:distributed.worker:...`` lines. Workers of a
#: cluster of your own log as their ``dask worker`` command sets.
WORKER_LOG_LEVEL: str = "warning"
_PRE_SPAWN = "distributed.nanny.pre-spawn-environ"


def compute_environ() -> dict[str, str]:
    """:data:`COMPUTE_CONFIG` as the environment variables dask reads at start-up (for the
    shell that runs ``dask scheduler`` and ``dask worker``), e.g.
    ``DASK_DISTRIBUTED__WORKER__PROFILE__ENABLED=False``."""
    return {
        "DASK_" + key.upper().replace(".", "__").replace("-", "_"): str(value) for key, value in COMPUTE_CONFIG.items()
    }


#: glibc's mallopt(3) parameters (malloc.h).
_M_TRIM_THRESHOLD, _M_MMAP_THRESHOLD = -1, -3
#: The heap a work unit runs with (bytes): free memory is kept up to HEAP_TRIM_BYTES at the
#: top of the heap, and blocks up to HEAP_MMAP_BYTES come from the heap (glibc's largest mmap
#: threshold on 64-bit, 32 MiB) instead of their own mappings. Dask's worker default (trim
#: 64 KiB, mmap 128 KiB fixed) makes an IPOPT solve page-fault on every large block it frees
#: and allocates again.
HEAP_TRIM_BYTES: int = 256 * 1024 * 1024
HEAP_MMAP_BYTES: int = 32 * 1024 * 1024


@functools.cache
def keep_heap() -> bool:
    """Set this process's glibc heap for compute (:data:`HEAP_TRIM_BYTES`,
    :data:`HEAP_MMAP_BYTES`); True if set, False where there is no glibc (nothing changed).
    Process-wide, so done once a process: what a worker runs after it keeps its freed memory
    for reuse instead of returning it to the system block by block."""
    try:
        mallopt = ctypes.CDLL(None).mallopt  # the process's own C library
    except (OSError, AttributeError, TypeError):  # not glibc (musl, macOS, Windows)
        return False
    mallopt.argtypes, mallopt.restype = (ctypes.c_int, ctypes.c_int), ctypes.c_int
    return bool(mallopt(_M_TRIM_THRESHOLD, HEAP_TRIM_BYTES)) and bool(mallopt(_M_MMAP_THRESHOLD, HEAP_MMAP_BYTES))


class InWorker:
    """``fn`` as a dask task: :func:`keep_heap`, then ``fn(*args)`` (picklable by reference)."""

    def __init__(self, fn: Callable[..., Any]) -> None:
        self.fn = fn

    def __call__(self, *args: Any) -> Any:
        keep_heap()
        return self.fn(*args)


def _require_dask():
    try:
        import distributed  # noqa: F401
    except ImportError as exc:  # pragma: no cover - exercised where the extra is missing
        raise EngineError(
            "this study runs on dask.distributed, which is not installed: pip install 'brachiation_mj[sweep]'"
        ) from exc
    return distributed


@dataclass(frozen=True)
class EngineInfo:
    """Where the work runs: the scheduler's address, its workers, the dashboard (or None)."""

    scheduler: str
    workers: int
    threads_per_worker: tuple[int, ...]
    local: bool
    dashboard_url: str | None

    def to_dict(self) -> dict[str, Any]:
        """Where the work ran, as JSON-ready values."""
        return {
            "scheduler": self.scheduler,
            "workers": self.workers,
            "threads_per_worker": list(self.threads_per_worker),
            "local": self.local,
            "dashboard_url": self.dashboard_url,
        }


def default_workers() -> int:
    """One worker process per core this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


@contextlib.contextmanager
def client(
    scheduler: str | None = None, workers: int | None = None, *, timeout_s: float = CONNECT_TIMEOUT_S
) -> Iterator[tuple[Any, EngineInfo]]:
    """A connected ``distributed.Client`` and what it runs on; closed (and the cluster stopped) on exit.

    ``scheduler`` is an address such as ``tcp://127.0.0.1:8786`` (an existing cluster; then
    ``workers``, if given, is the number of workers required: fewer is an error). Without it a
    ``LocalCluster`` of ``workers`` (default: one per core) single-threaded processes starts,
    configured by :data:`COMPUTE_CONFIG`.
    """
    distributed = _require_dask()
    # dask's own INFO chatter (connections, workers joining) is not the user's business
    logging.getLogger("distributed").setLevel(max(logging.WARNING, logging.getLogger("distributed").level))
    timeout_s = check_positive("timeout_s", timeout_s)
    if workers is not None:
        workers = check_int("workers", workers, low=1)
    if scheduler is not None:
        if not isinstance(scheduler, str) or "://" not in scheduler and ":" not in scheduler:
            raise ParameterError(f"scheduler must be an address such as tcp://host:8786, got {scheduler!r}")
        try:
            cl = distributed.Client(scheduler, timeout=timeout_s, set_as_default=False)
        except (OSError, TimeoutError) as exc:
            raise EngineError(f"cannot reach the dask scheduler at {scheduler} within {timeout_s:g} s: {exc}") from exc
        try:
            if workers is not None:
                try:
                    cl.wait_for_workers(workers, timeout=timeout_s)
                except TimeoutError as exc:
                    have = len(cl.scheduler_info()["workers"])
                    raise EngineError(
                        f"the scheduler at {scheduler} has {have} worker(s); {workers} were asked for "
                        f"(none more joined within {timeout_s:g} s)"
                    ) from exc
            else:
                try:
                    cl.wait_for_workers(1, timeout=timeout_s)
                except TimeoutError as exc:
                    raise EngineError(
                        f"the scheduler at {scheduler} has no workers (none joined within {timeout_s:g} s)"
                    ) from exc
            yield cl, _info(cl, local=False)
        finally:
            cl.close()
        return
    n = default_workers() if workers is None else workers
    import dask

    # read as the servers start; the nannies pass it on, and set the workers' log level before
    # they import dask (their INFO lines reached stderr through a root handler that absl installs)
    with dask.config.set({**COMPUTE_CONFIG, f"{_PRE_SPAWN}.DASK_LOGGING__DISTRIBUTED": WORKER_LOG_LEVEL}):
        cluster = distributed.LocalCluster(
            n_workers=n,
            threads_per_worker=1,
            processes=True,
            dashboard_address=":0",
            silence_logs=logging.ERROR,
        )
    try:
        cl = distributed.Client(cluster, set_as_default=False)
        try:
            yield cl, _info(cl, local=True)
        finally:
            quiet_heartbeats(cl)
            cl.close()
    finally:
        cluster.close()


#: Seconds a LocalCluster's workers wait, their heartbeats stopped, before the cluster closes
#: (:func:`quiet_heartbeats`): many times a heartbeat's round trip on a LocalCluster (the
#: workers' ``latency``, milliseconds).
HEARTBEAT_SETTLE_S: float = 0.1


async def _stop_heartbeat(dask_worker: Any) -> None:
    dask_worker.periodic_callbacks["heartbeat"].stop()
    await asyncio.sleep(HEARTBEAT_SETTLE_S)  # a heartbeat already sent gets its answer


def quiet_heartbeats(cl: Any) -> None:
    """Stop the heartbeats of a LocalCluster's workers before it closes. A worker's close
    closes its connections to the scheduler (``Worker.close``: ``self.rpc.close()``), and a
    heartbeat sent just before then failed with ``ERROR:distributed.worker:Failed to communicate
    with scheduler during heartbeat`` and a traceback on stderr (once in an atlas run, after
    every point was stored). Best effort: a cluster whose workers are gone closes anyway."""
    with contextlib.suppress(Exception):
        cl.run(_stop_heartbeat, on_error="return")


def _info(cl: Any, *, local: bool) -> EngineInfo:
    info = cl.scheduler_info()
    threads = tuple(int(w.get("nthreads", 1)) for w in info["workers"].values())
    try:
        dashboard = cl.dashboard_link if "dashboard" in info.get("services", {}) else None
    except Exception:  # pragma: no cover - dashboards need bokeh; absent is fine
        dashboard = None
    return EngineInfo(
        scheduler=str(cl.scheduler.address),
        workers=len(threads),
        threads_per_worker=threads,
        local=local,
        dashboard_url=dashboard,
    )


def run(
    fn: Callable[..., Any],
    units: Sequence[Any],
    *,
    cl: Any,
    on_result: Callable[[Any, Any], None],
    progress: Progress | None = None,
    weight: Callable[[Any], int] | None = None,
    what: str = "units",
) -> int:
    """Run ``fn(unit)`` for every unit on ``cl`` (as :class:`InWorker`: the worker's heap set
    for compute first); ``on_result(unit, result)`` as each finishes.

    Returns the number of units run. ``weight(unit)`` (default 1) counts a unit's points for
    ``progress(done, total, what)``. A unit that raises stops the run with that error (after
    the units already finished were passed to ``on_result``).
    """
    distributed = _require_dask()
    weight = weight or (lambda _u: 1)
    total = sum(int(weight(u)) for u in units)
    done = 0
    report(progress, 0, total, what)
    futures = {}
    task = InWorker(fn)
    for i, unit in enumerate(units):
        fut = cl.submit(task, unit, pure=False, key=f"unit-{i}-{time.monotonic_ns()}")
        futures[fut] = unit
    try:
        for fut in distributed.as_completed(list(futures), loop=cl.loop):
            unit = futures[fut]
            result = fut.result()
            on_result(unit, result)
            done += int(weight(unit))
            report(progress, done, total, what)
    finally:
        for fut in futures:
            fut.cancel()
    return len(futures)


@dataclass(frozen=True)
class StagedReport:
    """How :func:`run_staged` reports: ``progress(done, total, what)`` after each part, with
    ``weight(result)`` (default 1) counting a part's items out of ``total`` (None: unknown)."""

    progress: Progress | None = None
    weight: Callable[[Any], int] | None = None
    total: int | None = None
    what: str = "units"


def run_staged(
    first: Callable[[Any], Any],
    then: Callable[[Any, Any, Any], Any],
    units: Sequence[Any],
    parts: Sequence[Any],
    options: StagedReport | None = None,
    *,
    cl: Any,
    on_result: Callable[[Any, Any, Any], None],
    **overrides: Any,
) -> int:
    """Run each unit in two stages on ``cl``: ``first(unit)`` once, then ``then(unit, head, part)``
    for each of ``parts``, with ``head`` the first stage's result, each part its own task.
    ``on_result(unit, part, result)`` as each part finishes; ``options`` (a
    :class:`StagedReport`, ``overrides`` its field names) say how progress is reported.

    The parts are submitted when their unit's first stage is done, with ``head`` as data, not as
    a dask dependency (as a dependency, dask would run both parts of a unit on the worker holding its
    ``head``, one after the other, while the other worker idles), and with a higher priority than
    the first stages still waiting, so the parts of started units go before the first stages of
    new ones (a worker that frees up before they are submitted may start a new unit). Returns
    the number of parts run. A task that raises stops the run with that error, as :func:`run`.
    """
    o = with_overrides(StagedReport, options, overrides)
    progress, total, what = o.progress, o.total, o.what
    distributed = _require_dask()
    weight = o.weight or (lambda _r: 1)
    done = 0
    report(progress, 0, total, what)
    head_task, part_task = InWorker(first), InWorker(then)
    stamp = time.monotonic_ns()
    heads = {
        cl.submit(head_task, unit, pure=False, key=f"unit-{i}-first-{stamp}", priority=0): (i, unit)
        for i, unit in enumerate(units)
    }
    futures: dict[Any, tuple[Any, Any]] = {}
    pending = distributed.as_completed(list(heads), loop=cl.loop)
    try:
        for fut in pending:
            if fut in heads:
                i, unit = heads[fut]
                head = fut.result()
                fut.release()
                for part in parts:
                    pf = cl.submit(part_task, unit, head, part, pure=False, key=f"unit-{i}-{part}-{stamp}", priority=1)
                    futures[pf] = (unit, part)
                    pending.add(pf)
                continue
            unit, part = futures[fut]
            result = fut.result()
            on_result(unit, part, result)
            done += int(weight(result))
            report(progress, done, total, what)
    finally:
        for fut in [*heads, *futures]:
            if not fut.done():
                fut.cancel()
    return len(futures)


def run_units(
    fn: Callable[[Any], Any],
    make_units: Callable[[int], tuple[list[Any], int]],
    *,
    workers: int | None,
    scheduler: str | None = None,
    on_result: Callable[[Any, Any], None],
    weight: Callable[[Any], int],
    progress: Progress | None = None,
    what: str = "items",
) -> tuple[dict[str, Any], int]:
    """``fn`` over the units ``make_units(n_workers)`` returns (with its chunk size):
    ``workers=0`` serially in this process (progress after each unit), else on :func:`client`
    (a LocalCluster of ``workers``, or ``scheduler``) through :func:`run`. ``on_result(unit,
    result)`` per unit. Returns (where it ran: engine info with ``serial``, the chunk size)."""
    if workers == 0 and scheduler is not None:
        raise ParameterError("workers=0 (serial) cannot be combined with a scheduler")
    if workers == 0:
        units, size = make_units(1)
        total, done = sum(weight(u) for u in units), 0
        report(progress, 0, total, what)
        for u in units:
            on_result(u, fn(u))
            done += weight(u)
            report(progress, done, total, what)
        return {"scheduler": None, "workers": 0, "local": True, "serial": True}, size
    if workers is not None:
        workers = check_int("workers", workers, low=1)
    with client(scheduler, workers) as (cl, info):
        units, size = make_units(info.workers)
        run(fn, units, cl=cl, on_result=on_result, progress=progress, weight=weight, what=what)
        return info.to_dict() | {"serial": False}, size
