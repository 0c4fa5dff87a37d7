"""The robot log: what a real (or simulated) robot records for identification, format version 1.

A log is a table sampled at increasing times. Columns (SI units, radians):

==========  =====  ==========================================================  ========
column      unit   meaning                                                     required
==========  =====  ==========================================================  ========
``time``    s      sample time, strictly increasing                            yes
``theta1``  rad    link 1's angle at the hook (paper eq. 2-1), if measured     no
``theta2``  rad    link 2 relative to link 3 (the encoder of shoulder2)        yes
``theta3``  rad    link 3 relative to link 1 (the encoder of shoulder1)        yes
``v2``      V      voltage commanded to motor U2 (shoulder2) at ``time``       yes
``v3``      V      voltage commanded to motor U3 (shoulder1) at ``time``       yes
``i2``      A      armature current of motor U2 at ``time``                    no (both or none)
``i3``      A      armature current of motor U3 at ``time``                    no (both or none)
==========  =====  ==========================================================  ========

The angles are the encoders' readings at ``time``; the voltages are the commands sent at
``time`` (the sensing delay between a command and the motor is identified, not logged). The
log starts with the robot hanging still from one bar: its first sample is the initial state
(velocities zero; theta1 = 0 when the hook is not measured).

Files:

- **CSV** (``.csv``): a first line ``# brachiation_mj.log version 1``, further ``# key: value``
  lines of metadata (free text), a header row naming the columns, then one row per sample.
- **NumPy** (``.npz``): one 1-D array per column, plus ``format`` (the string
  ``brachiation_mj.log``) and ``version`` (the integer 1).

:func:`read_log` validates and refuses with :class:`LogError` naming the column and value: a
missing or unknown column, a non-finite entry, a time that does not increase, angles outside
one turn (degrees where radians belong: an angle of more than 2 pi rad is taken for degrees;
a log whose angles all stay under 6.3 degrees cannot be told apart and is read as radians).
"""

from __future__ import annotations

import dataclasses
import io
import math
from pathlib import Path

import numpy as np

from brachiation_mj.atomic import atomic_path
from brachiation_mj.errors import BrachiationError

#: Name and version written into every log.
LOG_FORMAT: str = "brachiation_mj.log"
LOG_VERSION: int = 1
#: Columns a log must have, and those it may have.
REQUIRED_COLUMNS: tuple[str, ...] = ("time", "theta2", "theta3", "v2", "v3")
OPTIONAL_COLUMNS: tuple[str, ...] = ("theta1", "i2", "i3")
#: All columns in the order they are written.
COLUMNS: tuple[str, ...] = ("time", "theta1", "theta2", "theta3", "v2", "v3", "i2", "i3")
#: Largest angle (rad) a log may hold: one turn; beyond it the angles are taken for degrees.
MAX_ANGLE: float = 2.0 * math.pi


class LogError(BrachiationError, ValueError):
    """A log file or table is malformed (names the file, the column and the value)."""


@dataclasses.dataclass(frozen=True)
class Log:
    """One validated log (see the module docstring): arrays of one length n.

    ``theta1`` is None when the hook's angle is not measured; ``current`` is None when the
    currents are not. ``voltage`` and ``current`` are (n, 2) in the actuators' order (U2, U3).
    ``meta`` holds free-text metadata (``source``, ``scenario``, ...).
    """

    time: np.ndarray
    theta1: np.ndarray | None
    theta2: np.ndarray
    theta3: np.ndarray
    voltage: np.ndarray
    current: np.ndarray | None = None
    meta: dict[str, str] = dataclasses.field(default_factory=dict)

    def __post_init__(self) -> None:
        validate(self.columns(), where="log")

    @property
    def n(self) -> int:
        """The number of samples."""
        return int(self.time.size)

    @property
    def duration(self) -> float:
        """The time from the first sample to the last (s)."""
        return float(self.time[-1] - self.time[0])

    @property
    def hook_measured(self) -> bool:
        """Whether the log has theta1, the hook's angle."""
        return self.theta1 is not None

    @property
    def has_currents(self) -> bool:
        """Whether the log has the motor currents."""
        return self.current is not None

    def angles(self) -> np.ndarray:
        """(n, 3) angles in the paper's order; theta1 = 0 where it is not measured."""
        t1 = np.zeros_like(self.theta2) if self.theta1 is None else self.theta1
        return np.stack([t1, self.theta2, self.theta3], axis=1)

    def columns(self) -> dict[str, np.ndarray]:
        """The log as named columns (only those present)."""
        out = {"time": self.time}
        if self.theta1 is not None:
            out["theta1"] = self.theta1
        out.update(theta2=self.theta2, theta3=self.theta3, v2=self.voltage[:, 0], v3=self.voltage[:, 1])
        if self.current is not None:
            out.update(i2=self.current[:, 0], i3=self.current[:, 1])
        return out

    def head(self, duration: float) -> Log:
        """The first ``duration`` seconds of the log (samples with time - time[0] <= duration)."""
        keep = (self.time - self.time[0]) <= duration + 1e-12
        cols = {k: v[keep] for k, v in self.columns().items()}
        return from_columns(cols, self.meta)


