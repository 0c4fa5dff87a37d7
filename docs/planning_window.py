"""Draw docs/planning_window.png: which swing times the motors allow, for the planning guide
(docs/guide/planning.md).

    python docs/planning_window.py [OUT.png]

Top: the least envelope slack the collocation planner reaches against the swing time T, for
either hand (``collocation.solve("auto", hand=H).scan``; below zero the swing is inside the
motor envelope), each hand's window of motor-feasible T shaded, the least-effort T starred,
and hand 2's least violation at the paper's T = 0.7 s (``collocation.solve(0.7)``). Below: the
torques U2, U3 of each hand's least-effort swing (hand 1's in the mirrored robot's view, as it
is planned), each against its motor's envelope at that joint's speed.
"""

import sys
from pathlib import Path

from brachiation_mj.atomic import atomic_path
from brachiation_mj.planning import collocation
from brachiation_mj.render.figures import JOINT_COLORS
from brachiation_mj.robot import motor as motor_mod

#: The paper's swing time (s).
PAPER_T = 0.7
#: Each hand's colour in the top panel.
HAND_COLORS = {2: "tab:blue", 1: "tab:red"}
DPI = 100


def slack_panel(ax, solved: dict, paper: collocation.CollocationResult) -> None:
    """The least envelope slack against T for each hand, the windows shaded."""
    for hand, result in solved.items():
        color = HAND_COLORS[hand]
        scan = sorted(result.scan, key=lambda p: p.T)
        ax.plot([p.T for p in scan], [p.slack_nm for p in scan], "o-", color=color, ms=4, label=f"hand {hand}")
        lo, hi = result.window_s
        ax.axvspan(lo, hi, color=color, alpha=0.12)
        best = min(scan, key=lambda p: abs(p.T - result.least_effort_T_s))
        ax.plot(result.least_effort_T_s, best.slack_nm, "*", color=color, ms=13, mec="k", mew=0.6)
        ax.annotate(
            f"window {lo:.3f}-{hi:.3f} s\nleast effort {result.least_effort_T_s:.3f} s",
            (0.5 * (lo + hi), 0.55),
            ha="center",
            fontsize=8,
            color=color,
        )
    ax.plot(PAPER_T, paper.least_violation_nm, "X", color=HAND_COLORS[2], ms=9, mec="k", mew=0.6)
    ax.annotate(
        f"hand 2 at {PAPER_T:g} s:\nleast violation {paper.least_violation_nm:.2f} N m",
        (PAPER_T, paper.least_violation_nm),
        xytext=(8, -6),
        textcoords="offset points",
        fontsize=8,
        va="top",
    )
    ax.axvline(PAPER_T, color="0.4", lw=0.8, ls="--")
    ax.axhline(0.0, color="k", lw=0.8)
    ax.set_xlabel("swing time T (s)")
    ax.set_ylabel("least envelope slack (N m)")
    ax.set_title("Rest-to-rest swings inside the motor envelope (slack below 0), shaded: the window", fontsize=10)
    ax.legend(loc="lower right", fontsize=8)
    ax.set_ylim(-1.1, 1.6)
    ax.grid(alpha=0.3)


def torque_panels(axes, result: collocation.CollocationResult, title: str) -> None:
    """U2 and U3 of one swing against each motor's envelope at its joint's speed."""
    tr = result.trajectory
    for ax, j, joint, name in ((axes[0], 0, 1, "U2"), (axes[1], 1, 2, "U3")):
        lower, upper = motor_mod.torque_limits(tr.qd[:, joint], tr.motor)
        ax.fill_between(tr.t, lower, upper, color="0.9", label="envelope at the joint's speed")
        ax.plot(tr.t, upper, color="0.5", lw=0.8)
        ax.plot(tr.t, lower, color="0.5", lw=0.8)
        ax.plot(tr.t, tr.u[:, j], color=JOINT_COLORS[joint], lw=1.8, label=name)
        ax.set_ylabel(f"{name} (N m)")
        ax.legend(loc="lower center", fontsize=7, ncol=2)
        ax.grid(alpha=0.3)
    axes[0].set_title(title, fontsize=9)
    axes[1].set_xlabel("time (s)")


def main(out: str = str(Path(__file__).with_name("planning_window.png"))) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    solved = {hand: collocation.solve("auto", hand=hand) for hand in (2, 1)}
    paper = collocation.solve(PAPER_T, hand=2)
    fig = plt.figure(figsize=(8.0, 7.6))
    grid = fig.add_gridspec(3, 2, height_ratios=(1.3, 1.0, 1.0))
    slack_panel(fig.add_subplot(grid[0, :]), solved, paper)
    for col, hand in enumerate((2, 1)):
        top = fig.add_subplot(grid[1, col])
        title = f"hand {hand}, least-effort swing, T = {solved[hand].T:.3f} s"
        torque_panels((top, fig.add_subplot(grid[2, col], sharex=top)), solved[hand], title)
    fig.tight_layout()
    with atomic_path(out, suffix=".png") as tmp:
        fig.savefig(tmp, format="png", dpi=DPI)
    plt.close(fig)


if __name__ == "__main__":
    main(*sys.argv[1:])
