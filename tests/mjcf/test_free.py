"""The free model's hook friction acts only while a hand holds a bar."""

import mujoco
import numpy as np
import pytest

from brachiation_mj.errors import ParameterError
from brachiation_mj.mjcf import free
from brachiation_mj.robot.params import PAPER_ROBOT


@pytest.fixture(scope="module")
def model():
    return free.load_free_model("torque")


def _passive(m, d):
    d.qvel[list(free.HINGE_DOFS)] = 2.0
    mujoco.mj_forward(m, d)
    return d.qfrc_passive.copy()


@pytest.mark.parametrize("hand", free.HANDS, ids=lambda h: h.name)
def test_hold_then_reset_leaves_no_hook_friction(model, hand):
    d = mujoco.MjData(model)
    free.hold(model, d, hand, "bar_pivot")
    assert np.any(_passive(model, d) != 0.0)  # holding: -mu1 on the holding link's rotation
    free.reset(model, d)
    assert all(bar is None for bar in free.holding(model, d).values())
    np.testing.assert_array_equal(model.tendon_damping, 0.0)
    np.testing.assert_array_equal(_passive(model, d), 0.0)


def test_sync_follows_the_equalities(model):
    d = mujoco.MjData(model)
    free.hold(model, d, free.HAND2, "bar_pivot")
    mujoco.mj_resetData(model, d)  # a raw reset: equalities off, damping left on
    assert model.tendon_damping[model.tendon(free.HAND2.hook_tendon).id] == PAPER_ROBOT.mu1
    free.sync_hook_friction(model, d)
    np.testing.assert_array_equal(model.tendon_damping, 0.0)
    d.eq_active[model.equality(free.equality_name(free.HAND1, "bar_pivot")).id] = 1
    free.sync_hook_friction(model, d)
    assert model.tendon_damping[model.tendon(free.HAND1.hook_tendon).id] == PAPER_ROBOT.mu1
    assert model.tendon_damping[model.tendon(free.HAND2.hook_tendon).id] == 0.0
    free.release(model, d, free.HAND1)


def test_reset_to_a_keyframe_and_an_unknown_one(model):
    d = mujoco.MjData(model)
    free.hold(model, d, free.HAND1, "bar_pivot")
    free.reset(model, d, keyframe="initial")
    np.testing.assert_array_equal(model.tendon_damping, 0.0)
    with pytest.raises(ParameterError, match="'nope'"):
        free.reset(model, d, keyframe="nope")
