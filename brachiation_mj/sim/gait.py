"""The gait: brachiating a whole ladder hand over hand with the planned swings, both arms.

:func:`run_gait` runs one traversal, its options a :class:`GaitConfig`. The bar count goes
one way through the modules it uses:

1. the ladder of that many bars (:func:`~brachiation_mj.mjcf.ladder_model.ladder_geometry`, or
   :func:`~brachiation_mj.mjcf.ladder_model.irregular_ladder` drawn from the seed) and its
   compiled model (:func:`~brachiation_mj.mjcf.ladder_model.ladder_model_copy`), a scenario's
   model factors applied to it (:func:`~brachiation_mj.sim.scenario.apply`);
2. the ladder's rules on that model (:class:`~brachiation_mj.sim.traversal.Traversal`): hang on
   both hands (hand 1 on bar 1, hand 2 just letting go of bar 0, as the swing task starts,
   :func:`~brachiation_mj.sim.traversal.start_state`); swing the free hand to the bar after
   next; catch it; hold both for the dwell (0.1 s); let go with the rear hand; and so on to the
   last bar;
3. each swing's plan (:func:`~brachiation_mj.sim.swing_plans.plan_ladder_swing`) and its
   tracker (:func:`~brachiation_mj.sim.swing_tracker.tracker_for`), whose voltages drive the
   motors at every physics step (in a dwell the closed chain's hold, or the turn of the body
   into a tilted swing's start);
4. the result (:class:`~brachiation_mj.sim.gait_result.GaitResult`).

:func:`evaluate_gait` runs seeded episodes one after the other
(:mod:`brachiation_mj.studies.traversals` spreads them over workers).
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable
from dataclasses import dataclass

import mujoco
import numpy as np

from brachiation_mj.checks import Progress, check_choice, check_nonnegative, check_positive, check_seed, report
from brachiation_mj.control.choice import DEFAULT_CONTROLLER
from brachiation_mj.control.hold import BodyTurn
from brachiation_mj.errors import ParameterError
from brachiation_mj.mjcf import free
from brachiation_mj.mjcf.conventions import ACTUATORS, to_paper
from brachiation_mj.mjcf.hands import CAPTURE_RADIUS, MAX_GRASP_SPEED
from brachiation_mj.mjcf.ladder import Ladder
from brachiation_mj.mjcf.ladder_model import LADDER_BARS, irregular_ladder, ladder_geometry, ladder_model_copy
from brachiation_mj.robot.params import PAPER_MOTOR, PAPER_ROBOT, MotorParams, RobotParams
from brachiation_mj.sim import scenario as sc
from brachiation_mj.sim import swing_tracker
from brachiation_mj.sim import traversal as tv
from brachiation_mj.sim.gait_result import GaitEvaluation, GaitResult
from brachiation_mj.sim.sensing import VELOCITY_FILTER_TAU, DelayLine, Encoder
from brachiation_mj.sim.swing_plans import NoFeasibleSwing, SwingPlan, plan_ladder_swing
from brachiation_mj.sim.swing_tracker import CONTROLLERS, SwingTracker
from brachiation_mj.sysid.plant import Plant

#: Called after every physics step: (model, data, traversal). For videos and viewers.
FrameCallback = Callable[[mujoco.MjModel, mujoco.MjData, tv.Traversal], None]


@dataclass(frozen=True)
class GaitConfig:
    """The options of a traversal by :func:`run_gait` (checked when made; ParameterError names
    a bad one).

    ``bars`` regular bars, or with ``irregular`` a ladder drawn from the run's seed as the
    ladder_irregular task draws it, or ``ladder`` (a :class:`~brachiation_mj.mjcf.ladder.Ladder`
    of >= 3 bars with pivot 1 and the default bar names; ``bars`` is then unused).
    ``controller``: ``"pd"`` or ``"tvlqr"``. ``dwell_s`` (s): both hands hold this long after a
    catch. ``swing_time_limit_s`` (s): the run stops at (bars - 2) times this of simulated time.
    ``angle_noise`` (rad) / ``velocity_noise`` (rad/s): the start noise, uniform +- each.
    ``capture_radius`` (m) / ``max_grasp_speed`` (m/s): the grasp rule's. ``robot`` / ``motor``:
    the robot planned for and controlled, and simulated unless ``plant`` (a
    :class:`~brachiation_mj.sysid.plant.Plant`: its robot, two motors and sensing delay) is
    given: the robot simulated (a plan made for one robot run on another).

    ``scenario`` (a :class:`~brachiation_mj.sim.scenario.Scenario`): the real robot differs
    from the one planned for. Its start level replaces ``angle_noise``/``velocity_noise``; its
    model factors, ``scenario.draw(seed)`` (a stream of its own: the ladder and the start are
    drawn as without it), are applied to the run's model before the hands are made (the hook
    friction is each hand's at its grasp) and restored exactly at the end; the controller gets
    encoder readings of the hinges (its ``encoder`` counts per revolution) with velocities
    estimated in the plan's view (:meth:`~brachiation_mj.sim.swing_tracker.SwingTracker.sensed_voltage`;
    the estimate restarts at each swing: the plan it is relative to changes), and its voltages
    reach the motors ``delay`` s later (:class:`~brachiation_mj.sim.sensing.DelayLine`, at every
    physics step). Plans, gains and the current drive are the nominal robot's.
    """

    bars: int = LADDER_BARS
    ladder: Ladder | None = None
    irregular: bool = False
    controller: str = DEFAULT_CONTROLLER
    dwell_s: float = tv.DWELL_TIME
    swing_time_limit_s: float = tv.SWING_TIME_LIMIT
    angle_noise: float = sc.ANGLE_NOISE
    velocity_noise: float = sc.VELOCITY_NOISE
    capture_radius: float = CAPTURE_RADIUS
    max_grasp_speed: float = MAX_GRASP_SPEED
    robot: RobotParams = PAPER_ROBOT
    motor: MotorParams = PAPER_MOTOR
    scenario: sc.Scenario | None = None
    plant: Plant | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.irregular, bool):
            raise ParameterError(f"irregular must be a bool, got {self.irregular!r}")
        ladder = self.ladder
        if ladder is None:
            ladder_geometry(self.bars)  # ParameterError naming a bad bar count
        elif not isinstance(ladder, Ladder) or ladder.pivot != 1 or ladder.n_bars < 3:
            raise ParameterError(f"ladder must be a Ladder of >= 3 bars with pivot 1, got {ladder!r}")
        object.__setattr__(self, "controller", check_choice("controller", self.controller, CONTROLLERS))
        for name, check in (
            ("dwell_s", check_nonnegative),
            ("swing_time_limit_s", check_positive),
            ("angle_noise", check_nonnegative),
            ("velocity_noise", check_nonnegative),
            ("capture_radius", check_positive),
            ("max_grasp_speed", check_positive),
        ):
            object.__setattr__(self, name, check(name, getattr(self, name)))
        if self.plant is not None and not isinstance(self.plant, Plant):
            raise ParameterError(f"plant must be a Plant or None, got {self.plant!r}")
        if self.scenario is not None and not isinstance(self.scenario, sc.Scenario):
            raise ParameterError(f"scenario must be a Scenario or None, got {self.scenario!r}")
        if ladder is not None and ladder.names is not None:
            raise ParameterError("the gait's ladder must use the default bar names (bar_00 ...)")

    @property
    def simulated_robot(self) -> RobotParams:
        """The robot simulated: ``plant``'s, else ``robot``."""
        return self.robot if self.plant is None else self.plant.robot

    @property
    def start_noise(self) -> tuple[float, float]:
        """(angle rad, velocity rad/s) of the start noise: the scenario's start level, if any."""
        if self.scenario is not None:
            return self.scenario.angle_noise_rad, self.scenario.velocity_noise_radps
        return self.angle_noise, self.velocity_noise


