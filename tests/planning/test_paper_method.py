"""The paper's trajectory finding (section 3): profiles, RK4 rollout, scores, search."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import simpson, solve_ivp
from scipy.interpolate import CubicSpline

from brachiation_mj.errors import ParameterError, StateError
from brachiation_mj.planning import paper_method as pm
from brachiation_mj.planning.trajectory import Trajectory
from brachiation_mj.robot import dynamics, motor
from brachiation_mj.robot.params import (
    BAR_RADIUS,
    DT,
    FINAL_POSTURE,
    INITIAL_POSTURE,
    PAPER_MOTOR,
    bar_spacing,
)

T = 0.7
VIA = np.radians([[34.35, 33.05, -12.92], [10.0, 0.0, -10.0], [60.0, -40.0, 80.0]])


@pytest.fixture(scope="module")
def found():
    """A small but complete search (random stage + one refinement)."""
    return pm.find(T, n_candidates=256, n_starts=1, seed=3)


# ------------------------------------------------------------------ profiles


@pytest.mark.parametrize("profile", pm.THETA2_PROFILES)
def test_theta2_profile_ends_and_derivatives(profile):
    t = np.linspace(0.0, T, 1401)
    pos, vel, acc = pm.theta2T(t, T, profile)
    assert pos[0] == pytest.approx(INITIAL_POSTURE[1], abs=1e-15)
    assert pos[-1] == pytest.approx(FINAL_POSTURE[1], abs=1e-14)
    # analytic derivatives against central differences (O(h^2) ~ 1e-6 here)
    h = t[1] - t[0]
    np.testing.assert_allclose(np.gradient(pos, h)[1:-1], vel[1:-1], atol=2e-4)
    np.testing.assert_allclose(np.gradient(vel, h)[1:-1], acc[1:-1], atol=2e-3)
    if profile == "quintic":
        assert abs(vel[0]) < 1e-15 and abs(vel[-1]) < 1e-12
        assert abs(acc[0]) < 1e-15 and abs(acc[-1]) < 1e-10
        # peak speed of a quintic rest-to-rest move: 15/8 of the mean speed, at T/2
        assert vel.max() == pytest.approx(15 / 8 * (FINAL_POSTURE[1] - INITIAL_POSTURE[1]) / T, rel=1e-12)
    else:
        np.testing.assert_allclose(vel, (FINAL_POSTURE[1] - INITIAL_POSTURE[1]) / T, rtol=1e-14)
        assert np.all(acc == 0.0)


@pytest.mark.parametrize("bc", pm.SPLINE_BCS)
def test_theta3_spline_passes_knots_and_meets_end_conditions(bc):
    via = VIA[2]
    knots = pm.via_times(T, 3)
    np.testing.assert_allclose(knots, [0.0, 0.175, 0.35, 0.525, 0.7], atol=1e-15)
    pos, vel, acc = pm.theta3T(knots, via, T, bc)
    np.testing.assert_allclose(pos, [INITIAL_POSTURE[2], *via, FINAL_POSTURE[2]], atol=1e-14)
    if bc == "natural":
        np.testing.assert_allclose(acc[[0, -1]], 0.0, atol=1e-12)
    else:
        np.testing.assert_allclose(vel[[0, -1]], 0.0, atol=1e-12)
    # the basis form equals a spline fitted to this candidate alone
    t = np.linspace(0.0, T, 97)
    ref = CubicSpline(knots, [INITIAL_POSTURE[2], *via, FINAL_POSTURE[2]], bc_type=bc)
    for d, got in enumerate(pm.theta3T(t, via, T, bc)):
        np.testing.assert_allclose(got, ref(t, d), rtol=1e-12, atol=1e-12)


def test_theta3_batch_shapes_and_linearity():
    t = np.linspace(0.0, T, 11)
    pos, _, _ = pm.theta3T(t, VIA, T)
    assert pos.shape == (3, 11)
    for i in range(3):
        np.testing.assert_allclose(pos[i], pm.theta3T(t, VIA[i], T)[0], atol=1e-15)
    B, _, _ = pm.theta3_basis(t, T, 3)
    np.testing.assert_allclose(B.sum(axis=1), 1.0, atol=1e-14)  # constants are reproduced


# ------------------------------------------------------------------ rollout


def test_rollout_batch_equals_one_at_a_time_and_chunking():
    r = pm.rollout(VIA, T)
    r_chunked = pm.rollout(VIA, T, chunk_size=2)
    for i in range(3):
        one = pm.rollout(VIA[i], T)
        assert one.E1[0] == pytest.approx(r.E1[i], rel=1e-13)
        assert one.E2[0] == pytest.approx(r.E2[i], rel=1e-12, abs=1e-14)
    # the same numbers up to the rounding of the BLAS matrix product (batch-size dependent)
    np.testing.assert_allclose(r.E1, r_chunked.E1, rtol=1e-14)
    np.testing.assert_allclose(r.theta1_end_rad, r_chunked.theta1_end_rad, rtol=1e-14)


@pytest.mark.parametrize("profile,bc", [("quintic", "natural"), ("constant", "clamped")])
def test_rollout_arrays_obey_eqs_3_1_to_3_3(profile, bc):
    r = pm.rollout(VIA, T, theta2_profile=profile, bc=bc, return_arrays=True)
    a = r.arrays
    q, qd, qdd, u = a["q"], a["qd"], a["qdd"], a["u"]
    assert q.shape == (351, 3, 3) and u.shape == (351, 3, 2)
    np.testing.assert_allclose(q[0], np.broadcast_to(INITIAL_POSTURE, (3, 3)), atol=1e-14)
    assert np.all(qd[0, :, 0] == 0.0)
    np.testing.assert_allclose(qdd[..., 0], dynamics.theta1_acceleration(q, qd, qdd[..., 1], qdd[..., 2]), atol=1e-12)
    np.testing.assert_allclose(u, dynamics.shoulder_torques(q, qd, qdd), atol=1e-13)
    t2 = pm.theta2T(a["t"], T, profile)
    t3 = pm.theta3T(a["t"], VIA, T, bc)
    for d in range(3):
        arr = (q, qd, qdd)[d]
        np.testing.assert_allclose(arr[:, :, 1], np.broadcast_to(t2[d][:, None], (351, 3)), atol=1e-12)
        np.testing.assert_allclose(arr[:, :, 2], t3[d].T, atol=1e-11)
    # U4, E1, E2 from their definitions (eqs. 3-4, 3-5)
    w = pm.default_weights(T)
    u4 = np.abs(u).sum(axis=(0, 2))
    np.testing.assert_allclose(r.E1, w.Q1 * u4 + w.Q2 * np.abs(qd[-1, :, 2]), rtol=1e-13)
    np.testing.assert_allclose(r.E2, np.abs(w.Q3 * (FINAL_POSTURE[0] - q[-1, :, 0])), rtol=1e-12)
    np.testing.assert_allclose(r.u_peak_nm, np.abs(u).max(axis=0), rtol=1e-15)


def _reference_theta1(via, t_eval):
    """theta1 of eq. 3-1 by DOP853 (rtol 1e-12), restarted at every spline knot."""

    def rhs(t, y):
        t2 = pm.theta2T(t, T)
        t3 = pm.theta3T(t, via, T)
        q = np.array([y[0], t2[0], t3[0]])
        qd = np.array([y[1], t2[1], t3[1]])
        return [y[1], float(dynamics.theta1_acceleration(q, qd, t2[2], t3[2]))]

    out = np.empty(t_eval.size)
    y = [INITIAL_POSTURE[0], 0.0]
    knots = pm.via_times(T, len(via))
    for a, b in zip(knots[:-1], knots[1:]):
        sol = solve_ivp(rhs, (a, b), y, method="DOP853", rtol=1e-12, atol=1e-13, dense_output=True)
        m = (t_eval >= a) & (t_eval <= b)
        out[m] = sol.sol(t_eval[m])[0]
        y = sol.y[:, -1]
    return out


def test_rk4_theta1_matches_an_adaptive_integrator():
    """Classic RK4 at DT = 2 ms against DOP853 on the same eq. 3-1.

    K = 4 puts the knots (where the jerk of theta3 jumps) on the DT grid: RK4 keeps its
    O(DT^4) accuracy (measured 5e-9 rad). With the default K = 3 the knots (0.175 s, ...)
    fall in the middle of a step and the steps across them lose order: 2.2e-5 rad, back to
    1e-10 rad at DT = 1 ms where the knots are grid points again.
    """
    via4 = np.radians([60.0, -40.0, 80.0, 20.0])
    r = pm.rollout(via4, T, return_arrays=True)
    t = r.arrays["t"]
    assert np.max(np.abs(r.arrays["q"][:, 0, 0] - _reference_theta1(via4, t))) < 2e-8
    via3 = VIA[2]
    r = pm.rollout(via3, T, return_arrays=True)
    err = np.max(np.abs(r.arrays["q"][:, 0, 0] - _reference_theta1(via3, t)))
    assert 1e-6 < err < 5e-5
    r = pm.rollout(via3, T, return_arrays=True, dt=0.001)
    assert np.max(np.abs(r.arrays["q"][:, 0, 0] - _reference_theta1(via3, r.arrays["t"]))) < 1e-9


def test_rk4_is_fourth_order():
    via = np.radians([60.0, -40.0, 80.0, 20.0])  # knots on the grid for all three steps
    ends = [pm.rollout(via, T, dt=dt).theta1_end_rad[0] for dt in (0.004, 0.002, 0.001)]
    ratio = (ends[0] - ends[1]) / (ends[1] - ends[2])
    assert 14.0 < ratio < 18.0  # 2^4 = 16


def test_energy_balance_along_a_rollout():
    """d(total energy)/dt = U2 theta2' + U3 theta3' - mu1 theta1'^2 (the only power flows)."""
    r = pm.rollout(np.radians([60.0, -40.0, 80.0, 20.0]), T, return_arrays=True)
    a = r.arrays
    q, qd, u = a["q"][:, 0], a["qd"][:, 0], a["u"][:, 0]
    energy = dynamics.total_energy(q, qd)
    power = u[:, 0] * qd[:, 1] + u[:, 1] * qd[:, 2] - 0.005 * qd[:, 0] ** 2
    work = simpson(power, x=a["t"])
    assert abs(energy[-1] - energy[0]) > 0.1  # the motors do real work on this candidate
    # Simpson's rule on 351 samples (power peaks at 55 W here): ~1e-7 J of quadrature error
    assert energy[-1] - energy[0] == pytest.approx(work, abs=1e-6)


