"""The branch of a problem: the known solutions a fixed-T solve starts from.

A swing problem (robot, motor, knots, objective, gap, docking, margin) has many local optima
at each T. The window search (:func:`.window.solve_window`) follows one branch of them by
continuation in T from the least-effort swing with T free, and its window is where that
branch is inside the motor envelope. A fixed-T solve that started cold would land on another
branch, or on none, and contradict the window; so it starts from the branch instead.

:func:`branch` is that branch, computed once per problem: the window search's solutions
(the T-free optimum, the least-slack solutions it visited, the motor-feasible least-effort
swings at its edges and its optimum). A fixed-T solve inside the window follows the nearest
least-effort ones to its T (:func:`effort_step`), and where that is not motor-feasible, the
least slack from the nearest least-slack solutions inside the envelope (:func:`slack_step`)
(:func:`branch_solve`). Every least-effort swing of the branch passes the verdict
(:func:`.result.verdict`, after :func:`.played.refine`). The branch depends only on the
problem, so a fixed-T answer does too, whatever was solved before it.

A computed branch is kept for the process and on disk, in :func:`branch_root` / ``<key>.npz``
(:func:`branch_key`: a SHA-256 of the problem's statement, its bars and postures, the margin,
the T range, the seed and guesses, and the text of the modules that state, solve and judge it;
the same on every machine); an entry that cannot be read is computed again, never trusted. The
branches of the paper's robot at the default options (both hands, docking on and off) ship
with the package (:data:`SHIPPED`, in :func:`shipped_root`, written by
``scripts/ship_branches.py``), so that its first solves start from them. A window search on a
known branch (:func:`known_window`) is its stored answer, measured again. A shipped branch
also holds the fixed-T answers (:attr:`Branch.answers`) on the grid :data:`ANSWER_TIMES`,
solved when it was written by the fixed-T solve itself (:func:`.fixed_time.answer_grid`):
a fixed-T solve at one of those T is its stored answer, measured again.
"""

from __future__ import annotations

import hashlib
import json
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from brachiation_mj.atomic import atomic_path, cache_dir
from brachiation_mj.planning.collocation.played import refine
from brachiation_mj.planning.collocation.problem import CollocationProblem
from brachiation_mj.planning.collocation.result import CollocationResult, ScanPoint, measure
from brachiation_mj.planning.collocation.violation import T_STEP, l2_problem, stretched
from brachiation_mj.planning.collocation.window import WindowSolutions, solve_window

#: Step (s) of the continuation of the least slack from a branch solution to another T.
SLACK_STEP: float = 0.005
#: Bumped whenever the layout of an entry, or what this module adds to the window search's
#: solutions (:func:`from_window`), changes.
FORMAT_VERSION: int = 2
#: The modules (under ``brachiation_mj/``) whose text is part of :func:`branch_key`.
BRANCH_MODULES: tuple[str, ...] = (
    "planning/collocation/fixed_time.py",
    "planning/collocation/window.py",
    "planning/collocation/violation.py",
    "planning/collocation/played.py",
    "planning/collocation/result.py",
    "planning/collocation/resample.py",
)

#: The problems whose branches ship with the package: the paper's robot at the default swing
#: options (:class:`~brachiation_mj.planning.swing_options.SwingOptions`) with these overrides.
SHIPPED: tuple[dict[str, Any], ...] = (
    {"hand": 2},
    {"hand": 2, "dock_time_s": 0.0},
    {"hand": 1},
    {"hand": 1, "dock_time_s": 0.0},
)

#: The swing times (s) whose fixed-T answers a shipped branch holds: 0.55 to 0.85 s in 10 ms
#: steps (the paper's 0.7 s among them).
ANSWER_TIMES: tuple[float, ...] = tuple(round(0.55 + 0.01 * k, 2) for k in range(31))

_BRANCHES: dict[str, Branch] = {}


