"""Validation helpers and the one progress type, shared by every module.

Each ``check_*`` returns the value converted (``float``, ``int``) or raises
:class:`~brachiation_mj.errors.ParameterError` with a message that names the argument and the
bad value. Booleans are never numbers here (``True`` is not ``1``).

:class:`Progress` is the single progress-callback signature of the library: it is called as
``progress(done, total, what)`` (``total`` may be ``None`` when unknown, ``what`` a short
label such as a stage name). A ``tqdm`` bar adapts through :func:`tqdm_progress`.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from typing import Any, Protocol, TypeVar

import numpy as np

from brachiation_mj.errors import ParameterError

__all__ = [
    "MAX_SEED",
    "Progress",
    "check_T_range",
    "check_choice",
    "check_choices",
    "check_environment_kwargs",
    "check_episode_seeds",
    "check_int",
    "check_nonnegative",
    "check_number",
    "check_positive",
    "check_random",
    "check_seed",
    "report",
    "tqdm_progress",
]


class Progress(Protocol):
    """``progress(done, total, what)``: ``done`` units of ``total`` (None if unknown) finished."""

    def __call__(self, done: int, total: int | None, what: str, /) -> object: ...


def report(progress: Progress | None, done: int, total: int | None, what: str = "") -> None:
    """Call ``progress`` if there is one (the library's only way to show progress)."""
    if progress is not None:
        progress(done, total, what)


def tqdm_progress(bar: Any) -> Progress:
    """A :class:`Progress` that moves a ``tqdm`` bar to ``done`` (and shows ``what``)."""

    shown = [""]

    def progress(done: int, total: int | None, what: str) -> None:
        if total is not None and bar.total != total:
            bar.total = total
        new_what = bool(what) and what != shown[0]
        if new_what:  # before the update, which draws it (a new stage shows with its own count)
            bar.set_postfix_str(what, refresh=False)
            shown[0] = what
        if done != bar.n:
            bar.update(done - bar.n)
        elif new_what:
            bar.refresh()

    return progress


def _is_real(value: Any) -> bool:
    return isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, (bool, np.bool_))


def check_number(
    name: str,
    value: Any,
    *,
    low: float | None = None,
    high: float | None = None,
    low_open: bool = False,
    high_open: bool = False,
) -> float:
    """``value`` as a finite float within the bounds given, else ParameterError naming ``name``."""
    if not _is_real(value) or not math.isfinite(float(value)):
        raise ParameterError(f"{name} must be a finite number, got {value!r}")
    x = float(value)
    if low is not None and (x < low or (low_open and x == low)):
        raise ParameterError(f"{name} must be {'>' if low_open else '>='} {low:g}, got {value!r}")
    if high is not None and (x > high or (high_open and x == high)):
        raise ParameterError(f"{name} must be {'<' if high_open else '<='} {high:g}, got {value!r}")
    return x


def check_positive(name: str, value: Any) -> float:
    """A finite number > 0."""
    return check_number(name, value, low=0.0, low_open=True)


def check_nonnegative(name: str, value: Any) -> float:
    """A finite number >= 0."""
    return check_number(name, value, low=0.0)


def check_int(name: str, value: Any, *, low: int | None = None, high: int | None = None) -> int:
    """An integer (not a bool, not a float) within the bounds given."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise ParameterError(f"{name} must be an integer, got {value!r}")
    n = int(value)
    if low is not None and n < low:
        raise ParameterError(f"{name} must be >= {low}, got {value!r}")
    if high is not None and n > high:
        raise ParameterError(f"{name} must be <= {high}, got {value!r}")
    return n


ChoiceT = TypeVar("ChoiceT", bound=str)


def check_choice(name: str, value: Any, choices: Iterable[ChoiceT]) -> ChoiceT:
    """One of ``choices``; the error lists them."""
    options = tuple(choices)
    for option in options:
        if isinstance(value, str) and value == option:
            return option
    raise ParameterError(f"{name} must be one of {', '.join(options)}; got {value!r}")


def check_choices(name: str, values: Any, choices: Iterable[ChoiceT]) -> tuple[ChoiceT, ...]:
    """One of ``choices`` or a sequence of them (in their order given), as a tuple;
    ParameterError for a bad one (listing the choices) or for none (``no <name> given``)."""
    options = tuple(choices)
    if isinstance(values, str):
        values = (values,)
    out = tuple(check_choice(name, v, options) for v in values)
    if not out:
        raise ParameterError(f"no {name} given")
    return out


#: The largest seed: numpy's legacy seeding, gymnasium and Stable-Baselines3 take 32-bit seeds.
MAX_SEED: int = 2**32 - 1


def check_seed(name: str, value: Any) -> int:
    """A random seed: an integer in [0, :data:`MAX_SEED`]."""
    return check_int(name, value, low=0, high=MAX_SEED)


def check_random(value: Any) -> Any:
    """A task's ``random`` (dm_control's convention): None, a ``np.random.RandomState``, or a
    seed (:func:`check_seed`); ParameterError naming ``random`` otherwise."""
    if value is None or isinstance(value, np.random.RandomState):
        return value
    return check_seed("random", value)


def check_T_range(value: Any, name: str = "T_range") -> tuple[float, float]:
    """A range of swing times (s) as (lo, hi) floats with 0 < lo < hi, both finite;
    ParameterError naming ``name`` and the value for anything else (a lone number, strings,
    an infinite bound)."""
    try:
        lo, hi = value
        lo, hi = float(lo), float(hi)
    except (TypeError, ValueError) as exc:
        raise ParameterError(f"{name} must be a pair (lo, hi) of seconds, got {value!r}") from exc
    if not (math.isfinite(lo) and math.isfinite(hi) and 0.0 < lo < hi):
        raise ParameterError(f"{name} must be 0 < lo < hi, both finite, got {value!r}")
    return lo, hi


def check_environment_kwargs(kwargs: dict[str, Any] | None) -> dict[str, Any]:
    """dm_control ``environment_kwargs`` as a new dict, ``n_sub_steps`` an integer >= 1 and
    ``control_timestep`` a number > 0 where given (ParameterError naming the value; dm_control
    itself divides by them)."""
    kwargs = dict(kwargs or {})
    if "n_sub_steps" in kwargs:
        kwargs["n_sub_steps"] = check_int("n_sub_steps", kwargs["n_sub_steps"], low=1)
    if "control_timestep" in kwargs:
        kwargs["control_timestep"] = check_number(
            "control_timestep", kwargs["control_timestep"], low=0.0, low_open=True
        )
    return kwargs


def check_episode_seeds(seed: Any, episodes: Any) -> tuple[int, int]:
    """(seed, episodes) of a run of episodes with seeds seed, seed + 1, ...: ``episodes`` >= 1
    and every seed in [0, :data:`MAX_SEED`]; ParameterError naming ``--seed``/``--episodes``."""
    episodes = check_int("--episodes", episodes, low=1)
    seed = check_seed("--seed", seed)
    if seed + episodes - 1 > MAX_SEED:
        raise ParameterError(
            f"--seed {seed} with --episodes {episodes} would use seeds up to {seed + episodes - 1}, above {MAX_SEED}"
        )
    return seed, episodes
