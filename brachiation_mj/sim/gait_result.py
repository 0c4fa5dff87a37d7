"""The results of a ladder traversal by the gait: per swing and for the run, and over episodes.

:class:`GaitResult` is one run of :func:`brachiation_mj.sim.gait.run_gait`: its
:class:`~brachiation_mj.sim.traversal.TraversalOutcome` (every swing), the plans tracked, the
times, and the report's figures; :class:`GaitEvaluation` is seeded episodes of it.

**Energy** (:mod:`brachiation_mj.sim.energy`): per swing the electrical energy both motors draw
from the supply (V I dt, copper losses included, no regeneration) and their positive
mechanical work, from the hand's letting go to its catch; for the traversal, the electrical
energy of the whole run (dwells included) and the cost of transport E / (m g d), d the
distance from bar 1 to the front bar held, m the robot's mass.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from brachiation_mj.sim import scenario as sc
from brachiation_mj.sim.energy import cost_of_transport
from brachiation_mj.sim.swing_plans import SwingPlan
from brachiation_mj.sim.traversal import TraversalOutcome

#: Cost of transport of the hardware robots, as their papers report it.
RICMONK_COST_OF_TRANSPORT: float = 0.276
ACROMONK_COST_OF_TRANSPORT: float = 0.336


@dataclass(frozen=True)
class GaitResult:
    """A traversal run by the gait: its outcome, the plans and the figures of the report."""

    bars: int
    outcome: TraversalOutcome
    plans: tuple[SwingPlan, ...]  # one per started swing
    controller: str
    seed: int
    wall_time_s: float
    sim_time_s: float
    cpu_time_s: float  # this process's CPU time for the run (planner included)
    robot_mass_kg: float
    g: float
    scenario: sc.Scenario | None = None  # None: the gait's own start noise, the true state
    draw: sc.Draw | None = None  # the episode's model factors (with a scenario)

    @property
    def swings_completed(self) -> int:
        """The number of swings that ended on their bar."""
        return self.outcome.bars_reached

    @property
    def reached_end(self) -> bool:
        """Whether the traversal reached the ladder's last bar."""
        return self.outcome.reached_end

    @property
    def cost_of_transport(self) -> float | None:
        """E / (m g d): electrical energy of the whole run over the distance gained (None if
        no swing was completed)."""
        if self.outcome.distance_m <= 0.0:
            return None
        return cost_of_transport(self.outcome.electrical_energy_j, self.robot_mass_kg, self.outcome.distance_m, self.g)

    @property
    def mechanical_cost_of_transport(self) -> float | None:
        """Positive mechanical work over m g d."""
        if self.outcome.distance_m <= 0.0:
            return None
        return cost_of_transport(self.outcome.positive_work_j, self.robot_mass_kg, self.outcome.distance_m, self.g)

    @property
    def plan_time_s(self) -> float:
        """Wall time (s) spent in the planner (0 when every plan was cached)."""
        return float(sum(p.plan_time_s for p in self.plans))

    @property
    def sim_wall_time_s(self) -> float:
        """Wall time (s) of the run without the planner's."""
        return max(self.wall_time_s - self.plan_time_s, 0.0)

    @property
    def real_time_factor_cpu(self) -> float:
        """Simulated over CPU time, the planner's excluded: the speed on an idle core."""
        cpu = self.cpu_time_s - sum(p.plan_cpu_time_s for p in self.plans)
        return self.sim_time_s / cpu if cpu > 0 else math.inf

    @property
    def real_time_factor(self) -> float:
        """Simulated over wall time, the planner's excluded (plans are cached)."""
        return self.sim_time_s / self.sim_wall_time_s if self.sim_wall_time_s > 0 else math.inf

    def to_dict(self) -> dict:
        """The report as JSON-ready values: each swing's hand, bars, spacing (m), times (s),
        energies (J) and plan, and the traversal's totals."""
        swings = []
        for rec, plan in zip(self.outcome.swings, self.plans):
            swings.append(
                {
                    "hand": rec.hand,
                    "from_bar": rec.from_bar,
                    "to_bar": rec.to_bar,
                    "spacing_m": rec.spacing_m,
                    "height_m": rec.height_m,
                    "tilt_start_rad": plan.tilt_start_rad,
                    "T": plan.T,
                    "effort": plan.effort_n2m2s,
                    "plan_time_s": plan.plan_time_s,
                    "grasp_time_s": rec.grasp_time_s,
                    "impact_speed_mps": rec.impact_speed_mps,
                    "energy_j": rec.energy_j,
                    "positive_work_j": rec.positive_work_j,
                    "tip_distance_m": rec.tip_distance_m,
                    "status": rec.status,
                }
            )
        plan_times = [p.plan_time_s for p in self.plans]
        return {
            "bars": self.bars,
            "swings_completed": self.swings_completed,
            "reached_end": self.reached_end,
            "status": self.outcome.status,
            "message": self.outcome.message,
            "swings": swings,
            "electrical_energy_j": self.outcome.electrical_energy_j,
            "positive_work_j": self.outcome.positive_work_j,
            "distance_m": self.outcome.distance_m,
            "cost_of_transport": self.cost_of_transport,
            "mechanical_cost_of_transport": self.mechanical_cost_of_transport,
            "plan_time_max_s": max(plan_times) if plan_times else 0.0,
            "sim_time_s": self.sim_time_s,
            "wall_time_s": self.wall_time_s,
            "plan_time_total_s": self.plan_time_s,
            "sim_wall_time_s": self.sim_wall_time_s,
            "real_time_factor": self.real_time_factor,
            "cpu_time_s": self.cpu_time_s,
            "real_time_factor_cpu": self.real_time_factor_cpu,
            "controller": self.controller,
            "seed": self.seed,
            **(
                {}
                if self.scenario is None
                else {"scenario_levels": sc.levels_dict(self.scenario), "draw": sc.draw_dict(self.draw)}
            ),
        }