@dataclass(frozen=True)
class Branch:
    """The known solutions of one problem (module doc): ``window`` (s) its feasible window
    (None if it has none), ``anchor`` the least-effort solution with T free, ``slack`` the
    least-slack solutions (L2 problem) and ``effort`` the motor-feasible least-effort ones, by
    the T they were solved at. Each solution is a dict of
    :meth:`~.problem.CollocationProblem.solve_nlp`'s (``x``, ``lam``, ``T``, ``s``, ...).
    ``answers``: the fixed-T answers known (module doc), by T: the solution behind each (a
    least-effort one where the answer is feasible, ``mode`` ``"effort"``; else the
    least-slack one, ``mode`` ``"slack"``, its ``s`` the least violation)."""

    window: tuple[float, float] | None
    anchor: dict[str, Any] | None
    slack: dict[float, dict[str, Any]]
    effort: dict[float, dict[str, Any]]
    saved_T: float | None = None
    answers: dict[float, dict[str, Any]] = field(default_factory=dict)

    def answer(self, T: float) -> dict[str, Any] | None:
        """The solution behind the known fixed-T answer at ``T`` (s), or None."""
        return next((sol for t, sol in self.answers.items() if abs(t - T) < 1e-9), None)

    def inside(self, T: float) -> bool:
        """Whether ``T`` (s) is in the window (its edges included)."""
        return self.window is not None and self.window[0] - 1e-9 <= T <= self.window[1] + 1e-9

    def nearest_effort(self, T: float, n: int = 2) -> list[dict[str, Any]]:
        """The ``n`` least-effort solutions nearest ``T`` (s) in T, nearest first."""
        return [self.effort[t] for t in sorted(self.effort, key=lambda t: (abs(t - T), t))[:n]]

    def nearest_slack(self, T: float, n: int = 3, inside: bool = True) -> list[dict[str, Any]]:
        """The ``n`` least-slack solutions nearest ``T`` (s), nearest first; only those inside
        the envelope (s <= 0) if ``inside``."""
        ts = [t for t, s in self.slack.items() if s["success"] and (s["s"] <= 0.0 or not inside)]
        return [self.slack[t] for t in sorted(ts, key=lambda t: (abs(t - T), t))[:n]]


def effort_step(prob: CollocationProblem, sol: dict[str, Any], T: float, margin: float) -> dict[str, Any]:
    """The least effort at ``T`` (s) from the least-effort solution ``sol`` (another T),
    stretched to ``T`` with its multipliers and backoff, in steps of at most :data:`T_STEP`
    (each warm, cold again from the same point if the warm solve fails); refined
    (:func:`~.played.refine`). Returns the last step's solution (``success`` False, or its T
    not ``T``, if a step failed)."""
    n = max(1, int(math.ceil(abs(T - sol["T"]) / T_STEP - 1e-9)))
    for Tc in np.linspace(sol["T"], T, n + 1)[1:]:
        Tc = float(T if abs(Tc - T) < 1e-12 else Tc)
        x0 = stretched(prob, sol["x"], Tc)
        nxt = prob.solve_nlp(
            (Tc, Tc), x0, margin=margin, mode="effort", lam=sol["lam"], warm=True, backoff=sol.get("backoff")
        )
        if not nxt["success"]:
            nxt = prob.solve_nlp((Tc, Tc), x0, margin=margin, mode="effort")
        if not nxt["success"]:
            return nxt if Tc == T else {**sol, "success": False}
        sol = nxt
    return refine(prob, sol, margin)


def slack_step(prob: CollocationProblem, sol: dict[str, Any], T: float, margin: float) -> dict[str, Any]:
    """The least slack at ``T`` (s) followed from the least-slack solution ``sol`` (L2 problem
    ``prob``, another T) in steps of at most :data:`SLACK_STEP`, each warm; the last step's
    solution (``success`` False if a step failed)."""
    n = max(1, int(math.ceil(abs(T - sol["T"]) / SLACK_STEP - 1e-9)))
    for Tc in np.linspace(sol["T"], T, n + 1)[1:]:
        Tc = float(T if abs(Tc - T) < 1e-12 else Tc)
        x0 = stretched(prob, sol["x"], Tc)
        nxt = prob.solve_nlp((Tc, Tc), x0, margin=margin, mode="slack", lam=sol["lam"], warm=True)
        if not nxt["success"]:
            nxt = prob.solve_nlp((Tc, Tc), x0, margin=margin, mode="slack")
        if not nxt["success"]:
            return nxt
        sol = nxt
    return sol


