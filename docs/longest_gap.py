"""Draw docs/longest_gap.png: the swing of the ladder's gap and the swing of the longest gap,
for the longest-gap guide (docs/guide/gaps.md).

    python docs/longest_gap.py [OUT.png]

Hand 2, bars level. Left: the least-effort swing at the ladder's spacing X0
(``collocation.solve("auto")``); right: the swing at the longest spacing the continuation keeps
motor-feasible (``longest_gap.longest_gap(hand=2)``, the same search as ``brachiation-mj gap
--hand 2``, about a minute), with the geometric limit beyond which no hanging posture reaches
the front bar. Each stick diagram draws the robot every 0.05 s, coloured by time, and hook 2's
path; both are at the same scale.
"""

import sys
from pathlib import Path

import numpy as np

from brachiation_mj.atomic import atomic_path
from brachiation_mj.planning import collocation
from brachiation_mj.robot import kinematics
from brachiation_mj.robot.params import BAR_RADIUS
from brachiation_mj.studies import longest_gap

#: Time between two drawn postures (s).
INTERVAL_S = 0.05
DPI = 100


def stick(ax, result, title: str, plt) -> None:
    """One swing's stick diagram with its three bars."""
    from matplotlib.patches import Circle

    tr = result.trajectory
    gap = tr.info["gap"]
    times = np.linspace(0.0, tr.T, max(2, int(round(tr.T / INTERVAL_S)) + 1))
    idx = np.unique(np.searchsorted(tr.t, times - 1e-9).clip(0, tr.t.size - 1))
    pts = kinematics.link_points(tr.q[idx], tr.robot)
    cmap = plt.get_cmap("viridis")
    for n in range(idx.size):
        col = cmap(n / max(1, idx.size - 1))
        s = pts["shoulder"][n]
        for a, b, lw in ((pts["hook1"][n], s, 2.0), (s, pts["hook2"][n], 1.4), (s, pts["torso_tip"][n], 2.6)):
            ax.plot([a[0], b[0]], [a[1], b[1]], color=col, lw=lw, solid_capstyle="round")
    hook2 = kinematics.hook2(tr.q, tr.robot)
    ax.plot(hook2[:, 0], hook2[:, 1], "k--", lw=0.8, label="hook 2 path")
    bars = (
        (-gap["spacing_rear_m"], gap["height_rear_m"]),
        (0.0, 0.0),
        (gap["spacing_front_m"], gap["height_front_m"]),
    )
    for xb, zb in bars:
        ax.add_patch(Circle((xb, zb), BAR_RADIUS, color="k"))
    ax.set_title(
        f"{title}\nspacing {gap['spacing_front_m']:.3f} m, T = {tr.T:.3f} s\n"
        f"effort {result.effort_n2m2s:.3g} N$^2$ m$^2$ s",
        fontsize=9,
    )
    ax.set_aspect("equal")
    ax.set_xlabel("x, forward (m)")
    ax.grid(alpha=0.3)


def main(out: str = str(Path(__file__).with_name("longest_gap.png"))) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    regular = collocation.solve("auto", hand=2)
    longest = longest_gap.longest_gap(hand=2)
    fig, axes = plt.subplots(1, 2, figsize=(10.0, 4.6), sharey=True, width_ratios=(0.62, 1.0))
    stick(axes[0], regular, "the ladder's gap X0", plt)
    stick(axes[1], longest.result, "the longest gap by continuation", plt)
    limit = longest.geometric_limit_m
    axes[1].axvline(limit, color="tab:red", lw=1.0, ls=":")
    axes[1].annotate(
        f"geometric limit {limit:.3f} m",
        (limit, -0.5),
        xytext=(-4, 0),
        textcoords="offset points",
        ha="right",
        fontsize=8,
        color="tab:red",
    )
    axes[0].set_ylabel("z, up (m)")
    axes[1].legend(loc="lower left", fontsize=8)
    sm = plt.cm.ScalarMappable(cmap=plt.get_cmap("viridis"), norm=plt.Normalize(0.0, 1.0))
    fig.colorbar(sm, ax=axes, label="time / T", shrink=0.8)
    with atomic_path(out, suffix=".png") as tmp:
        fig.savefig(tmp, format="png", dpi=DPI, bbox_inches="tight")
    plt.close(fig)


if __name__ == "__main__":
    main(*sys.argv[1:])
