"""Gymnasium environments of the brachiation suite (optional extra ``gym``).

Importing this module registers ``Brachiation/SwingGrasp-v0``,
``Brachiation/SwingGraspExact-v0``, ``Brachiation/Ladder-v0``, ``Brachiation/LadderIrregular-v0``
and ``Brachiation/SwingGraspRL-v0`` (the training variant of :mod:`brachiation_mj.suite.swing_rl`)
through shimmy's ``DmControlCompatibilityV0``::

    import gymnasium
    import brachiation_mj.suite.gym  # noqa: F401  (registers the ids)
    env = gymnasium.make("Brachiation/SwingGrasp-v0")                         # Dict observation
    env = gymnasium.make("Brachiation/SwingGrasp-v0", flat_observation=True)  # one Box

The spaces follow the RL libraries' conventions (Stable-Baselines3, gymnasium's checker):
observations and actions are float32 with finite bounds. ``orientations`` (sin, cos) lie in
[-1, 1], ``time_remaining`` in [0, time_limit] s; velocities and distances have no physical
bound (a diverging step ends the episode), so their bounds are float32's finite range.
``flat_observation=True`` gives the Box that ``gymnasium.wrappers.FlattenObservation`` makes
of the Dict (keys in alphabetical order). Actions are cast to float64 for MuJoCo.

``reset(seed=s)`` reseeds the task's RandomState, so the seed fixes the initial state.

The swing ids (:data:`VECTOR_IDS`) also have a vector entry point, the batched environment
(:class:`~brachiation_mj.suite.batched.BrachiationVectorEnv`, :func:`make_vector_env`)::

    envs = gymnasium.make_vec("Brachiation/SwingGrasp-v0", num_envs=64,
                              vectorization_mode="vector_entry_point")  # or no mode: the default
    obs, info = envs.reset(seed=0)  # env i from RandomState(0 + i); flat float32 rows (64, 14)

Its observations are the batched environment's flat rows (``OBSERVATION_LAYOUT`` order, not
the alphabetical order of ``flat_observation=True``); ``vectorization_mode="sync"`` still
gives gymnasium's SyncVectorEnv of the single environments.
The core package never imports gymnasium; install it with ``pip install 'brachiation_mj[gym]'``.
Neither this module nor building an environment loads OpenGL (:mod:`brachiation_mj.gl_backend`).
"""

from __future__ import annotations

from typing import Any

import gymnasium
import numpy as np
from gymnasium import spaces
from shimmy.dm_control_compatibility import DmControlCompatibilityV0

from brachiation_mj import suite
from brachiation_mj.errors import ParameterError

ENV_IDS: dict[str, str] = {
    "Brachiation/SwingGrasp-v0": "swing_grasp",
    "Brachiation/SwingGraspExact-v0": "swing_grasp_exact",
    "Brachiation/Ladder-v0": "ladder",
    "Brachiation/LadderIrregular-v0": "ladder_irregular",
    "Brachiation/SwingGraspRL-v0": "swing_grasp_rl",  # suite.swing_rl: 10 ms step, shaped reward
}
#: The ids with a vector entry point: their tasks have a batched environment.
VECTOR_IDS: tuple[str, ...] = (
    "Brachiation/SwingGrasp-v0",
    "Brachiation/SwingGraspExact-v0",
    "Brachiation/SwingGraspRL-v0",
)
DTYPE = np.float32
_FINITE = float(np.finfo(DTYPE).max)


def _observation_space(env) -> spaces.Dict:
    """float32 Boxes with the bounds stated in the module docstring."""
    time_limit = float(env.task.time_limit)
    boxes: dict[str, spaces.Space] = {}
    for key, spec in env.observation_spec().items():
        low, high = -_FINITE, _FINITE
        if key == "orientations":
            low, high = -1.0, 1.0
        elif key == "time_remaining":
            low, high = 0.0, time_limit
        boxes[key] = spaces.Box(low, high, shape=spec.shape, dtype=DTYPE)
    return spaces.Dict(boxes)


