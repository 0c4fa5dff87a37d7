"""Collocation: eq. 2-9 in CasADi, the least-effort swing's contracts, bad input."""

import casadi as ca
import numpy as np
import pytest

from brachiation_mj.errors import ParameterError
from brachiation_mj.planning import collocation
from brachiation_mj.robot import dynamics
from brachiation_mj.robot.motor import envelope_margin
from brachiation_mj.robot.params import FINAL_POSTURE, INITIAL_POSTURE, PAPER_ROBOT


@pytest.fixture(scope="module")
def result(least_effort):
    return least_effort


def test_casadi_equations_equal_analytic():
    q, qd = ca.SX.sym("q", 3), ca.SX.sym("qd", 3)
    f = ca.Function("f", [q, qd], [collocation.mass_matrix_sx(q), collocation.bias_forces_sx(q, qd)])
    rng = np.random.default_rng(0)
    for _ in range(50):
        x, v = rng.uniform(-np.pi, np.pi, 3), rng.uniform(-20, 20, 3)
        A, W = (np.array(o) for o in f(x, v))
        np.testing.assert_allclose(A, dynamics.mass_matrix(x), rtol=0, atol=1e-12)
        np.testing.assert_allclose(W.ravel(), dynamics.bias_forces(x, v), rtol=0, atol=1e-12)


def test_least_effort_swing_is_motor_feasible(result):
    assert result.success and result.feasible
    tr = result.trajectory
    margin = envelope_margin(tr.u, tr.qd[:, 1:])
    assert margin.min() == pytest.approx(result.envelope_margin_min_nm)
    assert margin.min() > 0.0  # N m inside the motor envelope at every DT sample
    lo, hi = result.trajectory.info["window"]
    assert lo < result.T < hi
    assert lo > 0.55 and hi < 0.7  # the 0.7 s swing lies outside the feasible window


def test_least_effort_T_is_a_minimum(result):
    """Fixed-T optima on either side of the least-effort T need more effort."""
    for dT in (-0.01, 0.01):
        other = collocation.solve(round(result.T + dT, 3))
        assert other.success
        assert other.effort_n2m2s > result.effort_n2m2s


@pytest.mark.slow
def test_no_motor_feasible_swing_at_0_7_s():
    """The answer to the paper's question, with its evidence: solved on the problem's branch
    (its shipped answers set aside), several starting guesses and the branch all leave the
    envelope violated; ``solve(0.7)`` (the shipped answer) says the same, to the bit."""
    import dataclasses

    from brachiation_mj.planning.collocation import branch
    from brachiation_mj.planning.collocation.fixed_time import answer_on
    from brachiation_mj.planning.collocation.swing_problem import swing_problem

    sp = swing_problem()
    known = dataclasses.replace(branch.branch(sp.prob, sp.margin, sp.seed, sp.guesses, sp.T_range), answers={})
    fresh, _ = answer_on(sp.prob, known, 0.7, sp.margin, sp.guesses, sp.seed, lambda _m: None, 0.0)
    assert not fresh.feasible
    assert fresh.least_violation_nm is not None and fresh.least_violation_nm > 0.05  # N m beyond the envelope
    slack_guesses = [a for a in fresh.attempts if a.get("mode") == "slack"]
    assert len(slack_guesses) >= 3
    r = collocation.solve(0.7)
    assert not r.feasible and r.least_violation_nm == fresh.least_violation_nm


def test_docking_is_slow(result):
    """The hand creeps onto bar_target: slower than DOCK_SPEED over the last DOCK_FRACTION of T."""
    from brachiation_mj.robot import kinematics

    tr = result.trajectory
    h = kinematics.hook2(tr.q)
    speed = np.linalg.norm(np.gradient(h, tr.t, axis=0), axis=1)
    late = tr.t >= tr.T * (1.0 - collocation.DOCK_FRACTION) + 2 * tr.dt
    assert speed[late].max() < collocation.DOCK_SPEED * 1.02


