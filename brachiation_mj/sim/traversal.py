"""The ladder's rules, hand over hand: which hand swings, when it lets go, catches and fails.

One statement of the traversal that the gait (:mod:`brachiation_mj.sim.gait`) and the dm_control
ladder tasks (:mod:`brachiation_mj.suite.ladder_task`) both apply, step by step, on the ladder
model (:func:`brachiation_mj.mjcf.ladder_model.ladder_model`):

- **Start** (as the swing task): hand 1 holds bar 1 (the pivot, the world origin), hand 2 has
  just let go of bar 0: it is open until it has *released* the bar (the hand rule of
  :mod:`brachiation_mj.mjcf.hands`), then closes; the body hangs (:func:`start_posture`), each
  angle and rate perturbed by the seeded start noise (:func:`start_state`). Swing 0 (hand 2,
  bar 0 -> bar 2) starts at t = 0.
- **Swing** k: the hand that does not hold bar k + 1 goes from bar k to bar k + 2 (hand 2 on
  even k, hand 1 on odd k). It *catches* bar k + 2 when its finger touches it (MuJoCo's contact
  list, gap :data:`~brachiation_mj.mjcf.hands.TOUCH_TOLERANCE`) with its tip within the capture
  radius of the bar's axis, slower than the grasp speed: the (hand, bar) connect equality holds
  it and its hook friction switches on (:meth:`brachiation_mj.sim.hands.Hand.grasp`). A holding
  hand is opened (its finger and forearm end make no contact): the equality carries it.
- **Dwell**: both hands hold for ``dwell_s`` (0.1 s by default; the gait makes one longer with
  :meth:`Traversal.extend_dwell` to turn the body into a tilted swing's start); then the rear hand lets go
  (equality and hook friction off; it stays open until released) and swing k + 1 starts.
- **Ends**: the last bar held (``reached_end``); a ``fall`` (no hand holding and the shoulder
  :data:`FALL_DROP` below the lowest bar); the swinging finger on a bar other than its target
  (``wrong_bar``); any other robot part on a bar (``other_part_on_bar``); a diverging step
  (``diverged``); the caller's time limit (``time_limit``) or a swing it cannot plan
  (``no_feasible_swing``).

Bars are numbered 0 .. n-1 rear to front; positions in m, times in s, speeds in m/s.

It is over 500 lines because it is one concept, the ladder's rules: the start, the swings,
catches, dwells and releases, and the ends read after every step share the traversal's state
(:class:`Traversal`), and apart a rule and the state it reads would change across modules.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import mujoco
import numpy as np

from brachiation_mj.checks import check_nonnegative, check_positive
from brachiation_mj.errors import ParameterError, StateError
from brachiation_mj.mjcf import free
from brachiation_mj.mjcf.conventions import COLLISION_GEOMS, to_mujoco
from brachiation_mj.mjcf.hands import CAPTURE_RADIUS, HANDS, MAX_GRASP_SPEED
from brachiation_mj.mjcf.ladder import Ladder, bar_positions
from brachiation_mj.mjcf.ladder_model import REGULAR_TOL, bar_name
from brachiation_mj.robot.params import INITIAL_POSTURE, PAPER_ROBOT, RobotParams, bar_spacing
from brachiation_mj.robot.postures import hanging_posture
from brachiation_mj.sim.energy import EnergyMeter
from brachiation_mj.sim.hands import Hand

#: Both hands hold this long (s) after each catch before the rear hand lets go.
DWELL_TIME: float = 0.1
#: Time allowed per swing (s); an episode of n bars has (n - 2) times this.
SWING_TIME_LIMIT: float = 1.2
#: A fall: no hand holds and the shoulder is this far (m) below the lowest bar.
FALL_DROP: float = 0.5
#: The hand holding bar 1 (the pivot) and the one leaving bar 0 at the start.
START_HOLD, START_SWING = HANDS[0], HANDS[1]
#: Penetration (m) of the exact initial posture from rounding in the MJCF (about 1e-7 m).
PENETRATION_TOLERANCE: float = 1e-6

#: Statuses.
RUNNING = "running"
REACHED_END = "reached_end"
FELL = "fall"
WRONG_BAR = "wrong_bar"
OTHER_PART = "other_part_on_bar"
DIVERGED = "diverged"
TIME_LIMIT = "time_limit"
NO_FEASIBLE_SWING = "no_feasible_swing"
STATUSES: tuple[str, ...] = (RUNNING, REACHED_END, FELL, WRONG_BAR, OTHER_PART, DIVERGED, TIME_LIMIT, NO_FEASIBLE_SWING)

#: Phases.
SWING, DWELL, DONE = "swing", "dwell", "done"
PHASES: tuple[str, ...] = (SWING, DWELL, DONE)


def start_posture(ladder: Ladder, robot: RobotParams = PAPER_ROBOT) -> np.ndarray:
    """Hand 1 on bar 1, hand 2 on bar 0, the body hanging: the paper's initial posture on the
    regular ladder, :func:`~brachiation_mj.robot.postures.hanging_posture` on others (paper
    order, rad)."""
    pos = bar_positions(ladder, robot)
    rear = pos[0] - pos[1]
    if abs(rear[0] + bar_spacing(robot)) < REGULAR_TOL and rear[1] == 0.0:
        return np.array(INITIAL_POSTURE)
    return hanging_posture(float(rear[0]), float(rear[1]), robot)


def start_state(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    posture,
    random: np.random.RandomState,
    angle_noise: float,
    velocity_noise: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Set the hanging start: hand 1's tip on bar 1's axis (slides 0), the hinges at
    ``posture`` (paper order, rad) with each angle and velocity perturbed uniformly by
    +-``angle_noise`` (rad) and +-``velocity_noise`` (rad/s), drawn from ``random`` exactly as the
    swing task draws them (draws putting a geom more than 1 um into a bar are drawn again).
    Returns the paper-order (q, qd)."""
    hinges = list(free.HINGE_DOFS)
    q0 = np.asarray(posture, dtype=float)
    bar_geoms = {
        g
        for g in (mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, bar_name(i)) for i in range(model.nbody))
        if g >= 0
    }
    for _ in range(1000):
        q = q0 + random.uniform(-1.0, 1.0, 3) * angle_noise
        qd = random.uniform(-1.0, 1.0, 3) * velocity_noise
        data.qpos[:] = 0.0
        data.qvel[:] = 0.0
        data.qpos[hinges] = to_mujoco(q)
        data.qvel[hinges] = to_mujoco(qd)
        mujoco.mj_kinematics(model, data)
        mujoco.mj_collision(model, data)
        deep = [
            c
            for c in data.contact[: data.ncon]
            if (int(c.geom1) in bar_geoms or int(c.geom2) in bar_geoms) and c.dist < -PENETRATION_TOLERANCE
        ]
        if not deep:
            return q, qd
    raise ParameterError(
        f"no start state without bar penetration in 1000 draws with angle_noise="
        f"{angle_noise!r} rad; use a smaller perturbation"
    )


