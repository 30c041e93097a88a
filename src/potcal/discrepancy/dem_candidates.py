"""What the calibrated pot gets wrong, searched in the DEM itself (issue 36): each candidate mechanism is a
setting of the engine (or of the virtual sensor on the stored plate contacts) with one parameter and a
physical range; it is dropped on a small design over that parameter at every measured height, each design
point recalibrated to the study's two targets (the pot force and the whole-pot restitution at the calibration
height, through X9 and u), and scored on the heights it was not fitted to.

The model of a candidate c at parameter theta: ln F(h; theta) at the measured heights h, from DEM drops at
the design values of theta (each recalibrated), interpolated linearly in theta (or ln theta) between them.
The data: the measured mean pot force per height with its standard error (the sheets' trial scatter over
sqrt(n), or the assumed trial CV where the sheets do not measure it) and the model's own scatter (the
replicate packings' spread).  Held out: each height other than the calibration height is predicted by the
theta fitted to the others (least squares in ln F); its score is the log predictive density there.  The
evidence for c is its summed held-out log density minus the baseline's, less ln(N)/2 for the parameter.
A candidate whose fit lies at the edge of its physical range is reported as implausible and not named,
unless its response is flat there (the mechanism no longer acts: a plate limit above every contact's
pressure), where the fit is a bound, not a value (:func:`range_edge`).  The design is refined where the fits
land: the physical candidates with evidence are dropped again at their fitted parameter (or halfway to the
edge they sit at) and scored again (:func:`refinement_points`), so that a fit does not rest on interpolation
between distant points.  Pairs are scored on the sum of the two candidates' effects on ln F (additive in log
force; labelled so), and named only where the pair beats each of its halves alone by the threshold.

``CANDIDATES`` lists them; :func:`design_and_score` drops the design, refines it and scores it (:func:`score`
ranks them); :func:`name_cause` gives the verdict.
"""
from __future__ import annotations

import itertools
import json
import math
from contextlib import contextmanager
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class DemCandidate:
    name: str
    kind: str              # "physical": a setting of the drop; "measurement": the virtual sensor's reading
    parameter: str         # the drop parameter (paper units) it sets, or the sensor setting
    unit: str
    lower: float
    upper: float
    log_scale: bool
    source: str            # where the physical range comes from
    signature: str         # what it does to the force against height
    off: float | None = None   # the parameter's value in the baseline model (None: the mechanism absent)

    def grid(self, n=3):
        """The design values of the parameter: n points spanning its physical range."""
        if self.log_scale:
            return list(np.geomspace(self.lower, self.upper, n))
        return list(np.linspace(self.lower, self.upper, n))


CANDIDATES = (
    DemCandidate(
        "plate_yield_pressure", "physical", "yield_pressure_pot_steel_MPa", "MPa", 0.03, 1.0, True,
        "Thornton's limiting pressure of the pot on the plate: the baseline takes the pot's ultimate stress (Table 3's "
        "X10 mid-range, 0.11 MPa); the range spans half the bottom of X10's range to a compacted substrate's compressive "
        "strength (order 1 MPa)",
        "a higher limit stiffens the first contact of the base and lifts the force most at low speed",
        off=None),
    DemCandidate(
        "bond_crushing", "physical", "bond_compressive_strength_MPa", "MPa", 0.002, 0.2, True,
        "a crushing plateau of the substrate in compression: from a loose peat substrate's few kPa up to above X10's "
        "range (the paper's bond strengths, 0.06-0.16 MPa)",
        "the force stops growing with speed once the bonds crush: flatter at high speed", off=None),
    DemCandidate(
        "bond_damage", "physical", "ultimate_stress_MPa", "MPa", 0.003, 0.06, True,
        "bond strength below the paper's X10 range (0.06-0.16 MPa): bonds break in the impact",
        "bonds breaking soften the pot more the harder the impact", off=None),
    DemCandidate(
        "rate_dependent_damping", "physical", "damping_time_pot_steel_s", "s", 1.0e-6, 1.0e-4, True,
        "Kuwabara-Kono viscoelastic damping at the pot-plate contact: dissipative times of soft wet media, "
        "1 us to 0.1 ms (the contact lasts about 7 ms)",
        "dissipation that grows with speed: force and rebound lower at high speed", off=0.0),
    DemCandidate(
        "sensor_scan_rate", "measurement", "scan_interval_ms", "ms", 10.0, 40.0, True,
        "the I-Scan mat scans at up to 100 Hz (the paper does not state its rate): from 10 ms between frames at "
        "100 Hz to 40 ms at 25 Hz; the reading is the largest frame, averaged over the frame's phase",
        "frames miss the peak of a pulse of a few ms, less so for the longer pulses of the lower drops", off=None),
    DemCandidate(
        "sensor_saturation", "measurement", "saturation_MPa", "MPa", 0.02, 0.179, True,
        "each sensel of the 5250 mat clips at 0.179 MPa at its nominal sensitivity, lower at a higher sensitivity "
        "setting",
        "the most loaded sensels under-read: flatter at high force", off=None),
    DemCandidate(
        "sensor_sensel_area", "measurement", "sensels_per_cm2", "1/cm^2", 1.0, 10.0, True,
        "3.2 sensels per cm^2 for the 5250 mat; F = P A sums the loaded sensels, so the force does not depend on "
        "the sensel area unless sensels are read below a threshold",
        "none on the force (a control: a candidate the data cannot see)", off=None),
)
BY_NAME = {c.name: c for c in CANDIDATES}


# ----------------------------------------------------------------------------- the model of a candidate
def interpolate(grid, values, theta, log_scale):
    """ln F at ``theta`` from the design ``grid`` (increasing) and its ln F ``values`` (rows: design points,
    columns: heights), linear in theta or ln theta, held constant beyond the grid's ends."""
    g = np.log(grid) if log_scale else np.asarray(grid, float)
    t = math.log(theta) if log_scale else float(theta)
    v = np.asarray(values, float)
    return np.array([np.interp(t, g, v[:, k]) for k in range(v.shape[1])])


def fit_theta(grid, values, y, s, mask, log_scale, n_search=81):
    """The parameter (within the grid's span) that minimises sum over ``mask`` of ((ln y - ln F)/s)^2, by a dense
    search then a golden-section refinement; returns (theta, chi2)."""
    g = np.asarray(grid, float)
    lo, hi = (math.log(g[0]), math.log(g[-1])) if log_scale else (g[0], g[-1])

    def chi2(t):
        th = math.exp(t) if log_scale else t
        r = (np.log(y) - interpolate(grid, values, th, log_scale)) / s
        return float(np.sum(r[mask] ** 2))

    ts = np.linspace(lo, hi, n_search)
    cs = [chi2(t) for t in ts]
    k = int(np.argmin(cs))
    a, b = ts[max(k - 1, 0)], ts[min(k + 1, n_search - 1)]
    phi = (math.sqrt(5.0) - 1.0) / 2.0
    c, d = b - phi * (b - a), a + phi * (b - a)
    for _ in range(40):
        if chi2(c) < chi2(d):
            b, d = d, c
            c = b - phi * (b - a)
        else:
            a, c = c, d
            d = a + phi * (b - a)
    t = 0.5 * (a + b)
    best = min((t, chi2(t)), (ts[k], cs[k]), key=lambda p: p[1])
    return (math.exp(best[0]) if log_scale else best[0]), best[1]


def log_density(y, mean_log, s):
    """ln N(ln y; mean_log, s^2) of a measured mean y (per height)."""
    r = (np.log(y) - mean_log) / s
    return -0.5 * r * r - np.log(s) - 0.5 * math.log(2.0 * math.pi)


def held_out(grid, values, y, s, calibration, log_scale):
    """Leave one height out over the heights other than ``calibration`` (an index): theta fitted to the
    others, the held-out height's log density at it.  Returns (total log density, per-height log density,
    per-height predictions, per-height fitted theta)."""
    n = len(y)
    others = [k for k in range(n) if k != calibration]
    dens, pred, thetas = np.full(n, np.nan), np.full(n, np.nan), np.full(n, np.nan)
    for k in others:
        mask = np.zeros(n, bool)
        mask[[o for o in others if o != k]] = True
        th, _ = fit_theta(grid, values, y, s, mask, log_scale)
        m = interpolate(grid, values, th, log_scale)
        dens[k] = log_density(y[k], m[k], s[k])
        pred[k] = math.exp(m[k])
        thetas[k] = th
    return float(np.nansum(dens)), dens, pred, thetas


@dataclass
class CandidateResult:
    name: str
    grid: list
    log_force: np.ndarray          # (design points, heights), each point recalibrated
    log_scale: bool

    def table(self, heights):
        return {f"{h:g}": [float(math.exp(v)) for v in self.log_force[:, k]] for k, h in enumerate(heights)}


