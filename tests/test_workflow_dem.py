"""End to end on our DEM: the quick configuration (coarse pot, one seed) runs the whole DAG."""

import json

import numpy as np
import pandas as pd
import pytest
import yaml

from support import ROOT, copy_project, ensure_chromium, snakemake


NO_EDEM = ROOT / "tests" / "configs" / "no_edem.yaml"   # reruns that check something else skip the EDEM stage


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    work = copy_project(tmp_path_factory.mktemp("quick"))
    res = snakemake(work, "--configfile", "config/quick.yaml", timeout=1200)
    assert res.returncode == 0, (res.stdout + res.stderr)[-5000:]
    return work / "results_quick"


def test_every_table_and_the_report_exist(quick):
    D = quick / "dem"
    for rel in ("tables/pb_effects.csv", "tables/bbd_anova.csv", "tables/rsm_coefficients.csv", "tables/rsm_fit.json",
                "tables/optimum.csv", "tables/validation.csv", "tables/paper_comparison.csv", "runs.csv",
                "report.html", "figures/validation.png", "figures/force_histories.png", "figures/pot.png"):
        assert (D / rel).exists(), rel
    for rel in ("verdict.json", "candidates.csv", "residuals.csv", "catalogue.csv", "emulator.json",
                "figures/force_residuals_by_height.png", "figures/residuals_by_covariate.png",
                "figures/candidate_evidence.png"):
        assert (quick / "discrepancy" / rel).exists(), rel
    assert "Beyond the paper" in (D / "report.html").read_text()
    for rel in ("tables/edem_reproduction.csv", "tables/edem_reproduction.json", "figures/edem_reproduction.png"):
        assert (D / rel).exists(), rel
    assert "published points" in (D / "report.html").read_text()
    assert "How close any model can come to EDEM's held-out responses" in (D / "report.html").read_text()
    floors = json.loads((D / "tables" / "edem_reproduction.json").read_text())["held_out_floors"]
    assert set(floors) >= {"repeats", "monotone", "monotone_x5_edem_sign", "table4_first_order"}
    scores = json.loads((D / "tables" / "edem_reproduction.json").read_text())
    log = (quick / "logs" / "dem" / "edem_reproduction.log").read_text()   # the stage's summary, from its JSON
    assert f"Table 4 {scores['rms_log_ratio_table4']:.3f}, Tables 6+8 (held out)" in log, log
    html = (D / "report.html").read_text()
    top = html[:html.find('id="properties"')]
    assert "Verdict:" in top and "Verification at 350 mm" in top and '<a href="#discrepancy">' in top
    # one seed: the centre points repeat exactly, so the lack-of-fit test is flagged as meaningless
    anova = pd.read_csv(D / "tables" / "bbd_anova.csv").set_index("source")
    assert anova.loc["Pure Error", "sum_of_squares"] == 0.0
    assert "Degenerate statistics" in html


