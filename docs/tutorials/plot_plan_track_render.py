# ruff: noqa: E402  (a tutorial imports each part where it is introduced)
"""
Plan, track and render a swing
==============================

The whole path of one swing: plan it with the motor-respecting collocation planner, track it in
MuJoCo with the DC-motor model, run it in the ``swing_grasp`` task, and render the stick diagram.

The build runs this page at the budget ``BRACHIATION_MJ_DOCS_BUDGET`` names: ``full`` searches
the least-effort swing time (``T="auto"``), ``small`` plans at a fixed T and runs fewer episodes.
"""

# %%
# Plan the swing
# --------------
# :func:`brachiation_mj.planning.collocation.solve` solves the rest-to-rest swing of hand 2 from
# ``bar_rear`` to ``bar_target`` inside the motor envelope of Table 3. With ``T="auto"`` it finds
# the swing time of least effort and the window of feasible swing times.
import os
import tempfile
from pathlib import Path

import matplotlib.pyplot as plt

from brachiation_mj.planning import collocation

FULL = os.environ.get("BRACHIATION_MJ_DOCS_BUDGET", "full") == "full"
result = collocation.solve("auto" if FULL else 0.646)
print(f"T = {result.T:.3f} s, feasible: {result.feasible}, effort {result.effort_n2m2s:.4f} N^2 m^2 s")
print(f"least margin inside the motor envelope: {result.envelope_margin_min_nm:.3f} N m")
if result.window_s is not None:
    print(f"feasible swing times: {result.window_s[0]:.3f} .. {result.window_s[1]:.3f} s")
swing = result.trajectory

# %%
# The torques the motors must give, against the time. Both stay well inside the 1.784 N m
# stall torque: near its least-effort time the swing is almost the robot's free pendulum motion.
fig, ax = plt.subplots(figsize=(6, 3))
ax.plot(swing.t, swing.u[:, 0], label="U2 (shoulder, link 2)")
ax.plot(swing.t, swing.u[:, 1], label="U3 (shoulder, link 3)")
ax.set_xlabel("t (s)")
ax.set_ylabel("torque (N m)")
ax.grid(alpha=0.3)
ax.legend()
fig.tight_layout()

# %%
# Track it in MuJoCo
# ------------------
# :func:`brachiation_mj.sim.verification.track` runs the plan on the model with MuJoCo's
# ``dcmotor`` actuators: the planned torque plus feedback (TVLQR by default), turned into
# armature voltages at every physics step.
from brachiation_mj.sim import verification

tracked = verification.track(swing)
print(
    f"hook 2 at T: {1000 * tracked.hook2_distance_m:.2f} mm from bar_target's axis, {tracked.hook2_speed_mps:.4f} m/s"
)

# %%
# Run it in the task
# ------------------
# In the ``swing_grasp`` task the hand must catch the bar by the grasp rule. The reference
# policy tracks the planned swing from the task's own time steps.
from brachiation_mj import suite
from brachiation_mj.suite.reference import ReferencePolicy

env = suite.load("brachiation", "swing_grasp", task_kwargs={"random": 0})
policy = ReferencePolicy(env.physics, swing)
time_step = env.reset()
while not time_step.last():
    time_step = env.step(policy(time_step))
outcome = env.task.outcome
print(f"{outcome.status} at t = {outcome.time_s:.3f} s, impact speed {outcome.impact_speed_mps:.3f} m/s")

# %%
# Render it
# ---------
# :func:`brachiation_mj.render.stick_diagram` draws the whole swing as one picture, the paper's
# Fig. 7; :func:`brachiation_mj.render.render_trajectory` writes a video (MP4, or GIF by
# extension). Both render offscreen: no display is needed.
from brachiation_mj import render

out = Path(tempfile.mkdtemp())
diagram = render.stick_diagram(swing, out / "stick.png")
video = render.render_trajectory(swing, out / "swing.gif", render.VideoOptions(width=320, height=180, slowmo=2))
print(f"wrote {video.path.name}: {video.frames} frames")

fig, ax = plt.subplots(figsize=(6, 3.5))
ax.imshow(plt.imread(diagram))
ax.set_axis_off()
fig.tight_layout()
