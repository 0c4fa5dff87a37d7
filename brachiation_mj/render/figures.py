"""Figures like the paper's Figs. 3 to 7 for any Trajectory (matplotlib, Agg, PNG).

Fig. 3 torques U2, U3 with each motor's envelope at its own joint speed (time-varying
limits), Figs. 4-6 angles, angular velocities and accelerations (in degrees for reading),
Fig. 7 the stick diagram of the swing with the three bars. Files are written atomically.
matplotlib is imported when a figure is drawn: :func:`save_figures_cached` copies the figures
of a swing drawn before (the figure cache, keyed by the swing's plan key and the code that
draws and writes them) without importing it.
"""

from __future__ import annotations

import hashlib
import shutil
from importlib import metadata
from pathlib import Path

import numpy as np

from brachiation_mj.atomic import atomic_path, cache_dir, cache_entry
from brachiation_mj.errors import ParameterError
from brachiation_mj.mjcf.ladder import bar_position_dict
from brachiation_mj.planning.trajectory import Trajectory
from brachiation_mj.render import figure_files
from brachiation_mj.render.figure_files import DPI, pyplot, save_figure
from brachiation_mj.robot import kinematics
from brachiation_mj.robot import motor as motor_mod
from brachiation_mj.robot.params import BAR_RADIUS

#: Sizes (width, height) in inches of Fig. 3, of Figs. 4-6 and of Fig. 7.
TORQUES_SIZE_IN: tuple[float, float] = (7.5, 6.0)
SERIES_SIZE_IN: tuple[float, float] = (7.5, 4.5)
STICK_SIZE_IN: tuple[float, float] = (7.5, 5.5)
#: Time between two drawn postures of the stick diagram (s).
STICK_INTERVAL = 0.05
_LABELS = (r"$\theta_1$ (link 1, hook)", r"$\theta_2$ (link 2, reaching arm)", r"$\theta_3$ (link 3, body)")
#: The colour of each joint's curves (theta1, theta2, theta3; U2 and U3 in their joints' colours).
JOINT_COLORS: tuple[str, str, str] = ("tab:blue", "tab:orange", "tab:green")


#: The figures' file names (after the prefix), in the order :func:`save_figures` writes them.
FIGURE_NAMES: tuple[str, ...] = (
    "fig3_torques.png",
    "fig4_angles.png",
    "fig5_velocities.png",
    "fig6_accelerations.png",
    "fig7_stick.png",
)


def _title(tr: Trajectory, what: str) -> str:
    return f"{what}: method {tr.method}, T = {tr.T:.3f} s"


def _torques(tr: Trajectory, path: Path) -> Path:
    plt = pyplot()
    fig, axes = plt.subplots(2, 1, figsize=TORQUES_SIZE_IN, sharex=True)
    for ax, j, name, joint in ((axes[0], 0, "U2 (link 2 motor)", 1), (axes[1], 1, "U3 (link 3 motor)", 2)):
        lower, upper = motor_mod.torque_limits(tr.qd[:, joint], tr.motor)
        ax.fill_between(tr.t, lower, upper, color="0.9", label="motor envelope at its speed")
        ax.plot(tr.t, upper, color="0.5", lw=0.8)
        ax.plot(tr.t, lower, color="0.5", lw=0.8)
        ax.plot(tr.t, tr.u[:, j], color=JOINT_COLORS[joint], lw=1.8, label=name)
        outside = motor_mod.envelope_margin(tr.u[:, j], tr.qd[:, joint], tr.motor) < 0
        if np.any(outside):
            ax.plot(tr.t[outside], tr.u[outside, j], "r.", ms=3, label="outside the envelope")
        ax.axhline(0.0, color="k", lw=0.5)
        ax.set_ylabel("torque (N·m)")
        ax.legend(loc="upper right", fontsize=8)
        ax.grid(alpha=0.3)
    axes[0].set_title(_title(tr, "Fig. 3 torques"))
    axes[1].set_xlabel("time (s)")
    fig.tight_layout()
    return save_figure(fig, path)


def _series(tr: Trajectory, data: np.ndarray, ylabel: str, what: str, path: Path) -> Path:
    plt = pyplot()
    fig, ax = plt.subplots(figsize=SERIES_SIZE_IN)
    for i in range(3):
        ax.plot(tr.t, np.degrees(data[:, i]), color=JOINT_COLORS[i], lw=1.8, label=_LABELS[i])
    ax.axhline(0.0, color="k", lw=0.5)
    ax.set_xlabel("time (s)")
    ax.set_ylabel(ylabel)
    ax.set_title(_title(tr, what))
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    return save_figure(fig, path)