@pytest.mark.slow
def test_planted_dataset_through_the_workflow(tmp_path):
    """`--config raw_dir=DIR results_dir=OUT` on sheets written by `potcal synthesize`: the whole
    study runs on them and OUT/discrepancy/verdict.json names the planted cause (the stage is told the
    forward model the data came from: the reference emulator)."""
    import subprocess
    import sys

    work = copy_project(tmp_path / "p")
    raw, out = tmp_path / "planted", tmp_path / "out"
    res = subprocess.run([sys.executable, "-m", "potcal", "synthesize", "--effect", "added_mass", "--magnitude", "0.25",
                          "--seed", "5", "-o", str(raw), "--truth", str(tmp_path / "truth.json")],
                         capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    res = snakemake(work, "--configfile", "config/quick.yaml", str(NO_EDEM), "--config", f"raw_dir={raw}",
                    f"results_dir={out}",
                    "discrepancy={emulator: data/emulator/reference.json}", timeout=1200)
    assert res.returncode == 0, (res.stdout + res.stderr)[-5000:]
    verdict = json.loads((out / "discrepancy" / "verdict.json").read_text())
    assert verdict["cause"] == "added_mass", verdict
    assert (out / "dem" / "report.html").exists()


def test_runs_are_recorded_per_point_and_seed(quick):
    runs = pd.read_csv(quick / "dem" / "runs.csv")
    n_points = sum(len(pd.read_csv(quick / "dem" / "designs" / f"{s}_design.csv")) for s in ("pb", "sa", "bbd", "val"))
    assert len(runs) == n_points and runs.run_id.is_unique
    assert (runs.seed == 1).all() and (runs.impact_force_N > 0).all()
    s = json.loads((quick / "dem" / "runs" / runs.run_id[0] / "summary.json").read_text())
    for key in ("parameters_paper_units", "seed", "drop_height_mm", "peak_force_N", "contact_duration_s",
                "rebound_height_mm", "bonds_broken", "wall_seconds", "engine_version"):
        assert key in s, key
    assert (quick / "dem" / "runs" / runs.run_id[0] / "plate_contacts.npz").exists()


def test_a_drop_two_design_rows_share_is_computed_once(quick):
    """The quick BBD's repeated centre points (and its rows that repeat a steepest-ascent step) reuse one
    drop each: as many drops computed as there are distinct drops, each shared run the same as its source."""
    from potcal import dem_stage
    from potcal.layout import split_run_id

    cfg = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())
    runs = pd.read_csv(quick / "dem" / "runs.csv").set_index("run_id")
    keys = {}
    for stage in ("pb", "sa", "bbd", "val"):
        design = pd.read_csv(quick / "dem" / "designs" / f"{stage}_design.csv")
        for _, row in design.iterrows():
            keys[row.run_id] = (stage == "val", dem_stage.drop_key(row, cfg["factors"], cfg["target"]["drop_height_mm"]))
    distinct = {(keys[split_run_id(r)[0]], split_run_id(r)[2]) for r in runs.index}
    shared = runs[runs.computed_as.notna()]
    assert len(shared) > 0 and len(runs) - len(shared) == len(distinct), (len(runs), len(shared), len(distinct))
    source = runs.loc[shared.computed_as]
    assert source.computed_as.isna().all()   # a source computes its drop itself
    assert (shared.impact_force_N.to_numpy() == source.impact_force_N.to_numpy()).all()
    assert (shared.restitution.to_numpy() == source.restitution.to_numpy()).all()
    for run_id, src in shared.computed_as.items():
        assert split_run_id(run_id)[2] == split_run_id(src)[2]   # the same seed
        a, b = quick / "dem" / "runs" / run_id, quick / "dem" / "runs" / src
        assert (a / "force_history.csv").read_bytes() == (b / "force_history.csv").read_bytes()
        assert f"the same drop as {src}" in (quick / "logs" / "dem" / "runs" / f"{run_id}.log").read_text()


def test_dem_jobs_log_their_outcome_and_write_benchmarks(quick):
    """Each drop's and packing's job log ends with what it found (force, steps, wall time), the same
    numbers its summary holds, and each has Snakemake's benchmark TSV."""
    import re

    logs = quick / "logs" / "dem"
    runs = pd.read_csv(quick / "dem" / "runs.csv")
    for run_id in runs.run_id[:3]:
        s = json.loads((quick / "dem" / "runs" / run_id / "summary.json").read_text())
        text = (logs / "runs" / f"{run_id}.log").read_text()
        m = re.search(rf"{run_id}: impact force ([0-9.e+-]+) N .*?, (\d+) steps, ([0-9.]+) s wall", text)
        assert m, text
        assert float(m.group(1)) == pytest.approx(s["impact_force_N"], rel=1e-3)
        assert int(m.group(2)) == s["steps"]
        assert f"drop {run_id}: {s['steps']} steps" in text   # the progress's last line
        bench = pd.read_csv(logs / "benchmarks" / "runs" / f"{run_id}.tsv", sep="\t")
        assert {"s", "max_rss"} <= set(bench.columns) and bench["s"].iloc[0] > 0
    seed_log = (logs / "packings" / "seed1.log").read_text()
    assert re.search(r"packing seed 1: \d+ spheres of [0-9.]+ mm, solid fraction 0\.\d+", seed_log), seed_log
    assert (logs / "benchmarks" / "packings" / "seed1.tsv").exists()


