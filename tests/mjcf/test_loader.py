"""The MJCF model: every number of Tables 2 and 3 read back from the compiled model."""

import os
import subprocess
import sys
from pathlib import Path

import mujoco
import numpy as np
import pytest

from brachiation_mj.errors import ModelFileError, ParameterError
from brachiation_mj.mjcf import conventions as C
from brachiation_mj.mjcf import ladder
from brachiation_mj.mjcf import loader as M
from brachiation_mj.robot import motor as motor_model
from brachiation_mj.robot.params import (
    BAR_RADIUS,
    DT,
    FINAL_POSTURE,
    INITIAL_POSTURE,
    PAPER_MOTOR,
    PAPER_ROBOT,
    bar_spacing,
)

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def mj():
    # The raw file's robot, with no parameter written in by Python (make_spec writes robot
    # and motor only when they differ from the paper's); the bars come from mjcf/ladder.py.
    spec = M.load_spec()
    ladder.add_bars(spec)
    spec.add_exclude(bodyname1="arm1", bodyname2="bar_pivot")
    return spec.compile()


def test_table2_read_back_from_the_compiled_model(mj):
    p = PAPER_ROBOT
    for body, mass, com, inertia in (
        ("arm1", p.m1, p.a1, p.I1),
        ("torso", p.m3, p.a3, p.I3),
        ("arm2", p.m2, p.a2, p.I2),
    ):
        b = mj.body(body)
        assert b.mass[0] == pytest.approx(mass, rel=1e-12), body
        np.testing.assert_allclose(b.ipos, [0.0, 0.0, -com], atol=1e-12, err_msg=body)
        assert b.inertia[1] == pytest.approx(inertia, rel=1e-12), body  # about the hinge axis y
        np.testing.assert_allclose(b.iquat, [1, 0, 0, 0], atol=1e-12)
    lump = mj.body("joint_lump")
    assert lump.mass[0] == pytest.approx(p.m0, rel=1e-12)
    np.testing.assert_allclose(lump.inertia, 0.0, atol=0)  # a point mass on the shoulder axis
    np.testing.assert_allclose(lump.pos, [0, 0, -p.l1], atol=1e-12)
    np.testing.assert_allclose(mj.body("torso").pos, [0, 0, -p.l1], atol=1e-12)
    np.testing.assert_allclose(mj.body("arm2").pos, [0, 0, 0], atol=1e-12)  # same shoulder axis
    np.testing.assert_allclose(mj.site("hook2_tip").pos, [0, 0, -p.l2], atol=1e-12)
    np.testing.assert_allclose(mj.site("torso_tip").pos, [0, 0, -p.l3], atol=1e-12)
    np.testing.assert_allclose(mj.site("hook1_tip").pos, [0, 0, 0], atol=1e-12)
    damping = {mj.joint(j).name: mj.dof_damping[mj.joint(j).dofadr[0]] for j in C.JOINTS}
    assert damping == {"hook_pivot": p.mu1, "shoulder2": p.mu2, "shoulder1": p.mu3}
    for j in C.JOINTS:
        np.testing.assert_allclose(mj.joint(j).axis, [0, -1, 0])
        assert mj.dof_armature[mj.joint(j).dofadr[0]] == 0.0
        assert mj.dof_frictionloss[mj.joint(j).dofadr[0]] == 0.0
    np.testing.assert_allclose(mj.opt.gravity, [0, 0, -p.g])
    assert mj.opt.timestep == DT
    assert mj.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4
    assert mj.nu == 2 and mj.nq == 3


def test_table3_read_back_from_the_dcmotors(mj):
    m = PAPER_MOTOR
    for i, name in enumerate(C.ACTUATORS):
        a = mj.actuator(name)
        assert a.id == i
        assert a.gaintype[0] == mujoco.mjtGain.mjGAIN_DCMOTOR
        assert a.gear[0] == pytest.approx(m.gear_ratio, rel=1e-12)
        assert a.gainprm[0] == pytest.approx(m.resistance, rel=1e-12)  # R
        assert a.gainprm[1] == pytest.approx(m.torque_constant, rel=1e-12)  # Kt = Ke
        np.testing.assert_allclose(a.ctrlrange, [-m.rated_voltage, m.rated_voltage])
        assert a.forcelimited[0]
        np.testing.assert_allclose(a.forcerange, [-m.stall_torque_motor, m.stall_torque_motor], rtol=1e-12)
    assert mj.actuator("shoulder2_motor").trnid[0] == mj.joint("shoulder2").id
    assert mj.actuator("shoulder1_motor").trnid[0] == mj.joint("shoulder1").id


