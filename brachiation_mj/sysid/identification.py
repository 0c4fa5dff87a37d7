"""Identification with ``mujoco.sysid``: the plant's parameters fitted to logs, with intervals.

The model is the plant hanging free of the bars (contacts off), built for each candidate by the
robot's own model building (:meth:`Plant.model <brachiation_mj.sysid.plant.Plant.model>`,
:func:`brachiation_mj.mjcf.loader.make_spec`). Each log is one ``mujoco.sysid`` sequence: its
commanded voltages, held over each model step, drive a rollout from the log's first sample
(velocities zero); the predicted angles and armature currents
(:func:`~brachiation_mj.sysid.plant.armature_currents`) are shifted by the sensing delay and
resampled at the log's times (``apply_resample_and_delay``: the robot is at rest before the
first command, so a command delayed by d is the whole response delayed by d). The residual is
(measured - predicted) / sigma per channel (``angle_sigma`` rad, ``current_sigma`` A), so that
the channels weigh by their noise. The 95 % intervals allow for residuals correlated in time and
for the prior's uncertainty (:mod:`brachiation_mj.sysid.intervals`).

Each parameter is fitted in units of its prior value (``scale``; 1 mN m s for frictions and 1 ms
for the delay when the prior is 0). Physical consistency is kept by the bounds: masses, inertias,
R and Kt within a factor ``bound_factor`` of the prior (so positive), each COM on its link
(0 <= a <= l), frictions >= 0, the delay in [0, ``max_delay``].

Each candidate's model is the prior's compiled model with the candidate's masses, COMs,
inertias, frictions and motors written in (:func:`~brachiation_mj.sysid.plant.write_plant`,
tested equal field by field to the compiled model), not compiled again; fitting a length or g
compiles each candidate.

Which parameters are fitted: only those the logs determine
(:mod:`brachiation_mj.sysid.identifiability`); the others keep the prior's values.
"""

from __future__ import annotations

import contextlib
import copy
import dataclasses
import io
import math
import os
from typing import TYPE_CHECKING

import mujoco
import numpy as np

from brachiation_mj.checks import check_int, check_nonnegative, check_positive
from brachiation_mj.errors import BrachiationError, ParameterError
from brachiation_mj.mjcf.conventions import to_mujoco, to_paper
from brachiation_mj.sysid.log import Log
from brachiation_mj.sysid.plant import PARAMETER_NAMES, Plant, armature_currents, check_names, write_plant

if TYPE_CHECKING:
    from brachiation_mj.sysid import identifiability

#: Parameters that move geometry (link lengths, gravity): a candidate with them is compiled.
WRITTEN_BY_COMPILING: frozenset[str] = frozenset(("l1", "l2", "l3", "g"))
#: Default noise levels: a 2000-count encoder's quantization (rad) and 10 mA of current noise.
ANGLE_SIGMA: float = 2.0 * math.pi / 2000 / math.sqrt(12.0)
CURRENT_SIGMA: float = 0.01


class SysidMissingError(BrachiationError, ImportError):
    """``mujoco.sysid`` is not usable: the ``sysid`` extra is not installed."""


def sysid():
    """The ``mujoco.sysid`` module, or SysidMissingError naming the extra to install."""
    import mujoco.sysid as ms

    if not hasattr(ms, "optimize"):
        raise SysidMissingError(
            f"mujoco.sysid needs its extra: pip install 'mujoco[sysid]=={mujoco.__version__}' "
            "(or brachiation_mj[sysid])"
        )
    return ms


@contextlib.contextmanager
def quiet_absl():
    """mujoco.sysid logs through absl; the library never prints: silenced while it runs."""
    from absl import logging as absl_logging

    old = absl_logging.get_verbosity()
    absl_logging.set_verbosity(absl_logging.ERROR)
    try:
        yield
    finally:
        absl_logging.set_verbosity(old)


