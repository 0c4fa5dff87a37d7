"""A curriculum on the grasp test: a loose capture radius and grasp speed tightened to the task's."""

from __future__ import annotations

from stable_baselines3.common.callbacks import BaseCallback

from brachiation_mj.rl.sb3_env import SB3VecEnv


class ToleranceCurriculum(BaseCallback):
    """Training starts with a capture radius of ``START_RADIUS_M`` and a grasp speed of
    ``START_SPEED_MPS``; whenever the training episodes of the last ``window`` reach
    ``promote`` grasps, both move one level (geometrically) towards the task's own limits
    (5 mm, 0.2 m/s), which they reach in ``levels`` levels. The evaluation always uses the
    task's limits. :attr:`history` holds (steps, level, radius m, speed m/s) of each level."""

    START_RADIUS_M = 0.02
    START_SPEED_MPS = 1.0

    def __init__(self, venv: SB3VecEnv, window: int = 256, promote: float = 0.5, levels: int = 6):
        super().__init__()
        self.venv, self.window, self.promote, self.levels = venv, window, promote, levels
        env = venv.env
        self.final = (env.capture_radius_m, env.max_grasp_speed_mps)
        self.level = 0
        self._since = 0
        self.history: list[tuple[int, int, float, float]] = []
        self._apply()

    def _apply(self) -> None:
        f = self.level / self.levels
        radius = self.START_RADIUS_M * (self.final[0] / self.START_RADIUS_M) ** f
        speed = self.START_SPEED_MPS * (self.final[1] / self.START_SPEED_MPS) ** f
        self.venv.env.capture_radius_m, self.venv.env.max_grasp_speed_mps = radius, speed
        self.history.append((self.num_timesteps, self.level, radius, speed))
        self._since = len(self.venv.episodes)

    def _on_step(self) -> bool:
        recent = self.venv.episodes[self._since :]
        if self.level < self.levels and len(recent) >= self.window:
            rate = sum(s == "grasped" for _, _, s in recent[-self.window :]) / self.window
            if rate >= self.promote:
                self.level += 1
                self._apply()
        return True

    def levels_record(self) -> list[dict[str, float | int]]:
        """:attr:`history` as the run's config.json lists it."""
        return [
            {"steps": n, "level": k, "capture_radius_m": r, "max_grasp_speed_mps": v} for n, k, r, v in self.history
        ]
