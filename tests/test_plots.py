"""The report's figures of the statistics (potcal/plots.py, issue 38), read back from their matplotlib artists:
what each plots (the bars, points, lines and bands, from hand-made tables), how the screening's chosen factors
are marked, and the axes' labels with their units."""
import matplotlib.colors as mcolors
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import pytest
from scipy import stats

from potcal import plots

EFFECTS = pd.DataFrame({"factor": ["X1", "X2", "X3", "X4"], "effect": [0.5, -2.0, 1.0, -0.1],
                        "lenth_p": [0.2, 0.001, 0.04, 0.9]})


def _rgba(c):
    return tuple(np.round(mcolors.to_rgba(c), 6))


@pytest.fixture(autouse=True)
def _close():
    yield
    plt.close("all")


def test_the_pareto_chart():
    fig = plots.pareto(EFFECTS, ["X2"])
    ax = fig.axes[0]
    bars = ax.patches
    # ascending |effect|: X4, X1, X3, X2; the chosen in red, the others blue (positive) or grey (negative)
    assert [b.get_width() for b in bars] == [0.1, 0.5, 1.0, 2.0]
    assert [t.get_text() for t in ax.get_yticklabels()] == ["X4", "X1", "X3", "X2"]
    assert [_rgba(b.get_facecolor()) for b in bars] == [_rgba(c) for c in ("tab:gray", "tab:blue", "tab:blue",
                                                                          "tab:red")]
    texts = [(t.get_text(), t.get_position()) for t in ax.texts]
    assert texts == [("  p=0.900", (0.1, 0)), ("  p=0.200", (0.5, 1)), ("  p=0.040", (1.0, 2)),
                     ("  p=0.001", (2.0, 3))]
    assert ax.get_xlabel() == "|effect| on impact force [N]"
    assert ax.get_title() == "Screening effects (Pareto chart)"
    assert plots.pareto(EFFECTS, [], title="Mine").axes[0].get_title() == "Mine"
    assert ax.margins()[0] == 0.25


def test_the_half_normal_plot():
    fig = plots.half_normal(EFFECTS, 0.3, ["X2", "X3"])
    ax = fig.axes[0]
    q = stats.norm.ppf(0.5 + 0.5 * (np.arange(1, 5) - 0.5) / 4)
    points = ax.collections[0]
    np.testing.assert_allclose(points.get_offsets(), np.column_stack([q, [0.1, 0.5, 1.0, 2.0]]), rtol=1e-12)
    assert [_rgba(c) for c in points.get_facecolors()] == [_rgba(c) for c in ("k", "k", "tab:red", "tab:red")]
    assert [(a.get_text(), a.xy) for a in ax.texts] == [(f, (pytest.approx(qq), a)) for f, qq, a in
                                                        zip(["X4", "X1", "X3", "X2"], q, [0.1, 0.5, 1.0, 2.0])]
    line = ax.lines[0]
    x, y = line.get_data()
    assert x[0] == 0.0 and x[-1] == pytest.approx(1.05 * q[-1]) and len(x) == 10
    assert y == pytest.approx(0.3 * x) and line.get_linestyle() == "--"
    assert line.get_label() == "Lenth PSE = 0.300 N" and ax.get_legend() is not None
    assert (ax.get_xlabel(), ax.get_ylabel()) == ("half-normal quantile", "|effect| [N]")
    assert ax.get_title() == "Half-normal plot of the screening effects"


