"""The free-flight equations: a Lagrangian system whose centre of mass falls freely."""

import numpy as np
import pytest

from brachiation_mj.errors import StateError
from brachiation_mj.robot import dynamics, flight
from brachiation_mj.robot.params import PAPER_ROBOT


def _states(n=50, seed=3):
    rng = np.random.default_rng(seed)
    q = np.concatenate([rng.uniform(-1, 1, (n, 2)), rng.uniform(-np.pi, np.pi, (n, 3))], axis=1)
    qd = rng.uniform(-10, 10, (n, 5))
    u = rng.uniform(-2, 2, (n, 2))
    return q, qd, u


def test_mass_matrix_is_symmetric_positive_definite_with_the_pinned_block():
    q, _, _ = _states()
    M = flight.mass_matrix(q)
    np.testing.assert_allclose(M, np.swapaxes(M, -1, -2), atol=0)
    assert np.all(np.linalg.eigvalsh(M) > 0)
    np.testing.assert_allclose(M[:, 2:, 2:], dynamics.mass_matrix(q[:, 2:]), atol=0)
    np.testing.assert_allclose(M[:, 0, 0], flight.total_mass(), atol=0)


def test_coupling_is_the_gradient_of_the_mass_moment():
    q, _, _ = _states(10)
    eps = 1e-6
    B = flight.coupling(q)
    for j in range(3):
        dq = np.zeros(5)
        dq[2 + j] = eps
        num = (flight.centre_of_mass(q + dq) - flight.centre_of_mass(q - dq)) * flight.total_mass() / (2 * eps)
        np.testing.assert_allclose(B[..., j], num, atol=1e-8)


def test_centre_of_mass_falls_freely_whatever_the_shoulder_torques():
    """M (p + S / M)'' = (0, -M g): the torques are internal."""
    q, qd, u = _states()
    qdd = flight.forward_dynamics(q, qd, u)
    eps = 1e-5

    # the COM's acceleration by finite differences along the motion
    def com(t):
        return flight.centre_of_mass(q + qd * t + 0.5 * qdd * t**2)

    acc = (com(eps) - 2 * com(0.0) + com(-eps)) / eps**2
    np.testing.assert_allclose(acc, np.broadcast_to([0.0, -PAPER_ROBOT.g], acc.shape), atol=1e-3)


def test_inverse_dynamics_undoes_forward_dynamics():
    q, qd, u = _states()
    qdd = flight.forward_dynamics(q, qd, u)
    np.testing.assert_allclose(flight.inverse_dynamics(q, qd, qdd), flight.generalized_forces(u), atol=1e-10)


def test_bias_is_the_lagrangian_one():
    """Wf = d/dt(dL/dqd) - Mf qdd - dL/dq by finite differences of the energies, at qdd = 0."""
    q, qd, _ = _states(10)
    eps = 1e-6
    Wnum = np.zeros_like(q)
    for j in range(5):
        e = np.zeros(5)
        e[j] = eps
        # d/dt (Mf qd)_j at qdd = 0 is (dMf/dt qd)_j; dL/dq_j = dT/dq_j - dV/dq_j
        dM_dt = (flight.mass_matrix(q + qd * eps) - flight.mass_matrix(q - qd * eps)) / (2 * eps)
        dT = (flight.kinetic_energy(q + e, qd) - flight.kinetic_energy(q - e, qd)) / (2 * eps)
        dV = (flight.potential_energy(q + e) - flight.potential_energy(q - e)) / (2 * eps)
        Wnum[:, j] = np.einsum("ni,ni->n", dM_dt[:, j, :], qd) - dT + dV
    np.testing.assert_allclose(flight.bias_forces(q, qd), Wnum, atol=1e-5)


def test_energy_is_conserved_without_torque_or_friction():
    q, qd, _ = _states(1, seed=5)
    q, qd = q[0], qd[0] * 0.3
    u = np.zeros(2)
    dt = 1e-4

    def f(x, v):
        return v, flight.forward_dynamics(x, v, u)

    e0 = flight.kinetic_energy(q, qd) + flight.potential_energy(q)
    for _ in range(2000):
        k1 = f(q, qd)
        k2 = f(q + 0.5 * dt * k1[0], qd + 0.5 * dt * k1[1])
        k3 = f(q + 0.5 * dt * k2[0], qd + 0.5 * dt * k2[1])
        k4 = f(q + dt * k3[0], qd + dt * k3[1])
        q = q + dt / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
        qd = qd + dt / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
    e1 = flight.kinetic_energy(q, qd) + flight.potential_energy(q)
    assert abs(e1 - e0) <= 1e-9 * max(1.0, abs(e0))


def test_no_hook_friction_in_flight():
    q, qd, _ = _states(5)
    a = flight.bias_forces(q, qd, PAPER_ROBOT.replace(mu1=0.5))
    b = flight.bias_forces(q, qd, PAPER_ROBOT.replace(mu1=0.0))
    np.testing.assert_array_equal(a, b)


def test_a_wrong_width_names_the_shape():
    with pytest.raises(StateError, match="shape"):
        flight.mass_matrix(np.zeros(3))
    with pytest.raises(StateError, match="non-finite"):
        flight.forward_dynamics(np.full(5, np.nan), np.zeros(5), np.zeros(2))
