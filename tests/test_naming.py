"""The discrepancy stage's naming rule on hand-made evidence tables (issue 17: a swapped threshold, a lost
penalty or a loosened ambiguity must fail here, in milliseconds, not only in the planted-data tests)."""
import math

import pandas as pd
import pytest

from potcal.discrepancy.naming import Settings, evidence_nats, name_cause, penalty_nats

LN10 = math.log(10.0)
S = Settings()


def table(*rows):
    return pd.DataFrame(rows, columns=["candidate", "evidence_nats", "gof_pass"])


def test_the_rules_defaults_are_the_documented_ones():
    assert (S.threshold_nats, S.threshold_misfit_nats, S.ambiguity_nats) == (math.log(100.0), 0.0, LN10)
    assert (S.gof_alpha, S.bootstrap, S.seed) == (0.001, 2000, 0)
    assert S.threshold_nats == 2 * LN10          # so the cases below sit exactly on the bounds


def test_the_penalty_and_the_evidence_arithmetic():
    assert penalty_nats(120) == 0.5 * math.log(120)
    assert penalty_nats(120, 2) == math.log(120)
    assert penalty_nats(1) == 0.0
    assert evidence_nats(10.0, 4.0, 2.5) == 3.5
    assert evidence_nats(10.0, 9.0, 2.5) == -1.5


def test_a_baseline_that_fits_needs_decisive_odds():
    """Evidence at ln 100 names (>=); just below it, or between the two thresholds, gives none."""
    cause, amb, cand = name_cause(table(("a", 1.0, True), ("b", 2 * LN10, True)), True, S)
    assert (cause, amb) == ("b", []) and cand.candidate.tolist() == ["b", "a"]
    below = math.nextafter(2 * LN10, 0.0)
    assert name_cause(table(("a", below, True)), True, S)[:2] == ("none", [])
    assert name_cause(table(("a", 0.26, True)), True, S)[:2] == ("none", [])
    assert name_cause(table(), True, S)[:2] == ("none", [])


def test_a_baseline_that_misfits_needs_only_positive_odds():
    assert name_cause(table(("a", 0.0, True), ("b", -3.0, True)), False, S)[:2] == ("a", [])
    assert name_cause(table(("a", -1e-9, True)), False, S)[:2] == ("unexplained", [])
    assert name_cause(table(), False, S)[:2] == ("unexplained", [])


def test_ambiguity_is_strictly_within_ln10_and_among_candidates_that_fit():
    rows = [("best", 2 * LN10, True), ("at_ln10", LN10, True), ("within", LN10 + 0.01, True),
            ("within_but_misfits", LN10 + 0.02, False), ("far", -5.0, True)]
    cause, amb, _ = name_cause(table(*rows), True, S)
    assert cause == "best" and amb == ["within"]
    wide = Settings(ambiguity_nats=100.0)
    assert name_cause(table(*rows), True, wide)[1] == ["within", "at_ln10", "far"]


def test_a_best_candidate_that_misfits():
    """Best candidate fails its own goodness of fit: with a baseline that fits, unexplained (even if a
    lesser candidate passes); with a baseline that misfits, the best one that passes and reaches the
    threshold is named, with its own ambiguity; if none does, unexplained."""
    rows = [("top", 8.0, False), ("second", 5.0, True), ("third", 3.0, True), ("fourth", 1.0, True),
            ("negative", -0.5, True)]
    assert name_cause(table(*rows), True, S)[:2] == ("unexplained", [])
    assert name_cause(table(*rows), False, S)[:2] == ("second", ["third"])
    assert name_cause(table(("top", 8.0, False), ("neg", -0.5, True)), False, S)[:2] == ("unexplained", [])
    assert name_cause(table(("top", 8.0, False), ("zero", 0.0, True)), False, S)[:2] == ("zero", [])   # >= 0
    # a lower threshold lets "fourth" reach it, and it lies within ln 10 of "second"
    assert name_cause(table(*rows), False, Settings(ambiguity_nats=4.5))[:2] == ("second", ["third", "fourth"])


@pytest.mark.parametrize("thresholds, expected", [((0.0, 2 * LN10), "a"), ((2 * LN10, 0.0), "none")])
def test_the_two_thresholds_are_not_interchangeable(thresholds, expected):
    """Evidence 1 nat with a baseline that fits: named only if the rules were swapped."""
    s = Settings(threshold_nats=thresholds[0], threshold_misfit_nats=thresholds[1])
    assert name_cause(table(("a", 1.0, True)), True, s)[0] == expected
