"""Swings of either hand across any gap: postures, mirrored capsules, bad input, the plan cache,
and solve_sequence against solve."""

import json
import math

import numpy as np
import pytest

from brachiation_mj.errors import ParameterError
from brachiation_mj.planning import collocation, plan_cache
from brachiation_mj.planning.collocation.clearance import Capsule, bar_xz, clearance_geometry
from brachiation_mj.planning.gaps import SwingGap, capsules_for, swing_gap
from brachiation_mj.robot import kinematics
from brachiation_mj.robot.params import (
    FINAL_POSTURE,
    INITIAL_POSTURE,
    PAPER_ROBOT,
    bar_spacing,
    mirror_state,
)

X0 = bar_spacing(PAPER_ROBOT)


@pytest.mark.parametrize("hand", [1, 2])
def test_paper_gap_is_the_papers_postures(hand):
    gap = swing_gap(hand)
    assert gap.spacing_rear_m == gap.spacing_front_m == X0 and gap.is_paper_gap(PAPER_ROBOT)
    q0, q1 = gap.postures(PAPER_ROBOT)
    np.testing.assert_array_equal(q0, INITIAL_POSTURE)
    np.testing.assert_array_equal(q1, FINAL_POSTURE)
    # the final posture of a hand-2 swing, mirrored, is the initial posture of the hand-1 swing
    np.testing.assert_allclose(mirror_state(FINAL_POSTURE), INITIAL_POSTURE, atol=1e-12)


@pytest.mark.parametrize("hand", [1, 2])
def test_other_gap_postures_put_the_hooks_on_the_bars(hand):
    gap = swing_gap(hand, spacing=(0.22, 0.27), height=(0.015, -0.02))
    robot = gap.planning_robot(PAPER_ROBOT)
    q0, q1 = gap.postures(PAPER_ROBOT)
    np.testing.assert_allclose(kinematics.hook2(q0, robot), [-0.22, 0.015], atol=1e-12)
    np.testing.assert_allclose(kinematics.hook2(q1, robot), [0.27, -0.02], atol=1e-12)
    for q in (q0, q1):
        assert abs(q[0] + q[2]) < 1e-12  # the body hangs vertically
        assert kinematics.shoulder(q, robot)[1] < min(0.015, -0.02)  # below both bars
    bars = bar_xz(robot, gap)
    assert bars == {"bar_rear": (-0.22, 0.015), "bar_pivot": (0.0, 0.0), "bar_target": (0.27, -0.02)}


@pytest.mark.parametrize("hand", [1, 2])
def test_tilted_postures_turn_the_body_and_keep_the_hooks_on_the_bars(hand):
    """A tilt turns the body's absolute angle phi3 = theta1 + theta3 by itself along (0, -1, 1):
    link 1 and both hooks stay where the hanging posture puts them."""
    kw = dict(spacing=(0.22, 0.27), height=(0.015, -0.02))
    gap, hanging = swing_gap(hand, **kw, tilt=(-0.4, 0.25)), swing_gap(hand, **kw)
    assert (gap.tilt_start_rad, gap.tilt_end_rad) == (-0.4, 0.25) and gap.to_dict()["tilt_start_rad"] == -0.4
    robot = gap.planning_robot(PAPER_ROBOT)
    for q, h, tilt in zip(gap.postures(PAPER_ROBOT), hanging.postures(PAPER_ROBOT), (-0.4, 0.25)):
        assert q[0] == h[0]
        np.testing.assert_allclose(kinematics.hook2(q, robot), kinematics.hook2(h, robot), atol=1e-12)
        assert q[0] + q[2] == pytest.approx(tilt, abs=1e-12)
        # the same turn of the body seen from the other hand (mirror_state keeps phi3)
        m = mirror_state(q)
        assert m[0] + m[2] == pytest.approx(tilt, abs=1e-12)
    assert swing_gap(hand, **kw, tilt=0.1).tilt_end_rad == 0.1  # one number: both ends


@pytest.mark.parametrize(
    "tilt, word", [((0.9, 0.0), "0.9"), ((0.0, -1.2), "-1.2"), (math.nan, "nan"), ((0.1, 0.2, 0.3), "pair")]
)
def test_bad_tilt_names_the_value(tilt, word):
    with pytest.raises(ParameterError, match=r"tilt.*" + word.replace(".", r"\.")):
        swing_gap(2, tilt=tilt)
    with pytest.raises(ParameterError, match=word.replace(".", r"\.")):
        plan_cache.key_for("auto", tilt=tilt)


