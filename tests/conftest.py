"""Shared test settings: offscreen rendering through EGL unless the caller chose a backend."""

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import pytest  # noqa: E402

import brachiation_mj  # noqa: E402, F401  (its gl_backend module first, before a test module imports mujoco)


@pytest.fixture(scope="session")
def least_effort():
    """The least-effort motor-feasible swing of the paper's robot (``solve(T="auto")``),
    solved once per test session (about 10 s)."""
    from brachiation_mj.planning import collocation

    return collocation.solve(T="auto")


@pytest.fixture(scope="session")
def least_effort_path(least_effort, tmp_path_factory):
    """The least-effort swing saved as .npz."""
    return least_effort.trajectory.save(tmp_path_factory.mktemp("least_effort") / "least_effort.npz")


@pytest.fixture(scope="session")
def mirrored_least_effort():
    """The least-effort swing of hand 1 (the mirrored robot, link 2 holding), once per session."""
    from brachiation_mj.planning import collocation

    return collocation.solve(T="auto", hand=1)


@pytest.fixture(scope="session")
def gait_plans(least_effort, mirrored_least_effort):
    """The gait's plans of the regular ladder, (hand 1's, hand 2's), put in sim.swing_plans' plan cache
    from the session's two solves (so no test plans twice)."""
    from brachiation_mj.sim import swing_plans

    return swing_plans.remember_plan(1, mirrored_least_effort), swing_plans.remember_plan(2, least_effort)