def test_boundary_conditions(result):
    tr = result.trajectory
    assert tr.T == pytest.approx(result.T, abs=1e-12)
    assert round(tr.T / tr.dt) * tr.dt == pytest.approx(tr.T, abs=1e-12)
    np.testing.assert_allclose(tr.q[0], INITIAL_POSTURE, atol=1e-12)
    np.testing.assert_allclose(tr.q[-1], FINAL_POSTURE, atol=1e-12)
    np.testing.assert_allclose(tr.qd[0], 0.0, atol=1e-12)
    np.testing.assert_allclose(tr.qd[-1], 0.0, atol=1e-12)
    assert result.theta1_end_error_rad < 1e-12 and result.end_velocity_max_abs_rad_s < 1e-12


def test_saved_trajectory_obeys_equations_of_motion(result):
    tr = result.trajectory
    U = dynamics.inverse_dynamics(tr.q, tr.qd, tr.qdd)
    np.testing.assert_allclose(tr.u, U[:, 1:], rtol=0, atol=1e-12)
    assert np.max(np.abs(U[:, 0])) < 5e-4  # passive residual A1. theta'' + W1, N m
    # state consistency of the interpolants: integrating qd (qdd) gives back q (qd)
    from scipy.integrate import cumulative_trapezoid

    q_int = tr.q[0] + cumulative_trapezoid(tr.qd, tr.t, axis=0, initial=0.0)
    qd_int = tr.qd[0] + cumulative_trapezoid(tr.qdd, tr.t, axis=0, initial=0.0)
    assert np.max(np.abs(q_int - tr.q)) < 2e-4  # rad: 0.06 mm at the hand
    assert np.max(np.abs(qd_int - tr.qd)) < 2e-2  # rad/s


def test_clearance(result):
    tr = result.trajectory
    gap = collocation.clearance(tr.q, PAPER_ROBOT, tr.t, tr.T)
    assert gap.min() > -1e-4  # m: no capsule cuts into a bar (the arm's end is 2 mm off at the holds)


@pytest.mark.parametrize("T", [0.0, -0.1, float("inf"), float("nan"), "soon"])
def test_bad_T(T):
    with pytest.raises(ParameterError, match="T"):
        collocation.solve(T)


def test_T_off_the_DT_grid_is_solved_on_a_uniform_finer_grid(least_effort):
    """0.6455 s is not a whole number of 2 ms steps: solved all the same, the saved swing is
    sampled at 0.6455 / 323 s (< DT) and obeys eq. 2-9's passive row like any other."""
    res = collocation.solve(0.6455)
    tr = res.trajectory
    assert res.T == 0.6455 and tr.t[-1] == 0.6455 and tr.t.size == 324
    assert np.allclose(np.diff(tr.t), 0.6455 / 323, rtol=0, atol=1e-15)
    assert res.feasible and res.passive_residual_max_nm < 5e-4
    # beside the least effort at 0.646 s (the minimum over T): more, by 2.3 % (measured)
    assert least_effort.effort_n2m2s < res.effort_n2m2s < 1.03 * least_effort.effort_n2m2s


@pytest.mark.parametrize("margin", [-0.1, 1.0, 1.5])
def test_bad_margin(margin):
    with pytest.raises(ParameterError, match="margin"):
        collocation.solve(0.7, margin=margin)


def test_l1_objective_trades_against_l2(result):
    """The paper's L1 effort as the objective: its optimum has less L1 effort and more L2
    effort than the L2 optimum at the same T (each optimum beats the other on its own score)."""
    l1 = collocation.solve(result.T, objective="l1")
    assert l1.success and l1.feasible
    assert l1.effort_l1_nms < result.effort_l1_nms
    assert l1.effort_n2m2s > result.effort_n2m2s


