"""``brachiation-mj ladder``: brachiate a ladder hand over hand with the gait and report each swing."""

from __future__ import annotations

import argparse
import json
import sys
from typing import TYPE_CHECKING

from brachiation_mj.cli.controller_option import add_controller_option
from brachiation_mj.cli.plant_options import (
    add_plant_options,
    planner_overrides,
    resolve_params,
    resolve_plant,
    simulated_plant,
)
from brachiation_mj.cli.scenario_args import add_factor_flags, apply_factor_flags, factor_levels

if TYPE_CHECKING:
    from brachiation_mj.render.ladder_video import LadderVideoOptions


def add_parser(subparsers) -> None:
    """Add the ``ladder`` subcommand (the gait across a ladder) and its options to ``subparsers``
    (the action of :meth:`argparse.ArgumentParser.add_subparsers`); the parsed namespace's
    ``run`` is :func:`run`."""
    p = subparsers.add_parser(
        "ladder",
        help="brachiate a whole ladder, both hands, with the planned swings",
        description="Run the gait (sim/gait.py) across a ladder of N bars from hanging on bars 0 "
        "and 1 to a hand on the last bar: per swing the hand, bars, gap, T, effort, "
        "plan time, grasp time, impact speed and energy, and the cost of transport.",
    )
    p.add_argument("--bars", type=int, default=22, help="bars of the ladder, >= 3 (default 22: 20 swings)")
    p.add_argument(
        "--irregular",
        action="store_true",
        help="draw each gap's spacing in X0*[0.85, 1.15] and each bar's height in +-0.02 m from the seed",
    )
    p.add_argument("--seed", type=int, default=0, help="seed of the start noise (and ladder); default 0")
    p.add_argument(
        "--episodes",
        type=int,
        default=1,
        help="episodes at seeds SEED .. SEED+K-1 (default 1); adds success_rate and failures",
    )
    add_controller_option(
        p,
        help="tracking controller: tvlqr, the TVLQR of the robustness study, or pd, feed-forward + PD "
        "(default %(default)s)",
    )
    p.add_argument("--dwell", type=float, default=0.1, help="both hands hold this long after a catch (s, default 0.1)")
    p.add_argument(
        "--scenario",
        choices=("nominal", "realistic"),
        default=None,
        help="the real robot differs from the planned one (sim/scenario.py, as `robustness`): "
        "realistic = body and motor factors, hook friction, start noise, encoders, delay; "
        "nominal = none of them (an exact start). Default: the start noise only, true state",
    )
    add_factor_flags(p, "factor levels (override the scenario's, or add to the default)", default_start=True)
    p.add_argument(
        "--workers",
        type=int,
        default=None,
        help="with --episodes > 1: local worker processes (default one per core; 0 = serially, "
        "here); with --scheduler, the workers it must have",
    )
    p.add_argument("--scheduler", default=None, help="address of an existing dask scheduler (tcp://host:8786)")
    p.add_argument(
        "--video",
        default=None,
        metavar="FILE",
        help="render the (first) traversal to FILE (.mp4 or .gif): the stick style following "
        "the robot, bars numbered; named FILE_2x.mp4 at --slowmo 2",
    )
    p.add_argument(
        "--slowmo", type=float, default=2.0, help="the video's slow-motion factor (default 2: half speed; 1: real time)"
    )
    p.add_argument("--video-size", default="960x540", metavar="WxH", help="video size (default 960x540)")
    p.add_argument("--fps", type=float, default=None, help="video frames per second (default 30 MP4, 25 GIF)")
    p.add_argument("--json", action="store_true", help="print one JSON object, no progress bar")
    add_plant_options(p)
    p.set_defaults(run=run)


