"""The execution layer on real dask.distributed clusters (a LocalCluster, and a scheduler and
workers started as separate processes, as a user with a cluster would)."""

from __future__ import annotations

import math
import os
import shutil
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytest.importorskip("distributed", reason="dask.distributed is the optional [sweep] extra")

from brachiation_mj.checks import tqdm_progress  # noqa: E402
from brachiation_mj.errors import ParameterError  # noqa: E402
from brachiation_mj.studies import engine  # noqa: E402
from tests.subprocesses import stopped_at_exit  # noqa: E402


def _square_pid(x):
    import os as _os

    return x * x, _os.getpid()


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_local_cluster_runs_every_unit_on_separate_processes():
    got, seen = {}, []
    with engine.client(workers=2) as (cl, info):
        assert info.local and info.workers == 2 and info.threads_per_worker == (1, 1)
        n = engine.run(
            _square_pid,
            list(range(12)),
            cl=cl,
            on_result=lambda u, r: got.__setitem__(u, r),
            progress=lambda d, t, w: seen.append((d, t, w)),
            what="points",
        )
    assert n == 12 and {u: r[0] for u, r in got.items()} == {u: u * u for u in range(12)}
    assert all(pid != os.getpid() for _, pid in got.values())  # worker processes, not this one
    assert seen[0] == (0, 12, "points") and seen[-1] == (12, 12, "points")
    assert [d for d, _, _ in seen] == sorted(d for d, _, _ in seen)


def _monitors(dask_worker=None, dask_scheduler=None):
    """(whether the statistical profiler runs, the event-loop tick's period in ms) of a worker
    or the scheduler (``Client.run`` / ``run_on_scheduler`` pass the server)."""
    server = dask_worker if dask_worker is not None else dask_scheduler
    pcs = server.periodic_callbacks
    return "profile" in pcs, pcs["tick"].callback_time


def test_local_cluster_workers_run_without_dask_s_fast_monitors():
    """engine.COMPUTE_CONFIG reaches the scheduler and the worker processes: no 100 Hz stack
    sampling of the compute thread, the tick at 1 s (dask's defaults: profiler on, 20 ms)."""
    with engine.client(workers=2) as (cl, _):
        per_worker = cl.run(_monitors)
        on_scheduler = cl.run_on_scheduler(_monitors)
    assert len(per_worker) == 2 and set(per_worker.values()) == {(False, 1000.0)}
    assert on_scheduler == (False, 1000.0)


def _heartbeat_running(dask_worker=None):
    return dask_worker.periodic_callbacks["heartbeat"].is_running()


def test_local_cluster_workers_stop_their_heartbeats_before_it_closes(capfd, monkeypatch):
    """Leaving engine.client, a LocalCluster's workers stop sending heartbeats before the cluster
    closes (engine.quiet_heartbeats): a heartbeat in flight as a worker closed its connections
    logged dask's "Failed to communicate with scheduler during heartbeat" and a traceback.
    Inside: running on both workers; at the close, after the quieting: stopped on both; and the
    close leaves stderr without a line of dask's."""
    quiet = engine.quiet_heartbeats
    at_close = []

    def quiet_and_look(cl):
        quiet(cl)
        at_close.append(cl.run(_heartbeat_running))

    monkeypatch.setattr(engine, "quiet_heartbeats", quiet_and_look)
    with engine.client(workers=2) as (cl, _):
        inside = cl.run(_heartbeat_running)
    assert list(inside.values()) == [True, True]
    assert len(at_close) == 1 and list(at_close[0].values()) == [False, False]
    assert "distributed" not in capfd.readouterr().err


def _distributed_log_level(_unit):
    import logging

    return logging.getLogger("distributed.worker").getEffectiveLevel()


def test_local_cluster_workers_log_warnings_only(capfd):
    """A LocalCluster's workers keep dask's INFO lines (start, stop) off stderr, whatever
    handler the root logger has in them."""
    import logging

    got = []
    with engine.client(workers=1) as (cl, _):
        engine.run(_distributed_log_level, [0], cl=cl, on_result=lambda u, r: got.append(r))
    assert got == [logging.WARNING]
    assert "INFO:distributed" not in capfd.readouterr().err


