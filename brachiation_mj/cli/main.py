"""``brachiation-mj``: the command line. It parses, calls the library, and prints."""

from __future__ import annotations

import argparse
import importlib
import re
import sys

from brachiation_mj.errors import BrachiationError

#: Subcommands, each a module in brachiation_mj.cli.commands.
COMMANDS: tuple[str, ...] = (
    "crosscheck",
    "find",
    "track",
    "simulate",
    "render",
    "demo",
    "view",
    "ladder",
    "robustness",
    "sweep",
    "atlas",
    "spacings",
    "gap",
    "train",
    "evaluate",
    "excite",
    "record",
    "identify",
)


class _Parser(argparse.ArgumentParser):
    """argparse, taking a value that starts with a minus and a digit for a value, not an
    option: ``--T -0.1,0.5``, ``--height -0.02:0.02:0.01`` or ``--size -10x20`` reach the
    command's own check, which names the value (argparse's own rule knows only plain negative
    numbers and said "expected one argument"). No option of this tool starts with a digit."""

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = re.compile(r"^-\.?\d")


def build_parser(only: str | None = None) -> argparse.ArgumentParser:
    """The parser of every subcommand, or with ``only`` (a name of :data:`COMMANDS`) of that one
    alone: each command module is imported to add its parser, and some import their studies."""
    parser = _Parser(
        prog="brachiation-mj",
        description="The three-link brachiation robot of the 1994 paper, in MuJoCo.",
    )
    from brachiation_mj import __version__

    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name in (only,) if only in COMMANDS else COMMANDS:
        try:
            module = importlib.import_module(f"brachiation_mj.cli.commands.{name}")
        except ModuleNotFoundError as exc:
            if exc.name == f"brachiation_mj.cli.commands.{name}":
                continue  # not built yet
            raise
        module.add_parser(sub)
    return parser


def _command(argv: list[str]) -> str | None:
    """The subcommand ``argv`` names (its first word that is not an option), or None."""
    first = next((a for a in argv if not a.startswith("-")), None)
    return first if first in COMMANDS else None


def main(argv: list[str] | None = None) -> int:
    """Run ``brachiation-mj`` on ``argv`` (default ``sys.argv[1:]``) and return its exit status:
    the command's own (0 on success), 2 for a :class:`~brachiation_mj.errors.BrachiationError`
    (one line naming the bad value on stderr), 1 for an :class:`OSError` of the file system, 130
    when interrupted. Only the command named is imported."""
    argv = sys.argv[1:] if argv is None else list(argv)
    parser = build_parser(_command(argv))  # only the command asked for is imported
    args = parser.parse_args(argv)
    try:
        return int(args.run(args) or 0)
    except BrachiationError as exc:
        print(f"brachiation-mj {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:  # the file system refused (a full disk, a permission): one line, no traceback
        print(f"brachiation-mj {args.command}: error: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print(f"brachiation-mj {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
