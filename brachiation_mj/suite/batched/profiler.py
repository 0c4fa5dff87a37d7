"""MuJoCo's built-in profiler switched off around the batched environment's calls.

The Python bindings install a clock as ``mjcb_time``, which costs a third of a contact-free
RK4 step of this model; :data:`PROFILER_OFF` is a context that clears it and restores it after.
"""

from __future__ import annotations

import ctypes
import threading
from pathlib import Path

import mujoco


class ProfilerOff:
    """A context in which MuJoCo's built-in profiler is off: ``mjcb_time`` NULL, restored after.

    The Python bindings install a clock (``clock_gettime``) as ``mjcb_time``, which MuJoCo
    calls at the start and end of every timed stage -- about 30 calls per RK4 step of this
    model, a third of a contact-free step's time. Nothing here reads ``mjData.timer``; the
    physics does not depend on it. ``mujoco.set_mjcb_time(None)`` keeps the bindings' clock,
    so the pointer is written through ctypes in the loaded ``libmujoco``; where the library is
    not found the context does nothing. While it is entered, ``mjData.timer`` of any MjData
    stepped in the process (another Python thread's too) stops accumulating.
    """

    def __init__(self) -> None:
        self._pointer: ctypes.c_void_p | None = None
        self._saved: int | None = None
        self._depth = 0  # nested or concurrent entries: the outermost saves and restores
        self._lock = threading.Lock()
        here = Path(mujoco.__file__).parent
        for name in (
            "libmujoco.so." + mujoco.__version__,
            "libmujoco.dylib",
            "libmujoco." + mujoco.__version__ + ".dylib",
            "mujoco.dll",
        ):
            if (here / name).exists():
                try:
                    self._pointer = ctypes.c_void_p.in_dll(ctypes.CDLL(str(here / name)), "mjcb_time")
                except (OSError, ValueError):  # pragma: no cover - another build of MuJoCo
                    self._pointer = None
                break

    @property
    def available(self) -> bool:
        """Whether the profiler can be switched off (libmujoco found)."""
        return self._pointer is not None

    def __enter__(self) -> ProfilerOff:
        if self._pointer is not None:
            with self._lock:
                if self._depth == 0:
                    self._saved = self._pointer.value
                    self._pointer.value = None
                self._depth += 1
        return self

    def __exit__(self, *exc) -> None:
        if self._pointer is not None:
            with self._lock:
                self._depth -= 1
                if self._depth == 0:
                    self._pointer.value = self._saved


#: The process's one switch (entries nest; the outermost saves and restores the clock).
PROFILER_OFF = ProfilerOff()

__all__ = ["PROFILER_OFF", "ProfilerOff"]
