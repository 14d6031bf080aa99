"""Success rate and settling statistics against hand-built results; JSON and CSV forms."""

from __future__ import annotations

import csv
import json

import pytest
from trial_fixtures import hata_spec

from maglev_experiments.simulation.trials import (
    FailureReason,
    TrialConditions,
    TrialResult,
    TrialSet,
    TrialSpecError,
    summarise,
)


def _result(index: int, settle_s: float | None, failure: FailureReason | None = None) -> TrialResult:
    conditions = TrialConditions(index, 1.0, (0.0,), 0.1, 0.0)
    return TrialResult(conditions, failure is None, failure, settle_s, 1e-4 * (index + 1), 1e-6,
                       0.3 if failure in (FailureReason.CONTACT, FailureReason.DROP) else None, "")


def _hand_built() -> list[TrialResult]:
    # Successes settle in 1.0, 1.4, 1.6, 4.7 s (the Hasegawa 6.3 figures as data); three failures.
    return [_result(0, 1.4), _result(1, None, FailureReason.DROP), _result(2, 1.0), _result(3, 4.7),
            _result(4, None, FailureReason.NOT_SETTLED), _result(5, 1.6),
            _result(6, None, FailureReason.CONTACT)]


def test_summary_of_hand_built_results() -> None:
    s = summarise(_hand_built())
    assert (s.n_trials, s.n_success) == (7, 4)
    assert s.success_rate == pytest.approx(4 / 7)
    assert s.failures == {"CONTACT": 1, "DROP": 1, "NOT_SETTLED": 1}
    # Sorted successes 1.0, 1.4, 1.6, 4.7: linear quartiles at positions 0.75, 1.5, 2.25.
    assert s.settling_median_s == pytest.approx(1.5)
    assert s.settling_q1_s == pytest.approx(1.0 + 0.75 * 0.4)
    assert s.settling_q3_s == pytest.approx(1.6 + 0.25 * 3.1)
    assert s.settling_mean_s == pytest.approx((1.0 + 1.4 + 1.6 + 4.7) / 4)
    assert s.peak_deviation_median_m == pytest.approx(4e-4)


def test_no_success_gives_no_settling_statistics() -> None:
    s = summarise([_result(0, None, FailureReason.DROP)])
    assert s.success_rate == 0.0 and s.settling_median_s is None and s.settling_mean_s is None


def test_empty_results_raise() -> None:
    with pytest.raises(TrialSpecError, match=r"^results:"):
        summarise([])


def test_json_and_csv(tmp_path) -> None:
    trials = TrialSet(hata_spec(), tuple(_hand_built()), "serial", 1.0)
    d = json.loads(json.dumps(trials.to_dict()))
    assert d["summary"]["n_success"] == 4 and len(d["trials"]) == 7
    assert d["trials"][1]["failure"] == "DROP" and d["spec"]["model"] == "ball_hata"
    path = trials.write_csv(tmp_path / "trials.csv")
    rows = list(csv.DictReader(path.open()))
    assert [r["failure"] for r in rows] == ["", "DROP", "", "", "NOT_SETTLED", "", "CONTACT"]
    assert float(rows[3]["settling_time_s"]) == 4.7 and rows[1]["settling_time_s"] == ""
    assert rows[0]["initial_gap_offset_0_m"] == "0.0"
