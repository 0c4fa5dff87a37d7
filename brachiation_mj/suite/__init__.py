"""The brachiation task suite, loaded like ``dm_control.suite``.

```python
from brachiation_mj import suite
env = suite.load("brachiation", "swing_grasp", task_kwargs={"random": 0})
```
"""

from __future__ import annotations

import dataclasses
import inspect
import typing

from dm_control.rl import control

from brachiation_mj.errors import ParameterError
from brachiation_mj.suite import brachiation

_DOMAINS = {"brachiation": brachiation}

#: The tasks of the one domain (dm_control's ``TaggedTasks``).
SUITE = brachiation.SUITE
#: Every (domain name, task name) pair.
ALL_TASKS: tuple[tuple[str, str], ...] = tuple(
    (domain, task) for domain in sorted(_DOMAINS) for task in _DOMAINS[domain].SUITE
)
BENCHMARKING: tuple[tuple[str, str], ...] = tuple(
    (domain, task) for domain in sorted(_DOMAINS) for task in _DOMAINS[domain].SUITE.tagged("benchmarking")
)
TASKS_BY_DOMAIN: dict[str, tuple[str, ...]] = {d: tuple(m.SUITE) for d, m in _DOMAINS.items()}


def task_option_names(factory) -> list[str]:
    """The ``task_kwargs`` names a task factory takes: its named parameters but
    ``environment_kwargs``, and where it takes ``options`` (an options dataclass) and
    ``**overrides``, the dataclass's fields (:func:`brachiation_mj.planning.overrides.with_overrides`)."""
    params = inspect.signature(factory).parameters
    names = [n for n, p in params.items() if p.kind is not p.VAR_KEYWORD and n != "environment_kwargs"]
    if "options" in params and any(p.kind is p.VAR_KEYWORD for p in params.values()):
        hint = typing.get_type_hints(factory).get("options")
        for cls in typing.get_args(hint) or (hint,):
            if isinstance(cls, type) and dataclasses.is_dataclass(cls):
                names += [f.name for f in dataclasses.fields(cls)]
    return names


def load(
    domain_name: str,
    task_name: str,
    task_kwargs: dict | None = None,
    environment_kwargs: dict | None = None,
    visualize_reward: bool = False,
) -> control.Environment:
    """An environment of ``domain_name``/``task_name`` with optional settings.

    Same signature and semantics as ``dm_control.suite.load``: ``task_kwargs`` go to the
    task's factory (e.g. ``random``, ``time_limit``, ``capture_radius``),
    ``environment_kwargs`` to ``control.Environment`` (e.g. ``flat_observation``,
    ``control_timestep``). Unknown names or keyword arguments raise ParameterError.
    """
    if domain_name not in _DOMAINS:
        raise ParameterError(f"unknown domain {domain_name!r}; valid: {', '.join(sorted(_DOMAINS))}")
    domain = _DOMAINS[domain_name]
    if task_name not in domain.SUITE:
        raise ParameterError(f"unknown task {task_name!r} in domain {domain_name!r}; valid: {', '.join(domain.SUITE)}")
    factory = domain.SUITE[task_name]
    if task_kwargs is not None and not isinstance(task_kwargs, dict):
        raise ParameterError(f"task_kwargs must be a dict, got {type(task_kwargs).__name__}")
    if environment_kwargs is not None and not isinstance(environment_kwargs, dict):
        raise ParameterError(f"environment_kwargs must be a dict, got {type(environment_kwargs).__name__}")
    task_kwargs = dict(task_kwargs or {})
    valid = task_option_names(factory)
    unknown = sorted(set(task_kwargs) - set(valid))
    if unknown:
        raise ParameterError(f"unknown task_kwargs {unknown} for {domain_name}/{task_name}; valid: {', '.join(valid)}")
    if environment_kwargs is not None:
        task_kwargs["environment_kwargs"] = environment_kwargs
    env = factory(**task_kwargs)
    if not isinstance(visualize_reward, bool):
        raise ParameterError(f"visualize_reward must be a bool, got {visualize_reward!r}")
    env.task.visualize_reward = visualize_reward
    return env


__all__ = ["ALL_TASKS", "BENCHMARKING", "SUITE", "TASKS_BY_DOMAIN", "load", "task_option_names"]
