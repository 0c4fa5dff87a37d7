"""The RealAIGym protocol: criteria and scaling, perturbations as stated, scoring, reproducibility."""

import argparse
import math

import numpy as np
import pytest

from brachiation_mj.errors import ParameterError
from brachiation_mj.robot.motor import dcmotor_torque
from brachiation_mj.studies.realaigym import criteria as cr
from brachiation_mj.studies.realaigym import episode as ep
from brachiation_mj.studies.realaigym import protocol as pr
from brachiation_mj.studies.realaigym import scoring
from brachiation_mj.studies.realaigym.perturbation import Perturbation, PulseProfile, random_profile


@pytest.fixture(scope="module")
def plan():
    from brachiation_mj.planning import plan_cache

    return plan_cache.plan("auto").trajectory


class Recorder:
    """A controller that records what it reads and commands fixed voltages."""

    def __init__(self, volts=(0.0, 0.0)):
        self.volts = np.asarray(volts, dtype=float)
        self.seen = []

    def reset(self):
        self.seen = []

    def voltage(self, t, q, qd):
        self.seen.append((t, np.array(q), np.array(qd)))
        return self.volts


def test_scaling_and_episode_counts():
    assert cr.TORQUE_SCALE == pytest.approx(1.7841 / 6.0, rel=1e-4)  # Table 3's 1.784 N m over 6 N m
    assert cr.PULSE_AMPLITUDE_NM == pytest.approx((0.14867, 1.4867), rel=1e-3)
    crits = cr.default_criteria()
    assert crits["torque"].levels[-1] == pytest.approx(0.3270, rel=1e-3)  # 1.1 N m scaled
    assert crits["velocity"].levels[-1] == 0.5 and crits["delay"].levels[1] == pytest.approx(0.002)
    assert len(cr.PARAMETERS) == 13  # 4 bodies x (mass, COM, inertia) + hook friction
    # 13 x 21 + 2 x 21 x 10 + 21 + 21 + 50
    assert pr.episodes_per_controller() == 273 + 420 + 42 + 50 == 785
    assert cr.parameter_levels("arm2.mass")[10] == 1.0  # the middle value is the nominal
    assert cr.parameter_levels("hook.friction")[-1] == pytest.approx(0.02)


def test_scores_as_the_benchmark_defines_them():
    # a noise level passes only when MORE than half its repetitions succeed
    assert scoring.level_successes([[1, 1, 0, 0], [1, 1, 1, 0]]).tolist() == [False, True]
    assert scoring.criterion_score("velocity", [[1, 1, 0, 0], [1, 1, 1, 0]]) == 0.5
    assert scoring.criterion_score("delay", [1, 0, 1, 1]) == 0.75
    assert scoring.criterion_score("model", [[1, 0], [1, 1]]) == 0.75  # share of all episodes
    assert scoring.overall(
        {"model": 1.0, "velocity": 1.0, "torque": 1.0, "response": 1.0, "delay": 0.5, "pulses": 0.1}
    ) == pytest.approx(4.6 / 6)


def test_random_profile_is_the_benchmarks_and_seeded():
    a = random_profile(np.random.default_rng(7), 0.646)
    b = random_profile(np.random.default_rng(7), 0.646)
    assert np.array_equal(a.centres_s, b.centres_s) and np.array_equal(a.amplitudes_nm, b.amplitudes_nm)
    assert a.centres_s.shape == (3, cr.PULSES_PER_JOINT)
    mu = np.sort(a.centres_s.ravel())
    assert np.all(np.diff(mu) >= 0.1 * 0.646 - 1e-12) and mu[0] >= 0.0646 and mu[-1] <= 0.646
    assert np.all((a.widths_s >= 0.05) & (a.widths_s <= 0.1))
    assert np.all(
        (np.abs(a.amplitudes_nm) >= cr.PULSE_AMPLITUDE_NM[0]) & (np.abs(a.amplitudes_nm) <= cr.PULSE_AMPLITUDE_NM[1])
    )
    # one pulse: A at its centre, impulse A sigma sqrt(2 pi)
    one = PulseProfile([[0.3], [0.0], [0.0]], [[0.05], [1.0], [1.0]], [[1.2], [0.0], [0.0]])
    assert one.torque(0.3)[0] == pytest.approx(1.2)
    t = np.linspace(-1.0, 2.0, 30001)
    assert np.trapezoid([one.torque(x)[0] for x in t], t) == pytest.approx(one.impulse()[0], rel=1e-6)
    assert one.impulse()[0] == pytest.approx(1.2 * 0.05 * math.sqrt(2 * math.pi))