def _check(args) -> LadderVideoOptions | None:
    import math

    from brachiation_mj.checks import check_episode_seeds
    from brachiation_mj.errors import ParameterError

    if args.bars < 3:
        raise ParameterError(f"--bars must be >= 3 (a bar to leave, one to hold, one to reach), got {args.bars}")
    args.seed, args.episodes = check_episode_seeds(args.seed, args.episodes)
    if not math.isfinite(args.dwell) or args.dwell < 0.0:
        raise ParameterError(f"--dwell must be a finite number of seconds >= 0, got {args.dwell}")
    if args.workers is not None and args.workers < (0 if args.scheduler is None else 1):
        raise ParameterError(f"--workers must be >= {0 if args.scheduler is None else 1}, got {args.workers}")
    if args.video is None:
        return None
    from brachiation_mj.cli.commands.render import parse_size
    from brachiation_mj.render import ladder_video as video

    if not (math.isfinite(args.slowmo) and args.slowmo > 0):
        raise ParameterError(f"--slowmo must be a finite number > 0, got {args.slowmo}")
    width, height = parse_size(args.video_size, "--video-size")
    options = video.LadderVideoOptions(width=width, height=height, fps=args.fps, slowmo=args.slowmo)
    video.check_video(args.video, options)
    return options


def scenario(args):
    """The Scenario of ``--scenario`` and the factor options, or None (the gait's default: its
    start noise, the true state)."""
    import math

    from brachiation_mj.sim import scenario as sc

    if args.scenario is None and not factor_levels(args):
        return None
    s = (
        sc.get(args.scenario)
        if args.scenario is not None
        else sc.Scenario(start=(math.degrees(sc.ANGLE_NOISE), math.degrees(sc.VELOCITY_NOISE)))
    )
    return apply_factor_flags(s, args)


