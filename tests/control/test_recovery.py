"""RecoveryController: the plan untouched without an abort, an approach aborted and launched again."""

import dataclasses

import mujoco
import numpy as np
import pytest

from brachiation_mj.control import choice
from brachiation_mj.control.recovery import (
    HANG_ENERGY_MARGIN_J,
    LAUNCH_ARM_OFFSET_RAD,
    Maneuver,
    RecoveryController,
    bump,
    quintic,
    shape_voltage,
)
from brachiation_mj.errors import ParameterError
from brachiation_mj.robot.dynamics import total_energy
from brachiation_mj.studies.realaigym import protocol as pr
from brachiation_mj.studies.realaigym.perturbation import Perturbation


@pytest.fixture(scope="module")
def plan():
    from brachiation_mj.planning import plan_cache

    return plan_cache.plan("auto").trajectory


def test_without_an_abort_it_is_the_wrapped_controller(plan):
    tvlqr = choice.make("tvlqr", plan)
    rc = RecoveryController(choice.make("tvlqr", plan), guard=False)
    for t in np.linspace(0.0, 0.6, 30):
        q, qd, _ = tvlqr.planned(t)
        assert np.array_equal(rc.voltage(t, q, qd), tvlqr.voltage(t, q, qd))
    assert rc.tracking and rc.aborts == 0 and rc.launches == 1


def test_zero_perturbation_is_the_nominal_episode(plan):
    spec = pr.EpisodeSpec("pulses", None, 0, 0.0, 0, Perturbation())
    nominal = pr.play(plan, "tvlqr-predictor", spec, pr.RETRY_TIME_LIMIT_S, 5)
    recover = pr.play(plan, "tvlqr-recover", spec, pr.RETRY_TIME_LIMIT_S, 5)
    assert recover.grasped and recover.attempt == 1
    assert (recover.status, recover.time_s) == (nominal.status, nominal.time_s)


def test_a_shoved_swing_is_aborted_and_grasps_later_seeded(plan):
    # pulse profile 0 of seed 1000: TVLQR's hook rests on bar_target outside the capture radius
    spec = pr.episode_specs("pulses", 1000, plan.T)[0]
    assert not pr.play(plan, "tvlqr-pump", spec, pr.RETRY_TIME_LIMIT_S, 5).grasped
    got = pr.play(plan, "tvlqr-recover", spec, pr.RETRY_TIME_LIMIT_S, 5)
    assert got.grasped and got.attempt > 1 and got.time_s < pr.RETRY_TIME_LIMIT_S
    assert pr.play(plan, "tvlqr-recover", spec, pr.RETRY_TIME_LIMIT_S, 5) == got


def test_maneuver_reference_rests_at_both_ends():
    assert quintic(0.0) == (0.0, 0.0) and quintic(1.0) == (1.0, 0.0) and bump(0.5)[0] == 1.0
    m = Maneuver(1.0, 0.5, (2.0, -0.4), amplitude=(0.3, 0.0), end_shape=(0.0, 0.4))
    launch = np.array([-2.5, 0.4])
    ref, rate = m.reference(0.5, launch)
    assert np.allclose(ref, [2.0, -0.4]) and np.allclose(rate, 0.0)
    ref, rate = m.reference(2.0, launch)
    assert np.allclose(ref, [0.0, 0.4]) and np.allclose(rate, 0.0)
    ref, _ = Maneuver(0.0, 0.5, (2.0, -0.4)).reference(1.0, launch)
    assert np.allclose(ref, launch)


def test_launch_shape_and_a_plan_not_at_rest(plan):
    rc = RecoveryController(choice.make("tvlqr", plan))
    assert np.allclose(rc.launch_shape, plan.q[0, 1:] + [LAUNCH_ARM_OFFSET_RAD, 0.0])
    qd = plan.qd.copy()
    qd[0, 0] = 0.1
    moving = dataclasses.replace(plan, qd=qd)
    with pytest.raises(ParameterError, match="start at rest"):
        RecoveryController(choice.make("tvlqr", moving))


def apex_energies(rc, theta1: float, shaped: bool, duration_s: float = 3.0) -> tuple[list[float], bool]:
    """The energies (J) at the start and at each back apex (link 1 at rest, theta1 < 0) of the
    body released at rest at ``theta1`` in the hanging shape, ``duration_s`` on the guard's
    model with the hanging phase's energy offset on or off; and whether a part came near a bar."""
    g = rc.guard
    hang = Maneuver(0.0, 0.3, rc.hang_shape, end_shape=rc.hang_shape)
    q0 = np.array([theta1, *rc.hang_shape])
    g.set_state(q0, np.zeros(3))
    energies = [float(total_energy(q0, np.zeros(3), rc.robot))]
    touched = False
    prev_w = 0.0
    for k in range(int(round(duration_s / g.dt))):
        q = g.data.qpos[g.qpos_index].copy()
        qd = g.data.qvel[g.qvel_index].copy()
        if k > 0 and prev_w < 0.0 <= qd[0] and q[0] < 0.0:
            energies.append(float(total_energy(q, qd, rc.robot)))
        prev_w = float(qd[0])
        ref, rate = hang.reference(k * g.dt, rc.launch_shape)
        excess = rc.planner.excess(hang, q, qd) if shaped else None
        g.data.ctrl[:] = shape_voltage(ref, rate, qd, q, rc.motor, excess)
        mujoco.mj_step(g.model, g.data)
        mujoco.mj_kinematics(g.model, g.data)
        touched = touched or g.touching()
    return energies, touched


def test_the_hanging_phase_pumps_a_body_hanging_nearly_still(plan):
    rc = RecoveryController(choice.make("tvlqr", plan))
    plain, _ = apex_energies(rc, -0.3, shaped=False, duration_s=4.0)
    shaped, touched = apex_energies(rc, -0.3, shaped=True, duration_s=4.0)
    assert plain[0] < rc.planner.launch_energy_j - 0.5  # far below the launch posture's energy
    assert plain[-1] < plain[0] + 0.01  # held rigidly, the passive swing gains nothing
    assert shaped[-1] > plain[-1] + 0.8 and shaped[-1] > rc.planner.launch_energy_j
    assert not touched


def test_the_hanging_swing_settles_into_one_cycle_from_above_and_below(plan):
    rc = RecoveryController(choice.make("tvlqr", plan))
    starts = (-0.9, -0.65, -0.3)  # 0.7 J above the launch posture's energy, at it, 0.6 J below
    plain = [apex_energies(rc, th, shaped=False, duration_s=4.0)[0][-1] for th in starts]
    runs = [apex_energies(rc, th, shaped=True, duration_s=4.0) for th in starts]
    last = [energies[-1] for energies, _ in runs]
    assert max(plain) - min(plain) > 1.0
    assert max(last) - min(last) < 0.03
    assert not any(touched for _, touched in runs)
    # the cycle's back apexes: above the setpoint, as the torso's own motion is in E
    assert min(last) > rc.planner.launch_energy_j + HANG_ENERGY_MARGIN_J


def test_a_retry_after_the_hanging_phase_grasps_seeded(plan):
    # pulse profile 22 of seed 1000: after the aborted approach the hanging phase's energy
    # offset brings the swing to its cycle, a fold into the launch shape lands in the window
    # and the relaunch grasps
    spec = pr.episode_specs("pulses", 1000, plan.T)[22]
    got = pr.play(plan, "tvlqr-recover", spec, pr.RETRY_TIME_LIMIT_S, 20)
    assert got.grasped and got.attempt > 1 and got.time_s < pr.RETRY_TIME_LIMIT_S
