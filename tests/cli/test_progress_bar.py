"""A command's progress bar: tqdm on stderr while the work runs, closed after it; none when quiet."""

from __future__ import annotations

import pytest

from brachiation_mj.cli.progress_bar import progress_bar


def test_the_bar_counts_on_stderr_and_closes(capsys):
    with progress_bar(False, desc="points", unit="pt") as progress:
        assert progress is not None
        progress(3, 4, "half")
    err = capsys.readouterr().err
    assert "points" in err and "3/4" in err and "half" in err
    assert err.rstrip("\n").endswith("]")  # closed: the final bar is written out


def test_a_failing_block_still_closes_the_bar(capsys):
    with pytest.raises(RuntimeError, match="solver"), progress_bar(False, desc="points") as progress:
        progress(1, 2, "")
        raise RuntimeError("solver")
    assert "1/2" in capsys.readouterr().err


def test_quiet_gives_no_progress_and_writes_nothing(capsys):
    with progress_bar(True, desc="points") as progress:
        assert progress is None
    assert capsys.readouterr() == ("", "")