_FIELDS = frozenset(f.name for f in dataclasses.fields(GaitConfig))


def make_config(config: GaitConfig | None = None, **options) -> GaitConfig:
    """``config`` (default :class:`GaitConfig`'s defaults) with ``options`` (its field names)
    replaced. TypeError names an option that is not a field."""
    if config is not None and not isinstance(config, GaitConfig):
        raise ParameterError(f"config must be a GaitConfig or None, got {config!r}")
    for name in options:
        if name not in _FIELDS:
            raise TypeError(f"unexpected gait option {name!r}; the options: {', '.join(sorted(_FIELDS))}")
    base = GaitConfig() if config is None else config
    return dataclasses.replace(base, **options) if options else base


def run_gait(
    bars: int | None = None,
    *,
    seed: int = 0,
    config: GaitConfig | None = None,
    progress: Progress | None = None,
    frame_callback: FrameCallback | None = None,
    **options,
) -> GaitResult:
    """Brachiate a ladder (``bars`` bars, else ``config``'s; ``options`` are :class:`GaitConfig`
    fields replacing ``config``'s, e.g. ``run_gait(4, seed=2, controller="pd")``) from the
    seeded start (``seed``: the swing task's start noise, drawn after the ladder) to the last
    bar; see the module docstring. Stops at the first failure, at (bars - 2) *
    ``swing_time_limit_s`` of simulated time, or before a gap the planner has no feasible swing
    for (status ``no_feasible_swing``, the message names the gap, the swings so far kept).
    ``progress(done, total, what)`` before the first swing is planned (done 0) and after each
    swing; ``frame_callback(model, data, traversal)`` after every physics step."""
    wall0, cpu0 = time.perf_counter(), time.process_time()
    seed = check_seed("seed", seed)
    if bars is not None:
        options["bars"] = bars
    config = make_config(config, **options)
    rng = np.random.RandomState(seed)
    ladder = config.ladder
    if ladder is None:
        ladder = ladder_geometry(config.bars)
        if config.irregular:
            ladder = irregular_ladder(rng, ladder.n_bars, robot=config.robot)
    model = (
        ladder_model_copy(ladder, config.robot, config.motor)
        if config.plant is None
        else config.plant.ladder_model(ladder)
    )
    draw, saved = None, None
    if config.scenario is not None:
        draw = config.scenario.draw(seed)
        saved = sc.apply(model, draw)
    try:
        return _run(_Episode(config, ladder, model, seed, rng, draw, progress, frame_callback, (wall0, cpu0)))
    finally:
        if saved is not None:
            sc.restore(model, saved)