# ------------------------------------------------------------------ scores and search


def test_default_weights():
    w = pm.default_weights(T)
    assert w.Q1 == pytest.approx(1.0 / (351 * PAPER_MOTOR.stall_torque), rel=1e-15)
    assert w.Q2 == pytest.approx(1.0 / PAPER_MOTOR.no_load_speed, rel=1e-15)
    assert w.Q3 == pytest.approx(bar_spacing() / BAR_RADIUS, rel=1e-15)
    assert w.Q3 == pytest.approx(24.934, abs=1e-3)


def test_custom_weights_scale_scores():
    base = pm.rollout(VIA, T)
    w = pm.default_weights(T)
    doubled = pm.rollout(VIA, T, weights=pm.Weights(2 * w.Q1, 2 * w.Q2, 3 * w.Q3))
    np.testing.assert_allclose(doubled.E1, 2 * base.E1, rtol=1e-14)
    np.testing.assert_allclose(doubled.E2, 3 * base.E2, rtol=1e-14)


def test_found_trajectory_satisfies_the_equations_of_motion(found, tmp_path):
    for tr in (found.trajectory, Trajectory.load(found.trajectory.save(tmp_path / "p.npz"))):
        assert tr.method == "paper" and tr.t.size == 351 and tr.T == pytest.approx(T, abs=1e-15)
        np.testing.assert_allclose(tr.u, dynamics.inverse_dynamics(tr.q, tr.qd, tr.qdd)[:, 1:], rtol=0, atol=1e-13)
        A = dynamics.mass_matrix(tr.q)
        W = dynamics.bias_forces(tr.q, tr.qd)
        residual = np.einsum("kj,kj->k", A[:, 0, :], tr.qdd) + W[:, 0]
        assert np.max(np.abs(residual)) < 1e-13
        np.testing.assert_allclose(tr.q[0], INITIAL_POSTURE, atol=1e-14)
        np.testing.assert_allclose(tr.qd[0, :2], 0.0, atol=1e-14)
        # the natural spline (the paper's) starts link 3 moving: theta3'(0) != 0
        assert tr.qd[0, 2] == pytest.approx(pm.theta3T(0.0, found.via_points_rad, T)[1], abs=1e-12)
        assert abs(tr.qd[0, 2]) > 0.1