def score(results: dict, baseline_log_force, y, s, calibration, threshold_nats=math.log(100.0), alpha=0.001,
          n_data=None, joint=None):
    """The held-out evidence of every candidate (and of every pair) against the baseline.

    ``results``: {name: CandidateResult}; ``baseline_log_force``: ln F of the calibrated model per height; y,
    s: measured mean force and the standard error of its log per height; ``calibration``: the index of the
    calibration height; ``joint``: {(physical, measurement): JointResult}, the pairs whose measurement was read
    off the physical points' own contacts (scored on that design); the other pairs are scored on their effects
    added in ln F.  Returns (rows sorted by evidence, the baseline's held-out log density)."""
    from scipy import stats

    n = len(y) if n_data is None else int(n_data)
    penalty = 0.5 * math.log(max(n, 2))
    base = np.asarray(baseline_log_force, float)
    others = [k for k in range(len(y)) if k != calibration]
    base_dens = float(np.sum(log_density(y[others], base[others], s[others])))
    base_chi2 = float(np.sum(((np.log(y) - base) / s)[others] ** 2))
    rows = []
    for name, r in results.items():
        total, dens, pred, thetas = held_out(r.grid, r.log_force, y, s, calibration, r.log_scale)
        th_all, chi2 = fit_theta(r.grid, r.log_force, y, s, np.isin(np.arange(len(y)), others), r.log_scale)
        edge, bound = range_edge(th_all, r, s)
        dof = max(len(others) - 1, 1)
        rows.append({"candidate": name, "kind": BY_NAME[name].kind if name in BY_NAME else "single",
                     "theta": th_all, "theta_at_range_edge": edge, "theta_bound": bound, "chi2": chi2, "dof": dof,
                     "gof_p": float(stats.chi2.sf(chi2, dof)), "heldout_log_density": total,
                     "evidence_nats": total - base_dens - penalty,
                     "heldout_prediction_N": {str(k): float(pred[k]) for k in others},
                     "heldout_theta": {str(k): float(thetas[k]) for k in others}})
    # pairs: effects added in ln F (each candidate's effect against the baseline), fitted jointly on a grid
    names = sorted(results)
    joint = joint or {}
    for a, b in itertools.combinations(names, 2):
        jr = joint.get((a, b)) or joint.get((b, a))
        rows.append(_joint_pair_row(jr, base, y, s, base_dens, penalty, others) if jr is not None else
                    _pair_row(results[a], results[b], base, y, s, base_dens, penalty, others))
    rows.sort(key=lambda r: -r["evidence_nats"])
    single = {r["candidate"]: r["evidence_nats"] for r in rows if r["kind"] != "pair"}
    for r in rows:
        r["passes_gof"] = bool(r["gof_p"] >= alpha)
        # a pair's second cause must earn its own evidence: the pair beats each of its halves alone by the
        # threshold (nested models: otherwise the pair is one cause and a parameter fitted to noise)
        if r["kind"] == "pair":
            r["gain_over_best_half_nats"] = r["evidence_nats"] - max(single[n] for n in r["candidate"].split("+"))
        earned = r["kind"] != "pair" or r["gain_over_best_half_nats"] >= threshold_nats
        r["named_if_best"] = bool(r["evidence_nats"] >= threshold_nats and r["passes_gof"] and earned
                                  and not r["theta_at_range_edge"])
    baseline = {"heldout_log_density": base_dens, "chi2": base_chi2, "dof": len(others),
                "gof_p": float(stats.chi2.sf(base_chi2, len(others)))}
    return rows, baseline


def _at_edge(theta, grid, log_scale, share=0.02):
    g = np.asarray(grid, float)
    if log_scale:
        t, lo, hi = math.log(theta), math.log(g[0]), math.log(g[-1])
    else:
        t, lo, hi = theta, g[0], g[-1]
    return bool(t <= lo + share * (hi - lo) or t >= hi - share * (hi - lo))


FLAT_SE = 0.1     # design points whose ln F differ by less than this many standard errors at every height: flat


def plateau(result: CandidateResult, s, end: int, flat_se=FLAT_SE):
    """The design points flat out to one ``end`` of the grid (0: the lower, -1: the upper): the index of the
    innermost point whose ln F, and every point's beyond it, is within ``flat_se`` standard errors of the end
    point's at every height (the end's own index where its neighbour already differs)."""
    v = np.asarray(result.log_force, float)
    n = len(result.grid)
    order = range(n) if end == 0 else range(n - 1, -1, -1)
    ref = v[0] if end == 0 else v[-1]
    inner = 0 if end == 0 else n - 1
    for k in order:
        if np.all(np.abs(v[k] - ref) <= flat_se * np.asarray(s, float)):
            inner = k
        else:
            break
    return inner


def range_edge(theta, result: CandidateResult, s, share=0.02, flat_se=FLAT_SE):
    """Whether a fitted ``theta`` is held at an edge of the candidate's physical range (implausible: the data
    want more than the range allows), and the bound it is instead where the response is flat at that edge.

    Where the design points at an end of the range give the same ln F (within ``flat_se`` standard errors at
    every height: the mechanism no longer acts, as a plate limit above every contact's pressure does not), every
    value from that flat stretch's inner end to the range's edge fits alike: a fit in that stretch is the
    interval (the edge and beyond), not a value pressed against a limit.  Returns (False, [low, high]) for a fit
    in such a stretch, (True, None) for one at an edge where the response still changes, (False, None)
    otherwise."""
    g = np.asarray(result.grid, float)
    gs = np.log(g) if result.log_scale else g
    t = math.log(theta) if result.log_scale else float(theta)
    tol = share * (gs[-1] - gs[0])
    upper, lower = plateau(result, s, -1, flat_se), plateau(result, s, 0, flat_se)
    if upper < len(g) - 1 and t >= gs[upper] - tol:
        return False, [float(g[upper]), float(g[-1])]
    if lower > 0 and t <= gs[lower] + tol:
        return False, [float(g[0]), float(g[lower])]
    return _at_edge(theta, result.grid, result.log_scale, share), None


class PairGrid:
    """A pair's models on a grid of its two parameters, fitted by search: ``thetas`` [(theta_a, theta_b)],
    ``log_force`` (models, heights)."""

    def __init__(self, thetas, log_force):
        self.thetas = list(thetas)
        self.log_force = np.asarray(log_force, float)

    def best(self, y, s, mask):
        """The model that fits the heights in ``mask`` best: ((theta_a, theta_b, ln F per height), chi2)."""
        chi = np.sum((((np.log(y) - self.log_force) / s) ** 2)[:, mask], axis=1)
        k = int(np.argmin(chi))
        return (*self.thetas[k], self.log_force[k]), float(chi[k])

    def held_out(self, y, s, others):
        """Leave one height out over ``others``: the pair fitted to the rest, the held-out height's log
        density and prediction there.  Returns (total log density, per-height log density, per-height
        predictions)."""
        n = len(y)
        dens, pred = np.full(n, np.nan), np.full(n, np.nan)
        for k in others:
            mask = np.zeros(n, bool)
            mask[[o for o in others if o != k]] = True
            (_, _, m), _ = self.best(y, s, mask)
            dens[k] = float(log_density(y[k], m[k], s[k]))
            pred[k] = math.exp(m[k])
        return float(np.nansum(dens)), dens, pred


def _span(grid, log_scale, n_grid):
    """``n_grid`` values over a design's range (geometric for a log-scale parameter)."""
    return list(np.geomspace(grid[0], grid[-1], n_grid) if log_scale else np.linspace(grid[0], grid[-1], n_grid))


def _pair_row(ra, rb, base, y, s, base_dens, penalty, others, n_grid=25):
    """A pair: ln F = baseline + (effect of a at theta_a) + (effect of b at theta_b), fitted on a grid."""
    def effect(r, th):
        return interpolate(r.grid, r.log_force, th, r.log_scale) - base

    pairs = [(ta, tb) for ta in _span(ra.grid, ra.log_scale, n_grid) for tb in _span(rb.grid, rb.log_scale, n_grid)]
    grid = PairGrid(pairs, [base + effect(ra, ta) + effect(rb, tb) for ta, tb in pairs])
    total, _, _ = grid.held_out(y, s, others)
    (ta, tb, _), chi2 = grid.best(y, s, np.isin(np.arange(len(y)), others))
    from scipy import stats
    dof = max(len(others) - 2, 1)
    (edge_a, bound_a), (edge_b, bound_b) = range_edge(ta, ra, s), range_edge(tb, rb, s)
    return {"candidate": f"{ra.name}+{rb.name}", "kind": "pair", "theta": [ta, tb],
            "theta_at_range_edge": edge_a or edge_b,
            "theta_bound": [bound_a, bound_b] if bound_a or bound_b else None,
            "chi2": chi2, "dof": dof, "gof_p": float(stats.chi2.sf(chi2, dof)), "heldout_log_density": total,
            "evidence_nats": total - base_dens - 2.0 * penalty, "approximation": "effects added in ln F"}


