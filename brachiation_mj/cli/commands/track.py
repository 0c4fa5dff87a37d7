"""``brachiation-mj track``: track a saved swing with the dcmotor model (the paper's step 6)."""

from __future__ import annotations

import argparse
import json

from brachiation_mj.cli.controller_option import add_controller_option


def add_parser(subparsers) -> None:
    """Add the ``track`` subcommand (a saved swing tracked with the motor model) and its options to ``subparsers``
    (the action of :meth:`argparse.ArgumentParser.add_subparsers`); the parsed namespace's
    ``run`` is :func:`run`."""
    p = subparsers.add_parser(
        "track", help="track a saved trajectory in MuJoCo with the motors", description=__doc__.splitlines()[0]
    )
    p.add_argument("--trajectory", required=True, help="a .npz written by 'brachiation-mj find'")
    add_controller_option(p)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    """Track the saved swing ``args.trajectory`` with ``--controller`` through the dcmotor model
    (:func:`brachiation_mj.sim.verification.track`) and replay it kinematically; print the hand's
    distance (m) and speed (m/s) at T, the angle errors (rad), the saturation and the contacts
    (``--json``: both results). Returns 0."""
    from brachiation_mj.planning.trajectory import Trajectory
    from brachiation_mj.sim.verification import replay, track

    traj = Trajectory.load(args.trajectory)
    res = track(traj, controller=args.controller)
    out = {"controller": args.controller} | res.to_dict()
    out["replay"] = replay(traj).to_dict()
    if args.json:
        print(json.dumps(out, indent=2, default=float))
    else:
        print(f"controller: {args.controller}")
        print(f"hook2_distance_m at T: {res.hook2_distance_m:.6f}")
        print(f"hook2_speed_mps at T: {res.hook2_speed_mps:.6f}")
        print(f"max angle errors (rad): {[round(e, 6) for e in res.max_angle_error_rad]}")
        print(f"saturation fraction: {res.saturation_fraction:.4f}; robot-bar contact: {res.contact_happened}")
        released = "never" if res.release_time_s is None else f"{res.release_time_s:.3f} s"
        print(f"link 2's hand released bar_rear at: {released}")
    return 0
