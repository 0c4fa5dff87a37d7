"""A planned swing: joint angles, velocities, accelerations and torques on a time grid.

Saved as ``.npz`` with arrays ``t`` (N+1,), ``q``, ``qd``, ``qdd`` (N+1, 3; paper order
theta1, theta2, theta3; rad, rad/s, rad/s^2) and ``u`` (N+1, 2; U2, U3 in N m), plus a JSON
``metadata`` string (method, T, robot and motor parameters, solver status, anything else).
Also exported as CSV (one row per sample, a ``#`` header line with the metadata).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from brachiation_mj.atomic import atomic_path
from brachiation_mj.errors import TrajectoryFileError
from brachiation_mj.robot.params import PAPER_MOTOR, PAPER_ROBOT, MotorParams, RobotParams

FORMAT_VERSION = 1
_ARRAYS = ("t", "q", "qd", "qdd", "u")


@dataclass(frozen=True)
class Trajectory:
    """A swing sampled at times ``t`` (s), ``t[0] == 0`` and ``t[-1] == T``."""

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    u: np.ndarray
    method: str = "unknown"
    robot: RobotParams = PAPER_ROBOT
    motor: MotorParams = PAPER_MOTOR
    status: str = ""
    info: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        arrays = {}
        for name in _ARRAYS:
            try:
                arr = np.array(getattr(self, name), dtype=float)
            except (TypeError, ValueError) as exc:
                raise TrajectoryFileError(f"trajectory array {name!r} is not numeric") from exc
            arr.setflags(write=False)
            arrays[name] = arr
            object.__setattr__(self, name, arr)
        t = arrays["t"]
        if t.ndim != 1 or t.size < 2:
            raise TrajectoryFileError(f"trajectory t must have shape (N+1,) with N >= 1, got {t.shape}")
        n = t.size
        for name, width in (("q", 3), ("qd", 3), ("qdd", 3), ("u", 2)):
            if arrays[name].shape != (n, width):
                raise TrajectoryFileError(f"trajectory {name} must have shape ({n}, {width}), got {arrays[name].shape}")
        for name, arr in arrays.items():
            if not np.all(np.isfinite(arr)):
                raise TrajectoryFileError(f"trajectory {name} has non-finite values")
        if abs(t[0]) > 1e-12 or not np.all(np.diff(t) > 0):
            raise TrajectoryFileError("trajectory t must start at 0 and increase strictly")

    @property
    def T(self) -> float:
        """Swing time (s)."""
        return float(self.t[-1])

    @property
    def n_steps(self) -> int:
        """The number of time steps (samples less one)."""
        return int(self.t.size - 1)

    @property
    def dt(self) -> float:
        """Sample interval (s) if uniform, else NaN."""
        d = np.diff(self.t)
        return float(d[0]) if np.allclose(d, d[0], rtol=0, atol=1e-12) else math.nan

    def metadata(self) -> dict[str, Any]:
        """What the saved file stores beside the arrays: the format version, method, T (s), the
        robot and motor parameters, the solver's status and its info."""
        return {
            "format_version": FORMAT_VERSION,
            "method": self.method,
            "T": self.T,
            "robot": self.robot.to_dict(),
            "motor": self.motor.to_dict(),
            "status": self.status,
            "info": self.info,
        }

    def to_dict(self) -> dict[str, Any]:
        """:meth:`metadata` plus the arrays as lists (JSON-ready): t (s), q (rad), qd (rad/s),
        qdd (rad/s^2), u (N m)."""
        return {**self.metadata(), **{name: getattr(self, name).tolist() for name in _ARRAYS}}

    def save(self, path: str | Path) -> Path:
        """Write ``.npz`` atomically (a temporary name, then rename). Returns the path."""
        path = Path(path)
        with atomic_path(path, suffix=".npz") as tmp:
            with open(tmp, "wb") as fh:
                np.savez(
                    fh,
                    **{name: getattr(self, name) for name in _ARRAYS},
                    metadata=np.array(json.dumps(self.metadata(), default=_json_default)),
                )
        return path

    def save_csv(self, path: str | Path) -> Path:
        """Write a CSV: t, theta1..3, theta1..3', theta1..3'', U2, U3 (SI units)."""
        path = Path(path)
        header = (
            "t_s,theta1_rad,theta2_rad,theta3_rad,theta1d_rad_s,theta2d_rad_s,theta3d_rad_s,"
            "theta1dd_rad_s2,theta2dd_rad_s2,theta3dd_rad_s2,U2_Nm,U3_Nm"
        )
        table = np.column_stack([self.t, self.q, self.qd, self.qdd, self.u])
        with atomic_path(path) as tmp:
            with open(tmp, "w", encoding="utf-8") as fh:
                fh.write("# " + json.dumps(self.metadata(), default=_json_default) + "\n")
                fh.write(header + "\n")
                np.savetxt(fh, table, delimiter=",", fmt="%.17g")
        return path

    @classmethod
    def load(cls, path: str | Path) -> Trajectory:
        """Read a ``.npz`` written by :meth:`save`; a clear error if it is not one."""
        import zipfile

        path = Path(path)
        if path.is_dir():
            hint = " (find writes FOLDER/trajectory.npz)" if (path / "trajectory.npz").is_file() else ""
            raise TrajectoryFileError(f"{path} is a folder, not a trajectory file{hint}")
        if not path.is_file():
            raise TrajectoryFileError(f"trajectory file not found: {path}")
        if not zipfile.is_zipfile(path):
            raise TrajectoryFileError(
                f"{path} is not a trajectory file: not a .npz archive (Trajectory.save "
                "and `brachiation-mj find` write one, trajectory.npz)"
            )
        try:
            with np.load(path, allow_pickle=False) as data:
                missing = [k for k in (*_ARRAYS, "metadata") if k not in data.files]
                if missing:
                    raise TrajectoryFileError(f"{path} is not a trajectory file: missing {missing}")
                arrays = {k: np.array(data[k]) for k in _ARRAYS}
                meta = json.loads(str(data["metadata"]))
        except TrajectoryFileError:
            raise
        except Exception as exc:
            raise TrajectoryFileError(f"cannot read trajectory file {path}: {exc}") from exc
        try:
            robot = RobotParams.from_dict(meta["robot"])
            motor = MotorParams.from_dict(meta["motor"])
        except (KeyError, TypeError, ValueError) as exc:
            raise TrajectoryFileError(f"{path} has malformed metadata: {exc}") from exc
        try:
            return cls(
                **arrays,
                method=str(meta.get("method", "unknown")),
                robot=robot,
                motor=motor,
                status=str(meta.get("status", "")),
                info=dict(meta.get("info", {})),
            )
        except TrajectoryFileError as exc:
            raise TrajectoryFileError(f"{path}: {exc}") from exc

    def resampled(self, t_new) -> Trajectory:
        """Cubic-Hermite resampling from (q, qd) and (qd, qdd); u linearly. Prefer the planner's
        own interpolant (e.g. collocation polynomials) where it exists."""
        from scipy.interpolate import CubicHermiteSpline

        t_new = np.asarray(t_new, dtype=float)
        q = CubicHermiteSpline(self.t, self.q, self.qd, axis=0)(t_new)
        qd = CubicHermiteSpline(self.t, self.qd, self.qdd, axis=0)(t_new)
        qdd = np.stack([np.interp(t_new, self.t, self.qdd[:, i]) for i in range(3)], axis=-1)
        u = np.stack([np.interp(t_new, self.t, self.u[:, i]) for i in range(2)], axis=-1)
        return Trajectory(t_new, q, qd, qdd, u, self.method, self.robot, self.motor, self.status, dict(self.info))


def _json_default(obj: Any) -> Any:
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    raise TypeError(f"not JSON serializable: {type(obj).__name__}")