def test_delay_and_velocity_noise_reach_the_controller_as_stated():
    env = ep.environment(1.5)
    rec = Recorder()
    pol = ep.PerturbedPolicy(rec, Perturbation(delay=0.006), env.physics)  # 3 steps
    assert pol.delay_steps == 3
    states = [(np.full(3, k), np.full(3, 10.0 + k)) for k in range(8)]
    for k, (q, qd) in enumerate(states):
        pol(0.002 * k, q, qd)
    assert [s[1][0] for s in rec.seen] == [0, 0, 0, 0, 1, 2, 3, 4]  # k - 3, the start before
    sigma = 0.3
    rec = Recorder()
    pol = ep.PerturbedPolicy(rec, Perturbation(velocity_noise=sigma, seed=11), env.physics)
    for k in range(4000):
        pol(0.0, np.zeros(3), np.ones(3))
    noise = np.array([s[2] for s in rec.seen]) - 1.0
    expected = np.random.default_rng(11).normal(0.0, sigma, (4000, 3))
    assert np.allclose(noise, expected, atol=1e-15)  # the seed's draws, in order
    assert np.std(noise) == pytest.approx(sigma, rel=0.03)


def test_torque_response_and_noise_as_stated():
    env = ep.environment(1.5)
    omega = np.zeros(2)
    rec = Recorder(volts=(6.0, -3.0))
    desired = dcmotor_torque(rec.volts, omega)
    pol = ep.PerturbedPolicy(rec, Perturbation(response=0.5), env.physics)
    tau = np.zeros(2)
    for _ in range(5):
        f = pol(0.0, np.zeros(3), np.zeros(3))
        applied = dcmotor_torque(np.asarray(f) * 24.0, omega)
        tau = tau + 0.5 * (desired - tau)  # tau_t = tau_{t-1} + k (tau_des - tau_{t-1})
        assert applied == pytest.approx(tau, abs=1e-12)
    sigma = 0.1
    pol = ep.PerturbedPolicy(Recorder(volts=(6.0, -3.0)), Perturbation(torque_noise=sigma, seed=3), env.physics)
    draws = np.random.default_rng(3).normal(0.0, sigma, (50, 2))
    for k in range(50):
        f = pol(0.0, np.zeros(3), np.zeros(3))
        assert dcmotor_torque(np.asarray(f) * 24.0, omega) == pytest.approx(desired + draws[k], abs=1e-12)


def test_pulses_go_on_every_joint():
    env = ep.environment(1.5)
    prof = random_profile(np.random.default_rng(5), 0.646)
    pol = ep.PerturbedPolicy(Recorder(), Perturbation(pulses=prof), env.physics)
    pol(0.3, np.zeros(3), np.zeros(3))
    m = env.physics.model.ptr
    dofs = [m.joint(n).dofadr[0] for n in ("hook_pivot", "shoulder2", "shoulder1")]
    assert np.array_equal(env.physics.data.qfrc_applied[dofs], prof.torque(0.3))
    pol.reset()
    assert not np.any(env.physics.data.qfrc_applied)


def test_model_parameter_applied_alone_and_restored(plan):
    from brachiation_mj.control import choice

    env = ep.environment(1.5)
    m = env.physics.model
    before = {f: np.array(getattr(m, f)) for f in ("body_mass", "body_ipos", "body_inertia", "dof_damping")}
    from brachiation_mj.sim import scenario as sc

    saved = sc.apply(m.ptr, ep.parameter_draw("torso.mass", 1.25))
    b = m.body("torso").id
    changed = np.flatnonzero(np.array(m.body_mass) != before["body_mass"])
    assert changed.tolist() == [b] and m.body_mass[b] == pytest.approx(1.25 * before["body_mass"][b])
    sc.restore(m.ptr, saved)
    ep.run(env, choice.make("tvlqr", plan), Perturbation(parameter="arm1.com", value=0.75))
    for f, v in before.items():
        assert np.array_equal(getattr(m, f), v)


def test_zero_levels_are_the_nominal_episode(plan):
    """Every criterion's zero level plays the nominal episode: the reference dm_control loop
    of the true-state controller on swing_grasp_exact, outcome for outcome."""
    from brachiation_mj import suite
    from brachiation_mj.control import choice
    from brachiation_mj.sim.sensing import SensedPolicy

    ref_env = suite.load("brachiation", "swing_grasp_exact", task_kwargs={"random": 0})
    ctrl = choice.make("tvlqr", plan)
    policy = SensedPolicy(ref_env.physics, ctrl, counts=0)
    ts = ref_env.reset()
    while not ts.last():
        ts = ref_env.step(policy(ts))
    ref = ref_env.task.outcome
    assert ref.grasped and ref.time_s == pytest.approx(0.584)
    zeros = [pr.episode_specs(c, 0, 0.646)[0] for c in ("velocity", "torque", "delay")]
    zeros.append(next(s for s in pr.episode_specs("model", 0, 0.646) if s.level == 1.0))
    for spec in [*zeros, None]:
        pert = Perturbation() if spec is None else spec.perturbation
        o = ep.run(ep.environment(1.5), choice.make("tvlqr", plan), pert)
        assert (o.status, o.time_s, o.impact_speed_mps, o.tip_distance_m) == (
            ref.status,
            ref.time_s,
            ref.impact_speed_mps,
            ref.tip_distance_m,
        )


