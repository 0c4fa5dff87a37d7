"""Sphinx extension: the command line reference, generated from the argparse parsers.

At ``builder-inited`` it finds the console script in ``pyproject.toml`` (``[project.scripts]``,
or the installed entry point where no pyproject.toml is beside the docs), imports its module,
calls that module's ``build_parser()`` and writes ``_generated/cli-reference.md``: one section
per subcommand with its description, usage and options, in the order of the parser. The guide's
command line page includes it.
"""

from __future__ import annotations

import argparse
import importlib
import re
import tomllib
from importlib import metadata
from pathlib import Path

from sphinx.application import Sphinx

SCRIPT = "brachiation-mj"
WIDTH = 88


def entry_point(docs: Path, script: str = SCRIPT) -> str:
    """``module:function`` of the console script ``script``."""
    pyproject = docs.parent / "pyproject.toml"
    if pyproject.is_file():
        return tomllib.loads(pyproject.read_text())["project"]["scripts"][script]
    (ep,) = metadata.entry_points(group="console_scripts", name=script)
    return ep.value


def _markdown(text: str) -> str:
    """Docstring-style ``literals`` as Markdown's `literals`."""
    return re.sub(r"``(.+?)``", r"`\1`", text)


def _cell(text: str) -> str:
    return _markdown(" ".join(text.split())).replace("|", "\\|")


def _option_rows(parser: argparse.ArgumentParser) -> list[tuple[str, str]]:
    formatter = parser._get_formatter()
    rows = []
    for action in parser._actions:
        if isinstance(action, (argparse._HelpAction, argparse._SubParsersAction)) or action.help == argparse.SUPPRESS:
            continue
        name = ", ".join(action.option_strings) if action.option_strings else action.dest
        if action.option_strings and action.nargs != 0:
            name += " " + formatter._format_args(action, formatter._get_default_metavar_for_optional(action))
        elif not action.option_strings:
            name = formatter._format_args(action, formatter._get_default_metavar_for_positional(action))
        rows.append((name, formatter._expand_help(action) if action.help else ""))
    return rows


def _usage(parser: argparse.ArgumentParser) -> str:
    formatter = argparse.HelpFormatter(parser.prog, width=WIDTH)
    formatter.add_usage(parser.usage, parser._actions, parser._mutually_exclusive_groups)
    return formatter.format_help().strip()


def reference(parser: argparse.ArgumentParser) -> str:
    """The Markdown of every subcommand of ``parser``."""
    subparsers = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    helps = {choice.dest: choice.help for choice in subparsers._choices_actions}
    out = []
    for name, sub in subparsers.choices.items():
        out.append(f"(cli-{name})=\n## `{parser.prog} {name}`\n")
        summary = helps.get(name)
        if summary:
            out.append(f"{_markdown(summary[0].upper() + summary[1:])}.\n")
        if sub.description and sub.description != summary:
            out.append(f"{_markdown(sub.description)}\n")
        out.append(f"```text\n{_usage(sub)}\n```\n")
        rows = _option_rows(sub)
        if rows:
            out.append("| option | meaning |\n|---|---|")
            out.extend(f"| `{_cell(opt)}` | {_cell(text)} |" for opt, text in rows)
            out.append("")
    return "\n".join(out)


def generate(app: Sphinx) -> None:
    module_name, _, _function = entry_point(Path(app.srcdir)).partition(":")
    parser = importlib.import_module(module_name).build_parser()
    text = reference(parser)
    path = Path(app.srcdir) / "_generated" / "cli-reference.md"
    path.parent.mkdir(exist_ok=True)
    if not path.is_file() or path.read_text() != text:
        path.write_text(text)


def setup(app: Sphinx) -> dict:
    app.connect("builder-inited", generate)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