def test_anova_adds_up_and_optimum_is_consistent(quick):
    """The ANOVA of the DEM's response surface against sums of squares computed here from the
    responses alone (plain numpy, not rsm.py): corrected total, the least-squares residual of the
    full quadratic, the model as their difference, pure error from the replicated design points, lack
    of fit as the rest, one term's partial SS by refitting without it; degrees of freedom by counting."""
    from itertools import combinations

    an = pd.read_csv(quick / "dem" / "tables" / "bbd_anova.csv").set_index("source")
    d = pd.read_csv(quick / "dem" / "responses" / "bbd_runs.csv")
    syms = [c[: -len("_coded")] for c in d.columns if c.endswith("_coded")]
    x = d[[f"{s}_coded" for s in syms]].to_numpy(float)
    y = d.impact_force_N.to_numpy(float)
    n, k = x.shape
    X = np.column_stack([np.ones(n)] + [x[:, i] for i in range(k)]
                        + [x[:, i] * x[:, j] for i, j in combinations(range(k), 2)] + [x[:, i] ** 2 for i in range(k)])
    p = X.shape[1]

    def sse_of(M):
        b, *_ = np.linalg.lstsq(M, y, rcond=None)
        return float(np.sum((y - M @ b) ** 2))

    sst = float(np.sum((y - y.mean()) ** 2))
    sse = sse_of(X)
    reps = {}
    for row, yi in zip(map(tuple, np.round(x, 9)), y):
        reps.setdefault(row, []).append(yi)
    ss_pe = float(sum(np.sum((np.array(v) - np.mean(v)) ** 2) for v in reps.values()))
    df_pe = sum(len(v) - 1 for v in reps.values())
    tol = dict(rel=1e-9, abs=1e-12 * max(sst, 1e-300))
    hand = {"Cor Total": (sst, n - 1), "Residual": (sse, n - p), "Model": (sst - sse, p - 1),
            "Pure Error": (ss_pe, df_pe), "Lack of Fit": (sse - ss_pe, n - p - df_pe),
            syms[0]: (sse_of(np.delete(X, 1, axis=1)) - sse, 1)}
    for source, (ss, df) in hand.items():
        assert an.loc[source, "sum_of_squares"] == pytest.approx(ss, **tol), source
        assert an.loc[source, "df"] == df, source
    level = json.loads((quick / "dem" / "tables" / "target_level_set.json").read_text())
    opt = pd.read_csv(quick / "dem" / "tables" / "optimum.csv").iloc[0]
    if level["target_reachable"]:
        assert opt.predicted_force_N == pytest.approx(level["target_N"], rel=1e-6)
    else:
        # the workflow says so, with the reachable interval, and never calls an edge point a match
        assert not opt.match and "outside the reachable range" in opt.solution
        lo, hi = level["reachable_min_N"], level["reachable_max_N"]
        assert not lo <= level["target_N"] <= hi
        assert lo - 1e-9 <= opt.predicted_force_N <= hi + 1e-9


def test_validation_covers_every_measured_height(quick):
    val = pd.read_csv(quick / "dem" / "tables" / "validation.csv")
    forces = val[val.observable == "impact_force_N"]
    assert set(forces.drop_height_mm) == {50.0, 150.0, 250.0, 350.0}
    assert set(forces.specimen) == {"pot", "seedling"}
    assert val.verification.sum() == 1
    v = val[val.verification].iloc[0]
    assert v.relative_error_pct == pytest.approx((v.simulated - v.measured) / v.measured * 100)
    # the calibrated pot's simulated force grows with drop height (more energy to dissipate)
    pot = forces[forces.specimen == "pot"].sort_values("drop_height_mm")
    assert np.all(np.diff(pot.simulated.to_numpy()) > 0)
    assert (val.observable == "restitution").any()