def _joint_pair_row(jr: "JointResult", base, y, s, base_dens, penalty, others):
    """A physical x measurement pair on its own design (:class:`JointResult`), fitted on its search grid
    (:meth:`JointResult.search`)."""
    from scipy import stats

    total, _, _ = jr.held_out(y, s, others)
    (ta, tb, _), chi2 = jr.best(y, s, np.isin(np.arange(len(y)), others))
    dof = max(len(others) - 2, 1)
    # each parameter's edge judged on the design's slice through the other's fit
    slice_a = CandidateResult(jr.physical, jr.grid_physical,
                              np.stack([interpolate(jr.grid_measurement, jr.log_force[i], tb, jr.log_measurement)
                                        for i in range(len(jr.grid_physical))]), jr.log_physical)
    slice_b = CandidateResult(jr.measurement, jr.grid_measurement, jr.along_physical(ta), jr.log_measurement)
    (edge_a, bound_a), (edge_b, bound_b) = range_edge(ta, slice_a, s), range_edge(tb, slice_b, s)
    names = sorted([(jr.physical, ta, bound_a), (jr.measurement, tb, bound_b)])
    bounds = [b for _, _, b in names]
    return {"candidate": "+".join(n for n, _, _ in names), "kind": "pair", "theta": [t for _, t, _ in names],
            "theta_at_range_edge": edge_a or edge_b, "theta_bound": bounds if any(bounds) else None,
            "chi2": chi2, "dof": dof, "gof_p": float(stats.chi2.sf(chi2, dof)), "heldout_log_density": total,
            "evidence_nats": total - base_dens - 2.0 * penalty,
            "approximation": JOINT}


JOINT = "measurement read off each physical design point's own plate contacts"


def name_cause(rows, baseline, alpha=0.001):
    """The verdict: the best candidate (or pair) that :func:`score` marks as nameable; else 'none' where the
    baseline passes its goodness of fit, 'unexplained' where it does not (with the nearest candidate)."""
    nameable = [r for r in rows if r["named_if_best"]]
    if nameable:
        best = nameable[0]
        return {"verdict": "named", "cause": best["candidate"], "evidence_nats": best["evidence_nats"],
                "theta": best["theta"], "theta_bound": best.get("theta_bound"), "nearest": best["candidate"]}
    nearest = rows[0]["candidate"] if rows else None
    if baseline["gof_p"] >= alpha:
        return {"verdict": "none", "cause": "none", "nearest": nearest}
    return {"verdict": "unexplained", "cause": "unexplained", "nearest": nearest,
            "nearest_evidence_nats": rows[0]["evidence_nats"] if rows else None,
            "nearest_implausible": bool(rows[0]["theta_at_range_edge"]) if rows else None}


# ----------------------------------------------------------------------------- the DEM design
@dataclass
class Model:
    """The calibrated model as the candidates start from it: the drop's parameter set (paper units, the
    fits and extras applied), config ``dem`` with its fits, the packing, the heights and the targets."""
    params: dict
    settings: dict
    packing: str
    heights_mm: list
    calibration_height_mm: float
    force_target_N: float
    restitution_target: float


def _drop(model: Model, params: dict, height_mm: float):
    """One drop of the model with ``params``: (peak force as the study reads it, restitution, the plate
    contacts)."""
    from .. import dem_stage
    from ..model.drop import run_drop

    s = model.settings
    res = run_drop(model.packing, params, height_mm * 1e-3, rayleigh_fraction=float(s["rayleigh_fraction"]),
                   start_gap=float(s["start_gap_mm"]) * 1e-3, threads=1,
                   scale_bond_radius=bool(s.get("scale_bond_radius", False)),
                   label=f"candidate {height_mm:g} mm", **dem_stage.model_conventions(s))
    force = float(res.summary[dem_stage.PEAK_FORCE_KEYS[s["peak_force"]]])
    return force, float(res.summary["restitution"] or 0.0), res.plate_contacts, res.summary["wall_seconds"]


X9 = "bond_stiffness_MN_per_m3"
U = "bond_unloading_stiffness_ratio"


def calibrated_keys(params: dict) -> list:
    """The parameters the recalibration moves: X9 for the force level, and u for the rebound where the model
    has hysteretic bonds (without them the rebound is not a target: the model has no parameter for it)."""
    return [X9, U] if params.get(U) is not None else [X9]


def recalibrate(model: Model, params: dict, jacobian, max_drops=4, force_tol=0.003, restitution_tol=0.01):
    """(X9, u) moved so that the drop at the calibration height gives the measured force and restitution (X9
    alone, to the force, for a model without u): Newton steps in (ln X9, ln u) with ``jacobian`` (d(ln F,
    ln e)/d(ln X9, ln u), the baseline's), updated by Broyden's rule.  Returns (params, the last drop's force
    and restitution, drops used, converged)."""
    return _recalibrated(model, params, jacobian, max_drops, force_tol, restitution_tol)[:4]


def _recalibrated(model: Model, params: dict, jacobian, max_drops=4, force_tol=0.003, restitution_tol=0.01):
    """:func:`recalibrate`, and the last drop's stored plate contacts as a fifth item."""
    keys = calibrated_keys(params)
    k = len(keys)
    x = np.log([params[key] for key in keys])
    target = np.log([model.force_target_N, model.restitution_target])[:k]
    tol = np.array([force_tol, restitution_tol])[:k]
    J = np.array(jacobian, float)[:k, :k]
    p = dict(params)
    f, e, contacts, _ = _drop(model, p, model.calibration_height_mm)
    drops = 1
    r = np.log([f, max(e, 1e-6)])[:k] - target
    while drops < max_drops and not np.all(np.abs(r) <= tol):
        step = np.clip(-np.linalg.solve(J, r), -math.log(3.0), math.log(3.0))
        x_new = x + step
        p = dict(params, **{key: float(math.exp(v)) for key, v in zip(keys, x_new)})
        if U in keys:
            p[U] = max(p[U], 1.0)        # u >= 1: unloading at least as stiff as loading
        f, e, contacts, _ = _drop(model, p, model.calibration_height_mm)
        drops += 1
        r_new = np.log([f, max(e, 1e-6)])[:k] - target
        dx, dr = x_new - x, r_new - r
        if float(dx @ dx) > 0:
            J = J + np.outer(dr - J @ dx, dx) / float(dx @ dx)
        x, r = x_new, r_new
    return p, (f, e), drops, bool(np.all(np.abs(r) <= tol)), contacts


def _jacobian_drop(job):
    import numba
    numba.set_num_threads(1)
    model, changes = job
    f, e, _, _ = _drop(model, dict(model.params, **changes), model.calibration_height_mm)
    return f, e


def baseline_jacobian(model: Model, mapper=map):
    """d(ln F, ln e)/d(ln X9, ln u) at the calibrated model and the calibration height, from three drops
    (X9 up 10 %, u up 20 %; two drops and the X9 column alone for a model without u), run through
    ``mapper``."""
    with_u = U in calibrated_keys(model.params)
    jobs = [(model, {}), (model, {X9: model.params[X9] * 1.1})]
    if with_u:
        jobs.append((model, {U: model.params[U] * 1.2}))
    res = list(mapper(_jacobian_drop, jobs))
    (f0, e0), (f1, e1) = res[0], res[1]
    d1, d2 = math.log(1.1), math.log(1.2)
    col_u = ([math.log(res[2][0] / f0) / d2, math.log(res[2][1] / e0) / d2] if with_u else [0.0, 1.0])
    safe = (lambda a, b: math.log(a / b) / d1 if a > 0 and b > 0 else 0.0)
    return [[math.log(f1 / f0) / d1, col_u[0]], [safe(e1, e0), col_u[1]]]


def physical_point(job):
    """One design point of a physical candidate, in a worker: recalibrated at the calibration height, then
    dropped at every height.  Where ``job["measurement"]`` lists measurement candidates with their design
    values ([(name, grid)]), each is read off this point's own stored plate contacts too (the physical x
    measurement pairs' design: :func:`joint_results_from_records`).  Returns its record."""
    import numba
    numba.set_num_threads(1)
    model, cand, theta, jac = job["model"], BY_NAME[job["candidate"]], job["theta"], job["jacobian"]
    params = dict(model.params, **{cand.parameter: float(theta)})
    params, (f_cal, e_cal), drops, ok, c_cal = _recalibrated(model, params, jac)
    forces, rest, contacts = {}, {}, {}
    for h in model.heights_mm:
        if math.isclose(h, model.calibration_height_mm):
            forces[f"{h:g}"], rest[f"{h:g}"], contacts[h] = f_cal, e_cal, c_cal
            continue
        f, e, c, _ = _drop(model, params, h)
        forces[f"{h:g}"], rest[f"{h:g}"], contacts[h] = f, e, c
    record = {"candidate": cand.name, "theta": float(theta), "X9": params[X9], "u": params.get(U),
              "recalibration_drops": drops, "recalibrated": ok, "force_N": forces, "restitution": rest}
    measurement = job.get("measurement") or []
    if measurement:
        record["readings"] = {
            name: [{k: p[k] for k in ("theta", "level", "force_N")}
                   for p in measurement_points(BY_NAME[name], grid, contacts, model.calibration_height_mm,
                                               model.force_target_N, {h: forces[f"{h:g}"] for h in contacts},
                                               with_scatter=False)]
            for name, grid in measurement}
    return record


