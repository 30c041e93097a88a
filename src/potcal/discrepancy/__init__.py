"""The discrepancy stage: what the calibrated model gets wrong, which mechanism explains it, and
how much the extended model gains on held-out drop heights.

Forward model
    The calibrated DEM, emulated by one effective contact (:mod:`potcal.model.effective_contact`) whose
    stiffness K and exponent n reproduce the DEM's peak forces at the validation heights and whose
    damping reproduces the DEM's whole-pot restitution.  The exponent n (the DEM's height
    dependence), the pulse shape and the plate's load distribution over the sensels are the DEM's;
    the level of the force (a stiffness factor) and the damping are recalibrated to the data in
    every fit, so every candidate is fitted *together with* the calibrated parameters.

Observations
    Force per impact trial (F = P A), rebound restitution e = sqrt(h2/h1) per bounce trial, with
    the covariates of the sheets.  Log readings are Gaussian about the model with a common
    scatter sigma (fitted, or fixed at ``assumed_trial_cv`` where the sheets' per-trial scatter is
    not measured, see :func:`load_provenance`).

Selection
    Each candidate's held-out score is the negative log predictive density of the trials at each
    drop height when the model is fitted to the other heights (leave one height out), plus
    ln(N)/2 per extra parameter.  Its evidence is the baseline's score minus its own (nats).
    A cause is named when its evidence reaches ``threshold_nats`` (default ln 100: odds of 100 to
    1, "decisive") and the extended model passes the goodness-of-fit tests (lack of fit by height
    and specimen, trends against trial order and water content) at ``gof_alpha``; candidates within
    ``ambiguity_nats`` (ln 10) of the best are reported as ``ambiguous_with``.  When nothing passes
    and the baseline fits, the verdict is ``none``; when the baseline (or the best extension)
    fails its goodness of fit, ``unexplained``.

Modules: ``catalogue`` (the candidates), ``emulator`` (the calibrated DEM as one effective contact),
``observations`` (the sheets as evidence, with their provenance), ``forward`` (the forward models),
``likelihood`` (likelihoods and fits), ``naming`` (the rule that names a cause from the evidence),
``selection`` (held-out scores, goodness of fit, the verdict),
``stage`` (the workflow's steps).
"""
from .catalogue import CANDIDATES, CATALOGUE, Candidate, Parameter, catalogue_table
from .emulator import Emulator, build_emulator, damping_for_restitution
from .forward import Forward
from .likelihood import Fit, Model
from .observations import PROVENANCE_FILE, STATUSES, Observations, load_provenance, observations, status
from .naming import Settings, evidence_nats, name_cause, penalty_nats
from .selection import (active_candidates, analyse, gof_tests, heldout, physical_parameters,
                        trial_folds, untested)
from .stage import emulator_from_runs, run_stage

__all__ = ["CANDIDATES", "CATALOGUE", "Candidate", "Parameter", "catalogue_table", "Emulator", "build_emulator",
           "damping_for_restitution", "Forward", "Fit", "Model", "PROVENANCE_FILE", "STATUSES", "Observations",
           "load_provenance", "observations", "status", "Settings", "evidence_nats", "name_cause", "penalty_nats",
           "active_candidates", "analyse", "gof_tests",
           "heldout", "physical_parameters", "trial_folds", "untested", "emulator_from_runs", "run_stage"]