@dataclass(frozen=True)
class _Episode:
    """What one run of :func:`_run` works on: the checked options, the ladder and its model
    (scenario applied), the seed and its RandomState (the start noise is drawn from it), the
    scenario's draw, the callbacks and the clocks at the call (wall, CPU; s)."""

    config: GaitConfig
    ladder: Ladder
    model: mujoco.MjModel
    seed: int
    rng: np.random.RandomState
    draw: sc.Draw | None
    progress: Progress | None
    frame_callback: FrameCallback | None
    clocks: tuple[float, float]


def _run(ep: _Episode) -> GaitResult:
    cfg, model, frame_callback, progress = ep.config, ep.model, ep.frame_callback, ep.progress
    controller, motor, robot, scenario = cfg.controller, cfg.motor, cfg.robot, cfg.scenario
    n = ep.ladder.n_bars
    data = mujoco.MjData(model)
    body = cfg.simulated_robot
    trav = tv.Traversal(model, data, n, cfg.dwell_s, cfg.capture_radius, cfg.max_grasp_speed, body)
    tv.start_state(model, data, tv.start_posture(ep.ladder, body), ep.rng, *cfg.start_noise)
    trav.start()
    hinges = list(free.HINGE_DOFS)
    act = [model.actuator(a).id for a in ACTUATORS]
    time_limit = (n - 2) * cfg.swing_time_limit_s
    plans: list[SwingPlan] = []
    total = n - 2

    def result() -> GaitResult:
        return _result(ep, trav, plans, data)

    def plan_for(hand: int, to_bar: int) -> SwingPlan:
        return plan_ladder_swing(hand, trav.bars_xz, to_bar, robot, motor)

    report(progress, 0, total, "planning the first swing")  # seconds a gap with a cold plan cache
    try:
        plan = plan_for(tv.START_SWING.index, 2)
    except NoFeasibleSwing as exc:
        trav.stop(tv.NO_FEASIBLE_SWING, f"before gap 1 -> 2 (swing 0): {exc}")
        return result()
    plans.append(plan)
    tracker_for = swing_tracker.tracker_for
    tracker = tracker_for(plan, controller, motor)
    next_tracker: SwingTracker | None = None
    swing_t0 = 0.0
    dt = model.opt.timestep
    qpos, qvel, ctrl = data.qpos, data.qvel, data.ctrl
    i1, i2, i3 = (int(i) for i in to_paper(np.array(hinges)))  # theta1, theta2, theta3
    a2, a3 = act
    counts = scenario.encoder if scenario is not None else 0
    delay = (scenario.delay if scenario is not None else 0.0) + (cfg.plant.delay if cfg.plant is not None else 0.0)
    delay_line = DelayLine(delay, dt) if delay else None

    def new_encoder() -> Encoder | None:
        return Encoder(counts, dt, VELOCITY_FILTER_TAU, planned=tracker.controller.planned) if counts else None

    encoder = new_encoder()
    turn: BodyTurn | None = None  # the dwell's turn of the body into a tilted swing's start
    turn_t0 = 0.0
    step, step1, after_step = mujoco.mj_step, mujoco.mj_step1, trav.after_step
    while trav.phase != tv.DONE:
        if trav.phase == tv.DWELL:  # both hands hold: the closed chain's hold, not the plan
            if encoder is not None:
                vq, vqd = encoder.estimate(
                    data.time - swing_t0, tracker.view_angles(encoder.read((qpos[i1], qpos[i2], qpos[i3])))
                )
            else:
                vq, vqd = tracker.view_state((qpos[i1], qpos[i2], qpos[i3]), (qvel[i1], qvel[i2], qvel[i3]))
            volts: tuple[float, float] | np.ndarray = (
                tracker.hold_voltage(vq, vqd)
                if turn is None
                else tracker.turn_voltage(turn, data.time - turn_t0, vq, vqd)
            )
        elif encoder is not None:
            volts = tracker.sensed_voltage(data.time - swing_t0, encoder.read((qpos[i1], qpos[i2], qpos[i3])), encoder)
        else:
            qp, qv = qpos.tolist(), qvel.tolist()
            volts = tracker.fast_voltage(data.time - swing_t0, (qp[i1], qp[i2], qp[i3]), (qv[i1], qv[i2], qv[i3]))
        if delay_line is not None:
            volts = delay_line(volts)
        ctrl[a2], ctrl[a3] = volts
        step(model, data)
        # positions, velocities and contacts at the new state, as dm_control's Physics.step
        # leaves them (mj_step1): the rules see what the ladder task sees
        step1(model, data)
        events = after_step()
        if frame_callback is not None:
            frame_callback(model, data, trav)
        if "grasp" in events:
            report(progress, trav.bars_reached, total, f"swing {trav.bars_reached} of {total}")
            nxt = trav.next_swing()
            if nxt is not None and trav.phase != tv.DONE:
                try:
                    plans.append(plan_for(nxt[0], nxt[2]))
                except NoFeasibleSwing as exc:
                    trav.stop(tv.NO_FEASIBLE_SWING, f"before gap {nxt[2] - 1} -> {nxt[2]} (swing {len(plans)}): {exc}")
                    break
                next_tracker = tracker_for(plans[-1], controller, motor)
                if plans[-1].tilt_start_rad != 0.0:  # turn the body into its start in a longer dwell
                    q_now = (qpos[i1], qpos[i2], qpos[i3])
                    q = (
                        tracker.view_angles(encoder.read(q_now))
                        if encoder is not None
                        else tracker.view_state(q_now, (0.0, 0.0, 0.0))[0]
                    )
                    turn, turn_t0 = next_tracker.turn_from(float(q[0] + q[2])), data.time
                    trav.extend_dwell(turn.duration)
        if "swing" in events:
            assert next_tracker is not None  # planned when the dwell before this swing began
            tracker, next_tracker, turn = next_tracker, None, None
            swing_t0 = data.time
            encoder = new_encoder()
        if trav.phase != tv.DONE and data.time >= time_limit - 0.5 * dt:
            trav.stop(tv.TIME_LIMIT, f"bar {n - 1} not reached within {time_limit:g} s")
    return result()


