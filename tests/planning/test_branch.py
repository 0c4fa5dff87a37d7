"""The branch of a swing problem: the shipped branches, their file and the window answer from them."""

import numpy as np
import pytest

from brachiation_mj.planning.collocation import branch
from brachiation_mj.planning.collocation.search import swing_problem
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