def test_found_result_figures(found):
    r = found
    tr = r.trajectory
    # the paper method reaches theta1f (E2 ~ 0) at a small torque cost, but link 1 still moves
    assert r.E2 < 1e-6 and abs(r.theta1_end_error_rad) < 1e-7
    assert r.theta1_end_rad == pytest.approx(FINAL_POSTURE[0], abs=1e-7)
    # the best swing of the default search (K=3, quintic, natural): E1 = 0.124862 (several
    # seeds and sizes agree to 2e-6); a small search must get within 1e-4 of it
    assert 0.1248 < r.E1 < 0.1250
    assert r.theta1_velocity_end_rad_s == pytest.approx(tr.qd[-1, 0], abs=0)
    assert abs(r.theta1_velocity_end_rad_s) > 0.5  # not at rest: link 1 swings on past the bar
    assert r.end_velocity_max_abs_rad_s == pytest.approx(np.abs(tr.qd[-1]).max(), abs=0)
    assert r.torque_peaks_nm == (np.abs(tr.u[:, 0]).max(), np.abs(tr.u[:, 1]).max())
    m = min(motor.envelope_margin(tr.u[:, 0], tr.qd[:, 1]).min(), motor.envelope_margin(tr.u[:, 1], tr.qd[:, 2]).min())
    assert r.envelope_margin_min_nm == pytest.approx(m, abs=0)
    assert r.feasible == (m >= 0) and r.feasible
    assert r.effort_n2m2s == pytest.approx(np.trapezoid((tr.u**2).sum(axis=1), tr.t), rel=1e-14)
    assert (r.E1, r.E2) == pytest.approx(pm.score(tr), rel=1e-12, abs=1e-15)
    assert r.objective <= r.info["search"]["objective_random_search"]
    assert tr.info["via_points_rad"] == pytest.approx(list(r.via_points_rad), abs=0)
    assert r.summary()["feasible"] is True
    assert (
        r.summary()["effort"] == r.effort_n2m2s and r.summary()["end_velocity_max_abs"] == r.end_velocity_max_abs_rad_s
    )


