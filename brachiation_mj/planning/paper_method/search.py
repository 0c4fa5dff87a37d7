"""The paper's search (section 3): seeded random via points, the best kept, refined locally."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.optimize import minimize

from brachiation_mj.checks import (
    Progress,
    check_choice,
    check_int,
    check_number,
    check_seed,
    report,
)
from brachiation_mj.planning import metrics
from brachiation_mj.planning.metrics import Weights, default_weights
from brachiation_mj.planning.overrides import with_overrides
from brachiation_mj.planning.paper_method.profiles import SPLINE_BCS, THETA2_PROFILES, check_K
from brachiation_mj.planning.paper_method.rollout import RolloutOptions, build_trajectory, rollout
from brachiation_mj.planning.trajectory import Trajectory
from brachiation_mj.robot.params import (
    FINAL_POSTURE,
    PAPER_MOTOR,
    PAPER_ROBOT,
    SWING_TIME,
    MotorParams,
    RobotParams,
    swing_steps,
)

#: Default search box of the via points of theta3 (rad): +-120 deg about zero.
DEFAULT_VIA_BOUNDS: tuple[float, float] = (-math.radians(120.0), math.radians(120.0))


@dataclass
class PaperResult:
    """The chosen swing of the paper's method and its figures of merit (SI units)."""

    trajectory: Trajectory
    via_points_rad: np.ndarray  # (K,) theta3 at via_times[1:-1]
    E1: float
    E2: float
    theta1_end_rad: float  # theta1e
    theta1_end_error_rad: float  # theta1e - theta1f (signed)
    theta1_velocity_end_rad_s: float  # theta1'(T)
    end_velocity_max_abs_rad_s: float  # max |theta_i'(T)|
    start_velocity_max_abs_rad_s: float  # max |theta_i'(0)| (natural spline: theta3'(0) != 0)
    torque_peaks_nm: tuple[float, float]  # max |U2|, max |U3|
    envelope_margin_min_nm: float  # negative = outside the motor envelope
    feasible: bool  # torques inside the envelope at every sample
    effort_n2m2s: float  # integral of U2^2 + U3^2 dt
    wall_time_s: float
    objective: float = math.nan  # E1 + E2
    n_rollouts: int = 0
    info: dict[str, Any] = field(default_factory=dict)

    def summary(self) -> dict[str, Any]:
        """JSON-ready figures (no arrays but the via points): what ``find --json`` prints.
        Keys as in earlier releases (``effort``, ``end_velocity_max_abs``,
        ``start_velocity_max_abs`` carry no unit: N^2 m^2 s, rad/s, rad/s)."""
        return {
            "method": "paper",
            "T": float(self.trajectory.T),
            "feasible": self.feasible,
            "E1": self.E1,
            "E2": self.E2,
            "objective": self.objective,
            "via_points_rad": [float(x) for x in self.via_points_rad],
            "theta1_end_rad": self.theta1_end_rad,
            "theta1_end_error_rad": self.theta1_end_error_rad,
            "theta1_velocity_end_rad_s": self.theta1_velocity_end_rad_s,
            "end_velocity_max_abs": self.end_velocity_max_abs_rad_s,
            "start_velocity_max_abs": self.start_velocity_max_abs_rad_s,
            "torque_peaks_nm": list(self.torque_peaks_nm),
            "envelope_margin_min_nm": self.envelope_margin_min_nm,
            "effort": self.effort_n2m2s,
            "n_rollouts": self.n_rollouts,
            "wall_time_s": self.wall_time_s,
        }

    def to_dict(self) -> dict[str, Any]:
        """:meth:`summary` plus the search record (``info``: seed, starts, weights)."""
        return {**self.summary(), "info": self.info}


def evaluate(trajectory: Trajectory, weights: Weights | None = None) -> dict[str, Any]:
    """Figures of merit of any Trajectory: end errors, torque peaks, envelope margin, effort."""
    tr = trajectory
    margin = metrics.trajectory_envelope_margin_min(tr)
    e1, e2 = metrics.score(tr, weights)
    return {
        "E1": e1,
        "E2": e2,
        "theta1_end": float(tr.q[-1, 0]),
        "theta1_end_error_rad": float(tr.q[-1, 0] - FINAL_POSTURE[0]),
        "theta1_velocity_end": float(tr.qd[-1, 0]),
        "end_velocity_max_abs": float(np.max(np.abs(tr.qd[-1]))),
        "start_velocity_max_abs": float(np.max(np.abs(tr.qd[0]))),
        "torque_peaks": (float(np.max(np.abs(tr.u[:, 0]))), float(np.max(np.abs(tr.u[:, 1])))),
        "envelope_margin_min_nm": margin,
        "feasible": bool(margin >= 0.0),
        "effort": metrics.effort(tr.t, tr.u),
    }