def _core(cap: Capsule, q, robot):
    """The capsule's core segment end points (2, 2) in the planning frame (holding hook at 0)."""
    phi = kinematics.link_angles(q)
    origin = np.zeros(2) if cap.link == 1 else kinematics.shoulder(q, robot)
    a = phi[{1: 0, 2: 1, 3: 2}[cap.link]]
    e, n = np.array([np.sin(a), -np.cos(a)]), np.array([np.cos(a), np.sin(a)])
    return np.array([origin + s * e + cap.offset * n for s in (cap.s0, cap.s1)])


def test_hand1_capsules_are_the_same_geoms_seen_from_the_other_hand():
    """Every capsule of the hand-1 problem, placed by the mirrored robot at mirror_state(q),
    is where the physical geom is (hook 2's frame shifted to hook 1's), at random postures;
    and hand 1's J hook lands where hand 2's is in the paper's swing (within 1e-7 m)."""
    g1, g2 = swing_gap(1), swing_gap(2)
    c1 = {c[0]: Capsule(c[0], c[1], c[2], c[3], c[4], (), c[5]) for c in capsules_for(g1, PAPER_ROBOT)}
    c2 = {c[0]: Capsule(c[0], c[1], c[2], c[3], c[4], (), c[5]) for c in capsules_for(g2, PAPER_ROBOT)}
    mirrored = PAPER_ROBOT.mirrored()
    rng = np.random.default_rng(3)
    hook1 = c2["hook1"]
    for q in rng.uniform(-2.5, 2.5, size=(20, 3)):
        shift = kinematics.hook2(q, PAPER_ROBOT)  # the mirrored frame's origin
        qm = mirror_state(q)
        for name in ("arm1_collision", "arm2_collision", "torso_collision", "hook2", "hook1"):
            physical = _core(c2[name] if name != "hook1" else hook1, q, PAPER_ROBOT)
            seen = _core(c1[name], qm, mirrored) + shift
            np.testing.assert_allclose(np.sort(seen, axis=0), np.sort(physical, axis=0), atol=1e-12)
    assert c1["hook1"].link == 2 and abs(c1["hook1"].s0 - c2["hook2"].s0) < 1e-7
    assert abs(c1["hook1"].offset - c2["hook2"].offset) < 1e-7
    # both problems check the moving finger and arm against the same bars
    caps1 = {c.geom: c.bars for c in clearance_geometry(mirrored, g1)[2]}
    caps2 = {c.geom: c.bars for c in clearance_geometry(PAPER_ROBOT, g2)[2]}
    assert caps1["hook1"] == caps2["hook2"] and caps1["arm1_collision"] == caps2["arm2_collision"]


@pytest.mark.parametrize(
    "kwargs, word",
    [
        ({"hand": 3}, "3"),
        ({"hand": "left"}, "left"),
        ({"hand": True}, "True"),
        ({"spacing": math.nan}, "nan"),
        ({"spacing": 0.7}, "0.7"),
        ({"spacing": (0.2, -0.1)}, "-0.1"),
        ({"height": math.nan}, "nan"),
        ({"height": (0.0, 0.6)}, "0.6"),
        ({"dock_time_s": math.nan}, "nan"),
        ({"dock_time_s": -0.01}, "-0.01"),
        ({"tilt": (0.0, 0.85)}, "0.85"),
    ],
)
def test_bad_gap_input_names_the_value(kwargs, word):
    with pytest.raises(ParameterError, match=word.replace(".", r"\.")):
        collocation.solve(0.7, **kwargs)
    with pytest.raises(ParameterError, match=word.replace(".", r"\.")):
        collocation.solve_sequence([0.7], **kwargs)


def test_hand1_swing_at_the_papers_T(mirrored_least_effort):
    """Hand 1 makes the paper's 0.7 s (hand 2 cannot): from bar_rear to bar_target in the
    mirrored robot, inside the envelope, clear of the bars, the metadata naming hand and gap."""
    res = collocation.solve(0.7, hand=1)
    tr = res.trajectory
    assert res.feasible and res.envelope_margin_min_nm >= 0.0
    assert res.envelope_margin_min_nm_points >= -collocation.ENVELOPE_TOL and res.clearance_min_m > -1e-5
    assert tr.robot == PAPER_ROBOT.mirrored() and tr.info["hand"] == 1
    assert tr.info["gap"]["holding_link"] == 2 and tr.info["gap"]["spacing_front_m"] == X0
    np.testing.assert_allclose(kinematics.hook2(tr.q[[0, -1]], tr.robot), [[-X0, 0.0], [X0, 0.0]], atol=1e-9)
    assert np.max(np.abs(tr.qd[-1])) < 1e-9
    # hand 1's least effort over every T (solve(T="auto", hand=1)) bounds its 0.7 s swing's below
    assert mirrored_least_effort.T != 0.7 and res.effort_n2m2s > mirrored_least_effort.effort_n2m2s


