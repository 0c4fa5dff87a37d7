"""The transcribed swing problem (built once per robot/motor/knots/objective, then reused).

Transcription: separated Hermite-Simpson on N intervals (``knots`` = N + 1 knot points), with
the state (theta, theta') and the accelerations theta'' as decision variables at every knot
and interval midpoint (2N + 1 collocation points). The dynamics are imposed implicitly:

    A11 theta1'' + A12 theta2'' + A13 theta3'' + W1 = 0          (passive hook, U1 = 0)
    (U2, U3) = rows 2, 3 of A(theta) theta'' + W(theta, theta')   (eq. 2-9; expressions)

at all collocation points, and the Hermite-Simpson defects link the points:

    x_{k+1} - x_k = h/6 (f_k + 4 f_m + f_{k+1}),   x_m = (x_k + x_{k+1})/2 + h/8 (f_k - f_{k+1})

with x = (theta, theta'), f = (theta', theta''). Boundary conditions: the gap's initial posture
at rest, its final posture at rest (all three angles and velocities; the paper's INITIAL_POSTURE
and FINAL_POSTURE at the default gap, :mod:`brachiation_mj.planning.gaps` elsewhere). At every collocation point the
motor envelope of Table 3 (linear in U and omega, see :mod:`brachiation_mj.robot.motor`) holds,
shrunk by ``margin``; a slack ``s`` (N m) on it measures the least violation reachable when
no motor-feasible swing exists. Objective: the integral of U2^2 + U3^2 (Simpson's rule), or
the paper's L1 effort, the integral of ``|U2| + |U3|`` (slack-variable form z >= +-U).
Clearance (:mod:`.clearance`) and docking: over the last ``dock_time_s / 0.7`` of T (0.06 s of
a 0.7 s swing by default, :data:`DOCK_FRACTION`) the moving hook's tip
(:func:`brachiation_mj.robot.kinematics.hook2_speed2` of the planning robot) moves slower than
DOCK_SPEED; ``dock_time_s=0`` leaves docking out. A swing of hand 1 is the same problem for
``robot.mirrored()`` (the problem's ``robot`` is then the mirrored one; ``gap`` says so).

One concept in one module (over 500 lines): the transcribed NLP, i.e. its graph, the layout of
its decision vector and its one solve, which all follow one column order (Q, V, Acc, T, s, z)
and one row order of the constraints; split apart, each part would restate them.
"""

from __future__ import annotations

import time
from functools import lru_cache
from pathlib import Path
from typing import Any, Literal

import casadi as ca
import numpy as np

from brachiation_mj.checks import check_choice
from brachiation_mj.planning.collocation import cache as solver_cache
from brachiation_mj.planning.collocation.cache import SolverFunctions
from brachiation_mj.planning.collocation.clearance import (
    HOOK_WINDOW_FRACTION,
    bar_xz,
    capsule_distance2,
    clearance_geometry,
    hook_exempt,
    pair_set,
    resolve_gap,
)
from brachiation_mj.planning.collocation.spec import ProblemSpec
from brachiation_mj.planning.collocation.symbolic import inverse_dynamics_rows
from brachiation_mj.planning.gaps import SwingGap
from brachiation_mj.planning.swing_options import DEFAULT_KNOTS, DOCK_TIME_S, check_dock_time, check_knots
from brachiation_mj.robot import dynamics, kinematics
from brachiation_mj.robot.params import (
    PAPER_MOTOR,
    PAPER_ROBOT,
    SWING_TIME,
    MotorParams,
    RobotParams,
)

#: Fraction of T at the end during which hook2_tip moves slower than DOCK_SPEED (0.06 s of
#: 0.7 s): the hand creeps onto bar_target, so a touch a little early or late is still slow
#: enough to be a grasp in the dm_control task (its default max_grasp_speed is 0.2 m/s).
DOCK_FRACTION: float = DOCK_TIME_S / SWING_TIME
#: Largest speed (m/s) of hook2_tip while docking.
DOCK_SPEED: float = 0.1
#: IPOPT options of the warm-started solves of the window search (``solve(T="auto")``: steps of
#: up to 20 ms in T and the window's edges): start from the previous solution's primal and dual
#: values with a small barrier parameter, so that each solve follows the branch of solutions it
#: starts on instead of being pushed back into the interior (a cold restart there may land on
#: another local optimum).
WARM_START_OPTIONS: dict[str, Any] = {"ipopt.warm_start_init_point": "yes", "ipopt.mu_init": 1e-3}
#: IPOPT options of the warm-started solves along an atlas line (``solve_line``/``solve_sequence``:
#: steps of 5 ms in T): a smaller barrier parameter than the window search's, for the smaller
#: steps. A warm solve that reaches the iteration limit is crawling or has left its branch,
#: and is restarted (least slack) or handed on (least effort, :func:`.sequence.solve_sequence`).
#: The window search keeps :data:`WARM_START_OPTIONS`: in its 20 ms steps these options follow
#: a worse least-slack branch.
LINE_WARM_OPTIONS: dict[str, Any] = {"ipopt.warm_start_init_point": "yes", "ipopt.mu_init": 1e-4, "ipopt.max_iter": 75}

