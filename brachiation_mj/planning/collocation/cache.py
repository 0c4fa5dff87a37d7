"""The built collocation solver kept on disk: generated C, compiled once, loaded in milliseconds.

A built problem's functions are a :class:`SolverFunctions`: the IPOPT solvers, the envelope,
effort and torque read-outs, and the constraint bounds. A cache entry holds them as compiled C
(``nlp.so`` for IPOPT, ``aux.so`` for the read-outs) and the bounds (``meta.npz``), in
:func:`cache_root` / ``<key>``. The key (:func:`problem_key`) is a SHA-256 of everything that
shapes the problem: its :class:`~.spec.ProblemSpec` (robot and motor parameters, knots,
objective, clearance on or off, docking), its full IPOPT options, the clearance geometry read
from the MJCF, the source of the modules that state the problem (eq. 2-9, kinematics,
clearance, transcription), the CasADi version and the compiler. An entry is written atomically
(a temporary directory renamed into place); an entry that cannot be read is removed and rebuilt.

Compiling takes seconds, so a problem in the default mode (``cache="auto"``) that finds no
entry solves with CasADi's virtual machine and compiles in a detached background process
(:func:`build_in_background`, :mod:`.compile_worker`); the compiled entry is used once present.
Both evaluate the same IEEE operations (:data:`COMPILER_FLAGS`), so they give the same swing.

Location: ``$BRACHIATION_MJ_CACHE_DIR`` if set, else ``$XDG_CACHE_HOME/brachiation_mj`` (default
``~/.cache/brachiation_mj``), subfolder ``collocation``.
"""

from __future__ import annotations

import hashlib
import json
import os
import pickle
import shutil
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np

from brachiation_mj import ccompile
from brachiation_mj.atomic import cache_dir, cache_entry
from brachiation_mj.planning.collocation.spec import ProblemSpec

#: Bumped whenever the layout of an entry changes.
FORMAT_VERSION: int = 2
#: C compiler command (``$CC`` overrides) and flags. No -ffast-math and no contraction into
#: fused multiply-adds: the compiled functions evaluate the same IEEE operations as CasADi's
#: virtual machine, at any -O level.
COMPILER_FLAGS: tuple[str, ...] = ("-O2", "-ffp-contract=off", "-fPIC", "-shared")
#: The read-out functions of ``aux.so``, by their names in the generated C.
AUX_FUNCTIONS: tuple[str, ...] = ("envelope", "effort", "u")
#: The modules (under ``brachiation_mj/``) whose text shapes the problem: a change there
#: invalidates every entry.
SOURCE_MODULES: tuple[str, ...] = (
    "planning/collocation/problem.py",
    "planning/collocation/symbolic.py",
    "planning/gaps.py",
    "planning/collocation/clearance.py",
    "robot/dynamics.py",
    "robot/kinematics.py",
    "robot/motor.py",
    "robot/params.py",
)
#: Age (s) after which a background build's marker is taken for a build that died.
BUILD_MARKER_STALE_S: float = 900.0


@dataclass(frozen=True)
class SolverFunctions:
    """The functions of a built problem, compiled (``path``: the cache entry they were loaded
    from) or in CasADi's virtual machine (``path`` None).

    ``solvers``: the IPOPT solvers by name (:func:`~.problem.solver_option_sets`);
    ``envelope(x, margin, backoff)``: the margined envelope rows at the collocation points (<= 0
    inside);
    ``effort(x)``: (the L2 effort, the objective's effort); ``torques(x)``: (U1, U2, U3) at the
    2N + 1 collocation points (3 x M, N m); ``lbg``, ``ubg``: the constraint bounds;
    ``n_x``, ``n_g``: the numbers of variables and constraints; ``clearance_pairs``: the
    clearance rows."""

    solvers: dict[str, Any] = field(repr=False)
    envelope: Any = field(repr=False)
    effort: Any = field(repr=False)
    torques: Any = field(repr=False)
    lbg: np.ndarray = field(repr=False)
    ubg: np.ndarray = field(repr=False)
    n_x: int
    n_g: int
    clearance_pairs: int
    path: Path | None = None


