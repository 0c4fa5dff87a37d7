"""The ladder's geometry stated once (mjcf/ladder.py) and the robot free on it (mjcf/free.py)."""

import math

import mujoco
import numpy as np
import pytest

from brachiation_mj.errors import ParameterError
from brachiation_mj.mjcf import conventions
from brachiation_mj.mjcf import ladder as L
from brachiation_mj.mjcf import loader as M
from brachiation_mj.robot.params import BAR_RADIUS, PAPER_ROBOT

#: Today's (before this module) literal bar positions of assets/brachiation.xml.
LEGACY_X = 0.24934477442701267


def test_swing_scene_bars_are_todays_positions():
    m = M.load_model()
    for name, x in zip(L.BARS, (-LEGACY_X, 0.0, LEGACY_X)):
        np.testing.assert_allclose(m.body(name).pos, [x, 0.0, 0.0], atol=1e-12, rtol=0)
        g = m.geom(name)
        assert g.type[0] == mujoco.mjtGeom.mjGEOM_CAPSULE and g.size[0] == BAR_RADIUS
        np.testing.assert_allclose(g.size[1], L.BAR_HALF_LENGTH, atol=1e-15)
        assert (g.contype[0], g.conaffinity[0]) == (0, 2)
        np.testing.assert_allclose(m.body(name).mass, 0.0, atol=0)
        # along y: the capsule's axis (local z) is world y
        np.testing.assert_allclose(_axis(m, g.id), [0.0, 1.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(L.bar_positions(), [[-LEGACY_X, 0], [0, 0], [LEGACY_X, 0]], atol=1e-12, rtol=0)


def _axis(m, gid):
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    return np.abs(d.geom_xmat[gid].reshape(3, 3)[:, 2])


def test_bars_follow_l1():
    robot = PAPER_ROBOT.replace(l1=0.35, l2=0.35)  # equal arms: the postures hold
    X = 2.0 * 0.35 * math.sin(math.radians(25.0))
    m = M.load_model("torque", robot=robot)
    for name, x in zip(L.BARS, (-X, 0.0, X)):
        np.testing.assert_allclose(m.body(name).pos, [x, 0.0, 0.0], atol=1e-12, rtol=0)
    np.testing.assert_allclose(L.bar_positions(robot=robot)[:, 0], [-X, 0.0, X], atol=1e-12, rtol=0)
    # the final posture puts hook 2 on bar_target for this robot too
    d = mujoco.MjData(m)
    conventions.set_state(m, d, (math.radians(25), math.radians(155), -math.radians(25)))
    tip = d.site("hook2_tip").xpos
    assert abs(tip[0] - X) < 1e-12 and abs(tip[2]) < 1e-12


def test_a_22_bar_ladder_has_its_spacings_and_heights():
    rng = np.random.default_rng(3)
    gaps = rng.uniform(0.2, 0.3, 21)
    heights = rng.uniform(-0.05, 0.05, 22)
    heights[4] = 0.0
    ladder = L.Ladder(n_bars=22, spacings_m=gaps, heights_m=heights, pivot=4)
    spec = mujoco.MjSpec()
    names = L.add_bars(spec, ladder)
    m = spec.compile()
    assert names == tuple(f"bar_{i:02d}" for i in range(22))
    pos = np.array([m.body(n).pos for n in names])
    np.testing.assert_allclose(np.diff(pos[:, 0]), gaps, atol=1e-12, rtol=0)
    np.testing.assert_allclose(pos[:, 2], heights, atol=1e-15, rtol=0)
    np.testing.assert_allclose(pos[4], 0.0, atol=0)
    np.testing.assert_allclose(pos[:, [0, 2]], L.bar_positions(ladder), atol=0)
    # rails: visual, massless, no contact, joining the bars' ends on both sides
    rails = [g for g in range(m.ngeom) if m.geom(g).name.startswith("rail_")]
    assert len(rails) == 2 * 21
    for g in rails:
        assert m.geom_contype[g] == 0 and m.geom_conaffinity[g] == 0 and m.geom_group[g] == L.RAIL_GROUP
    assert float(np.sum(m.body_mass)) == 0.0
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    r = m.geom("rail_left_07").id
    np.testing.assert_allclose(
        d.geom_xpos[r], [0.5 * (pos[7, 0] + pos[8, 0]), L.BAR_HALF_LENGTH, 0.5 * (heights[7] + heights[8])], atol=1e-12
    )


@pytest.mark.parametrize(
    "kwargs,named",
    [
        ({"n_bars": 1, "pivot": 0}, "n_bars"),
        ({"n_bars": 3, "spacings_m": (0.25, -0.1)}, "spacings_m[1]"),
        ({"n_bars": 3, "spacings_m": (0.25, 0.0)}, "spacings_m[1]"),
        ({"n_bars": 3, "spacings_m": (0.25, float("nan"))}, "spacings_m[1]"),
        ({"n_bars": 3, "spacings_m": (0.25, 0.25, 0.25)}, "spacings_m"),
        ({"n_bars": 3, "heights_m": (0.0, 0.0)}, "heights_m"),
        ({"n_bars": 3, "heights_m": (float("inf"), 0.0, 0.0)}, "heights_m[0]"),
        ({"n_bars": 3, "heights_m": (0.0, 0.1, 0.0)}, "heights_m[1]"),
        ({"n_bars": 3, "pivot": 3}, "pivot"),
        ({"n_bars": 2.0}, "n_bars"),
        ({"n_bars": 3, "names": ("a", "a", "b")}, "names"),
    ],
)
def test_bad_ladders_raise_naming_the_value(kwargs, named):
    with pytest.raises(ParameterError, match=named.replace("[", r"\[").replace("]", r"\]")):
        L.Ladder(**kwargs)


def test_the_swing_scene_needs_three_bars_around_the_pivot():
    with pytest.raises(ParameterError, match="ladder"):
        M.make_spec(ladder=L.Ladder(n_bars=2, pivot=0))
    with pytest.raises(ParameterError, match="ladder"):
        L.bar_positions("bars")


# --- the free model (mjcf/free.py) -----------------------------------------------------------

from brachiation_mj.mjcf import free as F  # noqa: E402
from brachiation_mj.robot import dynamics  # noqa: E402
from brachiation_mj.robot.params import FINAL_POSTURE, INITIAL_POSTURE  # noqa: E402
from brachiation_mj.studies import crosscheck_equations as CE  # noqa: E402
from brachiation_mj.studies import crosscheck_ladder as C  # noqa: E402


@pytest.fixture(scope="module")
def free_torque():
    m = F.load_free_model("torque")
    m.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
    return m


def test_free_model_structure():
    m = F.load_free_model("dcmotor")
    assert [m.joint(i).name for i in range(m.njnt)] == ["root_x", "root_z", "hook_pivot", "shoulder1", "shoulder2"]
    assert list(m.jnt_type) == [mujoco.mjtJoint.mjJNT_SLIDE] * 2 + [mujoco.mjtJoint.mjJNT_HINGE] * 3
    np.testing.assert_allclose(m.jnt_axis, [[1, 0, 0], [0, 0, 1], [0, -1, 0], [0, -1, 0], [0, -1, 0]])
    assert m.nq == m.nv == 5 and m.nu == 2
    np.testing.assert_allclose(m.dof_damping, 0.0, atol=0)  # hook friction only through the tendons
    assert F.hook_friction(m) == PAPER_ROBOT.mu1
    assert {m.equality(i).name for i in range(m.neq)} == {F.equality_name(h, b) for h in F.HANDS for b in L.BARS}
    assert not any(m.eq_active0)
    for i in range(m.neq):
        assert m.eq_type[i] == mujoco.mjtEq.mjEQ_CONNECT and m.eq_objtype[i] == mujoco.mjtObj.mjOBJ_SITE
        np.testing.assert_allclose(m.eq_solref[i], F.HOLD_SOLREF)
        np.testing.assert_allclose(m.eq_solimp[i], F.HOLD_SOLIMP)
    np.testing.assert_allclose(m.tendon_damping, 0.0, atol=0)
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, m.key("initial").id)
    mujoco.mj_forward(m, d)
    np.testing.assert_allclose(d.site("hook1_tip").xpos, d.site("bar_pivot_axis").xpos, atol=1e-15)
    np.testing.assert_allclose(d.site("hook2_tip").xpos, d.site("bar_rear_axis").xpos, atol=1e-12)


def test_a_22_bar_ladder_has_one_equality_per_hand_and_bar():
    ladder = L.Ladder(n_bars=22, pivot=3)
    m = F.load_free_model("torque", ladder=ladder)
    assert m.neq == 44
    d = mujoco.MjData(m)
    F.hold(m, d, F.HAND2, "bar_17")
    F.hold(m, d, F.HAND1, "bar_03")
    assert F.holding(m, d) == {F.HAND1: "bar_03", F.HAND2: "bar_17"}
    assert m.tendon_damping[m.tendon("hand2_hook").id] == PAPER_ROBOT.mu1
    F.hold(m, d, F.HAND2, "bar_18")  # moving on: the hand lets go of bar_17
    assert F.holding(m, d) == {F.HAND1: "bar_03", F.HAND2: "bar_18"} and int(np.sum(d.eq_active)) == 2
    F.release(m, d, F.HAND2)
    assert F.holding(m, d) == {F.HAND1: "bar_03", F.HAND2: None}
    assert m.tendon_damping[m.tendon("hand2_hook").id] == 0.0
    assert m.tendon_damping[m.tendon("hand1_hook").id] == PAPER_ROBOT.mu1
    with pytest.raises(ParameterError, match="bar_99"):
        F.hold(m, d, F.HAND1, "bar_99")
    with pytest.raises(ParameterError, match="hand3"):
        F.hold(m, d, "hand3", "bar_03")


def test_hand1_j_hook_is_hand2s_seen_from_the_bar():
    """Hand 1 holding at link angle phi - pi looks, from its bar, as hand 2 holding at phi."""
    pinned = M.load_model()
    dp = mujoco.MjData(pinned)
    conventions.set_state(pinned, dp, FINAL_POSTURE)  # hand 2 on bar_target, link 2 at 155 deg
    m = F.load_free_model()
    d = mujoco.MjData(m)
    d.qpos[list(F.HINGE_DOFS)] = conventions.to_mujoco(INITIAL_POSTURE)  # link 1 at -25 = 155 - 180 deg
    mujoco.mj_forward(m, d)
    for g in ("hook2", "hook2_visual_shank", "hook2_visual_6"):  # unchanged in the free model
        np.testing.assert_allclose(m.geom(g).size, pinned.geom(g).size)
        np.testing.assert_allclose(m.geom(g).pos, pinned.geom(g).pos, atol=1e-15)
    off2 = dp.geom("hook2").xpos - dp.site("hook2_tip").xpos
    off1 = d.geom("hook1").xpos - d.site("hook1_tip").xpos
    # the XML writes hook 2's finger to 7 digits (0.0098995 for 14 mm sin 45 deg): 1e-8 m
    np.testing.assert_allclose(off1, off2, atol=1e-8, rtol=0)
    assert np.hypot(off1[0], off1[2]) == pytest.approx(F.HOOK_REACH, rel=1e-12)
    assert off1[0] > 0.013  # the finger lies ahead (+x) of the bar, as hand 2's does
    # the drawn hook is hand 2's seen from the bar too (its arc ends at the finger), in the
    # plane of motion (each arm's hook is drawn on its own side, y = +-17 mm)
    for i in range(1, 7):
        np.testing.assert_allclose(
            (d.geom(f"hook1_visual_{i}").xpos - d.site("hook1_tip").xpos)[::2],
            (dp.geom(f"hook2_visual_{i}").xpos - dp.site("hook2_tip").xpos)[::2],
            atol=1e-6,
        )
    # the pinned model's hook 1 is untouched
    np.testing.assert_allclose(M.load_model().geom("hook1").pos, [0.0, 0.0, 0.014], atol=1e-15)


def test_hanging_from_either_hand_is_the_pinned_chain(free_torque):
    """The figures of ``crosscheck --ladder`` at 200 states: a few 1e-5, inside the
    impedance's floor (1 - 0.9999) / 0.9999 = 1e-4."""
    e1, e2 = C.floating_qacc_errors(states=200, seed=1)
    assert e1 < 1e-4 and e2 < 1e-4


def test_hook_friction_acts_on_the_holding_links_absolute_rotation():
    robot = PAPER_ROBOT.replace(mu1=0.5)  # large, so a wrong sign or joint shows
    q, qd, u, _ = CE.sample_states(200, 5)
    for hand in F.HANDS:
        m = F.load_free_model("torque", robot=robot)
        d = mujoco.MjData(m)
        F.hold(m, d, hand, "bar_pivot")
        d.qvel[list(F.HINGE_DOFS)] = conventions.to_mujoco(qd[0])
        mujoco.mj_forward(m, d)
        w = qd[0, 0] if hand == F.HAND1 else qd[0].sum()  # link 1's or link 2's absolute rate
        expected = [-0.5 * w, 0.0, 0.0] if hand == F.HAND1 else [-0.5 * w] * 3
        np.testing.assert_allclose(d.qfrc_passive[list(F.HINGE_DOFS)], expected, rtol=1e-12)
        np.testing.assert_allclose(d.qfrc_passive[:2], 0.0, atol=0)
    e1 = CE.rel_err(C.free_model_accelerations(F.HAND1, q, qd, u, robot), dynamics.forward_dynamics(q, qd, u, robot))
    no_friction = CE.rel_err(
        C.free_model_accelerations(F.HAND1, q, qd, u, robot),
        dynamics.forward_dynamics(q, qd, u, robot.replace(mu1=0.0)),
    )
    assert e1 < 1e-4 < 1e-2 < no_friction


def test_with_neither_hand_holding_it_falls(free_torque):
    d = mujoco.MjData(free_torque)
    d.qpos[list(F.HINGE_DOFS)] = conventions.to_mujoco(INITIAL_POSTURE)
    d.ctrl[:] = [0.7, -0.4]  # internal torques do not move the centre of mass
    mujoco.mj_forward(free_torque, d)
    assert F.holding(free_torque, d) == {F.HAND1: None, F.HAND2: None}
    com_acc = _com_acceleration(free_torque, d)
    np.testing.assert_allclose(com_acc, [0.0, 0.0, -PAPER_ROBOT.g], atol=1e-9)
    d.ctrl[:] = 0.0
    mujoco.mj_forward(free_torque, d)
    np.testing.assert_allclose(d.qacc, [0.0, -PAPER_ROBOT.g, 0.0, 0.0, 0.0], atol=1e-9)


def _com_acceleration(m, d):
    """The robot's centre-of-mass acceleration at rest (qvel = 0): J_com qacc."""
    assert not np.any(d.qvel)
    jac = np.zeros((3, m.nv))
    mujoco.mj_jacSubtreeCom(m, d, jac, m.body("arm1").id)
    return jac @ d.qacc


def test_tracked_swing_lands_where_the_pinned_one_does(least_effort):
    rep = C.run_ladder(states=50, seed=0, trajectory=least_effort.trajectory)
    assert rep.passed, rep.failures
    assert rep.landing_difference_m < 1e-6  # here 3e-8 m
    assert rep.hold_constraint_max_m < 1e-6  # hand 1 stays on bar_pivot's axis
    d = rep.to_dict()
    for key in ("floating_qacc_max_rel_err_hand1", "floating_qacc_max_rel_err_hand2", "landing_difference_m"):
        assert d[key] == getattr(rep, key) and d["tolerances"][key] == C.LADDER_TOLERANCES[key]
    rep.landing_difference_m = 1e-3
    assert not rep.passed and "landing_difference_m" in rep.failures[0]


def test_cli_ladder_json_and_exit_code(least_effort, monkeypatch, capsys):
    import json

    from brachiation_mj.cli.main import main
    from brachiation_mj.planning import collocation

    monkeypatch.setattr(collocation, "solve", lambda T: least_effort)  # solved once per session
    assert main(["crosscheck", "--ladder", "--json", "--states", "30"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["passed"] and out["states"] == 30
    assert out["floating_qacc_max_rel_err_hand1"] < 1e-4 and out["floating_qacc_max_rel_err_hand2"] < 1e-4
    assert out["landing_difference_m"] < 1e-6
    monkeypatch.setitem(C.LADDER_TOLERANCES, "landing_difference_m", 1e-12)
    assert main(["crosscheck", "--ladder", "--states", "30"]) == 1
    assert "FAIL: landing_difference_m" in capsys.readouterr().out