SCAN_PHASES = 20     # frame phases averaged over for the scan-rate candidate


def sensor_readings(contacts, candidate, theta):
    """The readings the mat gives of stored plate contacts under a measurement candidate at ``theta``: one per
    frame phase for the scan rate (a trial's reading depends on where its frames fall), else one."""
    from ..model.sensor import SensorSpec, peak_force_over_phases

    if candidate.name == "sensor_scan_rate":
        return peak_force_over_phases(contacts, scan_rate=1.0e3 / float(theta), n_phases=SCAN_PHASES)[1]
    if candidate.name == "sensor_saturation":
        spec = SensorSpec(saturation=float(theta) * 1e6)
    elif candidate.name == "sensor_sensel_area":
        spec = SensorSpec(sensels_per_cm2=float(theta))
    else:
        raise ValueError(candidate.name)
    return np.array([clipped_peak_force(contacts, spec)])


_FRAMES: dict = {}       # the mat's unclipped frames of the last 4 contact records read (see clipped_peak_force)


def _unclipped_frames(contacts, spec):
    """The mat's sensel pressures (Pa, unclipped) at every stored sample of ``contacts`` (frames at 100 kHz,
    finer than the records), for the mat geometry of ``spec``, in decreasing order of their sum over the
    sensels, and those sums: (frames, sums).  Kept for the last few records read, which the design reads again
    and again at other force levels and limits."""
    from dataclasses import replace

    from ..model.sensor import read_sensor

    force = contacts["normal_force"] if isinstance(contacts, dict) else None
    key = (id(force), spec.side, spec.sensels_per_cm2, spec.centre_x, spec.centre_y)
    hit = _FRAMES.get(key)
    if hit is not None and hit[0] is force:
        return hit[1]
    raw = replace(spec, saturation=math.inf, noise_threshold=0.0, levels=None)
    frames = read_sensor(contacts, scan_rate=1.0e5, spec=raw, keep_frames=True).frames
    frames = np.zeros((0, spec.n_side, spec.n_side)) if frames is None or frames.size == 0 else frames
    # the frames in decreasing order of their unclipped sum, which bounds what the mat can read of them
    totals = np.sum(np.maximum(frames, 0.0), axis=(1, 2))
    order = np.argsort(-totals, kind="stable")
    frames, totals = frames[order], totals[order]
    if force is not None:
        if len(_FRAMES) >= 4:   # one record per height: up to about 60 MB each at 10 sensels per cm2
            _FRAMES.pop(next(iter(_FRAMES)))
        _FRAMES[key] = (force, (frames, totals))   # the array itself kept: its id cannot be reused while cached
    return frames, totals


def clipped_peak_force(contacts, spec, level=1.0, batch=64):
    """The largest force the mat ``spec`` reads at any stored sample of ``contacts`` with every contact force
    times ``level``: each sensel's pressure clipped, thresholded and quantised by the sensor's response
    (:func:`potcal.model.sensor.sensor_response`), summed over the sensels, times the sensel area.

    Exact, without reading every frame: the response never reads a sensel above its pressure (clipping,
    flooring to a level and the noise threshold all lower it; the level's floor is taken with a 1e-9 step's
    allowance), so a frame's reading is at most ``level`` times its unclipped sum.  The frames are read in
    decreasing order of that sum, ``batch`` at a time, until the next frame's bound is below the best
    reading."""
    from ..model.sensor import sensor_response

    frames, totals = _unclipped_frames(contacts, spec)
    if frames.shape[0] == 0:
        return 0.0
    level = float(level)
    slack = (spec.saturation / int(spec.levels) * 1e-9 * spec.n_side ** 2) if spec.levels else 0.0
    best = -math.inf
    for start in range(0, frames.shape[0], int(batch)):
        if start and level * totals[start] + slack < best:
            break
        best = max(best, float(np.max(np.sum(sensor_response(level * frames[start:start + int(batch)], spec),
                                             axis=(1, 2)))))
    return best * spec.sensel_area


def sensor_reading(contacts, candidate, theta, level=1.0):
    """The mean force the mat reads from stored plate contacts, their forces times ``level``
    (:func:`scaled_contacts`), under a measurement candidate at ``theta``."""
    from ..model.sensor import SensorSpec

    if candidate.name in ("sensor_saturation", "sensor_sensel_area"):   # the frames read once, then scaled
        spec = (SensorSpec(saturation=float(theta) * 1e6) if candidate.name == "sensor_saturation"
                else SensorSpec(sensels_per_cm2=float(theta)))
        return clipped_peak_force(contacts, spec, level)
    return float(np.mean(sensor_readings(contacts if level == 1.0 else scaled_contacts(contacts, level),
                                         candidate, theta)))


def reading_scatter(contacts, candidate, theta):
    """The trial-to-trial coefficient of variation the candidate alone gives the readings (the spread over the
    frame phase of a scan; 0 for the others)."""
    r = sensor_readings(contacts, candidate, theta)
    return float(np.std(r) / np.mean(r)) if r.size > 1 and np.mean(r) > 0 else 0.0


def scaled_contacts(contacts, factor):
    """Stored plate contacts with every force times ``factor``, the pulse's shape and duration kept: the level
    a recalibrated X9 would give, to first order (a linear contact's duration changes too, as 1/sqrt of its
    stiffness; kept here so that the reading grows with the level and the level is found by bisection)."""
    out = dict(contacts)
    out["normal_force"] = np.asarray(contacts["normal_force"], float) * factor
    return out


def reference_reading(contacts):
    """What an ideal mat reads of stored plate contacts: the largest sum of compressive sensel pressures times
    the sensel area over every stored sample, on the nominal mat's sensels, nothing clipped, thresholded or
    quantised.  The measurement candidates' effects are taken against it (:func:`read_force`)."""
    from ..model.sensor import SensorSpec

    return clipped_peak_force(contacts, SensorSpec(saturation=math.inf, noise_threshold=0.0, levels=None))


def read_force(study_force, contacts, candidate, theta, level, reference):
    """The force a measurement candidate at ``theta`` reports for a drop whose force, as the study reads it, is
    ``study_force``: that force times ``level`` times the candidate's reading of the drop's contacts (their
    forces times ``level``) over an ideal mat's (``reference``: :func:`reference_reading` at level 1).  An
    inactive candidate reports the study's force times the level, whatever the study's reading misses or
    adds (its save grid, a tensile contact force) against the mat's."""
    return float(study_force) * sensor_reading(contacts, candidate, theta, level) / reference


def measurement_points(candidate, grid, contacts_by_height, calibration_height_mm, force_target_N,
                       forces_by_height, with_scatter=True):
    """The measurement candidate's design on drops whose forces, as the study reads them, are
    ``forces_by_height`` and whose stored contacts are ``contacts_by_height``: at each theta the force the
    candidate reports at every height (:func:`read_force`), with the force level scaled so that the
    calibration height reads the measured force (as a recalibrated X9 would: :func:`scaled_contacts`); with
    ``with_scatter``, the reading's own trial scatter (:func:`reading_scatter`) too."""
    out = []
    ref = {}
    for h, c in contacts_by_height.items():
        ref[h] = reference_reading(c)
        if not ref[h] > 0.0:
            raise ValueError(f"the stored plate contacts at {h:g} mm put no load on the mat: no reading to scale")
    cal = contacts_by_height[calibration_height_mm]
    f_cal, r_cal = forces_by_height[calibration_height_mm], ref[calibration_height_mm]
    for theta in grid:
        lo, hi = 0.05, 20.0
        for _ in range(40):   # the reading grows with the level: bisection in ln(level)
            mid = math.sqrt(lo * hi)
            if read_force(f_cal, cal, candidate, theta, mid, r_cal) < force_target_N:
                lo = mid
            else:
                hi = mid
        level = math.sqrt(lo * hi)
        point = {"candidate": candidate.name, "theta": float(theta), "level": level,
                 "force_N": {f"{h:g}": read_force(forces_by_height[h], c, candidate, theta, level, ref[h])
                             for h, c in contacts_by_height.items()}}
        if with_scatter:
            point["reading_cv"] = {f"{h:g}": reading_scatter(c, candidate, theta)
                                   for h, c in contacts_by_height.items()}
        out.append(point)
    return out


@contextmanager
def _mapper(workers):
    """``map`` over ``workers`` processes (the built-in map for one).  Every drop runs in the workers, forked
    before this process starts the engine's OpenMP threads (which do not survive a fork)."""
    from concurrent.futures import ProcessPoolExecutor

    if workers <= 1:
        yield map
        return
    pool = ProcessPoolExecutor(max_workers=workers)
    try:
        yield pool.map
    finally:
        pool.shutdown()


