"""The ladder under a scenario (sim/gait.py with sim/scenario.py and sim/sensing.py), the lean
per-step TVLQR path against the controller's own, and the ladder's episodes on dask workers
(studies/traversals.py)."""

from __future__ import annotations

import json
import math

import mujoco
import numpy as np
import pytest

from brachiation_mj.control import tvlqr
from brachiation_mj.mjcf import free, hands
from brachiation_mj.mjcf import ladder_model as lm
from brachiation_mj.robot.params import BAR_RADIUS, PAPER_MOTOR, PAPER_ROBOT
from brachiation_mj.sim import gait, gait_result, swing_tracker
from brachiation_mj.sim import scenario as sc
from brachiation_mj.sim import traversal as tv
from brachiation_mj.sim.hands import Hand

FIELDS = (
    "body_mass",
    "body_ipos",
    "body_inertia",
    "actuator_gainprm",
    "actuator_forcerange",
    "dof_damping",
    "numeric_data",
)


def _figures(res: gait_result.GaitResult) -> list[tuple]:
    return [
        (
            s.hand,
            s.to_bar,
            s.status,
            s.grasp_time_s,
            s.impact_speed_mps,
            s.tip_distance_m,
            s.energy_j,
            s.positive_work_j,
        )
        for s in res.outcome.swings
    ]


def _close(a: list[tuple], b: list[tuple], tol: float) -> None:
    assert len(a) == len(b)
    for x, y in zip(a, b):
        assert x[:3] == y[:3]
        np.testing.assert_allclose(np.array(x[3:], dtype=float), np.array(y[3:], dtype=float), rtol=tol, atol=tol)


@pytest.mark.parametrize("plan_index", [0, 1], ids=["hand1", "hand2"])
def test_lean_tvlqr_torque_is_the_controllers(gait_plans, plan_index):
    """The per-step float path gives TVLQRController.torque, bit for bit (both sum -K e term
    by term, left to right): before, on and between the plan's samples, past T, at the
    envelope's edges."""
    ctrl = swing_tracker.tracker_for(gait_plans[plan_index]).controller
    lean = swing_tracker.LeanTVLQR(ctrl)
    rng = np.random.default_rng(3)
    t_samples = ctrl.samples[0]
    T = float(t_samples[-1])
    times = np.concatenate([[-0.01, 0.0, T - 1e-10, T, T + 0.3], t_samples[::17], rng.uniform(0.0, T, 40)])
    for t in times:
        q = ctrl.planned(t)[0] + rng.normal(scale=0.05, size=3)
        qd = rng.normal(scale=4.0, size=3)  # up to the no-load speed: the clip acts
        np.testing.assert_array_equal(lean.torque(float(t), *q.tolist(), *qd.tolist()), ctrl.torque(t, q, qd))


def test_lean_step_path_leaves_the_episode_unchanged(gait_plans, monkeypatch):
    """A seeded 4-bar episode (both hands) by the lean path and by the controller's numpy path
    (a tracker per swing, as before): the same outcome, figures equal to 1e-12."""
    lean = gait.run_gait(4, seed=11)
    monkeypatch.setattr(
        swing_tracker,
        "tracker_for",
        lambda plan, controller, motor: swing_tracker.SwingTracker(plan, controller, motor, lean=False),
    )
    ref = gait.run_gait(4, seed=11)
    assert lean.reached_end and ref.reached_end
    _close(_figures(lean), _figures(ref), 1e-12)
    assert lean.outcome.electrical_energy_j == pytest.approx(ref.outcome.electrical_energy_j, rel=1e-12)
    assert lean.sim_time_s == ref.sim_time_s


def model_finger_radius() -> float:
    """hook1's capsule radius (m) in the ladder model."""
    model = lm.ladder_model(lm.ladder_geometry(3))
    return float(model.geom_size[model.geom("hook1").id, 0])


def test_hand1_seat_offset_is_hook1s_finger(gait_plans):
    """A hand-1 swing's seat offset is computed on the view (the mirrored robot's hook2); on
    the free model, at the real pose of the view's final posture, hook1's finger lies 14 mm
    from hook1_tip in that direction. The gait's trackers aim there, both hands."""
    from brachiation_mj.mjcf.conventions import to_mujoco
    from brachiation_mj.robot.params import mirror_state

    plan = gait_plans[0]
    assert plan.hand == 1
    traj = plan.trajectory
    model = lm.ladder_model(lm.ladder_geometry(4))
    data = mujoco.MjData(model)
    data.qpos[list(free.HINGE_DOFS)] = to_mujoco(mirror_state(traj.q[-1]))
    mujoco.mj_kinematics(model, data)
    finger = data.geom_xpos[model.geom("hook1").id, ::2] - data.site_xpos[model.site("hook1_tip").id, ::2]
    np.testing.assert_allclose(finger, free.HOOK_REACH * tvlqr.finger_direction(traj), atol=1e-12)
    for p in gait_plans:
        ctrl = swing_tracker.tracker_for(p).controller
        np.testing.assert_array_equal(ctrl.hand_target_offset_m, tvlqr.seat_offset(p.trajectory))


