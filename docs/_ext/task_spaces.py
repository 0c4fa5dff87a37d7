"""Sphinx extension: each task's spaces and arguments, read from the environment itself.

At ``builder-inited`` it loads every task of ``brachiation_mj.suite`` (``suite.ALL_TASKS``) and
writes ``_generated/tasks/<task>-{actions,observations,arguments}.md``: the action spec and the
control step, the observation spec, the time limit, the factory's arguments with their
defaults and the Gymnasium id. The task pages (``guide/tasks/<task>.md``) include them. A task
with no page is a warning (so a ``-W`` build fails until it is documented); so is a page of a
task that does not exist.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from sphinx.application import Sphinx
from sphinx.util import logging

logger = logging.getLogger(__name__)
PAGES = "guide/tasks"


def _value(x) -> str:
    a = np.asarray(x)
    if a.size == 1:
        return f"{float(a.reshape(-1)[0]):g}"
    return "(" + ", ".join(f"{float(v):g}" for v in a.reshape(-1)) + ")"


def _gym_ids() -> dict[str, str]:
    try:
        from brachiation_mj.suite import gym
    except ImportError:  # the gym extra is not installed
        return {}
    return {task: env_id for env_id, task in gym.ENV_IDS.items()}


def task_markdown(domain: str, task: str, gym_ids: dict[str, str]) -> dict[str, str]:
    """The fragments of one task's page: ``actions``, ``observations``, ``arguments``."""
    from brachiation_mj import suite

    env = suite.load(domain, task, task_kwargs={"random": 0})
    try:
        action = env.action_spec()
        names = ", ".join(f"`{n}`" for n in (getattr(action, "name", "") or "action").split("\t"))
        actions = [
            "| names | shape | dtype | minimum | maximum |",
            "|---|---|---|---|---|",
            f"| {names} | {tuple(action.shape)} | {action.dtype} | {_value(action.minimum)} "
            f"| {_value(action.maximum)} |",
            "",
            f"One action every {env.control_timestep() * 1000:g} ms (physics steps of "
            f"{env.physics.timestep() * 1000:g} ms).",
        ]
        observations = ["| key | shape | dm_control dtype |", "|---|---|---|"]
        for key, spec in env.observation_spec().items():
            observations.append(f"| `{key}` | {tuple(spec.shape)} | {spec.dtype} |")
        factory = suite.SUITE[task]
        arguments = ["| argument | default |", "|---|---|"]
        for name, value in suite.task_defaults(factory).items():
            if isinstance(value, float):
                default = f"`{value:.6g}`"
            else:
                default = f"`{value!r}`"
            arguments.append(f"| `{name}` | {default} |")
        env_id = gym_ids.get(task)
        arguments += [
            "",
            f"Time limit by default: {float(env.task.time_limit):g} s. "
            + (f"Gymnasium id: `{env_id}`." if env_id else "No Gymnasium id."),
        ]
        return {
            "actions": "\n".join(actions) + "\n",
            "observations": "\n".join(observations) + "\n",
            "arguments": "\n".join(arguments) + "\n",
        }
    finally:
        env.close()


def generate(app: Sphinx) -> None:
    from brachiation_mj import suite

    src = Path(app.srcdir)
    out = src / "_generated" / "tasks"
    out.mkdir(parents=True, exist_ok=True)
    gym_ids = _gym_ids()
    tasks = [task for _domain, task in suite.ALL_TASKS]
    for domain, task in suite.ALL_TASKS:
        for part, text in task_markdown(domain, task, gym_ids).items():
            path = out / f"{task}-{part}.md"
            if not path.is_file() or path.read_text() != text:
                path.write_text(text)
        if not (src / PAGES / f"{task}.md").is_file():
            logger.warning("the task %r has no page %s/%s.md", task, PAGES, task)
    for page in (src / PAGES).glob("*.md"):
        if page.stem not in tasks and page.stem != "index":
            logger.warning(
                "%s/%s documents a task that does not exist (suite.ALL_TASKS: %s)", PAGES, page.name, ", ".join(tasks)
            )


def setup(app: Sphinx) -> dict:
    app.connect("builder-inited", generate)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