def evaluate_design(model: Model, contacts_by_height: dict, candidates=CANDIDATES, n_grid=3, workers=1,
                    n_grid_measurement=None, forces_by_height=None):
    """Every candidate's design: physical ones dropped at ``n_grid`` points (each point recalibrated;
    ``workers`` processes), measurement ones read off the baseline's stored contacts at ``n_grid_measurement``
    points (default ``n_grid``; no drops, so a dense grid costs little; ``forces_by_height``: the baseline's
    forces as the study reads them), and off each physical point's own contacts (:func:`physical_point`, for
    the pairs).  Returns (the design's records, the baseline's Jacobian)."""
    measurement = measurement_design(candidates, n_grid_measurement or n_grid)
    with _mapper(workers) as mapper:
        jac = baseline_jacobian(model, mapper)
        jobs = [{"model": model, "candidate": c.name, "theta": th, "jacobian": jac, "measurement": measurement}
                for c in candidates if c.kind == "physical" for th in c.grid(n_grid)]
        records = list(mapper(physical_point, jobs))
    if measurement and forces_by_height is None:
        raise ValueError("the measurement candidates need the baseline's forces (forces_by_height)")
    for name, grid in measurement:
        records += measurement_points(BY_NAME[name], grid, contacts_by_height, model.calibration_height_mm,
                                      model.force_target_N, forces_by_height)
    return [dict(r, design_round=0) for r in records], jac


def measurement_design(candidates, n_grid):
    """[(name, its design values)] of the measurement candidates among ``candidates``."""
    return [(c.name, c.grid(n_grid)) for c in candidates if c.kind == "measurement"]


def next_point(result: CandidateResult, theta, s, share=0.02, flat_se=FLAT_SE):
    """Where a physical candidate is dropped next, given its fitted ``theta``: at theta itself where no design
    point lies within ``share`` of the range of it (the fit rests on interpolation); halfway, in the design's
    scale, between the end point and its neighbour where the fit sits at an end whose neighbour responds
    differently (is the edge binding, or is the response flat before it?); else None (the fit rests on a
    design point, or on a flat end: :func:`range_edge`)."""
    g = np.log(np.asarray(result.grid, float)) if result.log_scale else np.asarray(result.grid, float)
    t = math.log(theta) if result.log_scale else float(theta)
    span = g[-1] - g[0]
    d = np.abs(g - t)
    k = int(np.argmin(d))
    if d[k] > share * span:
        return float(theta)
    if k in (0, len(g) - 1):
        nb = 1 if k == 0 else len(g) - 2
        if abs(g[k] - g[nb]) <= 2.0 * share * span or plateau(result, s, 0 if k == 0 else -1, flat_se) != k:
            return None
        mid = 0.5 * (g[k] + g[nb])
        return float(math.exp(mid)) if result.log_scale else float(mid)
    return None


def refinement_points(rows, results: dict, s, threshold_nats, max_candidates=2):
    """The next design points of the physical candidates whose fits can decide the verdict: those in the scored
    rows (singles and pairs, best first) with at least ``threshold_nats`` of evidence, the first
    ``max_candidates`` of them, each at :func:`next_point` of its fit in its best row.  Returns
    [(candidate, theta)]."""
    seen, out = [], []
    for r in rows:
        if r["evidence_nats"] < threshold_nats:
            break
        names = r["candidate"].split("+")
        thetas = list(r["theta"]) if len(names) > 1 else [r["theta"]]
        for name, theta in zip(names, thetas):
            if name in seen or name not in results or getattr(BY_NAME.get(name), "kind", None) != "physical":
                continue
            seen.append(name)
            point = next_point(results[name], theta, s)
            if point is not None:
                out.append((name, point))
            if len(seen) == max_candidates:
                return out
    return out


def design_and_score(model: Model, contacts_by_height: dict, y, s, calibration, baseline_log_force,
                     candidates=CANDIDATES, n_grid=3, n_grid_measurement=None, refinement_rounds=3,
                     threshold_nats=math.log(100.0), alpha=0.001, workers=1):
    """The stage's design and its scores: :func:`evaluate_design`, scored (:func:`score`), then up to
    ``refinement_rounds`` rounds of :func:`refinement_points` dropped and scored again, until no fit that
    matters rests on interpolation.  Returns {records, results, rows, baseline, jacobian, rounds}."""
    forces = dict(zip(model.heights_mm, np.exp(np.asarray(baseline_log_force, float))))
    records, jac = evaluate_design(model, contacts_by_height, candidates, n_grid=n_grid, workers=workers,
                                   n_grid_measurement=n_grid_measurement, forces_by_height=forces)
    measurement = measurement_design(candidates, n_grid_measurement or n_grid)
    heights = model.heights_mm
    results, joint = results_from_records(records, heights), joint_results_from_records(records, heights)
    rows, base = score(results, baseline_log_force, y, s, calibration, threshold_nats, alpha, joint=joint)
    rounds = 0
    for k in range(1, refinement_rounds + 1):
        points = refinement_points(rows, results, s, threshold_nats)
        if not points:
            break
        jobs = [{"model": model, "candidate": name, "theta": theta, "jacobian": jac, "measurement": measurement}
                for name, theta in points]
        with _mapper(min(workers, len(jobs))) as mapper:
            records += [dict(r, design_round=k) for r in mapper(physical_point, jobs)]
        results, joint = results_from_records(records, heights), joint_results_from_records(records, heights)
        rows, base = score(results, baseline_log_force, y, s, calibration, threshold_nats, alpha, joint=joint)
        rounds = k
    return {"records": records, "results": results, "joint": joint, "rows": rows, "baseline": base,
            "jacobian": jac, "rounds": rounds}


def results_from_records(records, heights_mm):
    """{candidate: CandidateResult} from the design's records (ln F per design point and height).  Every point
    is used, those whose recalibration stopped short of its tolerances too (:func:`not_recalibrated` lists
    them: on a coarse pot, whose force hardly follows X9, that is most points)."""
    out = {}
    for name in sorted({r["candidate"] for r in records}):
        rs = sorted((r for r in records if r["candidate"] == name), key=lambda r: r["theta"])
        values = np.log([[max(r["force_N"][f"{h:g}"], 1e-9) for h in heights_mm] for r in rs])
        out[name] = CandidateResult(name, [r["theta"] for r in rs], values, BY_NAME[name].log_scale)
    return out


@dataclass
class JointResult:
    """A physical x measurement pair's design: the measurement candidate read off each physical design point's
    own stored plate contacts, ln F per (physical point, measurement point, height)."""
    physical: str
    measurement: str
    grid_physical: list
    grid_measurement: list
    log_force: np.ndarray          # (physical points, measurement points, heights)
    log_physical: bool
    log_measurement: bool

    def along_physical(self, theta_physical):
        """ln F (measurement points, heights) at ``theta_physical``, interpolated between the physical points."""
        v = self.log_force
        return np.stack([interpolate(self.grid_physical, v[:, j, :], theta_physical, self.log_physical)
                         for j in range(v.shape[1])])

    def at(self, theta_physical, theta_measurement):
        """ln F per height at the pair's parameters: bilinear in (theta or ln theta) between design points."""
        return interpolate(self.grid_measurement, self.along_physical(theta_physical), theta_measurement,
                           self.log_measurement)

    def search(self, n_grid=25):
        """The pair's fitting grid (:class:`PairGrid`, made once): ``n_grid`` values over each range and the
        design values themselves (where a scan's reading changes from one interval to the next)."""
        cached = self.__dict__.get("_search")
        if cached is not None and cached[0] == n_grid:
            return cached[1]

        def span(grid, log_scale):
            return sorted(set(float(v) for v in _span(grid, log_scale, n_grid)) | set(float(v) for v in grid))

        tb_all = span(self.grid_measurement, self.log_measurement)
        thetas, logs = [], []
        for ta in span(self.grid_physical, self.log_physical):
            along = self.along_physical(ta)
            thetas += [(ta, tb) for tb in tb_all]
            logs += [interpolate(self.grid_measurement, along, tb, self.log_measurement) for tb in tb_all]
        grid = PairGrid(thetas, logs)
        self.__dict__["_search"] = (n_grid, grid)
        return grid

    def best(self, y, s, mask):
        """:meth:`PairGrid.best` on :meth:`search`'s grid."""
        return self.search().best(y, s, mask)

    def held_out(self, y, s, others):
        """:meth:`PairGrid.held_out` on :meth:`search`'s grid."""
        return self.search().held_out(y, s, others)


def joint_results_from_records(records, heights_mm):
    """{(physical, measurement): JointResult} from the physical points' ``readings`` (:func:`physical_point`),
    for every pair whose physical points were all read on the same measurement design (none otherwise: the
    pair is then scored additively)."""
    out = {}
    for name in sorted({r["candidate"] for r in records if "readings" in r}):
        rs = sorted((r for r in records if r["candidate"] == name), key=lambda r: r["theta"])
        if not rs or any("readings" not in r for r in rs):
            continue
        for m in sorted(set.intersection(*(set(r["readings"]) for r in rs))):
            grids = [[p["theta"] for p in r["readings"][m]] for r in rs]
            if any(g != grids[0] for g in grids):
                continue
            order = np.argsort(grids[0])
            values = np.log([[[max(r["readings"][m][j]["force_N"][f"{h:g}"], 1e-9) for h in heights_mm]
                              for j in order] for r in rs])
            out[(name, m)] = JointResult(name, m, [r["theta"] for r in rs], [grids[0][j] for j in order], values,
                                         BY_NAME[name].log_scale, BY_NAME[m].log_scale)
    return out


