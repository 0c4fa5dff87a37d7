"""A cross-check's report: measured figures against their tolerances, and the table that shows them.

:class:`ToleranceReport` is the base of the cross-checks' report dataclasses
(:mod:`.crosscheck_equations`, :mod:`.crosscheck_flight`, :mod:`.crosscheck_ladder`): each
figure named in its ``tolerances`` (field name -> the largest value allowed) fails above it,
one sentence each, and the report passes when nothing fails. :func:`tolerance_table` is their
readable table: a title, a row per figure (:func:`tolerance_rows`), details and the
:func:`verdict`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import asdict
from typing import Any

#: The column widths of a tolerance table after its label column: measured value, tolerance.
MEASURED_WIDTH: int = 12
TOLERANCE_WIDTH: int = 10


class ToleranceReport:
    """The failures, verdict and dict of a report dataclass with a ``tolerances`` field."""

    tolerances: dict[str, float]

    def tolerance_failures(self) -> list[str]:
        """Every figure of :attr:`tolerances` above its tolerance (or not a number), as
        ``name = value > tolerance``."""
        return [
            f"{name} = {getattr(self, name):.3e} > {tol:.0e}"
            for name, tol in self.tolerances.items()
            if not getattr(self, name) <= tol
        ]

    @property
    def failures(self) -> list[str]:
        """Every error above its tolerance, one sentence each."""
        return self.tolerance_failures()

    @property
    def passed(self) -> bool:
        """Whether nothing failed (:attr:`failures` is empty)."""
        return not self.failures

    def to_dict(self) -> dict[str, Any]:
        """The report as JSON-ready values, with ``passed`` and ``failures``."""
        d = asdict(self)  # type: ignore[call-overload]
        d["passed"] = self.passed
        d["failures"] = self.failures
        return d


def tolerance_rows(report: ToleranceReport, rows: Sequence[tuple[str, str]], width: int) -> list[str]:
    """The header and a line per (label, field name) of ``rows``: the label (``width`` characters),
    the measured value, its tolerance and ``ok`` or ``FAIL``."""
    lines = [f"{'quantity':<{width}} {'measured':>{MEASURED_WIDTH}} {'tolerance':>{TOLERANCE_WIDTH}}  result"]
    for label, key in rows:
        value, tol = getattr(report, key), report.tolerances[key]
        result = "ok" if value <= tol else "FAIL"
        lines.append(f"{label:<{width}} {value:>{MEASURED_WIDTH}.2e} {tol:>{TOLERANCE_WIDTH}.0e}  {result}")
    return lines


def verdict(report: ToleranceReport) -> str:
    """A table's last line: ``PASS``, or ``FAIL:`` and the failures."""
    return "PASS" if report.passed else "FAIL: " + "; ".join(report.failures)


def tolerance_table(
    report: ToleranceReport, title: str, rows: Sequence[tuple[str, str]], width: int, details: Sequence[str] = ()
) -> str:
    """A readable table: the ``title``, :func:`tolerance_rows`, the ``details`` lines, a blank
    line and the :func:`verdict`."""
    return "\n".join([title, *tolerance_rows(report, rows, width), *details, "", verdict(report)])


__all__ = ["MEASURED_WIDTH", "TOLERANCE_WIDTH", "ToleranceReport", "tolerance_rows", "tolerance_table", "verdict"]
