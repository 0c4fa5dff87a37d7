"""The longest gap a contact swing crosses: ``brachiation-mj gap``.

A regular ladder of spacing x (m): hand ``hand`` leaves the bar x behind the holding bar and
catches the bar x ahead of it, ``height`` (m) above it (the rear bar level with the holding
bar; ``height`` 0: all bars level). The longest x with a motor-feasible swing (some T, the
least effort, inside the motor envelope; ``collocation``'s meaning of feasible) is found by
continuation along the spacing (:func:`continue_along_spacing`): from the least-effort swing
at the ladder's X0 (``collocation.solve(T="auto")``), each step's swing is solved from the
last feasible one (``collocation.solve_near``: the same branch of local optima); a step whose
swing is infeasible or fails is halved, until the step is below the tolerance. The answer is
the branch's: a longer feasible swing on another branch is not excluded.

Beside it the geometric limit (:func:`geometric_limit`): the spacing beyond which no hanging
posture (:func:`brachiation_mj.robot.postures.hanging_posture`) reaches the front bar, the
arms' stretch l1 + l2 less ``REACH_MARGIN``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from brachiation_mj.checks import check_int, check_number
from brachiation_mj.errors import ParameterError
from brachiation_mj.planning.gaps import check_hand, swing_gap
from brachiation_mj.robot.params import PAPER_ROBOT, RobotParams, bar_spacing
from brachiation_mj.robot.postures import REACH_MARGIN

#: Default spacing tolerance (m): the search stops when its step is below this.
GAP_TOLERANCE_M: float = 1e-3
#: Default first step of the continuation (m).
GAP_STEP_M: float = 0.02
#: Default bound on the swings solved by one search.
GAP_MAX_SOLVES: int = 60

#: One continuation step: the swing at a spacing (m) from the last feasible result, or None
#: where the solve fails (``collocation.solve_near``'s contract).
StepSolver = Callable[[Any, float], Any]


@dataclass(frozen=True)
class GapSearchConfig:
    """A longest-gap search: the swinging ``hand`` (1 or 2), the front bar's ``height_m`` above
    the holding bar, the spacing tolerance and first step (m), the bound on solves and the robot."""

    hand: int = 2
    height_m: float = 0.0
    tolerance_m: float = GAP_TOLERANCE_M
    step_m: float = GAP_STEP_M
    max_solves: int = GAP_MAX_SOLVES
    robot: RobotParams = PAPER_ROBOT

    def __post_init__(self) -> None:
        object.__setattr__(self, "hand", check_hand(self.hand))
        object.__setattr__(self, "height_m", check_number("height", self.height_m))
        object.__setattr__(self, "tolerance_m", check_number("tolerance", self.tolerance_m, low=0.0, low_open=True))
        object.__setattr__(self, "step_m", check_number("step", self.step_m, low=0.0, low_open=True))
        object.__setattr__(self, "max_solves", check_int("max_solves", self.max_solves, low=1))
        if not isinstance(self.robot, RobotParams):
            raise ParameterError(f"robot must be a RobotParams, got {type(self.robot).__name__}")
        geometric_limit(self.hand, self.height_m, self.robot)  # names a height no posture reaches


@dataclass(frozen=True)
class SpacingSearch:
    """What :func:`continue_along_spacing` found: the longest feasible spacing (m) and its
    result, the shortest infeasible one tried (m; None if none was), the solves made."""

    spacing_m: float
    result: Any
    first_infeasible_m: float | None
    solves: int
    tried: tuple[tuple[float, bool], ...] = field(default=())


@dataclass(frozen=True)
class LongestGap:
    """The longest gap of a contact swing (see the module docstring); spacings in m."""

    hand: int
    height_m: float
    spacing_m: float  # the longest regular spacing with a motor-feasible swing
    T_s: float
    effort_n2m2s: float
    envelope_margin_nm: float  # least distance of the swing's torques inside the motor envelope
    first_infeasible_m: float | None  # shortest spacing tried without one (the bracket's top)
    geometric_limit_m: float
    tolerance_m: float
    solves: int
    result: Any = field(default=None, repr=False, compare=False)

    def to_dict(self) -> dict[str, Any]:
        """The figures as JSON-ready values (no trajectory)."""
        return {
            "hand": self.hand,
            "height_m": self.height_m,
            "spacing_m": self.spacing_m,
            "T_s": self.T_s,
            "effort_n2m2s": self.effort_n2m2s,
            "envelope_margin_nm": self.envelope_margin_nm,
            "first_infeasible_m": self.first_infeasible_m,
            "geometric_limit_m": self.geometric_limit_m,
            "tolerance_m": self.tolerance_m,
            "solves": self.solves,
        }


def geometric_limit(hand: Any = 2, height: Any = 0.0, robot: RobotParams = PAPER_ROBOT) -> float:
    """The longest regular spacing (m) at which hanging postures reach both bars, the front one
    ``height`` (m) above the holding bar: sqrt(R^2 - height^2) with R = l1 + l2 - REACH_MARGIN
    (either hand: mirroring swaps l1 and l2). ParameterError naming the height where no
    posture reaches a bar at that height, or for a bad hand or NaN."""
    check_hand(hand)
    height = check_number("height", height)
    reach = robot.l1 + robot.l2 - REACH_MARGIN
    if abs(height) >= reach:
        raise ParameterError(
            f"no hanging posture reaches a bar {height:g} m above the holding bar "
            f"(|height| must be below {reach:.4f} m, the arms' reach)"
        )
    return math.sqrt(reach * reach - height * height)


def check_gap_spacing(spacing: Any, config: GapSearchConfig) -> float:
    """``spacing`` (m) if a hanging posture reaches its gap (:func:`~brachiation_mj.planning.gaps.swing_gap`),
    else ParameterError naming it."""
    x = check_number("spacing", spacing, low=0.0, low_open=True)
    swing_gap(config.hand, (x, x), (0.0, config.height_m), config.robot)
    return x


def continue_along_spacing(
    start_m: float, start: Any, step: StepSolver, limit_m: float, config: GapSearchConfig
) -> SpacingSearch:
    """From the feasible swing ``start`` at ``start_m`` (m), the longest spacing the branch keeps
    feasible: try the last feasible spacing plus the step (at most ``limit_m``, and at most half
    way to the shortest infeasible spacing tried) with ``step(last_feasible_result, x)``; a
    feasible result is kept and the search goes on, an infeasible one or None halves the step.
    Stops when the feasible and infeasible spacings are within ``config.tolerance_m``, at
    ``limit_m``, or after ``config.max_solves`` solves."""
    best_x, best = start_m, start
    bad: float | None = None
    h = config.step_m
    solves = 0
    tried: list[tuple[float, bool]] = []
    while solves < config.max_solves:
        if bad is not None and bad - best_x <= config.tolerance_m:
            break
        h_now = h if bad is None else min(h, (bad - best_x) / 2.0)
        x = min(best_x + h_now, limit_m)
        if x <= best_x:
            break
        r = step(best, x)
        solves += 1
        ok = r is not None and bool(r.feasible)
        tried.append((x, ok))
        if ok:
            best_x, best = x, r
            if x >= limit_m:
                break
        else:
            bad = x
            h = h_now / 2.0
    return SpacingSearch(best_x, best, bad, solves, tuple(tried))


def longest_gap(config: GapSearchConfig | None = None, **overrides: Any) -> LongestGap:
    """The longest contact-swing gap for ``config`` (a :class:`GapSearchConfig`; ``overrides``:
    its field names), see the module docstring. ParameterError naming a bad value, or when no
    motor-feasible swing exists at the ladder's X0 (there is no branch to follow)."""
    import dataclasses

    from brachiation_mj.planning import collocation

    cfg = dataclasses.replace(config or GapSearchConfig(), **overrides) if overrides else (config or GapSearchConfig())
    limit = geometric_limit(cfg.hand, cfg.height_m, cfg.robot)
    x0 = bar_spacing(cfg.robot)
    height = (0.0, cfg.height_m)
    check_gap_spacing(x0, cfg)
    start = collocation.solve(T="auto", robot=cfg.robot, hand=cfg.hand, spacing=(x0, x0), height=height)
    if not start.feasible:
        raise ParameterError(
            f"no motor-feasible swing of hand {cfg.hand} at the ladder's spacing {x0:.4f} m with the "
            f"front bar {cfg.height_m:g} m higher: no branch to follow"
        )

    def step(last: Any, x: float) -> Any:
        return collocation.solve_near(last.trajectory, robot=cfg.robot, hand=cfg.hand, spacing=(x, x), height=height)

    found = continue_along_spacing(x0, start, step, limit * (1.0 - 1e-9), cfg)
    r = found.result
    return LongestGap(
        hand=cfg.hand,
        height_m=cfg.height_m,
        spacing_m=found.spacing_m,
        T_s=float(r.T),
        effort_n2m2s=float(r.effort_n2m2s),
        envelope_margin_nm=float(r.envelope_margin_min_nm),
        first_infeasible_m=found.first_infeasible_m,
        geometric_limit_m=limit,
        tolerance_m=cfg.tolerance_m,
        solves=found.solves + 1,
        result=r,
    )