def test_hand_kinematics_numpy_and_casadi_agree():
    """Hook 2's position and speed (robot.kinematics, the statements the NLP uses) against the
    drawing kinematics and a finite difference, in numpy and CasADi."""
    from brachiation_mj.robot import kinematics

    rng = np.random.default_rng(2)
    q = rng.uniform(-np.pi, np.pi, (50, 3))
    w = rng.uniform(-10.0, 10.0, (50, 3))
    x, z = kinematics.hook2_xz(*q.T)
    np.testing.assert_allclose(np.stack([x, z], -1), kinematics.hook2(q), rtol=0, atol=1e-15)
    h = 1e-6
    xp, zp = kinematics.hook2_xz(*(q + h * w).T)
    xm, zm = kinematics.hook2_xz(*(q - h * w).T)
    vx, vz = kinematics.hook2_velocity_xz(q.T, w.T)
    np.testing.assert_allclose(vx, (xp - xm) / (2 * h), atol=1e-7)
    np.testing.assert_allclose(vz, (zp - zm) / (2 * h), atol=1e-7)
    np.testing.assert_allclose(kinematics.hook2_speed2(*q.T, *w.T), vx**2 + vz**2, rtol=1e-12)
    qs, ws = ca.SX.sym("q", 3), ca.SX.sym("w", 3)
    f = ca.Function(
        "f",
        [qs, ws],
        [
            ca.vertcat(*kinematics.hook2_xz(*ca.vertsplit(qs), sin=ca.sin, cos=ca.cos)),
            kinematics.hook2_speed2(*ca.vertsplit(qs), *ca.vertsplit(ws), cos=ca.cos),
        ],
    )
    p, s2 = f(q[0], w[0])
    np.testing.assert_allclose(np.array(p).ravel(), [x[0], z[0]], atol=1e-15)
    assert float(s2) == pytest.approx(vx[0] ** 2 + vz[0] ** 2, rel=1e-12)


def test_summary_and_to_dict(result):
    """find --json's summary is built by the result; E1/E2 by the shared metrics."""
    from brachiation_mj.planning import metrics

    s = result.summary()
    assert (s["E1"], s["E2"]) == metrics.score(result.trajectory)
    assert s["effort"] == result.effort_n2m2s == metrics.effort(result.trajectory.t, result.trajectory.u)
    assert s["window"] == list(result.window_s) and s["least_effort_T"] == result.least_effort_T_s
    d = result.to_dict()
    assert (
        d["envelope_margin_min_nm"]
        == result.envelope_margin_min_nm
        == metrics.trajectory_envelope_margin_min(result.trajectory)
    )
    assert d["scan"] and all(set(p) == {"T", "slack_nm", "status"} for p in d["scan"])
    # the NLP's own points and the played samples are inside the (margined) envelope
    assert d["envelope_margin_min_nm_points"] >= -collocation.ENVELOPE_TOL
    assert d["envelope_margin_min_nm"] >= 0.0


def test_bar_positions_one_source():
    bar_x, r = collocation.bar_positions()
    geo_x, geo_r, caps = collocation.clearance_geometry()
    assert geo_x == bar_x and geo_r == r == 0.010 and bar_x["bar_pivot"] == 0.0