def test_compute_environ_spells_the_config_as_dask_reads_it():
    import dask

    env = engine.compute_environ()
    assert env["DASK_DISTRIBUTED__WORKER__PROFILE__ENABLED"] == "False"
    assert env["DASK_DISTRIBUTED__ADMIN__SYSTEM_MONITOR__INTERVAL"] == "5s"
    assert len(env) == len(engine.COMPUTE_CONFIG)
    # dask's own reader turns the variables back into the same configuration
    collected = dask.config.collect_env(env)
    for key, value in engine.COMPUTE_CONFIG.items():
        node = collected
        for part in key.split("."):
            node = node[part.replace("-", "_")] if part.replace("-", "_") in node else node[part]
        assert node == value, key


def _page_faults_of_large_blocks(_unit, blocks: int = 200, size: int = 4 << 20) -> int:
    """Minor page faults of ``blocks`` malloc/touch/free cycles of ``size`` bytes in this process
    (each fresh mapping faults its size / 4 KiB pages in: 1,024 for 4 MiB)."""
    import ctypes
    import ctypes.util
    import resource

    libc = ctypes.CDLL(ctypes.util.find_library("c"))
    libc.malloc.restype, libc.malloc.argtypes = ctypes.c_void_p, (ctypes.c_size_t,)
    libc.free.argtypes = (ctypes.c_void_p,)
    before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
    for _ in range(blocks):
        p = libc.malloc(size)
        ctypes.memset(p, 1, size)
        libc.free(p)
    return resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="glibc's mallopt: Linux only")
def test_units_run_with_the_heap_kept_for_compute():
    """dask's nanny starts workers with MALLOC_TRIM_THRESHOLD_=65536, which maps every block
    over 128 KiB anew (an IPOPT iteration's factorization workspace among them): a unit run by
    engine.run keeps its freed blocks on the heap instead."""
    import dask

    got = []
    with engine.client(workers=1) as (cl, _):
        raw = cl.submit(_page_faults_of_large_blocks, 0, pure=False).result()  # before any unit
        engine.run(_page_faults_of_large_blocks, [0], cl=cl, on_result=lambda u, r: got.append(r))
    # 200 blocks of 1,024 pages: mapped anew each time that is 204,800 faults; kept, one block's
    assert got[0] < 5_000, got
    if str(dask.config.get("distributed.nanny.pre-spawn-environ", {}).get("MALLOC_TRIM_THRESHOLD_")) == "65536":
        assert raw > 150_000, raw  # dask's own setting, which keep_heap undoes
    assert engine.keep_heap() is True  # glibc here


def _tens(unit):
    return unit * 10


def _part_after_a_while(unit, head, part):
    """A part that lasts 0.5 s (so the two parts of a unit overlap if they can), or raises."""
    import os as _os
    import time as _time

    if unit < 0:
        raise ValueError(f"unit {unit} cannot be solved")
    _time.sleep(0.5)
    return unit, head, part, _os.getpid()


def test_staged_units_run_their_parts_side_by_side_on_two_workers():
    """The parts of one unit get the first stage's result and run on both workers (as a dask
    dependency of that result, both ran on its worker one after the other); every part gets its
    own unit's first stage; a part that raises stops the run with its error."""
    got, seen = [], []
    with engine.client(workers=2) as (cl, _):
        n = engine.run_staged(
            _tens, _part_after_a_while, [1], ("up", "down"), cl=cl, on_result=lambda u, p, r: got.append(r)
        )
        assert n == 2 and sorted(r[:3] for r in got) == [(1, 10, "down"), (1, 10, "up")]
        assert len({r[3] for r in got}) == 2 and os.getpid() not in {r[3] for r in got}
        got.clear()
        engine.run_staged(
            _tens,
            _part_after_a_while,
            [1, 2, 3],
            ("up", "down"),
            cl=cl,
            on_result=lambda u, p, r: got.append(r),
            weight=lambda r: 4,
            total=24,
            progress=lambda d, t, w: seen.append((d, t)),
        )
        assert sorted(r[:3] for r in got) == [(u, 10 * u, p) for u in (1, 2, 3) for p in ("down", "up")]
        assert seen[0] == (0, 24) and seen[-1] == (24, 24)
        with pytest.raises(ValueError, match="unit -1 cannot be solved"):
            engine.run_staged(_tens, _part_after_a_while, [-1], ("up",), cl=cl, on_result=lambda u, p, r: None)


