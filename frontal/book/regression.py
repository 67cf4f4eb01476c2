"""Ordinary least squares with confidence and prediction intervals (statsmodels).

The paper fits straight lines (eqs. 3 and 4, Fig. 8a) and reports R², the
slope and intercept, and a 95 % prediction band. :func:`fit` returns all of
them in one object; :meth:`LinearFit.plot` draws the data, the line and the
band.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd


@dataclass
class LinearFit:
    """y = intercept + slope x, fitted by OLS.

    Attributes
    ----------
    x, y : ndarray
        The data (finite pairs only).
    slope, intercept : float
    slope_ci, intercept_ci : (float, float)
        Confidence intervals at level ``1 - alpha``.
    r2 : float
        Coefficient of determination.
    n : int
    alpha : float
    residual_std : float
        Standard deviation of the residuals (sqrt of the scale, n - 2 dof).
    """

    x: np.ndarray
    y: np.ndarray
    slope: float
    intercept: float
    slope_ci: tuple
    intercept_ci: tuple
    r2: float
    n: int
    alpha: float
    residual_std: float
    _result: object = None

    def predict(self, x) -> pd.DataFrame:
        """Fitted mean, its confidence band and the prediction band at ``x``.

        Returns a DataFrame with columns x, mean, ci_low, ci_high, pi_low, pi_high.
        """
        x = np.atleast_1d(np.asarray(x, dtype=float))
        X = np.column_stack([np.ones_like(x), x])
        sf = self._result.get_prediction(X).summary_frame(alpha=self.alpha)
        return pd.DataFrame({"x": x, "mean": sf["mean"].to_numpy(),
                             "ci_low": sf["mean_ci_lower"].to_numpy(),
                             "ci_high": sf["mean_ci_upper"].to_numpy(),
                             "pi_low": sf["obs_ci_lower"].to_numpy(),
                             "pi_high": sf["obs_ci_upper"].to_numpy()})

    def band(self, num: int = 100, pad: float = 0.0) -> pd.DataFrame:
        """:meth:`predict` on ``num`` points spanning the data (plus ``pad`` of the range)."""
        lo, hi = float(np.min(self.x)), float(np.max(self.x))
        span = hi - lo
        return self.predict(np.linspace(lo - pad * span, hi + pad * span, num))

    def inside_band(self, x=None, y=None) -> np.ndarray:
        """Boolean mask: which points (default: the data) lie inside the prediction band."""
        x = self.x if x is None else np.asarray(x, dtype=float)
        y = self.y if y is None else np.asarray(y, dtype=float)
        p = self.predict(x)
        return (y >= p.pi_low.to_numpy()) & (y <= p.pi_high.to_numpy())

    def to_dict(self) -> dict:
        return {"slope": self.slope, "slope_ci_low": self.slope_ci[0],
                "slope_ci_high": self.slope_ci[1], "intercept": self.intercept,
                "intercept_ci_low": self.intercept_ci[0],
                "intercept_ci_high": self.intercept_ci[1], "r2": self.r2, "n": self.n,
                "alpha": self.alpha, "residual_std": self.residual_std}

    def summary(self, digits: int = 3) -> str:
        lvl = round(100 * (1 - self.alpha))
        f = f"{{:.{digits}f}}"
        return (f"slope {f.format(self.slope)} [{f.format(self.slope_ci[0])}, "
                f"{f.format(self.slope_ci[1])}], intercept {f.format(self.intercept)} "
                f"[{f.format(self.intercept_ci[0])}, {f.format(self.intercept_ci[1])}] "
                f"({lvl} % CI), R² = {self.r2:.4f}, n = {self.n}")

    def plot(self, ax=None, band: bool = True, label: str = "data", color="C0",
             line_label: str | None = None, **scatter_kw):
        """Scatter the data, draw the fitted line and (``band``) the prediction band."""
        import matplotlib.pyplot as plt

        ax = ax or plt.gca()
        ax.plot(self.x, self.y, "o", color=color, ms=4, label=label, **scatter_kw)
        b = self.band(pad=0.02)
        lvl = round(100 * (1 - self.alpha))
        if line_label is None:
            line_label = (f"OLS: y = {self.slope:.3f} x {'+' if self.intercept >= 0 else '-'} "
                          f"{abs(self.intercept):.3f}, R² = {self.r2:.3f}")
        ax.plot(b.x, b["mean"], "-", color=color, lw=1.2, label=line_label)
        if band:
            ax.fill_between(b.x, b.pi_low, b.pi_high, color=color, alpha=0.15, lw=0,
                            label=f"{lvl} % prediction band")
        return ax


def fit(x, y, alpha: float = 0.05) -> LinearFit:
    """OLS fit of ``y`` on ``x`` with an intercept.

    Parameters
    ----------
    x, y : array_like
        Data; pairs with a non-finite value are dropped.
    alpha : float
        1 - confidence level of the intervals (0.05: 95 %).

    Returns
    -------
    LinearFit
    """
    import statsmodels.api as sm

    x = np.asarray(x, dtype=float).ravel()
    y = np.asarray(y, dtype=float).ravel()
    if x.shape != y.shape:
        raise ValueError(f"x and y must have the same length, got {x.size} and {y.size}")
    ok = np.isfinite(x) & np.isfinite(y)
    x, y = x[ok], y[ok]
    if x.size < 3:
        raise ValueError(f"need at least 3 finite points for a line with intervals, got {x.size}")
    if np.ptp(x) == 0:
        raise ValueError("x is constant: the slope is not identifiable")
    X = sm.add_constant(x, has_constant="add")
    res = sm.OLS(y, X).fit()
    ci = np.asarray(res.conf_int(alpha=alpha))
    r2 = float(res.rsquared) if np.ptp(y) > 0 else 1.0
    return LinearFit(x=x, y=y, slope=float(res.params[1]), intercept=float(res.params[0]),
                     slope_ci=(float(ci[1, 0]), float(ci[1, 1])),
                     intercept_ci=(float(ci[0, 0]), float(ci[0, 1])), r2=r2, n=int(x.size),
                     alpha=alpha, residual_std=float(np.sqrt(res.scale)), _result=res)