def test_solver_cache_key_location_and_unreadable_entry(tmp_path, monkeypatch):
    """The cache (no compile here): its folder follows $BRACHIATION_MJ_CACHE_DIR and
    $XDG_CACHE_HOME, its key changes with anything that shapes the problem, and an unreadable
    entry is removed (so it is rebuilt) instead of being used."""
    from brachiation_mj.planning.collocation import cache

    monkeypatch.delenv("BRACHIATION_MJ_CACHE_DIR", raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert cache.cache_root() == tmp_path / "xdg" / "brachiation_mj" / "collocation"
    monkeypatch.setenv("BRACHIATION_MJ_CACHE_DIR", str(tmp_path / "c"))
    assert cache.cache_root() == tmp_path / "c" / "collocation"
    opts = {"ipopt.tol": 1e-8}
    spec = collocation.ProblemSpec(PAPER_ROBOT, collocation.problem().motor, 71, "l2", True)
    key = cache.problem_key(spec, opts)
    assert key == cache.problem_key(spec.replace(), dict(opts))
    others = {
        cache.problem_key(spec.replace(robot=PAPER_ROBOT.replace(m2=0.9)), opts),
        cache.problem_key(spec.replace(knots=41), opts),
        cache.problem_key(spec.replace(objective="l1"), opts),
        cache.problem_key(spec, {"ipopt.tol": 1e-9}),
    }
    assert key not in others and len(others) == 4
    entry = cache.cache_root() / key
    entry.mkdir(parents=True)
    (entry / "meta.npz").write_bytes(b"not an npz")
    assert cache.load(key, {"solver": {}}) is None and not entry.exists()
    assert cache.load(key, {"solver": {}}) is None  # no entry: a miss, nothing raised
    with pytest.raises(ParameterError, match="cache"):
        collocation.CollocationProblem(knots=20, cache="maybe")


@pytest.mark.parametrize("hand", [1, 2])
def test_every_constraint_row_depends_on_a_free_variable(hand):
    """No row of the NLP is a constant of the boundary postures (Q and V fixed at the two end
    points). The final posture has the hook on bar_target, so its clearance row there is zero
    to rounding (+1e-15 for hand 1): kept, IPOPT could not move its slack, and warm least-slack
    solves stalled with a multiplier of 1e27."""
    from brachiation_mj.planning.collocation.problem import problem
    from brachiation_mj.planning.gaps import swing_gap

    gap = swing_gap(hand, (0.24, 0.24), (0.0, 0.0), PAPER_ROBOT, 0.0)
    prob = problem(gap.planning_robot(PAPER_ROBOT), gap=gap)
    M = prob.M
    fixed = np.zeros(prob.n_x, dtype=bool)
    for base in (0, 3 * M):  # Q and V, points 0 and M - 1
        fixed[base : base + 3] = fixed[base + 3 * (M - 1) : base + 3 * M] = True
    fixed[9 * M] = True  # T, fixed in every fixed-T solve
    jac = prob.functions.solvers["solver"].get_function("nlp_jac_g").sparsity_out(1)
    rows, cols = (np.array(v) for v in jac.get_triplet())
    assert jac.size1() == prob.n_g == len(prob.functions.lbg)
    free_rows = np.unique(rows[~fixed[cols]])
    assert len(free_rows) == prob.n_g, sorted(set(range(prob.n_g)) - set(free_rows.tolist()))[:10]


def test_one_background_build_at_a_time(tmp_path, monkeypatch):
    """The background compile (no process started here): a second build is not started while
    one is under way (its marker fresh), one whose marker is stale is; the marker holds the key
    and the spec the worker rebuilds the problem from."""
    import pickle
    import subprocess

    from brachiation_mj.planning.collocation import cache

    monkeypatch.setenv("BRACHIATION_MJ_CACHE_DIR", str(tmp_path))
    started = []
    monkeypatch.setattr(subprocess, "Popen", lambda cmd, **kw: started.append(cmd) or object())
    spec = collocation.ProblemSpec(knots=21)
    assert cache.build_in_background("a" * 32, spec) and len(started) == 1
    assert started[0][1:3] == ["-m", "brachiation_mj.planning.collocation.compile_worker"]
    job = pickle.loads(cache.build_marker("a" * 32).read_bytes())
    assert job == {"key": "a" * 32, "spec": spec}
    assert not cache.build_in_background("b" * 32, spec) and len(started) == 1  # one at a time
    import os

    old = cache.build_marker("a" * 32)
    os.utime(old, (0, 0))  # a build that died long ago
    assert cache.build_in_background("b" * 32, spec) and len(started) == 2


@pytest.mark.slow
def test_virtual_machine_and_compiled_solver_give_the_same_swing(tmp_path, monkeypatch):
    """A fresh cache: the default mode solves in CasADi's virtual machine while the compiled
    solver is built in the background; once it is on disk, the kept problem switches to it,
    and the swing at the least-effort T and the window search come out the same (the compiled
    functions evaluate the same IEEE operations: equal to the last bit here, within solver
    tolerance by contract)."""
    import time

    from brachiation_mj.planning.collocation import cache

    monkeypatch.setenv("BRACHIATION_MJ_CACHE_DIR", str(tmp_path))
    gap_robot = PAPER_ROBOT
    vm = collocation.problem(gap_robot, knots=41)
    assert vm.cache_path is None and cache.compiler_available()
    vm_auto = collocation.solve("auto", knots=41)
    vm_fixed = collocation.solve(vm_auto.T, knots=41)
    deadline = time.monotonic() + 600
    while not cache.has_entry(vm.cache_key) and time.monotonic() < deadline:
        time.sleep(0.5)
    assert collocation.problem(gap_robot, knots=41).cache_path == cache.cache_root() / vm.cache_key
    compiled_auto = collocation.solve("auto", knots=41)
    compiled_fixed = collocation.solve(vm_auto.T, knots=41)
    for a, b in ((vm_auto, compiled_auto), (vm_fixed, compiled_fixed)):
        assert a.feasible and b.feasible and a.T == b.T and a.window_s == b.window_s
        assert b.effort_n2m2s == pytest.approx(a.effort_n2m2s, rel=1e-12)
        np.testing.assert_allclose(b.trajectory.u, a.trajectory.u, rtol=0, atol=1e-9)