def test_episodes_are_seeded_and_reproducible(plan):
    a = pr.episode_specs("pulses", 4, 0.646)
    b = pr.episode_specs("pulses", 4, 0.646)
    c = pr.episode_specs("pulses", 5, 0.646)
    assert [s.perturbation.seed for s in a] == [s.perturbation.seed for s in b]
    assert np.array_equal(a[0].perturbation.pulses.amplitudes_nm, b[0].perturbation.pulses.amplitudes_nm)
    assert not np.array_equal(a[0].perturbation.pulses.amplitudes_nm, c[0].perturbation.pulses.amplitudes_nm)
    spec = pr.episode_specs("torque", 4, 0.646)[-1]  # the strongest noise, last repetition
    r1, r2 = pr.play(plan, "pd", spec), pr.play(plan, "pd", spec)
    assert (r1.status, r1.time_s) == (r2.status, r2.time_s)


def test_delay_criterion_and_the_predictor(plan):
    """TVLQR grasps at 0 and 20 ms, misses at 40 ms: 2 of 3; the predictor recovers all, and
    with the exact model its delayed episode is the undelayed one."""
    res = pr.run(plan, pr.Config(controllers=("tvlqr", "tvlqr-predictor"), criteria=("delay",), levels=3, workers=0))
    assert res.scores("tvlqr") == {"delay": pytest.approx(2 / 3)}
    assert res.scores("tvlqr-predictor") == {"delay": 1.0}
    times = [r.time_s for r in res.records if r.controller == "tvlqr-predictor"]
    assert times == [pytest.approx(0.584)] * 3


def test_bad_input_names_the_value(tmp_path):
    from brachiation_mj.cli.commands import protocol_args

    def ns(**kw):
        base = dict(
            protocol="realaigym",
            policy=None,
            controller="tvlqr",
            criterion=None,
            seed=0,
            levels=None,
            workers=0,
            scheduler=None,
        )
        return argparse.Namespace(**(base | kw))

    for kw, text in (
        (dict(protocol="gym"), "gym"),
        (dict(criterion=["speed"]), "speed"),
        (dict(controller="lqr"), "lqr"),
        (dict(levels=0), "levels"),
        (dict(policy=tmp_path / "none.zip"), "none.zip"),
        (dict(seed=-1), "-1"),
    ):
        with pytest.raises(ParameterError, match=text):
            protocol_args.config(ns(**kw))
    for bad in ([], [float("nan")], [-0.1]):
        with pytest.raises(ParameterError):
            cr.check_levels("delay", bad)
    with pytest.raises(ParameterError, match="velocity_noise"):
        Perturbation(velocity_noise=float("nan"))
    with pytest.raises(ParameterError, match="response"):
        Perturbation(response=-1.0)


def test_plot(tmp_path):
    from brachiation_mj.render.protocol_plot import plot_scores

    out = plot_scores({"pd": {"delay": 0.6, "model": 1.0}, "tvlqr": {"delay": 0.7, "model": 1.0}}, tmp_path / "p.png")
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    with pytest.raises(ParameterError):
        plot_scores({}, tmp_path / "q.png")


def test_the_estimator_finds_an_unknown_delay(plan):
    from brachiation_mj.control import choice
    from brachiation_mj.control.predictor import DelayPredictor

    for delay, steps in ((0.0, 0), (0.012, 6), (0.04, 20)):
        c = DelayPredictor(choice.make("tvlqr", plan), None)
        o = ep.run(ep.environment(1.5), c, Perturbation(delay=delay))
        assert c.steps == steps and o.grasped and o.time_s == pytest.approx(0.584)


def test_retries_are_reported_beside_the_first_attempt(plan):
    cfg = pr.Config(controllers=("tvlqr-retry",), criteria=("pulses",), seed=1000, max_attempts=5, workers=0)
    assert cfg.time_limit == pr.RETRY_TIME_LIMIT_S == 5.0
    specs = pr.episode_specs("pulses", 1000, plan.T)[6:8]  # profile 6 grasps first time, 7 on attempt 3
    recs = pr.run_unit((plan, "tvlqr-retry", cfg.time_limit, cfg.max_attempts, specs, None))
    assert [(r.status, r.attempt, r.first_attempt) for r in recs] == [("grasped", 1, True), ("grasped", 3, False)]
    res = pr.Result(cfg, tuple(recs), {})
    assert res.scores("tvlqr-retry") == {"pulses": 0.5}  # the score counts the first attempt only
    assert res.with_retry("tvlqr-retry", "pulses") == 1.0 and res.first_attempt("tvlqr-retry", "pulses") == 0.5
    d = res.to_dict()["controllers"]["tvlqr-retry"]
    assert d["with_retry"] == {"pulses": 1.0} and [f["attempt"] for f in d["failed"]] == [3]
    with pytest.raises(ParameterError, match="max_attempts"):
        pr.Config(max_attempts=0)
    with pytest.raises(ParameterError, match="controller"):
        pr.Config(controllers=("tvlqr-retries",))