def effort_from_slack(prob: CollocationProblem, sol: dict[str, Any], margin: float) -> dict[str, Any] | None:
    """The least effort of ``prob`` at the T of the least-slack solution ``sol`` (inside the
    envelope), started from its trajectory; refined. None if ``sol`` is outside the envelope."""
    if not (sol["success"] and sol["s"] <= 0.0):
        return None
    T = sol["T"]
    eff = prob.solve_nlp((T, T), prob.pack(sol["q"], sol["qd"], sol["qdd"], T), margin=margin, mode="effort")
    return refine(prob, eff, margin)


def feasible(prob: CollocationProblem, sol: dict[str, Any] | None, T: float, margin: float) -> bool:
    """Whether ``sol`` is a converged solution at ``T`` (s) that passes the verdict."""
    return bool(
        sol is not None and sol["success"] and abs(sol["T"] - T) < 1e-9 and measure(prob, sol, margin, 0.0).feasible
    )


def branch_solve(prob: CollocationProblem, known: Branch, T: float, margin: float) -> dict[str, Any] | None:
    """The least-effort motor-feasible swing at ``T`` (s) reached from ``known``: from its two
    nearest least-effort swings (:func:`effort_step`), else from its three nearest least-slack
    solutions inside the envelope (:func:`slack_step`, then :func:`effort_from_slack`); the one
    of least effort among the first that pass. None if none does."""
    found = [
        s for s in (effort_step(prob, e, T, margin) for e in known.nearest_effort(T)) if feasible(prob, s, T, margin)
    ]
    if not found:
        slack_prob = l2_problem(prob)
        for s in known.nearest_slack(T):
            eff = effort_from_slack(prob, slack_step(slack_prob, s, T, margin), margin)
            if feasible(prob, eff, T, margin):
                found.append(eff)  # type: ignore[arg-type]
                break
    return min(found, key=lambda s: s["effort_objective"]) if found else None


def from_window(prob: CollocationProblem, found: WindowSolutions, margin: float) -> Branch:
    """The branch of ``prob`` from its window search's solutions ``found``: those, and the
    T-free optimum among the least-effort ones where it passes the verdict."""
    branch = Branch(found.window, found.anchor, dict(found.slack), dict(found.effort), found.saved_T)
    if found.window is not None and found.anchor is not None:
        anchor = refine(prob, found.anchor, margin)
        if feasible(prob, anchor, anchor["T"], margin):
            branch.effort[anchor["T"]] = anchor
    return branch


def compute(
    prob: CollocationProblem,
    margin: float,
    seed: int,
    guesses: int,
    T_range: tuple[float, float],
    note: Callable[[str], None],
) -> Branch:
    """The branch of ``prob`` (module doc), by its window search (:func:`from_window`)."""
    return from_window(prob, solve_window(prob, margin, seed, guesses, T_range, note, 0.0)[1], margin)


def branch_root() -> Path:
    """The directory of the branches kept on disk (not created here)."""
    return cache_dir("collocation") / "branches"


def shipped_root() -> Path:
    """The directory of the branches that ship with the package."""
    return Path(__file__).resolve().parent / "branches"


def branch_key(prob: CollocationProblem, margin: float, T_range: tuple[float, float], seed: int, guesses: int) -> str:
    """The SHA-256 (hex, 32) naming ``prob``'s branch (module doc)."""
    desc = {
        "format": FORMAT_VERSION,
        "problem": prob.statement_key,
        "bars": [float(v) for v in prob.bar_params],
        "q_start": [float(v) for v in prob.q_start],
        "q_end": [float(v) for v in prob.q_end],
        "margin": float(margin),
        "T_range": [float(v) for v in T_range],
        "seed": int(seed),
        "guesses": int(guesses),
    }
    h = hashlib.sha256(json.dumps(desc, sort_keys=True).encode())
    package = Path(__file__).resolve().parents[2]
    for name in BRANCH_MODULES:
        h.update((package / name).read_bytes())
    return h.hexdigest()[:32]


