"""End to end: `snakemake --cores 2` in replay mode, started in another folder than the repo's; bad input
stops it cleanly."""

import json
import re

import pandas as pd
import pytest

from support import copy_project, ensure_chromium, paper_table, snakemake


UMASK = 0o027


@pytest.fixture(scope="module")
def replay(tmp_path_factory):
    """The repo's Snakefile run in an empty folder (`-s .../Snakefile --directory run`) under umask 027."""
    run = tmp_path_factory.mktemp("run")
    res = snakemake(run, "--config", "responses=paper", umask=UMASK)
    assert res.returncode == 0, res.stderr[-4000:]
    return run


def test_runs_from_another_folder_with_the_users_permissions(replay):
    """Outputs land in the working folder, with 0666 less the umask (not mkstemp's 0600)."""
    files = [p for p in (replay / "results").rglob("*") if p.is_file()]
    assert len(files) > 40 and (replay / "results" / "paper" / "report.html") in files
    modes = {str(p.relative_to(replay)): oct(p.stat().st_mode & 0o777) for p in files}
    assert set(modes.values()) == {oct(0o666 & ~UMASK)}, modes
    leftovers = [p for p in files if ".tmp" in p.name]
    assert not leftovers


def test_tables_exist_with_fixed_columns(replay):
    T = replay / "results" / "paper" / "tables"
    assert list(pd.read_csv(T / "pb_effects.csv").columns[:6]) == [
        "factor", "effect", "sum_of_squares", "contribution_pct", "rank", "lenth_p"]
    an = pd.read_csv(T / "bbd_anova.csv")
    assert list(an.columns) == ["source", "sum_of_squares", "df", "mean_square", "F_value", "p_value"]
    assert an.source.tolist() == ["Model", "X5", "X9", "X11", "X5:X9", "X5:X11", "X9:X11", "X5^2", "X9^2", "X11^2",
                                  "Residual", "Lack of Fit", "Pure Error", "Cor Total"]
    co = pd.read_csv(T / "rsm_coefficients.csv")
    assert co.term.tolist() == ["Intercept", "X5", "X9", "X11", "X5:X9", "X5:X11", "X9:X11", "X5^2", "X9^2", "X11^2"]
    fit = json.loads((T / "rsm_fit.json").read_text())
    assert {"r2", "adj_r2", "pred_r2", "cv_pct", "adeq_precision", "lack_of_fit_p"} <= set(fit)
    opt = pd.read_csv(T / "optimum.csv")
    assert {"X5", "X9", "X11", "predicted_force_N"} <= set(opt.columns) and len(opt) == 3


def test_replay_reproduces_the_paper(replay):
    T = replay / "results" / "paper" / "tables"
    fit = json.loads((T / "rsm_fit.json").read_text())
    assert (round(fit["r2"], 4), round(fit["adj_r2"], 4), round(fit["cv_pct"], 2),
            round(fit["lack_of_fit_p"], 3)) == (0.9699, 0.9312, 5.60, 0.051)
    an = pd.read_csv(T / "bbd_anova.csv").set_index("source")
    t9 = paper_table("table9_bbd_anova.csv").set_index("source")
    for src in ("Model", "X5:X9", "Lack of Fit", "Cor Total"):
        assert round(an.loc[src, "sum_of_squares"], 2) == pytest.approx(t9.loc[src, "sum_of_squares"])
    eff = pd.read_csv(T / "pb_effects.csv").set_index("factor")
    t5 = paper_table("table5_pb_significance.csv").set_index("factor")
    assert (eff["rank"] == t5["rank"]).all()
    assert (eff.effect.round(2) == t5.effect).all()
    sel = json.loads((T / "screening_selection.json").read_text())
    assert sel["selected"] == ["X5", "X9", "X11"] and not sel["pinned"]
    lv = json.loads((T / "steepest_interval.json").read_text())["levels"]
    t7 = paper_table("table7_bbd_levels.csv").set_index("factor")
    for s in ("X5", "X9", "X11"):
        assert (round(lv[s]["low"], 2), round(lv[s]["high"], 2)) == (t7.loc[s, "level_minus1"], t7.loc[s, "level_plus1"])
    cmp_ = pd.read_csv(T / "paper_comparison.csv")
    bad = cmp_[~cmp_.agrees_at_printed_precision]
    # the only disagreements are the paper's own inconsistencies, each explained
    assert len(bad) == 3 and bad.note.notna().all()


def test_report_renders_every_figure(replay):
    html = (replay / "results" / "paper" / "report.html").read_text()
    assert len(re.findall(r'<img[^>]+src="data:image/png;base64', html)) == 6
    for heading in ("Derived bulk properties", "Screening", "Steepest ascent", "Box-Behnken", "level set",
                    "printed numbers beside ours"):
        assert heading in html
    nb = json.loads((replay / "results" / "logs" / "paper" / "report.ipynb").read_text())
    outputs = [o for c in nb["cells"] if c["cell_type"] == "code" for o in c.get("outputs", [])]
    assert not [o for o in outputs if o["output_type"] == "error" or o.get("name") == "stderr"]


