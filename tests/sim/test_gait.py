"""The gait on the free model: both hands' grasp and release, a fall, the mirrored swing, a
short traversal end to end, bad input (sim/gait.py, sim/swing_plans.py, sim/swing_tracker.py,
sim/traversal.py, mjcf/ladder_model.py, mjcf/free.py's hands)."""

from __future__ import annotations

import json
import math

import mujoco
import numpy as np
import pytest

from brachiation_mj.errors import ParameterError
from brachiation_mj.mjcf import free, hands
from brachiation_mj.mjcf import ladder_model as lm
from brachiation_mj.mjcf.conventions import to_mujoco, to_paper
from brachiation_mj.robot.params import FINAL_POSTURE, INITIAL_POSTURE, PAPER_ROBOT, bar_spacing, mirror_state
from brachiation_mj.sim import gait, swing_plans, swing_tracker
from brachiation_mj.sim import traversal as tv
from brachiation_mj.sim.hands import Hand

X0 = bar_spacing()
MASS = PAPER_ROBOT.m0 + PAPER_ROBOT.m1 + PAPER_ROBOT.m2 + PAPER_ROBOT.m3


@pytest.fixture(scope="module")
def ladder4():
    return lm.ladder_model(lm.ladder_geometry(4))


def _fresh(model):
    import copy

    m = copy.deepcopy(model)
    return m, mujoco.MjData(m)


def test_free_model_hands_are_the_hand_rule():
    assert free.HANDS == hands.HANDS and free.HAND1 is hands.HAND1
    assert [h.tip_site for h in free.HANDS] == ["hook1_tip", "hook2_tip"]
    assert [h.hook_tendon for h in free.HANDS] == ["hand1_hook", "hand2_hook"]
    assert free.equality_name("hand2", "bar_03") == hands.grasp_equality(hands.HAND2, "bar_03") == "hand2_on_bar_03"
    with pytest.raises(ParameterError, match="hand3"):
        hands.hand_spec("hand3")


@pytest.mark.parametrize("spec", hands.HANDS, ids=["hand1", "hand2"])
def test_grasp_and_release_of_each_hand_on_the_free_model(ladder4, spec):
    """The runtime Hand holds either hand on a bar through its (hand, bar) equality with the hook
    friction on the holding link; hanging from that hand alone, the tip stays on the bar's axis
    while the rest swings; on release the friction stops."""
    m, d = _fresh(ladder4)
    hand, other = Hand(spec, m, d), Hand(hands.HANDS[2 - spec.index], m, d)
    tendon = m.tendon(spec.hook_tendon).id
    # hand 1 on bar_01 (the origin) and hand 2 on bar_00 at the paper's initial posture
    d.qpos[list(free.HINGE_DOFS)] = to_mujoco(INITIAL_POSTURE)
    mujoco.mj_forward(m, d)
    bar = "bar_01" if spec.index == 1 else "bar_00"
    assert hand.distance_to(bar) < 1e-6
    hand.grasp(bar)
    assert hand.holding == bar and other.holding is None
    assert free.holding(m, d) == {spec: bar, hands.HANDS[2 - spec.index]: None}
    assert m.tendon_damping[tendon] == PAPER_ROBOT.mu1 and free.hook_friction(m) == PAPER_ROBOT.mu1
    hand.open()
    other.open()
    mujoco.mj_forward(m, d)
    start = d.qpos.copy()
    drift = 0.0
    for _ in range(300):  # 0.6 s hanging from this hand, the other arm swinging
        mujoco.mj_step(m, d)
        mujoco.mj_kinematics(m, d)
        drift = max(drift, hand.distance_to(bar))
    assert drift < 1e-4  # the soft equality: a fraction of a mm against the swinging body
    assert np.max(np.abs(d.qpos[2:] - start[2:])) > 0.05  # it did swing
    hand.release()
    assert hand.holding is None and m.tendon_damping[tendon] == 0.0