def test_score_of_any_trajectory_matches_rollout():
    via = VIA[1]
    r = pm.rollout(via, T)
    tr = pm.build_trajectory(via, T)
    e1, e2 = pm.score(tr)
    assert e1 == pytest.approx(r.E1[0], rel=1e-12)
    assert e2 == pytest.approx(r.E2[0], rel=1e-9)


def test_search_is_seeded_and_reports_progress():
    from brachiation_mj.checks import tqdm_progress

    calls = []

    class Bar:  # the part of tqdm's interface tqdm_progress uses
        n = 0
        total = None

        def update(self, k):
            self.n += k

        def set_postfix_str(self, s, refresh=True):
            self.what = s

    bar = Bar()
    a = pm.find(
        T, n_candidates=64, refine=False, seed=7, progress=lambda done, total, what: calls.append((done, total, what))
    )
    b = pm.find(T, n_candidates=64, refine=False, seed=7, progress=tqdm_progress(bar))
    c = pm.find(T, n_candidates=64, refine=False, seed=8)
    np.testing.assert_array_equal(a.via_points_rad, b.via_points_rad)
    assert not np.array_equal(a.via_points_rad, c.via_points_rad)
    assert calls == [(64, 64, "random search")]
    assert bar.n == 64 == b.n_rollouts and bar.total == 64 and bar.what == "random search"
    d = b.to_dict()
    assert d["via_points_rad"] == list(b.via_points_rad) and d["info"]["search"]["seed"] == 7


# ------------------------------------------------------------------ bad input


@pytest.mark.parametrize("bad_T", [0.0, -0.7, 0.7001, math.nan, math.inf])
def test_bad_swing_time(bad_T):
    with pytest.raises(ParameterError, match="T"):
        pm.rollout(VIA[0], bad_T)
    with pytest.raises(ParameterError, match=repr(bad_T)):
        pm.find(bad_T)


