"""OpenGL is loaded at the first render, never at import.

MuJoCo 4.0.1 (``mujoco/rendering/classic/gl_context.py``) and dm_control
(``dm_control/_render/__init__.py``) both pick their OpenGL backend from ``MUJOCO_GL`` when
they are *imported*, and with ``egl`` that loads libEGL and opens an EGL display, which makes
Mesa load its own libLLVM. A library imported later that brings another LLVM (PyTorch's
Triton, llvmlite) can then crash the process. So importing this module (the package's
``__init__`` does it first):

- imports ``mujoco`` and ``dm_control._render`` with ``MUJOCO_GL=disable`` (unless they were
  imported already), then puts the environment back as it was: the simulation, every task
  and the planners run without any OpenGL library in the process;
- leaves hooks behind (module ``__getattr__``) so that the first use of ``mujoco.GLContext``,
  ``mujoco.Renderer`` or dm_control's ``_render.Renderer`` (``physics.render``, shimmy's
  ``render_mode="rgb_array"``) re-runs both libraries' own backend choice with the real
  ``MUJOCO_GL``: :func:`activate`.

``MUJOCO_GL`` keeps its meaning, read at that first render: ``egl`` (the default when unset;
Mesa's EGL renders on the CPU, no display or GPU needed; needs Debian's ``libegl1`` and
``libgl1-mesa-dri``), ``osmesa`` (the documented fallback; needs ``libosmesa6``), or
``disable``. Our own renderer (``render/offscreen.py``) asks :func:`context_class`, which first
runs :func:`require_backend`: one clear :class:`~brachiation_mj.errors.RenderBackendError`
instead of a crash inside OpenGL.
"""

from __future__ import annotations

import ctypes
import importlib
import os
import sys
from types import ModuleType

from brachiation_mj.errors import RenderBackendError

ENV = "MUJOCO_GL"
DEFAULT_BACKEND = "egl"
FALLBACK_BACKEND = "osmesa"
#: Debian packages each backend needs.
PACKAGES: dict[str, tuple[str, ...]] = {
    "egl": ("libegl1", "libgl1-mesa-dri"),
    "osmesa": ("libosmesa6",),
}
#: Shared libraries each backend loads (any one soname of each group suffices).
_LIBRARIES: dict[str, tuple[tuple[str, ...], ...]] = {
    "egl": (("libEGL.so.1", "libEGL.so"), ("libGL.so.1", "libGL.so")),
    "osmesa": (("libOSMesa.so.8", "libOSMesa.so.6", "libOSMesa.so"),),
}
#: Values MuJoCo 4.0.1 accepts on Linux (``mujoco/rendering/classic/gl_context.py``).
_VALID = ("egl", "osmesa", "glfw", "glx", "enable", "enabled", "on", "true", "1", "")
_DISABLED = ("disable", "disabled", "off", "false", "0")
#: The modules that choose a backend at import, and the names each defines for it.
_MUJOCO_GL_CONTEXT = "mujoco.rendering.classic.gl_context"
_DM_RENDER = "dm_control._render"
_BACKEND_NAMES: dict[str, tuple[str, ...]] = {
    _MUJOCO_GL_CONTEXT: ("GLContext",),
    _DM_RENDER: ("Renderer", "BACKEND", "USING_GPU"),
}

#: Modules imported with MUJOCO_GL=disable, reloaded by :func:`activate`.
_deferred: list[ModuleType] = []
_active = False
_verified = False


def _hook(module: ModuleType, names: tuple[str, ...]):
    """A module ``__getattr__`` (PEP 562) that runs :func:`activate` on the first use of
    ``names``, then answers from the reloaded module."""

    def __getattr__(name: str):
        if name in names:
            activate()
            if name in module.__dict__:
                return module.__dict__[name]
        raise AttributeError(f"module {module.__name__!r} has no attribute {name!r}")

    return __getattr__


def _import_without_gl() -> None:
    """Import mujoco and dm_control's ``_render`` with OpenGL disabled, and hook them."""
    pending = [name for name in ("mujoco", _DM_RENDER) if name not in sys.modules]
    if not pending:
        return
    saved = os.environ.get(ENV)
    os.environ[ENV] = "disable"
    try:
        for name in pending:
            importlib.import_module(name)
    finally:
        if saved is None:
            del os.environ[ENV]
        else:
            os.environ[ENV] = saved
    if "mujoco" in pending:
        mujoco = sys.modules["mujoco"]
        gl_context = sys.modules[_MUJOCO_GL_CONTEXT]
        _deferred.append(gl_context)
        setattr(gl_context, "__getattr__", _hook(gl_context, _BACKEND_NAMES[_MUJOCO_GL_CONTEXT]))
        if not hasattr(mujoco, "__getattr__"):
            setattr(mujoco, "__getattr__", _hook(mujoco, ("GLContext",)))
    if _DM_RENDER in pending:
        render = sys.modules[_DM_RENDER]
        for name in _BACKEND_NAMES[_DM_RENDER]:
            render.__dict__.pop(name, None)
        _deferred.append(render)
        setattr(render, "__getattr__", _hook(render, _BACKEND_NAMES[_DM_RENDER]))


