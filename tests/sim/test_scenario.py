"""Scenarios: seeded draws, exact apply/restore on an MjModel, encoder and delay wrappers."""

import math

import dm_env
import mujoco
import numpy as np
import pytest

from brachiation_mj import suite
from brachiation_mj.errors import ParameterError
from brachiation_mj.mjcf import conventions, loader
from brachiation_mj.robot.motor import dcmotor_torque
from brachiation_mj.robot.params import PAPER_MOTOR
from brachiation_mj.sim import scenario as sc
from brachiation_mj.sim.sensing import Encoder, SensedPolicy


def _fields(model: mujoco.MjModel) -> dict[str, bytes]:
    out = {}
    for name in dir(model):
        if name.startswith("_"):
            continue
        value = getattr(model, name)
        if isinstance(value, np.ndarray):
            out[name] = value.tobytes()
    return out


@pytest.fixture(scope="module")
def env():
    return suite.load("brachiation", "swing_grasp", task_kwargs={"random": 0})


def test_apply_restore_is_exact(env):
    model = env.physics.model.ptr
    before = _fields(model)
    saved = sc.apply(model, sc.REALISTIC.draw(7))
    changed = [k for k, v in _fields(model).items() if v != before[k]]
    assert set(changed) == {
        "body_mass",
        "body_ipos",
        "body_inertia",
        "actuator_gainprm",
        "actuator_forcerange",
        "dof_damping",
    }
    sc.restore(model, saved)
    after = _fields(model)
    assert after.keys() == before.keys()
    assert [k for k in before if after[k] != before[k]] == []


def test_draw_changes_the_physics_as_stated():
    model = loader.load_model("dcmotor")
    nominal = loader.load_model("dcmotor")
    draw = sc.REALISTIC.draw(3)
    sc.apply(model, draw)
    for i, name in enumerate(sc.BODIES):
        fm, fc, fi = draw.body_factors[i]
        assert model.body(name).mass[0] == pytest.approx(nominal.body(name).mass[0] * fm, rel=1e-15)
        np.testing.assert_allclose(model.body(name).ipos, nominal.body(name).ipos * fc, rtol=1e-15)
        np.testing.assert_allclose(model.body(name).inertia, nominal.body(name).inertia * fi, rtol=1e-15)
    assert 0.0 <= model.dof_damping[model.joint("hook_pivot").dofadr[0]] == draw.mu1 <= 0.02
    # the dcmotor obeys the drawn R and Kt: torque at 10 V and 3 rad/s from the motor formula
    data = mujoco.MjData(model)
    data.ctrl[:] = 10.0
    data.qvel[:] = 0.0
    data.qvel[model.joint("shoulder2").dofadr[0]] = 3.0
    data.qvel[model.joint("shoulder1").dofadr[0]] = 3.0
    mujoco.mj_forward(model, data)
    for a, name in enumerate(conventions.ACTUATORS):
        fr, fk = draw.motor_factors[a]
        motor = PAPER_MOTOR
        kt, r = motor.torque_constant * fk, motor.resistance * fr
        tau_m = kt / r * (10.0 - kt * motor.gear_ratio * 3.0)
        expected = motor.gear_ratio * motor.gear_efficiency * tau_m
        dof = model.joint(name.replace("_motor", "")).dofadr[0]
        assert data.qfrc_actuator[dof] == pytest.approx(expected, rel=1e-9)
    assert dcmotor_torque(10.0, 3.0) == pytest.approx(
        PAPER_MOTOR.gear_ratio
        * PAPER_MOTOR.torque_constant
        / PAPER_MOTOR.resistance
        * (10.0 - PAPER_MOTOR.torque_constant * PAPER_MOTOR.gear_ratio * 3.0),
        rel=1e-12,
    )


def test_draws_are_seeded_and_bounded():
    a, b, c = sc.REALISTIC.draw(11), sc.REALISTIC.draw(11), sc.REALISTIC.draw(12)
    np.testing.assert_array_equal(a.body_factors, b.body_factors)
    np.testing.assert_array_equal(a.motor_factors, b.motor_factors)
    assert a.mu1 == b.mu1
    assert not np.array_equal(a.body_factors, c.body_factors)
    factors = np.array([sc.REALISTIC.draw(s).body_factors for s in range(200)])
    assert factors.min() >= 0.9 and factors.max() <= 1.1
    assert factors.min() < 0.905 and factors.max() > 1.095  # the whole range is used
    # one factor's draws do not depend on another's level
    only = sc.REALISTIC.only("mass").draw(11)
    np.testing.assert_array_equal(only.body_factors, a.body_factors)
    np.testing.assert_array_equal(only.motor_factors, np.ones((2, 2)))
    assert only.mu1 is None


def test_nominal_draw_leaves_the_model_alone():
    model = loader.load_model("dcmotor")
    before = _fields(model)
    sc.apply(model, sc.NOMINAL.draw(5))
    assert _fields(model) == before


