"""The naming rule: which candidate cause, if any, the held-out evidence names (thresholds, ambiguity)."""
from __future__ import annotations

import math
from dataclasses import dataclass

import pandas as pd


@dataclass
class Settings:
    """The stage's rules.  threshold_nats: the evidence a cause needs when the baseline passes its
    goodness-of-fit tests (ln 100: decisive odds); threshold_misfit_nats: when it fails them (the misfit is
    established, weaker odds suffice); ambiguity_nats: candidates within this of the named one are
    reported as ambiguous with it (ln 10); gof_alpha: the tests' level; bootstrap, seed: the gain's
    interval."""
    threshold_nats: float = math.log(100.0)
    threshold_misfit_nats: float = 0.0
    ambiguity_nats: float = math.log(10.0)
    gof_alpha: float = 0.001
    bootstrap: int = 2000
    seed: int = 0


def penalty_nats(n_obs: int, n_parameters: int = 1) -> float:
    """What each extra parameter costs a candidate: ln(N)/2 nats (BIC's half), N the observations."""
    return 0.5 * n_parameters * math.log(n_obs)


def evidence_nats(baseline_heldout_nll: float, heldout_nll: float, penalty: float) -> float:
    """A candidate's evidence against the baseline: the baseline's held-out negative log likelihood less
    the candidate's, less the candidate's penalty (> 0: the candidate predicts unseen trials better)."""
    return baseline_heldout_nll - (heldout_nll + penalty)


def name_cause(candidates: pd.DataFrame, baseline_gof_pass: bool, settings: Settings):
    """(cause, ambiguous_with, the candidates by decreasing evidence).  ``candidates``: one row per
    candidate with ``candidate``, ``evidence_nats`` and ``gof_pass``.

    The best candidate is named if its evidence reaches the threshold (``threshold_nats`` if the baseline
    passes its goodness of fit, else ``threshold_misfit_nats``) and it passes its own goodness of fit.
    If it fails it, the best candidate that reaches the threshold and passes is named, but only when the
    baseline fails (a misfit the tests establish); otherwise the cause is ``unexplained``.  With no
    candidate at the threshold: ``none``, or ``unexplained`` if the baseline fails.  Candidates that pass
    and lie within ``ambiguity_nats`` of the named one are ambiguous with it."""
    cand = candidates.sort_values("evidence_nats", ascending=False)
    need = settings.threshold_nats if baseline_gof_pass else settings.threshold_misfit_nats
    if not (len(cand) and cand.evidence_nats.iloc[0] >= need):
        return ("none" if baseline_gof_pass else "unexplained"), [], cand
    pool = cand if bool(cand.gof_pass.iloc[0]) else cand[cand.gof_pass & (cand.evidence_nats >= need)]
    if not bool(cand.gof_pass.iloc[0]) and (baseline_gof_pass or not len(pool)):
        return "unexplained", [], cand
    best = pool.iloc[0]
    close = pool[(pool.candidate != best.candidate) & (best.evidence_nats - pool.evidence_nats < settings.ambiguity_nats)
                 & pool.gof_pass]
    return best.candidate, close.candidate.tolist(), cand
