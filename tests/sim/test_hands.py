"""The hand rule: its description (mjcf.hands), the runtime Hand (sim.hands), and the task and
the verification applying it alike."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from brachiation_mj import suite
from brachiation_mj.errors import ModelFileError, StateError
from brachiation_mj.mjcf.conventions import COLLISION_GEOMS, set_state
from brachiation_mj.mjcf.hands import HAND1, HAND2, HANDS, grasp_equality
from brachiation_mj.mjcf.loader import load_model
from brachiation_mj.robot.params import HAND_RELEASE_DISTANCE, INITIAL_POSTURE, PAPER_ROBOT
from brachiation_mj.sim.hands import Hand


def test_description_names_model_elements_and_the_release_distance():
    """Each hand's names are the model's: its open geoms are collision geoms, its tip site is on
    the same link as its finger, at the link's end (l1 = l2 = 0.295 m from the shoulder), and in
    the initial posture on its bar's axis (hand 1 on bar_pivot, hand 2 on bar_rear)."""
    model = load_model()
    data = mujoco.MjData(model)
    set_state(model, data, INITIAL_POSTURE)
    shoulder = data.xpos[model.body("joint_lump").id]
    assert [h.index for h in HANDS] == [1, 2]
    assert HAND2.open_geoms == ("hook2", "arm2_collision")
    assert HAND1.open_geoms == ("hook1", "arm1_collision")
    for hand, link, bar, length in (
        (HAND1, "arm1", "bar_pivot", PAPER_ROBOT.l1),
        (HAND2, "arm2", "bar_rear", PAPER_ROBOT.l2),
    ):
        assert set(hand.open_geoms) <= set(COLLISION_GEOMS)
        site = model.site(hand.tip_site)
        assert model.body(int(site.bodyid[0])).name == link
        assert {model.body(int(model.geom(g).bodyid[0])).name for g in hand.finger_geoms} == {link}
        tip = data.site_xpos[site.id]
        assert np.linalg.norm(tip - shoulder) == pytest.approx(length, abs=1e-12)
        assert np.linalg.norm(tip - data.xpos[model.body(bar).id]) < 1e-12
        assert hand.release_distance_m == HAND_RELEASE_DISTANCE == 0.03
    assert (HAND2.capture_radius_m, HAND2.max_grasp_speed_mps) == (0.005, 0.2)
    assert (suite.brachiation.CAPTURE_RADIUS, suite.brachiation.MAX_GRASP_SPEED) == (0.005, 0.2)


def test_open_and_close_switch_exactly_the_open_geoms():
    model = load_model()
    data = mujoco.MjData(model)
    before = model.geom_contype.copy(), model.geom_conaffinity.copy()
    hand = Hand(HAND2, model, data)
    assert not hand.is_open
    hand.open()
    assert hand.is_open
    off = {
        model.geom(i).name
        for i in range(model.ngeom)
        if model.geom_contype[i] == 0 and model.geom_conaffinity[i] == 0 and before[0][i] != 0
    }
    assert off == {"hook2", "arm2_collision"}
    hand.close()
    assert not hand.is_open
    np.testing.assert_array_equal(model.geom_contype, before[0])
    np.testing.assert_array_equal(model.geom_conaffinity, before[1])


def test_release_needs_the_distance_and_no_touch():
    env = suite.load("brachiation", "swing_grasp_exact")
    env.reset()
    physics = env.physics
    hand = physics.hand2
    assert hand.is_open and not physics.hand1.is_open
    m = physics.model.ptr
    assert {g for g in COLLISION_GEOMS if m.geom(g).contype == 0} == set(HAND2.open_geoms)
    # on bar_rear: the tip on its axis (to rounding in the MJCF)
    assert hand.distance_to("bar_rear") < 1e-6 and not hand.released_from("bar_rear")
    # closed on the bar, the finger is in the contact list (within the 0.5 mm touch gap)
    hand.close()
    physics.forward()
    assert hand.touching("bar_rear") and hand.touching("bar_rear", "finger")
    assert not hand.touching("bar_target")
    with pytest.raises(StateError, match="'palm'"):
        hand.touching("bar_rear", "palm")
    # swing link 2 forward about the shoulder until the tip is just past / short of 3 cm
    q = np.array(INITIAL_POSTURE, dtype=float)
    hand.open()
    for dtheta, released in ((0.1005, False), (0.1030, True)):
        physics.set_paper_state(q + np.array([0.0, dtheta, 0.0]))
        physics.forward()
        distance = hand.distance_to("bar_rear")
        assert (distance > HAND_RELEASE_DISTANCE) is released, distance
        assert abs(distance - HAND_RELEASE_DISTANCE) < 1e-3
        assert hand.released_from("bar_rear") is released


def test_grasp_release_and_holding():
    env = suite.load("brachiation", "swing_grasp_exact")
    env.reset()
    hand = env.physics.hand2
    assert hand.holding is None and not env.physics.grasp_active()
    hand.grasp("bar_target")
    assert hand.holding == "bar_target" and env.physics.grasp_active()
    eq = env.physics.model.ptr.equality(grasp_equality(HAND2, "bar_target")).id
    assert env.physics.data.ptr.eq_active[eq] == 1
    hand.release()
    assert hand.holding is None and env.physics.data.ptr.eq_active[eq] == 0
    with pytest.raises(ModelFileError, match="hand2_on_bar_pivot"):
        hand.grasp("bar_pivot")  # the task's model has no such equality
    with pytest.raises(ModelFileError, match="hook9"):
        Hand(HAND2.__class__(9, "hook2_tip", ("hook9",), ()), env.physics.model.ptr, env.physics.data.ptr)


def test_plain_model_start_has_the_tip_on_bar_rear():
    model = load_model()
    data = mujoco.MjData(model)
    set_state(model, data, INITIAL_POSTURE)
    assert Hand(HAND2, model, data).distance_to("bar_rear") < 1e-6
    assert Hand(HAND1, model, data).distance_to("bar_pivot") < 1e-6


@pytest.mark.parametrize("controller, release_s", [("tvlqr", 0.060), ("pd", 0.062)])
def test_task_and_verification_release_at_the_same_step(least_effort, controller, release_s):
    """The task and the verification let go of bar_rear by one rule: on the least-effort swing
    (the exact task with the reference policy, and verification.track) the hand closes at the
    same step, 60 ms into the swing with TVLQR (the default), 62 ms with the PD."""
    from brachiation_mj.sim import verification
    from brachiation_mj.suite import reference

    tracked = verification.track(least_effort.trajectory, controller=controller)
    episode = reference.evaluate(
        least_effort.trajectory, episodes=1, controller=controller, task_name="swing_grasp_exact"
    ).outcomes[0]
    assert episode.grasped, episode.message
    assert tracked.release_time_s == pytest.approx(episode.release_time_s, abs=1e-9)
    assert tracked.release_time_s == pytest.approx(release_s, abs=1e-9)
