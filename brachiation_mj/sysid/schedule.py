"""A voltage schedule: the commands (V) to motors U2 and U3 at the control steps, and its file.

The schedule starts at rest (0 V at its first sample: the robot hangs still before it) and is
sampled at the model's timestep. File (``.csv``): a first line ``# brachiation_mj.schedule
version 1``, ``# key: value`` metadata lines, a header ``time,v2,v3``, one row per step;
``.npz``: arrays ``time``, ``v2``, ``v3`` and ``format``/``version``.
"""

from __future__ import annotations

import dataclasses
import io
from pathlib import Path

import numpy as np

from brachiation_mj.atomic import atomic_path
from brachiation_mj.errors import ParameterError

SCHEDULE_FORMAT: str = "brachiation_mj.schedule"
SCHEDULE_VERSION: int = 1


@dataclasses.dataclass(frozen=True)
class Schedule:
    """``time`` (n,) s at a fixed step from 0, ``voltage`` (n, 2) V in the order (U2, U3)."""

    time: np.ndarray
    voltage: np.ndarray
    meta: dict[str, str] = dataclasses.field(default_factory=dict)

    def __post_init__(self) -> None:
        t = np.asarray(self.time, dtype=float)
        v = np.asarray(self.voltage, dtype=float)
        if t.ndim != 1 or t.size < 2 or v.shape != (t.size, 2):
            raise ParameterError(f"a schedule needs times (n,) and voltages (n, 2), n >= 2; got {t.shape}, {v.shape}")
        if not (np.all(np.isfinite(t)) and np.all(np.isfinite(v))):
            raise ParameterError("a schedule's times and voltages must be finite")
        dt = np.diff(t)
        if t[0] != 0.0 or np.any(dt <= 0) or np.ptp(dt) > 1e-9 * max(1.0, float(t[-1])):
            raise ParameterError(
                f"a schedule's times must start at 0 and step evenly, got t0={t[0]!r}, "
                f"steps {dt.min()!r}..{dt.max()!r} s"
            )
        object.__setattr__(self, "time", t)
        object.__setattr__(self, "voltage", v)

    @property
    def dt(self) -> float:
        """The time step between samples (s)."""
        return float(self.time[1] - self.time[0])

    @property
    def duration(self) -> float:
        """The time of the last sample (s)."""
        return float(self.time[-1])

    def check_envelope(self, supply: float) -> None:
        """ParameterError naming the motor, the value and its time if a command exceeds the
        supply ``supply`` (V), or if the schedule does not start at 0 V."""
        for j, label in enumerate(("v2", "v3")):
            worst = int(np.argmax(np.abs(self.voltage[:, j])))
            if abs(self.voltage[worst, j]) > supply * (1.0 + 1e-12):
                raise ParameterError(
                    f"the schedule's {label} = {self.voltage[worst, j]:.6g} V at t = "
                    f"{self.time[worst]:.4f} s is beyond the motor's supply of +-{supply:g} V"
                )
        if np.any(self.voltage[0] != 0.0):
            raise ParameterError(f"a schedule must start at 0 V (the robot hanging still), got {self.voltage[0]}")


def write_schedule(schedule: Schedule, path: str | Path) -> Path:
    """Write ``schedule`` (``.csv`` or ``.npz``, atomically)."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in (".csv", ".npz"):
        raise ParameterError(f"schedule file {str(path)!r} must end in .csv or .npz")
    with atomic_path(path) as tmp:
        if suffix == ".npz":
            with open(tmp, "wb") as handle:  # a handle: savez would append .npz to the temporary name
                np.savez(
                    handle,
                    format=np.array(SCHEDULE_FORMAT),
                    version=np.array(SCHEDULE_VERSION),
                    time=schedule.time,
                    v2=schedule.voltage[:, 0],
                    v3=schedule.voltage[:, 1],
                    meta=np.array([f"{k}: {v}" for k, v in schedule.meta.items()], dtype=str),
                )
        else:
            buf = io.StringIO()
            buf.write(f"# {SCHEDULE_FORMAT} version {SCHEDULE_VERSION}\n")
            for k, v in schedule.meta.items():
                buf.write(f"# {k}: {v}\n")
            np.savetxt(
                buf,
                np.column_stack([schedule.time, schedule.voltage]),
                delimiter=",",
                header="time,v2,v3",
                comments="",
                fmt="%.17g",
            )
            tmp.write_text(buf.getvalue())
    return path


def read_schedule(path: str | Path) -> Schedule:
    """Read a schedule file; ParameterError naming the file and what is wrong."""
    path = Path(path)
    if not path.is_file():
        raise ParameterError(f"schedule file not found: {path}")
    try:
        if path.suffix.lower() == ".npz":
            with np.load(path, allow_pickle=False) as z:
                if str(z.get("format", "")) != SCHEDULE_FORMAT or int(z.get("version", -1)) != SCHEDULE_VERSION:
                    raise ParameterError(f"{path}: not a {SCHEDULE_FORMAT} version {SCHEDULE_VERSION} file")
                meta = dict(str(s).partition(": ")[::2] for s in z["meta"].tolist()) if "meta" in z else {}
                return Schedule(np.array(z["time"]), np.column_stack([z["v2"], z["v3"]]), meta)
        lines = path.read_text().splitlines()
        if not lines or lines[0].strip() != f"# {SCHEDULE_FORMAT} version {SCHEDULE_VERSION}":
            raise ParameterError(f"{path}: first line must be '# {SCHEDULE_FORMAT} version {SCHEDULE_VERSION}'")
        meta, i = {}, 1
        while i < len(lines) and lines[i].startswith("#"):
            k, _, v = lines[i].lstrip("#").partition(":")
            meta[k.strip()] = v.strip()
            i += 1
        if i >= len(lines) or [c.strip() for c in lines[i].split(",")] != ["time", "v2", "v3"]:
            raise ParameterError(f"{path}: the header must be 'time,v2,v3'")
        table = np.loadtxt(lines[i + 1 :], delimiter=",", ndmin=2)
        return Schedule(table[:, 0], table[:, 1:3], meta)
    except (KeyError, ValueError) as exc:
        if isinstance(exc, ParameterError):
            raise
        raise ParameterError(f"{path}: malformed schedule ({exc})") from exc


__all__ = ["SCHEDULE_FORMAT", "SCHEDULE_VERSION", "Schedule", "read_schedule", "write_schedule"]
