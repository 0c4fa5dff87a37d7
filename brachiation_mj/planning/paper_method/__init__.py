"""The paper's trajectory finding (section 3): fixed theta2T, spline theta3T, RK4 for theta1.

Steps of section 3, as ``docs/paper.md`` ("The trajectory finding") reads them:

2. Link 2 (the reaching arm) follows a fixed profile theta2T(t) from theta2(0) to theta2(T):
   a quintic with zero velocity and acceleration at both ends (default, ``"quintic"``), or the
   literal reading of "一定", constant velocity (``"constant"``; it starts and ends moving).
3. Link 3 (the body) follows theta3T(t), a cubic spline through theta3(0), K via points
   equally spaced in time and theta3(T); end conditions ``"natural"`` (the paper) or
   ``"clamped"`` (zero end velocity). The via points are what is searched. The spline is
   linear in its knot values, so theta3T(t) = B(t) @ [theta3(0), via..., theta3(T)] with a
   basis B computed once per time grid; a batch of candidates is one matrix product.
4. Link 1 (passive) by classic RK4 at DT from eq. 3-1,
   theta1'' = (-W1 - A12 theta2T'' - A13 theta3T'') / A11, the profiles and their derivatives
   evaluated at the RK4 stage times; U2, U3 by eqs. 3-2/3-3 (inverse dynamics).
5. Scores (eqs. 3-4, 3-5): ``E1 = Q1 U4 + Q2 |theta3'(T)|``, ``E2 = |Q3 (theta1f - theta1e)|``,
   U4 = sum over the N+1 samples t_k = k DT of ``|U2| + |U3|`` (N m).

Default weights (:func:`default_weights`) make each term dimensionless and of order one:
Q1 = 1 / ((N+1) tau_s), so Q1 U4 is the mean of ``|U2| + |U3|`` in units of the stall torque;
Q2 = 1 / omega_0, the end speed of link 3 in units of the no-load speed; Q3 = X / r_bar, so
E2 = 1 when an error of theta1 alone (turning the whole robot about hook 1, which moves
hook 2 by X per radian) puts hook 2 one bar radius off the target bar's axis.
The search minimizes the one objective E1 + E2 (the paper keeps "the smallest score" without
saying how the two are combined; a sum with these weights trades one bar radius of miss
against the stall torque held through the swing).

The search: a seeded random (Latin hypercube) search of the via points in a box, then a local
refinement of the best few with ``scipy.optimize.minimize`` (SLSQP on E1 + E2 written in
epigraph form, E1 + e with e >= +-Q3 (theta1f - theta1e): the same score without the kink of
``|.|``; central-difference gradients computed as one vectorized batch of 2K + 1 rollouts).

Two properties of the paper's construction, reported rather than hidden: link 1 is passive,
so the swing ends at theta1f only as well as the search makes E2 small, and with
theta1'(T) != 0 (nothing in E1, E2 asks for rest); the natural spline starts link 3 with
theta3'(0) != 0. With K = 3 and T = 0.7 s the knots fall mid-step of the DT grid, where the
spline's jerk jumps, so RK4 loses its 4th order on those steps (2e-5 rad on theta1).

The package: :mod:`.profiles` (steps 2-3), :mod:`.rollout` (steps 4-5, batched), :mod:`.search`
(the random search and refinement); E1, E2, weights and effort are
:mod:`brachiation_mj.planning.metrics`. The public names are re-exported here.
"""

from __future__ import annotations

from brachiation_mj.planning.metrics import Weights, default_weights, score
from brachiation_mj.planning.paper_method.profiles import (
    SPLINE_BCS,
    THETA2_PROFILES,
    theta2T,
    theta3_basis,
    theta3T,
    via_times,
)
from brachiation_mj.planning.paper_method.rollout import RolloutOptions, RolloutResult, build_trajectory, rollout
from brachiation_mj.planning.paper_method.search import (
    DEFAULT_VIA_BOUNDS,
    PaperResult,
    SearchOptions,
    evaluate,
    find,
)

__all__ = [
    "DEFAULT_VIA_BOUNDS",
    "SPLINE_BCS",
    "THETA2_PROFILES",
    "PaperResult",
    "RolloutOptions",
    "SearchOptions",
    "RolloutResult",
    "Weights",
    "build_trajectory",
    "default_weights",
    "evaluate",
    "find",
    "rollout",
    "score",
    "theta2T",
    "theta3T",
    "theta3_basis",
    "via_times",
]
