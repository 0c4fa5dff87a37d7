"""Pictures of the feasibility atlas (matplotlib, Agg, PNG, written atomically).

For each hand, the T x spacing map at the level bars, gear and payload nearest the paper's: the
feasible region shaded by its least effort (log scale), the window edges (the boundary of
the feasible region), the least-effort ridge (for each spacing, the T of least effort), the
paper's point (T = 0.7 s, X = 0.249 m) and the hand's least-effort point; its caption
(:data:`MAP_CAPTION`) says what each colour means, grey included. Where the grid has
several gears or payloads, a line plot each: the feasible T window (its shortest and longest
T) and the least effort against the gear ratio or payload, at the spacing nearest the paper's.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.colors import LogNorm  # noqa: E402

from brachiation_mj.render.figure_files import save_figure  # noqa: E402
from brachiation_mj.robot.params import PAPER_MOTOR, PAPER_ROBOT, SWING_TIME, bar_spacing  # noqa: E402

#: Sizes (width, height) in inches of a hand's T x spacing map and of the gear/payload plots.
MAP_SIZE_IN: tuple[float, float] = (7.5, 6.5)
SWEEP_SIZE_IN: tuple[float, float] = (7.0, 6.0)

#: The caption under each hand's T x spacing map.
MAP_CAPTION: str = (
    "Coloured: a motor-feasible swing exists (its least effort): the torques at every played 2 ms sample\n"
    "inside the motor envelope, the bars cleared. Grey: no such swing was found there (solved from its\n"
    "neighbours along T and the problem's branch, and, next to a coloured point or inside the window, by\n"
    "the fixed-T solve's own starts), or no hanging posture reaches the gap. Red: not computed. Black line:\n"
    "the edge of the feasible region."
)
#: The caption under the gear and payload plots.
SWEEP_CAPTION: str = (
    "Shaded: from the shortest to the longest T with a motor-feasible swing (the verdict of the maps);\n"
    "no band: none at that value."
)


def base_index(ds: Any) -> tuple[int, int, int]:
    """Indices of (height, gear, payload) nearest the paper's robot: level bars, its gear, no payload."""
    return (
        int(np.argmin(np.abs(ds["height"].values))),
        int(np.argmin(np.abs(ds["gear"].values - PAPER_MOTOR.gear_ratio))),
        int(np.argmin(np.abs(ds["payload"].values))),
    )


def _least_effort_point(T: np.ndarray, X: np.ndarray, effort: np.ndarray) -> tuple[float, float] | None:
    if not np.any(np.isfinite(effort)):
        return None
    i, j = np.unravel_index(np.nanargmin(effort), effort.shape)
    return float(T[i]), float(X[j])


def summarize(ds: Any) -> dict[str, Any]:
    """Per hand (at :func:`base_index`): the least-effort point and, at the spacing
    nearest the paper's, the feasible T window. Plain numbers for reports and JSON."""
    X0 = bar_spacing(PAPER_ROBOT)
    T = ds["T"].values
    X = ds["spacing"].values
    jx = int(np.argmin(np.abs(X - X0)))
    iz, ig, ip = base_index(ds)
    out: dict[str, Any] = {
        "paper_spacing_m": float(X[jx]),
        "height_m": float(ds["height"].values[iz]),
        "gear": float(ds["gear"].values[ig]),
        "payload_kg": float(ds["payload"].values[ip]),
        "hands": {},
    }
    for ih, hand in enumerate(ds["hand"].values):
        feas = ds["feasible"].values[ih, :, :, iz, ig, ip] & ds["done"].values[ih, :, :, iz, ig, ip]
        effort = np.where(feas, ds["effort"].values[ih, :, :, iz, ig, ip], np.nan)
        best = _least_effort_point(T, X, effort)
        col = feas[:, jx]
        window = (float(T[col].min()), float(T[col].max())) if col.any() else None
        it07 = int(np.argmin(np.abs(T - SWING_TIME)))
        spacings_ok = X[feas.any(axis=0)]
        out["hands"][int(hand)] = {
            "least_effort_T_s": None if best is None else best[0],
            "least_effort_spacing_m": None if best is None else best[1],
            "least_effort_n2m2s": None if best is None else float(np.nanmin(effort)),
            "window_at_paper_spacing_s": window,
            "feasible_at_paper_point": bool(feas[it07, jx]) if abs(T[it07] - SWING_TIME) < 1e-9 else None,
            "spacing_range_m": (float(spacings_ok.min()), float(spacings_ok.max())) if spacings_ok.size else None,
            "points_done": int(ds["done"].values[ih, :, :, iz, ig, ip].sum()),
            "points_feasible": int(feas.sum()),
        }
    return out