def test_a_fall_when_both_hands_let_go(ladder4):
    """With neither hand holding the robot falls freely (at rest, no torque: pure translation),
    and the traversal calls it a fall when the shoulder is 0.5 m below the lowest bar."""
    m, d = _fresh(ladder4)
    trav = tv.Traversal(m, d, 4)
    d.qpos[list(free.HINGE_DOFS)] = to_mujoco(INITIAL_POSTURE)
    trav.start()
    z0 = trav.shoulder()[1]
    for h in trav.hands.values():
        h.release()
    trav.held = {1: None, 2: None}
    mujoco.mj_forward(m, d)
    while trav.phase != tv.DONE:
        mujoco.mj_step(m, d)
        trav.after_step()
    out = trav.outcome()
    assert out.status == tv.FELL and out.bars_reached == 0
    drop = z0 - (0.0 - tv.FALL_DROP)
    t_fall = math.sqrt(2.0 * drop / PAPER_ROBOT.g)
    assert abs(out.time_s - t_fall) <= m.opt.timestep  # free fall, to one step
    assert out.swings[0].status == tv.FELL


def test_mirrored_torques_do_the_same_work():
    """A hand-1 swing's torques (U2', U3') of the mirrored robot act on the joints as
    (U2, U3) = (-U3', -U2'): the power of the torques is the same in both views."""

    class Fixed:
        def __init__(self, u):
            self.u = np.asarray(u, float)

        def torque(self, t, q, qd):
            return self.u

    rng = np.random.default_rng(0)
    for _ in range(20):
        u_view = rng.normal(size=2)
        tracker = swing_tracker.SwingTracker.__new__(swing_tracker.SwingTracker)
        tracker.mirrored, tracker.controller = True, Fixed(u_view)
        q, qd = rng.normal(size=3), rng.normal(size=3)
        u = tracker.joint_torque(0.0, q, qd)
        _, vqd = mirror_state(q, qd)
        assert u @ qd[1:] == pytest.approx(u_view @ vqd[1:], rel=1e-12)
        np.testing.assert_array_equal(u, [-u_view[1], -u_view[0]])


def test_view_state_wraps_the_unbounded_hinges():
    tracker = swing_tracker.SwingTracker.__new__(swing_tracker.SwingTracker)
    tracker.mirrored = False
    q = np.array(FINAL_POSTURE) + [2 * math.pi, -2 * math.pi, 4 * math.pi]
    np.testing.assert_allclose(tracker.view_state(q, np.zeros(3))[0], FINAL_POSTURE, atol=1e-12)


def test_hand1_swing_tracked_on_the_free_model_lands_on_the_next_bar(gait_plans):
    """The mirrored swing's dynamics: hand 1's plan (robot.mirrored(), link 2 holding) tracked on
    the free model follows it, the passive link included (theta1' = link 2's angle - pi, which
    only the dynamics move), and hand 1 catches bar 3 slower than the grasp speed."""
    plan1, plan2 = gait_plans
    assert plan1.view_robot == PAPER_ROBOT.mirrored() and plan2.view_robot == PAPER_ROBOT
    assert plan1.T == pytest.approx(0.734) and plan2.T == pytest.approx(0.646)
    np.testing.assert_allclose(mirror_state(FINAL_POSTURE), plan1.trajectory.q[0], atol=1e-12)
    err = {1: np.zeros(3), 2: np.zeros(3)}
    hinges = list(free.HINGE_DOFS)

    start = {}

    def watch(m, d, trav):
        if trav.phase != tv.SWING:
            return
        rec = trav.swing.record
        tracker = trackers[rec.hand]
        vq, _ = tracker.view_state(to_paper(d.qpos[hinges]), to_paper(d.qvel[hinges]))
        t = d.time - rec.start_time_s
        e = np.abs(vq - tracker.controller.planned(t)[0])
        start.setdefault(rec.hand, e)
        if t > 0.05:  # the tracking, once the start's offset (the dwell's hold) is taken up
            err[rec.hand] = np.maximum(err[rec.hand], e)

    # the PD's errors (the default tvlqr trades angle error for the hand's position)
    trackers = {1: swing_tracker.SwingTracker(plan1, "pd"), 2: swing_tracker.SwingTracker(plan2, "pd")}
    res = gait.run_gait(4, seed=0, angle_noise=0.0, velocity_noise=0.0, frame_callback=watch, controller="pd")
    assert res.reached_end, res.outcome.message
    s1 = res.outcome.swings[1]
    assert (s1.hand, s1.from_bar, s1.to_bar, s1.status) == (1, 1, 3, "grasped")
    assert s1.tip_distance_m < hands.CAPTURE_RADIUS and s1.impact_speed_mps < hands.MAX_GRASP_SPEED
    assert 0.6 < s1.grasp_time_s <= plan1.T  # caught as the plan arrives (here 0.664 s)
    # hand 1's swing starts where the dwell's body hold left the robot (control/hold.py: the
    # body's PD at 20 1/s takes up 60 % of a tilt in the 0.1 s dwell), 16 mrad off the plan in
    # both motor joints; hand 2's starts on the plan (its start is the task's, no dwell before)
    assert np.max(start[1]) < 0.02 and np.max(start[2]) < 1e-5  # rad (here 1.63e-2, 6.3e-6)
    assert np.max(err[1]) < 0.01 and np.max(err[2]) < 0.004  # rad (here 7.8e-3, 2.8e-3)


