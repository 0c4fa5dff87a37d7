"""The branch of a swing problem: the shipped branches, their file and the window answer from them."""

import numpy as np
import pytest

from brachiation_mj.planning.collocation import branch
from brachiation_mj.planning.collocation.swing_problem import swing_problem
from brachiation_mj.planning.collocation.window import solve_window


def shipped_path(options):
    sp = swing_problem(**options)
    return branch.shipped_root() / f"{branch.branch_key(sp.prob, sp.margin, sp.T_range, sp.seed, sp.guesses)}.npz", sp


def test_the_shipped_branches_are_those_of_the_current_problems():
    """A change to the problem's statement or to the modules the key reads needs
    ``python scripts/ship_branches.py``; until then the shipped files are of other keys."""
    paths = [shipped_path(options)[0] for options in branch.SHIPPED]
    missing = [p.name for p in paths if not p.is_file()]
    assert not missing, f"run `python scripts/ship_branches.py`: no shipped branch {missing}"
    assert sorted(p.name for p in branch.shipped_root().glob("*.npz")) == sorted(p.name for p in paths)


def test_a_branch_round_trips_through_its_file(tmp_path):
    path, sp = shipped_path({"hand": 2})
    b = branch.load(path, sp.prob, remove=False)
    assert b is not None and b.window is not None and b.saved_T in b.effort
    branch.save(tmp_path / "b.npz", b)
    again = branch.load(tmp_path / "b.npz", sp.prob)
    assert again is not None
    assert again.window == b.window and again.saved_T == b.saved_T
    for kind in ("slack", "effort"):
        got, want = getattr(again, kind), getattr(b, kind)
        assert sorted(got) == sorted(want)
        for T in want:
            np.testing.assert_array_equal(got[T]["x"], want[T]["x"])
            np.testing.assert_array_equal(got[T]["lam"][1], want[T]["lam"][1])
    np.testing.assert_array_equal(again.anchor["x"], b.anchor["x"])
    assert sorted(again.answers) == sorted(b.answers) == list(branch.ANSWER_TIMES)
    for T, want in b.answers.items():
        assert again.answers[T]["mode"] == want["mode"]
        np.testing.assert_array_equal(again.answers[T]["x"], want["x"])


def test_the_shipped_answers_agree_with_the_window_and_are_what_the_fixed_t_solve_gives():
    """Each shipped branch answers at every T of ANSWER_TIMES: feasible (a least-effort swing
    that passes the verdict) exactly inside its window, else the least-violation swing; and the
    answer solved afresh on the branch (answer_on) at three of them (inside, just outside, far
    outside) is the stored one."""
    from brachiation_mj.planning.collocation.fixed_time import answer_on
    from brachiation_mj.planning.collocation.result import measure

    for options in branch.SHIPPED:
        path, sp = shipped_path(options)
        b = branch.load(path, sp.prob, remove=False)
        for T, sol in b.answers.items():
            assert (sol["mode"] == "effort") == b.inside(T), (options, T)
            if sol["mode"] == "effort":
                assert branch.feasible(sp.prob, sol, T, sp.margin), (options, T)
    path, sp = shipped_path({"hand": 2})
    b = branch.load(path, sp.prob, remove=False)
    inside = min((T for T in b.answers if b.inside(T)), key=lambda T: abs(T - 0.63))
    near = max(T for T in b.answers if T < b.window[0])
    for T in (inside, near, 0.7):
        fresh, sol = answer_on(sp.prob, b, T, sp.margin, sp.guesses, sp.seed, lambda _m: None, 0.0)
        stored = b.answers[T]
        assert fresh.feasible == (stored["mode"] == "effort"), T
        if fresh.feasible:
            assert fresh.effort_n2m2s == pytest.approx(measure(sp.prob, stored, sp.margin, 0.0).effort_n2m2s, rel=1e-9)
        else:
            assert fresh.least_violation_nm == pytest.approx(stored["s"], rel=1e-9, abs=1e-12), T


def test_an_unreadable_branch_file_is_removed_and_not_trusted(tmp_path):
    path = tmp_path / "broken.npz"
    path.write_bytes(b"not a branch")
    assert branch.load(path, swing_problem(hand=2).prob) is None
    assert not path.exists()


def test_every_least_effort_swing_of_a_shipped_branch_passes_the_verdict():
    for options in branch.SHIPPED:
        path, sp = shipped_path(options)
        b = branch.load(path, sp.prob, remove=False)
        assert b is not None and b.effort, options
        for T, sol in b.effort.items():
            assert branch.feasible(sp.prob, sol, T, sp.margin), (options, T)
            assert b.inside(T) or T == b.anchor["T"], (options, T)


@pytest.mark.slow
def test_the_window_answer_from_the_shipped_branch_is_the_window_search_s():
    """solve("auto") reads a known branch; the window search computed afresh gives the same
    window, optimum and swing, to the bit."""
    path, sp = shipped_path({"hand": 2})
    res, found = solve_window(sp.prob, sp.margin, sp.seed, sp.guesses, sp.T_range, lambda _m: None, 0.0)
    stored = branch.load(path, sp.prob, remove=False)
    assert found.window == stored.window and found.saved_T == stored.saved_T
    np.testing.assert_array_equal(found.effort[found.saved_T]["x"], stored.effort[stored.saved_T]["x"])
    from brachiation_mj.planning import collocation

    auto = collocation.solve("auto", hand=2)
    assert auto.window_s == res.window_s and auto.effort_n2m2s == res.effort_n2m2s and auto.T == res.T
