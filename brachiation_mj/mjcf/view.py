"""Open the scene in MuJoCo's interactive viewer: ``python -m brachiation_mj.mjcf.view [--free]``.

The bars are built in code (:mod:`brachiation_mj.mjcf.ladder`), so the XML alone has none;
this compiles the scene as :func:`~brachiation_mj.mjcf.loader.load_model` does (``--free``:
the free-floating ladder model of :mod:`brachiation_mj.mjcf.free`, hand 1 on bar_pivot).
"""

from __future__ import annotations

import argparse


def main(argv: list[str] | None = None) -> None:
    """Parse ``argv`` (default ``sys.argv[1:]``; ``--free``: the free ladder model) and open the
    scene compiled as the package loads it in MuJoCo's interactive viewer until it is closed."""
    parser = argparse.ArgumentParser(prog="python -m brachiation_mj.mjcf.view", description=__doc__.splitlines()[0])
    parser.add_argument("--free", action="store_true", help="the free model (robot on a ladder)")
    args = parser.parse_args(argv)
    import mujoco
    import mujoco.viewer

    if args.free:
        from brachiation_mj.mjcf import free

        model = free.load_free_model("dcmotor")
        data = mujoco.MjData(model)
        mujoco.mj_resetDataKeyframe(model, data, model.key("initial").id)
        free.hold(model, data, free.HAND1, "bar_pivot")  # after the reset, which clears holds
    else:
        from brachiation_mj.mjcf.loader import load_model

        model = load_model()
        data = mujoco.MjData(model)
        mujoco.mj_resetDataKeyframe(model, data, model.key("initial").id)
    mujoco.viewer.launch(model, data)


if __name__ == "__main__":
    main()
