"""The subprocesses a test starts (a dask scheduler and its workers): stopped when it ends."""

from __future__ import annotations

import contextlib
import subprocess
from collections.abc import Iterator

#: Seconds a terminated process has to exit before it is killed.
STOP_TIMEOUT_S: float = 10.0


@contextlib.contextmanager
def stopped_at_exit() -> Iterator[list[subprocess.Popen]]:
    """A list to put the started processes in; on leaving, each is terminated (the last started
    first), waited for and killed if it has not exited within :data:`STOP_TIMEOUT_S`."""
    procs: list[subprocess.Popen] = []
    try:
        yield procs
    finally:
        for p in reversed(procs):
            p.terminate()
        for p in procs:
            try:
                p.wait(timeout=STOP_TIMEOUT_S)
            except subprocess.TimeoutExpired:
                p.kill()
