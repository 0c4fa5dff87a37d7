"""Write outputs under a temporary name and rename, so no half-written file is ever left."""

from __future__ import annotations

import contextlib
import os
import shutil
import tempfile
from collections.abc import Iterator
from pathlib import Path

#: What an output path names (:func:`check_output`): a file written there, a folder replaced
#: there as a whole, or a folder that files are written into (made if missing, kept).
OUTPUT_KINDS: tuple[str, ...] = ("file", "folder", "files_in")


def check_output(path: str | Path, *, kind: str = "file", name: str = "output") -> Path:
    """``path`` as a Path if an output of ``kind`` (:data:`OUTPUT_KINDS`) can be written there,
    else OutputPathError naming it (``name``: what the user called it, e.g. ``--out``).

    Checked before any work, so that a long job does not end in an error at its last step:
    the nearest existing folder above ``path`` is a folder (not a file) and a new entry can be
    made in it (tried, by creating and removing an empty temporary folder); ``path`` itself, if
    it exists, is not a folder where a file goes, and is a folder where a folder goes; a folder
    replaced as a whole is not the current folder or one holding it. Nothing is left changed.
    """
    from brachiation_mj.errors import OutputPathError

    if kind not in OUTPUT_KINDS:
        raise ValueError(f"kind must be one of {OUTPUT_KINDS}, got {kind!r}")
    path = Path(path)
    full = Path(os.path.abspath(path))
    if full.exists() or full.is_symlink():
        if kind == "file" and full.is_dir():
            raise OutputPathError(f"{name} {str(path)!r} is a folder; it must be a file")
        if kind != "file" and not full.is_dir():
            raise OutputPathError(f"{name} {str(path)!r} is a file; it must be a folder")
        if kind == "folder":
            cwd = Path.cwd().resolve()
            if full.resolve() == cwd or full.resolve() in cwd.parents:
                raise OutputPathError(
                    f"{name} {str(path)!r} is the current folder or holds it, and this "
                    "output replaces its folder as a whole: choose a new folder"
                )
    above = full.parent
    while not above.exists():
        above = above.parent
    if not above.is_dir():
        raise OutputPathError(f"{name} {str(path)!r} cannot be written: {str(above)!r} is a file, not a folder")
    try:
        os.rmdir(tempfile.mkdtemp(prefix=".brachiation_mj-check.", dir=above))
    except OSError as exc:
        raise OutputPathError(
            f"{name} {str(path)!r} cannot be written: no new entry can be made in "
            f"{str(above)!r} ({exc.strerror or exc})"
        ) from exc
    return path


def _umask() -> int:
    """The process's umask (read by setting and restoring it; there is no read-only call)."""
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def _publish_mode(path: Path, directory: bool) -> None:
    """Give ``path`` the mode a newly created file (0o666) or directory (0o777) gets under
    the umask: ``mkstemp``/``mkdtemp`` create 0o600/0o700, and the rename keeps that."""
    path.chmod((0o777 if directory else 0o666) & ~_umask())


@contextlib.contextmanager
def atomic_path(path: str | Path, suffix: str | None = None) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; on success rename it to ``path``.

    On an exception (or an interrupt) the temporary file is removed and ``path`` is left as
    it was. The file gets the mode the umask gives a new file (0o644 under umask 0o022).
    ``suffix`` defaults to the target's own suffix (some writers pick the format from it).
    ``path`` is checked first (:func:`check_output`): a folder there is refused.
    """
    path = check_output(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(
        prefix=f".{path.name}.",
        suffix=(path.suffix if suffix is None else suffix) + ".tmp",
        dir=path.parent,
    )
    os.close(fd)
    tmp_path = Path(tmp)
    try:
        yield tmp_path
        _publish_mode(tmp_path, directory=False)
        os.replace(tmp_path, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            tmp_path.unlink()
        raise


@contextlib.contextmanager
def _staged_directory(path: Path) -> Iterator[Path]:
    """A fresh temporary directory beside ``path``: removed on an exception; on success given
    the umask's mode and left for the caller to rename into place."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent))
    try:
        yield tmp
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    _publish_mode(tmp, directory=True)


@contextlib.contextmanager
def atomic_directory(path: str | Path) -> Iterator[Path]:
    """Yield a fresh temporary directory; on success it replaces ``path`` as a whole.

    The old directory (if any) is kept until the new one is in place, then removed. On an
    exception the temporary directory is removed and ``path`` is untouched. The directory gets
    the mode the umask gives a new directory (0o755 under umask 0o022); files written inside
    it with ``open`` already get the umask's mode. ``path`` is checked first
    (:func:`check_output`): a file there, or the current folder, is refused, never replaced.
    """
    path = check_output(path, kind="folder")
    with _staged_directory(path) as tmp:
        yield tmp
    old = None
    if path.exists():
        old = Path(tempfile.mkdtemp(prefix=f".{path.name}.", suffix=".old", dir=path.parent))
        os.rmdir(old)
        os.replace(path, old)
    os.replace(tmp, path)
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)


@contextlib.contextmanager
def cache_entry(path: str | Path) -> Iterator[Path]:
    """Yield a fresh temporary directory; on success it becomes the cache entry ``path``,
    unless another writer published ``path`` first, whose entry is then kept and ours dropped.

    For content-addressed caches (the same key, the same content: the solver cache, compiled
    kernels, the plan cache), where processes started together (a sweep's workers, a test run's
    workers) may build the same entry at once. :func:`atomic_directory` would swap the whole
    folder, and a process reading the first writer's entry at that moment would find it gone;
    here a published entry is never moved or replaced (one rename that fails if the folder
    exists). On an exception the temporary directory is removed and ``path`` is untouched."""
    path = Path(path)
    with _staged_directory(path) as tmp:
        yield tmp
    try:
        os.rename(tmp, path)  # fails if path exists (an empty folder is replaced, which is harmless)
    except OSError:
        shutil.rmtree(tmp, ignore_errors=True)
        if not path.is_dir():  # not another writer's entry: a file there, or no permission
            raise


def cache_dir(name: str) -> Path:
    """The project's cache folder ``name`` (not created here): ``$BRACHIATION_MJ_CACHE_DIR/name``
    if set, else ``$XDG_CACHE_HOME/brachiation_mj/name`` (``~/.cache`` when unset)."""
    explicit = os.environ.get("BRACHIATION_MJ_CACHE_DIR")
    if explicit:
        return Path(explicit) / name
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "brachiation_mj" / name