@pytest.mark.slow
def test_killed_run_resumes_to_the_same_results(quick, tmp_path):
    """SIGKILL in the middle of DEM runs, then the same command: the study finishes, identical to an
    uninterrupted run (one thread per job is bitwise reproducible)."""
    import os
    import signal
    import subprocess
    import sys
    import time

    work = copy_project(tmp_path / "p")
    cmd = [sys.executable, "-m", "snakemake", "--cores", "2", "--configfile", "config/quick.yaml", str(NO_EDEM)]
    proc = subprocess.Popen(cmd, cwd=work, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True)
    runs = work / "results_quick" / "dem" / "runs"
    deadline = time.time() + 300
    while time.time() < deadline and len(list(runs.glob("*/summary.json"))) < 3:
        time.sleep(0.5)
    assert proc.poll() is None, "the workflow ended before it could be killed"
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    done_before = len(list(runs.glob("*/summary.json")))
    res = subprocess.run(cmd, cwd=work, capture_output=True, text=True, timeout=1200)
    assert res.returncode == 0, (res.stdout + res.stderr)[-4000:]
    a = pd.read_csv(work / "results_quick" / "dem" / "runs.csv").set_index("run_id").sort_index()
    b = pd.read_csv(quick / "dem" / "runs.csv").set_index("run_id").sort_index()
    assert list(a.index) == list(b.index) and len(a) > done_before
    assert (a.impact_force_N.to_numpy() == b.impact_force_N.to_numpy()).all()
    for name in ("optimum.csv", "validation.csv", "bbd_anova.csv"):
        assert (work / "results_quick" / "dem" / "tables" / name).read_text() == \
            (quick / "dem" / "tables" / name).read_text(), name


def test_damaged_run_records_are_rerun(quick, tmp_path):
    """An edited record, a truncated one and a changed force history (issue 14): the next command says so
    while it parses, a job of its plan sets each aside (results_quick/dem/stale_runs/<run>-<tag>/, with a
    marker set_aside.json), reruns it instead of aggregating it, and redoes what gathers it (the responses,
    runs.csv, the discrepancy's emulator of the validation runs); a run folder deleted by hand is redone
    too; the study's tables come out as before (one thread per job is bitwise reproducible)."""
    import re
    import shutil
    from potcal.provenance import check_run, record_tag
    work = tmp_path / "p"
    shutil.copytree(quick.parent, work, symlinks=True)
    D = work / "results_quick" / "dem"
    runs = D / "runs"
    done = sorted(p for p in runs.iterdir() if (p / "summary.json").exists())
    edited, truncated = done[:2]
    changed = next(p for p in done if p.name.startswith("val"))      # the emulator reads the validation runs
    deleted = next(p for p in done if p.name.startswith("edem"))
    rec = json.loads((edited / "summary.json").read_text())
    rec["impact_force_N"] = 6.84
    (edited / "summary.json").write_text(json.dumps(rec, indent=2))
    (truncated / "summary.json").write_text((truncated / "summary.json").read_text()[:200])
    with open(changed / "force_history.csv", "a") as fh:
        fh.write("1,2,3\n")
    shutil.rmtree(deleted)
    tags = {d: record_tag(d) for d in (edited, truncated, changed)}
    gathered = [D / "responses" / f"{s}.csv" for s in ("bbd", "val", "edem")] + [
        D / "runs.csv", work / "results_quick" / "discrepancy" / "emulator.json",
        D / "tables" / "edem_reproduction.json"]
    mtimes = {f: f.stat().st_mtime_ns for f in gathered}
    res = snakemake(work, "--configfile", "config/quick.yaml", timeout=1200)
    assert res.returncode == 0, (res.stdout + res.stderr)[-4000:]
    stale = D / "stale_runs"
    for d, why in ((edited, "edited or damaged"), (truncated, "cannot be read"), (changed, "force_history.csv")):
        said = [ln for ln in res.stderr.splitlines() if f"run {d.name} is rerun: " in ln]
        assert len(said) == 1 and why in said[0], said
        assert f"stale_runs/{d.name}-{tags[d]}/" in said[0]
        assert check_run(d) is None
        marker = json.loads((stale / f"{d.name}-{tags[d]}" / "set_aside.json").read_text())
        assert why in marker["reason"] and marker["source"].endswith(f"runs/{d.name}")
        assert "summary.json" in marker["moved"] and (stale / f"{d.name}-{tags[d]}" / "summary.json").exists()
    assert re.fullmatch(r"[0-9a-f]{12}", tags[truncated])
    assert sorted(p.name for p in stale.iterdir()) == sorted(f"{d.name}-{tags[d]}" for d in tags)
    assert check_run(deleted) is None                                  # redone, without a word of staleness
    assert not any(f"run {deleted.name} is rerun" in ln for ln in res.stderr.splitlines())
    for f, t in mtimes.items():
        assert f.stat().st_mtime_ns > t, f"{f} was not redone"
    for name in ("pb_effects.csv", "optimum.csv", "validation.csv", "bbd_anova.csv", "edem_reproduction.csv"):
        assert (D / "tables" / name).read_text() == (quick / "dem" / "tables" / name).read_text(), name
    again = snakemake(work, "--configfile", "config/quick.yaml", "-n")
    assert "Nothing to be done" in again.stdout + again.stderr, (again.stdout + again.stderr)[-3000:]