def test_report_reads_at_a_glance(replay):
    """A summary and contents first (every link to a section that exists), alt text on every figure,
    the comparison showing only the cells that disagree, no DEM sections (nor placeholders) in replay
    mode, and no round-off residue printed as a number."""
    html = (replay / "results" / "paper" / "report.html").read_text()
    cmp_ = pd.read_csv(replay / "results" / "paper" / "tables" / "paper_comparison.csv")
    n_ok = int(cmp_.agrees_at_printed_precision.sum())
    top = html[:html.find('id="properties"')]
    assert "Verdict:" in top and f"{n_ok} of {len(cmp_)}" in top and "Contents:" in top
    links = re.findall(r'<a href="#([a-z]+)">', top)
    assert links == ["properties", "screening", "steepest", "bbd", "optimum", "comparison"]
    for a in links:
        assert f'id="{a}"' in html
    imgs = re.findall(r"<img[^>]*>", html)
    assert imgs and all(re.search(r'alt="[^"]{20,}"', i) for i in imgs)
    section6 = html[html.find('id="comparison"'):]
    rows = re.findall(r"<tr[ >]", section6)
    assert len(rows) == 1 + (len(cmp_) - n_ok)                   # a header and the disagreeing cells only
    assert "Replay mode: the responses" not in html and "5b." not in html.replace("5b–5c", "")
    text = re.sub(r"<[^>]+>", " ", re.sub(r'src="data:[^"]*"', "", html))
    assert not re.search(r"\b\d\.\d+e-1[3-9]\b", text)            # e.g. 8.882e-15 for a zero


def test_rerun_is_a_no_op_and_resumes(replay):
    res = snakemake(replay, "--config", "responses=paper")
    assert res.returncode == 0 and "Nothing to be done" in (res.stdout + res.stderr)
    target = replay / "results" / "paper" / "tables" / "optimum.csv"
    before = target.read_text()
    target.unlink()
    res = snakemake(replay, "--config", "responses=paper")
    assert res.returncode == 0, res.stderr[-3000:]
    assert target.read_text() == before
    log = res.stdout + res.stderr
    assert "rule optimise" in log and "rule rsm_fit" not in log


def test_snakemake_report(replay):
    res = snakemake(replay, "--config", "responses=paper", "--report", "results/snakemake_report.html")
    assert res.returncode == 0, res.stderr[-3000:]
    assert (replay / "results" / "snakemake_report.html").stat().st_size > 10000


def test_own_measurements_elsewhere(tmp_path):
    """A user's sheets and output root via --config, and a bad cell: one message, nothing written."""
    work = copy_project(tmp_path / "p")
    mine = tmp_path / "lab"
    (mine).mkdir()
    for name in ("pots.csv", "bounce.csv", "tilt.csv", "impacts.csv"):
        (mine / name).write_text((work / "data" / "raw" / name).read_text())
    lines = (mine / "bounce.csv").read_text().splitlines()
    cells = lines[3].split(",")
    cells[3] = "999"  # rebound above its 350 mm drop
    lines[3] = ",".join(cells)
    (mine / "bounce.csv").write_text("\n".join(lines) + "\n")
    out = tmp_path / "out"
    res = snakemake(work, "--config", f"raw_dir={mine}", f"results_dir={out}")
    assert res.returncode != 0
    msg = res.stdout + res.stderr
    assert f"{mine}/bounce.csv, line 4 (trial 3), column 'rebound_height_mm'" in msg
    assert "not above the drop height" in msg
    assert not out.exists() or not any(out.rglob("*"))


def test_empty_results_dir_is_refused(tmp_path):
    """results_dir: '' would put the outputs at /properties, /logs: refused by the schema (a dry run)."""
    work = copy_project(tmp_path / "p")
    (work / "bad.yaml").write_text("results_dir: ''\n")
    res = snakemake(work, "--configfile", str(work / "bad.yaml"), "-n")
    assert res.returncode != 0
    assert "['results_dir']" in res.stdout + res.stderr


@pytest.mark.parametrize("setting, key", [
    ("screening:\n  alpha: 2\n", "['screening']['alpha']"),
    ("raw_dir: 5\n", "['raw_dir']"),
    ("box_behnken:\n  centre_points: two\n", "['box_behnken']['centre_points']"),
    ("steepest_ascent:\n  n_steps: 1\n", "['steepest_ascent']['n_steps']"),
    ("dem:\n  seeds: [1, 1]\n", "['dem']['seeds']"),                 # would double runs and pure error
])
def test_bad_config_names_the_key(tmp_path, setting, key):
    work = copy_project(tmp_path / "p")
    (work / "bad.yaml").write_text(setting)
    res = snakemake(work, "--configfile", str(work / "bad.yaml"), "--config", f"results_dir={tmp_path / 'out'}")
    assert res.returncode != 0
    assert key in res.stdout + res.stderr
    assert not (tmp_path / "out").exists()


def test_config_low_above_high_names_the_key(tmp_path):
    work = copy_project(tmp_path / "p")
    cfg = (work / "config" / "config.yaml").read_text().replace("low: 1.56, high: 2.60", "low: 2.60, high: 1.56")
    (work / "config" / "config.yaml").write_text(cfg)
    res = snakemake(work, "-n")
    assert res.returncode != 0
    assert "config key 'factors[10].low': expected low < high for X11" in res.stdout + res.stderr


@pytest.mark.slow
def test_report_in_a_headless_browser(replay):
    """Chromium opens the replay report: every figure loads and has alt text, every contents link lands,
    no table runs past an A4 page in print, and no console error (no script fetched from a CDN)."""
    from potcal.report_check import check

    ensure_chromium()
    res = check(replay / "results" / "paper" / "report.html")
    assert res["screen"]["figures"] == 6 and res["screen"]["tables"] > 10
    assert res["problems"] == [], res