def draw_atlas(ds: Any, out_dir: str | Path) -> list[Path]:
    """Write ``atlas_hand<N>.png`` per hand and, where swept, ``atlas_gear.png`` / ``atlas_payload.png``."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    T = ds["T"].values
    X = ds["spacing"].values
    X0 = bar_spacing(PAPER_ROBOT)
    paths = []
    feas_all = ds["feasible"].values & ds["done"].values
    eff_all = np.where(feas_all, ds["effort"].values, np.nan)
    finite = eff_all[np.isfinite(eff_all) & (eff_all > 0)]
    norm = LogNorm(vmin=float(finite.min()), vmax=float(finite.max())) if finite.size else None
    iz, ig, ip = base_index(ds)
    for ih, hand in enumerate(ds["hand"].values):
        feas = feas_all[ih, :, :, iz, ig, ip]
        effort = eff_all[ih, :, :, iz, ig, ip]
        done = ds["done"].values[ih, :, :, iz, ig, ip]
        fig, ax = plt.subplots(figsize=MAP_SIZE_IN)
        if norm is not None and np.any(feas):
            mesh = ax.pcolormesh(T, X, np.where(feas, effort, np.nan).T, shading="nearest", cmap="viridis", norm=norm)
            fig.colorbar(mesh, ax=ax, label=r"least effort $\int U_2^2 + U_3^2\,dt$ (N² m² s)")
        ax.pcolormesh(
            T, X, np.where(done & ~feas, 1.0, np.nan).T, shading="nearest", cmap="Greys", vmin=0, vmax=3, alpha=0.6
        )
        if np.any(~done):
            ax.pcolormesh(
                T, X, np.where(~done, 1.0, np.nan).T, shading="nearest", cmap="Reds", vmin=0, vmax=2, alpha=0.4
            )
        if feas.any() and (~feas).any() and len(T) > 1 and len(X) > 1:
            ax.contour(T, X, feas.T.astype(float), levels=[0.5], colors="k", linewidths=1.2)
        ridge_T = [
            T[np.nanargmin(effort[:, j])] if np.any(np.isfinite(effort[:, j])) else np.nan for j in range(len(X))
        ]
        ax.plot(ridge_T, X, "w--", lw=1.2, label="least-effort T per spacing")
        ax.plot([SWING_TIME], [X0], "r*", ms=14, label="the paper's point (0.7 s, 0.249 m)")
        best = _least_effort_point(T, X, effort)
        if best is not None:
            ax.plot([best[0]], [best[1]], "wo", mec="k", ms=9, label=f"least effort ({best[0]:.3f} s, {best[1]:.3f} m)")
        ax.set_xlabel("swing time T (s)")
        ax.set_ylabel("bar spacing (m)")
        ax.set_title(f"Hand {int(hand)}: motor-feasible swings (grey: none found; line: window edge)", fontsize=10)
        ax.legend(loc="upper left", fontsize=8)
        fig.subplots_adjust(bottom=0.25)
        fig.text(0.02, 0.015, MAP_CAPTION, fontsize=7, va="bottom", ha="left")
        paths.append(save_figure(fig, out / f"atlas_hand{int(hand)}.png"))
    jx = int(np.argmin(np.abs(X - X0)))
    for axis in ("gear", "payload"):
        values = ds[axis].values
        if len(values) < 2:
            continue
        fig, (a1, a2) = plt.subplots(2, 1, figsize=SWEEP_SIZE_IN, sharex=True)
        for ih, hand in enumerate(ds["hand"].values):
            sel: list[int | slice] = [slice(None)] * 6
            sel[0], sel[2], sel[3] = ih, jx, iz
            sel[4 if axis == "gear" else 5] = slice(None)
            sel[5 if axis == "gear" else 4] = ip if axis == "gear" else ig
            feas = feas_all[tuple(sel)]  # (T, values)
            eff = eff_all[tuple(sel)]
            lo = [T[feas[:, k]].min() if feas[:, k].any() else np.nan for k in range(len(values))]
            hi = [T[feas[:, k]].max() if feas[:, k].any() else np.nan for k in range(len(values))]
            a1.fill_between(values, lo, hi, alpha=0.3, label=f"hand {int(hand)} feasible T")
            a2.plot(
                values,
                [np.nanmin(eff[:, k]) if np.any(np.isfinite(eff[:, k])) else np.nan for k in range(len(values))],
                "o-",
                label=f"hand {int(hand)}",
            )
        a1.set_ylabel("T (s)")
        a1.legend(fontsize=8)
        a2.set_ylabel("least effort (N² m² s)")
        a2.set_xlabel("gear ratio" if axis == "gear" else "payload at the body's tip (kg)")
        a2.legend(fontsize=8)
        a1.set_title(f"Against the {axis}, at spacing {X[jx]:.3f} m")
        fig.subplots_adjust(bottom=0.16)
        fig.text(0.02, 0.015, SWEEP_CAPTION, fontsize=7, va="bottom", ha="left")
        paths.append(save_figure(fig, out / f"atlas_{axis}.png"))
    return paths