def _table(d: dict) -> str:
    lines = [
        f"{'#':>3} {'hand':>4} {'bars':>7} {'gap m':>7} {'dz m':>7} {'T s':>6} {'grasp s':>7} "
        f"{'v mps':>6} {'E J':>6} status"
    ]
    for i, s in enumerate(d["swings"]):

        def f(v, fmt):
            return format(v, fmt) if v is not None else "-"

        lines.append(
            f"{i:>3} {s['hand']:>4} {s['from_bar']:>3}->{s['to_bar']:<3} {s['spacing_m']:>7.4f} "
            f"{s['height_m']:>+7.4f} {s['T']:>6.3f} {f(s['grasp_time_s'], '7.3f'):>7} "
            f"{f(s['impact_speed_mps'], '6.3f'):>6} {f(s['energy_j'], '6.3f'):>6} {s['status']}"
        )
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    """Brachiate a ladder of ``args.bars`` bars with the gait: one traversal (its swings as the
    progress), or ``args.episodes`` of them serially or on the execution engine; optionally
    record a video; print each swing's record and the success and energy figures (``--json``: one
    JSON object). Returns 0."""
    from tqdm import tqdm

    from brachiation_mj.checks import tqdm_progress
    from brachiation_mj.sim import gait
    from brachiation_mj.sim.gait_result import ACROMONK_COST_OF_TRANSPORT, RICMONK_COST_OF_TRANSPORT, GaitEvaluation
    from brachiation_mj.sim.scenario import levels_dict

    params, plant = resolve_params(args), resolve_plant(args)  # a bad file refused before any work
    options = _check(args)
    scen = scenario(args)
    recorder = None
    if options is not None:
        from brachiation_mj.render import ladder_video as video

        recorder = video.LadderRecorder()
    config = gait.GaitConfig(
        bars=args.bars,
        irregular=args.irregular,
        controller=args.controller,
        dwell_s=args.dwell,
        scenario=scen,
        plant=simulated_plant(plant),
        **planner_overrides(params),
    )
    engine_info = None
    if args.episodes == 1:  # one traversal: its swings are the progress (planning included)
        bar = tqdm(total=args.bars - 2, desc="swings", unit="swing", file=sys.stderr, disable=args.json)
    else:
        bar = tqdm(total=args.episodes, desc="episodes", unit="ep", file=sys.stderr, disable=args.json)
    with bar:
        if args.episodes == 1:
            ev = GaitEvaluation(
                (gait.run_gait(seed=args.seed, config=config, progress=tqdm_progress(bar), frame_callback=recorder),),
                args.seed,
            )
        elif args.workers == 0:
            ev = gait.evaluate_gait(
                args.episodes, args.seed, progress=tqdm_progress(bar), frame_callback=recorder, config=config
            )
        else:
            from brachiation_mj.studies import traversals

            ev, engine_info = traversals.evaluate(
                args.episodes,
                args.seed,
                workers=args.workers,
                scheduler=args.scheduler,
                progress=tqdm_progress(bar),
                config=config,
            )
            if recorder is not None:  # episode 0 again, here (the same seed: the same traversal)
                gait.run_gait(seed=args.seed, config=config, frame_callback=recorder)
    d = ev.to_dict()
    if engine_info is not None:
        d["engine"] = engine_info
    if recorder is not None and options is not None:  # both or neither
        from brachiation_mj.errors import StateError
        from brachiation_mj.render import slowmo_name

        if recorder.recording is None:
            raise StateError(f"no video: the traversal took no step ({d['status']}: {d['message']})")
        frames = tqdm(desc="video", unit="frame", file=sys.stderr, disable=args.json)
        with frames:
            info = video.render_ladder(
                recorder.recording, slowmo_name(args.video, args.slowmo), options, progress=tqdm_progress(frames)
            )
        d["video"] = {
            "path": str(info.path),
            "frames": info.frames,
            "fps": info.fps,
            "width": info.width,
            "height": info.height,
            "slowmo": args.slowmo,
            "duration_s": info.duration,
            "motion_time_s": info.motion_time,
            "render_wall_time_s": info.render_seconds,
        }
    if args.episodes == 1:
        for key in (
            "episodes",
            "seeds",
            "success_rate",
            "failures",
            "failed_episodes",
            "cost_of_transport_mean",
            "real_time_factor_min",
            "real_time_factor_cpu_min",
            "wall_time_s_total",
            "impact_speed_max_mps",
            "tip_distance_max_m",
        ):
            d.pop(key)
    if args.json:
        print(json.dumps(d, indent=2))
        return 0
    first = ev.results[0]
    kind = "irregular" if args.irregular else "regular"
    if scen is not None:
        kind += f" ({args.scenario or 'default'} scenario: {levels_dict(scen)})"
    print(
        f"{kind} ladder of {args.bars} bars, seed {args.seed}, controller {args.controller}: "
        f"{d['status']} after {d['swings_completed']} of {args.bars - 2} swings ({d['message']})"
    )
    print(_table(d))
    cot = first.cost_of_transport
    if cot is not None:
        print(
            f"cost of transport E/(m g d): {cot:.3f} electrical ({first.outcome.electrical_energy_j:.3f} J over "
            f"{first.outcome.distance_m:.3f} m), {first.mechanical_cost_of_transport:.3f} positive mechanical work; "
            f"hardware: RicMonk {RICMONK_COST_OF_TRANSPORT}, AcroMonk {ACROMONK_COST_OF_TRANSPORT}"
        )
    print(
        f"simulated {first.sim_time_s:.2f} s in {first.sim_wall_time_s:.2f} s wall without planning "
        f"({first.real_time_factor:.1f}x real time; {first.real_time_factor_cpu:.1f}x in CPU time); "
        f"planning {first.plan_time_s:.2f} s, longest plan {d['plan_time_max_s']:.2f} s"
    )
    if "video" in d:
        v = d["video"]
        print(
            f"video: {v['path']} ({v['frames']} frames, {v['width']}x{v['height']} at {v['fps']:g} fps, "
            f"{v['slowmo']:g}x slow motion; rendered in {v['render_wall_time_s']:.1f} s)"
        )
    if args.episodes > 1:
        print(
            f"{sum(r.reached_end for r in ev.results)}/{ev.episodes} episodes reached bar {args.bars - 1} "
            f"(seeds {args.seed}..{args.seed + args.episodes - 1}); failures: {ev.failures() or 'none'}"
        )
        for f in d["failed_episodes"]:
            sw = f["failed_swing"]
            where = f"swing {sw['index']} (hand {sw['hand']}, bar {sw['from_bar']} -> {sw['to_bar']})" if sw else ""
            print(
                f"  episode {f['index']} (seed {f['seed']}): {f['status']}{' in ' + where if where else ''}: "
                f"{f['message']}"
            )
    return 0
