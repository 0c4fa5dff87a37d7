"""The entry point :func:`solve`: a swing at a fixed T (:mod:`.fixed_time`), or with
``T="auto"`` the least-effort T and its feasible window (:mod:`.window`)."""

from __future__ import annotations

import time
from typing import Any

from brachiation_mj.checks import Progress
from brachiation_mj.planning.collocation.branch import window_result
from brachiation_mj.planning.collocation.fixed_time import solve_fixed
from brachiation_mj.planning.collocation.result import CollocationResult
from brachiation_mj.planning.collocation.swing_problem import swing_problem
from brachiation_mj.planning.swing_options import (
    SwingOptions,
    check_swing_time,
    progress_notes,
)
from brachiation_mj.robot.params import SWING_TIME


def solve(
    T: float | str = SWING_TIME,
    options: SwingOptions | None = None,
    *,
    progress: Progress | None = None,
    **overrides: Any,
) -> CollocationResult:
    """The least-effort motor-feasible swing at ``T`` (s), or with ``T="auto"`` the least-effort T.

    ``options`` (a :class:`~brachiation_mj.planning.swing_options.SwingOptions`) and
    ``overrides`` (its field names, e.g.
    ``solve(T="auto", hand=1, spacing=0.26)``): ``hand`` 2 (the paper's swing, link 1 holds)
    or 1 (the mirrored robot, link 2 holds: the result's trajectory is in
    ``robot.mirrored()``'s angles, its metadata says so); ``spacing`` (m) the distance to the
    rear and front bars (a number or (rear, front); None: the ladder's X0 = 2 l1 sin 25 deg),
    ``height`` (m) theirs above the holding bar, ``tilt`` (rad) the body's turn from the
    vertical at (start, end); postures from :mod:`brachiation_mj.planning.gaps`.
    ``dock_time_s``: the docking phase (hand slower than 0.1 m/s) of a 0.7 s swing, scaled
    with T (0: no docking).

    Fixed T (:func:`~.fixed_time.solve_fixed`): solved on the problem's branch
    (:mod:`.branch`: the window search's solutions, and for the paper's robot at the default
    options the answers on a 10 ms grid of T, shipped with the package): inside the window from
    its known solutions nearest T, else also from the quintic and ``guesses`` starting guesses
    (seeded by ``seed``); where no swing passes the verdict, the least envelope violation
    reachable is measured from the same starts and the branch's least-slack solutions, and the
    result is marked infeasible (its trajectory is the least-violation swing). ``T="auto"``:
    the least effort with T free over ``T_range``, then a warm-started continuation of the
    least slack in T both ways from it and a safeguarded secant and a bisection on the verdict
    at each of the window's edges (to :data:`~.window.WINDOW_TOL`); the optimum's T is rounded
    to whole DT steps (inside the window) and solved once more at that T.
    ``progress(done, total, what)`` (:class:`brachiation_mj.checks.Progress`) is
    called after each stage of the window search and of the multi-start least violation, with
    the number of stages done (total unknown: None) and a message; a fixed-T solve whose swing
    is found by its first solves reports none.
    ``solver_cache`` (:data:`~.problem.CACHE_MODES`) is ``"auto"`` (the default: a compiled
    solver from :mod:`.cache` if there is one, else the virtual machine while one is compiled
    in the background where a C compiler is found), ``"load"``, ``"build"`` (compile and keep
    one on a miss first) or ``"off"``; the result does not depend on it.
    """
    start = time.perf_counter()
    sp = swing_problem(options, **overrides)
    prob, margin, seed, guesses, T_range = sp
    note = progress_notes(progress)
    if isinstance(T, str) and T.strip().lower() == "auto":
        return window_result(prob, margin, seed, guesses, T_range, note, start)
    T = check_swing_time(T)
    return solve_fixed(prob, T, margin, guesses, seed, note, start, T_range)[0]


__all__ = ["solve"]