@dataclass(frozen=True)
class SwingRecord:
    """One swing of the traversal (times in s from the episode's start, energies in J)."""

    index: int
    hand: int  # 1 or 2
    from_bar: int
    to_bar: int
    spacing_m: float  # the gap from the holding bar to the target
    height_m: float  # the target's height above the holding bar
    start_time_s: float  # the hand let go
    release_time_s: float | None = None  # it had released the bar and closed again
    grasp_time_s: float | None = None  # from the start to the catch
    impact_speed_mps: float | None = None  # the tip's speed at the catch
    tip_distance_m: float | None = None  # the tip to the target's axis at the catch
    rejected_touches: int = 0  # finger on the target outside the capture radius or too fast
    energy_j: float | None = None  # electrical energy drawn by both motors, start to catch
    positive_work_j: float | None = None  # positive mechanical work of both motors, start to catch
    status: str = RUNNING  # running, grasped, or the episode's failure

    def to_dict(self) -> dict:
        """The record as a dict of field name to value."""
        return dict(self.__dict__)


@dataclass(frozen=True)
class TraversalOutcome:
    """How a traversal ended (``status`` one of :data:`STATUSES`)."""

    status: str = RUNNING
    time_s: float | None = None
    bars_reached: int = 0  # swings completed (new bars grasped)
    swings: tuple[SwingRecord, ...] = ()
    message: str = ""
    part: str | None = None
    bar: int | None = None
    electrical_energy_j: float = 0.0  # whole traversal, dwells included
    positive_work_j: float = 0.0
    distance_m: float = 0.0  # x of the front bar held minus x of bar 1

    @property
    def done(self) -> bool:
        """Whether the traversal has ended (its status is no longer running)."""
        return self.status != RUNNING

    @property
    def reached_end(self) -> bool:
        """Whether the traversal reached the ladder's last bar."""
        return self.status == REACHED_END