@dataclasses.dataclass(frozen=True)
class IdentifyConfig:
    """Options of one identification (see the module docstring for their meaning).

    ``prior_sd``: the relative standard deviation of the prior's values of the parameters the
    logs leave undetermined (0.01 / sqrt(3) for masses weighed within 1 %), carried into the
    fitted parameters' intervals (:mod:`brachiation_mj.sysid.intervals`)."""

    max_iters: int = 50
    angle_sigma: float = ANGLE_SIGMA
    current_sigma: float = CURRENT_SIGMA
    bound_factor: float = 4.0
    max_delay: float = 0.05
    rank_tol: float = 1e-6
    threads: int = 0  # 0: os.cpu_count()
    prior_sd: float = 0.0
    analysis_seconds: float = 4.0

    def __post_init__(self) -> None:
        check_int("max_iters", self.max_iters, low=0)
        for name in ("angle_sigma", "current_sigma", "max_delay", "rank_tol"):
            check_positive(name, getattr(self, name))
        check_nonnegative("prior_sd", self.prior_sd)
        check_nonnegative("analysis_seconds", self.analysis_seconds)
        if not check_positive("bound_factor", self.bound_factor) > 1.0:
            raise ParameterError(f"bound_factor must be > 1, got {self.bound_factor!r}")
        check_int("threads", self.threads, low=0)

    @property
    def n_threads(self) -> int:
        """The threads to use: ``threads``, or one per core when 0."""
        return self.threads or (os.cpu_count() or 1)


def scale_of(name: str, prior: float) -> float:
    """The unit a parameter is fitted in: its prior's size, else 1e-3 (N m s, s)."""
    return abs(prior) if prior != 0.0 else 1e-3


def bounds_of(name: str, prior: Plant, config: IdentifyConfig) -> tuple[float, float]:
    """Physical (lower, upper) bounds of a parameter (see the module docstring)."""
    value = prior.value(name)
    if name.startswith("a"):
        return 0.0, prior.value("l" + name[1])
    if name.startswith("mu"):
        return 0.0, max(10.0 * value, 0.05)
    if name == "delay":
        return 0.0, config.max_delay
    return value / config.bound_factor, value * config.bound_factor


@dataclasses.dataclass(frozen=True)
class Sequence:
    """One log prepared for the rollout: the model-step grid, its voltages, the log's samples."""

    log: Log
    grid: np.ndarray  # model-step times from 0
    grid_voltage: np.ndarray  # (len(grid), 2), the command held over each step
    times: np.ndarray  # the log's times from 0
    measured: np.ndarray  # (n, channels)
    channels: tuple[str, ...]
    q0: np.ndarray  # initial angles, paper order


def prepare(log: Log, dt: float) -> Sequence:
    """The log on the model's step grid (voltages held from the last command at or before each
    step) and its measured channels (angles measured, then currents if logged)."""
    times = log.time - log.time[0]
    grid = np.arange(int(math.floor(times[-1] / dt + 1e-9)) + 1) * dt
    idx = np.clip(np.searchsorted(times, grid + 1e-12, side="right") - 1, 0, times.size - 1)
    channels = (
        (("theta1",) if log.hook_measured else ()) + ("theta2", "theta3") + (("i2", "i3") if log.has_currents else ())
    )
    cols = log.columns()
    measured = np.stack([cols[c] for c in channels], axis=1)
    return Sequence(log, grid, log.voltage[idx], times, measured, channels, log.angles()[0].copy())


def predict(model: mujoco.MjModel, seq: Sequence, state: np.ndarray | None, delay: float) -> np.ndarray:
    """Predicted channels of ``seq`` at its log times for ``model`` with sensing ``delay`` (s).

    ``state``: the rollout's states after each step (mjSTATE_FULLPHYSICS rows, time first),
    or None to roll out here."""
    ms = sysid()
    if state is None:
        state = rollout(model, seq)
    nq = model.nq
    qpos = np.vstack([to_mujoco(seq.q0)[None, :], state[:, 1 : 1 + nq]])[: seq.grid.size]
    qvel = np.vstack([np.zeros((1, model.nv)), state[:, 1 + nq : 1 + nq + model.nv]])[: seq.grid.size]
    signals = [to_paper(qpos)]
    if "i2" in seq.channels:
        signals.append(armature_currents(model, seq.grid_voltage, qvel))
    grid_data = np.hstack(signals)
    ts = ms.TimeSeries(seq.grid, grid_data)
    shifted = ms.apply_resample_and_delay(ts, seq.times, delay, predicted_data=True).data
    pick = [("theta1", "theta2", "theta3", "i2", "i3").index(c) for c in seq.channels]
    return shifted[:, pick]