def validate(columns: dict[str, np.ndarray], where: str = "log") -> dict[str, np.ndarray]:
    """The columns as float arrays if they form a valid log, else LogError naming what is wrong."""
    unknown = sorted(set(columns) - set(COLUMNS))
    if unknown:
        raise LogError(f"{where}: unknown column(s) {unknown}; valid: {', '.join(COLUMNS)}")
    missing = [c for c in REQUIRED_COLUMNS if c not in columns]
    if missing:
        raise LogError(f"{where}: missing column(s) {missing}; a log needs {', '.join(REQUIRED_COLUMNS)}")
    if ("i2" in columns) != ("i3" in columns):
        raise LogError(f"{where}: currents need both columns i2 and i3, got only {'i2' if 'i2' in columns else 'i3'}")
    out: dict[str, np.ndarray] = {}
    n = None
    for name in COLUMNS:
        if name not in columns:
            continue
        try:
            values = np.asarray(columns[name], dtype=float)
        except (TypeError, ValueError) as exc:
            raise LogError(f"{where}: column {name!r} is not numeric ({exc})") from exc
        if values.ndim != 1:
            raise LogError(f"{where}: column {name!r} must be 1-D, got shape {values.shape}")
        if n is None:
            n = values.size
        elif values.size != n:
            raise LogError(f"{where}: column {name!r} has {values.size} rows, 'time' has {n}")
        bad = np.flatnonzero(~np.isfinite(values))
        if bad.size:
            raise LogError(
                f"{where}: column {name!r} has a non-finite value {float(values[bad[0]])!r} at row {int(bad[0])}"
            )
        out[name] = values
    if n is None or n < 2:
        raise LogError(f"{where}: a log needs at least 2 rows, got {n or 0}")
    dt = np.diff(out["time"])
    bad = np.flatnonzero(dt <= 0.0)
    if bad.size:
        i = int(bad[0])
        raise LogError(
            f"{where}: column 'time' does not increase at row {i + 1}: "
            f"{float(out['time'][i])!r} s then {float(out['time'][i + 1])!r} s"
        )
    for name in ("theta1", "theta2", "theta3"):
        if name in out:
            worst = float(np.max(np.abs(out[name])))
            if worst > MAX_ANGLE:
                raise LogError(
                    f"{where}: column {name!r} reaches {worst:.6g}, more than one turn "
                    f"({MAX_ANGLE:.4f} rad): degrees where radians belong?"
                )
    return out


def from_columns(columns: dict[str, np.ndarray], meta: dict[str, str] | None = None, where: str = "log") -> Log:
    """A :class:`Log` from named columns (validated)."""
    cols = validate(columns, where)
    current = np.stack([cols["i2"], cols["i3"]], axis=1) if "i2" in cols else None
    return Log(
        time=cols["time"],
        theta1=cols.get("theta1"),
        theta2=cols["theta2"],
        theta3=cols["theta3"],
        voltage=np.stack([cols["v2"], cols["v3"]], axis=1),
        current=current,
        meta=dict(meta or {}),
    )


