"""The parameter file: a robot, its two motors and its sensing delay in TOML, format version 1.

::

    format = "brachiation_mj.params"
    version = 1

    [robot]            # RobotParams fields (SI units): m0 .. m3, l1 .. l3, a1 .. a3, I1 .. I3, mu1 .. mu3, g
    m1 = 0.47
    ...
    [motor]            # MotorParams fields for both motors (optional)
    [motor.U2]         # MotorParams fields of motor U2 (shoulder2_motor), over [motor]'s
    [motor.U3]         # MotorParams fields of motor U3 (shoulder1_motor), over [motor]'s
    [sensing]
    delay = 0.005      # s, from an encoder sample to the voltage reaching the motor

A field left out keeps the paper's value (Tables 2 and 3; delay 0). :func:`save_params`
writes every field with Python's shortest round-trip float repr, so ``load_params(save_params(p))
== p`` exactly. :func:`load_params` refuses a malformed file before any simulation with
:class:`ParamsFileError` naming the key: an unknown table or key, a value that is not a number,
a value RobotParams or MotorParams refuses, a wrong format or version.
"""

from __future__ import annotations

import math
import tomllib
from pathlib import Path

from brachiation_mj.atomic import atomic_path
from brachiation_mj.errors import ParameterError
from brachiation_mj.robot.params import MOTOR_FIELDS, PAPER_MOTOR, PAPER_ROBOT, ROBOT_FIELDS, MotorParams, RobotParams
from brachiation_mj.sysid.plant import MOTOR_LABELS, Plant

PARAMS_FORMAT: str = "brachiation_mj.params"
PARAMS_VERSION: int = 1


class ParamsFileError(ParameterError):
    """A parameter file is unreadable or malformed (names the file and the key)."""


def _number(path: Path, key: str, value) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ParamsFileError(f"{path}: {key} must be a number, got {value!r}")
    if not math.isfinite(value):
        raise ParamsFileError(f"{path}: {key} must be finite, got {value!r}")
    return float(value)


def _fields(path: Path, table: str, data, allowed: tuple[str, ...]) -> dict[str, float]:
    if not isinstance(data, dict):
        raise ParamsFileError(f"{path}: {table} must be a table, got {data!r}")
    out = {}
    for key, value in data.items():
        if key not in allowed:
            raise ParamsFileError(f"{path}: unknown key {table}.{key}; valid: {', '.join(allowed)}")
        out[key] = _number(path, f"{table}.{key}", value)
    return out


def _build(path: Path, table: str, cls, base, values: dict[str, float]):
    try:
        return base.replace(**values) if values else base
    except ParameterError as exc:
        raise ParamsFileError(f"{path}: [{table}] {exc}") from exc


def parse_params(text: str, path: str | Path = "<params>") -> Plant:
    """The plant a parameter file's ``text`` describes (see the module docstring)."""
    path = Path(path)
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ParamsFileError(f"{path}: not valid TOML ({exc})") from exc
    unknown = sorted(set(doc) - {"format", "version", "robot", "motor", "sensing"})
    if unknown:
        raise ParamsFileError(f"{path}: unknown key {unknown[0]!r}; valid: format, version, robot, motor, sensing")
    if doc.get("format", PARAMS_FORMAT) != PARAMS_FORMAT:
        raise ParamsFileError(f"{path}: format must be {PARAMS_FORMAT!r}, got {doc['format']!r}")
    version = doc.get("version", PARAMS_VERSION)
    if version != PARAMS_VERSION or isinstance(version, bool):
        raise ParamsFileError(f"{path}: version {version!r} is not supported (this reads {PARAMS_VERSION})")
    robot = _build(path, "robot", RobotParams, PAPER_ROBOT, _fields(path, "robot", doc.get("robot", {}), ROBOT_FIELDS))
    motor_doc = doc.get("motor", {})
    if not isinstance(motor_doc, dict):
        raise ParamsFileError(f"{path}: motor must be a table, got {motor_doc!r}")
    common = {k: v for k, v in motor_doc.items() if k not in MOTOR_LABELS}
    common_motor = _build(path, "motor", MotorParams, PAPER_MOTOR, _fields(path, "motor", common, MOTOR_FIELDS))
    motors = []
    for label in MOTOR_LABELS:
        own = _fields(path, f"motor.{label}", motor_doc.get(label, {}), MOTOR_FIELDS)
        motors.append(_build(path, f"motor.{label}", MotorParams, common_motor, own))
    sensing = _fields(path, "sensing", doc.get("sensing", {}), ("delay",))
    try:
        return Plant(robot, (motors[0], motors[1]), sensing.get("delay", 0.0))
    except ParameterError as exc:
        raise ParamsFileError(f"{path}: [sensing] {exc}") from exc


def load_params(path: str | Path) -> Plant:
    """Read a parameter file (see the module docstring); ParamsFileError naming the bad key."""
    path = Path(path)
    if not path.is_file():
        raise ParamsFileError(f"parameter file not found: {path}")
    try:
        text = path.read_text()
    except (OSError, UnicodeDecodeError) as exc:
        raise ParamsFileError(f"{path}: cannot be read ({exc})") from exc
    return parse_params(text, path)


def as_plant(value, name: str = "params") -> Plant:
    """The plant ``value`` names: a :class:`Plant`, a parameter file's path (read by
    :func:`load_params`) or a :class:`RobotParams` (with the paper's motors, no delay);
    ParameterError naming ``name`` for anything else."""
    if isinstance(value, Plant):
        return value
    if isinstance(value, RobotParams):
        return Plant(value)
    if isinstance(value, (str, Path)):
        return load_params(value)
    raise ParameterError(
        f"{name} must be a Plant, a parameter file's path or a RobotParams, got {type(value).__name__}"
    )


def _line(key: str, value: float) -> str:
    return f"{key} = {float(value)!r}\n"


def format_params(plant: Plant, comment: str = "") -> str:
    """The TOML text of ``plant`` (every field; floats as their shortest round-trip repr)."""
    out = [
        f"# brachiation_mj parameter file{': ' + comment if comment else ''}\n",
        "# SI units; robot: Table 2's fields; motor.U2 drives theta2 (shoulder2_motor), motor.U3 theta3.\n",
        f'format = "{PARAMS_FORMAT}"\n',
        f"version = {PARAMS_VERSION}\n",
        "\n[robot]\n",
    ]
    out += [_line(k, getattr(plant.robot, k)) for k in ROBOT_FIELDS]
    for label, motor in zip(MOTOR_LABELS, plant.motors):
        out.append(f"\n[motor.{label}]\n")
        out += [_line(k, getattr(motor, k)) for k in MOTOR_FIELDS]
    out += ["\n[sensing]\n", _line("delay", plant.delay)]
    return "".join(out)


def save_params(plant: Plant, path: str | Path, comment: str = "") -> Path:
    """Write ``plant`` to ``path`` as TOML (atomically); returns the path."""
    path = Path(path)
    text = format_params(plant, comment)
    with atomic_path(path) as tmp:
        tmp.write_text(text)
    return path


__all__ = [
    "PARAMS_FORMAT",
    "PARAMS_VERSION",
    "ParamsFileError",
    "as_plant",
    "format_params",
    "load_params",
    "parse_params",
    "save_params",
]