def initial_state(model: mujoco.MjModel, q0) -> np.ndarray:
    """``mujoco.sysid``'s initial state of ``model`` at the paper-order angles ``q0``, at rest."""
    ms = sysid()
    return ms.create_initial_state(model, to_mujoco(np.asarray(q0, dtype=float)), np.zeros(model.nv))


def rollout(model: mujoco.MjModel, seq: Sequence) -> np.ndarray:
    """States after each model step of ``seq``'s voltages from its first sample."""
    from mujoco import rollout as mj_rollout

    state, _ = mj_rollout.rollout(model, mujoco.MjData(model), initial_state(model, seq.q0), seq.grid_voltage[:-1])
    return np.asarray(state)[0]


def weights(seq: Sequence, config: IdentifyConfig) -> np.ndarray:
    """Each channel's residual weight: 1 / its noise sigma (currents' or angles', ``config``)."""
    return np.array([1.0 / (config.current_sigma if c.startswith("i") else config.angle_sigma) for c in seq.channels])


class Problem:
    """The least-squares problem of ``names`` (fitted) given ``logs`` and the ``prior`` plant.

    ``params`` is the ``mujoco.sysid`` ParameterDict (scaled values, see the module docstring);
    :meth:`residual` is ``build_residual_fn``'s closure; :meth:`plant` maps a scaled vector back.
    """

    def __init__(self, logs: list[Log], prior: Plant, names, config: IdentifyConfig = IdentifyConfig()) -> None:
        ms = sysid()
        if not logs:
            raise ParameterError("identification needs at least one log")
        self.names = check_names(names)
        if not self.names:
            raise ParameterError("no parameters to identify")
        self.prior = prior
        self.config = config
        base_spec = prior.spec(contacts=False)
        self.dt = float(base_spec.option.timestep)
        self.sequences = [prepare(log, self.dt) for log in logs]
        supply = max(m.rated_voltage for m in prior.motors)
        for i, log in enumerate(logs):
            worst = float(np.max(np.abs(log.voltage)))
            if worst > supply * (1 + 1e-9):
                raise ParameterError(
                    f"log {i}: a commanded voltage of {worst:.6g} V is beyond the motors' "
                    f"supply of +-{supply:g} V (columns v2, v3 in volts?)"
                )
        self.scale = {n: scale_of(n, prior.value(n)) for n in self.names}
        self.params = ms.ParameterDict()
        for n in self.names:
            lo, hi = bounds_of(n, prior, config)
            s = self.scale[n]
            self.params.add(ms.Parameter(n, prior.value(n) / s, lo / s, hi / s))
        model0 = prior.model(contacts=False)
        self._base = model0
        self._compile = any(n in WRITTEN_BY_COMPILING for n in self.names)
        self._by_id: dict[int, Sequence] = {}
        controls, sensors, states = [], [], []
        for seq in self.sequences:
            control = ms.TimeSeries(seq.grid, seq.grid_voltage)
            sensor = ms.TimeSeries(
                seq.times,
                seq.measured,
                {c: (ms.SignalType.CustomObs, np.array([j])) for j, c in enumerate(seq.channels)},
            )
            self._by_id[id(sensor)] = seq
            controls.append(control)
            sensors.append(sensor)
            states.append(initial_state(model0, seq.q0))
        with quiet_absl():
            self.model_sequences = ms.ModelSequences(
                "brachiation",
                base_spec,
                [f"log{i}" for i in range(len(logs))],
                states,
                controls,
                sensors,
                allow_missing_sensors=True,
            )
        self.residual = ms.build_residual_fn(
            models_sequences=[self.model_sequences],
            build_model=self._build,
            modify_residual=self._modify,
            n_threads=config.n_threads,
            resample_true=False,
        )

    def values(self, params=None) -> dict[str, float]:
        """Physical values of the fitted parameters in ``params`` (default: the problem's own)."""
        params = self.params if params is None else params
        return {n: float(params[n].value[0]) * self.scale[n] for n in self.names}

    def plant(self, params=None) -> Plant:
        """The prior with the values of the fitted parameters ``params`` (:meth:`values`; default the
        problem's own) put in."""
        return self.prior.with_values(self.values(params))

    def _build(self, params, spec) -> mujoco.MjModel:
        values = self.values(params)
        values.pop("delay", None)
        plant = self.prior.with_values(values)
        if self._compile:
            return plant.model(contacts=False)
        return write_plant(copy.copy(self._base), plant)

    def _delay(self, params) -> float:
        return float(params["delay"].value[0]) * self.scale["delay"] if "delay" in self.names else self.prior.delay

    def _modify(self, params, pred_sensordata, measured_sensordata, model, return_pred_all, state=None, **_unused):
        ms = sysid()
        seq = self._by_id[id(measured_sensordata)]
        pred = predict(model, seq, state, self._delay(params))
        res = (seq.measured - pred) * weights(seq, self.config)
        return res.ravel(), ms.TimeSeries(seq.times, pred, measured_sensordata.signal_mapping), measured_sensordata

    def residual_vector(self, x: np.ndarray) -> np.ndarray:
        """The stacked residual at scaled ``x`` (n,) or the columns of ``x`` (n, k): (m,) or (m, k)."""
        params = self.params.copy()
        with quiet_absl():
            res, _, _ = self.residual(np.asarray(x, dtype=float), params)
        return np.concatenate(res, axis=0)

    def predictions(self, plant: Plant) -> list[np.ndarray]:
        """Each log's channels predicted by ``plant`` (rolled out afresh)."""
        model = plant.model(contacts=False)
        return [predict(model, seq, None, plant.delay) for seq in self.sequences]