#: IPOPT options of the cold solves along an atlas line (``warm="line"`` without multipliers:
#: a point whose warm solve failed, started as ``solve`` starts it alone): an iteration limit,
#: so that a solve at an infeasible point stops early.
LINE_COLD_OPTIONS: dict[str, Any] = {"ipopt.max_iter": 100}

#: IPOPT's tolerance (its scaled NLP error) of the least-effort solves (``mode="effort"`` and
#: ``"free"``, whose optimum is the least-effort swing where the envelope is not active), tighter
#: than the problem's 1e-8: the same point solved alone (cold, ``find``) and in a sweep (warm
#: from its neighbour) must agree in effort within 1e-6 relative. The least-slack solves keep 1e-8.
EFFORT_TOL: float = 1e-10
#: The solvers of a problem: (name, IPOPT options added to the problem's) -- a cold solve, the
#: warm start of the window search, the atlas line's warm and cold solves -- each also with an
#: ``_effort`` twin at :data:`EFFORT_TOL`, the one ``mode="effort"`` and ``"free"`` use.
SOLVER_KINDS: tuple[tuple[str, dict[str, Any]], ...] = (
    ("solver", {}),
    ("warm_solver", WARM_START_OPTIONS),
    ("line_solver", LINE_WARM_OPTIONS),
    ("line_cold_solver", LINE_COLD_OPTIONS),
)
#: IPOPT options of every problem (a spec's ``ipopt_options`` are added to them).
#: ``min_refinement_steps`` 0: no iterative refinement unless a direction's residual asks for
#: it (IPOPT's default refines once every iteration, a second back-solve and residual).
DEFAULT_IPOPT_OPTIONS: dict[str, Any] = {
    "ipopt.print_level": 0,
    "ipopt.sb": "yes",
    "print_time": False,
    "ipopt.linear_solver": "mumps",
    "ipopt.tol": 1e-8,
    "ipopt.constr_viol_tol": 1e-9,
    "ipopt.acceptable_tol": 1e-6,
    "ipopt.max_iter": 400,
    "ipopt.mu_strategy": "monotone",
    "ipopt.bound_relax_factor": 0.0,
    "ipopt.min_refinement_steps": 0,
}


def solver_option_sets(opts: dict[str, Any]) -> dict[str, dict[str, Any]]:
    """Each solver's name and full IPOPT options, from the problem's options ``opts``."""
    sets = {name: {**opts, **extra} for name, extra in SOLVER_KINDS}
    tol = min(float(opts.get("ipopt.tol", EFFORT_TOL)), EFFORT_TOL)
    sets.update({f"{name}_effort": {**o, "ipopt.tol": tol} for name, o in list(sets.items())})
    return sets


Objective = Literal["l2", "l1"]
OBJECTIVES: tuple[Objective, ...] = ("l2", "l1")
#: How a problem uses the solver cache (:mod:`.cache`): ``"load"`` a compiled entry if there is
#: one (else build in memory: CasADi's virtual machine), ``"build"`` also compile and store one
#: on a miss before solving (seconds, once), ``"auto"`` (the default) loads one if there is one,
#: else builds in memory and, where a C compiler is found, compiles the entry in a background
#: process (:func:`.cache.build_in_background`) that later problems load; ``"off"`` neither
#: reads nor writes the cache. The swing does not depend on the mode.
CACHE_MODES: tuple[str, ...] = ("auto", "load", "build", "off")
#: The bars whose (x, z) (m, about the holding bar) are the problem's parameters, in order.
BAR_ORDER: tuple[str, ...] = ("bar_rear", "bar_pivot", "bar_target")
#: Built transcriptions of this process by (cache key, cache used): every gap with the same key
#: shares one (its bars are parameters).
_TRANSCRIPTIONS: dict[tuple[str, bool], SolverFunctions] = {}
#: Distance (N m) inside the motor envelope that every envelope row keeps at least: a solution
#: within IPOPT's constraint tolerance (1e-9) is then inside the envelope, not on its edge.
ENVELOPE_BACKOFF_NM: float = 1e-6
#: Shapes of :meth:`CollocationProblem.initial_guess`.
GUESS_SHAPES: tuple[str, ...] = ("quintic", "cubic", "sine")


