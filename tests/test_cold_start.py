"""Cold starts find the cycle: ``periodic_orbit`` without a guess, at frequencies inside
every stable band that ``min_stride_frequency`` reports for the same robot and model,
returns that band's stable cycle (the same multipliers as the branch's orbits), and a
failure says whether no cycle was found from the start or the cycle itself has an event."""
import math

import numpy as np
import pytest

from frontal import BENCHMARK, ModelParams, min_stride_frequency, periodic_orbit
from frontal.dynamics import status as st

ROBOTS = {
    "benchmark": BENCHMARK,
    "light_soft": ModelParams(mass=60.0, stiffness=8_000.0, leg_length=0.8, hip_width=0.40),
    "heavy_soft": ModelParams(mass=90.0, stiffness=7_000.0, leg_length=0.85, hip_width=0.50),
}
MODELS = ("fixed_hip", "fixed_ankle", "extended")


def _inside(band, n=3):
    """``n`` frequencies inside the band, away from its edges."""
    lo, hi = band.low_orbit.omega, band.high_orbit.omega
    pad = min(0.02, 0.1 * (hi - lo))
    return np.linspace(lo + pad, hi - pad, n) if hi - lo > 0.05 else [0.5 * (lo + hi)]


@pytest.mark.parametrize("model", MODELS)
@pytest.mark.parametrize("robot", sorted(ROBOTS))
def test_cold_start_finds_the_stable_cycle_in_every_reported_band(robot, model):
    params = ROBOTS[robot]
    res = min_stride_frequency(params, model)
    assert res.bands, res.summary()
    acc = res.branch[res.branch.accepted & res.branch.status.eq(0)].sort_values("omega")
    for band in res.bands:
        for om in _inside(band):
            r = periodic_orbit(params, model, float(om), describe_orbit=False)
            assert r.exists and r.stable, (robot, model, om, r.reason, res.bands_text())
            # the branch's cycle: its largest multiplier interpolates the branch's orbits
            near = acc.iloc[(acc.omega - om).abs().argsort()[:1]]
            mu_branch = np.interp(om, acc.omega, acc.max_multiplier)
            if abs(float(near.omega.iloc[0]) - om) < 1e-9:
                assert r.max_multiplier == pytest.approx(mu_branch, abs=1e-6)
            else:
                assert r.max_multiplier == pytest.approx(mu_branch, abs=0.05), (robot, model, om)


def test_benchmark_fixed_ankle_cold_start_below_the_default_start():
    """At 15.08 rad/s the default start meets flight; the cycle is stable there (|mu| 0.78)."""
    plain = periodic_orbit(BENCHMARK, "fixed_ankle", 15.08, continuation=False)
    assert not plain.exists and plain.status == st.NO_CONVERGENCE
    assert plain.near_event == st.FLIGHT and "from this start" in plain.reason
    assert "flight" not in plain.reason.split(";")[0]
    r = periodic_orbit(BENCHMARK, "fixed_ankle", 15.08)
    assert r.exists and r.stable and r.max_multiplier == pytest.approx(0.78, abs=0.01)
    assert math.isfinite(r.continued_from) and r.continued_from > 15.08


def test_a_cycle_past_its_branch_end_reports_its_event():
    """Below the fixed-ankle benchmark's grazing end (about 13.3 rad/s) the followed cycle
    has a flight phase: the cold start says so, and that it is the cycle's own event."""
    r = periodic_orbit(BENCHMARK, "fixed_ankle", 13.0, describe_orbit=False)
    assert not r.exists and r.status == st.FLIGHT
    assert "ends above this frequency" in r.reason and math.isfinite(r.continued_from)


def test_continuation_flag_is_validated():
    with pytest.raises(ValueError, match="continuation"):
        periodic_orbit(BENCHMARK, "fixed_hip", 20.0, continuation="yes")


def test_plots_refuse_an_orbit_that_is_not_a_cycle():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from frontal.analysis.simulation import simulate_orbit
    from frontal.book import plots

    failed = periodic_orbit(BENCHMARK, "fixed_ankle", 15.08, continuation=False)
    fig, ax = plt.subplots()
    try:
        with pytest.raises(ValueError, match="walking cycle"):
            plots.cycle_panel(ax, failed)
        with pytest.raises(ValueError, match="walking cycle"):
            simulate_orbit(failed)
        plots.cycle_panel(ax, periodic_orbit(BENCHMARK, "fixed_ankle", 15.08))
        assert "nan" not in ax.get_title() and len(ax.lines) == 2
    finally:
        plt.close(fig)


@pytest.mark.parametrize("model,omega", [("extended", 17.0), ("extended", 20.0),
                                         ("fixed_hip", 20.0), ("fixed_ankle", 15.0)])
def test_fd_jacobian_agrees_with_the_variational_one_within_its_reported_error(model, omega):
    """jacobian="fd" chooses its steps from the map's noise and reports its error: the
    variational DP (exact to the integrator tolerance) lies within it, and so does the
    dominant multiplier. At the fixed step of 5e-4 the extended DP was off by 1.7e-2."""
    v = periodic_orbit(BENCHMARK, model, omega, describe_orbit=False)
    f = periodic_orbit(BENCHMARK, model, omega, guess=v.state, jacobian="fd",
                       describe_orbit=False)
    assert math.isnan(v.jacobian_error) and math.isfinite(f.jacobian_error)
    assert np.max(np.abs(f.jacobian - v.jacobian)) <= f.jacobian_error
    assert f.jacobian_error < 1e-4
    assert abs(f.max_multiplier - v.max_multiplier) <= f.multiplier_error