def test_levels_only_and_scaled():
    assert sc.get("realistic") == sc.REALISTIC
    two = sc.REALISTIC.scaled(2.0)
    assert (two.mass, two.motor, two.friction, two.start, two.encoder, two.delay) == (
        0.2,
        0.2,
        0.04,
        (2.0, 6.0),
        1000,
        0.01,
    )
    enc = sc.REALISTIC.only("encoder")
    assert enc == sc.Scenario(encoder=2000)
    kw = sc.REALISTIC.task_kwargs(4)
    assert kw == {"random": 4, "angle_noise": math.radians(1.0), "velocity_noise": math.radians(3.0)}
    assert sc.NOMINAL.task_kwargs(4)["angle_noise"] == 0.0


@pytest.mark.parametrize(
    "kwargs, name",
    [
        ({"mass": -0.1}, "mass"),
        ({"mass": 1.0}, "mass"),
        ({"motor": float("nan")}, "motor"),
        ({"friction": -1}, "friction"),
        ({"encoder": 2.5}, "encoder"),
        ({"encoder": -1}, "encoder"),
        ({"delay": -0.001}, "delay"),
        ({"start": (1.0,)}, "start"),
        ({"start": (1.0, -3.0)}, "start"),
    ],
)
def test_bad_levels_are_named(kwargs, name):
    with pytest.raises(ParameterError, match=name):
        sc.Scenario(**kwargs)


def test_bad_names():
    with pytest.raises(ParameterError, match="'windy'"):
        sc.get("windy")
    with pytest.raises(ParameterError, match="'wind'"):
        sc.REALISTIC.only("wind")
    with pytest.raises(ParameterError, match="seed"):
        sc.REALISTIC.draw(-1)


def test_encoder_quantizes_and_estimates_velocity():
    enc = Encoder(2000, dt=0.002, tau=0.0)
    r = 2 * math.pi / 2000
    q = np.array([0.1234, -1.0, 2.5])
    np.testing.assert_allclose(enc.read(q), np.round(q / r) * r, rtol=0, atol=1e-15)
    assert np.max(np.abs(enc.read(q) - q)) <= r / 2
    # a steady motion (2, -1, 0.5 rad/s) over 0.2 s = 25 filter time constants (8 ms)
    dt, w = 0.002, np.array([2.0, -1.0, 0.5])
    exact, enc = Encoder(0, dt=dt), Encoder(2000, dt=dt)
    alpha = math.exp(-dt / 0.008)
    assert enc.alpha == pytest.approx(alpha, rel=1e-15)
    rate, prev, errors = np.zeros(3), None, []
    for k in range(101):
        q = 0.3 + w * k * dt
        _, qd_exact = exact(k * dt, q)
        _, qd = enc(k * dt, q)
        read = np.round(q / r) * r  # the filter of the count differences, stated here
        if prev is not None:
            rate = alpha * rate + (1.0 - alpha) * (read - prev) / dt
        prev = read
        np.testing.assert_allclose(qd, rate, rtol=0, atol=1e-9)
        if k > 50:
            errors.append(qd - w)
    # on the true angles the estimate is the rate, but for the filter's start transient w alpha^100
    np.testing.assert_allclose(qd_exact, w, rtol=0, atol=1e-9)
    # with counts: within one count per step through the filter's gain, (1 - alpha) r / dt
    # (0.35 rad/s), at every step of the last 0.1 s; their mean within one count over it
    errors = np.array(errors)
    assert np.max(np.abs(errors)) <= (1.0 - alpha) * r / dt
    assert np.max(np.abs(errors.mean(axis=0))) <= r / (len(errors) * dt)
    np.testing.assert_allclose(qd, w, atol=0.25)
    assert Encoder(0).read(q) is not q and np.array_equal(Encoder(0).read(q), q)


class _Counter:
    """A controller whose voltage is the step count (to see the delay)."""

    class motor:
        rated_voltage = 24.0

    def __init__(self):
        self.k = 0

    def reset(self):
        self.k = 0

    def voltage(self, t, q, qd):
        self.k += 1
        return np.array([self.k, -self.k], dtype=float)


@pytest.mark.parametrize(
    "delay, expected", [(0.0, [1, 2, 3, 4, 5]), (0.004, [1, 1, 1, 2, 3]), (0.005, [1, 1, 1, 1.5, 2.5])]
)
def test_delay_fifo(env, delay, expected):
    policy = SensedPolicy(env.physics, _Counter(), delay=delay, control_timestep=0.002)
    ts = env.reset()
    got = []
    for k in range(5):
        step = ts if k == 0 else dm_env.transition(0.0, ts.observation)
        got.append(policy(step)[0] * 24.0)
    np.testing.assert_allclose(got, expected, atol=1e-12)


class _Recorder(_Counter):
    def __init__(self):
        super().__init__()
        self.seen = []

    def voltage(self, t, q, qd):
        self.seen.append((np.array(q), np.array(qd)))
        return super().voltage(t, q, qd)


def test_sensing_off_passes_the_true_state_and_on_never_does(env):
    ts = env.reset()
    for counts in (0, 2000):
        rec = _Recorder()
        SensedPolicy(env.physics, rec, counts=counts)(ts)
        q, qd = rec.seen[0]
        if counts == 0:
            np.testing.assert_array_equal(q, env.physics.angles())
            np.testing.assert_array_equal(qd, env.physics.velocities())
        else:
            assert not np.array_equal(q, env.physics.angles())
            np.testing.assert_array_equal(qd, np.zeros(3))  # no reading yet to difference
