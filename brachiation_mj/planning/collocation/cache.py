"""The built collocation solver kept on disk: generated C, compiled once, loaded in milliseconds.

Building the CasADi graph and IPOPT's derivative functions (Hessian of the Lagrangian,
constraint Jacobian) is most of a cold fixed-T solve. A cache entry holds those functions as
compiled C (``nlp.so`` for IPOPT, ``aux.so`` for the envelope/effort/torque read-outs) and the
constraint bounds (``meta.npz``), in :func:`cache_root` / ``<key>``. The key is a SHA-256 of
everything that shapes the problem: robot and motor parameters, knots, objective, clearance on
or off, IPOPT options, the clearance geometry read from the MJCF, the source of the modules
that state the problem (eq. 2-9, kinematics, clearance, transcription), the CasADi version and
the compiler. An entry is written atomically (a temporary directory renamed into place); an
entry that cannot be read is removed and rebuilt. Nothing is compiled unless asked
(``CollocationProblem(cache="build")``, ``brachiation-mj find --solver-cache build``).

Location: ``$BRACHIATION_MJ_CACHE_DIR`` if set, else ``$XDG_CACHE_HOME/brachiation_mj`` (default
``~/.cache/brachiation_mj``), subfolder ``collocation``.
"""

from __future__ import annotations

import hashlib
import importlib
import json
import os
import shutil
from pathlib import Path
from typing import TYPE_CHECKING, Any

import casadi as ca
import numpy as np

from brachiation_mj import ccompile
from brachiation_mj.atomic import cache_dir
from brachiation_mj.atomic import cache_entry
from brachiation_mj.robot.params import MotorParams, RobotParams

if TYPE_CHECKING:  # pragma: no cover
    from brachiation_mj.planning.collocation.problem import CollocationProblem

#: Bumped whenever the layout of an entry changes.
FORMAT_VERSION: int = 2
#: C compiler command (``$CC`` overrides) and flags. No -ffast-math and no contraction into
#: fused multiply-adds: the compiled functions evaluate the same IEEE operations as CasADi's
#: virtual machine, at any -O level. -O2 against -O1: two default-atlas lines solved side by
#: side at the same moment gave bit-identical results with 5.7-6.7 % less CPU an iteration, for
#: 8.5 s of compiling against 7.5 s, once a machine; -O3 was no faster than -O2 (10.6 s).
COMPILER_FLAGS: tuple[str, ...] = ("-O2", "-ffp-contract=off", "-fPIC", "-shared")
#: The functions of ``aux.so``.
AUX_FUNCTIONS: tuple[str, ...] = ("envelope", "effort", "u")


def cache_root() -> Path:
    """The directory of the collocation entries (not created here)."""
    return cache_dir("collocation")


def _compiler() -> str:
    return ccompile.compiler()


def _sources() -> list[Path]:
    """The modules whose text shapes the problem (a change there invalidates every entry)."""
    names = ("planning.collocation.problem", "planning.collocation.symbolic", "planning.gaps",
             "planning.collocation.clearance", "robot.dynamics", "robot.kinematics", "robot.motor",
             "robot.params")
    return [Path(importlib.import_module(f"brachiation_mj.{n}").__file__) for n in names]


def compiler_available() -> bool:
    """Whether the C compiler (``$CC``, else ``cc``) is on the PATH."""
    return ccompile.compiler_available()


def problem_key(robot: RobotParams, motor: MotorParams, knots: int, objective: str,
                with_clearance: bool, ipopt_options: dict[str, Any], gap=None,
                dock_time_s: float = 0.06, pairs=None) -> str:
    """The SHA-256 (hex) naming the entry of this problem (see the module docstring). The
    bars' positions are parameters of the built problem, not part of the key: the gap enters
    through its hand and its clearance pairs (``pairs``, default :func:`.clearance.pair_set`)."""
    from brachiation_mj.planning.collocation.clearance import clearance_geometry, pair_set, resolve_gap

    gap = resolve_gap(robot, gap)
    _, bar_r, caps = clearance_geometry(robot, gap)
    pairs = pair_set(robot, gap) if pairs is None else pairs
    desc = {
        "format": FORMAT_VERSION,
        "casadi": ca.__version__,
        "compiler": [_compiler(), *COMPILER_FLAGS],
        "robot": robot.to_dict(),
        "motor": motor.to_dict(),
        "knots": int(knots),
        "objective": objective,
        "with_clearance": bool(with_clearance),
        "ipopt": {k: ipopt_options[k] for k in sorted(ipopt_options)},
        "bar_radius": bar_r,
        "hand": gap.hand,
        "capsules": [[c.geom, c.link, c.s0, c.s1, c.radius, c.offset] for c in caps],
        "pairs": [[c.geom, bar] for c, bar in pairs],
        "dock_time_s": float(dock_time_s),
    }
    h = hashlib.sha256(json.dumps(desc, sort_keys=True, default=repr).encode())
    for path in _sources():
        h.update(path.read_bytes())
    return h.hexdigest()[:32]


def _compile(c_file: Path, so_file: Path) -> None:
    ccompile.compile_shared(c_file, so_file, COMPILER_FLAGS, "the solver cache")


def store(key: str, prob: CollocationProblem) -> Path:
    """Generate C for ``prob``'s solver functions, compile it and write the entry ``key``."""
    path = cache_root() / key
    with cache_entry(path) as tmp:  # another process's entry of this key, published first, is kept
        cwd = os.getcwd()
        try:  # CasADi writes generated files into the working directory
            os.chdir(tmp)
            prob._solver.generate_dependencies("nlp.c")
            cg = ca.CodeGenerator("aux.c")
            for fn in (prob._env_fn, prob._effort_fn, prob._u_fn):
                cg.add(fn)
            cg.generate()
        finally:
            os.chdir(cwd)
        _compile(tmp / "nlp.c", tmp / "nlp.so")
        _compile(tmp / "aux.c", tmp / "aux.so")
        for name in ("nlp.c", "aux.c"):
            (tmp / name).unlink()
        np.savez(tmp / "meta.npz", lbg=prob._lbg, ubg=prob._ubg, n_x=prob.n_x, n_g=prob.n_g,
                 clearance_pairs=prob.clearance_pairs, key=key)
    return path


def load(key: str, option_sets: dict[str, dict[str, Any]]) -> dict[str, Any] | None:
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
            out: dict[str, Any] = {name: meta[name] for name in ("lbg", "ubg", "n_x", "n_g", "clearance_pairs")}
        nlp_so = str(path / "nlp.so")
        out["solvers"] = {name: ca.nlpsol(f"swing_{name}", "ipopt", nlp_so, o) for name, o in option_sets.items()}
        for name in AUX_FUNCTIONS:
            out[name] = ca.external(name, str(path / "aux.so"))
        if (out["solvers"]["solver"].size1_in("x0") != int(out["n_x"]) or out["lbg"].size != int(out["n_g"])
                or out["u"].size1_in(0) != int(out["n_x"])):
            raise ValueError("sizes do not match")
    except Exception:  # noqa: BLE001 - any unreadable entry is rebuilt
        shutil.rmtree(path, ignore_errors=True)
        return None
    out["path"] = path
    return out


__all__ = ["COMPILER_FLAGS", "FORMAT_VERSION", "cache_root", "compiler_available", "load", "problem_key", "store"]
