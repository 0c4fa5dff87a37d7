"""Identification with mujoco.sysid: a known robot recovered from noise-free logs, what the logs
determine (the base-parameter theory), intervals that shrink with longer logs, bad inputs."""

from __future__ import annotations

import mujoco.sysid
import numpy as np
import pytest

if not hasattr(mujoco.sysid, "optimize"):
    pytest.skip("mujoco.sysid needs its extra: pip install brachiation_mj[sysid]", allow_module_level=True)

from brachiation_mj.errors import ParameterError  # noqa: E402
from brachiation_mj.sim.scenario import Scenario  # noqa: E402
from brachiation_mj.sysid import identifiability  # noqa: E402
from brachiation_mj.sysid.identification import IdentifyConfig, Problem, identify  # noqa: E402
from brachiation_mj.sysid.plant import PAPER_PLANT, Plant  # noqa: E402
from brachiation_mj.sysid.recording import RecordConfig, record  # noqa: E402
from brachiation_mj.sysid.schedule import Schedule  # noqa: E402

FITTED = ("a1", "a2", "a3", "I1", "I2", "I3", "mu1", "R2", "Kt2", "R3", "Kt3", "delay")
ALL = ("m0", "m1", "m2", "m3") + FITTED
#: A robot off the paper's on every fitted parameter (by 5 to 20 %), with a whole-step delay.
TRUTH = PAPER_PLANT.with_values(
    {
        "a1": 0.205,
        "a2": 0.060,
        "a3": 0.140,
        "I1": 0.0092,
        "I2": 0.0030,
        "I3": 0.0026,
        "mu1": 0.0062,
        "R2": 17.5,
        "Kt2": 0.047,
        "R3": 21.0,
        "Kt3": 0.040,
        "delay": 0.004,
    }
)


def schedule(duration: float, seed: int = 0) -> Schedule:
    t = np.arange(int(round(duration / 0.002)) + 1) * 0.002
    rng = np.random.default_rng(seed)
    fade = np.clip(t / 0.3, 0, 1) ** 2
    v = np.zeros((t.size, 2))
    for j, freqs in enumerate(((0.6, 1.4, 2.9), (0.9, 1.9, 2.4))):
        for f in freqs:
            v[:, j] += 2.5 * np.sin(2 * np.pi * f * t + rng.uniform(0, 2 * np.pi))
    return Schedule(t, v * fade[:, None])


@pytest.fixture(scope="module")
def clean_log():
    return record(TRUTH, schedule(3.0))


def test_noise_free_log_recovers_the_robot(clean_log):
    result = identify([clean_log], PAPER_PLANT, ALL, IdentifyConfig(threads=2))
    assert result.analysis.determined == FITTED
    assert result.analysis.undetermined == ("m0", "m1", "m2", "m3")
    for e in result.estimates:
        if e.determined:
            assert e.value == pytest.approx(TRUTH.value(e.name), rel=1e-8), e.name
            assert 0.0 < e.interval < 1e-6 * abs(TRUTH.value(e.name))
        else:
            assert e.value == PAPER_PLANT.value(e.name) and e.interval is None
    assert result.cost < 1e-12 * result.cost_prior
    assert max(result.rms.values()) < 1e-9
    assert result.plant.robot.m1 == PAPER_PLANT.robot.m1
    assert 0 < result.iterations <= IdentifyConfig().max_iters


def test_without_currents_one_scale_is_left_to_the_prior(clean_log):
    """Without currents all of eq. 2-9 may be scaled with the motor gains: rank 11 of 16, and the
    null combination moves the inertial parameters, the friction and both resistances together."""
    log = record(TRUTH, schedule(3.0), RecordConfig(currents=False))
    analysis = identifiability.analyse(Problem([log], PAPER_PLANT, ALL))
    assert analysis.rank == 11
    assert analysis.undetermined == ("m0", "m1", "m2", "m3", "R3")
    s = np.array(analysis.singular_values)
    assert s[10] > 1e-3 and s[11] < 1e-7


@pytest.mark.slow
def test_intervals_shrink_with_longer_logs():
    names = ("a2", "I2", "mu1", "Kt3", "delay")
    sensing = RecordConfig(scenario=Scenario(encoder=2000), current_noise=0.01, seed=1)
    widths = []
    for duration in (1.5, 6.0):
        log = record(TRUTH, schedule(duration), sensing)
        result = identify([log], TRUTH, names, IdentifyConfig(threads=2))
        widths.append({e.name: e.interval for e in result.estimates})
        for e in result.estimates:
            assert abs(e.value - TRUTH.value(e.name)) < 3 * e.interval + 1e-12, e.name
    for name in names:
        assert widths[1][name] < 0.75 * widths[0][name], name


def test_bad_inputs(clean_log):
    with pytest.raises(ParameterError, match="unknown parameter 'mass1'"):
        Problem([clean_log], PAPER_PLANT, ["mass1"])
    with pytest.raises(ParameterError, match="at least one log"):
        Problem([], PAPER_PLANT, ["a1"])
    hot = Schedule(clean_log.time, clean_log.voltage * 0 + 30.0 * (clean_log.time > 0.1)[:, None])
    with pytest.raises(ParameterError, match=r"v2 = 30 V at t = 0.1020 s is beyond the motor's supply of \+-24 V"):
        record(PAPER_PLANT, hot)
    with pytest.raises(ParameterError, match="must start at 0 V"):
        record(Plant(), Schedule(clean_log.time, clean_log.voltage + 1.0))