def write_log(log: Log, path: str | Path) -> Path:
    """Write ``log`` to ``path`` (``.csv`` or ``.npz``, atomically); returns the path."""
    path = Path(path)
    cols = log.columns()
    suffix = path.suffix.lower()
    if suffix not in (".csv", ".npz"):
        raise LogError(f"log file {str(path)!r} must end in .csv or .npz")
    with atomic_path(path) as tmp:
        if suffix == ".npz":
            meta = np.array([f"{k}: {v}" for k, v in log.meta.items()], dtype=str)
            with open(tmp, "wb") as handle:  # a handle: savez would append .npz to the temporary name
                # numpy's stub reads **cols as possibly naming savez's allow_pickle; the names are the log's columns
                np.savez(handle, format=np.array(LOG_FORMAT), version=np.array(LOG_VERSION), meta=meta, **cols)  # type: ignore[arg-type]
        else:
            buf = io.StringIO()
            buf.write(f"# {LOG_FORMAT} version {LOG_VERSION}\n")
            for key, value in log.meta.items():
                buf.write(f"# {key}: {value}\n")
            table = np.stack(list(cols.values()), axis=1)
            np.savetxt(buf, table, delimiter=",", header=",".join(cols), comments="", fmt="%.17g")
            tmp.write_text(buf.getvalue())
    return path


def _read_csv(path: Path) -> tuple[dict[str, np.ndarray], dict[str, str]]:
    lines = path.read_text().splitlines()
    if not lines or not lines[0].startswith("#"):
        raise LogError(f"{path}: first line must be '# {LOG_FORMAT} version {LOG_VERSION}'")
    head = lines[0].lstrip("#").split()
    if len(head) != 3 or head[0] != LOG_FORMAT or head[1] != "version":
        raise LogError(f"{path}: first line must be '# {LOG_FORMAT} version {LOG_VERSION}', got {lines[0]!r}")
    if head[2] != str(LOG_VERSION):
        raise LogError(f"{path}: log version {head[2]!r} is not supported (this reads version {LOG_VERSION})")
    meta: dict[str, str] = {}
    i = 1
    while i < len(lines) and lines[i].startswith("#"):
        key, _, value = lines[i].lstrip("#").partition(":")
        meta[key.strip()] = value.strip()
        i += 1
    if i >= len(lines):
        raise LogError(f"{path}: no header row naming the columns")
    names = [c.strip() for c in lines[i].split(",")]
    if len(set(names)) != len(names):
        raise LogError(f"{path}: a column is named twice in the header {names}")
    rows = []
    for k, line in enumerate(lines[i + 1 :], start=i + 2):
        if not line.strip():
            continue
        fields = line.split(",")
        if len(fields) != len(names):
            raise LogError(f"{path}: line {k} has {len(fields)} fields, the header has {len(names)}")
        try:
            rows.append([float(f) for f in fields])
        except ValueError as exc:
            raise LogError(f"{path}: line {k}: {exc}") from exc
    table = np.array(rows, dtype=float).reshape(-1, len(names))
    return {name: table[:, j] for j, name in enumerate(names)}, meta


def _read_npz(path: Path) -> tuple[dict[str, np.ndarray], dict[str, str]]:
    try:
        with np.load(path, allow_pickle=False) as z:
            data = {k: np.array(z[k]) for k in z.files}
    except Exception as exc:
        raise LogError(f"{path}: not a readable .npz file ({exc})") from exc
    fmt = str(data.pop("format", ""))
    if fmt != LOG_FORMAT:
        raise LogError(f"{path}: 'format' must be {LOG_FORMAT!r}, got {fmt!r}")
    version = data.pop("version", None)
    if version is None or int(version) != LOG_VERSION:
        raise LogError(f"{path}: log version {version!r} is not supported (this reads version {LOG_VERSION})")
    meta = {}
    for line in data.pop("meta", np.array([], dtype=str)).tolist():
        key, _, value = str(line).partition(":")
        meta[key.strip()] = value.strip()
    return data, meta


def read_log(path: str | Path) -> Log:
    """Read and validate a log file (``.csv`` or ``.npz``); LogError naming what is wrong."""
    path = Path(path)
    if not path.is_file():
        raise LogError(f"log file not found: {path}")
    suffix = path.suffix.lower()
    if suffix == ".csv":
        columns, meta = _read_csv(path)
    elif suffix == ".npz":
        columns, meta = _read_npz(path)
    else:
        raise LogError(f"log file {str(path)!r} must end in .csv or .npz")
    return from_columns(columns, meta, where=str(path))


__all__ = [
    "COLUMNS",
    "LOG_FORMAT",
    "LOG_VERSION",
    "Log",
    "LogError",
    "MAX_ANGLE",
    "OPTIONAL_COLUMNS",
    "REQUIRED_COLUMNS",
    "from_columns",
    "read_log",
    "validate",
    "write_log",
]
