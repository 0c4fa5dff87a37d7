"""Recording: a simulated robot hanging from one bar plays a voltage schedule, and is logged.

The robot starts hanging still (all angles 0, the equilibrium at 0 V). At each control step
(the model's timestep) the encoders read the true angles (quantized to the scenario's counts
per revolution, :class:`~brachiation_mj.sim.sensing.Encoder`), the schedule's voltage is
commanded and reaches the motors after the delay (:class:`~brachiation_mj.sim.sensing.DelayLine`:
the plant's own delay plus the scenario's), and the armature currents at that instant are read
with Gaussian noise of ``current_noise`` A. The scenario's model factors (masses, motors,
friction: :func:`brachiation_mj.sim.scenario.apply`, drawn from ``seed``) perturb the plant;
its start factor is not used (the log starts at rest). Contacts with the bars stay on: a
schedule that makes the robot touch a bar is refused, naming the time.
"""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np

from brachiation_mj.checks import check_nonnegative, check_seed
from brachiation_mj.errors import ParameterError
from brachiation_mj.mjcf.conventions import to_paper
from brachiation_mj.sim import scenario as scenarios
from brachiation_mj.sim.sensing import DelayLine, Encoder
from brachiation_mj.sysid.log import Log
from brachiation_mj.sysid.plant import Plant, armature_currents
from brachiation_mj.sysid.schedule import Schedule


@dataclasses.dataclass(frozen=True)
class RecordConfig:
    """How a run is sensed: the scenario (its model factors drawn from ``seed``, its encoder
    counts and delay), whether the hook's angle and the currents are logged, the currents'
    noise (A, standard deviation), and the noise's seed (``seed`` as well)."""

    scenario: scenarios.Scenario = scenarios.NOMINAL
    seed: int = 0
    hook: bool = True
    currents: bool = True
    current_noise: float = 0.0

    def __post_init__(self) -> None:
        if not isinstance(self.scenario, scenarios.Scenario):
            raise ParameterError(f"scenario must be a Scenario, got {type(self.scenario).__name__}")
        object.__setattr__(self, "seed", check_seed("seed", self.seed))
        object.__setattr__(self, "current_noise", check_nonnegative("current_noise", self.current_noise))


def record(plant: Plant, schedule: Schedule, config: RecordConfig = RecordConfig()) -> Log:
    """Simulate ``plant`` playing ``schedule`` under ``config``; the log of the run."""
    model = plant.model(contacts=True)
    if abs(schedule.dt - model.opt.timestep) > 1e-12:
        raise ParameterError(
            f"the schedule's step {schedule.dt!r} s must be the model's timestep {model.opt.timestep!r} s"
        )
    schedule.check_envelope(max(m.rated_voltage for m in plant.motors))
    sc = config.scenario
    scenarios.apply(model, sc.draw(config.seed))
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    encoder = Encoder(sc.encoder, model.opt.timestep)
    delay = DelayLine(plant.delay + sc.delay, model.opt.timestep)
    rng = np.random.default_rng(config.seed)
    n = schedule.time.size
    angles = np.empty((n, 3))
    currents = np.empty((n, 2))
    for k in range(n):
        angles[k] = encoder.read(to_paper(data.qpos))
        applied = delay(schedule.voltage[k])
        data.ctrl[:] = applied
        currents[k] = armature_currents(model, applied, data.qvel)
        mujoco.mj_step(model, data)
        if data.ncon:
            c = data.contact[0]
            raise ParameterError(
                f"the schedule makes the robot touch the bars at t = {data.time:.3f} s "
                f"(geoms {model.geom(c.geom1).name} and {model.geom(c.geom2).name}): "
                "choose smaller limits or voltages"
            )
        if not np.all(np.isfinite(data.qpos)):
            raise ParameterError(f"the simulation diverged at t = {data.time:.3f} s")
    if config.current_noise:
        currents = currents + rng.normal(0.0, config.current_noise, currents.shape)
    meta = {
        "source": "brachiation_mj record",
        "scenario": repr(sc),
        "seed": str(config.seed),
        "delay_s": repr(plant.delay + sc.delay),
    }
    return Log(
        time=schedule.time.copy(),
        theta1=angles[:, 0] if config.hook else None,
        theta2=angles[:, 1],
        theta3=angles[:, 2],
        voltage=schedule.voltage.copy(),
        current=currents if config.currents else None,
        meta=meta,
    )


__all__ = ["RecordConfig", "record"]
