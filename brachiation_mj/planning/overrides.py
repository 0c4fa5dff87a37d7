"""The one way a run's many options are passed: a frozen dataclass, with field overrides.

An entry point with many options takes ``options`` (an instance of its options dataclass, or
None for the defaults) and ``**overrides`` (field names of it); :func:`with_overrides` merges
them, naming any unknown field.
"""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING, Any, TypeVar

from brachiation_mj.errors import ParameterError

if TYPE_CHECKING:
    from _typeshed import DataclassInstance

OptionsT = TypeVar("OptionsT", bound="DataclassInstance")


def with_overrides(cls: type[OptionsT], options: OptionsT | None, overrides: dict[str, Any] | None) -> OptionsT:
    """``options`` (default ``cls()``) with the fields of ``overrides`` replaced; ParameterError
    naming any key that is not a field of ``cls``, or an ``options`` of another type."""
    if options is None:
        options = cls()
    elif not isinstance(options, cls):
        raise ParameterError(f"options must be a {cls.__name__}, got {options!r}")
    if not overrides:
        return options
    names = [f.name for f in dataclasses.fields(cls)]
    unknown = sorted(set(overrides) - set(names))
    if unknown:
        raise ParameterError(f"unknown option(s) {unknown} of {cls.__name__}; its options are {names}")
    return dataclasses.replace(options, **overrides)


__all__ = ["with_overrides"]