def test_short_traversal_end_to_end(gait_plans):
    res = gait.run_gait(4, seed=3)
    d = res.to_dict()
    assert d["reached_end"] and d["status"] == tv.REACHED_END and d["swings_completed"] == 2
    assert [(s["hand"], s["from_bar"], s["to_bar"]) for s in d["swings"]] == [(2, 0, 2), (1, 1, 3)]
    for s in d["swings"]:
        assert s["spacing_m"] == pytest.approx(X0, abs=1e-12) and s["height_m"] == pytest.approx(0.0, abs=1e-12)
        assert s["plan_time_s"] == 0.0  # cached
        assert 0.0 < s["positive_work_j"] < s["energy_j"] < 1.0  # the copper losses come on top
    assert d["distance_m"] == pytest.approx(2 * X0, abs=1e-12)
    assert d["cost_of_transport"] == pytest.approx(
        d["electrical_energy_j"] / (MASS * PAPER_ROBOT.g * 2 * X0), rel=1e-12
    )
    assert d["electrical_energy_j"] > sum(s["energy_j"] for s in d["swings"])  # the dwell draws too
    json.dumps(d)
    # the same seed, the same traversal
    again = gait.run_gait(4, seed=3).to_dict()
    assert again["swings"] == d["swings"]


def test_infeasible_gap_stops_before_it_with_the_partial_traversal(gait_plans, monkeypatch):
    real = swing_plans.plan_swing
    calls = []

    def plan(hand, *args, **kwargs):
        calls.append((hand, kwargs.get("tilt", (0.0, 0.0))[0]))
        if len(calls) >= 3:  # the third swing: neither hanging nor tilted
            raise swing_plans.NoFeasibleSwing("no motor-feasible swing (test)")
        return real(hand, *args, **kwargs)

    monkeypatch.setattr(swing_plans, "plan_swing", plan)
    res = gait.run_gait(6, seed=0)
    d = res.to_dict()
    assert d["status"] == tv.NO_FEASIBLE_SWING and d["swings_completed"] == 2 and len(d["swings"]) == 2
    assert "before gap 3 -> 4 (swing 2)" in d["message"] and "test" in d["message"]
    assert "nor with the body tilted by any of -0.2, -0.4, +0.2, +0.4 rad at the start" in d["message"]
    assert calls[2:] == [(2, 0.0), (2, -0.2), (2, -0.4), (2, 0.2), (2, 0.4)]


def test_plan_ladder_swing_tilts_only_where_the_hanging_start_fails(monkeypatch):
    """The hanging start first; where it has no swing, the tilts of TILTS in order until one
    has; never for the first swing (to bar 2: it starts where the episode starts)."""
    from brachiation_mj.mjcf.ladder import bar_positions

    asked = []

    def fake(hand, spacing, height, **kw):
        asked.append(kw.get("tilt", (0.0, 0.0))[0])
        if asked[-1] in (0.0, -0.2):
            raise swing_plans.NoFeasibleSwing("none (test)")
        return ("plan", hand, asked[-1])

    monkeypatch.setattr(swing_plans, "plan_swing", fake)
    xz = bar_positions(lm.ladder_geometry(6), PAPER_ROBOT)
    assert swing_plans.plan_ladder_swing(2, xz, 4) == ("plan", 2, -0.4) and asked == [0.0, -0.2, -0.4]
    asked.clear()
    with pytest.raises(swing_plans.NoFeasibleSwing, match=r"none \(test\)$"):
        swing_plans.plan_ladder_swing(2, xz, 2)
    assert asked == [0.0]


