"""The analytic model of eq. 2-9: properties that hold at any state, and bad input."""

import sys

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from brachiation_mj.errors import StateError
from brachiation_mj.robot import dynamics, kinematics
from brachiation_mj.robot.params import FINAL_POSTURE, INITIAL_POSTURE, PAPER_ROBOT, bar_spacing

angles = arrays(np.float64, 3, elements=st.floats(-np.pi, np.pi, allow_nan=False))
speeds = arrays(np.float64, 3, elements=st.floats(-20.0, 20.0, allow_nan=False))
torques = arrays(np.float64, 2, elements=st.floats(-2.0, 2.0, allow_nan=False))


@settings(max_examples=300, deadline=None)
@given(angles)
def test_mass_matrix_symmetric_positive_definite(q):
    A = dynamics.mass_matrix(q)
    np.testing.assert_array_equal(A, A.T)
    eig = np.linalg.eigvalsh(A)
    # The smallest eigenvalue is bounded below by the links' own inertias about the shoulder.
    assert eig.min() > 1e-3


@settings(max_examples=300, deadline=None)
@given(angles, speeds, torques)
def test_inverse_of_forward_dynamics_is_identity(q, qd, u):
    qdd = dynamics.forward_dynamics(q, qd, u)
    U = dynamics.inverse_dynamics(q, qd, qdd)
    np.testing.assert_allclose(U[0], 0.0, atol=1e-11)  # the hook is passive
    np.testing.assert_allclose(U[1:], u, rtol=0, atol=1e-11)


@settings(max_examples=200, deadline=None)
@given(angles, speeds, arrays(np.float64, 2, elements=st.floats(-50.0, 50.0)))
def test_eq_3_1_to_3_3_reproduce_forward_dynamics(q, qd, qdd23):
    """Eq. 3-1 with prescribed theta2'', theta3'' and eqs. 3-2/3-3 invert each other."""
    qdd1 = dynamics.theta1_acceleration(q, qd, qdd23[0], qdd23[1])
    qdd = np.array([qdd1, qdd23[0], qdd23[1]])
    u = dynamics.shoulder_torques(q, qd, qdd)
    np.testing.assert_allclose(dynamics.forward_dynamics(q, qd, u), qdd, rtol=1e-9, atol=1e-9)


def test_postures_put_both_hooks_on_their_bars():
    X = bar_spacing()
    for posture, target in ((INITIAL_POSTURE, -X), (FINAL_POSTURE, X)):
        pts = kinematics.link_points(posture)
        np.testing.assert_allclose(pts["hook1"], [0.0, 0.0], atol=1e-15)
        np.testing.assert_allclose(pts["hook2"], [target, 0.0], atol=1e-15)


def test_static_torques_in_the_initial_posture():
    """At rest, U equals the gravity torques; the paper's hanging pose needs no hook torque only
    when the whole robot's COM is below the hook."""
    U = dynamics.inverse_dynamics(INITIAL_POSTURE, np.zeros(3), np.zeros(3))
    W = dynamics.bias_forces(INITIAL_POSTURE, np.zeros(3))
    np.testing.assert_allclose(U, W, rtol=1e-15)
    # U3 holds link 3 vertical: its own gravity torque is zero; only link 2's weight remains.
    p = PAPER_ROBOT
    phi2 = sum(INITIAL_POSTURE)
    assert U[2] == pytest.approx(p.m2 * p.g * p.a2 * np.sin(phi2), rel=1e-12)


def _python_lines(fn, *args) -> int:
    """Number of Python lines executed by ``fn(*args)`` (sys.settrace line events, every frame).

    A Python loop over the batch, also one hidden in np.vectorize, np.apply_along_axis or a
    comprehension, executes its body once per element; numpy's C loops execute no Python line.
    """
    count = 0

    def tracer(frame, event, arg):
        nonlocal count
        if event == "line":
            count += 1
        return tracer

    previous = sys.gettrace()
    sys.settrace(tracer)
    try:
        fn(*args)
    finally:
        sys.settrace(previous)
    return count


