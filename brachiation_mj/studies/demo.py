"""The main job on the paper's robot: every stage from the cross-check to the videos.

1. the cross-check table (MuJoCo against eq. 2-9);
2. the paper-method swing at T = 0.7 s and the collocation least-effort swing, with the answer
   to "can these motors make the 0.7 s swing?" (the feasible window of T and the least-effort T);
3. the MuJoCo verification of both with the dcmotor model, and a dm_control episode with the
   reference policy;
4. the figures (Figs. 3 to 7 equivalents), the stick-diagram video of the successful swing
   (recorded live from the dm_control episode) and a realistic video;
5. ``report.md`` and ``report.json`` with every number above.

Everything is written into a temporary directory that replaces ``out_dir`` as a whole at the
end, so a re-run replaces the outputs atomically and an interrupted run leaves the old ones.
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from brachiation_mj.atomic import atomic_directory
from brachiation_mj.checks import Progress
from brachiation_mj.checks import report as report_progress
from brachiation_mj.robot.params import PAPER_MOTOR, PAPER_ROBOT, SWING_TIME

#: Stages in order, for progress reporting.
STAGES: tuple[str, ...] = (
    "cross-check",
    "paper method",
    "collocation",
    "verification",
    "dm_control episode",
    "figures",
    "videos",
    "ladder",
    "report",
)


@dataclass(frozen=True)
class DemoResult:
    """The demo job's report, the folder it wrote, the files in it and the report as Markdown."""

    report: dict[str, Any]
    out_dir: Path
    files: tuple[str, ...]
    markdown: str


def _jsonable(obj: Any) -> Any:
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


def _video_summary(info) -> dict[str, Any]:
    return info.summary() | {"render_wall_time_s": info.render_seconds}


def _track_summary(result) -> dict[str, Any]:
    d = result.to_dict() if hasattr(result, "to_dict") else dict(vars(result))
    return {k: v for k, v in d.items() if not isinstance(v, np.ndarray) and k != "log"}