@dataclass
class _Swing:
    record: SwingRecord
    hand: Hand
    other: Hand
    released: bool = False
    rejected: int = 0
    energy0: float = 0.0
    work0: float = 0.0


class Traversal:
    """The ladder's rules (module docstring) on ``model`` / ``data`` of
    :func:`~brachiation_mj.mjcf.ladder_model.ladder_model`.

    Call :meth:`start` after setting the start state, then :meth:`after_step` after every
    ``mj_step``. ``events`` after each call: ``"grasp"`` (a swing ended on its bar),
    ``"swing"`` (the rear hand let go: a new swing started) or nothing.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        data: mujoco.MjData,
        n_bars: int,
        dwell_s: float = DWELL_TIME,
        capture_radius: float = CAPTURE_RADIUS,
        max_grasp_speed: float = MAX_GRASP_SPEED,
        robot: RobotParams = PAPER_ROBOT,
    ):
        self._m, self._d = model, data
        self.n_bars = int(n_bars)
        self.dwell_s = check_nonnegative("dwell_s", dwell_s)
        self.capture_radius = check_positive("capture_radius", capture_radius)
        self.max_grasp_speed = check_positive("max_grasp_speed", max_grasp_speed)
        self.robot = robot
        self.hands = {h.index: Hand(h, model, data) for h in HANDS}
        self._bar_geom = np.array([model.geom(bar_name(i)).id for i in range(self.n_bars)])
        self._bar_of_geom = {int(g): i for i, g in enumerate(self._bar_geom)}
        self._geom_names = {model.geom(n).id: n for n in COLLISION_GEOMS}
        self._finger = {h.index: frozenset(model.geom(g).id for g in h.finger_geoms) for h in HANDS}
        self._torso = model.body("torso").id
        self._vel = np.zeros(6)
        self.meter = EnergyMeter(model)
        self.bars_xz = np.zeros((self.n_bars, 2))
        self.reset_state()

    # -- state ---------------------------------------------------------------------------
    def reset_state(self) -> None:
        """Forget the traversal so far: no swing, no record, no bar held, status running (before
        :meth:`start`)."""
        self.phase = DONE
        self.status = RUNNING
        self.message = ""
        self.events: tuple[str, ...] = ()
        self.records: list[SwingRecord] = []
        self.held: dict[int, int | None] = {1: None, 2: None}
        self.swing: _Swing | None = None
        self.dwell_end_s = math.inf
        self.part: str | None = None
        self.fail_bar: int | None = None
        self.end_time_s: float | None = None
        self.meter.reset()

    def start(self) -> None:
        """Hand 1 holds bar 1, hand 2 has just let go of bar 0 (open): swing 0 starts now.
        Reads the bars' positions from the model (call after moving them)."""
        m, d = self._m, self._d
        self.reset_state()
        for i in range(self.n_bars):
            self.bars_xz[i] = m.body_pos[m.body(bar_name(i)).id, ::2]
        for hand in self.hands.values():
            hand.release()
            hand.close()
        self._hold(START_HOLD.index, 1)
        mujoco.mj_forward(m, d)
        self.phase = SWING
        self.swing = self._new_swing(START_SWING.index, 0, d.time)

    def _hold(self, hand: int, bar: int) -> None:
        h = self.hands[hand]
        h.grasp(bar_name(bar))
        h.open()  # the equality carries a holding hand
        self.held[hand] = bar

    def _new_swing(self, hand: int, from_bar: int, t: float) -> _Swing:
        to_bar = from_bar + 2
        hold = self.bars_xz[from_bar + 1]
        target = self.bars_xz[to_bar]
        rec = SwingRecord(
            index=len(self.records),
            hand=hand,
            from_bar=from_bar,
            to_bar=to_bar,
            spacing_m=float(target[0] - hold[0]),
            height_m=float(target[1] - hold[1]),
            start_time_s=float(t),
        )
        self.records.append(rec)
        h = self.hands[hand]
        h.release()
        h.open()  # letting go: open until released
        self.held[hand] = None
        tot = self.meter.totals
        return _Swing(rec, h, self.hands[3 - hand], energy0=tot.electrical_energy_j, work0=tot.positive_work_j)

    @property
    def swinging_hand(self) -> int:
        """The hand swinging now, or (in a dwell) the one that swings next."""
        if self.swing is None:
            return START_SWING.index
        if self.phase == DWELL:
            return 3 - self.swing.record.hand
        return self.swing.record.hand

    @property
    def next_bar(self) -> int:
        """The bar the swinging (or next swinging) hand is to catch."""
        if self.swing is None:
            return 2
        if self.phase == DWELL:
            return min(self.swing.record.to_bar + 1, self.n_bars - 1)
        return self.swing.record.to_bar

    def next_swing(self) -> tuple[int, int, int] | None:
        """(hand, from_bar, to_bar) of the swing after the current one, or None at the end."""
        if self.swing is None:
            return None
        rec = self.swing.record
        if rec.to_bar + 1 >= self.n_bars:
            return None
        return 3 - rec.hand, rec.from_bar + 1, rec.to_bar + 1

    def gap(self, to_bar: int) -> tuple[float, float]:
        """(spacing, height) in m of the gap from bar to_bar - 1 to bar to_bar."""
        a, b = self.bars_xz[to_bar - 1], self.bars_xz[to_bar]
        return float(b[0] - a[0]), float(b[1] - a[1])

    def tip_velocity(self, hand: int) -> np.ndarray:
        """The hand's tip (x, z) velocity in m/s."""
        mujoco.mj_objectVelocity(self._m, self._d, mujoco.mjtObj.mjOBJ_SITE, self.hands[hand].tip_site_id, self._vel, 0)
        return self._vel[3::2].copy()

    def shoulder(self) -> np.ndarray:
        """The shoulder's (x, z) in m."""
        return self._d.xpos[self._torso, ::2].copy()

    # -- the rules, after each step ------------------------------------------------------
    def after_step(self, divergence: str | None = None) -> tuple[str, ...]:
        """Apply the rules after one ``mj_step`` (``divergence``: the caller's message when the
        step diverged). Returns (and stores in :attr:`events`) what happened."""
        self.events = ()
        if self.phase == DONE:
            return self.events
        d = self._d
        self.meter.update(d, self._m.opt.timestep)
        t = d.time
        if divergence is not None or not math.isfinite(d.qpos[0] + d.qpos[1] + d.qvel[0]):
            self._end(DIVERGED, divergence or f"non-finite state at t={t:.3f} s")
            return self.events
        sw = self.swing
        if self.phase == SWING:
            assert sw is not None  # a swing phase has its swing
            if not sw.released and sw.hand.released_from(bar_name(sw.record.from_bar)):
                sw.released = True
                sw.record = replace(sw.record, release_time_s=float(t))
                sw.hand.close()  # ready to catch the next bar
            grasp = self._contacts(t, sw)
            if self.phase == DONE:
                return self.events
            if grasp:
                self._try_grasp(t, sw)
        elif self.phase == DWELL:
            self._contacts(t, None)
            if self.phase == DONE:
                return self.events
            if t >= self.dwell_end_s - 0.5 * self._m.opt.timestep:
                nxt = self.next_swing()
                assert nxt is not None  # a dwell ends into a swing (the last grasp ends the run)
                self.swing = self._new_swing(nxt[0], nxt[1], t)
                self.phase = SWING
                mujoco.mj_forward(self._m, d)
                self.events = ("swing",)
        if self.phase != DONE and self.held[1] is None and self.held[2] is None:
            if self.shoulder()[1] < float(self.bars_xz[:, 1].min()) - FALL_DROP:
                self._end(FELL, f"no hand holds and the shoulder fell {FALL_DROP} m below the bars at t={t:.3f} s")
        return self.events

    def _contacts(self, t: float, sw: _Swing | None) -> bool:
        """Robot-bar contacts: failures end the traversal; True when the swinging finger
        touches its target."""
        d = self._d
        if d.ncon == 0:
            return False
        finger = self._finger[sw.record.hand] if sw is not None else frozenset()
        target = sw.record.to_bar if sw is not None else -1
        touch = False
        names, bars = self._geom_names, self._bar_of_geom
        for g1, g2 in d.contact.geom.tolist():
            if g1 in bars:
                g1, g2 = g2, g1
            if g2 not in bars or g1 not in names:
                continue
            bar = bars[g2]
            if g1 not in finger:
                self._end(OTHER_PART, f"{names[g1]} touched {bar_name(bar)} at t={t:.3f} s", part=names[g1], bar=bar)
                return False
            if bar != target:
                self._end(
                    WRONG_BAR,
                    f"{names[g1]} touched {bar_name(bar)} (not {bar_name(target)}) at t={t:.3f} s",
                    part=names[g1],
                    bar=bar,
                )
                return False
            touch = True
        return touch

    def _try_grasp(self, t: float, sw: _Swing) -> None:
        rec = sw.record
        distance = sw.hand.distance_to(bar_name(rec.to_bar))
        v = self.tip_velocity(rec.hand)
        speed = math.hypot(v[0], v[1])
        if distance > self.capture_radius or speed > self.max_grasp_speed:
            sw.rejected += 1
            return
        tot = self.meter.totals
        sw.record = replace(
            rec,
            grasp_time_s=float(t - rec.start_time_s),
            impact_speed_mps=speed,
            tip_distance_m=distance,
            rejected_touches=sw.rejected,
            energy_j=tot.electrical_energy_j - sw.energy0,
            positive_work_j=tot.positive_work_j - sw.work0,
            status="grasped",
        )
        self.records[rec.index] = sw.record
        self._hold(rec.hand, rec.to_bar)
        mujoco.mj_forward(self._m, self._d)
        self.events = ("grasp",)
        if rec.to_bar >= self.n_bars - 1:
            self._end(
                REACHED_END,
                f"hand {rec.hand} holds the last bar {bar_name(rec.to_bar)} at t={t:.3f} s",
                keep_record=True,
            )
            self.events = ("grasp",)
            return
        self.phase = DWELL
        self.dwell_end_s = t + self.dwell_s

    def extend_dwell(self, seconds: float) -> None:
        """Make the dwell under way ``seconds`` (s, >= 0) longer (the gait's turn of the body
        into a tilted swing's start: :class:`~brachiation_mj.control.hold.BodyTurn`)."""
        seconds = check_nonnegative("seconds", seconds)
        if self.phase != DWELL:
            raise StateError(f"extend_dwell needs a dwell under way; the traversal is in {self.phase!r}")
        self.dwell_end_s += seconds

    def _end(
        self, status: str, message: str, part: str | None = None, bar: int | None = None, keep_record: bool = False
    ) -> None:
        self.status = status
        self.message = message
        self.part, self.fail_bar = part, bar
        self.phase = DONE
        self.end_time_s = float(self._d.time)
        if self.swing is not None and not keep_record and self.swing.record.status == RUNNING:
            self.swing.record = replace(self.swing.record, status=status, rejected_touches=self.swing.rejected)
            self.records[self.swing.record.index] = self.swing.record

    def stop(self, status: str, message: str) -> None:
        """End the traversal from outside (the time limit, a swing that cannot be planned)."""
        if status not in STATUSES or status in (RUNNING,):
            raise ParameterError(f"status must be one of {STATUSES[1:]}, got {status!r}")
        if self.phase != DONE:
            self._end(status, message)

    # -- results -------------------------------------------------------------------------
    @property
    def bars_reached(self) -> int:
        """The number of swings that ended on their bar."""
        return sum(1 for r in self.records if r.status == "grasped")

    def outcome(self) -> TraversalOutcome:
        """The traversal so far as a :class:`TraversalOutcome`: status, time (s), bars reached, the
        swing records and the energy totals (J)."""
        grasped = [r for r in self.records if r.status == "grasped"]
        front = grasped[-1].to_bar if grasped else 1
        tot = self.meter.totals
        return TraversalOutcome(
            status=self.status,
            time_s=self.end_time_s,
            bars_reached=len(grasped),
            swings=tuple(self.records),
            message=self.message,
            part=self.part,
            bar=self.fail_bar,
            electrical_energy_j=tot.electrical_energy_j,
            positive_work_j=tot.positive_work_j,
            distance_m=float(self.bars_xz[front, 0] - self.bars_xz[1, 0]),
        )


def holding_hands(traversal: Traversal) -> dict[int, int | None]:
    """``{hand index: bar held or None}`` (a copy)."""
    return dict(traversal.held)


__all__ = [
    "DIVERGED",
    "DONE",
    "DWELL",
    "PHASES",
    "DWELL_TIME",
    "FALL_DROP",
    "FELL",
    "NO_FEASIBLE_SWING",
    "OTHER_PART",
    "REACHED_END",
    "RUNNING",
    "STATUSES",
    "SWING",
    "SWING_TIME_LIMIT",
    "SwingRecord",
    "TIME_LIMIT",
    "Traversal",
    "TraversalOutcome",
    "WRONG_BAR",
    "holding_hands",
    "start_posture",
    "start_state",
]
