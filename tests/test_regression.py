"""frontal.book.regression: OLS helper against known data."""
import numpy as np
import pytest

from frontal.book.regression import fit


def test_exact_line_recovers_coefficients():
    x = np.linspace(8, 20, 25)
    r = fit(x, 1.0 + 0.5 * x)
    assert r.slope == pytest.approx(0.5, abs=1e-12)
    assert r.intercept == pytest.approx(1.0, abs=1e-10)
    assert r.r2 == pytest.approx(1.0, abs=1e-12)
    assert r.slope_ci[0] <= 0.5 <= r.slope_ci[1]
    assert r.n == 25


def test_known_textbook_values():
    # Anscombe's first data set: slope 0.5001, intercept 3.0001, R^2 0.6665
    x = np.array([10, 8, 13, 9, 11, 14, 6, 4, 12, 7, 5], float)
    y = np.array([8.04, 6.95, 7.58, 8.81, 8.33, 9.96, 7.24, 4.26, 10.84, 4.82, 5.68])
    r = fit(x, y)
    assert r.slope == pytest.approx(0.5001, abs=1e-4)
    assert r.intercept == pytest.approx(3.0001, abs=1e-4)
    assert r.r2 == pytest.approx(0.6665, abs=1e-4)


def test_prediction_band_covers_about_95_percent():
    rng = np.random.default_rng(0)
    x = rng.uniform(0, 10, 4000)
    y = 2.0 + 1.5 * x + rng.normal(0, 0.7, x.size)
    r = fit(x, y)
    # fresh points from the same process
    xn = rng.uniform(0, 10, 4000)
    yn = 2.0 + 1.5 * xn + rng.normal(0, 0.7, xn.size)
    cover = r.inside_band(xn, yn).mean()
    assert 0.93 < cover < 0.97
    band = r.band(50)
    assert np.all(band.pi_low < band.ci_low) and np.all(band.ci_high < band.pi_high)
    assert r.slope_ci[0] < 1.5 < r.slope_ci[1]


def test_drops_nonfinite_and_rejects_bad_input():
    r = fit([1, 2, 3, np.nan, 4], [2, 4, 6, 7, np.inf])
    assert r.n == 3
    with pytest.raises(ValueError):
        fit([1, 1, 1], [1, 2, 3])
    with pytest.raises(ValueError):
        fit([1, 2], [1, 2])


def test_plot_draws_band():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    x = np.arange(10.0)
    r = fit(x, x + np.sin(x))
    fig, ax = plt.subplots()
    r.plot(ax)
    assert len(ax.collections) >= 1  # the band
    plt.close(fig)