def not_recalibrated(records, calibration_height_mm):
    """The design points whose recalibration stopped short of its tolerances (0.3 % in force, 1 % in
    restitution, in 4 drops): candidate, theta, and the force and restitution the last recalibration drop
    reached at the calibration height, for the reader to judge how far from its best the candidate is there."""
    key = f"{calibration_height_mm:g}"
    return [{"candidate": r["candidate"], "theta": r["theta"], "force_N": r["force_N"].get(key),
             "restitution": (r.get("restitution") or {}).get(key), "X9": r.get("X9"), "u": r.get("u")}
            for r in records if r.get("recalibrated") is False]


def planted_truth(params: dict, settings: dict, packing, heights_mm, calibration, physical=None, measurement=None):
    """The drops of a pot with an effect planted (the "measured" pot of a planted-in-the-DEM check): (force per
    height as the mat reads it, restitution at the calibration height, an index into ``heights_mm``).
    ``physical``: (candidate, value) set in the drop; ``measurement``: (candidate, value) read off the pot's
    stored plate contacts through the virtual sensor (:func:`read_force`), their forces scaled as one so that
    the calibration height reports what the pot's force is there (:func:`measurement_points`)."""
    params = dict(params, **({physical[0].parameter: physical[1]} if physical else {}))
    cal_h = heights_mm[calibration]
    model = Model(params, settings, packing, list(heights_mm), cal_h, 1.0, 1.0)
    forces, contacts, e_cal = [], {}, None
    for h in heights_mm:
        f, e, c, _ = _drop(model, params, h)
        forces.append(f)
        contacts[h] = c
        if h == cal_h:
            e_cal = e
    if measurement:
        read = measurement_points(measurement[0], [measurement[1]], contacts, cal_h, forces[calibration],
                                  dict(zip(heights_mm, forces)), with_scatter=False)[0]
        forces = [read["force_N"][f"{h:g}"] for h in heights_mm]
    return np.array(forces), float(e_cal)


# ----------------------------------------------------------------------------- the stage
def measured_means(raw_dir, specimen="pot", assumed_trial_cv=0.056):
    """Per measured height (mm, increasing) of ``specimen``: the geometric mean force (N) and the standard
    error of its log, from the sheets (potcal.discrepancy.observations: only the per-height means are
    evidence where the sheets' per-trial forces are not measured, with the assumed trial scatter)."""
    from ..sheets import read_raw_dir
    from .observations import observations

    obs = observations(read_raw_dir(raw_dir), raw_dir, assumed_trial_cv)
    t = obs.trials[obs.trials.specimen == specimen]
    heights, y, se = [], [], []
    for h_m, g in sorted(t.groupby("drop_height_m"), key=lambda kv: kv[0]):
        logs = np.log(g.force_N.to_numpy(float))
        sigma = obs.sigma_force if obs.sigma_force is not None else float(np.std(logs, ddof=1))
        heights.append(round(h_m * 1e3, 6))
        y.append(float(np.exp(logs.mean())))
        se.append(sigma / math.sqrt(len(logs)))
    return heights, np.array(y), np.array(se), obs.notes


def model_scatter(observations_by_height: dict) -> float:
    """The model's own scatter in ln F of one packing: the replicate packings' SD of ln F at each height,
    pooled over the heights (0 with one packing)."""
    ss, dof = 0.0, 0
    for forces in observations_by_height.values():
        f = np.log(np.asarray(forces, float))
        if f.size > 1:
            ss += float(np.sum((f - f.mean()) ** 2))
            dof += f.size - 1
    return math.sqrt(ss / dof) if dof else 0.0


def stage_inputs(val_summaries, specimen="pot"):
    """From the validation runs' summaries of ``specimen``: {height: {seed: (run folder, summary)}}."""
    from pathlib import Path

    from ..io import read_json

    runs = {}
    for path in val_summaries:
        s = read_json(path)
        if s.get("specimen", "pot") != specimen:
            continue
        runs.setdefault(float(s["drop_height_mm"]), {})[int(s["seed"])] = (Path(path).parent, s)
    return runs


def extension_candidate(rows, verdict):
    """The candidate the extension reruns: the named cause, else the best-scoring single candidate (labelled
    nearest).  A named physical x measurement pair scored on its joint design is rerun as the pair (the
    physical half in the drops, the measurement read off their contacts); another named pair (its effects
    added in ln F, which no drop can run) through its better half, labelled so."""
    singles = [r for r in rows if r["kind"] != "pair"]
    if verdict["verdict"] == "named" and "+" not in verdict["cause"]:
        return next(r for r in singles if r["candidate"] == verdict["cause"]), "named cause"
    named = next((r for r in rows if r["candidate"] == verdict.get("cause") and r["kind"] == "pair"), None)
    if verdict["verdict"] == "named" and named is not None and named.get("approximation") == JOINT:
        return named, "named pair"
    if verdict["verdict"] == "named":
        halves = verdict["cause"].split("+")
        return next(r for r in singles if r["candidate"] in halves), "the better half of the named pair"
    return singles[0], "nearest candidate (not named)"


def run_stage(val_summaries, packings: dict, settings: dict, raw_dir, restitution_target, calibration_height_mm,
              out: dict, threshold_nats=math.log(100.0), gof_alpha=0.001, assumed_trial_cv=0.056, n_grid=3,
              workers=1, candidates=CANDIDATES, n_boot=500, emulator=None, n_grid_measurement=None,
              refinement_rounds=3):
    """The DEM candidate stage: the design dropped, refined and scored on held-out heights
    (:func:`design_and_score`), the verdict (:func:`name_cause`), and the extension (:func:`extended_model`: the named cause,
    or the nearest candidate, rerun on every packing; its held-out gain).  ``packings``: {seed: the packing's
    folder}, the first seed the design's; ``emulator``: the emulator stage's JSON, checked against the DEM
    (:func:`emulator_check`); ``settings``: config ``dem`` with the fits applied;
    ``restitution_target``: the measured whole-pot restitution at the calibration height; ``out``: paths
    {design, candidates, verdict}.  Returns the verdict."""
    from pathlib import Path

    import pandas as pd

    from ..io import write_json
    from ..model.sensor import load_contacts

    runs = stage_inputs(val_summaries)
    heights, y, se, notes = measured_means(raw_dir, "pot", assumed_trial_cv)
    missing = [h for h in heights if h not in runs]
    if missing:
        raise ValueError(f"no validation run of the pot at {missing} mm (the measured heights)")
    cal = int(np.argmin([abs(h - calibration_height_mm) for h in heights]))
    if not math.isclose(heights[cal], calibration_height_mm):
        raise ValueError(f"the calibration height {calibration_height_mm:g} mm is not a measured height {heights}")
    first = min(runs[heights[cal]])
    seeds = sorted(set.intersection(*(set(runs[h]) for h in heights)))
    forces = {h: [runs[h][k][1]["impact_force_N"] for k in seeds] for h in heights}
    sigma_model = model_scatter(forces)
    s = np.sqrt(se ** 2 + sigma_model ** 2)
    baseline = np.log([runs[h][first][1]["impact_force_N"] for h in heights])
    contacts = {k: {h: load_contacts(runs[h][k][0] / "plate_contacts.npz") for h in heights} for k in seeds}
    model = Model(dict(runs[heights[cal]][first][1]["parameters_paper_units"]), dict(settings),
                  str(packings[first]), list(heights), heights[cal], float(y[cal]), float(restitution_target))
    d = design_and_score(model, contacts[first], y, s, cal, baseline, candidates, n_grid=n_grid,
                         n_grid_measurement=n_grid_measurement, refinement_rounds=refinement_rounds,
                         threshold_nats=threshold_nats, alpha=gof_alpha, workers=workers)
    records, results, rows, base, jac = d["records"], d["results"], d["rows"], d["baseline"], d["jacobian"]
    verdict = name_cause(rows, base, gof_alpha)
    verdict["refinement_rounds"] = d["rounds"]
    verdict["not_recalibrated"] = not_recalibrated(records, heights[cal])
    row, label = extension_candidate(rows, verdict)
    if row["kind"] == "pair":         # a named pair on its joint design: the physical half dropped, the other read
        (p_name, p_theta), (m_name, m_theta) = sorted(zip(row["candidate"].split("+"), row["theta"]),
                                                      key=lambda nt: BY_NAME[nt[0]].kind != "physical")
        extended = extended_model(model, BY_NAME[p_name], p_theta, jac, {k: packings[k] for k in seeds}, contacts,
                                  workers=workers, measurement=(BY_NAME[m_name], m_theta))
        gain_model = d["joint"][(p_name, m_name)]
    else:
        extended = extended_model(model, BY_NAME[row["candidate"]], row["theta"], jac,
                                  {k: packings[k] for k in seeds}, contacts, workers=workers,
                                  forces={k: {h: runs[h][k][1]["impact_force_N"] for h in heights} for k in seeds})
        gain_model = results[row["candidate"]]
    table = extension_table(heights, y, se, {k: {h: runs[h][k][1]["impact_force_N"] for h in heights}
                                             for k in seeds}, extended, trial_cv=assumed_trial_cv)
    verdict["extension_account"] = extension_account(row, table, assumed_trial_cv, heights[cal])
    if emulator is not None:   # the emulator stage's pre-screen, checked against the DEM it stands for
        verdict["emulator_check"] = emulator_check(emulator, runs, heights)
    verdict["extension"] = {"label": label, **extended, **table,
                            **heldout_gain(gain_model, baseline, y, s, cal, n_boot=n_boot)}
    verdict.update({
        "heights_mm": heights, "calibration_height_mm": heights[cal], "measured_force_N": y.tolist(),
        "log_standard_error": s.tolist(), "measurement_log_se": se.tolist(), "model_log_scatter": sigma_model,
        "baseline_force_N": np.exp(baseline).tolist(), "baseline": base, "jacobian_lnF_lne_per_lnX9_lnu": jac,
        "packing_seed": first, "seeds": seeds, "notes": notes, "threshold_nats": threshold_nats,
        "gof_alpha": gof_alpha, "scores": rows,
        "catalogue": [{"name": c.name, "kind": c.kind, "parameter": c.parameter, "unit": c.unit,
                       "range": [c.lower, c.upper], "source": c.source, "signature": c.signature}
                      for c in candidates]})
    design = pd.DataFrame([{"candidate": r["candidate"], "theta": r["theta"],
                            **{f"force_{h:g}mm_N": r["force_N"][f"{h:g}"] for h in heights},
                            **{k: r.get(k) for k in ("X9", "u", "level", "recalibration_drops", "recalibrated",
                                                     "design_round")}}
                           for r in records] + pair_design_rows(records, heights))
    for key, path in out.items():
        Path(path).parent.mkdir(parents=True, exist_ok=True)
    design.to_csv(out["design"], index=False)
    pd.DataFrame([{k: (json.dumps(_jsonable(v)) if isinstance(v, (dict, list)) else v) for k, v in r.items()}
                  for r in rows]).to_csv(out["candidates"], index=False)
    verdict = _jsonable(verdict)
    write_json(verdict, out["verdict"])
    return verdict