class BrachiationEnv(DmControlCompatibilityV0):
    """shimmy's wrapper with float32 spaces, an optional flat observation, and a
    ``reset(seed=...)`` that also reseeds the dm_control task."""

    metadata: dict[str, Any]

    def __init__(
        self,
        env,
        render_mode: str | None = None,
        render_kwargs: dict[str, Any] | None = None,
        flat_observation: bool = False,
    ):
        if not isinstance(flat_observation, bool):
            raise ParameterError(f"flat_observation must be a bool, got {flat_observation!r}")
        # shimmy writes render_fps into the metadata it finds (its class's dict, shared by every
        # env): give this env its own, and the rate of its control steps in real time (shimmy
        # writes control_timestep x 1000, 2.0 for a 2 ms step)
        self.metadata = dict(type(self).metadata)
        super().__init__(env, render_mode=render_mode, render_kwargs=render_kwargs)
        self.metadata["render_fps"] = round(1.0 / env.control_timestep(), 9)
        self.flat_observation = flat_observation
        self.dict_observation_space = _observation_space(env)
        self.observation_space = (
            spaces.flatten_space(self.dict_observation_space) if flat_observation else self.dict_observation_space
        )
        spec = env.action_spec()
        self.action_space = spaces.Box(
            spec.minimum.astype(DTYPE), spec.maximum.astype(DTYPE), shape=spec.shape, dtype=DTYPE
        )

    def _observation(self, obs: dict[str, np.ndarray]):
        """float32 arrays; time_remaining clipped at 0 (the last step can overshoot by one ulp)."""
        out = {key: np.asarray(obs[key], dtype=DTYPE) for key in self.dict_observation_space}
        out["time_remaining"] = np.maximum(out["time_remaining"], DTYPE(0.0))
        return spaces.flatten(self.dict_observation_space, out) if self.flat_observation else out

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        """Reset the episode; ``seed`` also reseeds the dm_control task's random state. Returns the
        first observation (float32) and the info."""
        if seed is not None:
            self._env.task.random.seed(seed)
        obs, info = super().reset(seed=seed, options=options)
        return self._observation(obs), info

    def step(self, action):
        """Step with ``action`` (the supply fractions); returns gymnasium's (observation, reward,
        terminated, truncated, info), the observation float32."""
        obs, reward, terminated, truncated, info = super().step(np.asarray(action, dtype=np.float64))
        return self._observation(obs), float(reward), terminated, truncated, info


def make_env(
    task_name: str = "swing_grasp",
    render_mode: str | None = None,
    render_kwargs: dict[str, Any] | None = None,
    task_kwargs: dict | None = None,
    environment_kwargs: dict | None = None,
    flat_observation: bool = False,
) -> BrachiationEnv:
    """The suite task ``task_name`` as a Gymnasium environment (``flat_observation``: one
    float32 Box instead of the Dict)."""
    env = suite.load("brachiation", task_name, task_kwargs=task_kwargs, environment_kwargs=environment_kwargs)
    return BrachiationEnv(env, render_mode=render_mode, render_kwargs=render_kwargs, flat_observation=flat_observation)


def make_vector_env(
    num_envs: int = 1,
    task_name: str = "swing_grasp",
    seed: int | None = None,
    nthread: int | None = None,
    **task_kwargs,
):
    """``num_envs`` episodes of the suite task ``task_name`` stepped together (the batched
    environment, ``brachiation_mj.suite.batched.make``): ``gymnasium.make_vec``'s vector entry point.
    ``seed``: env i starts from RandomState(seed + i) (``reset(seed=...)`` reseeds as well)."""
    from brachiation_mj.suite.batched import make

    return make(task_name, num_envs=num_envs, seed=seed, nthread=nthread, **task_kwargs)


def register() -> None:
    """Register the ids (idempotent); :data:`VECTOR_IDS` with the batched vector entry point."""
    for env_id, task_name in ENV_IDS.items():
        if env_id not in gymnasium.registry:
            vector = make_vector_env if env_id in VECTOR_IDS else None
            gymnasium.register(
                id=env_id,
                # gymnasium's EnvCreator protocol is a **kwargs-only callable; make_env takes the same names
                entry_point=make_env,  # type: ignore[arg-type]
                vector_entry_point=vector,
                kwargs={"task_name": task_name},
            )


register()