@pytest.mark.parametrize(
    "voltage,omega,expected",
    [
        (24.0, 0.0, 1.784),  # stall torque at the joint
        (24.0, PAPER_MOTOR.no_load_speed, 0.0),  # no torque at the no-load speed
        (24.0, 0.5 * PAPER_MOTOR.no_load_speed, 0.892),  # the torque-speed line
        (-24.0, 8.0, -1.784),  # braking: the current limit holds the stall torque
        (12.0, 0.0, 0.892),
    ],
)
def test_dcmotor_behaves_like_table3(mj, voltage, omega, expected):
    d = mujoco.MjData(mj)
    d.ctrl[0] = voltage
    d.qvel[mj.joint("shoulder2").dofadr[0]] = omega
    mujoco.mj_forward(mj, d)
    joint_torque = d.qfrc_actuator[mj.joint("shoulder2").dofadr[0]]
    assert joint_torque == pytest.approx(expected, abs=1e-3)
    assert joint_torque == pytest.approx(float(motor_model.dcmotor_torque(voltage, omega)), rel=1e-12, abs=1e-15)


def test_torque_variant_is_ideal_torque():
    m = M.load_model("torque")
    d = mujoco.MjData(m)
    d.ctrl[:] = [3.0, -5.0]  # beyond the motors: the ideal variant is unlimited
    d.qvel[:] = 30.0
    mujoco.mj_forward(m, d)
    np.testing.assert_allclose(C.to_paper(d.qfrc_actuator), [0.0, 3.0, -5.0])


def test_keyframes_are_the_postures_with_hooks_on_bars(mj):
    X = bar_spacing()
    np.testing.assert_allclose(mj.body("bar_rear").pos, [-X, 0, 0], atol=1e-15)
    np.testing.assert_allclose(mj.body("bar_pivot").pos, [0, 0, 0], atol=0)
    np.testing.assert_allclose(mj.body("bar_target").pos, [X, 0, 0], atol=1e-15)
    for bar in C.BARS:
        assert mj.geom(bar).size[0] == BAR_RADIUS
    d = mujoco.MjData(mj)
    for key, posture, bar in (("initial", INITIAL_POSTURE, "bar_rear"), ("final", FINAL_POSTURE, "bar_target")):
        np.testing.assert_allclose(C.keyframe_posture(mj, key), posture, atol=1e-15)
        mujoco.mj_resetDataKeyframe(mj, d, mj.key(key).id)
        mujoco.mj_forward(mj, d)
        np.testing.assert_allclose(d.site("hook2_tip").xpos, d.body(bar).xpos, atol=1e-12)
        np.testing.assert_allclose(d.site("hook1_tip").xpos, d.body("bar_pivot").xpos, atol=1e-15)
        np.testing.assert_allclose(
            d.site("shoulder").xpos[[0, 2]],
            [PAPER_ROBOT.l1 * np.sin(posture[0]), -PAPER_ROBOT.l1 * np.cos(posture[0])],
            atol=1e-15,
        )


def test_collision_filtering(mj):
    """Robot parts collide with bars only; arm1 and hook1 never with bar_pivot."""
    robot = [
        g for g in range(mj.ngeom) if mj.geom_contype[g] or mj.geom_conaffinity[g] if mj.geom(g).name not in C.BARS
    ]
    names = {mj.geom(g).name for g in robot}
    assert names == {"hook1", "hook2", "arm1_collision", "torso_collision", "arm2_collision"}
    assert names == set(C.COLLISION_GEOMS)

    def collide(g1, g2):
        return bool((mj.geom_contype[g1] & mj.geom_conaffinity[g2]) or (mj.geom_contype[g2] & mj.geom_conaffinity[g1]))

    for g1 in robot:
        for g2 in robot:
            assert not collide(g1, g2)
        for bar in C.BARS:
            assert collide(g1, mj.geom(bar).id)
    for g in range(mj.ngeom):
        if mj.geom_group[g] == 2:
            assert mj.geom_contype[g] == 0 and mj.geom_conaffinity[g] == 0
    excluded = {
        (mj.body(mj.exclude_signature[i] >> 16).name, mj.body(mj.exclude_signature[i] & 0xFFFF).name)
        for i in range(mj.nexclude)
    }
    assert excluded == {("arm1", "bar_pivot")} or excluded == {("bar_pivot", "arm1")}