def _stick(tr: Trajectory, path: Path) -> Path:
    robot = tr.robot
    bars = bar_position_dict(robot=robot)  # the swing scene's bars, as the model places them
    n_draw = max(2, int(round(tr.T / STICK_INTERVAL)) + 1)
    times = np.linspace(0.0, tr.T, n_draw)
    idx = np.unique(np.searchsorted(tr.t, times - 1e-9).clip(0, tr.t.size - 1))
    pts = kinematics.link_points(tr.q[idx], robot)
    plt = pyplot()
    from matplotlib.patches import Circle

    fig, ax = plt.subplots(figsize=STICK_SIZE_IN)
    cmap = plt.get_cmap("viridis")
    for n, i in enumerate(idx):
        col = cmap(n / max(1, len(idx) - 1))
        s = pts["shoulder"][n]
        for a, b, lw in ((pts["hook1"][n], s, 2.0), (s, pts["hook2"][n], 1.4), (s, pts["torso_tip"][n], 2.6)):
            ax.plot([a[0], b[0]], [a[1], b[1]], color=col, lw=lw, solid_capstyle="round")
        ax.plot(*s, "o", color=col, ms=3)
    hook2 = kinematics.hook2(tr.q, robot)
    ax.plot(hook2[:, 0], hook2[:, 1], "k--", lw=0.8, label="hook 2 path")
    for name, (xb, zb) in bars.items():
        ax.add_patch(Circle((xb, zb), BAR_RADIUS, color="k"))
        ax.annotate(name, (xb, zb), xytext=(0, 8), textcoords="offset points", ha="center", fontsize=8)
    sm = plt.cm.ScalarMappable(cmap=cmap, norm=plt.Normalize(0.0, tr.T))
    fig.colorbar(sm, ax=ax, label="time (s)", shrink=0.8)
    ax.set_aspect("equal")
    ax.set_xlabel("x, forward (m)")
    ax.set_ylabel("z, up (m)")
    ax.set_title(
        _title(tr, f"Fig. 7 stick diagram every {STICK_INTERVAL:g} s")
        + "\nlink 1 (medium), link 2 (thin), link 3 body (thick)",
        fontsize=10,
    )
    ax.legend(loc="lower right", fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    return save_figure(fig, path)


def save_figures(trajectory: Trajectory, out_dir: str | Path, prefix: str = "") -> list[Path]:
    """Write Figs. 3-7 as PNG files into ``out_dir``; returns their paths in order."""
    if not isinstance(trajectory, Trajectory):
        raise ParameterError(f"save_figures needs a Trajectory, got {type(trajectory).__name__}")
    if not isinstance(prefix, str) or any(c in prefix for c in "/\\"):
        raise ParameterError(f"prefix must be a file-name prefix without separators, got {prefix!r}")
    out = Path(out_dir)
    tr = trajectory
    torques, angles, velocities, accelerations, stick = (out / f"{prefix}{name}" for name in FIGURE_NAMES)
    paths = [
        _torques(tr, torques),
        _series(tr, tr.q, "angle (deg)", "Fig. 4 joint angles", angles),
        _series(tr, tr.qd, "angular velocity (deg/s)", "Fig. 5 angular velocities", velocities),
        _series(tr, tr.qdd, "angular acceleration (deg/s²)", "Fig. 6 angular accelerations", accelerations),
        _stick(tr, stick),
    ]
    return paths


def figures_key(plan_key: str) -> str:
    """The figure cache's key of the figures of the swing filed under ``plan_key`` (a
    :mod:`brachiation_mj.planning.plan_cache` key): a SHA-256 (hex, 32) of it, the source of
    this module and of :mod:`~brachiation_mj.render.figure_files` (how they are written), and
    matplotlib's version."""
    h = hashlib.sha256(str(plan_key).encode())
    h.update(Path(__file__).read_bytes())
    h.update(Path(figure_files.__file__).read_bytes())
    h.update(metadata.version("matplotlib").encode())
    return h.hexdigest()[:32]


def save_figures_cached(trajectory: Trajectory, out_dir: str | Path, plan_key: str) -> list[Path]:
    """:func:`save_figures` (no prefix) for the swing filed under ``plan_key``, copied from the
    figure cache (``cache_dir("figures")``, :func:`figures_key`) where they were drawn before,
    else drawn and kept there (atomically). The files are the ones :func:`save_figures` writes."""
    entry = cache_dir("figures") / figures_key(plan_key)
    out = Path(out_dir)
    if all((entry / name).is_file() for name in FIGURE_NAMES):
        paths = []
        for name in FIGURE_NAMES:
            with atomic_path(out / name, suffix=".png") as tmp:
                shutil.copyfile(entry / name, tmp)
            paths.append(out / name)
        return paths
    paths = save_figures(trajectory, out)
    with cache_entry(entry) as tmp:
        for path in paths:
            shutil.copyfile(path, tmp / path.name)
    return paths


__all__ = [
    "DPI",
    "FIGURE_NAMES",
    "JOINT_COLORS",
    "SERIES_SIZE_IN",
    "STICK_INTERVAL",
    "STICK_SIZE_IN",
    "TORQUES_SIZE_IN",
    "figures_key",
    "save_figures",
    "save_figures_cached",
]
