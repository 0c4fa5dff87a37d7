"""A line of the atlas: the swings of one problem at many T, on the problem's branch.

A line is one problem (hand, gap, robot, motor, docking, margin) at each T of a run. Its
verdicts are those of a fixed-T solve (:func:`~.fixed_time.solve_fixed`) at each T, reached
more cheaply from each point's neighbours along T:

1. :func:`line_start`: the problem's branch (:func:`~.branch.branch`, the window search's
   solutions, shared with ``solve(T)`` and ``solve("auto")`` of the same problem and kept on
   disk), its window and its anchor (the least-effort swing with T free).
2. :func:`solve_line_run`, each of the two runs outward from the anchor's T (``"up"`` and
   ``"down"``, :data:`LINE_PARTS`), point by point (:func:`walk`):

   - inside the window: from the neighbour's motor-feasible swing, followed to T
     (:func:`~.branch.effort_step`), else from the branch's known solutions nearest T
     (:func:`~.branch.branch_solve`, the fixed-T solve's first step);
   - where that gives no swing that passes the verdict, and outside the window: the least
     envelope slack, followed from the neighbour's least-slack solution (or from the
     branch's nearest one) to T (:func:`~.branch.slack_step`; cold from the quintic guess if
     that fails). Where it is inside the envelope at the collocation points (slack <= 0), the
     least effort from the neighbour's swing and from it; else the point is infeasible with
     that least violation (a least-effort solve where the slack is > 0 could not pass, and
     would fail only at its iteration limit).

3. The second pass (:func:`boundary_pass`): every infeasible point next to a feasible one
   (along T; the anchor counts as feasible where it is inside the window) or inside the
   window is solved again, from its feasible neighbours and then by the fixed-T solve with
   its own starts (:func:`~.fixed_time.solve_fixed`, ``guesses`` of them); a point found
   feasible there makes its other neighbour a candidate, until none is left.

Each point is judged by :func:`~.result.verdict` (after :func:`~.played.refine`), as every
swing is, and measured as :func:`~.search.solve` measures it. The two runs depend only on the
line's start, so they can run apart (the sweep runs them as two tasks, side by side) and
give what :func:`solve_line` gives.
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass, field
from typing import Any

from brachiation_mj.checks import Progress, check_int, check_seed, check_T_range, report
from brachiation_mj.errors import ParameterError
from brachiation_mj.planning.collocation.branch import (
    Branch,
    branch,
    branch_solve,
    effort_from_slack,
    effort_step,
    feasible,
    remember,
    slack_step,
)
from brachiation_mj.planning.collocation.fixed_time import solve_fixed
from brachiation_mj.planning.collocation.problem import CollocationProblem
from brachiation_mj.planning.collocation.result import CollocationResult, measure
from brachiation_mj.planning.collocation.sequence import SequencePoint, problem_of, sequence_point
from brachiation_mj.planning.collocation.violation import l2_problem
from brachiation_mj.planning.swing_options import (
    SwingOptions,
    check_dock_time,
    check_knots,
    check_swing_time,
    l2_only,
    swing_options,
)
from brachiation_mj.robot.motor import check_margin

#: The two runs of a line, in the order :func:`solve_line` solves them.
LINE_PARTS: tuple[str, ...] = ("up", "down")


@dataclass(frozen=True)
class LineStart:
    """A line's start (:func:`line_start`), from which its two runs (:func:`solve_line_run`)
    go: the Ts of the line (sorted, without repeats), the problem's branch
    (:class:`~.branch.Branch`: its window, anchor and known solutions), the T (s) the runs
    split at, the wall time (s) of finding the branch (0 if it was kept), and the line's
    options (checked)."""

    Ts: tuple[float, ...]
    known: Branch = field(repr=False)
    split_T: float
    wall_s: float
    options: SwingOptions = field(repr=False)

    @property
    def anchor_feasible(self) -> bool:
        """Whether the T the runs split at is inside the branch's window (the anchor, between
        the two runs' first points, is then a feasible neighbour of both)."""
        return self.known.inside(self.split_T)

    def run(self, part: str) -> list[float]:
        """The Ts of one run: ``"up"``, the Ts at and above :attr:`split_T` in increasing
        order, or ``"down"``, those below it in decreasing order."""
        if part == "up":
            return [T for T in self.Ts if T >= self.split_T - 1e-12]
        if part == "down":
            return [T for T in reversed(self.Ts) if T < self.split_T - 1e-12]
        raise ParameterError(f"part must be 'up' or 'down', got {part!r}")

    def first_part(self) -> str:
        """The run whose first point carries the branch's wall time: ``"up"`` unless it is
        empty."""
        return "up" if self.run("up") else "down"


