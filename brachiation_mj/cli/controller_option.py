"""The ``--controller`` option of the commands that track a swing (``simulate``, ``track``,
``ladder``, ``demo``): one of :data:`~brachiation_mj.control.choice.CONTROLLERS`, by default
:data:`~brachiation_mj.control.choice.DEFAULT_CONTROLLER`, stated once here."""

from __future__ import annotations

import argparse

from brachiation_mj.control.choice import CONTROLLERS, DEFAULT_CONTROLLER

#: The option's help where a command gives none of its own (argparse fills in the default).
CONTROLLER_HELP: str = "tvlqr (full-state time-varying LQR) or pd (feed-forward + PD); default %(default)s"


def add_controller_option(parser: argparse.ArgumentParser, help: str = CONTROLLER_HELP) -> None:
    """Add ``--controller`` (a choice of the controllers, their default unless given) to ``parser``."""
    parser.add_argument("--controller", choices=CONTROLLERS, default=DEFAULT_CONTROLLER, help=help)


__all__ = ["CONTROLLER_HELP", "add_controller_option"]