@pytest.mark.parametrize("bad_K", [0, -1, 2.5, True])
def test_bad_K(bad_K):
    with pytest.raises(ParameterError, match="K"):
        pm.find(T, K=bad_K)


def test_bad_via_points_and_options():
    with pytest.raises(StateError, match="nan"):
        pm.rollout([0.1, math.nan, 0.2], T)
    with pytest.raises(StateError, match="shape"):
        pm.rollout(np.zeros((2, 2, 2)), T)
    with pytest.raises(ParameterError, match="'cubic'"):
        pm.rollout(VIA, T, bc="cubic")
    with pytest.raises(ParameterError, match="'linear'"):
        pm.theta2T(0.1, T, "linear")
    with pytest.raises(ParameterError, match="Q3"):
        pm.Weights(1.0, 1.0, -1.0)
    with pytest.raises(ParameterError, match="n_candidates"):
        pm.find(T, n_candidates=0)
    with pytest.raises(ParameterError, match="chunk_size"):
        pm.rollout(VIA, T, chunk_size=0)
    # T must be a whole number of steps: 0.7 s is 350 steps of DT, not of 1.5 DT = 3 ms.
    with pytest.raises(ParameterError, match=r"T=0\.7 s is not a whole number of DT=0\.003 s steps"):
        pm.rollout(VIA[0], T, dt=1.5 * DT)


# ------------------------------------------------------------------ eq. 2-9 stated once


def test_rollout_terms_are_dynamics_eq_3_1_to_3_3():
    """The rollout's affine form of eq. 3-1 and its eqs. 3-2/3-3 (robot.dynamics) equal the
    general statements at random states, and the lumped constants rebuild A."""
    rng = np.random.default_rng(1)
    q = rng.uniform(-np.pi, np.pi, (200, 3))
    qd = rng.uniform(-15.0, 15.0, (200, 3))
    a2, a3 = rng.uniform(-200.0, 200.0, (2, 200))
    terms = dynamics.theta1_acceleration_terms(
        (np.cos(q[:, 1]), np.sin(q[:, 1])), (np.cos(q[:, 2]), np.sin(q[:, 2])), (qd[:, 1], qd[:, 2]), (a2, a3)
    )
    acc1 = terms.al * qd[:, 0] + terms.be + terms.ga * np.sin(q[:, 0]) + terms.de * np.cos(q[:, 0])
    ref = dynamics.theta1_acceleration(q, qd, a2, a3)
    np.testing.assert_allclose(acc1, ref, rtol=0, atol=1e-11 * np.abs(ref).max())
    u2, u3 = dynamics.shoulder_torques_from_terms(terms, np.sin(q[:, 0]), np.cos(q[:, 0]), qd[:, 0], acc1)
    u = dynamics.shoulder_torques(q, qd, np.stack([acc1, a2, a3], axis=-1))
    np.testing.assert_allclose(np.stack([u2, u3], -1), u, rtol=0, atol=1e-10 * np.abs(u).max())
    c = dynamics.lumped_constants()
    A = dynamics.mass_matrix(q)
    c23, c3 = np.cos(q[:, 1] + q[:, 2]), np.cos(q[:, 2])
    np.testing.assert_allclose(A[:, 0, 0], c.a0 + 2.0 * (c.h2 * c23 + c.h3 * c3), rtol=1e-14)
    assert dynamics.shoulder_inertias() == (A[0, 1, 1], A[0, 2, 2])
    assert dynamics.shoulder_inertias()[0] == pytest.approx(0.00394, abs=5e-6)  # Table 2: J2
    assert dynamics.shoulder_inertias()[1] == pytest.approx(0.0140, abs=5e-5)  # J3


def test_paper_result_uses_the_shared_metrics(found):
    from brachiation_mj.planning import metrics

    tr = found.trajectory
    assert found.effort_n2m2s == metrics.effort(tr.t, tr.u)
    assert found.envelope_margin_min_nm == metrics.envelope_margin_min(tr.u, tr.qd[:, 1:])
    assert (found.E1, found.E2) == metrics.score(tr, pm.default_weights(T))
    assert pm.score is metrics.score and pm.Weights is metrics.Weights