def cache_root() -> Path:
    """The directory of the collocation entries (not created here)."""
    return cache_dir("collocation")


def _sources() -> list[Path]:
    package = Path(__file__).resolve().parents[2]
    return [package / name for name in SOURCE_MODULES]


def compiler_available() -> bool:
    """Whether the C compiler (``$CC``, else ``cc``) is on the PATH."""
    return ccompile.compiler_available()


def problem_key(spec: ProblemSpec, ipopt_options: dict[str, Any], pairs=None, toolchain: bool = True) -> str:
    """The SHA-256 (hex, 32) naming the entry of the problem of ``spec`` with the full IPOPT
    options ``ipopt_options`` (see the module docstring). The bars' positions are parameters of
    the built problem, not part of the key: the gap enters through its hand and its clearance
    pairs (``pairs``, default :func:`.clearance.pair_set`). ``toolchain`` False leaves the CasADi
    version and the compiler out: the key of the problem's statement alone, the same on every
    machine (the key of its :mod:`.branch`)."""
    from brachiation_mj.planning.collocation.clearance import clearance_geometry, pair_set, resolve_gap

    robot = spec.robot
    gap = resolve_gap(robot, spec.gap)
    _, bar_r, caps = clearance_geometry(robot, gap)
    pairs = pair_set(robot, gap) if pairs is None else pairs
    desc = {
        "format": FORMAT_VERSION,
        "casadi": ca.__version__,  # type: ignore[attr-defined]  # casadi's __init__.pyi omits __version__
        "compiler": [ccompile.compiler(), *COMPILER_FLAGS],
        "robot": robot.to_dict(),
        "motor": spec.motor.to_dict(),
        "knots": int(spec.knots),
        "objective": spec.objective,
        "with_clearance": bool(spec.with_clearance),
        "ipopt": {k: ipopt_options[k] for k in sorted(ipopt_options)},
        "bar_radius": bar_r,
        "hand": gap.hand,
        "capsules": [[c.geom, c.link, c.s0, c.s1, c.radius, c.offset] for c in caps],
        "pairs": [[c.geom, bar] for c, bar in pairs],
        "dock_time_s": float(spec.dock_time_s),
    }
    if not toolchain:
        del desc["casadi"], desc["compiler"]
    h = hashlib.sha256(json.dumps(desc, sort_keys=True, default=repr).encode())
    for path in _sources():
        h.update(path.read_bytes())
    return h.hexdigest()[:32]


def _compile(c_file: Path, so_file: Path) -> None:
    ccompile.compile_shared(c_file, so_file, COMPILER_FLAGS, "the solver cache")


def store(key: str, functions: SolverFunctions) -> Path:
    """Generate C for ``functions`` (built in memory), compile it and write the entry ``key``."""
    path = cache_root() / key
    with cache_entry(path) as tmp:  # another process's entry of this key, published first, is kept
        cwd = os.getcwd()
        try:  # CasADi writes generated files into the working directory
            os.chdir(tmp)
            functions.solvers["solver"].generate_dependencies("nlp.c")
            cg = ca.CodeGenerator("aux.c")
            for fn in (functions.envelope, functions.effort, functions.torques):
                cg.add(fn)
            cg.generate()
        finally:
            os.chdir(cwd)
        _compile(tmp / "nlp.c", tmp / "nlp.so")
        _compile(tmp / "aux.c", tmp / "aux.so")
        for name in ("nlp.c", "aux.c"):
            (tmp / name).unlink()
        np.savez(
            tmp / "meta.npz",
            lbg=functions.lbg,
            ubg=functions.ubg,
            n_x=functions.n_x,
            n_g=functions.n_g,
            clearance_pairs=functions.clearance_pairs,
            key=key,
        )
    return path


def has_entry(key: str) -> bool:
    """Whether an entry ``key`` is on disk (not checked for readability: :func:`load` does)."""
    return (cache_root() / key / "meta.npz").is_file()