def requested_backend() -> str:
    """The backend asked for: the user's ``MUJOCO_GL`` (lower case), or ``egl`` when unset."""
    value = os.environ.get(ENV)
    return DEFAULT_BACKEND if value is None else value.lower().strip()


def activate() -> None:
    """Let mujoco and dm_control load OpenGL now, as ``MUJOCO_GL`` says (once per process).

    Sets ``MUJOCO_GL=egl`` if unset, then reloads the modules imported with OpenGL disabled,
    so that their own backend choice runs with the real value. Their own errors (e.g.
    dm_control's ``RuntimeError`` for an unknown value) pass through unchanged.
    """
    global _active
    if _active:
        return
    os.environ.setdefault(ENV, DEFAULT_BACKEND)
    while _deferred:
        module = _deferred[0]
        importlib.reload(module)
        _deferred.pop(0)
        if module.__name__ == _MUJOCO_GL_CONTEXT and "GLContext" in module.__dict__:
            setattr(sys.modules["mujoco"], "GLContext", module.GLContext)
    _active = True
    if requested_backend() == "egl":
        _open_mujoco_egl_display()


def _open_mujoco_egl_display() -> None:
    """Open MuJoCo's EGL display now, before any rendering context exists.

    MuJoCo (``mujoco/egl``) opens its display at its first EGL context and only then registers
    the display's termination at exit; dm_control registers each of its contexts' cleanup at
    exit when it creates the context. Both use the same EGL display. If dm_control's context
    comes first, exit handlers run last-registered first: MuJoCo terminates the display, then
    dm_control's cleanup fails on it and prints three tracebacks. A 16x16 context made and
    freed here registers MuJoCo's termination first, so it runs last. If EGL cannot work, the
    first real render raises its own error (:func:`require_backend` for ours)."""
    try:
        from mujoco.egl import GLContext

        GLContext(16, 16).free()
    except (ImportError, RuntimeError, OSError):
        pass


def _loadable(names: tuple[str, ...]) -> bool:
    for name in names:
        try:
            ctypes.CDLL(name)
            return True
        except OSError:
            continue
    return False


def _diagnose(value: str) -> str | None:
    """Why backend ``value`` cannot work here, or None if it may."""
    if value in _DISABLED:
        return f"{ENV}={value!r} disables rendering"
    if value not in _VALID:
        return f"{ENV}={value!r} is not an OpenGL backend MuJoCo knows (use egl or osmesa)"
    for group in _LIBRARIES.get(value, ()):
        if not _loadable(group):
            return f"{ENV}={value} needs {group[0]}, which cannot be loaded"
    return None


def install_hint() -> str:
    """The sentence naming the Debian packages of each backend."""
    egl = " and ".join(PACKAGES["egl"])
    osm = " and ".join(PACKAGES["osmesa"])
    return (
        f"offscreen rendering needs MUJOCO_GL=egl (the default) with the Debian packages {egl} "
        f"(sudo apt-get install {' '.join(PACKAGES['egl'])}), or MUJOCO_GL=osmesa with {osm} "
        f"(sudo apt-get install {' '.join(PACKAGES['osmesa'])})"
    )


def backend_error(reason: str) -> RenderBackendError:
    """The one documented error: ``no offscreen OpenGL backend works (<reason>); <hint>``."""
    return RenderBackendError(f"no offscreen OpenGL backend works ({reason}); {install_hint()}")


def _context_class(backend: str):
    """MuJoCo's GLContext class for ``backend``, imported directly, so rendering works even
    when ``mujoco`` was imported before this module with ``MUJOCO_GL`` unset."""
    if backend == "egl":
        from mujoco.egl import GLContext
    elif backend == "osmesa":
        from mujoco.osmesa import GLContext
    else:
        from mujoco.rendering.classic.gl_context import GLContext
    return GLContext


def context_class():
    """The GLContext class to render with (after :func:`require_backend`)."""
    require_backend()
    return _context_class(requested_backend())


def require_backend() -> None:
    """Raise :class:`RenderBackendError` unless an offscreen GL context can be made.

    Checks once per process, at the first render: the ``MUJOCO_GL`` value, the backend's
    libraries, then (after :func:`activate`) creates and frees a 16x16 MuJoCo rendering context.
    """
    global _verified
    if _verified:
        return
    backend = requested_backend()
    problem = _diagnose(backend)
    if problem is not None:
        raise backend_error(problem)
    hint = "" if backend in ("egl", "osmesa") else " (an on-screen backend; use MUJOCO_GL=egl)"
    try:
        activate()
        import mujoco

        cls = _context_class(backend)
    except Exception as exc:  # e.g. PyOpenGL failing to load the platform library
        raise backend_error(f"MUJOCO_GL={backend}{hint}: cannot load the backend: {exc}") from exc
    try:
        context = cls(16, 16)
        try:
            context.make_current()
            model = mujoco.MjModel.from_xml_string("<mujoco><worldbody><geom size='1'/></worldbody></mujoco>")
            mujoco.MjrContext(model, mujoco.mjtFontScale.mjFONTSCALE_100.value).free()
        finally:
            context.free()
    except Exception as exc:
        raise backend_error(f"MUJOCO_GL={backend}{hint}: cannot create an OpenGL context: {exc}") from exc
    _verified = True


_import_without_gl()