def _pack(sols: dict[float, dict[str, Any]], kind: str) -> dict[str, np.ndarray]:
    ts = sorted(sols)
    if not ts:
        return {f"{kind}_T": np.zeros(0)}
    out = {
        f"{kind}_T": np.array(ts),
        f"{kind}_x": np.stack([sols[t]["x"] for t in ts]),
        f"{kind}_lam_x": np.stack([sols[t]["lam"][0] for t in ts]),
        f"{kind}_lam_g": np.stack([sols[t]["lam"][1] for t in ts]),
        f"{kind}_status": np.array([sols[t]["status"] for t in ts]),
    }
    if all(sols[t].get("backoff") is not None for t in ts) and kind not in ("slack", "answer_slack"):
        out[f"{kind}_backoff"] = np.stack([np.asarray(sols[t]["backoff"]) for t in ts])
    return out


def save(path: Path, branch: Branch) -> None:
    """Write ``branch`` to ``path`` (``.npz``, atomically)."""
    arrays = {
        "format": np.array(FORMAT_VERSION),
        "window": np.array(branch.window if branch.window else [np.nan, np.nan]),
        "saved_T": np.array(np.nan if branch.saved_T is None else branch.saved_T),
    }
    arrays.update(_pack(branch.slack, "slack"))
    arrays.update(_pack(branch.effort, "effort"))
    arrays.update(_pack({} if branch.anchor is None else {branch.anchor["T"]: branch.anchor}, "anchor"))
    for mode in ("effort", "slack"):
        arrays.update(_pack({T: a for T, a in branch.answers.items() if a["mode"] == mode}, f"answer_{mode}"))
    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(path) as tmp, open(tmp, "wb") as f:
        np.savez_compressed(f, **arrays)  # type: ignore[arg-type]  # numpy types its keyword flags only


def _unpack(prob: CollocationProblem, data, kind: str, mode: str) -> dict[float, dict[str, Any]]:
    out: dict[float, dict[str, Any]] = {}
    for i, T in enumerate(data[f"{kind}_T"]):
        x = np.array(data[f"{kind}_x"][i])
        sol = prob.unpack(x)
        e2, e_obj = prob.functions.effort(x)
        sol.update(
            x=x,
            lam=(np.array(data[f"{kind}_lam_x"][i]), np.array(data[f"{kind}_lam_g"][i])),
            status=str(data[f"{kind}_status"][i]),
            success=True,
            iterations=0,
            mode=mode,
            effort_l2=float(e2),
            effort_objective=float(e_obj),
            backoff=np.array(data[f"{kind}_backoff"][i]) if f"{kind}_backoff" in data else prob.backoff(),
        )
        out[float(T)] = sol
    return out


def load(path: Path, prob: CollocationProblem, remove: bool = True) -> Branch | None:
    """The branch at ``path``, or None if there is none or it cannot be read (then removed,
    if ``remove``)."""
    if not path.is_file():
        return None
    try:
        with np.load(path) as data:
            if int(data["format"]) != FORMAT_VERSION:
                raise ValueError("format")
            w = data["window"]
            window = None if np.isnan(w).any() else (float(w[0]), float(w[1]))
            slack = _unpack(l2_problem(prob), data, "slack", "slack")
            effort = _unpack(prob, data, "effort", "effort")
            anchors = _unpack(prob, data, "anchor", "effort")
            answers = _unpack(prob, data, "answer_effort", "effort")
            answers.update(_unpack(l2_problem(prob), data, "answer_slack", "slack"))
            saved = float(data["saved_T"])
        anchor = next(iter(anchors.values()), None)
        return Branch(window, anchor, slack, effort, None if np.isnan(saved) else saved, answers)
    except (OSError, ValueError, KeyError):
        if remove:
            path.unlink(missing_ok=True)
        return None


