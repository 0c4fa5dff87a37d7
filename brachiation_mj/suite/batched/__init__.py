"""Batched swing_grasp: B episodes stepped together in MuJoCo's C code, as a Gymnasium VectorEnv.

``make(task, num_envs=B, seed=S)`` returns a :class:`gymnasium.vector.VectorEnv` whose B
environments are the dm_control task ``task`` (``swing_grasp`` or ``swing_grasp_exact`` of
:mod:`brachiation_mj.suite.brachiation`, the specification), stepped by one
:class:`mujoco.batch.Batch` on a thread pool; the task's release, contact, grasp, reward and
termination rules (:mod:`.grasp`) run in numpy over the batch. Transitions equal the dm_control task's:

* **Seeds.** Environment ``i`` of ``make(task, num_envs=B, seed=S)`` is
  ``suite.load("brachiation", task, task_kwargs={"random": S + i, ...})``: its start noise comes
  from its own ``RandomState(S + i)``, and each of its resets (``reset()`` or an autoreset) draws
  the next start from that RandomState, as dm_control's ``env.reset()`` does. ``reset(seed=s)``
  reseeds environment ``i`` with ``s + i`` (a sequence of B seeds sets each), ``seed=None`` keeps
  drawing. ``seed=None`` in ``make`` leaves the RandomStates unseeded (not reproducible).
* **Actions** ``(B, 2)``, fractions of the 24 V supply in the order (shoulder2_motor,
  shoulder1_motor), clipped to [-1, 1]; read as float64 (a float32 array is widened exactly).
* **Observations** ``(B, 14)`` float32: the task's observation dict flattened in the order of
  :data:`OBSERVATION_LAYOUT` -- sin(theta1..3), cos(theta1..3) (6), joint velocities in rad/s
  (3), hook2_tip -> bar_target (x, z) in m (2), hook2_tip's velocity (x, z) in m/s (2), time
  remaining in s (1) -- the same float64 values as the dm_control task's, cast to float32.
* **Rewards** float64, equal to the task's; ``terminations`` where dm_control's discount is 0
  (grasp, wrong bar, other part on a bar, divergence), ``truncations`` at the step limit
  (the 1.5 s time limit, discount 1).
* **Autoreset** as Gymnasium 1.x's default, ``AutoresetMode.NEXT_STEP`` (in ``metadata``): the
  step after an environment's episode ended resets it and ignores its action, returning the
  first observation with reward 0 -- what dm_control's ``env.step`` does after a LAST step.
* ``info["status"]``: each environment's outcome so far, an index into :data:`STATUSES`.
* ``swing_grasp_rl`` (:mod:`brachiation_mj.suite.swing_rl`): each step is 5 physics steps with
  the action held, the rules run after each, the reward (its ``shaped_reward``) once at the end.

How each of the task's readings is obtained per step (the batch returns states, not
MjData objects):

* Positions, joint values and the time come from the batch's bound fields after
  ``Batch.step(stage=mjSTAGE_POS)``, which computes the position stage at the new state as
  dm_control's ``mj_step1`` after each step does (collisions included).
* hook2_tip's velocity, which the task reads with ``mj_objectVelocity(..., flg_local=0)`` after
  ``mj_step1``'s velocity stage, is computed from the position stage's ``cdof`` and
  ``subtree_com`` and the state's ``qvel`` with MuJoCo's own sums (:class:`.hand_velocity.HandVelocity`), so
  the velocity stage's passive and bias forces at the new state, which nothing reads, are not
  computed. That is used only where it equals a ``framelinvel`` sensor of the batch's model bit
  for bit (checked once a process on 2,000 random states; ``envs.hand_velocity_source``); else
  the step computes the velocity stage too (``mjSTAGE_VEL``) and the sensor is read. Sensors
  do not act on the dynamics.
* Contacts: the batch's ``ncon`` is MuJoCo's own count of listed contacts at the new state; in
  this model only robot geoms and bars can collide, so ``ncon == 0`` is an empty
  ``bar_contacts()``. For the few environments with ``ncon > 0`` (a part within the 0.5 mm
  touch gap of a bar), the contact list is recomputed by ``mj_kinematics`` and
  ``mj_collision`` in one scratch MjData at that environment's state and hand (open or closed):
  the same C functions on the same inputs, hence the same contacts.
* The hand opening and closing is each environment's ``geom_contype``/``geom_conaffinity``
  (``Batch.expand``), switched as the task's hand (``Physics.hand2.open()``/``close()``) does.
* Distances are ``sqrt(v @ v)`` through ``np.vecdot`` (:func:`.env.row_norms`) (numpy's dot kernel, as the task's
  ``v.dot(v)``) and the reward's square through ``np.float_power`` (C ``pow`` per element, as
  numpy's scalar ``x ** 2``), so the float64 values are bit-identical.
* Divergence: the batch's per-simulation warning counters; a simulation whose counters rise is
  restored to its state before the step, as the task's Physics does.
* Envs that provably cannot come within the touch gap of a bar during the next k steps (a
  motion bound, :class:`.contact_bound.ContactFreeSteps`, k up to 32, checked after each step) are stepped
  with MuJoCo's contact and constraint stages off: with no contact and the grasp equality off
  this model has no constraint, so those stages produce nothing and the step is
  bit-identical, and cheaper.
* The batch steps a copy of the model without cameras, lights, the sites nothing reads,
  collision-free geoms and the energy computation, none of which enters the dynamics or the
  observations, with MuJoCo's
  profiler off during the env's calls (:data:`.profiler.PROFILER_OFF`: the Python bindings' clock
  costs a third of a contact-free RK4 step).
* The step's bookkeeping (the actions' clipping, the saved state, the contact-free bound, the
  detection flags, the observation, the reward's exponent, the step counts) runs in C
  (:mod:`.kernel`, built with the package; no compiler at run time): the same computations as
  the numpy methods of the env, which remain the specification and run where the kernel is
  not built (``envs.backend`` is ``"c"`` or ``"numpy"``; ``make(..., use_kernel=True)``
  insists on C). The reward's distance, its ``exp``, the contact lists, the touches, the
  release of an env that touches something and a release within 1e-12 of its distance stay
  in numpy.
* Resets run the task's own ``initialize_episode`` (a :class:`SwingGrasp` per environment, holding
  its RandomState) on one scratch Physics, and copy the resulting MuJoCo state into the batch.

Modules: :mod:`.env` (the env and :func:`make`), :mod:`.grasp` (statuses and grasp rules),
:mod:`.contact_bound`, :mod:`.hand_velocity`, :mod:`.model` (the batch model),
:mod:`.profiler`, :mod:`.buffers` (the arrays the numpy step and the kernel share),
:mod:`.kernel` (the C bookkeeping, ``kernel.c``). Needs the optional extra ``gym``.
"""

from brachiation_mj.suite.batched.env import (
    OBSERVATION_LAYOUT,
    OBSERVATION_SIZE,
    TASKS,
    BrachiationVectorEnv,
    make,
)
from brachiation_mj.suite.batched.grasp import STATUSES

__all__ = ["OBSERVATION_LAYOUT", "OBSERVATION_SIZE", "STATUSES", "TASKS", "BrachiationVectorEnv", "make"]