def run_demo(
    out_dir: str | Path = "outputs",
    *,
    seed: int = 0,
    crosscheck_states: int = 1000,
    video_size: tuple[int, int] = (1280, 720),
    slowmo: float = 4.0,
    progress: Progress | None = None,
    controller: str = "tvlqr",
) -> DemoResult:
    """Run every stage on the paper's robot and write the outputs into ``out_dir``.

    ``progress(done, total, stage)`` is called as each stage starts. Each swing video is
    written in real time and played ``slowmo`` times slower (named
    e.g. ``swing_stick_4x.mp4``; the overlay states the factor): a 0.63 s swing is 38 frames
    at 60 fps in real time, too fast to follow the shoulders."""
    from brachiation_mj.atomic import check_output
    from brachiation_mj.checks import check_number, check_seed

    check_number("slowmo", slowmo, low=1.0, high=100.0)
    seed = check_seed("seed", seed)
    check_output(out_dir, kind="folder", name="out_dir")
    from brachiation_mj import render
    from brachiation_mj.planning import collocation, metrics, paper_method
    from brachiation_mj.render import figures
    from brachiation_mj.sim.verification import track
    from brachiation_mj.studies import crosscheck_equations
    from brachiation_mj.suite import load as load_task
    from brachiation_mj.suite.reference import ReferencePolicy

    timings: dict[str, float] = {}
    report: dict[str, Any] = {"robot": PAPER_ROBOT.to_dict(), "motor": PAPER_MOTOR.to_dict(), "seed": seed}
    out_dir = Path(out_dir)
    start = time.perf_counter()

    def stage(name: str) -> None:
        timings[name] = time.perf_counter()
        report_progress(progress, STAGES.index(name), len(STAGES), name)

    with atomic_directory(out_dir) as tmp:
        # 1. cross-check
        stage("cross-check")
        cc = crosscheck_equations.run(states=crosscheck_states, seed=seed)
        table = crosscheck_equations.format_table(cc)
        (tmp / "crosscheck.txt").write_text(table + "\n")
        report["crosscheck"] = cc.to_dict()

        # 2. the two planners
        stage("paper method")
        paper = paper_method.find(T=SWING_TIME, seed=seed)
        paper.trajectory.save(tmp / "paper.npz")
        paper.trajectory.save_csv(tmp / "paper.csv")
        report["paper_method"] = paper.summary()

        stage("collocation")
        at_07 = collocation.solve(T=SWING_TIME, seed=seed)
        auto = collocation.solve(T="auto", seed=seed)
        least = auto if auto.feasible else at_07
        at_07.trajectory.save(tmp / "collocation_T0.7.npz")
        auto.trajectory.save(tmp / "least_effort.npz")
        auto.trajectory.save_csv(tmp / "least_effort.csv")
        report["collocation_T0.7"] = at_07.to_dict()
        report["collocation_auto"] = auto.to_dict()
        e1, e2 = metrics.score(least.trajectory)
        report["collocation_auto"]["E1"], report["collocation_auto"]["E2"] = e1, e2
        continuation, path = (
            collocation.violation_by_continuation(auto, SWING_TIME)
            if auto.feasible and not at_07.feasible
            else (None, ())
        )
        report["feasibility_0.7s"] = {
            "feasible": bool(at_07.feasible),
            "envelope_margin_min_nm": at_07.envelope_margin_min_nm,
            "least_violation_nm": at_07.least_violation_nm,
            # the evidence: the least slack from each starting guess, solved here (the fixed-T
            # answer at 0.7 s is the problem's shipped one)
            "cold_start_guesses": collocation.least_violation(SWING_TIME, seed=seed, continuation=False)[1],
            "least_violation_by_continuation_nm": continuation,
            "continuation_path": [{"T": p.T, "slack_nm": p.slack_nm, "status": p.status} for p in path],
            "effort": at_07.effort_n2m2s,
            "window_s": list(window) if (window := getattr(auto, "window_s", None)) else None,
            "least_effort_T_s": auto.T,
            "least_effort": auto.effort_n2m2s,
        }

        # 3. verification in MuJoCo with the dcmotor model, and the dm_control episode
        stage("verification")
        report["controller"] = controller  # tvlqr (default) or pd, for every tracked swing
        report["track_least_effort"] = _track_summary(track(least.trajectory, controller=controller))
        report["track_paper"] = _track_summary(track(paper.trajectory, controller=controller))
        if at_07.feasible and least is not at_07:
            report["track_collocation_T0.7"] = _track_summary(track(at_07.trajectory, controller=controller))

        stage("dm_control episode")
        env = load_task("brachiation", "swing_grasp_exact")
        policy = ReferencePolicy(env.physics, least.trajectory, controller)
        recorder = render.FrameRecorder(options=render.VideoOptions(width=video_size[0], height=video_size[1]))
        time_step = env.reset()
        recorder.record(env.physics)
        while not time_step.last():
            time_step = env.step(policy(time_step))
            recorder.record(env.physics)
        outcome = env.task.outcome
        report["episode"] = {
            "task": "swing_grasp_exact",
            "trajectory": "least_effort.npz",
            "status": outcome.status,
            "grasped": bool(outcome.grasped),
            "time_s": outcome.time_s,
            "bar": outcome.bar,
            "impact_speed_mps": outcome.impact_speed_mps,
            "message": outcome.message,
        }

        # 4. figures and videos
        stage("figures")
        fig_files = [p.name for p in figures.save_figures(least.trajectory, tmp, prefix="least_effort_")]
        fig_files += [p.name for p in figures.save_figures(paper.trajectory, tmp, prefix="paper_")]
        report["figures"] = fig_files

        stage("videos")
        videos: dict[str, Any] = {}
        speeds = (1.0, slowmo) if slowmo != 1 else (1.0,)
        for factor in speeds:
            info = recorder.write(render.slowmo_name(tmp / "swing_stick.mp4", factor), slowmo=factor)
            videos[info.path.name] = _video_summary(info) | {"slowmo": factor}
        recorder.write_stick_diagram(tmp / "stick_diagram.png")
        info = render.render_trajectory(
            least.trajectory,
            tmp / "swing_stick.gif",
            render.VideoOptions(width=480, height=270, slowmo=2.0),
        )
        videos["swing_stick.gif"] = _video_summary(info) | {"slowmo": 2.0}
        for factor in speeds:
            info = render.render_trajectory(
                least.trajectory,
                render.slowmo_name(tmp / "swing_realistic.mp4", factor),
                render.VideoOptions(style="realistic", width=640, height=360, shadows=False, slowmo=factor),
            )
            videos[info.path.name] = _video_summary(info) | {"slowmo": factor}
        report["videos"] = videos

        # 5. the ladder: 20 swings hand over hand (the gait; hand 2's plan is the swing above)
        stage("ladder")
        from brachiation_mj.sim import gait, swing_plans

        if auto.feasible:
            swing_plans.remember_plan(2, auto)
        from brachiation_mj.render import ladder_video

        ladder_recorder = ladder_video.LadderRecorder()
        lad = gait.run_gait(22, seed=seed, frame_callback=ladder_recorder, controller=controller)
        report["ladder"] = lad.to_dict()
        (tmp / "ladder.json").write_text(json.dumps(_jsonable(report["ladder"]), indent=2) + "\n")
        # its video: the stick style following the robot, 2x slow motion, 960x540 at 30 fps
        assert ladder_recorder.recording is not None  # run_gait called it at each step
        info = ladder_video.render_ladder(
            ladder_recorder.recording,
            render.slowmo_name(tmp / "ladder.mp4", ladder_video.DEFAULT_SLOWMO),
            ladder_video.LadderVideoOptions(),
        )
        videos[info.path.name] = _video_summary(info) | {"slowmo": ladder_video.DEFAULT_SLOWMO}

        # 6. the report
        stage("report")
        names = list(STAGES)
        marks = [timings[n] for n in names if n in timings] + [time.perf_counter()]
        report["stage_wall_time_s"] = {n: marks[i + 1] - marks[i] for i, n in enumerate(names) if n in timings}
        report["wall_time_s"] = time.perf_counter() - start
        report = _jsonable(report)
        markdown = format_report(report, table)
        (tmp / "report.json").write_text(json.dumps(report, indent=2) + "\n")
        (tmp / "report.md").write_text(markdown)
        files = tuple(sorted(p.name for p in tmp.iterdir()))
    return DemoResult(report=report, out_dir=out_dir, files=files, markdown=markdown)


