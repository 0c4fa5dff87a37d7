"""Every code block of README.md runs, in the order the README gives them, in one working folder.

* ``python`` blocks are executed (each in a namespace of its own) with that folder as the current
  directory, so a block may read what an earlier one wrote (``swing/trajectory.npz``).
* ``sh`` blocks run through bash (``-e``: a failing command fails the test) with this Python's
  environment first on PATH (its ``brachiation-mj`` and ``dask``) and this checkout first on
  PYTHONPATH. A ``make TARGET`` line is checked by ``make -n TARGET`` in the repository (the
  target exists and its recipe expands; nothing is built). A ``dask scheduler ... &`` or
  ``dask worker ... &`` line starts that process on this machine's loopback, at a free port in
  place of the README's 8786, and it is stopped after the block, as a user's cluster would run.
* ``bibtex`` blocks are parsed (one entry, balanced braces, the fields a citation needs).

A block after ``<!-- readme-test: slow -->`` is marked slow (training, a cluster).
"""

from __future__ import annotations

import os
import re
import shlex
import shutil
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

from tests.subprocesses import stopped_at_exit

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
SLOW_MARK = "<!-- readme-test: slow -->"
README_PORT = "8786"
MAX_LINES = 200


def blocks(text: str) -> list[tuple[str, str, bool]]:
    """(language, code, slow) of each fenced block, in order."""
    found = []
    for match in re.finditer(r"^```(\w*)\n(.*?)^```$", text, flags=re.MULTILINE | re.DOTALL):
        before = text[: match.start()].rstrip().splitlines()
        slow = bool(before) and before[-1].strip() == SLOW_MARK
        found.append((match.group(1), match.group(2), slow))
    return found


BLOCKS = blocks(README.read_text())


def _params():
    out = []
    for i, (language, code, slow) in enumerate(BLOCKS):
        marks = [pytest.mark.slow] if slow else []
        out.append(pytest.param(i, language, code, marks=marks, id=f"block{i}-{language}"))
    return out


@pytest.fixture(scope="module")
def workdir(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("readme")


def _env() -> dict[str, str]:
    env = dict(os.environ)
    env["PATH"] = os.pathsep.join([os.path.dirname(sys.executable), env.get("PATH", "")])
    env["PYTHONPATH"] = os.pathsep.join(p for p in (str(ROOT), env.get("PYTHONPATH", "")) if p)
    env.setdefault("MUJOCO_GL", "egl")
    return env


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _commands(code: str) -> list[str]:
    """The block's commands: continuation lines joined, comments and blank lines dropped."""
    text = code.replace("\\\n", " ")
    lines = [line.strip() for line in text.splitlines()]
    return [line for line in lines if line and not line.startswith("#")]


def _start_dask(command: str, env: dict[str, str]) -> subprocess.Popen:
    """A ``dask scheduler|worker ... &`` line as a process of its own, on loopback."""
    from brachiation_mj.studies import engine

    args = [a for a in shlex.split(command, comments=True) if a != "&"]
    args[0] = shutil.which("dask", path=env["PATH"]) or "dask"
    args.append("--no-dashboard")
    if args[1] == "scheduler":
        args += ["--host", "127.0.0.1"]
    return subprocess.Popen(
        args,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        env={**env, **engine.compute_environ()},
    )


def run_shell(code: str, cwd: Path) -> None:
    env = _env()
    port = str(_free_port())
    script = []
    with stopped_at_exit() as procs:
        for command in _commands(code.replace(README_PORT, port)):
            if command.startswith("make "):
                target = shlex.split(command, comments=True)[1:]
                run = subprocess.run(["make", "-n", *target], cwd=ROOT, capture_output=True, text=True, timeout=60)
                assert run.returncode == 0, f"{command}: {run.stderr}"
            elif command.startswith("dask ") and shlex.split(command, comments=True)[-1] == "&":
                procs.append(_start_dask(command, env))
                time.sleep(1.0)
            else:
                script.append(command)
        if script:
            run = subprocess.run(
                ["bash", "-e", "-o", "pipefail", "-c", "\n".join(script)],
                cwd=cwd,
                env=env,
                capture_output=True,
                text=True,
                timeout=900,
            )
            assert run.returncode == 0, f"{script}\nstdout:\n{run.stdout[-3000:]}\nstderr:\n{run.stderr[-3000:]}"


def run_python(code: str, cwd: Path, monkeypatch) -> None:
    monkeypatch.chdir(cwd)
    exec(compile(code, str(README), "exec"), {"__name__": "__readme__"})


def check_bibtex(code: str) -> None:
    entries = re.findall(r"@(\w+)\{([^,\s]+),", code)
    assert len(entries) == 1, code
    depth = 0
    for char in code:
        depth += {"{": 1, "}": -1}.get(char, 0)
        assert depth >= 0, code
    assert depth == 0, code
    fields = set(re.findall(r"^\s*(\w+)\s*=", code, flags=re.MULTILINE))
    assert {"author", "title", "year"} <= fields, fields


@pytest.mark.parametrize(("index", "language", "code"), _params())
def test_readme_block_runs(index, language, code, workdir, monkeypatch):
    if language == "python":
        run_python(code, workdir, monkeypatch)
    elif language == "sh":
        run_shell(code, workdir)
    elif language == "bibtex":
        check_bibtex(code)
    else:
        pytest.fail(f"README block {index} has language {language!r}, which this test does not run")


def test_readme_is_at_most_200_lines():
    assert len(README.read_text().splitlines()) <= MAX_LINES


def test_readme_links_point_to_files():
    for target in re.findall(r"\]\(([^)#\s]+)(?:#[^)]*)?\)", README.read_text()):
        if "://" not in target:
            assert (ROOT / target).exists(), target