def test_realistic_hand1_catch_needs_the_seat(gait_plans, monkeypatch):
    """Realistic seed 72 (4 bars): aimed at the bar's axis as planned, hand 1's finger touches
    bar 3 only while the tip is still outside the 5 mm capture radius (11 touches rejected);
    when the tip comes within 1.3 mm of the axis it is on the finger's side of it and the finger
    is out of touching distance (14.5 mm from the axis: bar radius, finger radius, touch gap)
    at every step the tip is inside the radius; the arm falls back and the body hits bar 1.
    Aimed 2.5 mm into the hook, it catches, both swings."""
    seated = gait.run_gait(4, seed=72, scenario=sc.REALISTIC)
    assert seated.reached_end, seated.outcome.message
    assert all(s.tip_distance_m <= 0.005 and s.impact_speed_mps <= 0.2 for s in seated.outcome.swings)
    monkeypatch.setattr(tvlqr, "SEAT_DEPTH", 0.0)
    monkeypatch.setattr(
        swing_tracker,
        "tracker_for",  # trackers made now, with no seat, and not kept
        lambda plan, controller, motor: swing_tracker.SwingTracker(plan, controller, motor),
    )
    tip, finger = [], []

    def watch(model, data, trav):
        if trav.phase == tv.SWING and trav.swing.record.index == 1:
            bar = data.xpos[model.body(lm.bar_name(3)).id, ::2]
            tip.append(np.linalg.norm(data.site_xpos[model.site("hook1_tip").id, ::2] - bar))
            finger.append(np.linalg.norm(data.geom_xpos[model.geom("hook1").id, ::2] - bar))

    axis = gait.run_gait(4, seed=72, scenario=sc.REALISTIC, frame_callback=watch)
    assert axis.outcome.status == tv.OTHER_PART and axis.swings_completed == 1
    assert axis.outcome.part == "torso_collision" and axis.outcome.bar == 1
    failed = axis.outcome.swings[1]
    assert failed.hand == 1 and failed.status == tv.OTHER_PART and failed.rejected_touches == 11
    touch = BAR_RADIUS + model_finger_radius() + hands.TOUCH_TOLERANCE
    tip, finger = np.array(tip), np.array(finger)
    assert 0.0012 < tip.min() < 0.0014
    inside = tip <= hands.CAPTURE_RADIUS
    assert inside.any() and finger[inside].min() > touch
    assert finger.min() < touch  # it touched, outside the radius


def test_scenario_on_the_free_model_sets_the_hook_friction_and_restores_exactly():
    model = lm.ladder_model(lm.ladder_geometry(4))
    before = {f: np.array(getattr(model, f), copy=True) for f in FIELDS}
    draw = sc.REALISTIC.draw(5)
    saved = sc.apply(model, draw)
    assert free.hook_friction(model) == draw.mu1 and 0.0 < draw.mu1 <= 0.02
    assert np.array_equal(model.dof_damping, before["dof_damping"])  # not on the free hook_pivot hinge
    arm2 = model.body("arm2").id
    assert model.body_mass[arm2] == before["body_mass"][arm2] * draw.body_factors[3, 0]
    hand = Hand(hands.HANDS[0], model, mujoco.MjData(model))
    hand.grasp(lm.bar_name(1))  # a grasp switches the drawn friction on
    assert model.tendon_damping[model.tendon(hands.HANDS[0].hook_tendon).id] == draw.mu1
    sc.restore(model, saved)
    for f in FIELDS:
        assert getattr(model, f).tobytes() == before[f].tobytes(), f