def _fmt(x: Any, spec: str = ".4g") -> str:
    if x is None:
        return "n/a"
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, (int, float)):
        return format(x, spec)
    return str(x)


def format_report(report: dict[str, Any], crosscheck_table: str) -> str:
    """``report.md``: every figure of the run, readable."""
    f = report["feasibility_0.7s"]
    pm = report["paper_method"]
    ca = report["collocation_auto"]
    c7 = report["collocation_T0.7"]
    tl, tp = report["track_least_effort"], report["track_paper"]
    ep = report["episode"]
    window = f.get("window_s")
    lines = [
        "# brachiation_mj demo report",
        "",
        "The paper's robot (Table 2) and motors (Table 3). SI units; angles in degrees only where marked.",
        "",
        "## 1. Cross-check: MuJoCo against eq. 2-9",
        "",
        "```",
        crosscheck_table,
        "```",
        "",
        "## 2. Can these motors make the 0.7 s swing?",
        "",
        (
            f"**Yes.** A motor-feasible swing exists at T = 0.7 s (least effort "
            f"{_fmt(f['effort'])} N^2 m^2 s, envelope margin {_fmt(f['envelope_margin_min_nm'])} N m)."
            if f["feasible"]
            else f"**No.** No motor-feasible swing was found at T = 0.7 s: the least envelope violation "
            f"reached is {_fmt(f['least_violation_nm'])} N m from {len(f['cold_start_guesses'])} cold "
            f"starting guesses, and {_fmt(f.get('least_violation_by_continuation_nm'))} N m by "
            f"continuation in T from the least-effort swing (the stall torque is 1.784 N m). "
            f"These are measured at the collocation points the optimizer constrains; the same swing "
            f"resampled to DT dips to {_fmt(f['envelope_margin_min_nm'])} N m between them (the table's "
            f"envelope margin)."
        ),
        "",
    ]
    if f.get("cold_start_guesses"):
        lines += ["| starting guess (T = 0.7 s) | least envelope slack (N m) | IPOPT status |", "|---|---|---|"]
        lines += [f"| {g['guess']} | {_fmt(g['slack_nm'])} | {g['status']} |" for g in f["cold_start_guesses"]]
        lines += [""]
    if f.get("continuation_path"):
        lines += [
            "Continuation from the least-effort swing (slack <= 0: motor-feasible):",
            "",
            "| T (s) | least envelope slack (N m) |",
            "|---|---|",
        ]
        lines += [f"| {p['T']:.4f} | {_fmt(p['slack_nm'])} |" for p in f["continuation_path"]]
        lines += [""]
    lines += [
        f"- Feasible window of T: {f'{window[0]:.4f} s to {window[1]:.4f} s' if window else 'n/a'}",
        f"- Least-effort T: {_fmt(f['least_effort_T_s'])} s, effort {_fmt(f['least_effort'])} N^2 m^2 s",
        "",
        "| swing | T (s) | inside envelope | min envelope margin (N m) | effort (N^2 m^2 s) "
        "| theta1 end error (rad) | max end speed (rad/s) | E1 | E2 |",
        "|---|---|---|---|---|---|---|---|---|",
        f"| paper method | {_fmt(pm['T'])} | {_fmt(pm['feasible'])} | {_fmt(pm['envelope_margin_min_nm'])} | "
        f"{_fmt(pm['effort'])} | {_fmt(pm['theta1_end_error_rad'])} | {_fmt(pm['end_velocity_max_abs'])} | "
        f"{_fmt(pm['E1'])} | {_fmt(pm['E2'])} |",
        f"| collocation, T = 0.7 s | {_fmt(c7['T'])} | {_fmt(c7['feasible'])} | {_fmt(c7['envelope_margin_min_nm'])} | "
        f"{_fmt(c7['effort'])} | {_fmt(c7['theta1_end_error_rad'])} | {_fmt(c7['end_velocity_max_abs'])} | | |",
        f"| collocation, least-effort T | {_fmt(ca['T'])} | {_fmt(ca['feasible'])} | "
        f"{_fmt(ca['envelope_margin_min_nm'])} | "
        f"{_fmt(ca['effort'])} | {_fmt(ca['theta1_end_error_rad'])} | {_fmt(ca['end_velocity_max_abs'])} | "
        f"{_fmt(ca.get('E1'))} | {_fmt(ca.get('E2'))} |",
        "",
        f"## 3. Verification in MuJoCo (dcmotor model, {_controller_name(report.get('controller', 'tvlqr'))})",
        "",
        "| trajectory | hook2 to bar_target at T (mm) | hook2 speed at T (m/s) |",
        "|---|---|---|",
        f"| least effort | {_fmt(1e3 * tl['hook2_distance_m'], '.3f')} | {_fmt(tl['hook2_speed_mps'], '.4f')} |",
        f"| paper method | {_fmt(1e3 * tp['hook2_distance_m'], '.3f')} | {_fmt(tp['hook2_speed_mps'], '.4f')} |",
        "",
        f"dm_control `{ep['task']}` with the reference policy on the least-effort swing: "
        f"**{ep['status']}**"
        + (
            f" at t = {_fmt(ep['time_s'], '.3f')} s on {ep['bar']}, impact speed "
            f"{_fmt(ep['impact_speed_mps'], '.4f')} m/s."
            if ep["grasped"]
            else f" ({ep['message']})."
        ),
        "",
        "## 4. Figures and videos",
        "",
    ]
    lines += [f"- `{name}`" for name in report["figures"]]
    lines += [f"- `{name}`" for name in report["videos"]]
    lines += ["- `stick_diagram.png`", ""]
    if report.get("ladder"):
        lines += format_ladder(report["ladder"])
    lines += ["## Wall time", ""]
    lines += [f"- {k}: {v:.2f} s" for k, v in report["stage_wall_time_s"].items()]
    lines += [f"- total: {report['wall_time_s']:.2f} s", ""]
    return "\n".join(lines)