@dataclass(frozen=True)
class SearchOptions:
    """The options of :func:`find`: the profiles' ``theta2_profile`` and ``bc``, ``weights``
    of E1 and E2 (None: :func:`~brachiation_mj.planning.metrics.default_weights`), the via
    points' ``bounds`` (rad), ``seed``, ``n_candidates`` random sets, whether to ``refine`` the
    ``n_starts`` best with SLSQP (at most ``maxiter`` iterations each), the robot and motor."""

    theta2_profile: str = "quintic"
    bc: str = "natural"
    weights: Weights | None = None
    bounds: tuple[float, float] = DEFAULT_VIA_BOUNDS
    seed: int = 0
    n_candidates: int = 4096
    refine: bool = True
    n_starts: int = 3
    maxiter: int = 100
    robot: RobotParams = PAPER_ROBOT
    motor: MotorParams = PAPER_MOTOR


def find(
    T: float = SWING_TIME,
    K: int = 3,
    options: SearchOptions | None = None,
    *,
    progress: Progress | None = None,
    **overrides: Any,
) -> PaperResult:
    """The paper's search: seeded random via points, keep the best, refine locally.

    ``options`` a :class:`SearchOptions`, ``overrides`` its field names (e.g.
    ``find(T, n_candidates=256, seed=3)``).

    ``n_candidates`` via-point sets are drawn by a seeded Latin hypercube in ``bounds``
    (rad, each via point), rolled out in batches; the ``n_starts`` best are each refined with
    SLSQP on E1 + E2 in epigraph form (bounds kept; central-difference gradients, one batch
    of 2K+1 rollouts per evaluation) and the smallest E1 + E2 found is kept.
    ``progress(done, total, what)`` (:class:`brachiation_mj.checks.Progress`) is called with
    the rollouts done and an estimate of the total (refinements assumed ~100 evaluations;
    where they take more, the total grows with what is done).
    """
    t_start = time.perf_counter()
    o = with_overrides(SearchOptions, options, overrides)
    theta2_profile, bc, weights, bounds, seed = o.theta2_profile, o.bc, o.weights, o.bounds, o.seed
    n_candidates, refine, n_starts, maxiter, robot, motor = (
        o.n_candidates,
        o.refine,
        o.n_starts,
        o.maxiter,
        o.robot,
        o.motor,
    )
    swing_steps(T)
    K = check_K(K)
    check_choice("theta2 profile", theta2_profile, THETA2_PROFILES)
    check_choice("spline end condition", bc, SPLINE_BCS)
    n_candidates = check_int("n_candidates", n_candidates, low=1)
    lo = check_number("lower bound", float(bounds[0]))
    hi = check_number("upper bound", float(bounds[1]), low=lo, low_open=True)
    seed = check_seed("seed", seed)
    n_starts = check_int("n_starts", n_starts, low=1)
    maxiter = check_int("maxiter", maxiter, low=1)
    w = weights if weights is not None else default_weights(T, robot, motor)
    opts = RolloutOptions(theta2_profile=theta2_profile, bc=bc, weights=w, robot=robot, motor=motor)
    rng = np.random.default_rng(seed)
    # Latin hypercube: one stratum per candidate in each dimension, strata shuffled per axis.
    strata = np.stack([rng.permutation(n_candidates) for _ in range(K)], axis=1)
    unit = (strata + rng.random((n_candidates, K))) / n_candidates
    cands = lo + (hi - lo) * unit
    n_starts = min(n_starts, n_candidates)
    # An estimate for the progress bar: each refinement is typically about 100 evaluations.
    total = int(n_candidates) + (n_starts * 100 * (2 * K + 1) if refine else 0)
    done = 0
    chunk = 1024
    objective = np.empty(n_candidates)
    for s in range(0, n_candidates, chunk):
        r = rollout(cands[s : s + chunk], T, opts)
        objective[s : s + chunk] = r.objective
        done += r.objective.size
        report(progress, done, total, "random search")
    order = np.argsort(objective)
    best = cands[order[0]].copy()
    best_f = float(objective[order[0]])
    n_rollouts = int(n_candidates)
    opt_info: dict[str, Any] = {"refined": False, "objective_random_search": best_f}
    if refine:
        eps = 1e-6
        steps = np.vstack([np.zeros(K), eps * np.eye(K), -eps * np.eye(K)])
        cache: dict[bytes, tuple] = {}

        def terms(z):
            """E1 and d = Q3 (theta1f - theta1e) with their central-difference gradients."""
            nonlocal done, n_rollouts
            v = np.asarray(z[:K], dtype=float)
            key = v.tobytes()
            if key not in cache:
                r = rollout(v[None, :] + steps, T, opts)
                d = w.Q3 * (qf1 - r.theta1_end_rad)
                grad = lambda f: (f[1 : K + 1] - f[K + 1 :]) / (2.0 * eps)  # noqa: E731
                cache.clear()
                cache[key] = (float(r.E1[0]), grad(r.E1), float(d[0]), grad(d))
                done += r.E1.size
                n_rollouts += r.E1.size
                # the total is an estimate: never report fewer than are done
                report(progress, done, max(total, done), "refinement")
            return cache[key]

        # E1 + |d| in epigraph form: minimize E1 + e subject to e >= d and e >= -d. This is the
        # same score, made smooth for SLSQP (E2 = |d| has a kink exactly where the swing
        # reaches theta1f, which stalls gradient methods on E1 + E2 directly).
        def f(z):
            e1, g1, _, _ = terms(z)
            return e1 + z[K], np.append(g1, 1.0)

        cons = [
            {"type": "ineq", "fun": lambda z: z[K] - terms(z)[2], "jac": lambda z: np.append(-terms(z)[3], 1.0)},
            {"type": "ineq", "fun": lambda z: z[K] + terms(z)[2], "jac": lambda z: np.append(terms(z)[3], 1.0)},
        ]
        qf1 = float(FINAL_POSTURE[0])
        starts = []
        for i in order[:n_starts]:
            z0 = np.append(cands[i], float(objective[i]))
            z0[K] = abs(terms(z0)[2])
            res = minimize(
                f,
                z0,
                jac=True,
                method="SLSQP",
                constraints=cons,
                bounds=[(lo, hi)] * K + [(0.0, None)],
                options={"maxiter": maxiter, "ftol": 1e-10},
            )
            v = np.clip(np.asarray(res.x[:K], dtype=float), lo, hi)
            e1, _, d, _ = terms(v)
            fv = e1 + abs(d)
            starts.append(
                {
                    "start_rad": cands[i].tolist(),
                    "objective_start": float(objective[i]),
                    "objective": fv,
                    "nit": int(res.nit),
                    "message": str(res.message),
                }
            )
            # The paper keeps the candidate with the smallest score.
            if fv < best_f:
                best, best_f = v, fv
        opt_info.update({"refined": True, "starts": starts})
    info = {
        "search": {"seed": int(seed), "n_candidates": int(n_candidates), "bounds_rad": [lo, hi], **opt_info},
        "weights": w.to_dict(),
    }
    traj = build_trajectory(best, T, theta2_profile=theta2_profile, bc=bc, robot=robot, motor=motor, info=info)
    fig = evaluate(traj, w)
    traj.info.update({k: v for k, v in fig.items()})
    return PaperResult(
        trajectory=traj,
        via_points_rad=best,
        E1=fig["E1"],
        E2=fig["E2"],
        theta1_end_rad=fig["theta1_end"],
        theta1_end_error_rad=fig["theta1_end_error_rad"],
        theta1_velocity_end_rad_s=fig["theta1_velocity_end"],
        end_velocity_max_abs_rad_s=fig["end_velocity_max_abs"],
        start_velocity_max_abs_rad_s=fig["start_velocity_max_abs"],
        torque_peaks_nm=fig["torque_peaks"],
        envelope_margin_min_nm=fig["envelope_margin_min_nm"],
        feasible=fig["feasible"],
        effort_n2m2s=fig["effort"],
        wall_time_s=time.perf_counter() - t_start,
        objective=fig["E1"] + fig["E2"],
        n_rollouts=n_rollouts,
        info=info,
    )


__all__ = ["DEFAULT_VIA_BOUNDS", "PaperResult", "SearchOptions", "evaluate", "find"]