@dataclass
class LinePoint:
    """One point of a run while it is solved: its T (s), its result, the NLP solutions a
    neighbour starts from (``effort``: the motor-feasible least-effort one, else None;
    ``slack``: the least-slack one, else None), IPOPT iterations, wall time (s), whether
    it was reached from a neighbour or the branch (``warm``) or by the second pass's fixed-T
    solve, and the Ts (s) of the neighbours whose swings it was followed from (``tried``)."""

    T: float
    result: CollocationResult
    effort: dict[str, Any] | None
    slack: dict[str, Any] | None
    iterations: int
    wall_s: float
    warm: bool
    tried: tuple[float, ...] = ()

    @property
    def feasible(self) -> bool:
        """The point's verdict."""
        return self.result.feasible

    def sequence_point(self, keep_result: bool) -> SequencePoint:
        """The point as a :class:`~.sequence.SequencePoint` (with its full result if ``keep_result``)."""
        point = sequence_point(self.result, self.iterations, self.wall_s, self.warm)
        return point if keep_result else dataclasses.replace(point, result=None)


def _its(*sols: dict[str, Any] | None) -> int:
    return sum(int(s.get("iterations", 0)) for s in sols if s is not None)


def walk(prob: CollocationProblem, known: Branch, T: float, prev: LinePoint | None, margin: float) -> LinePoint:
    """The point at ``T`` (s) of a run, reached from its neighbour ``prev`` (None: the first
    point, from the branch ``known`` alone) as step 2 of the module doc says."""
    t0 = time.perf_counter()
    tried: list[dict[str, Any] | None] = []
    followed: list[float] = []

    def passed(sol: dict[str, Any] | None) -> LinePoint | None:
        tried.append(sol)
        if not feasible(prob, sol, T, margin):
            return None
        res = measure(prob, sol, margin, time.perf_counter() - t0)  # type: ignore[arg-type]
        return LinePoint(T, res, sol, None, _its(*tried), time.perf_counter() - t0, True, tuple(followed))

    def from_neighbour() -> LinePoint | None:
        followed.append(prev.T)  # type: ignore[union-attr]
        return passed(effort_step(prob, prev.effort, T, margin))  # type: ignore[union-attr,arg-type]

    from_prev = prev is not None and prev.effort is not None
    if known.inside(T):
        if from_prev:
            out = from_neighbour()
            if out is not None:
                return out
        out = passed(branch_solve(prob, known, T, margin))
        if out is not None:
            return out
    # the least slack first: where it is > 0, no least-effort solve nearby can pass, and one
    # that is tried fails only at its iteration limit
    slack_prob = l2_problem(prob)
    src = prev.slack if prev is not None and prev.slack is not None else None
    if src is None:
        src = next(iter(known.nearest_slack(T, n=1, inside=False)), None)
    slack = slack_step(slack_prob, src, T, margin) if src is not None else None
    tried.append(slack)
    if slack is None or not slack["success"]:
        slack = slack_prob.solve_nlp((T, T), slack_prob.initial_guess(T), margin=margin, mode="slack")
        tried.append(slack)
    if slack["success"] and slack["s"] <= 0.0:
        if from_prev and not known.inside(T):
            out = from_neighbour()
            if out is not None:
                return out
        out = passed(effort_from_slack(prob, slack, margin))
        if out is not None:
            return out
    extra = {"least_violation_nm": float(slack["s"])} if slack["success"] else {}
    res = measure(slack_prob, slack, margin, time.perf_counter() - t0, **extra)
    return LinePoint(
        T, res, None, slack if slack["success"] else None, _its(*tried), time.perf_counter() - t0, True, tuple(followed)
    )


def _violation(p: LinePoint) -> float:
    v = p.result.least_violation_nm
    return math.inf if v is None or not math.isfinite(v) else float(v)


def boundary_pass(
    prob: CollocationProblem,
    known: Branch,
    points: list[LinePoint],
    anchor_feasible: bool,
    opts: SwingOptions,
) -> list[LinePoint]:
    """The second pass of a run (module doc, step 3) over ``points`` (in the run's order;
    ``anchor_feasible``: the anchor before the first point is a feasible neighbour), with the
    fixed-T solve's ``opts.guesses`` starts (``opts.seed``) over ``opts.T_range``. Returns the
    points, those found feasible replaced."""
    points = list(points)
    margin = opts.margin
    checked: set[int] = set()

    def next_to_feasible(i: int) -> bool:
        return (
            (i == 0 and anchor_feasible)
            or (i > 0 and points[i - 1].feasible)
            or (i + 1 < len(points) and points[i + 1].feasible)
        )

    while True:
        todo = [
            i
            for i, p in enumerate(points)
            if not p.feasible and i not in checked and (known.inside(p.T) or next_to_feasible(i))
        ]
        if not todo:
            return points
        i = todo[0]
        checked.add(i)
        T = points[i].T
        t0 = time.perf_counter()
        found: LinePoint | None = None
        # from a feasible neighbour not followed yet, unless the point's least slack is > 0
        # (then no least-effort solve nearby passes, and one fails only at its iteration limit)
        lv = points[i].result.least_violation_nm
        if lv is None or not lv > 0.0:
            for j in (i - 1, i + 1):
                if 0 <= j < len(points) and points[j].effort is not None and points[j].T not in points[i].tried:
                    step = effort_step(prob, points[j].effort, T, margin)  # type: ignore[arg-type]
                    if feasible(prob, step, T, margin):
                        res = measure(prob, step, margin, time.perf_counter() - t0)
                        found = LinePoint(T, res, step, None, _its(step), time.perf_counter() - t0, True)
                        break
        if found is None:
            res, sol = solve_fixed(prob, T, margin, opts.guesses, opts.seed, lambda _m: None, t0, opts.T_range)
            wall = time.perf_counter() - t0
            old = points[i]
            if not res.feasible:  # still infeasible: the lesser of the two least violations
                lower = _violation(LinePoint(T, res, None, None, 0, 0.0, False)) < _violation(old)
                points[i] = LinePoint(
                    T,
                    res if lower else old.result,
                    None,
                    sol if lower else old.slack,
                    old.iterations + res.iterations,
                    old.wall_s + wall,
                    False if lower else old.warm,
                )
                continue
            found = LinePoint(T, res, sol, None, res.iterations, wall, False)
        old = points[i]
        found.iterations += old.iterations
        found.wall_s += old.wall_s
        points[i] = found