def dock_fraction(dock_time_s: float) -> float:
    """Fraction of T over which the hand docks: ``dock_time_s`` of a 0.7 s swing."""
    return DOCK_FRACTION if dock_time_s == DOCK_TIME_S else dock_time_s / SWING_TIME


class CollocationProblem:
    """The transcribed swing problem; :meth:`solve_nlp` solves it for a T (fixed or a range).

    Built from a :class:`~.spec.ProblemSpec` (``spec``, default ``ProblemSpec()``, with the
    fields of ``overrides`` replaced) and a cache mode (:data:`CACHE_MODES`).
    Decision vector: Q, V, Acc (3 x M each, M = 2N + 1 points, knots at even columns), then
    T (s), then the envelope slack s (N m), then (L1 only) z (2 x M) with ``z >= |U|``.
    Parameters: margin, weight of the effort, weight of the slack, the bars' (x, z), and the
    envelope rows' backoff at each point (:meth:`backoff`).
    :attr:`functions` (:class:`~.cache.SolverFunctions`) are its solvers, read-outs and
    constraint bounds, compiled (:attr:`cache_path` their entry) or in the virtual machine.
    """

    def __init__(self, spec: ProblemSpec | None = None, cache: str = "auto", **overrides: Any) -> None:
        spec = (spec or ProblemSpec()).replace(**overrides) if overrides else (spec or ProblemSpec())
        robot, motor = spec.robot, spec.motor
        objective = check_choice("objective", spec.objective, OBJECTIVES)
        knots = check_knots(spec.knots)
        with_clearance = bool(spec.with_clearance)
        self.robot, self.motor, self.knots, self.objective = robot, motor, knots, objective
        self.gap = resolve_gap(robot, spec.gap)
        self.dock_time_s = check_dock_time(spec.dock_time_s)
        self.spec = spec.replace(
            knots=knots, objective=objective, with_clearance=with_clearance, gap=self.gap, dock_time_s=self.dock_time_s
        )
        # the boundary postures (of the physical robot's gap, in the planning robot's angles)
        q_start, q_end = self.gap.postures(self.gap.planning_robot(robot))
        self.q_start, self.q_end = np.array(q_start, dtype=float), np.array(q_end, dtype=float)
        self.with_clearance = with_clearance
        N = knots - 1
        M = 2 * N + 1
        self.N, self.M = N, M
        self.tau = np.linspace(0.0, 1.0, M)  # normalized time of each point
        opts = {**DEFAULT_IPOPT_OPTIONS, **spec.ipopt_dict()}
        self.ipopt_options = opts
        # the bars' (x, z) about the holding bar: parameters of the shared transcription
        xz = bar_xz(robot, self.gap)
        self.bar_params = np.array([c for name in BAR_ORDER for c in xz[name]], dtype=float)
        self.pairs = pair_set(robot, self.gap) if with_clearance else ()
        self.cache_key = solver_cache.problem_key(self.spec, opts, self.pairs)
        #: the key of the problem's statement alone, without the toolchain (:func:`.cache.problem_key`)
        self.statement_key = solver_cache.problem_key(self.spec, opts, self.pairs, toolchain=False)
        self.build_time_s = 0.0
        t0 = time.perf_counter()
        mode = self.cache_mode = check_choice("cache", cache, CACHE_MODES)
        functions = _TRANSCRIPTIONS.get((self.cache_key, mode != "off"))
        compiler = mode in ("auto", "build") and solver_cache.compiler_available()
        if mode != "off" and (functions is None or (compiler and functions.path is None)):
            functions = solver_cache.load(self.cache_key, solver_option_sets(opts)) or functions
        if functions is None:
            functions = self._build(robot, motor, objective, with_clearance, opts)
        if compiler and functions.path is None:
            if mode == "build":  # compile and keep it, then use the compiled one
                solver_cache.store(self.cache_key, functions)
                functions = solver_cache.load(self.cache_key, solver_option_sets(opts)) or functions
            else:  # "auto": solve in the virtual machine now; the compiled entry serves later problems
                solver_cache.build_in_background(self.cache_key, self.spec)
        self.functions: SolverFunctions = functions
        _TRANSCRIPTIONS[(self.cache_key, mode != "off")] = functions
        self.build_time_s = time.perf_counter() - t0

    @property
    def cache_path(self) -> Path | None:
        """The cache entry the functions were loaded from (None: built in memory)."""
        return self.functions.path

    @property
    def clearance_pairs(self) -> int:
        """The number of clearance rows (capsule-bar pairs times their collocation points)."""
        return self.functions.clearance_pairs

    @property
    def n_x(self) -> int:
        """The number of decision variables."""
        return self.functions.n_x

    @property
    def n_g(self) -> int:
        """The number of constraint rows."""
        return self.functions.n_g

    def adopt_compiled(self) -> bool:
        """Switch to the compiled entry of this problem once it is on disk (a background build,
        :data:`CACHE_MODES`), if the functions are in the virtual machine and the mode reads the
        cache (``"auto"``: starting the background build if none is under way). Returns whether
        the functions are compiled now. The swing does not change."""
        if self.functions.path is not None or self.cache_mode == "off":
            return self.functions.path is not None
        shared = _TRANSCRIPTIONS.get((self.cache_key, True))
        if shared is not None and shared.path is not None:
            self.functions = shared
            return True
        if not solver_cache.has_entry(self.cache_key):
            if self.cache_mode == "auto" and solver_cache.compiler_available():
                solver_cache.build_in_background(self.cache_key, self.spec)  # if none is under way
            return False
        loaded = solver_cache.load(self.cache_key, solver_option_sets(self.ipopt_options))
        if loaded is None:
            return False
        self.functions = _TRANSCRIPTIONS[(self.cache_key, True)] = loaded
        return True

    def torques(self, x) -> np.ndarray:
        """(U1, U2, U3) (N m) at the 2N + 1 collocation points of the decision vector ``x``
        (3 x M; U1 is the passive hook's residual)."""
        return np.array(self.functions.torques(x))

    def _build(
        self, robot: RobotParams, motor: MotorParams, objective: str, with_clearance: bool, opts: dict[str, Any]
    ) -> SolverFunctions:
        """Build the CasADi graph and the IPOPT solvers, in memory.

        The graph is an MX expression of per-point SX functions mapped over the collocation
        points (eq. 2-9's rows, each capsule-bar distance, the docking speed), so that building
        it and its derivatives costs little and its generated C (:mod:`.cache`) compiles in
        seconds. The bars' (x, z) are parameters (:data:`BAR_ORDER`), so one build serves
        every gap of a hand whose clearance pairs are the same (:meth:`pair_set`)."""
        N, M = self.N, self.M
        X = ca.MX.sym("x", 9 * M + 2 + (2 * M if objective == "l1" else 0))
        Q = ca.reshape(X[0 : 3 * M], 3, M)
        V = ca.reshape(X[3 * M : 6 * M], 3, M)
        Acc = ca.reshape(X[6 * M : 9 * M], 3, M)
        T, s = X[9 * M], X[9 * M + 1]
        Z = ca.reshape(X[9 * M + 2 :], 2, M) if objective == "l1" else None
        margin, w_eff, w_slack = ca.MX.sym("margin"), ca.MX.sym("w_eff"), ca.MX.sym("w_slack")
        bars = ca.MX.sym("bars", 2 * len(BAR_ORDER))  # (x, z) of each bar of BAR_ORDER (m)
        h = T / N
        tau = self.tau
        # the per-point functions (SX: eq. 2-9's rows, the capsule distances, hook 2's speed)
        q, v, a = ca.SX.sym("q", 3), ca.SX.sym("v", 3), ca.SX.sym("a", 3)
        bx, bz = ca.SX.sym("bx"), ca.SX.sym("bz")
        rows = inverse_dynamics_rows(q, v, a, robot)
        dyn = ca.Function("eq2_9", [q, v, a], [ca.vertcat(*rows)])

        k, m, k1 = slice(0, M - 1, 2), slice(1, M, 2), slice(2, M, 2)
        g_list, lbg, ubg = [], [], []

        def eq(expr):
            g_list.append(ca.vec(expr))
            lbg.append(np.zeros(expr.numel()))
            ubg.append(np.zeros(expr.numel()))

        def le0(expr):  # expr <= 0
            g_list.append(ca.vec(expr))
            lbg.append(np.full(expr.numel(), -np.inf))
            ubg.append(np.zeros(expr.numel()))

        # Hermite-Simpson defects (separated form)
        for Xs, F in ((Q, V), (V, Acc)):
            eq(Xs[:, k1] - Xs[:, k] - h / 6.0 * (F[:, k] + 4.0 * F[:, m] + F[:, k1]))
            eq(Xs[:, m] - 0.5 * (Xs[:, k] + Xs[:, k1]) - h / 8.0 * (F[:, k] - F[:, k1]))
        U = dyn.map(M)(Q, V, Acc)
        u1, u2, u3 = U[0, :], U[1, :], U[2, :]
        eq(u1)  # passive hook: U1 = 0
        # motor envelope, linear in U and omega (theta2' drives U2's motor, theta3' U3's)
        tau_s = motor.stall_torque * (1.0 - margin)
        # At the two ends omega = 0 and the speed lines coincide with the stall bounds: left
        # out there (duplicate active constraints would make the KKT system degenerate).
        # Each motor's rows at each point keep its backoff (N m, a parameter: at least
        # ENVELOPE_BACKOFF_NM; more where the played samples next to the point need it,
        # :func:`.played.solve_played`) inside the bound.
        inner = slice(1, M - 1)
        n_before = len(g_list)
        backoff = ca.MX.sym("backoff", 2, M)
        for row, (u, w) in enumerate(((u2, V[1, :]), (u3, V[2, :]))):
            x = w[:, inner] / motor.no_load_speed
            bk = backoff[row, :]
            le0(u - tau_s + bk - s)
            le0(u[:, inner] - tau_s * (1.0 - x) + bk[:, inner] - s)
            le0(-u - tau_s + bk - s)
            le0(-u[:, inner] - tau_s * (1.0 + x) + bk[:, inner] - s)
        assert (n_before, len(g_list)) == (5, 13)  # the envelope rows, for the envelope read-out
        # Rows at the two end points depend on the boundary postures alone (Q and V fixed there):
        # constants, left out. The final posture puts the hook on bar_target, so its clearance
        # row there is zero to rounding (+1e-15 for hand 1's mirrored robot, -1e-6 for hand 2): a
        # constant active row whose slack IPOPT cannot move stalls warm least-slack solves (its
        # multiplier grows without bound).
        moving = np.zeros(M, dtype=bool)
        moving[1 : M - 1] = True
        # clearance
        clearance_pairs = 0
        if with_clearance:
            _, bar_r, _ = clearance_geometry(robot, self.gap)
            hand = self.gap.hand_spec
            for cap, bar in self.pairs:
                cols = np.flatnonzero(~hook_exempt(cap, bar, tau, 1.0, hand) & moving)
                d2 = capsule_distance2(cap, bx, q[0], q[1], q[2], robot, bar_zpos=bz)
                fn = ca.Function(f"clear_{cap.geom}_{bar}", [q, bx, bz], [1.0 - d2 / (bar_r + cap.radius) ** 2])
                i = BAR_ORDER.index(bar)
                le0(fn.map(len(cols))(Q[:, [int(c) for c in cols]], bars[2 * i], bars[2 * i + 1]))
                clearance_pairs += len(cols)
            # the opened hand closes again release_distance_m from bar_rear: be there by the end
            # of the release window (hook2_xz of the planning robot: the moving hand's tip)
            j = int(np.flatnonzero(tau >= HOOK_WINDOW_FRACTION - 1e-12)[0])
            hx, hz = kinematics.hook2_xz(q[0], q[1], q[2], robot, sin=ca.sin, cos=ca.cos)
            release = ca.Function(
                "release", [q, bx, bz], [1.0 - ((hx - bx) ** 2 + (hz - bz) ** 2) / hand.release_distance_m**2]
            )
            i = BAR_ORDER.index("bar_rear")
            le0(release(Q[:, j], bars[2 * i], bars[2 * i + 1]))
        # docking: the hand creeps onto bar_target (the task grasps only a slow hand)
        if self.dock_time_s > 0.0:
            cols = np.flatnonzero((tau >= 1.0 - dock_fraction(self.dock_time_s) - 1e-12) & moving)
            speed2 = kinematics.hook2_speed2(q[0], q[1], q[2], v[0], v[1], v[2], robot, cos=ca.cos)
            dock = ca.Function("dock", [q, v], [speed2 / DOCK_SPEED**2 - 1.0])
            idx = [int(c) for c in cols]
            le0(dock.map(len(cols))(Q[:, idx], V[:, idx]))
        # objective
        wq = np.zeros(M)
        wq[0::2] = 2.0
        wq[1::2] = 4.0
        wq[0] = wq[-1] = 1.0  # Simpson weights on the interleaved points, times h/6
        effort_l2 = h / 6.0 * ca.dot(ca.DM(wq), ca.vec(u2**2 + u3**2))
        if objective == "l1":
            assert Z is not None  # the L1 objective's variables exist
            for row, u in ((0, u2), (1, u3)):
                le0(u - Z[row, :])
                le0(-u - Z[row, :])
            effort = h / 6.0 * ca.dot(ca.DM(wq), ca.vec(Z[0, :] + Z[1, :]))
        else:
            effort = effort_l2
        f = w_eff * effort + w_slack * s
        g = ca.vertcat(*g_list)
        lbg_all, ubg_all = np.concatenate(lbg), np.concatenate(ubg)
        nlp = {"x": X, "f": f, "g": g, "p": ca.vertcat(margin, w_eff, w_slack, bars, ca.vec(backoff))}
        first = ca.nlpsol("swing", "ipopt", nlp, opts)
        # the other solvers reuse the first one's derivative functions
        derivatives = {
            name: first.get_function(f"nlp_{fn}")
            for name, fn in (("hess_lag", "hess_l"), ("jac_g", "jac_g"), ("grad_f", "grad_f"))
        }
        solvers = {"solver": first}
        for name, o in solver_option_sets(opts).items():
            if name != "solver":
                solvers[name] = ca.nlpsol(f"swing_{name}", "ipopt", nlp, {**o, **derivatives})
        envelope = ca.Function("envelope", [X, margin, backoff], [ca.vertcat(*g_list[5:13])])
        effort_fn = ca.Function("effort", [X], [effort_l2, effort])
        torques = ca.Function("u", [X], [ca.vertcat(u1, u2, u3)])
        return SolverFunctions(
            solvers, envelope, effort_fn, torques, lbg_all, ubg_all, int(X.numel()), int(g.numel()), clearance_pairs
        )

    # -- decision-vector layout ---------------------------------------------------------
    def unpack(self, x) -> dict[str, Any]:
        x = np.asarray(x, dtype=float).ravel()
        M = self.M
        n = 3 * M
        return {
            "q": x[0:n].reshape(M, 3),
            "qd": x[n : 2 * n].reshape(M, 3),
            "qdd": x[2 * n : 3 * n].reshape(M, 3),
            "T": float(x[3 * n]),
            "s": float(x[3 * n + 1]),
            "z": x[3 * n + 2 :].reshape(M, 2) if self.objective == "l1" else None,
        }

    def pack(self, q, qd, qdd, T: float, s: float = 0.0) -> np.ndarray:
        parts = [np.asarray(a, float).reshape(-1) for a in (q, qd, qdd)]
        parts.append(np.array([T, s]))
        if self.objective == "l1":
            u = dynamics.inverse_dynamics(q, qd, qdd, self.robot)[:, 1:]
            parts.append(np.abs(u).reshape(-1) + 1e-3)
        return np.concatenate(parts)

    def initial_guess(
        self, T: float, shape: str = "quintic", seed: int | None = None, amplitude: float = 0.3
    ) -> np.ndarray:
        """A guess: each angle blends from the initial to the final posture along ``shape``.

        ``shape`` is ``quintic`` (rest-to-rest minimum jerk), ``cubic`` or ``sine`` (a cosine
        blend); with ``seed``, smooth random bumps (``amplitude`` rad, vanishing with their
        first derivatives at both ends) are added, for several distinct starting guesses.
        """
        tau = self.tau
        check_choice("guess shape", shape, GUESS_SHAPES)
        if shape == "quintic":
            b, db, ddb = (
                10 * tau**3 - 15 * tau**4 + 6 * tau**5,
                30 * tau**2 - 60 * tau**3 + 30 * tau**4,
                60 * tau - 180 * tau**2 + 120 * tau**3,
            )
        elif shape == "cubic":
            b, db, ddb = 3 * tau**2 - 2 * tau**3, 6 * tau - 6 * tau**2, 6 - 12 * tau
        else:  # sine
            b = 0.5 - 0.5 * np.cos(np.pi * tau)
            db = 0.5 * np.pi * np.sin(np.pi * tau)
            ddb = 0.5 * np.pi**2 * np.cos(np.pi * tau)
        q0, q1 = self.q_start, self.q_end
        dq = q1 - q0
        q = q0 + b[:, None] * dq
        qd = db[:, None] * dq / T
        qdd = ddb[:, None] * dq / T**2
        if seed is not None:
            rng = np.random.default_rng(seed)
            # bumps sin(j pi tau)^2-weighted: zero value and slope at both ends
            for j in (1, 2, 3):
                c = rng.normal(0.0, amplitude / j, size=3)
                c[1] *= 0.5  # the reaching arm's path is the least free (bars)
                env = np.sin(np.pi * tau) ** 2
                bump = env * np.sin(j * np.pi * tau)
                dbump = 2 * np.sin(np.pi * tau) * np.cos(np.pi * tau) * np.pi * np.sin(
                    j * np.pi * tau
                ) + env * j * np.pi * np.cos(j * np.pi * tau)
                q = q + bump[:, None] * c
                qd = qd + dbump[:, None] * c / T
                # accelerations by finite differences of the analytic slope (guess only)
                qdd = qdd + np.gradient(dbump, tau)[:, None] * c / T**2
        return self.pack(q, qd, qdd, T)

    def solve_nlp(
        self,
        T_bounds: tuple[float, float],
        x0: np.ndarray,
        *,
        margin: float = 0.0,
        mode: Literal["effort", "slack", "free"] = "effort",
        lam: tuple[np.ndarray, np.ndarray] | None = None,
        warm: bool | str = False,
        backoff: np.ndarray | None = None,
    ) -> dict[str, Any]:
        """One IPOPT solve. ``mode="effort"``: least effort inside the envelope (slack 0).
        ``mode="slack"``: least envelope slack s (N m; negative = spare torque), with a small
        effort term to make the optimum unique. ``mode="free"``: least effort ignoring the
        envelope (a start for the other two). ``warm=True`` (with ``lam``, the multipliers of
        the solution ``x0`` comes from): IPOPT's warm start (:data:`WARM_START_OPTIONS`);
        ``warm="line"``: with :data:`LINE_WARM_OPTIONS` (the atlas line's small steps); without
        ``lam``, a cold solve with :data:`LINE_COLD_OPTIONS` (the line's iteration limit).
        Functions in the virtual machine switch to the compiled ones first if a background
        build has written them (:meth:`adopt_compiled`; the same solution either way).
        ``backoff`` (2 x M, N m): how far inside the envelope each motor's rows keep at each
        point (:meth:`backoff`; None: :data:`ENVELOPE_BACKOFF_NM` everywhere); the solution
        records it (``out["backoff"]``)."""
        if self.functions.path is None and self.cache_mode != "off":
            self.adopt_compiled()
        M = self.M
        lbx = np.full(self.n_x, -np.inf)
        ubx = np.full(self.n_x, np.inf)
        n = 3 * M
        q0, q1 = self.q_start, self.q_end
        # boundary conditions: rows 0 and M-1 of Q and V
        for base, first, last in ((0, q0, q1), (n, np.zeros(3), np.zeros(3))):
            lbx[base : base + 3] = ubx[base : base + 3] = first
            lbx[base + 3 * (M - 1) : base + 3 * M] = ubx[base + 3 * (M - 1) : base + 3 * M] = last
        lbx[3 * n], ubx[3 * n] = T_bounds
        if mode == "effort":
            lbx[3 * n + 1] = ubx[3 * n + 1] = 0.0
            p = [margin, 1.0, 0.0]
        elif mode == "free":
            lbx[3 * n + 1], ubx[3 * n + 1] = -100.0, 100.0
            p = [margin, 1.0, 0.0]
        else:
            lbx[3 * n + 1], ubx[3 * n + 1] = self.slack_bounds()
            p = [margin, 1e-3, 1.0]
        x0 = np.array(x0, dtype=float)
        x0[3 * n] = float(np.clip(x0[3 * n], *T_bounds))
        fns = self.functions
        bk = self.backoff(backoff)
        args = dict(x0=x0, lbx=lbx, ubx=ubx, lbg=fns.lbg, ubg=fns.ubg, p=[*p, *self.bar_params, *bk.ravel(order="F")])
        if lam is not None:
            args["lam_x0"], args["lam_g0"] = lam
        if warm and lam is not None:
            kind = "line_solver" if warm == "line" else "warm_solver"
        elif warm == "line":
            kind = "line_cold_solver"
        else:
            kind = "solver"
        solver = fns.solvers[kind if mode == "slack" else f"{kind}_effort"]
        sol = solver(**args)
        stats = solver.stats()
        x = np.array(sol["x"]).ravel()
        out = self.unpack(x)
        out["x"] = x
        out["lam"] = (np.array(sol["lam_x"]).ravel(), np.array(sol["lam_g"]).ravel())
        out["status"] = str(stats.get("return_status", "unknown"))
        out["success"] = bool(stats.get("success", False))
        out["iterations"] = int(stats.get("iter_count", -1))
        out["mode"] = mode
        e2, e_obj = fns.effort(x)
        out["effort_l2"] = float(e2)
        out["effort_objective"] = float(e_obj)
        out["backoff"] = bk
        return out

    def backoff(self, backoff: np.ndarray | None = None) -> np.ndarray:
        """The envelope rows' backoff (2 x M, N m): ``backoff`` (None: none asked), at least
        :data:`ENVELOPE_BACKOFF_NM` everywhere."""
        if backoff is None:
            return np.full((2, self.M), ENVELOPE_BACKOFF_NM)
        return np.maximum(np.asarray(backoff, dtype=float).reshape(2, self.M), ENVELOPE_BACKOFF_NM)

    @property
    def slack_index(self) -> int:
        """Index of the envelope slack s in the decision vector (after Q, V, Acc and T)."""
        return 9 * self.M + 1

    def slack_free_multipliers(self, lam) -> tuple[np.ndarray, np.ndarray]:
        """Copies of the multipliers ``lam`` = (lam_x, lam_g) with s's bound multiplier cleared:
        those of a solution with s fixed (least effort) as a start of one with s free inside
        its bounds (least slack), or the reverse (:meth:`as_effort_solution`): the warm start
        keeps the solve on its neighbour's branch of local optima, where a cold start may land
        on another."""
        lam_x = np.array(lam[0], dtype=float)
        lam_x[self.slack_index] = 0.0
        return lam_x, np.array(lam[1], dtype=float)

    def slack_bounds(self) -> tuple[float, float]:
        """Bounds (N m) of the envelope slack s in ``mode="slack"``: at least minus the stall
        torque (a swing cannot be further inside the envelope than that), at most 100 N m."""
        return -self.motor.stall_torque, 100.0

    def envelope_slack_needed(self, x, margin: float = 0.0, backoff: np.ndarray | None = None) -> float:
        """The least slack s (N m) with which ``x`` satisfies the margined envelope rows (with
        ``backoff``, :meth:`backoff`) at every collocation point (<= 0: inside with -value N m
        to spare)."""
        x = np.array(x, dtype=float)
        x[self.slack_index] = 0.0
        return float(np.max(np.array(self.functions.envelope(x, margin, self.backoff(backoff)))))

    def as_effort_solution(self, free: dict[str, Any], margin: float = 0.0, tol: float = 1e-3) -> dict[str, Any] | None:
        """A solved ``mode="free"`` result as the ``mode="effort"`` solution at the same T, or
        None. Same objective and constraints but the envelope's: if the free optimum is inside
        the envelope by more than ``tol`` N m at every collocation point, those constraints are
        inactive and it is a local optimum of the effort problem too (its KKT point with zero
        envelope multipliers); the effort solve from it would only return it again."""
        if not free["success"] or self.envelope_slack_needed(free["x"], margin) > -tol:
            return None
        out = dict(free)
        x = np.array(free["x"], dtype=float)
        x[self.slack_index] = 0.0
        out["x"], out["s"], out["mode"] = x, 0.0, "effort"
        out["lam"] = self.slack_free_multipliers(free["lam"])
        return out