def known(
    prob: CollocationProblem, margin: float, seed: int, guesses: int, T_range: tuple[float, float]
) -> Branch | None:
    """The branch of ``prob`` if it is known without computing it: kept for the process, on
    disk, or shipped with the package; else None."""
    key = branch_key(prob, margin, T_range, seed, guesses)
    if key not in _BRANCHES:
        found = load(branch_root() / f"{key}.npz", prob)
        if found is None:
            found = load(shipped_root() / f"{key}.npz", prob, remove=False)
        if found is None:
            return None
        _BRANCHES[key] = found
    return _BRANCHES[key]


def keep(prob: CollocationProblem, key: str, found: Branch) -> Branch:
    """Keep ``found`` as the branch ``key`` of ``prob`` for the process and on disk (for the
    process only where the cache cannot be written)."""
    try:
        save(branch_root() / f"{key}.npz", found)
    except OSError:
        pass
    _BRANCHES[key] = found
    return found


def branch(
    prob: CollocationProblem,
    margin: float,
    seed: int,
    guesses: int,
    T_range: tuple[float, float],
    note: Callable[[str], None] = lambda _m: None,
) -> Branch:
    """The branch of ``prob`` with ``margin`` over ``T_range`` (module doc): kept for the
    process, read from disk or the package (:func:`known`), or computed (:func:`compute`) and
    kept (:func:`keep`)."""
    found = known(prob, margin, seed, guesses, T_range)
    if found is None:
        found = keep(
            prob, branch_key(prob, margin, T_range, seed, guesses), compute(prob, margin, seed, guesses, T_range, note)
        )
    return found


def window_result(
    prob: CollocationProblem,
    margin: float,
    seed: int,
    guesses: int,
    T_range: tuple[float, float],
    note: Callable[[str], None],
    start: float,
) -> CollocationResult:
    """The window search's answer on ``prob`` (``solve(T="auto")``): from the known branch
    (:func:`known_window`), else solved (:func:`~.window.solve_window`) and its branch kept."""
    stored = known_window(prob, margin, seed, guesses, T_range, start)
    if stored is not None:
        return stored
    res, found = solve_window(prob, margin, seed, guesses, T_range, note, start)
    keep(prob, branch_key(prob, margin, T_range, seed, guesses), from_window(prob, found, margin))
    return res


def known_window(
    prob: CollocationProblem, margin: float, seed: int, guesses: int, T_range: tuple[float, float], start: float
) -> CollocationResult | None:
    """The window search's answer (:func:`~.window.solve_window`) from the known branch of
    ``prob`` (:func:`known`), its least-effort swing measured again (``start``: the
    :func:`time.perf_counter` the wall time counts from); None if the branch is not known or
    has no motor-feasible optimum."""
    found = known(prob, margin, seed, guesses, T_range)
    if found is None or found.saved_T is None or found.saved_T not in found.effort or found.anchor is None:
        return None
    scan = tuple(
        ScanPoint(T, float(s["s"]) if s["success"] else math.inf, s["status"]) for T, s in sorted(found.slack.items())
    )
    return measure(
        prob,
        found.effort[found.saved_T],
        margin,
        time.perf_counter() - start,
        window_s=found.window,
        least_effort_T_s=float(found.anchor["T"]),
        scan=scan,
    )


def remember(
    prob: CollocationProblem,
    margin: float,
    seed: int,
    guesses: int,
    T_range: tuple[float, float],
    known: Branch,
) -> None:
    """Keep ``known`` (e.g. computed by another process and passed on) as the branch of
    ``prob`` with these arguments for this process, unless one is kept already; then
    :func:`branch` with the same arguments returns it without reading the disk or solving."""
    _BRANCHES.setdefault(branch_key(prob, margin, T_range, seed, guesses), known)


__all__ = [
    "ANSWER_TIMES",
    "BRANCH_MODULES",
    "FORMAT_VERSION",
    "SHIPPED",
    "SLACK_STEP",
    "Branch",
    "branch",
    "branch_key",
    "branch_root",
    "from_window",
    "keep",
    "window_result",
    "known",
    "known_window",
    "shipped_root",
    "branch_solve",
    "compute",
    "effort_from_slack",
    "effort_step",
    "feasible",
    "load",
    "remember",
    "save",
    "slack_step",
]