def test_weighted_progress_and_a_failing_unit_keeps_the_finished_ones():
    class Bar:
        total, n = None, 0

        def update(self, k):
            self.n += k

        def set_postfix_str(self, s, refresh):
            pass

        def refresh(self):  # tqdm's: draws a new stage at a count already shown
            pass

    bar, got = Bar(), []
    with engine.client(workers=1) as (cl, _):
        engine.run(
            math.sqrt,
            [4.0, 9.0],
            cl=cl,
            on_result=lambda u, r: got.append(r),
            progress=tqdm_progress(bar),
            weight=lambda u: 5,
        )
        assert (bar.n, bar.total) == (10, 10) and sorted(got) == [2.0, 3.0]
        with pytest.raises(ValueError, match="math domain error"):
            engine.run(math.sqrt, [-1.0], cl=cl, on_result=lambda u, r: None)


def test_unreachable_scheduler_is_a_clear_error_within_ten_seconds():
    port = _free_port()  # nobody listens there
    t0 = time.monotonic()
    with pytest.raises(engine.EngineError, match=rf"cannot reach the dask scheduler at tcp://127.0.0.1:{port}"):
        with engine.client(f"tcp://127.0.0.1:{port}", timeout_s=3):
            pass
    assert time.monotonic() - t0 < 10.0


def test_bad_arguments_name_the_value():
    with pytest.raises(ParameterError, match="workers must be >= 1, got 0"):
        with engine.client(workers=0):
            pass
    with pytest.raises(ParameterError, match="scheduler must be an address"):
        with engine.client("nowhere"):
            pass


@pytest.mark.slow
def test_scheduler_and_workers_as_separate_processes():
    dask_cli = shutil.which("dask", path=os.path.dirname(sys.executable))
    if dask_cli is None:
        pytest.skip("the dask command line is not installed beside this Python")
    port = _free_port()
    addr = f"tcp://127.0.0.1:{port}"
    env = dict(os.environ)
    # the workers must import what the client sends (here this test module's function), as on
    # any dask cluster: the same environment on every machine
    here = str(Path(__file__).resolve().parents[2])  # the repository root: tests.studies.test_engine
    env["PYTHONPATH"] = os.pathsep.join(p for p in (here, env.get("PYTHONPATH", "")) if p)
    env.update(engine.compute_environ())  # as the README starts them: dask's fast monitors off
    with stopped_at_exit() as procs:
        procs.append(
            subprocess.Popen(
                [dask_cli, "scheduler", "--host", "127.0.0.1", "--port", str(port), "--no-dashboard"],
                stdout=subprocess.DEVNULL,
                stderr=subprocess.DEVNULL,
                env=env,
            )
        )
        time.sleep(1.0)
        procs.append(
            subprocess.Popen(
                [dask_cli, "worker", addr, "--nworkers", "2", "--nthreads", "1", "--no-dashboard"],
                stdout=subprocess.DEVNULL,
                stderr=subprocess.DEVNULL,
                env=env,
            )
        )
        got = {}
        with engine.client(addr, workers=2, timeout_s=30) as (cl, info):
            assert not info.local and info.workers == 2 and info.scheduler == addr
            engine.run(_square_pid, list(range(6)), cl=cl, on_result=lambda u, r: got.__setitem__(u, r))
            assert set(cl.run(_monitors).values()) == {(False, 1000.0)}
            assert cl.run_on_scheduler(_monitors) == (False, 1000.0)
        assert {u: r[0] for u, r in got.items()} == {u: u * u for u in range(6)}
        assert len({pid for _, pid in got.values()} - {os.getpid()}) >= 1
        # asking for more workers than the cluster has is a clear error, not a hang
        with pytest.raises(engine.EngineError, match=r"has 2 worker\(s\); 3 were asked for"):
            with engine.client(addr, workers=3, timeout_s=2):
                pass
