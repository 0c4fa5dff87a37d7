"""The Trajectory type: saving, loading, CSV, and malformed files."""

import json

import numpy as np
import pytest

from brachiation_mj.atomic import atomic_directory, atomic_path
from brachiation_mj.errors import TrajectoryFileError
from brachiation_mj.planning.trajectory import Trajectory
from brachiation_mj.robot import dynamics
from brachiation_mj.robot.params import DT, FINAL_POSTURE, INITIAL_POSTURE


def make_traj(n=50):
    t = np.linspace(0.0, n * DT, n + 1)
    s = t / t[-1]
    blend = 10 * s**3 - 15 * s**4 + 6 * s**5
    q0, q1 = np.array(INITIAL_POSTURE), np.array(FINAL_POSTURE)
    q = q0 + np.outer(blend, q1 - q0)
    qd = np.gradient(q, t, axis=0)
    qdd = np.gradient(qd, t, axis=0)
    u = dynamics.inverse_dynamics(q, qd, qdd)[:, 1:]
    return Trajectory(t, q, qd, qdd, u, method="test", status="ok", info={"note": "fixture"})


def test_roundtrip(tmp_path):
    tr = make_traj()
    path = tr.save(tmp_path / "swing.npz")
    back = Trajectory.load(path)
    for name in ("t", "q", "qd", "qdd", "u"):
        np.testing.assert_array_equal(getattr(back, name), getattr(tr, name))
    assert back.method == "test" and back.robot == tr.robot and back.motor == tr.motor
    assert back.T == pytest.approx(50 * DT) and back.dt == pytest.approx(DT)
    assert back.info == {"note": "fixture"}
    assert [p.name for p in tmp_path.iterdir()] == ["swing.npz"]  # no temporary left


def test_to_dict_is_json_and_complete():
    tr = make_traj()
    d = json.loads(json.dumps(tr.to_dict()))
    assert d["method"] == "test" and d["T"] == tr.T and d["info"] == {"note": "fixture"}
    for name in ("t", "q", "qd", "qdd", "u"):
        np.testing.assert_array_equal(np.array(d[name]), getattr(tr, name))


def test_csv(tmp_path):
    tr = make_traj()
    path = tr.save_csv(tmp_path / "swing.csv")
    lines = path.read_text().splitlines()
    meta = json.loads(lines[0][2:])
    assert meta["method"] == "test" and meta["T"] == pytest.approx(tr.T)
    assert lines[1].startswith("t_s,theta1_rad")
    table = np.loadtxt(path, delimiter=",", skiprows=2)
    np.testing.assert_allclose(table[:, 1:4], tr.q, rtol=1e-15)
    np.testing.assert_allclose(table[:, 10:12], tr.u, rtol=1e-15)


def test_malformed_files(tmp_path):
    with pytest.raises(TrajectoryFileError, match="not found"):
        Trajectory.load(tmp_path / "missing.npz")
    junk = tmp_path / "junk.npz"
    junk.write_bytes(b"this is not a zip file")
    with pytest.raises(TrajectoryFileError, match=r"junk.npz is not a trajectory file: not a .npz archive"):
        Trajectory.load(junk)
    csv = make_traj().save_csv(tmp_path / "t.csv")  # the CSV beside it is for reading, not loading
    with pytest.raises(TrajectoryFileError, match=r"t.csv is not a trajectory file: not a .npz archive"):
        Trajectory.load(csv)
    folder = tmp_path / "found"
    make_traj().save(folder / "trajectory.npz")
    with pytest.raises(
        TrajectoryFileError,
        match=r"found is a folder, not a trajectory file \(find writes "
        r"FOLDER/trajectory.npz\)",
    ):
        Trajectory.load(folder)
    broken = tmp_path / "broken.npz"  # a zip archive of the right names whose entries np.load cannot read
    import zipfile

    with zipfile.ZipFile(broken, "w") as z:
        for name in ("t", "q", "qd", "qdd", "u", "metadata"):
            z.writestr(f"{name}.npy", b"not an npy")
    with pytest.raises(TrajectoryFileError, match=r"cannot read trajectory file .*broken.npz: "):
        Trajectory.load(broken)
    partial = tmp_path / "partial.npz"
    np.savez(partial, t=np.arange(3.0))
    with pytest.raises(TrajectoryFileError, match="missing"):
        Trajectory.load(partial)
    tr = make_traj()
    bad_shape = tmp_path / "shape.npz"
    np.savez(
        bad_shape, t=tr.t, q=tr.q[:, :2], qd=tr.qd, qdd=tr.qdd, u=tr.u, metadata=np.array(json.dumps(tr.metadata()))
    )
    with pytest.raises(TrajectoryFileError, match=r"q must have shape \(51, 3\)"):
        Trajectory.load(bad_shape)


def test_invalid_arrays_rejected():
    tr = make_traj()
    with pytest.raises(TrajectoryFileError, match="non-finite"):
        Trajectory(tr.t, np.full_like(tr.q, np.nan), tr.qd, tr.qdd, tr.u)
    with pytest.raises(TrajectoryFileError, match="increase strictly"):
        Trajectory(tr.t[::-1], tr.q, tr.qd, tr.qdd, tr.u)


def test_atomic_path_leaves_nothing_on_error(tmp_path):
    target = tmp_path / "out.txt"
    target.write_text("old results")
    with pytest.raises(RuntimeError):
        with atomic_path(target) as tmp:
            tmp.write_text("half")
            raise RuntimeError("interrupted")
    assert target.read_text() == "old results"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.txt"]


def test_atomic_directory_replaces_whole(tmp_path):
    out = tmp_path / "outputs"
    out.mkdir()
    (out / "old.txt").write_text("old")
    with pytest.raises(KeyboardInterrupt):
        with atomic_directory(out) as tmp:
            (tmp / "new.txt").write_text("new")
            raise KeyboardInterrupt
    assert sorted(p.name for p in out.iterdir()) == ["old.txt"]
    with atomic_directory(out) as tmp:
        (tmp / "new.txt").write_text("new")
    assert sorted(p.name for p in out.iterdir()) == ["new.txt"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["outputs"]