def _batch(shape, seed=0):
    rng = np.random.default_rng(seed)
    q = rng.uniform(-3, 3, shape + (3,))
    qd = rng.uniform(-3, 3, shape + (3,))
    qdd = rng.uniform(-30, 30, shape + (3,))
    u = rng.uniform(-1, 1, shape + (2,))
    return q, qd, qdd, u


def test_batch_shapes_and_no_python_loop():
    q, qd, qdd, u = _batch((4, 5))
    assert dynamics.mass_matrix(q).shape == (4, 5, 3, 3)
    assert dynamics.bias_forces(q, qd).shape == (4, 5, 3)
    out = dynamics.forward_dynamics(q, qd, u)
    assert out.shape == (4, 5, 3)
    np.testing.assert_allclose(out[2, 3], dynamics.forward_dynamics(q[2, 3], qd[2, 3], u[2, 3]), rtol=1e-14)

    # "No Python loop over the batch": the Python lines executed are the same for 20 states as
    # for 2,000 (same number of axes, so numpy takes the same code paths).
    calls = {
        "mass_matrix": lambda q, qd, qdd, u: dynamics.mass_matrix(q),
        "bias_forces": lambda q, qd, qdd, u: dynamics.bias_forces(q, qd),
        "forward_dynamics": lambda q, qd, qdd, u: dynamics.forward_dynamics(q, qd, u),
        "inverse_dynamics": lambda q, qd, qdd, u: dynamics.inverse_dynamics(q, qd, qdd),
        "theta1_acceleration": lambda q, qd, qdd, u: dynamics.theta1_acceleration(q, qd, qdd[..., 1], qdd[..., 2]),
        "shoulder_torques": lambda q, qd, qdd, u: dynamics.shoulder_torques(q, qd, qdd),
        "total_energy": lambda q, qd, qdd, u: dynamics.total_energy(q, qd),
        "rk4_step": lambda q, qd, qdd, u: dynamics.rk4_step(q, qd, u, 0.002),
        "simulate": lambda q, qd, qdd, u: dynamics.simulate(q, qd, np.broadcast_to(u, (3,) + u.shape), 0.002),
    }
    small, large = _batch((4, 5), seed=1), _batch((40, 50), seed=2)
    for name, call in calls.items():
        call(*small)  # first call: imports and caches inside numpy happen here, not below
        n_small = _python_lines(call, *small)
        n_large = _python_lines(call, *large)
        assert n_small > 0, name
        assert n_large == n_small, f"{name}: {n_small} Python lines for 20 states, {n_large} for 2,000"

    # The probe sees a loop over the batch when there is one.
    def looped(q, qd, qdd, u):
        flat = q.reshape(-1, 3)
        return np.stack([dynamics.mass_matrix(x) for x in flat])

    n_small = _python_lines(looped, *small)
    assert _python_lines(looped, *large) > 50 * n_small


@pytest.mark.parametrize(
    "bad,match",
    [
        (np.zeros(2), r"shape \(\.\.\., 3\)"),
        (np.array([0.0, np.nan, 0.0]), r"non-finite entry nan at index \(1,\)"),
        (np.array([0.0, 0.0, np.inf]), r"non-finite entry inf"),
        ("abc", "numeric"),
    ],
)
def test_bad_state_named(bad, match):
    with pytest.raises(StateError, match=match):
        dynamics.mass_matrix(bad)
    with pytest.raises(StateError):
        dynamics.forward_dynamics(np.zeros(3), bad, np.zeros(2))


def test_bad_torque_named():
    with pytest.raises(StateError, match="u has a non-finite"):
        dynamics.forward_dynamics(np.zeros(3), np.zeros(3), [np.nan, 0.0])
    with pytest.raises(StateError, match=r"u must have shape"):
        dynamics.forward_dynamics(np.zeros(3), np.zeros(3), [0.0, 0.0, 0.0, 0.0])