def line_start(Ts, options: SwingOptions | None = None, **overrides: Any) -> LineStart:
    """Step 1 of :func:`solve_line`: the problem's branch over the options' ``T_range``
    (:func:`~.branch.branch`, with their ``seed`` and ``guesses``) and the T the runs split
    at (the anchor's, the least-effort swing with T free; the lowest T where the problem has
    none). Arguments as :func:`solve_line`."""
    try:
        Ts = sorted({check_swing_time(T) for T in Ts})
    except TypeError as exc:
        raise ParameterError(f"Ts must be a sequence of swing times (s), got {Ts!r}") from exc
    if not Ts:
        raise ParameterError("Ts must hold at least one swing time, got none")
    opts = l2_only(swing_options(options, overrides), "line_start")
    opts = opts.replace(
        margin=check_margin(opts.margin),
        knots=check_knots(opts.knots),
        dock_time_s=check_dock_time(opts.dock_time_s),
        seed=check_seed("seed", opts.seed),
        guesses=check_int("guesses", opts.guesses, low=1),
        T_range=check_T_range(opts.T_range),
    )
    prob = problem_of(opts)
    t0 = time.perf_counter()
    known = branch(prob, opts.margin, opts.seed, opts.guesses, opts.T_range)
    split = float(known.anchor["T"]) if known.anchor is not None else Ts[0]
    return LineStart(tuple(Ts), known, split, time.perf_counter() - t0, opts)


def solve_line_run(
    start: LineStart, part: str, *, keep_results: bool = False, progress: Progress | None = None
) -> list[SequencePoint]:
    """Step 2 and 3 of :func:`solve_line`, one run: the Ts of ``start.run(part)``, in that
    order, each from its neighbour (:func:`walk`), then the second pass
    (:func:`boundary_pass`). The first run with points (:meth:`LineStart.first_part`) counts
    the branch's wall time in its first point. ``progress(done, total, what)`` after each
    point of the first pass."""
    run = start.run(part)
    if not run:
        return []
    opts = start.options
    prob = problem_of(opts)
    remember(prob, opts.margin, opts.seed, opts.guesses, opts.T_range, start.known)
    points: list[LinePoint] = []
    for k, T in enumerate(run):
        points.append(walk(prob, start.known, T, points[-1] if points else None, opts.margin))
        report(progress, k + 1, len(run), f"T={T:.3f} s: {'feasible' if points[-1].feasible else 'infeasible'}")
    points = boundary_pass(prob, start.known, points, start.anchor_feasible, opts)
    if part == start.first_part():
        points[0].wall_s += start.wall_s
    return [p.sequence_point(keep_results) for p in points]


def solve_line(
    Ts,
    options: SwingOptions | None = None,
    *,
    keep_results: bool = False,
    progress: Progress | None = None,
    **overrides: Any,
) -> list[SequencePoint]:
    """The swings of one line of the atlas (fixed hand, gap, robot and motor) at each T (s)
    of ``Ts``, with the verdicts of the fixed-T solve (module doc): :func:`line_start`, then
    both runs (:func:`solve_line_run`). ``options`` (a
    :class:`~brachiation_mj.planning.swing_options.SwingOptions`) and ``overrides`` (its field
    names) as :func:`~.search.solve`'s (the L2 problem); ``seed`` and ``guesses`` are those of
    the branch and of the second pass's fixed-T solves. ``keep_results``: keep each point's
    full result in ``SequencePoint.result``. ``progress(done, total, what)`` after each point of
    the first pass. Returned in the order of ``Ts`` (sorted, without repeats)."""
    start = line_start(Ts, options, **overrides)
    done = 0

    def relay(_done: int, _total: int | None, what: str) -> None:
        nonlocal done
        done += 1
        report(progress, done, len(start.Ts), what)

    by_T: dict[float, SequencePoint] = {}
    for part in LINE_PARTS:
        by_T.update(zip(start.run(part), solve_line_run(start, part, keep_results=keep_results, progress=relay)))
    return [by_T[T] for T in start.Ts]


__all__ = [
    "LINE_PARTS",
    "LineStart",
    "LinePoint",
    "boundary_pass",
    "line_start",
    "solve_line",
    "solve_line_run",
    "walk",
]