def test_realistic_ladder_is_seeded_and_restores_the_model(gait_plans):
    seen = {}

    def watch(model, data, trav):
        if not seen:
            seen["model"] = model
            seen["mass"] = model.body_mass.copy()
            seen["mu1"] = free.hook_friction(model)

    a = gait.run_gait(3, seed=5, scenario=sc.REALISTIC, frame_callback=watch)
    b = gait.run_gait(3, seed=5, scenario=sc.REALISTIC)
    assert a.reached_end, a.outcome.message
    assert _figures(a) == _figures(b)  # the same seed: the same draw, start and episode, to the bit
    draw = sc.REALISTIC.draw(5)
    assert np.array_equal(a.draw.body_factors, draw.body_factors) and a.draw.mu1 == draw.mu1 == seen["mu1"]
    nominal = lm.ladder_model(lm.ladder_geometry(3), PAPER_ROBOT, PAPER_MOTOR)
    torso = nominal.body("torso").id
    assert seen["mass"][torso] == nominal.body_mass[torso] * draw.body_factors[2, 0]
    for f in FIELDS:  # the run's model is back at the nominal bytes
        assert getattr(seen["model"], f).tobytes() == getattr(nominal, f).tobytes(), f
    c = gait.run_gait(3, seed=6, scenario=sc.REALISTIC)
    other = sc.REALISTIC.draw(6)  # another seed, another robot: its own draw, every factor new
    assert np.array_equal(c.draw.body_factors, other.body_factors) and c.draw.mu1 == other.mu1
    assert np.all(other.body_factors != draw.body_factors) and np.all(other.motor_factors != draw.motor_factors)
    assert np.all(np.abs(other.body_factors - 1.0) <= sc.REALISTIC.mass) and 0.0 <= other.mu1 <= sc.REALISTIC.friction
    assert c.reached_end, c.outcome.message
    assert all(x[3] != y[3] and x[6] != y[6] for x, y in zip(_figures(c), _figures(a), strict=True))
    assert json.loads(json.dumps(a.to_dict()))["draw"]["mu1_nms"] == draw.mu1


def test_the_controller_sees_only_encoder_readings(gait_plans, monkeypatch):
    """With 2000-count encoders every angle the TVLQR gets is a reading (a whole number of
    counts in either hand's view: theta1' + pi, pi - theta2', pi - theta3' for hand 1) and the
    first velocity of each swing is the plan's (the estimate restarts), not the true one."""
    counts = 2000
    r = 2.0 * math.pi / counts
    calls = []
    real = tvlqr.TVLQRController.torque

    def spy(self, t, q, qd):
        hand = 2 if self.trajectory.robot == PAPER_ROBOT else 1
        calls.append((hand, t, np.array(q), np.array(qd), self.planned(t)[1]))
        return real(self, t, q, qd)

    monkeypatch.setattr(tvlqr.TVLQRController, "torque", spy)
    res = gait.run_gait(4, seed=2, scenario=sc.Scenario(start=(1.0, 3.0), encoder=counts))
    assert res.reached_end, res.outcome.message
    hands_seen = set()
    for hand, t, q, qd, qd_plan in calls:
        hands_seen.add(hand)
        grid = q if hand == 2 else np.array([q[0] + np.pi, np.pi - q[1], np.pi - q[2]])
        np.testing.assert_allclose(grid / r, np.round(grid / r), atol=1e-6)
        if t == 0.0:  # the true rates at a swing's start are not the plan's (noise, the dwell)
            np.testing.assert_array_equal(qd, qd_plan)
    assert hands_seen == {1, 2}
    assert sum(t == 0.0 for _h, t, *_ in calls) == 2  # one restart per swing


def test_episodes_on_a_local_cluster_equal_the_serial_ones(gait_plans):
    from brachiation_mj.studies import traversals as study

    kw = {"bars": 3, "scenario": sc.REALISTIC}
    serial, info0 = study.evaluate(2, 40, workers=0, **kw)
    cluster, info = study.evaluate(2, 40, workers=1, **kw)
    assert info0["serial"] and not info["serial"] and info["workers"] == 1
    assert [_figures(r) for r in serial.results] == [_figures(r) for r in cluster.results]
    d = cluster.to_dict()
    assert d["seeds"] == [40, 41] and d["episodes"] == 2 and d["scenario_levels"]["encoder_counts"] == 2000


def test_cli_ladder_scenario(gait_plans, capsys):
    from brachiation_mj.cli.main import main

    assert (
        main(
            [
                "ladder",
                "--bars",
                "3",
                "--scenario",
                "realistic",
                "--friction",
                "0.01",
                "--episodes",
                "2",
                "--workers",
                "0",
                "--seed",
                "9",
                "--json",
            ]
        )
        == 0
    )
    d = json.loads(capsys.readouterr().out)
    assert d["scenario_levels"] == {
        "mass": 0.1,
        "motor": 0.1,
        "friction_nms": 0.01,
        "start_angle_deg": 1.0,
        "start_velocity_degps": 3.0,
        "encoder_counts": 2000,
        "delay_s": 0.005,
    }
    assert d["seeds"] == [9, 10] and 0.0 <= d["draw"]["mu1_nms"] <= 0.01
    assert main(["ladder", "--bars", "3", "--mass", "nan"]) == 2
    assert "--mass must be a finite number >= 0, got nan" in capsys.readouterr().err
    assert main(["ladder", "--bars", "3", "--episodes", "2", "--workers", "-1"]) == 2
    assert "--workers must be >= 0, got -1" in capsys.readouterr().err
