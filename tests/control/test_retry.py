"""RetryController: the plan while it holds, the swing shape after a miss, the plan again."""

import numpy as np
import pytest

from brachiation_mj.control import choice
from brachiation_mj.control.retry import PUMP_GAIN, REENTRY_LEAD_S, RetryController
from brachiation_mj.errors import ParameterError
from brachiation_mj.studies.realaigym import protocol as pr


@pytest.fixture(scope="module")
def plan():
    from brachiation_mj.planning import plan_cache

    return plan_cache.plan("auto").trajectory


def test_first_attempt_is_the_wrapped_controller(plan):
    tvlqr = choice.make("tvlqr", plan)
    rc = RetryController(choice.make("tvlqr", plan))
    rng = np.random.default_rng(0)
    for t in np.linspace(0.0, plan.T, 40):
        q, qd, _ = tvlqr.planned(t)
        q = q + rng.normal(0, 0.01, 3)
        assert np.array_equal(rc.voltage(t, q, qd), tvlqr.voltage(t, q, qd))
    assert rc.attempt == 1 and rc.tracking


def test_after_a_miss_it_holds_then_re_enters_the_plan(plan):
    rc = RetryController(choice.make("tvlqr", plan))
    assert rc.reentry_time_s == pytest.approx(plan.T - REENTRY_LEAD_S)
    q_e = rc.reentry_posture
    rc.voltage(0.0, [0.4, 2.7, -0.4], np.zeros(3))
    rc.voltage(0.9, [0.25, 2.7, -0.4], [-1.0, 0, 0])  # theta1 0.15 rad back: a miss
    assert not rc.tracking and rc.attempt == 1
    v = rc.voltage(1.0, [0.0, q_e[1] - 0.1, q_e[2]], [-1.0, 0.0, 0.0])
    assert v[0] > 0.0 and v[1] == pytest.approx(0.0, abs=1e-9)  # theta2 pulled toward the shape
    rc.voltage(1.4, [-0.4, q_e[1], q_e[2]], [0.0, 0.0, 0.0])  # the back apex
    rc.voltage(1.5, [-0.25, q_e[1], q_e[2]], [0.5, 0.0, 0.0])  # forward again: attempt 2
    assert rc.attempt == 2 and not rc.tracking
    q, qd, _ = rc.controller.planned(rc.reentry_time_s)
    rc.voltage(2.0, q, qd)  # theta1 reaches the re-entry angle on the way forward
    assert rc.tracking
    assert np.allclose(rc.planned(2.0)[0], q) and np.allclose(rc.planned(2.0 + REENTRY_LEAD_S)[0], plan.q[-1])


def test_a_shoved_swing_grasps_on_a_later_attempt(plan):
    # pulse profile 7 of seed 1000: TVLQR misses and its torso hits bar_rear on the way back
    spec = pr.episode_specs("pulses", 1000, plan.T)[7]
    plain = pr.play(plan, "tvlqr", spec)
    retry = pr.play(plan, "tvlqr-retry", spec, pr.RETRY_TIME_LIMIT_S, 5)
    assert plain.status == "other_part_on_bar"
    assert retry.grasped and retry.attempt == 3 and 3.0 < retry.time_s < 3.5
    again = pr.play(plan, "tvlqr-retry", spec, pr.RETRY_TIME_LIMIT_S, 5)
    assert again == retry  # seeded: the same episode


def test_bad_retry_options(plan):
    with pytest.raises(ParameterError, match="reentry_lead_s"):
        RetryController(choice.make("tvlqr", plan), reentry_lead_s=plan.T)
    with pytest.raises(ParameterError, match="kp"):
        RetryController(choice.make("tvlqr", plan), kp=-1.0)


def reentry_energy_errors(plan, spec, pump_gain):
    """(t, E - E*) at each re-entry of the plan in ``spec``'s episode (5 attempts, 5 s)."""
    from brachiation_mj.studies.realaigym import episode as ep

    rc = RetryController(choice.make("tvlqr", plan), pump_gain=pump_gain)
    entries = []

    class Logged:
        motor = rc.motor

        def reset(self):
            rc.reset()

        def voltage(self, t, q, qd):
            was = rc.tracking
            v = rc.voltage(t, q, qd)
            if rc.tracking and not was:
                entries.append((t, rc.energy(q, qd) - rc.target_energy_j))
            return v

    ep.run(ep.environment(pr.RETRY_TIME_LIMIT_S, 5), Logged(), spec.perturbation)
    return entries


def test_the_pumping_hold_restores_the_energy_the_plain_hold_loses(plan):
    # pulse profile 0 of seed 1000: the swing misses at 0.76 s; the plain hold re-enters 0.18 J
    # short of the plan's energy at re-entry, the pumping hold within 0.04 J, one back swing later
    spec = pr.episode_specs("pulses", 1000, plan.T)[0]
    plain = reentry_energy_errors(plan, spec, 0.0)
    pumped = reentry_energy_errors(plan, spec, PUMP_GAIN)
    assert 1.5 < plain[0][0] < 1.9 and 1.5 < pumped[0][0] < 1.9  # one swing back and forth
    assert plain[0][1] < -0.15
    assert abs(pumped[0][1]) < 0.04
    assert reentry_energy_errors(plan, spec, PUMP_GAIN) == pumped  # seeded: the same episode


def test_the_pump_changes_only_the_hold(plan):
    rc = RetryController(choice.make("tvlqr", plan), pump_gain=PUMP_GAIN)
    plain = RetryController(choice.make("tvlqr", plan))
    assert rc.target_energy_j == pytest.approx(rc.energy(*rc.controller.planned(rc.reentry_time_s)[:2]))
    for t in np.linspace(0.0, plan.T, 20):
        q, qd, _ = rc.controller.planned(t)
        assert np.array_equal(rc.voltage(t, q, qd), plain.voltage(t, q, qd))
    q = rc.reentry_posture.copy()
    qd = np.array([-1.0, 0.5, -0.5])
    # below the target energy the pump adds power on the shoulders' motion, above it removes it
    u_plain, u_pump = plain.hold_voltage(q, qd), rc.hold_voltage(q, qd)
    assert rc.energy(q, qd) < rc.target_energy_j
    assert np.all(np.sign(u_pump - u_plain) == np.sign(qd[1:]))