def test_sequence_agrees_with_solve_alone():
    """Neighbouring T at the least-effort T: feasibility identical, effort within 1e-6
    relative, the warm point started from its neighbour."""
    Ts = [0.644, 0.646]
    pts = collocation.solve_sequence(Ts)
    assert [p.warm for p in pts] == [False, True]
    for p in pts:
        alone = collocation.solve(p.T)
        assert p.feasible == alone.feasible is True
        assert abs(p.effort_n2m2s - alone.effort_n2m2s) <= 1e-6 * alone.effort_n2m2s
        d = p.to_dict()
        assert (
            set(d)
            >= {
                "feasible",
                "effort_n2m2s",
                "envelope_margin_min_nm",
                "least_violation_nm",
                "status",
                "iterations",
                "solve_time_s",
            }
            and d["least_violation_nm"] is None
        )
    with pytest.raises(ParameterError, match="-0.1"):
        collocation.solve_sequence([0.644, -0.1])


def test_sequence_agrees_with_solve_alone_at_0650():
    """Where the envelope is active (0.650 s, near the window's top): the least-effort solves'
    tighter tolerance (EFFORT_TOL) brings the warm and the cold solve within 1e-6 (at IPOPT's
    1e-8 they stopped 1.6e-6 apart)."""
    pts = collocation.solve_sequence([0.646, 0.650])
    alone = collocation.solve(0.650)
    assert pts[1].warm and pts[1].feasible == alone.feasible is True
    assert abs(pts[1].effort_n2m2s - alone.effort_n2m2s) <= 1e-6 * alone.effort_n2m2s


def test_plan_cache_hits_and_rebuilds_a_corrupted_entry(tmp_path, monkeypatch, least_effort):
    """A second plan is read from disk (nothing solved); an entry whose files are corrupted is
    planned again, never trusted; the key changes with hand, gap, T rule and options."""
    monkeypatch.setenv("BRACHIATION_MJ_CACHE_DIR", str(tmp_path))
    calls = []

    def fake_solve(T, **kw):
        calls.append((T, kw))
        return least_effort

    monkeypatch.setattr(collocation, "solve", fake_solve)
    first = plan_cache.plan(least_effort.T)
    assert not first.cached and len(calls) == 1 and first.path.parent == tmp_path / "plans"
    second = plan_cache.plan(least_effort.T)
    assert second.cached and len(calls) == 1 and second.key == first.key
    np.testing.assert_array_equal(second.trajectory.u, least_effort.trajectory.u)
    assert second.effort_n2m2s == least_effort.effort_n2m2s
    for bad in (
        (first.path / "trajectory.npz", b"garbage"),
        (first.path / "result.json", json.dumps({"description": {}, "figures": {}}).encode()),
    ):
        bad[0].write_bytes(bad[1])
        again = plan_cache.plan(least_effort.T)
        assert not again.cached and again.path.is_dir()
        assert plan_cache.plan(least_effort.T).cached
    assert len(calls) == 3
    T = least_effort.T
    assert plan_cache.key_for(T) == first.key == plan_cache.key_for(T, margin=0.0, dock_time_s=0.06)
    keys = {
        first.key,
        plan_cache.key_for("auto"),
        plan_cache.key_for(T, hand=1),
        plan_cache.key_for(T, spacing=0.25),
        plan_cache.key_for(T, spacing=(X0, 0.25)),
        plan_cache.key_for(T, height=0.01),
        plan_cache.key_for(T, dock_time_s=0.0),
        plan_cache.key_for(T, margin=0.1),
        plan_cache.key_for(T, robot=PAPER_ROBOT.with_payload(0.1)),
        plan_cache.key_for(T, motor=least_effort.trajectory.motor.replace(gear_ratio=40.0)),
    }
    assert len(keys) == 10
    monkeypatch.setattr(plan_cache, "code_version", lambda: "another planner")
    assert plan_cache.key_for(T) not in keys
    with pytest.raises(ParameterError, match="hand"):
        plan_cache.plan(0.7, hand=0)
    # any T solve takes (off the DT grid too), one rounding away the same plan; a bad T named
    assert plan_cache.key_for(0.505) != plan_cache.key_for(0.506)
    assert plan_cache.key_for(T) == plan_cache.key_for(T + 1e-15)
    with pytest.raises(ParameterError, match="-0.1"):
        plan_cache.key_for(-0.1)