def pair_design_rows(records, heights):
    """design.csv's rows of the physical x measurement pairs: each physical point's reading under each
    measurement value (``theta`` the physical parameter, ``theta_measurement`` the sensor's, ``level`` the
    force scale that makes the calibration height read the measured force)."""
    rows = []
    for r in records:
        for m, points in sorted((r.get("readings") or {}).items()):
            rows += [{"candidate": f"{r['candidate']}+{m}", "theta": r["theta"], "theta_measurement": p["theta"],
                      **{f"force_{h:g}mm_N": p["force_N"][f"{h:g}"] for h in heights},
                      "X9": r.get("X9"), "u": r.get("u"), "level": p["level"],
                      "design_round": r.get("design_round")} for p in points]
    return rows


def _jsonable(value):
    """``value`` as a JSON file holds it: numpy scalars and arrays as Python numbers and lists, keys as
    strings (the project's JSON writer's own conversions, potcal.io)."""
    from ..io import _json_default
    return json.loads(json.dumps(value, default=_json_default))


def figure(design_csv, verdict: dict, path) -> None:
    """Left: the measured pot force per height (2 standard errors), the calibrated model and each candidate at
    the parameter fitted to the held-out heights; right: each candidate's held-out evidence (nats)."""
    import pandas as pd

    from ..plots import plt

    design = pd.read_csv(design_csv)
    heights = np.array(verdict["heights_mm"], float)
    y, s = np.array(verdict["measured_force_N"]), np.array(verdict["log_standard_error"])
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(12, 5.6), gridspec_kw={"width_ratios": [1.3, 1]})
    ax.errorbar(heights, y, yerr=[y - y * np.exp(-2 * s), y * np.exp(2 * s) - y], fmt="ko", capsize=3,
                label="measured (2 SE)")
    ax.plot(heights, verdict["baseline_force_N"], "k--", label="calibrated DEM")
    rows = verdict.get("scores", [])
    for r in rows:
        if r["kind"] == "pair" or r["candidate"] not in set(design.candidate):
            continue
        d = design[design.candidate == r["candidate"]].sort_values("theta")
        values = np.log(d[[f"force_{h:g}mm_N" for h in heights]].to_numpy(float))
        ax.plot(heights, np.exp(interpolate(d.theta.to_numpy(), values, r["theta"], BY_NAME[r["candidate"]].log_scale)),
                "-", lw=1, label=f"{r['candidate']} ({r['theta']:.3g} {BY_NAME[r['candidate']].unit})")
    ext = verdict.get("extension")
    if ext:
        ax.plot(heights, [r["extended_N"] for r in ext["rows"]], "b-", lw=2.5, alpha=0.6,
                label=f"extended: {ext['candidate']}" + (f" read through {ext['measurement']}" if ext.get("measurement")
                                                           else "") + f" ({ext['label']}), every packing")
    ax.set_xlabel("drop height (mm)")
    ax.set_ylabel("pot impact force (N)")
    ax.legend(fontsize=6.5, loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=2)
    top = [r for r in rows][:10]
    bx.barh([r["candidate"] for r in top][::-1], [r["evidence_nats"] for r in top][::-1],
            color=["tab:blue" if r["named_if_best"] else "0.6" for r in top][::-1])
    bx.axvline(verdict["threshold_nats"], color="k", ls=":", lw=1)
    bx.axvline(0.0, color="k", lw=0.5)
    bx.set_xlabel("held-out evidence against the calibrated DEM (nats)")
    bx.tick_params(axis="y", labelsize=7)
    fig.suptitle(f"DEM candidates: {verdict['verdict']}"
                 + (f" ({verdict['cause']})" if verdict["verdict"] == "named" else ""))
    fig.tight_layout()
    fig.savefig(path, dpi=120, bbox_inches="tight")
    plt.close(fig)


# ----------------------------------------------------------------------------- the extended model
def speed_exponent(heights_mm, forces):
    """The slope of ln F against ln v (v = sqrt(2 g h)) over the heights: F grows as v to this power."""
    v = np.sqrt(2.0 * 9.81 * np.asarray(heights_mm, float) * 1e-3)
    return float(np.polyfit(np.log(v), np.log(np.asarray(forces, float)), 1)[0])


def heldout_rmse(result: CandidateResult | None, baseline_log_force, y, s, calibration):
    """Leave-one-height-out RMSE (N) over the heights other than the calibration height: the candidate's
    prediction of each from the parameter fitted to the others (None: the calibrated model, which has none; a
    :class:`JointResult`: the pair's two parameters)."""
    others = [k for k in range(len(y)) if k != calibration]
    if result is None:
        pred = np.exp(np.asarray(baseline_log_force, float))
    elif isinstance(result, JointResult):
        pred = result.held_out(y, s, others)[2]
    else:
        pred = held_out(result.grid, result.log_force, y, s, calibration, result.log_scale)[2]
    return float(np.sqrt(np.mean((pred[others] - y[others]) ** 2)))


def heldout_gain(result: CandidateResult, baseline_log_force, y, s, calibration, n_boot=500, seed=0):
    """RMSE of the calibrated model over that of the candidate on held-out heights, with a bootstrap interval
    (the measured means redrawn within their standard errors, the candidate refitted each time)."""
    base = heldout_rmse(None, baseline_log_force, y, s, calibration)
    ext = heldout_rmse(result, baseline_log_force, y, s, calibration)
    rng = np.random.default_rng(seed)
    gains = []
    for _ in range(int(n_boot)):
        yb = y * np.exp(s * rng.standard_normal(len(y)))
        gains.append(heldout_rmse(None, baseline_log_force, yb, s, calibration)
                     / max(heldout_rmse(result, baseline_log_force, yb, s, calibration), 1e-12))
    return {"baseline_heldout_rmse_N": base, "extended_heldout_rmse_N": ext, "gain": base / max(ext, 1e-12),
            "gain_ci_95": [float(np.percentile(gains, 2.5)), float(np.percentile(gains, 97.5))],
            "bootstrap": int(n_boot)}


def _recalibration(job):
    """:func:`recalibrate` in a worker: (params, drops, converged)."""
    import numba
    numba.set_num_threads(1)
    model, params, jacobian = job
    params, _, drops, ok = recalibrate(model, params, jacobian)
    return params, drops, ok


def _seed_drop(job):
    """One drop of the extended model on one packing, in a worker: (force, restitution, the plate contacts
    where the job asks for them, else None)."""
    import numba
    numba.set_num_threads(1)
    model, params, packing, h, keep = job
    f, e, c, _ = _drop(Model(**{**model.__dict__, "packing": packing}), params, h)
    return f, e, (c if keep else None)