def test_every_element_named_and_two_cameras(mj):
    for kind, count in (
        ("body", mj.nbody),
        ("geom", mj.ngeom),
        ("joint", mj.njnt),
        ("site", mj.nsite),
        ("actuator", mj.nu),
        ("camera", mj.ncam),
        ("light", mj.nlight),
    ):
        for i in range(1 if kind == "body" else 0, count):
            assert getattr(mj, kind)(i).name, f"unnamed {kind} {i}"
    assert mj.ncam >= 2
    assert mj.cam_projection[mj.cam("side").id] == mujoco.mjtProjection.mjPROJ_ORTHOGRAPHIC


def test_custom_robot_is_written_into_the_model():
    heavy = PAPER_ROBOT.replace(m2=0.5, a2=0.06, I2=0.003, l2=0.3, mu2=0.01)
    m = M.load_model("torque", robot=heavy)
    assert m.body("arm2").mass[0] == 0.5
    np.testing.assert_allclose(m.body("arm2").ipos, [0, 0, -0.06])
    np.testing.assert_allclose(m.site("hook2_tip").pos, [0, 0, -0.3])
    assert m.dof_damping[m.joint("shoulder2").dofadr[0]] == 0.01


def test_unknown_variant_and_bad_files(tmp_path):
    with pytest.raises(ParameterError, match="'servo'"):
        M.load_model("servo")  # type: ignore[arg-type]
    with pytest.raises(ModelFileError, match="not found"):
        M.load_model(path=tmp_path / "nope.xml")
    bad = tmp_path / "bad.xml"
    bad.write_text("<mujoco><worldbody><body></mujoco>")
    with pytest.raises(ModelFileError, match="cannot parse"):
        M.load_model(path=bad)
    empty = tmp_path / "empty.xml"
    empty.write_text("<mujoco/>")
    with pytest.raises(ModelFileError, match="no actuator named 'shoulder2_motor'"):
        M.load_model(motor=PAPER_MOTOR.replace(gear_ratio=20.0), path=empty)


def test_installed_package_finds_its_mjcf(tmp_path):
    """`pip install .` (here without dependencies, into a folder) used from another folder."""
    target = tmp_path / "site"
    subprocess.run(
        [sys.executable, "-m", "pip", "install", "--quiet", "--no-deps", "--target", str(target), str(REPO)],
        check=True,
        capture_output=True,
        timeout=300,
    )
    assert (target / "brachiation_mj" / "assets" / "brachiation.xml").is_file()
    env = {**os.environ, "PYTHONPATH": str(target)}
    code = (
        "import brachiation_mj.mjcf.loader as M; m = M.load_model(); "
        "print(M.scene_path()); print(m.nu, m.body('arm1').mass[0])"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], cwd=tmp_path, env=env, check=True, capture_output=True, text=True, timeout=120
    ).stdout.split("\n")
    assert out[0].startswith(str(target))
    assert out[1] == "2 0.47"


def test_scene_bars_come_from_the_ladder_description():
    """make_spec builds the bars with mjcf/ladder.add_bars: they follow l1, and the figures
    and the planner read the same positions from ladder.bar_positions."""
    from brachiation_mj.mjcf import ladder

    for robot in (PAPER_ROBOT, PAPER_ROBOT.replace(l1=0.31)):
        m = M.load_model("torque", robot=robot)
        expected = ladder.bar_positions(robot=robot)
        got = np.array([m.body(b).pos[[0, 2]] for b in M.BARS])
        np.testing.assert_allclose(got, expected, atol=1e-15, rtol=0)
        assert expected[2, 0] == pytest.approx(2 * robot.l1 * np.sin(np.radians(25.0)), rel=1e-15)
        assert m.nexclude == 1
    with pytest.raises(ParameterError, match="ladder"):
        M.make_spec(ladder=ladder.Ladder(n_bars=2, pivot=0))


def test_a_spec_mujoco_refuses_is_a_model_file_error_naming_it():
    spec = M.make_spec("torque")
    spec.body("arm1").add_geom(type=mujoco.mjtGeom.mjGEOM_MESH, meshname="no_such_mesh")
    with pytest.raises(ModelFileError, match=r"^cannot compile the test scene: "):
        M.compile_spec(spec, "the test scene")
    assert M.compile_spec(M.make_spec("torque"), "the scene").nq == 3  # theta1, theta2, theta3
