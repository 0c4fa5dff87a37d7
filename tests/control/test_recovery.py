"""RecoveryController: the plan untouched without an abort, an approach aborted and launched again."""

import dataclasses

import numpy as np
import pytest

from brachiation_mj.control import choice
from brachiation_mj.control.recovery import LAUNCH_ARM_OFFSET_RAD, Maneuver, RecoveryController, bump, quintic
from brachiation_mj.errors import ParameterError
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