def load(key: str, option_sets: dict[str, dict[str, Any]]) -> SolverFunctions | None:
    """The entry ``key`` as solvers (one per name of ``option_sets``, with those IPOPT options:
    :func:`~.problem.solver_option_sets`) and functions, or None if there is none or it is
    unreadable (an unreadable entry is removed, so that it is rebuilt)."""
    path = cache_root() / key
    if not (path / "meta.npz").is_file():
        return None
    try:
        with np.load(path / "meta.npz") as meta:
            if str(meta["key"]) != key:
                raise ValueError("key mismatch")
            lbg, ubg = meta["lbg"], meta["ubg"]
            n_x, n_g, pairs = int(meta["n_x"]), int(meta["n_g"]), int(meta["clearance_pairs"])
        nlp_so = str(path / "nlp.so")
        solvers = {name: ca.nlpsol(f"swing_{name}", "ipopt", nlp_so, o) for name, o in option_sets.items()}
        aux = {name: ca.external(name, str(path / "aux.so")) for name in AUX_FUNCTIONS}
        if solvers["solver"].size1_in("x0") != n_x or lbg.size != n_g or aux["u"].size1_in(0) != n_x:
            raise ValueError("sizes do not match")
    except Exception:  # noqa: BLE001 - any unreadable entry is rebuilt
        shutil.rmtree(path, ignore_errors=True)
        return None
    return SolverFunctions(solvers, aux["envelope"], aux["effort"], aux["u"], lbg, ubg, n_x, n_g, pairs, path)


#: The background builds this process started (kept so that their Popen objects live on).
_BUILDS: list[subprocess.Popen] = []


def build_marker(key: str) -> Path:
    """The file that says a background build of ``key`` is under way (it holds the pickled
    spec the build works from; :mod:`.compile_worker` removes it when done)."""
    return cache_root() / f".{key}.building"


def _fresh(marker: Path) -> bool:
    try:
        return time.time() - marker.stat().st_mtime < BUILD_MARKER_STALE_S
    except FileNotFoundError:
        return False


def build_in_background(key: str, spec: ProblemSpec) -> bool:
    """Start compiling the entry ``key`` of the problem of ``spec`` in a detached process
    (:mod:`.compile_worker`, at low priority), unless a build (of any key) is under way (its
    marker younger than :data:`BUILD_MARKER_STALE_S`): one at a time. Returns whether one was started. Its failure only
    leaves the cache without the entry (a later problem solves in the virtual machine)."""
    marker = build_marker(key)
    marker.parent.mkdir(parents=True, exist_ok=True)
    if any(_fresh(m) for m in marker.parent.glob(".*.building")):  # one build at a time
        return False
    for _ in range(2):
        try:
            fd = os.open(marker, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o600)
            break
        except FileExistsError:
            try:
                if time.time() - marker.stat().st_mtime < BUILD_MARKER_STALE_S:
                    return False
                marker.unlink()
            except FileNotFoundError:
                pass
    else:
        return False
    with os.fdopen(fd, "wb") as f:
        pickle.dump({"key": key, "spec": spec}, f)
    package_parent = str(Path(__file__).resolve().parents[3])
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(p for p in (package_parent, env.get("PYTHONPATH", "")) if p)
    try:
        _BUILDS.append(
            subprocess.Popen(
                [sys.executable, "-m", "brachiation_mj.planning.collocation.compile_worker", str(marker)],
                stdin=subprocess.DEVNULL,
                stdout=subprocess.DEVNULL,
                stderr=subprocess.DEVNULL,
                cwd=str(marker.parent),
                env=env,
                start_new_session=True,
                close_fds=True,
            )
        )
    except OSError:
        marker.unlink(missing_ok=True)
        return False
    return True


__all__ = [
    "AUX_FUNCTIONS",
    "BUILD_MARKER_STALE_S",
    "COMPILER_FLAGS",
    "FORMAT_VERSION",
    "SOURCE_MODULES",
    "SolverFunctions",
    "build_in_background",
    "build_marker",
    "cache_root",
    "compiler_available",
    "has_entry",
    "load",
    "problem_key",
    "store",
]