def _read_through(out, candidate, theta, contacts, forces, model):
    """``out`` with the measurement ``candidate`` at ``theta`` read off ``contacts`` ({seed: {height: stored
    plate contacts}}) of drops whose forces, as the study reads them, are ``forces`` ({seed: {height: F}}):
    the force level that makes the first seed's calibration height read the measured force, and every seed's
    reported force (:func:`read_force`) and trial scatter at every height."""
    heights = model.heights_mm
    first = min(contacts)
    level = measurement_points(candidate, [theta], contacts[first], model.calibration_height_mm,
                               model.force_target_N, forces[first], with_scatter=False)[0]["level"]
    out["level"] = level
    out["force_N"] = {str(seed): {f"{h:g}": read_force(forces[seed][h], c[h], candidate, theta, level,
                                                       reference_reading(c[h]))
                                  for h in heights} for seed, c in contacts.items()}
    out["reading_cv"] = {str(seed): {f"{h:g}": reading_scatter(scaled_contacts(c[h], level), candidate, theta)
                                     for h in heights} for seed, c in contacts.items()}
    return out


def extended_model(model: Model, candidate: DemCandidate, theta, jacobian, packings: dict, contacts: dict,
                   workers=1, measurement=None, forces=None):
    """The model extended by ``candidate`` at ``theta``, recalibrated at the calibration height on the first
    packing (X9 and u for a physical candidate, the force level for a measurement one) and rerun on every
    packing at every height.  ``packings``: {seed: folder}; ``contacts``: {seed: {height: the validation run's
    stored plate contacts}} and ``forces`` ({seed: {height: their forces as the study reads them}}, for a
    measurement candidate); ``measurement``: (candidate, theta) read off the physical candidate's own drops (a
    named pair), its level set at the calibration height.  Returns {"force_N": {seed: {height: F}},
    "restitution": ..., the settings}."""
    heights = model.heights_mm
    out = {"candidate": candidate.name, "theta": float(theta)}
    if candidate.kind == "measurement":
        if forces is None:
            raise ValueError("a measurement candidate's extension needs the validation runs' forces")
        return _read_through(out, candidate, theta, contacts, forces, model)
    # every drop in the workers, the recalibration's too: a drop in this process starts the engine's OpenMP
    # threads, and a worker forked after that is killed (the pool then breaks)
    with _mapper(workers) as mapper:
        params, drops, ok = next(iter(mapper(_recalibration, [(model, dict(model.params, **{
            candidate.parameter: float(theta)}), jacobian)])))
        out.update({"X9": params[X9], "u": params.get(U), "recalibration_drops": drops, "recalibrated": ok})
        jobs = [(model, params, str(packings[seed]), h, measurement is not None)
                for seed in sorted(packings) for h in heights]
        res = list(mapper(_seed_drop, jobs))
    out["force_N"], out["restitution"], own, own_forces = {}, {}, {}, {}
    for (_, _, packing, h, _), (f, e, c) in zip(jobs, res):
        seed = next(k for k, v in packings.items() if str(v) == packing)
        out["force_N"].setdefault(str(seed), {})[f"{h:g}"] = f
        out["restitution"].setdefault(str(seed), {})[f"{h:g}"] = e
        own.setdefault(seed, {})[h] = c
        own_forces.setdefault(seed, {})[h] = f
    if measurement is not None:
        m_cand, m_theta = measurement
        out["physical_force_N"] = out.pop("force_N")
        out.update({"measurement": m_cand.name, "theta_measurement": float(m_theta)})
        _read_through(out, m_cand, m_theta, own, own_forces, model)
    return out


def extension_table(heights, y, se_measured, baseline_by_seed: dict, extended: dict, trial_cv=None):
    """Per height: the measured mean and its 95 % interval, the calibrated and the extended model (mean over
    the packings) with their errors, and whether each is inside the interval; and the speed exponents."""
    rows = []
    for k, h in enumerate(heights):
        lo, hi = y[k] * math.exp(-1.96 * se_measured[k]), y[k] * math.exp(1.96 * se_measured[k])
        b = float(np.mean([f[h] for f in baseline_by_seed.values()]))
        e = float(np.mean([f[f"{h:g}"] for f in extended["force_N"].values()]))
        row = {"drop_height_mm": h, "measured_N": float(y[k]), "interval_95_N": [lo, hi],
               "calibrated_N": b, "calibrated_error_pct": 100 * (b / y[k] - 1), "calibrated_inside": lo <= b <= hi,
               "extended_N": e, "extended_error_pct": 100 * (e / y[k] - 1), "extended_inside": lo <= e <= hi}
        if "reading_cv" in extended:
            row["extended_trial_cv"] = float(np.mean([c[f"{h:g}"] for c in extended["reading_cv"].values()]))
        rows.append(row)
    return {"rows": rows,
            "speed_exponent": {"measured": speed_exponent(heights, y),
                               "calibrated": speed_exponent(heights, [r["calibrated_N"] for r in rows]),
                               "extended": speed_exponent(heights, [r["extended_N"] for r in rows])},
            "stated_trial_cv": trial_cv}


def extension_account(row, table, stated_trial_cv, calibration_height_mm):
    """What the extended model still misses, and why its candidate is (not) named, in sentences."""
    out = []
    if not row["passes_gof"]:
        out.append(f"{row['candidate']} at {_theta_text(row['theta'])} fails the goodness of fit on the held-out heights "
                   f"(chi2 {row['chi2']:.1f} on {row['dof']} degrees of freedom, p = {row['gof_p']:.2g}).")
    if row["theta_at_range_edge"]:
        out.append(f"{row['candidate']} fits only at the edge of its physical range ({_theta_text(row['theta'])}): implausible.")
    cvs = [r.get("extended_trial_cv") for r in table["rows"] if r.get("extended_trial_cv")]
    if cvs and stated_trial_cv and max(cvs) > 3 * stated_trial_cv:
        out.append(f"At {_theta_text(row['theta'])} the readings would scatter from trial to trial with a CV of {100 * min(cvs):.0f}-"
                   f"{100 * max(cvs):.0f} % (the frames miss most of the pulse), against the {100 * stated_trial_cv:.1f} % "
                   "the paper states: the measurement contradicts it.")
    missed = [r for r in table["rows"] if not r["extended_inside"]]
    for r in missed:
        out.append(f"At {r['drop_height_mm']:g} mm the extended model gives {r['extended_N']:.2f} N against the measured "
                   f"{r['measured_N']:.2f} N ({r['extended_error_pct']:+.0f} %, outside the 95 % interval).")
    e = table["speed_exponent"]
    out.append(f"The force grows with the impact speed as v^{e['measured']:.2f} in the measurements, v^{e['calibrated']:.2f} "
               f"in the calibrated DEM and v^{e['extended']:.2f} in the extended one.")
    return out


def _theta_text(theta):
    """A fitted parameter as the sentences give it (a pair's two, joined)."""
    return " and ".join(f"{t:.3g}" for t in theta) if isinstance(theta, (list, tuple)) else f"{theta:.3g}"


def emulator_check(emulator_path, runs: dict, heights, tolerance_sd=3.0, floor=0.01):
    """The one-contact emulator (the emulator stage's pre-screen) against the DEM it stands for: its peak
    force, contact duration and (at every height where the pot rebounds) restitution beside the validation
    runs' mean at every height; each agrees where within ``tolerance_sd`` seed SDs, or ``floor`` (relative)
    where the seeds agree closer than that.  ``runs``: :func:`stage_inputs`'s.  Returns the table and
    whether the emulator passes (where it does not, the DEM's verdict is the stage's)."""
    from ..model.effective_contact import drop_response
    from .emulator import Emulator

    em = Emulator.read(emulator_path)
    rows, passes = [], True
    for h in heights:
        r = drop_response(em.pot_mass_kg, h * 1e-3, em.stiffness, em.exponent, em.damping_ratio)
        row = {"drop_height_mm": h}
        for name, em_value, key in (("peak_force_N", r["peak_force"], "impact_force_N"),
                                    ("contact_duration_s", r["contact_duration"], "contact_duration_s"),
                                    ("restitution", r["restitution"], "restitution")):
            values = [s[key] for _, s in runs[h].values() if s.get(key) is not None]
            if not values:
                continue
            mean, sd = float(np.mean(values)), float(np.std(values, ddof=1)) if len(values) > 1 else 0.0
            ok = abs(em_value - mean) <= max(tolerance_sd * sd, floor * abs(mean))
            passes &= bool(ok)
            row.update({f"{name}_emulator": float(em_value), f"{name}_dem": mean, f"{name}_dem_sd": sd,
                        f"{name}_agrees": bool(ok)})
        rows.append(row)
    return {"rows": rows, "passes": bool(passes), "tolerance": f"{tolerance_sd:g} seed SDs or {100 * floor:g} %"}