@pytest.mark.parametrize("bars, scenario, tol", [(5, None, 1e-3), (6, "realistic", 6e-3)])
def test_a_tilted_swing_starts_after_the_dwell_turned_the_body(gait_plans, monkeypatch, bars, scenario, tol):
    """A gap whose swing from the hanging posture is refused (stubbed; the last gap 5 mm
    longer) is planned with the body turned back 0.2 rad (TILTS[0]); the dwell before it lasts
    the dwell plus hold.TURN_TIME and turns the body there; the tilted swing catches its bar.
    With 5 bars a hand-2 swing on the true state (here 0.5 mrad off, 9 mrad/s; caught at
    4.6 mm, 0.17 m/s); with 6 bars a hand-1 swing (the turn planned in the mirrored view, the
    dwell's state in the paper view) under the realistic scenario, from the encoders' readings
    through the 5 ms delay, the controller knowing the nominal robot only (here 3.98 mrad
    off, 2 mrad/s: the drawn body's gravity against the nominal feed-forward; caught at 3.9 mm,
    0.19 m/s)."""
    from brachiation_mj.control import hold
    from brachiation_mj.sim import scenario as sc

    long = X0 + 0.005
    real = swing_plans.plan_swing

    def plan(hand, spacing=None, height=0.0, **kw):
        if spacing is not None and abs(spacing - long) < 1e-9 and kw.get("tilt", (0.0, 0.0))[0] == 0.0:
            raise swing_plans.NoFeasibleSwing("stubbed: no swing from the hanging posture")
        return real(hand, spacing, height, **kw)

    monkeypatch.setattr(swing_plans, "plan_swing", plan)
    hinges = list(free.HINGE_DOFS)
    start = {}

    last = bars - 3  # the tilted swing: the last one

    def watch(m, d, trav):
        if trav.phase == tv.SWING and trav.swing.record.index == last and not start:
            q, qd = to_paper(d.qpos[hinges]), to_paper(d.qvel[hinges])
            start.update(phi=float(_wrapped(q[0] + q[2])), rate=float(qd[0] + qd[2]), t=d.time)

    ladder = lm.ladder_geometry(bars, (X0,) * (bars - 2) + (long,))
    res = gait.run_gait(
        ladder=ladder, seed=0, frame_callback=watch, scenario=None if scenario is None else sc.get(scenario)
    )
    assert res.reached_end and [p.tilt_start_rad for p in res.plans] == [0.0] * last + [-0.2]
    assert res.plans[-1].hand == (2 if bars == 5 else 1)
    before = res.outcome.swings[last - 1]
    dwell = start["t"] - (before.start_time_s + before.grasp_time_s)
    assert dwell == pytest.approx(tv.DWELL_TIME + hold.TURN_TIME, abs=1e-9)
    assert abs(start["phi"] + 0.2) < tol and abs(start["rate"]) < 0.02
    tilted = res.outcome.swings[last]
    assert tilted.status == "grasped" and tilted.tip_distance_m < hands.CAPTURE_RADIUS


def _wrapped(a):
    return (np.asarray(a) + math.pi) % (2.0 * math.pi) - math.pi