def _controller_name(kind: str) -> str:
    """How the report names a tracking controller."""
    return {"pd": "feed-forward + PD", "tvlqr": "TVLQR on the full state"}.get(kind, kind)


def format_ladder(lad: dict[str, Any]) -> list[str]:
    """The report's ladder section: the outcome, the cost of transport and one row per swing."""
    lines: list[str] = []
    lines += [
        f"## 5. Brachiating a ladder ({lad['bars']} bars, {lad['bars'] - 2} swings, "
        f"{_controller_name(lad.get('controller', 'tvlqr'))})",
        "",
        f"**{lad['status']}**: {lad['swings_completed']} swings ({lad['message']}). Cost of transport "
        f"E/(m g d) {_fmt(lad['cost_of_transport'], '.3f')} (electrical, dwells included; positive "
        f"mechanical work {_fmt(lad['mechanical_cost_of_transport'], '.3f')}); hardware: RicMonk 0.276, "
        f"AcroMonk 0.336. {_fmt(lad['sim_time_s'], '.2f')} s simulated, "
        f"{_fmt(lad['real_time_factor'], '.1f')}x real time without planning.",
        "",
        "| # | hand | bars | gap (m) | T (s) | grasp (s) | impact (m/s) | energy (J) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for i, sw in enumerate(lad["swings"]):
        lines.append(
            f"| {i} | {sw['hand']} | {sw['from_bar']} -> {sw['to_bar']} | "
            f"{_fmt(sw['spacing_m'], '.4f')} | {_fmt(sw['T'], '.3f')} | "
            f"{_fmt(sw['grasp_time_s'], '.3f')} | {_fmt(sw['impact_speed_mps'], '.3f')} | "
            f"{_fmt(sw['energy_j'], '.3f')} |"
        )
    lines += [""]
    return lines
