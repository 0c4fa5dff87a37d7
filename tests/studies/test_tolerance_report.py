"""A report's figures against their tolerances: the failures, the verdict and the table lines."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from brachiation_mj.studies.tolerance_report import ToleranceReport, tolerance_rows, tolerance_table, verdict


@dataclass
class _Report(ToleranceReport):
    error_rad: float
    drift_rel: float
    tolerances: dict[str, float] = field(default_factory=lambda: {"error_rad": 1e-9, "drift_rel": 1e-6})


def test_a_figure_above_its_tolerance_or_not_a_number_fails():
    assert _Report(1e-9, 1e-6).passed  # at the tolerance: passes
    report = _Report(2e-9, math.nan)
    assert report.failures == ["error_rad = 2.000e-09 > 1e-09", "drift_rel = nan > 1e-06"]
    assert not report.passed
    assert verdict(report) == "FAIL: error_rad = 2.000e-09 > 1e-09; drift_rel = nan > 1e-06"
    assert verdict(_Report(0.0, 0.0)) == "PASS"


def test_to_dict_has_the_fields_the_verdict_and_the_failures():
    assert _Report(2e-9, 0.0).to_dict() == {
        "error_rad": 2e-9,
        "drift_rel": 0.0,
        "tolerances": {"error_rad": 1e-9, "drift_rel": 1e-6},
        "passed": False,
        "failures": ["error_rad = 2.000e-09 > 1e-09"],
    }


def test_rows_align_the_label_value_tolerance_and_result():
    lines = tolerance_rows(_Report(2e-9, 1e-7), [("angle error (rad)", "error_rad"), ("drift", "drift_rel")], 20)
    assert lines == [
        "quantity                 measured  tolerance  result",
        "angle error (rad)        2.00e-09      1e-09  FAIL",
        "drift                    1.00e-07      1e-06  ok",
    ]


def test_the_table_is_title_rows_details_and_verdict():
    table = tolerance_table(_Report(0.0, 1e-7), "Check (2 states)", [("drift", "drift_rel")], 8, ["  (a note)"])
    assert table.splitlines() == [
        "Check (2 states)",
        "quantity     measured  tolerance  result",
        "drift        1.00e-07      1e-06  ok",
        "  (a note)",
        "",
        "PASS",
    ]