@dataclass(frozen=True)
class GaitEvaluation:
    """``episodes`` seeded traversals (seeds ``seed`` .. ``seed + episodes - 1``)."""

    results: tuple[GaitResult, ...]
    seed: int

    @property
    def episodes(self) -> int:
        """The number of traversals evaluated."""
        return len(self.results)

    @property
    def success_rate(self) -> float:
        """The fraction of traversals that reached the last bar."""
        return sum(r.reached_end for r in self.results) / len(self.results)

    def failures(self) -> dict[str, int]:
        """Failed episodes by status."""
        out: dict[str, int] = {}
        for r in self.results:
            if not r.reached_end:
                out[r.outcome.status] = out.get(r.outcome.status, 0) + 1
        return out

    def to_dict(self) -> dict:
        """The first traversal's report with the evaluation's figures over all of them: the
        episodes, seed, success rate, failures by status and the cost of transport of the
        successful ones."""
        first = self.results[0].to_dict()
        cots = [c for r in self.results if r.reached_end and (c := r.cost_of_transport) is not None]
        return {
            **first,
            "episodes": self.episodes,
            "seed": self.seed,
            "success_rate": self.success_rate,
            "failures": self.failures(),
            "seeds": [self.seed, self.seed + self.episodes - 1],
            "failed_episodes": [failure_dict(k, r) for k, r in enumerate(self.results) if not r.reached_end],
            "cost_of_transport_mean": float(np.mean(cots)) if cots else None,
            "impact_speed_max_mps": max(
                (s.impact_speed_mps for r in self.results for s in r.outcome.swings if s.impact_speed_mps is not None),
                default=None,
            ),
            "tip_distance_max_m": max(
                (s.tip_distance_m for r in self.results for s in r.outcome.swings if s.tip_distance_m is not None),
                default=None,
            ),
            "real_time_factor_min": min(r.real_time_factor for r in self.results),
            "real_time_factor_cpu_min": min(r.real_time_factor_cpu for r in self.results),
            "wall_time_s_total": sum(r.wall_time_s for r in self.results),
        }


def failure_dict(index: int, r: GaitResult) -> dict:
    """A failed episode for the JSON: its index and seed, status and message, the swing it
    failed in (hand, bars, gap) and, with a scenario, its draw."""
    failed = next((s for s in r.outcome.swings if s.status != "grasped"), None)
    out = {
        "index": index,
        "seed": r.seed,
        "status": r.outcome.status,
        "message": r.outcome.message,
        "swings_completed": r.swings_completed,
        "failed_swing": None
        if failed is None
        else {
            "index": failed.index,
            "hand": failed.hand,
            "from_bar": failed.from_bar,
            "to_bar": failed.to_bar,
            "spacing_m": failed.spacing_m,
            "height_m": failed.height_m,
            "rejected_touches": failed.rejected_touches,
        },
    }
    if r.draw is not None:
        out["draw"] = sc.draw_dict(r.draw)
    return out


__all__ = ["ACROMONK_COST_OF_TRANSPORT", "GaitEvaluation", "GaitResult", "RICMONK_COST_OF_TRANSPORT", "failure_dict"]
