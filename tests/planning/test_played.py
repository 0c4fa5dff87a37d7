"""The verdict of a swing (the envelope at the played samples) and its agreement with the window."""

import numpy as np
import pytest

from brachiation_mj.planning import collocation
from brachiation_mj.planning.collocation.played import needed_backoff, played_margins
from brachiation_mj.planning.collocation.result import measure, verdict
from brachiation_mj.robot.motor import envelope_margin
from brachiation_mj.robot.params import DT


def played_margin_min(result) -> float:
    """The least margin (N m) inside the full envelope over the trajectory's samples."""
    tr = result.trajectory
    return float(envelope_margin(tr.u, tr.qd[:, 1:]).min())


def test_verdict_has_no_tolerance():
    assert verdict(True, 0.0, 0.0)
    assert not verdict(True, -1e-9, 0.0)  # the least shortfall at a sample fails a swing
    assert not verdict(False, 1.0, 0.0)
    assert not verdict(True, 1.0, -1e-3)  # a capsule inside a bar


def test_swing_reported_feasible_is_inside_the_envelope_at_every_played_sample(least_effort):
    assert least_effort.feasible
    assert played_margin_min(least_effort) >= 0.0
    assert least_effort.envelope_margin_min_nm >= 0.0


def test_refined_swing_at_an_active_bound_holds_the_envelope_at_its_samples():
    """Inside the window near its lower edge the envelope is active; the interpolants between
    collocation points would overshoot it, and the refinement backs the rows off there."""
    r = collocation.solve(0.62)
    assert r.feasible
    assert played_margin_min(r) >= 0.0 == pytest.approx(r.envelope_margin_min_nm, abs=1e-3)


def test_needed_backoff_raises_the_rows_of_the_intervals_with_a_sample_outside():
    prob = collocation.problem()
    sol = prob.unpack(prob.initial_guess(0.4))  # a fast swing: torques beyond the stall torque
    t, env = played_margins(prob, sol)
    assert t[1] - t[0] == pytest.approx(DT) and (env < 0).any()
    back = needed_backoff(prob, sol)
    assert back is not None and np.all(back >= prob.backoff()) and back.max() > prob.backoff().max()


def window_grid(window, step):
    """Ts (s) on a ``step`` grid inside ``window`` and one step outside each edge."""
    lo, hi = window
    inside = np.arange(np.ceil(lo / step) * step, hi + 1e-9, step)
    return [round(float(T), 3) for T in inside], (round(lo - step, 3), round(hi + step, 3))


@pytest.mark.parametrize("step", [0.03])
def test_fixed_T_solves_agree_with_the_window_of_hand_2(least_effort, step):
    inside, outside = window_grid(least_effort.window_s, step)
    for T in inside:
        r = collocation.solve(T)
        assert r.feasible, T
        assert played_margin_min(r) >= 0.0
    for T in outside:
        assert not collocation.solve(T).feasible, T


@pytest.mark.slow
@pytest.mark.parametrize(
    "hand, dock",
    [
        (1, 0.06),
        (1, 0.0),
        (2, 0.0),
    ],
)
def test_fixed_T_solves_agree_with_the_window(hand, dock):
    w = collocation.solve("auto", hand=hand, dock_time_s=dock)
    inside, outside = window_grid(w.window_s, 0.01)
    for T in inside:
        r = collocation.solve(T, hand=hand, dock_time_s=dock)
        assert r.feasible, T
        assert played_margin_min(r) >= 0.0
    for T in outside:
        assert not collocation.solve(T, hand=hand, dock_time_s=dock).feasible, T


def best_of_starts(T, n, **gap):
    """The least effort (N^2 m^2 s) among the motor-feasible swings from ``n`` starting guesses
    at ``T`` (each the envelope free first, then least effort, refined), and how many passed."""
    from brachiation_mj.planning.collocation.branch import feasible
    from brachiation_mj.planning.collocation.played import refine
    from brachiation_mj.planning.collocation.swing_problem import swing_problem
    from brachiation_mj.planning.collocation.violation import starting_guesses

    prob = swing_problem(**gap).prob
    efforts = []
    for _, x in starting_guesses(prob, T, n, seed=0):
        free = prob.solve_nlp((T, T), x, mode="free")
        sol = refine(prob, prob.solve_nlp((T, T), free["x"] if free["success"] else x, mode="effort"))
        if feasible(prob, sol, T, 0.0):
            efforts.append(measure(prob, sol, 0.0, 0.0).effort_n2m2s)
    return min(efforts, default=np.inf), len(efforts)


@pytest.mark.slow
def test_fixed_T_effort_is_within_1_percent_of_the_best_of_8_starts():
    """Near the window's lower edge (hand 2, 0.62 s: the envelope active) the swing from the
    branch is at most 1 % above the least effort of 8 independent starts, where any passes."""
    r = collocation.solve(0.62, hand=2)
    best, passed = best_of_starts(0.62, 8, hand=2)
    assert r.feasible
    assert r.effort_n2m2s <= 1.01 * best, (r.effort_n2m2s, best, passed)
