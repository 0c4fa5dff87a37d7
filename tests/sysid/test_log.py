"""The log format: CSV and npz round-trip; each bad input refused naming its column and value."""

from __future__ import annotations

import math

import numpy as np
import pytest

from brachiation_mj.sysid.log import LogError, from_columns, read_log, write_log


def columns(n=50):
    t = np.arange(n) * 0.002
    return {
        "time": t,
        "theta1": 0.1 * np.sin(t),
        "theta2": 0.5 * np.sin(3 * t),
        "theta3": -0.4 * np.sin(2 * t),
        "v2": 3.0 * np.sin(5 * t),
        "v3": -2.0 * np.cos(5 * t),
        "i2": 0.1 * t,
        "i3": -0.2 * t,
    }


@pytest.mark.parametrize("suffix", [".csv", ".npz"])
def test_log_round_trips_exactly(tmp_path, suffix):
    log = from_columns(columns(), {"source": "test"})
    back = read_log(write_log(log, tmp_path / f"log{suffix}"))
    for name, values in log.columns().items():
        np.testing.assert_array_equal(back.columns()[name], values)
    assert back.meta == {"source": "test"}
    assert back.hook_measured and back.has_currents and back.n == 50


def test_log_without_hook_and_currents(tmp_path):
    cols = {k: v for k, v in columns().items() if k not in ("theta1", "i2", "i3")}
    back = read_log(write_log(from_columns(cols), tmp_path / "log.csv"))
    assert not back.hook_measured and not back.has_currents
    assert np.all(back.angles()[:, 0] == 0.0)


@pytest.mark.parametrize(
    "change, message",
    [
        (lambda c: c.pop("v3"), r"missing column\(s\) \['v3'\]"),
        (lambda c: c.update(torque=c["time"]), r"unknown column\(s\) \['torque'\]"),
        (lambda c: c.pop("i3"), "currents need both columns i2 and i3"),
        (lambda c: c["theta2"].__setitem__(7, math.nan), "column 'theta2' has a non-finite value nan at row 7"),
        (lambda c: c["time"].__setitem__(10, c["time"][9]), "column 'time' does not increase at row 10"),
        (lambda c: c.update(theta3=np.degrees(c["theta3"]) * 40), "column 'theta3' reaches .* degrees where radians"),
        (lambda c: c.update(v2=c["v2"][:-1]), "column 'v2' has 49 rows, 'time' has 50"),
    ],
)
def test_bad_log_is_refused_naming_the_column(change, message):
    cols = {k: v.copy() for k, v in columns().items()}
    change(cols)
    with pytest.raises(LogError, match=message):
        from_columns(cols)


def test_bad_files_are_refused(tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text("time,theta2\n0,0\n")
    with pytest.raises(LogError, match="first line must be"):
        read_log(bad)
    bad.write_text("# brachiation_mj.log version 2\ntime\n0\n")
    with pytest.raises(LogError, match="version '2' is not supported"):
        read_log(bad)
    with pytest.raises(LogError, match="must end in .csv or .npz"):
        read_log(tmp_path / "x.txt") if (tmp_path / "x.txt").write_text("") is not None else None
