"""No OpenGL until something is rendered.

Each check runs in a fresh interpreter and reads /proc/self/maps: importing the package, the
suite, the Gymnasium registration and the planners, building every task and stepping it map
no libEGL, libGL, libOSMesa or libLLVM (Mesa's EGL loads its own LLVM, which crashed a later
PyTorch/Triton in the same process). Rendering afterwards in the same process still works,
and MUJOCO_GL keeps its meaning.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
from importlib.util import find_spec
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

PRELUDE = textwrap.dedent("""
    import json, re, sys
    import numpy as np
    def gl_libs():
        text = open("/proc/self/maps").read()
        return sorted({m.group(0) for m in re.finditer(r"lib(EGL|GL|OSMesa|LLVM)[^/\\s]*", text)})
    import brachiation_mj
    from brachiation_mj import suite
    from brachiation_mj.planning import collocation, paper_method, trajectory  # noqa: F401
    from brachiation_mj.control import tracking  # noqa: F401
    from brachiation_mj.sim import verification  # noqa: F401
    from brachiation_mj.suite import reference  # noqa: F401
    import brachiation_mj.render, brachiation_mj.cli.main  # noqa: F401  (import only)
    envs = [suite.load(d, t, task_kwargs={"random": 0}) for d, t in suite.ALL_TASKS]
    for env in envs:
        env.reset()
        for _ in range(10):
            env.step(np.zeros(2))
    result = {"after_step": gl_libs()}
""")

RENDER = textwrap.dedent("""
    from brachiation_mj.render.offscreen import Offscreen
    physics = envs[0].physics
    with Offscreen(physics.model.ptr, 64, 48) as off:
        buf = off.new_buffer()
        off.update(physics.data.ptr, physics.model.id2name(0, "camera"), __import__("mujoco").MjvOption())
        off.render(buf)
    result["ours_std"] = float(buf.std())
    result["dm_control_std"] = float(physics.render(48, 64, camera_id=0).std())
    import mujoco
    with mujoco.Renderer(physics.model.ptr, 48, 64) as renderer:
        renderer.update_scene(physics.data.ptr, camera=0)
        result["mujoco_std"] = float(renderer.render().std())
    result["after_render"] = gl_libs()
    print(json.dumps(result))
""")


def _run(code: str, mujoco_gl: str | None, timeout: float = 120) -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items() if k not in ("MUJOCO_GL", "PYOPENGL_PLATFORM")}
    env["PYTHONPATH"] = str(ROOT) + os.pathsep + env.get("PYTHONPATH", "")
    if mujoco_gl is not None:
        env["MUJOCO_GL"] = mujoco_gl
    return subprocess.run(
        [sys.executable, "-c", code], env=env, cwd=ROOT, capture_output=True, text=True, timeout=timeout
    )


def _result(out: subprocess.CompletedProcess) -> dict:
    assert out.returncode == 0, out.stderr[-3000:]
    return json.loads(out.stdout.strip().splitlines()[-1])


GYM = textwrap.dedent("""
    import brachiation_mj.suite.gym, gymnasium
    g = gymnasium.make("Brachiation/SwingGrasp-v0")
    g.reset(seed=0)
    g.step(g.action_space.sample())
    result["after_step"] = gl_libs()
