"""Second-order response surface in coded units: fit, ANOVA with lack of fit, fit statistics.

The statistics follow Design-Expert's definitions so that the paper's Table 9 can be compared cell by
cell: partial (type III) sums of squares per term, pure error from replicated design points, predicted
R^2 from PRESS, CV = sqrt(MSE) / mean(y), adequate precision = (max yhat - min yhat) / sqrt(p MSE / n).
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import combinations

import numpy as np
import pandas as pd
from scipy import stats


def quadratic_terms(factors: list[str]) -> list[str]:
    lin = list(factors)
    inter = [f"{a}:{b}" for a, b in combinations(factors, 2)]
    sq = [f"{a}^2" for a in factors]
    return lin + inter + sq


def quadratic_features(x: np.ndarray) -> np.ndarray:
    """Rows [1, x_i, x_i x_j (i<j), x_i^2] in the order of :func:`quadratic_terms`."""
    k = x.shape[1]
    cols = [np.ones(len(x))] + [x[:, i] for i in range(k)]
    cols += [x[:, i] * x[:, j] for i, j in combinations(range(k), 2)]
    cols += [x[:, i] ** 2 for i in range(k)]
    return np.column_stack(cols)


def model_matrix(coded: pd.DataFrame, factors: list[str]) -> pd.DataFrame:
    X = pd.DataFrame({"Intercept": np.ones(len(coded))}, index=coded.index)
    for f in factors:
        X[f] = coded[f].to_numpy(float)
    for a, b in combinations(factors, 2):
        X[f"{a}:{b}"] = coded[a].to_numpy(float) * coded[b].to_numpy(float)
    for a in factors:
        X[f"{a}^2"] = coded[a].to_numpy(float) ** 2
    return X


@dataclass
class QuadraticFit:
    factors: list
    coefficients: pd.Series
    anova: pd.DataFrame
    fit: dict
    fitted: np.ndarray
    observed: np.ndarray
    cov_unscaled: np.ndarray

    def predict(self, coded) -> np.ndarray:
        return quadratic_features(np.atleast_2d(np.asarray(coded, float))) @ self.coefficients.to_numpy()


def fit_quadratic(coded: pd.DataFrame, y, factors: list[str]) -> QuadraticFit:
    """Least-squares full quadratic. ``coded`` holds one row per observation (replicates repeat a point)."""
    import statsmodels.api as sm

    y = np.asarray(y, float)
    X = model_matrix(coded, factors)
    n, p = X.shape
    if n <= p:
        raise ValueError(f"a full quadratic in {len(factors)} factors has {p} terms and needs more than {p} runs; "
                         f"got {n}")
    res = sm.OLS(y, X).fit()
    coef = pd.Series(res.params.to_numpy(), index=X.columns)
    sse = float(np.sum(res.resid ** 2))
    df_res = n - p
    mse = sse / df_res
    sst = float(np.sum((y - y.mean()) ** 2))
    ss_model = sst - sse

    rows = [{"source": "Model", "sum_of_squares": ss_model, "df": p - 1}]
    Xa = X.to_numpy()
    for j, term in enumerate(X.columns):
        if term == "Intercept":
            continue
        reduced = np.delete(Xa, j, axis=1)
        beta, *_ = np.linalg.lstsq(reduced, y, rcond=None)
        sse_r = float(np.sum((y - reduced @ beta) ** 2))
        rows.append({"source": term, "sum_of_squares": sse_r - sse, "df": 1})
    rows.append({"source": "Residual", "sum_of_squares": sse, "df": df_res})

    # pure error: replicated design points (identical coded rows)
    keys = coded[factors].round(9).apply(tuple, axis=1)
    groups = pd.Series(y).groupby(keys.to_numpy())
    ss_pe = float(sum(((g - g.mean()) ** 2).sum() for _, g in groups))
    df_pe = int(sum(len(g) - 1 for _, g in groups))
    ss_lof, df_lof = sse - ss_pe, df_res - df_pe
    lof_row = {"source": "Lack of Fit", "sum_of_squares": ss_lof, "df": df_lof}
    pe_row = {"source": "Pure Error", "sum_of_squares": ss_pe, "df": df_pe}
    rows += [lof_row, pe_row, {"source": "Cor Total", "sum_of_squares": sst, "df": n - 1}]
    anova = pd.DataFrame(rows)
    anova["mean_square"] = anova.sum_of_squares / anova.df.replace(0, np.nan)
    anova.loc[anova.source == "Cor Total", "mean_square"] = np.nan
    anova["F_value"] = np.nan
    anova["p_value"] = np.nan
    is_term = ~anova.source.isin(["Residual", "Lack of Fit", "Pure Error", "Cor Total"])
    anova.loc[is_term, "F_value"] = anova.loc[is_term, "mean_square"] / mse
    anova.loc[is_term, "p_value"] = stats.f.sf(anova.loc[is_term, "F_value"], anova.loc[is_term, "df"], df_res)
    lof_p = float("nan")
    if df_pe > 0 and df_lof > 0 and ss_pe > 0:
        f_lof = (ss_lof / df_lof) / (ss_pe / df_pe)
        lof_p = float(stats.f.sf(f_lof, df_lof, df_pe))
        anova.loc[anova.source == "Lack of Fit", ["F_value", "p_value"]] = [f_lof, lof_p]
    anova["df"] = anova["df"].astype(int)

    infl = res.get_influence()
    h = infl.hat_matrix_diag
    press = float(np.sum((res.resid / (1.0 - h)) ** 2)) if np.all(h < 1 - 1e-12) else float("nan")
    fitted = res.fittedvalues.to_numpy()
    cov_unscaled = np.linalg.pinv(Xa.T @ Xa)
    fit = {
        "r2": 1.0 - sse / sst,
        "adj_r2": 1.0 - (sse / df_res) / (sst / (n - 1)),
        "pred_r2": 1.0 - press / sst if np.isfinite(press) else float("nan"),
        "cv_pct": float(np.sqrt(mse) / y.mean() * 100.0),
        "adeq_precision": float((fitted.max() - fitted.min()) / np.sqrt(p * mse / n)),
        "lack_of_fit_p": lof_p,
        "n_observations": int(n),
        "n_terms": int(p),
        "mse": mse,
        "std_dev": float(np.sqrt(mse)),
        "mean": float(y.mean()),
        "press": press,
    }
    coef.index = ["Intercept"] + quadratic_terms(factors)
    return QuadraticFit(list(factors), coef, anova, fit, fitted, y, cov_unscaled)