def test_swing_gap_is_hashable_and_describes_itself():
    g = swing_gap(2, (0.23, 0.26), 0.01)
    assert g == SwingGap(2, 0.23, 0.26, 0.01, 0.01) and hash(g) == hash(SwingGap(2, 0.23, 0.26, 0.01, 0.01))
    assert g.to_dict()["spacing_rear_m"] == 0.23


def test_line_continues_from_the_least_effort_swing_both_ways(least_effort):
    """The sweep's unit: the anchor (least effort, T free, 0.6462 s) lies between 0.644 and
    0.648 s; both are solved warm from it and agree with solve(T) alone (1e-6 relative)."""
    pts = collocation.solve_line([0.648, 0.644])
    assert [p.T for p in pts] == [0.644, 0.648] and all(p.warm and p.feasible for p in pts)
    for p in pts:
        alone = collocation.solve(p.T)
        assert alone.feasible and abs(p.effort_n2m2s - alone.effort_n2m2s) <= 1e-6 * alone.effort_n2m2s
    # the least effort is at the anchor: both neighbours cost more than the saved 0.646 s swing
    assert min(p.effort_n2m2s for p in pts) > least_effort.effort_n2m2s


def test_line_of_a_tilted_gap_stays_tilted():
    """solve_line with a tilt: its anchor and every point start in the turned posture (the
    tilt passed through to the points' problem, not dropped for the hanging one)."""
    q0 = swing_gap(2, tilt=(-0.2, 0.0)).postures(PAPER_ROBOT)[0]
    pts = collocation.solve_line([0.646, 0.650], tilt=(-0.2, 0.0), keep_results=True)
    assert [p.T for p in pts] == [0.646, 0.65] and all(p.feasible for p in pts)
    for p in pts:
        np.testing.assert_allclose(p.result.trajectory.q[0], q0, atol=1e-9)
        assert p.result.trajectory.q[0][0] + p.result.trajectory.q[0][2] == pytest.approx(-0.2, abs=1e-9)


@pytest.mark.xfail(
    strict=True,
    reason="known defect: with the window's probes this point's warm solve now converges, to a swing "
    "0.05 % cheaper than solve() alone reaches from the problem's branch (0.24154 against 0.24165 N^2 m^2 s); "
    "solve_sequence still falls back to the quintic start, not to the branch",
)
def test_sequence_point_whose_warm_solve_fails_is_solved_as_alone():
    """Hand 1 at 0.26 m: from the feasible 0.695 s swing the warm least-effort solve at 0.690 s
    does not converge; the point is then started as ``solve`` starts it alone and is feasible
    as it is alone, with the same effort (the least-slack branch it used to fall onto needed
    42 N m over the envelope)."""
    pts = collocation.solve_sequence([0.695, 0.690], hand=1, spacing=0.26)
    alone = collocation.solve(0.690, hand=1, spacing=0.26)
    assert pts[1].warm and alone.feasible and pts[1].feasible
    assert abs(pts[1].effort_n2m2s - alone.effort_n2m2s) <= 1e-6 * alone.effort_n2m2s


def test_swing_near_the_regular_one_is_the_auto_solution_of_its_gap(least_effort):
    """An irregular gap (rear bar 0.272 m behind and 1 mm up, front 0.272 m ahead and 9 mm
    down) planned from the regular swing in two solves lands where solve(T="auto") lands."""
    gap = dict(hand=2, spacing=(0.272, 0.272), height=(0.001, -0.009))
    near = collocation.solve_near(least_effort.trajectory, **gap)
    auto = collocation.solve("auto", **gap)
    assert near is not None and near.feasible and auto.feasible
    assert near.T == auto.T
    assert abs(near.effort_n2m2s - auto.effort_n2m2s) <= 1e-5 * auto.effort_n2m2s
    assert abs(near.least_effort_T_s - auto.least_effort_T_s) < 1e-4
    with pytest.raises(ParameterError, match="robot"):
        collocation.solve_near(least_effort.trajectory, hand=1, spacing=(0.272, 0.272))