def problem(
    robot: RobotParams = PAPER_ROBOT,
    motor: MotorParams = PAPER_MOTOR,
    knots: int = DEFAULT_KNOTS,
    objective: Objective = "l2",
    with_clearance: bool = True,
    cache: str = "auto",
    gap: SwingGap | None = None,
    dock_time_s: float = DOCK_TIME_S,
) -> CollocationProblem:
    """The built problem, kept per process (a compiled entry of the solver cache, :mod:`.cache`,
    loads in milliseconds; building the CasADi graph and IPOPT takes longer). The key is the
    full argument tuple, so ``problem()`` and ``problem(PAPER_ROBOT, ...)`` share it. ``robot``
    is the planning robot (``robot.mirrored()`` for a swing of hand 1, as ``gap`` says). A kept
    problem in the virtual machine switches to its compiled entry once a background build has
    written it (:meth:`CollocationProblem.adopt_compiled`)."""
    spec = ProblemSpec(
        robot, motor, int(knots), objective, bool(with_clearance), resolve_gap(robot, gap), check_dock_time(dock_time_s)
    )
    prob = _problem(spec, cache)
    prob.adopt_compiled()
    return prob


@lru_cache(maxsize=32)
def _problem(spec: ProblemSpec, cache: str) -> CollocationProblem:
    return CollocationProblem(spec, cache=cache)


__all__ = [
    "BAR_ORDER",
    "CACHE_MODES",
    "DEFAULT_IPOPT_OPTIONS",
    "DEFAULT_KNOTS",
    "DOCK_FRACTION",
    "DOCK_SPEED",
    "DOCK_TIME_S",
    "EFFORT_TOL",
    "ENVELOPE_BACKOFF_NM",
    "GUESS_SHAPES",
    "LINE_COLD_OPTIONS",
    "LINE_WARM_OPTIONS",
    "OBJECTIVES",
    "SOLVER_KINDS",
    "WARM_START_OPTIONS",
    "CollocationProblem",
    "Objective",
    "ProblemSpec",
    "SolverFunctions",
    "dock_fraction",
    "problem",
    "solver_option_sets",
]