def format_longest_gap(gap: LongestGap) -> str:
    """A few readable lines of :class:`LongestGap`."""
    where = "bars level" if gap.height_m == 0.0 else f"front bar {gap.height_m * 100:+.1f} cm"
    bracket = (
        f" (the branch is infeasible at {gap.first_infeasible_m:.4f} m)" if gap.first_infeasible_m is not None else ""
    )
    return "\n".join(
        [
            f"hand {gap.hand}, {where}: longest gap {gap.spacing_m:.4f} m (to {gap.tolerance_m * 1000:g} mm){bracket}",
            f"  swing T {gap.T_s:.3f} s, effort {gap.effort_n2m2s:.4g} N^2 m^2 s, "
            f"envelope margin {gap.envelope_margin_nm:.4f} N m ({gap.solves} solves)",
            f"  geometric limit (no hanging posture beyond): {gap.geometric_limit_m:.4f} m",
        ]
    )


__all__ = [
    "GAP_MAX_SOLVES",
    "GAP_STEP_M",
    "GAP_TOLERANCE_M",
    "GapSearchConfig",
    "LongestGap",
    "SpacingSearch",
    "StepSolver",
    "check_gap_spacing",
    "continue_along_spacing",
    "format_longest_gap",
    "geometric_limit",
    "longest_gap",
]
