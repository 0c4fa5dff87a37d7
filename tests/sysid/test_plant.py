"""The plant's model: parameters written into a compiled model equal the model compiled for them."""

from __future__ import annotations

import copy

import mujoco
import numpy as np

from brachiation_mj.mjcf.ladder_model import ladder_geometry, ladder_model
from brachiation_mj.sysid.plant import PAPER_PLANT, write_plant

NAMES = ("m0", "m1", "m2", "m3", "a1", "a2", "a3", "I1", "I2", "I3", "mu1", "mu2", "R2", "Kt2", "R3", "Kt3")


def _drawn(seed: int):
    rng = np.random.default_rng(seed)
    return PAPER_PLANT.with_values(
        {n: PAPER_PLANT.value(n) * (1 + rng.uniform(-0.25, 0.25)) if PAPER_PLANT.value(n) else 0.003 for n in NAMES}
    )


def _arrays(model: mujoco.MjModel) -> dict[str, np.ndarray]:
    return {
        n: getattr(model, n) for n in dir(model) if not n.startswith("_") and isinstance(getattr(model, n), np.ndarray)
    }


def test_written_model_equals_the_compiled_one_field_by_field():
    for seed in range(3):
        plant = _drawn(seed)
        compiled = _arrays(plant.model(contacts=False))
        written = _arrays(write_plant(copy.copy(PAPER_PLANT.model(contacts=False)), plant))
        assert compiled.keys() == written.keys()
        for name, value in compiled.items():
            np.testing.assert_array_equal(written[name], value, err_msg=name)


def test_ladder_model_of_a_plant_has_its_two_motors():
    plant = PAPER_PLANT.with_values({"R3": 3.0, "Kt3": 0.05})
    ladder = ladder_geometry(4)
    m = plant.ladder_model(ladder)
    assert m.actuator("shoulder1_motor").gainprm[:2].tolist() == [3.0, 0.05]
    paper = ladder_model(ladder)
    np.testing.assert_array_equal(m.actuator("shoulder2_motor").gainprm, paper.actuator("shoulder2_motor").gainprm)
    np.testing.assert_array_equal(PAPER_PLANT.ladder_model(ladder).body_mass, paper.body_mass)