@dataclasses.dataclass(frozen=True)
class ParameterEstimate:
    """One parameter's result: value (SI), its 95 % half-width (None when not determined), the
    prior's value, and whether the logs determine it."""

    name: str
    value: float
    interval: float | None
    prior: float
    determined: bool

    def to_dict(self) -> dict:
        """The estimate as a dict of field name to value."""
        return dataclasses.asdict(self)


@dataclasses.dataclass(frozen=True)
class Identification:
    """The identified plant, each parameter's estimate, the identifiability analysis and fit figures."""

    plant: Plant
    estimates: tuple[ParameterEstimate, ...]
    analysis: identifiability.Analysis
    cost_prior: float
    cost: float
    iterations: int
    rms: dict[str, float]

    def estimate(self, name: str) -> ParameterEstimate:
        """The estimate of parameter ``name``; ParameterError if it was not identified."""
        for e in self.estimates:
            if e.name == name:
                return e
        raise ParameterError(f"no estimate of {name!r}; identified: {', '.join(e.name for e in self.estimates)}")

    def to_dict(self) -> dict:
        """The identification as JSON-ready values: the estimates, the analysis, the costs before
        and after, the iterations and the rms errors."""
        return {
            "parameters": [e.to_dict() for e in self.estimates],
            "analysis": self.analysis.to_dict(),
            "cost_prior": self.cost_prior,
            "cost": self.cost,
            "iterations": self.iterations,
            "rms": self.rms,
        }


def rms_by_channel(problem: Problem, plant: Plant) -> dict[str, float]:
    """RMS error of ``plant``'s predictions over all logs, per channel (rad, A)."""
    sums: dict[str, list[float]] = {}
    for seq, pred in zip(problem.sequences, problem.predictions(plant)):
        for j, c in enumerate(seq.channels):
            sums.setdefault(c, []).extend(((seq.measured[:, j] - pred[:, j]) ** 2).tolist())
    return {c: float(np.sqrt(np.mean(v))) for c, v in sums.items()}


def interval_half_widths(
    fit: Problem, x: np.ndarray, fixed: list[str], jac: np.ndarray | None = None
) -> tuple[dict[str, float], np.ndarray]:
    """95 % half-widths (SI) of ``fit``'s parameters at their optimum ``x`` (scaled), and the
    residual there: the residuals' long-run (autocorrelation-consistent) covariance, plus the
    ``fixed`` parameters' prior uncertainty (``fit.config.prior_sd`` of each nonzero value)
    carried through the fit (:func:`brachiation_mj.sysid.intervals.covariance`). ``jac``: the
    residual's Jacobian at ``x`` if known (the solver's last), else it is taken here."""
    from brachiation_mj.sysid import identifiability, intervals

    config = fit.config
    params = fit.params.copy()
    params.update_from_vector(x)
    plant = fit.plant(params)
    r = fit.residual_vector(x)
    J = identifiability.jacobian(fit, x) if jac is None else np.asarray(jac)
    uncertain = [n for n in fixed if config.prior_sd > 0.0 and plant.value(n) != 0.0]
    if uncertain:  # each in units of its value, so its prior's relative sd
        at = Problem([seq.log for seq in fit.sequences], plant, uncertain, config)
        Ju = identifiability.jacobian(at, at.params.as_vector())
    else:
        Ju = np.zeros((r.size, 0))
    blocks, fixed_blocks, start = [], [], 0
    for seq in fit.sequences:
        rows = slice(start, start + seq.measured.size)
        blocks.append((J[rows], r[rows], len(seq.channels)))
        fixed_blocks.append(Ju[rows])
        start += seq.measured.size
    cov = intervals.covariance(blocks, fixed_blocks, np.full(len(uncertain), config.prior_sd))
    half = intervals.half_widths(cov)
    return {n: float(half[i]) * fit.scale[n] for i, n in enumerate(fit.names)}, r