@pytest.mark.parametrize("seed", [100, 102, 200])
def test_irregular_plans_start_where_the_robot_is(seed, monkeypatch):
    """On an irregular ladder the first plan starts in the start posture (both hooks on their
    actual bars, the rear bar's height with its sign),
    and every swing ends in the posture the next one starts from (mirrored for the other hand)."""
    from brachiation_mj.mjcf.ladder import bar_positions
    from brachiation_mj.planning.gaps import swing_gap

    asked = []

    def no_plan(hand, spacing, height, **kw):
        asked.append((hand, spacing, height, kw["spacing_rear"], kw["height_rear"]))
        raise swing_plans.NoFeasibleSwing("not planned in this test")

    monkeypatch.setattr(swing_plans, "plan_swing", no_plan)
    assert gait.run_gait(6, irregular=True, seed=seed).outcome.status == tv.NO_FEASIBLE_SWING
    ladder = lm.irregular_ladder(np.random.RandomState(seed), 6)
    xz = np.asarray(bar_positions(ladder, PAPER_ROBOT))
    assert abs(xz[0, 1] - xz[1, 1]) > 1e-3  # the rear bar is at another height than the pivot
    assert asked == [(2, *swing_plans.swing_bars(xz, 2))]
    end = None
    for to_bar in range(2, 6):
        hand = 2 if to_bar % 2 == 0 else 1
        spacing, height, rear, rear_height = swing_plans.swing_bars(xz, to_bar)
        assert (rear, rear_height) == (xz[to_bar - 1, 0] - xz[to_bar - 2, 0], xz[to_bar - 2, 1] - xz[to_bar - 1, 1])
        q0, q1 = swing_gap(hand, (rear, spacing), (rear_height, height)).postures(PAPER_ROBOT)
        if end is None:
            np.testing.assert_allclose(q0, tv.start_posture(ladder), atol=1e-12)
        else:
            np.testing.assert_allclose(_wrapped(q0 - mirror_state(end)), 0.0, atol=1e-9)  # an involution
        end = q1


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"bars": 2}, "bars=2"),
        ({"bars": 3.5}, "3.5"),
        ({"seed": -1}, "seed"),
        ({"controller": "lqr"}, "lqr"),
        ({"dwell_s": float("nan")}, "dwell_s"),
        ({"swing_time_limit_s": 0.0}, "swing_time_limit_s"),
        ({"irregular": "yes"}, "irregular"),
    ],
)
def test_bad_input_names_the_value(kwargs, match):
    with pytest.raises(ParameterError, match=match):
        gait.run_gait(**kwargs)


def test_plan_swing_bad_input():
    with pytest.raises(ParameterError, match="hand"):
        swing_plans.plan_swing(3)
    with pytest.raises(ParameterError, match="spacing"):
        swing_plans.plan_swing(2, float("nan"))
    with pytest.raises(ParameterError, match="height"):
        swing_plans.plan_swing(2, X0, float("inf"))
    with pytest.raises(ParameterError, match=r"tilt \(start\) .*0\.8 rad, got 1\.0"):
        swing_plans.plan_swing(2, X0, tilt=(1.0, 0.0))
    with pytest.raises(ParameterError, match=r"tilt \(end\)"):
        swing_plans.plan_swing(2, X0, tilt=(0.0, float("nan")))
    with pytest.raises(ParameterError, match=r"tilt must be a \(start, end\) pair"):
        swing_plans.plan_swing(2, X0, tilt=0.2)


def test_cli_ladder_json(gait_plans, capsys):
    from brachiation_mj.cli.main import main

    assert main(["ladder", "--bars", "4", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["reached_end"] and d["bars"] == 4 and d["swings_completed"] == 2
    keys = {
        "hand",
        "from_bar",
        "to_bar",
        "spacing_m",
        "height_m",
        "T",
        "effort",
        "plan_time_s",
        "grasp_time_s",
        "impact_speed_mps",
        "energy_j",
    }
    assert all(keys <= set(s) and s["tilt_start_rad"] == 0.0 for s in d["swings"])
    assert {"cost_of_transport", "plan_time_max_s", "wall_time_s"} <= set(d)
    assert main(["ladder", "--bars", "4", "--episodes", "2", "--workers", "0", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["success_rate"] == 1.0 and d["failures"] == {} and d["episodes"] == 2
    assert main(["ladder", "--bars", "2"]) == 2
    assert "--bars must be >= 3" in capsys.readouterr().err
    assert main(["ladder", "--dwell", "nan"]) == 2
    assert "nan" in capsys.readouterr().err


@pytest.mark.parametrize("plan_index", [0, 1], ids=["hand1", "hand2"])
def test_fast_voltage_is_voltage(gait_plans, plan_index):
    """The per-step scalar path gives drive_voltage of the mirror_state-mapped torques."""
    tracker = swing_tracker.SwingTracker(gait_plans[plan_index])
    rng = np.random.default_rng(1)
    for _ in range(50):
        q = np.array(INITIAL_POSTURE) + rng.normal(scale=2.0, size=3) + 2 * math.pi * rng.integers(-2, 3, 3)
        qd = rng.normal(scale=3.0, size=3)
        t = rng.uniform(0.0, 1.0)
        np.testing.assert_allclose(
            tracker.fast_voltage(t, q.tolist(), qd.tolist()), tracker.voltage(t, q, qd), rtol=1e-12, atol=1e-9
        )
