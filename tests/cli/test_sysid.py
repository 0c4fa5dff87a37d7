"""brachiation-mj excite, record and identify end to end; bad inputs refused with one line naming them."""

from __future__ import annotations

import json

import mujoco.sysid
import numpy as np
import pytest

from brachiation_mj.cli.main import main

if not hasattr(mujoco.sysid, "optimize"):
    pytest.skip("mujoco.sysid needs its extra: pip install brachiation_mj[sysid]", allow_module_level=True)


@pytest.mark.slow
def test_excite_record_identify(tmp_path, capsys):
    sched, log, out, rep = tmp_path / "s.csv", tmp_path / "log.npz", tmp_path / "p.toml", tmp_path / "rep"
    truth = tmp_path / "truth.toml"
    truth.write_text("[robot]\na2 = 0.06\n[sensing]\ndelay = 0.004\n")
    assert main(["excite", "--out", str(sched), "--duration", "1.5", "--candidates", "1", "--json"]) == 0
    excite = json.loads(capsys.readouterr().out)
    assert excite["duration_s"] == pytest.approx(1.5) and max(excite["peak_voltage_v"]) <= 0.8 * 24 + 1e-9
    assert main(["record", str(sched), "--out", str(log), "--plant", str(truth), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["samples"] == 751
    assert (
        main(["identify", str(log), "--params", "coms,delay", "--out", str(out), "--report", str(rep), "--json"]) == 0
    )
    result = json.loads(capsys.readouterr().out)
    by_name = {p["name"]: p for p in result["parameters"]}
    assert set(by_name) == {"a1", "a2", "a3", "delay"}
    assert all(p["determined"] and p["interval"] is not None for p in by_name.values())
    assert by_name["a2"]["value"] == pytest.approx(0.06, rel=1e-7)
    assert by_name["delay"]["value"] == pytest.approx(0.004, abs=1e-9)
    from brachiation_mj.sysid.params_file import load_params

    assert load_params(out).robot.a2 == pytest.approx(0.06, rel=1e-7)
    assert load_params(out).delay == pytest.approx(0.004, abs=1e-9)
    assert {p.name for p in rep.iterdir()} == {"traces_0.png", "residuals_0.png", "identification.json", "params.toml"}


@pytest.mark.parametrize(
    "args, message",
    [
        (["identify", "LOG", "--params", "mass"], "unknown parameter or group 'mass'"),
        (["identify", "LOG", "--prior", "BAD"], "unknown key robot.mass1"),
        (["identify", "DEGREES"], "column 'theta2' reaches"),
        (["record", "SCHED", "--out", "x.csv", "--plant", "BAD"], "unknown key robot.mass1"),
    ],
)
def test_bad_input_is_one_line_naming_it(tmp_path, capsys, args, message):
    from brachiation_mj.sysid.log import from_columns, write_log

    t = np.arange(20) * 0.002
    cols = {"time": t, "theta2": 0 * t, "theta3": 0 * t, "v2": 0 * t, "v3": 0 * t}
    write_log(from_columns(cols), tmp_path / "log.csv")
    (tmp_path / "deg.csv").write_text((tmp_path / "log.csv").read_text().replace("\n0,0,", "\n0,90,"))
    (tmp_path / "bad.toml").write_text("[robot]\nmass1 = 1\n")
    (tmp_path / "s.csv").write_text("# brachiation_mj.schedule version 1\ntime,v2,v3\n0,0,0\n0.002,1,1\n")
    subst = {
        "LOG": tmp_path / "log.csv",
        "BAD": tmp_path / "bad.toml",
        "DEGREES": tmp_path / "deg.csv",
        "SCHED": tmp_path / "s.csv",
    }
    argv = [str(subst.get(a, a)) for a in args]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1
