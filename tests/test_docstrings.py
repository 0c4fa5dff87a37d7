"""Every public name of the package has a docstring of its own.

Walks every module of :mod:`brachiation_mj` (:func:`pkgutil.walk_packages`) and checks:

* the module's docstring;
* each public function and class of the module's namespace (its ``__all__`` when present)
  that is defined in that module (a re-export is checked where it is defined);
* each public method, property, class method and static method that a public class defines
  itself (what it inherits from gymnasium, dm_control or Stable-Baselines3 is theirs; what it
  inherits from a class of the package is checked on that class), and public nested classes.

A class's docstring must be its own: the signature that :mod:`dataclasses` or
:class:`typing.NamedTuple` put in place of a missing one does not count. Names starting with an
underscore (dunders included) are not public.
"""

from __future__ import annotations

import dataclasses
import importlib
import importlib.util
import inspect
import os
import pkgutil
from types import ModuleType

import pytest

import brachiation_mj

PACKAGE = "brachiation_mj"
#: Modules not checked yet, each named: planning/collocation is being rewritten, and its
#: docstrings come with that rewrite. Empty this list as each module gets its docstrings.
NOT_YET_CHECKED: frozenset[str] = frozenset(
    {
        "brachiation_mj.planning.collocation.compile_worker",  # main
        "brachiation_mj.planning.collocation.problem",  # CollocationProblem.pack, .unpack
        "brachiation_mj.planning.collocation.result",  # ScanPoint.to_dict
        "brachiation_mj.planning.collocation.sequence",  # SequencePoint.to_dict
    }
)


def _public(name: str) -> bool:
    return not name.startswith("_")


def _has_doc(obj: object) -> bool:
    doc = getattr(obj, "__doc__", None)
    return isinstance(doc, str) and bool(doc.strip())


def _generated_class_doc(cls: type, doc: str) -> bool:
    """Whether ``doc`` is the signature dataclasses or NamedTuple write for a class without one."""
    is_named_tuple = issubclass(cls, tuple) and hasattr(cls, "_fields")
    return (dataclasses.is_dataclass(cls) or is_named_tuple) and doc.startswith(f"{cls.__name__}(")


def _class_offenders(cls: type, qualname: str) -> list[str]:
    offenders = []
    doc = vars(cls).get("__doc__")
    if not (isinstance(doc, str) and doc.strip()) or _generated_class_doc(cls, doc):
        offenders.append(qualname)
    for name, member in vars(cls).items():
        if not _public(name):
            continue
        if isinstance(member, staticmethod | classmethod):
            member = member.__func__
        if isinstance(member, property):
            target: object = member.fget
        elif hasattr(member, "func") and type(member).__name__ == "cached_property":
            target = member.func
        elif inspect.isfunction(member):
            target = member
        elif inspect.isclass(member) and member.__qualname__ == f"{cls.__qualname__}.{name}":
            offenders += _class_offenders(member, f"{qualname}.{name}")
            continue
        else:
            continue  # a field, a constant
        if not _has_doc(target):
            offenders.append(f"{qualname}.{name}")
    return offenders


def module_offenders(module: ModuleType) -> list[str]:
    """The undocumented public names of ``module`` (dotted), the module itself first if it has none."""
    offenders = [] if _has_doc(module) else [f"{module.__name__} (module docstring)"]
    names = getattr(module, "__all__", None)
    if names is None:
        names = [name for name in vars(module) if _public(name)]
    for name in names:
        obj = getattr(module, name)
        if not (inspect.isfunction(obj) or inspect.isclass(obj)) or obj.__module__ != module.__name__:
            continue
        qualname = f"{module.__name__}.{name}"
        if inspect.isclass(obj):
            offenders += _class_offenders(obj, qualname)
        elif not _has_doc(obj):
            offenders.append(qualname)
    return offenders


def _missing_extra(exc: ImportError) -> bool:
    """Whether ``exc`` is a third-party module not installed (an optional extra)."""
    name = getattr(exc, "name", None) or ""
    return isinstance(exc, ModuleNotFoundError) and name.split(".")[0] != PACKAGE


def test_every_public_name_of_the_package_has_a_docstring():
    offenders: list[str] = []
    not_installed: list[str] = []
    for info in pkgutil.walk_packages(brachiation_mj.__path__, f"{PACKAGE}."):
        if info.name in NOT_YET_CHECKED:
            continue
        try:
            module = importlib.import_module(info.name)
        except ImportError as exc:
            if _missing_extra(exc) and os.environ.get("BRACHIATION_MJ_TEST_EXTRAS") != "1":
                not_installed.append(f"{info.name} (needs {exc.name})")
                continue
            raise
        offenders += module_offenders(module)
    if offenders:
        pytest.fail(f"{len(offenders)} public names without a docstring:\n" + "\n".join(offenders), pytrace=False)
    if not_installed:
        pytest.skip(f"not checked, an extra is not installed: {', '.join(not_installed)}")


def test_the_not_yet_checked_modules_exist():
    for name in NOT_YET_CHECKED:
        assert importlib.util.find_spec(name) is not None, f"{name} is gone: remove it from NOT_YET_CHECKED"


def test_a_dataclass_without_a_docstring_is_an_offender():
    @dataclasses.dataclass(frozen=True)
    class Bare:
        x: float = 0.0

        @property
        def twice(self) -> float:
            return 2 * self.x

    Bare.__module__ = "fake"
    assert _class_offenders(Bare, "fake.Bare") == ["fake.Bare", "fake.Bare.twice"]