def test_the_steepest_ascent_curve():
    path = pd.DataFrame({"step": [0, 1, 2, 3]})
    paper = pd.DataFrame({"step": [0, 1, 2, 3], "impact_force_N": [5.0, 6.0, 7.0, 8.0]})
    fig = plots.steepest_curve(path, [4.0, 6.5, 9.0, 12.0], 7.5, {"low_step": 1, "high_step": 2}, paper)
    ax = fig.axes[0]
    ours, theirs, target = ax.lines
    assert ours.get_xdata().tolist() == [0, 1, 2, 3] and ours.get_ydata().tolist() == [4.0, 6.5, 9.0, 12.0]
    assert ours.get_label() == "response" and ours.get_marker() == "o"
    assert theirs.get_ydata().tolist() == [5.0, 6.0, 7.0, 8.0] and theirs.get_label() == "paper (Table 6)"
    assert _rgba(theirs.get_color()) == _rgba("tab:gray") and theirs.get_markerfacecolor() == "none"
    assert _rgba(target.get_color()) == _rgba("tab:red")
    assert list(target.get_ydata()) == [7.5, 7.5] and target.get_label() == "target 7.50 N"
    span = ax.patches[0]
    assert (span.get_x(), span.get_x() + span.get_width()) == (1, 2) and span.get_label() == "selected interval"
    assert (ax.get_xlabel(), ax.get_ylabel()) == ("step of the steepest-ascent path", "impact force [N]")
    assert ax.get_title() == "Steepest-ascent path" and ax.get_legend() is not None
    alone = plots.steepest_curve(path, [4.0, 6.5, 9.0, 12.0], 7.5, {"low_step": 0, "high_step": 1}).axes[0]
    assert len(alone.lines) == 2


def test_predicted_against_actual():
    fig = plots.predicted_vs_actual(np.array([2.0, 5.5, 3.0]), np.array([1.5, 6.0, 3.5]))
    assert fig.get_size_inches().tolist() == [4.5, 4.5]       # square: the diagonal at 45 degrees
    ax = fig.axes[0]
    assert ax.collections[0].get_offsets().tolist() == [[1.5, 2.0], [6.0, 5.5], [3.5, 3.0]]
    diag = ax.lines[0]
    assert list(diag.get_xdata()) == [1.5, 6.0] and list(diag.get_ydata()) == [1.5, 6.0]
    assert diag.get_linestyle() == "--"
    assert (ax.get_xlabel(), ax.get_ylabel()) == ("actual impact force [N]", "predicted impact force [N]")
    assert ax.get_title() == "Quadratic model: predicted vs actual"


def test_the_force_by_height():
    trials = pd.DataFrame({"specimen": ["pot", "pot", "seedling"], "drop_height_mm": [50, 350, 50],
                           "impact_force_N": [3.0, 9.0, 3.5]})
    summary = pd.DataFrame({"specimen": ["pot", "pot", "seedling"], "drop_height_mm": [50, 350, 50],
                            "mean": [3.1, 9.2, 3.4], "ci_half_width": [0.2, 0.5, 0.3]})
    fig = plots.force_by_height(summary, trials)
    ax = fig.axes[0]
    pot, seedling = ax.collections[0], ax.collections[2]
    assert pot.get_offsets().tolist() == [[50, 3.0], [350, 9.0]] and seedling.get_offsets().tolist() == [[50, 3.5]]
    assert _rgba(pot.get_facecolors()[0])[:3] == _rgba("tab:blue")[:3]
    assert _rgba(seedling.get_facecolors()[0])[:3] == _rgba("tab:orange")[:3]
    assert [c.get_label() for c in ax.containers] == ["pot (mean ± 95 % CI)", "seedling (mean ± 95 % CI)"]
    pot_mean, seedling_mean = ax.containers[0].lines[0], ax.containers[1].lines[0]
    assert list(pot_mean.get_ydata()) == [3.1, 9.2] and list(seedling_mean.get_xdata()) == [50]
    assert _rgba(pot_mean.get_color()) == _rgba("tab:blue") and _rgba(seedling_mean.get_color()) == _rgba("tab:orange")
    bars = ax.containers[0].lines[2][0].get_segments()     # the pot's error bars: mean -+ half width
    np.testing.assert_allclose([seg[:, 1] for seg in bars], [[2.9, 3.3], [8.7, 9.7]], rtol=1e-12)
    assert (ax.get_xlabel(), ax.get_ylabel()) == ("drop height [mm]", "impact force F = P·A [N]")
    assert ax.get_title() == "Measured drop-impact force" and ax.get_legend() is not None