def least_squares(problem: Problem, start, max_iters: int):
    """``mujoco.sysid.optimize`` (MuJoCo's bounded Gauss-Newton) of ``problem`` from the
    ParameterDict ``start``: (the optimum's ParameterDict, the iterations taken, the last
    Jacobian the solver took (forward differences at its last iterate before the end point,
    in ``problem``'s scaled units), or None if it took none)."""
    ms = sysid()
    last: list = [[]]

    def keep(trace) -> None:  # mujoco.minimize's log: one entry per iteration, then the end point
        last[0] = trace

    with quiet_absl():
        opt, _ = ms.optimize(
            start,
            problem.residual,
            optimizer="mujoco",
            verbose=False,
            max_iters=max_iters,
            output=io.StringIO(),
            iter_callback=keep,
        )
    trace = last[0]
    jacs = [entry.jacobian for entry in trace if getattr(entry, "jacobian", None) is not None]
    return opt, max(0, len(trace) - 1), (np.asarray(jacs[-1]) if jacs else None)


def identify(
    logs: list[Log], prior: Plant, names=PARAMETER_NAMES, config: IdentifyConfig = IdentifyConfig(), progress=None
) -> Identification:
    """Identify ``names`` of the plant from ``logs``, starting from (and keeping undetermined
    parameters at) ``prior``. ``progress(done, total, what)`` is told of the stages."""
    from brachiation_mj.checks import report
    from brachiation_mj.sysid import identifiability

    names = [n for n in check_names(names)]
    problem = Problem(logs, prior, names, config)
    heads = [log.head(config.analysis_seconds) for log in logs] if config.analysis_seconds else logs
    short = any(h.time.size < log.time.size for h, log in zip(heads, logs))
    report(progress, 0, 3, "identifiability")
    analysis = identifiability.analyse(Problem(heads, prior, names, config) if short else problem)
    fitted = list(analysis.determined)
    report(progress, 1, 3, f"fitting {len(fitted)} parameters")
    fit = Problem(logs, prior, fitted, config) if fitted else None
    if fit is not None:
        opt, iterations, jac = least_squares(fit, fit.params, config.max_iters)
        plant = fit.plant(opt)
        report(progress, 2, 3, "intervals")
        intervals, r = interval_half_widths(fit, opt.as_vector(), list(analysis.undetermined), jac)
        cost = 0.5 * float(r @ r)
    else:
        plant, intervals, cost, iterations = prior, {}, float("nan"), 0
    r0 = problem.residual_vector(problem.params.as_vector())
    estimates = tuple(
        ParameterEstimate(n, plant.value(n), intervals.get(n), prior.value(n), n in fitted) for n in names
    )
    report(progress, 3, 3, "done")
    return Identification(
        plant,
        estimates,
        analysis,
        0.5 * float(r0 @ r0),
        cost if fit else 0.5 * float(r0 @ r0),
        iterations,
        rms_by_channel(problem, plant),
    )


__all__ = [
    "ANGLE_SIGMA",
    "CURRENT_SIGMA",
    "IdentifyConfig",
    "Identification",
    "ParameterEstimate",
    "Problem",
    "SysidMissingError",
    "bounds_of",
    "identify",
    "interval_half_widths",
    "least_squares",
    "predict",
    "prepare",
    "quiet_absl",
    "rms_by_channel",
    "scale_of",
    "sysid",
]