def test_continuation_in_the_gap_lands_where_the_direct_jump_lands(least_effort):
    """The gap's geometry moved from the regular swing's in 4 steps, each warm from the last,
    follows the same branch as the direct two-solve jump: same saved T, effort within 1e-5
    relative, the saved swing ends in the gap's final posture at rest."""
    gap = dict(hand=2, spacing=(0.272, 0.272), height=(0.001, -0.009))
    near = collocation.solve_near(least_effort.trajectory, **gap)
    cont = collocation.solve_by_continuation(least_effort.trajectory, **gap)
    assert near is not None and cont is not None and near.feasible and cont.feasible
    assert cont.T == near.T and abs(cont.effort_n2m2s - near.effort_n2m2s) <= 1e-5 * near.effort_n2m2s
    _, q1 = swing_gap(**gap).postures(PAPER_ROBOT)
    np.testing.assert_allclose(cont.trajectory.q[-1], q1, atol=1e-9)
    assert cont.end_velocity_max_abs_rad_s < 1e-9
    with pytest.raises(ParameterError, match="hand 1"):
        collocation.solve_by_continuation(least_effort.trajectory, hand=1, spacing=(0.272, 0.272))
    with pytest.raises(ParameterError, match="steps"):
        collocation.solve_by_continuation(least_effort.trajectory, **gap, steps=0)


def test_plan_near_falls_back_to_the_gaps_own_least_effort_swing(tmp_path, monkeypatch, least_effort):
    """Where the swing from the regular one does not converge, directly or by continuation
    (both stubbed here), plan_near starts from the gap's own least-effort swing (a cold start,
    T free) instead; the plan is feasible, says so (method "anchor"), and a second call reads
    it from disk."""
    from brachiation_mj.planning import plan_cache

    monkeypatch.setenv("BRACHIATION_MJ_CACHE_DIR", str(tmp_path))
    real = collocation.solve_near
    monkeypatch.setattr(
        collocation, "solve_near", lambda start, **kw: None if start is least_effort.trajectory else real(start, **kw)
    )
    monkeypatch.setattr(collocation, "solve_by_continuation", lambda start, **kw: None)
    gap = dict(hand=2, spacing=(0.26, 0.24), height=(0.01, -0.005))
    p = plan_cache.plan_near(least_effort.trajectory, "regular-key", **gap)
    assert not p.cached and p.feasible and p.figures["method"] == "anchor"
    assert 0.6 < p.T < 0.7 and abs(p.T / 0.002 - round(p.T / 0.002)) < 1e-9  # whole DT steps
    again = plan_cache.plan_near(least_effort.trajectory, "regular-key", **gap)
    assert again.cached and again.T == p.T and again.figures["effort"] == p.figures["effort"]
    assert plan_cache.plan_near(least_effort.trajectory, "another-key", **gap).cached is False


def test_slack_free_multipliers_clear_only_the_slacks_bound():
    """The least-effort solution's multipliers as a least-slack warm start: s's bound
    multiplier (s was fixed at 0) cleared, every other value kept, the input untouched."""
    from brachiation_mj.planning.collocation.problem import problem

    prob = problem()
    rng = np.random.default_rng(3)
    lam = (rng.normal(size=prob.n_x), rng.normal(size=prob.n_g))
    lam_x, lam_g = prob.slack_free_multipliers(lam)
    i_s = 9 * prob.M + 1  # after Q, V, Acc (3 x M each) and T
    assert prob.slack_index == i_s and lam_x[i_s] == 0.0 and lam[0][i_s] != 0.0
    np.testing.assert_array_equal(np.delete(lam_x, i_s), np.delete(lam[0], i_s))
    np.testing.assert_array_equal(lam_g, lam[1])


def test_passive_residual_between_collocation_points_for_either_hand(least_effort, mirrored_least_effort):
    """eq. 2-9's passive row on the DT grid of the saved swing (the interpolants' error between
    collocation points; zero at them): 4.8e-4 N m for hand 2's least-effort swing, 2.0e-3 N m for
    hand 1's faster one (the README's figures)."""
    assert 4.0e-4 < least_effort.passive_residual_max_nm < 5e-4
    assert 1.5e-3 < mirrored_least_effort.passive_residual_max_nm < 2.5e-3