def tree_state(root):
    """{relative path: (sha256, mtime in ns)} of every file under root ("dir" for a folder)."""
    import hashlib
    return {str(p.relative_to(root)): (hashlib.sha256(p.read_bytes()).hexdigest(), p.stat().st_mtime_ns)
            if p.is_file() else "dir" for p in sorted(root.rglob("*"))}


def test_a_dry_run_under_another_configuration_changes_nothing(quick, tmp_path):
    """`snakemake -n` (and --list-rules, --unlock, --summary, --lint) with a configuration that makes every
    run stale: the plan names the reruns (a set_aside_run and a simulate_point job per run), and no file
    of the results is moved, deleted, written or re-dated; the original configuration then has nothing
    to do."""
    import re
    import shutil
    work = tmp_path / "p"
    shutil.copytree(quick.parent, work, symlinks=True)
    orig = ("--configfile", "config/quick.yaml")
    settle = snakemake(work, *orig)        # the report's notebook is an input by absolute path: redone here
    assert settle.returncode == 0, (settle.stdout + settle.stderr)[-4000:]
    results = work / "results_quick"
    before = tree_state(results)
    n_runs = sum(1 for d in (results / "dem" / "runs").iterdir() if (d / "summary.json").exists())
    assert n_runs > len(pd.read_csv(results / "dem" / "runs.csv"))   # and the EDEM stage's
    other = (*orig, "--config", "dem={start_gap_mm: 0.6}")
    dry = snakemake(work, *other, "-n")
    out = dry.stdout + dry.stderr
    assert dry.returncode == 0, out[-4000:]
    said = [ln for ln in dry.stderr.splitlines() if re.match(r"run \S+ is rerun: it was computed under another "
                                                              r"configuration \(its folder is set aside into ", ln)]
    assert len(said) == n_runs, out[-4000:]
    counts = dict(re.findall(r"^(set_aside_run|simulate_point)\s+(\d+)$", out, flags=re.M))
    assert counts == {"set_aside_run": str(n_runs), "simulate_point": str(n_runs)}, out[-4000:]
    assert tree_state(results) == before
    for args in (("--list-rules",), ("--unlock",), ("--summary",), ("--lint",)):
        res = snakemake(work, *other, *args)
        assert res.returncode in ((0, 1) if args == ("--lint",) else (0,)), (res.stdout + res.stderr)[-3000:]
        assert tree_state(results) == before, args
    assert not (results / "dem" / "stale_runs").exists()
    again = snakemake(work, *orig)
    assert again.returncode == 0 and "Nothing to be done" in again.stdout + again.stderr, \
        (again.stdout + again.stderr)[-3000:]
    assert tree_state(results) == before


@pytest.mark.slow
def test_dem_report_in_a_headless_browser(quick):
    """The DEM report (every section present) in Chromium: figures load with alt text, links land, tables
    fit an A4 page in print, no console errors."""
    from potcal.report_check import check

    ensure_chromium()
    res = check(quick / "dem" / "report.html")
    assert res["screen"]["figures"] >= 12
    assert res["problems"] == [], res