def _result(ep: _Episode, trav: tv.Traversal, plans: list[SwingPlan], data: mujoco.MjData) -> GaitResult:
    out = trav.outcome()
    started = len(out.swings)
    robot, (wall0, cpu0) = ep.config.simulated_robot, ep.clocks
    return GaitResult(
        bars=ep.ladder.n_bars,
        outcome=out,
        plans=tuple(plans[:started]),
        controller=ep.config.controller,
        seed=ep.seed,
        wall_time_s=time.perf_counter() - wall0,
        sim_time_s=float(data.time),
        cpu_time_s=time.process_time() - cpu0,
        robot_mass_kg=robot.m0 + robot.m1 + robot.m2 + robot.m3,
        g=robot.g,
        scenario=ep.config.scenario,
        draw=ep.draw,
    )


def evaluate_gait(episodes: int = 100, seed: int = 0, progress: Progress | None = None, **kwargs) -> GaitEvaluation:
    """:func:`run_gait` at seeds ``seed`` .. ``seed + episodes - 1`` (``kwargs`` as there);
    the first episode's traversal is the report's (``to_dict``)."""
    from brachiation_mj.checks import check_int

    episodes = check_int("episodes", episodes, low=1)
    seed = check_seed("seed", seed)
    results = []
    for k in range(episodes):
        results.append(run_gait(seed=seed + k, **kwargs))
        report(progress, k + 1, episodes, f"episode {k + 1} of {episodes}")
    return GaitEvaluation(tuple(results), seed)


__all__ = ["FrameCallback", "GaitConfig", "evaluate_gait", "make_config", "run_gait"]
