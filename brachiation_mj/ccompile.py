"""C compiled once into the project's cache: the compiler, and shared libraries built atomically.

The collocation solver cache (:mod:`brachiation_mj.planning.collocation.cache`) compiles its
generated C with ``$CC`` if set, else ``cc``, at run time (the batched environment's kernel is
not compiled here: it is built with the package, see setup.py). Nothing here prints; a missing
compiler is reported by :func:`compiler_available` (callers fall back to their Python paths).
"""

from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
from pathlib import Path

from brachiation_mj.atomic import cache_dir, cache_entry
from brachiation_mj.errors import ParameterError


def compiler() -> str:
    """The C compiler command: ``$CC``, else ``cc``."""
    return os.environ.get("CC", "cc")


def compiler_available() -> bool:
    """Whether the C compiler (:func:`compiler`) is on the PATH."""
    return shutil.which(compiler()) is not None


def compile_shared(c_file: Path, so_file: Path, flags: tuple[str, ...], what: str) -> None:
    """Compile ``c_file`` into the shared library ``so_file`` with ``flags`` (which must make a
    shared object, e.g. ``-fPIC -shared``); ParameterError naming ``what`` and the command if
    there is no compiler or it fails."""
    cmd = [compiler(), *flags, str(c_file), "-o", str(so_file), "-lm"]
    try:
        subprocess.run(cmd, check=True, capture_output=True, text=True)
    except FileNotFoundError as exc:
        raise ParameterError(f"no C compiler {cmd[0]!r} for {what} (set $CC)") from exc
    except subprocess.CalledProcessError as exc:
        raise ParameterError(f"compiling {what} failed ({' '.join(cmd)}): {exc.stderr[-500:]}") from exc


def shared_library(source: Path, flags: tuple[str, ...], what: str) -> Path:
    """The shared library of the C file ``source``, compiled once into the cache folder
    ``compiled/<stem>-<key>`` (the key: SHA-256 of the source, the compiler and ``flags``) and
    reused after; written atomically, so concurrent first uses cannot see half a library.
    ParameterError (:func:`compile_shared`) if it cannot be built."""
    h = hashlib.sha256(source.read_bytes())
    h.update(repr((compiler(), flags)).encode())
    entry = cache_dir("compiled") / f"{source.stem}-{h.hexdigest()[:24]}"
    so = entry / f"{source.stem}.so"
    if not so.is_file():
        with cache_entry(entry) as tmp:
            compile_shared(source, tmp / so.name, flags, what)
    return so


__all__ = ["compile_shared", "compiler", "compiler_available", "shared_library"]