""")


def _check_rendered_after(result: dict) -> None:
    assert result["after_step"] == []
    # the same process renders afterwards, with both our renderer and dm_control's
    assert min(result["ours_std"], result["dm_control_std"], result["mujoco_std"]) > 5.0
    libs = result["after_render"]
    assert any(lib.startswith("libEGL.so") for lib in libs), libs  # the check above can fail
    assert not any(lib.startswith("libOSMesa") for lib in libs)


@pytest.mark.parametrize("mujoco_gl", [None, "egl"])
def test_import_and_step_load_no_gl_then_render_works(mujoco_gl):
    _check_rendered_after(_result(_run(PRELUDE + RENDER, mujoco_gl)))


def test_gym_registration_and_step_load_no_gl():
    if find_spec("gymnasium") is None or find_spec("shimmy") is None:
        pytest.skip("gymnasium/shimmy not installed (extra 'gym')")
    _check_rendered_after(_result(_run(PRELUDE + GYM + RENDER, "egl")))


def test_disable_keeps_its_meaning():
    code = PRELUDE + textwrap.dedent("""
        from brachiation_mj.errors import RenderBackendError
        from brachiation_mj.render.offscreen import Offscreen
        try:
            Offscreen(envs[0].physics.model.ptr, 64, 48)
        except RenderBackendError as exc:
            result["ours"] = str(exc)
        try:
            envs[0].physics.render(48, 64)
        except RuntimeError as exc:
            result["dm_control"] = str(exc)
        result["after_render"] = gl_libs()
        print(json.dumps(result))
    """)
    result = _result(_run(code, "disable"))
    assert result["after_step"] == [] and result["after_render"] == []
    assert "MUJOCO_GL='disable' disables rendering" in result["ours"]
    assert result["dm_control"] == "No OpenGL rendering backend is available."


def test_osmesa_keeps_its_meaning():
    """MUJOCO_GL=osmesa renders through OSMesa (never silently through EGL), or, without
    libosmesa6, raises the documented error naming it."""
    import ctypes.util

    code = PRELUDE + textwrap.dedent("""
        from brachiation_mj.errors import RenderBackendError
        try:
            exec(RENDER)
        except RenderBackendError as exc:
            result["error"] = str(exc)
            result["after_render"] = gl_libs()
            print(json.dumps(result))
    """)
    code = f"RENDER = {RENDER!r}\n" + code
    result = _result(_run(code, "osmesa"))
    assert result["after_step"] == []
    if ctypes.util.find_library("OSMesa") is None:
        assert "MUJOCO_GL=osmesa needs libOSMesa" in result["error"]
        assert result["after_render"] == []
    else:
        assert result["ours_std"] > 5.0
        assert any(lib.startswith("libOSMesa") for lib in result["after_render"])
        assert not any(lib.startswith("libEGL") for lib in result["after_render"])


SECOND_LLVM = {
    # PyTorch's Triton bundles LLVM: with Mesa's libLLVM loaded first, loading it crashes the
    # process with SIGSEGV.
    "triton": textwrap.dedent("""
        from triton._C.libtriton import ir, llvm
        llvm.init_targets()
        ir.load_dialects(ir.context())
    """),
    "llvmlite": textwrap.dedent("""
        import ctypes, llvmlite.binding as llvm
        llvm.initialize_native_target(); llvm.initialize_native_asmprinter()
        mod = llvm.parse_assembly("define i64 @add(i64 %a, i64 %b) {\\n %c = add i64 %a, %b\\n ret i64 %c\\n}")
        tm = llvm.Target.from_default_triple().create_target_machine()
        ee = llvm.create_mcjit_compiler(mod, tm); ee.finalize_object()
        add = ctypes.CFUNCTYPE(ctypes.c_int64, ctypes.c_int64, ctypes.c_int64)(ee.get_function_address("add"))
        assert add(2, 3) == 5
    """),
}


@pytest.mark.parametrize("library", sorted(SECOND_LLVM))
def test_second_llvm_after_stepping_then_render(library):
    if find_spec(library) is None:
        pytest.skip(
            f"{library} is not installed (it brings its own LLVM; triton comes with CUDA "
            "builds of torch, llvmlite with numba)"
        )
    result = _result(_run(PRELUDE + SECOND_LLVM[library] + RENDER, "egl", timeout=300))
    assert result["after_step"] == []
    assert result["ours_std"] > 5.0 and result["dm_control_std"] > 5.0


def test_core_imports_without_gymnasium_or_torch():
    """Every module imports with the optional extras blocked (gym, rl, sweep), except the
    Gymnasium modules themselves, which fail naming gymnasium, and brachiation_mj.rl's (extra
    rl), which fail naming gymnasium or stable_baselines3 -- all but its options, curves and runs."""
    blocked = ("gymnasium", "shimmy", "torch", "stable_baselines3", "dask", "distributed", "xarray", "zarr")
    gym_modules = ("brachiation_mj.suite.gym", "brachiation_mj.suite.batched")
    rl_core = ("brachiation_mj.rl", "brachiation_mj.rl.config", "brachiation_mj.rl.curves", "brachiation_mj.rl.runs")
    code = (
        "import sys\n"
        + "".join(f"sys.modules[{m!r}] = None\n" for m in blocked)
        + textwrap.dedent(f"""
        import pkgutil, importlib, brachiation_mj
        gym_modules = {gym_modules!r}
        every = [m.name for m in pkgutil.walk_packages(brachiation_mj.__path__, "brachiation_mj.")
                 if not m.name.endswith("__main__")]
        extra = [n for n in every if n.startswith("brachiation_mj.rl.") and n not in {rl_core!r}]
        names = [n for n in every if n not in gym_modules and n not in extra]
        for name in names:
            importlib.import_module(name)
        errors = []
        for name in gym_modules:
            try:
                importlib.import_module(name)
            except ImportError as exc:
                errors.append("gymnasium" in str(exc))
        for name in extra:
            try:
                importlib.import_module(name)
            except ImportError as exc:
                errors.append("gymnasium" in str(exc) or "stable_baselines3" in str(exc))
        print(len(names), sum(errors), len(gym_modules) + len(extra))
    """)
    )
    out = _run(code, "egl")
    assert out.returncode == 0, out.stderr[-3000:]
    count, failed, expected = (int(x) for x in out.stdout.split())
    assert count >= 30 and failed == expected and expected >= len(gym_modules) + 10


def test_sb3_ppo_after_stepping():
    """The issue's reproduction: PPO builds its Adam optimizer, which imports torch._dynamo,
    which imports triton when installed (SIGSEGV before the fix, with Mesa's LLVM loaded)."""
    for name in ("stable_baselines3", "shimmy"):
        if find_spec(name) is None:
            pytest.skip(f"{name} is not installed (extras 'rl' and 'gym')")
    code = (
        PRELUDE
        + GYM
        + textwrap.dedent("""
        from gymnasium.wrappers import FlattenObservation
        from stable_baselines3 import PPO
        model = PPO("MlpPolicy", FlattenObservation(g), n_steps=64, batch_size=32, n_epochs=1,
                    seed=0, device="cpu")
        from stable_baselines3.common.logger import Logger
        model.set_logger(Logger(folder=None, output_formats=[]))  # no SB3-<date> directory in /tmp
        model.learn(64)
        result["steps"] = int(model.num_timesteps)
        result["triton"] = "triton" in sys.modules
        result["after_learn"] = gl_libs()
        print(json.dumps(result))
    """)
    )
    result = _result(_run(code, "egl", timeout=300))
    assert result["steps"] == 64 and result["after_step"] == [] and result["after_learn"] == []


DM_CONTROL_FIRST = textwrap.dedent("""
    physics = envs[0].physics
    result["dm_control_std"] = float(physics.render(48, 64, camera_id=0).std())
    from brachiation_mj.render.offscreen import Offscreen
    with Offscreen(physics.model.ptr, 64, 48) as off:
        buf = off.new_buffer()
        off.update(physics.data.ptr, physics.model.id2name(0, "camera"), __import__("mujoco").MjvOption())
        off.render(buf)
    result["ours_std"] = float(buf.std())
    import mujoco
    with mujoco.Renderer(physics.model.ptr, 48, 64) as renderer:
        renderer.update_scene(physics.data.ptr, camera=0)
        result["mujoco_std"] = float(renderer.render().std())
    result["after_render"] = gl_libs()
    print(json.dumps(result))
""")


def test_dm_control_render_then_ours_exits_cleanly():
    """dm_control's pixels first, then our renderer and mujoco.Renderer, in one process (a
    script rendering observations, then a video): every image is drawn, and the process exits
    without dm_control's context failing on an EGL display MuJoCo already terminated (MuJoCo
    registers that termination at its first EGL context; run after dm_control's own cleanup's
    registration, it ran first at exit, and dm_control printed three tracebacks)."""
    out = _run(PRELUDE + DM_CONTROL_FIRST, "egl")
    _check_rendered_after(_result(out))
    assert "Traceback" not in out.stderr and "Exception ignored" not in out.stderr, out.stderr[-3000:]
