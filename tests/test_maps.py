"""Stability maps and the design summary."""
import math

import numpy as np
import pytest

from frontal import BENCHMARK
from frontal.analysis.design import band_summary
from frontal.analysis.maps import stability_map, with_value
from frontal.analysis.orbits import periodic_orbit
from frontal.analysis.search import min_stride_frequency


def test_map_points_match_direct_solves_and_the_edge():
    omegas = [14.0, 16.0, 20.0, 24.0]
    df = stability_map(BENCHMARK, "fixed_ankle", omegas=omegas, hip_width=[0.4, 0.45],
                       executor="serial", progress=False)
    assert len(df) == 8
    assert set(df.columns) >= {"hip_width", "omega", "max_multiplier", "stable", "dominant",
                               "reason"}
    row = df[(df.hip_width == 0.45) & (df.omega == 20.0)].iloc[0]
    direct = periodic_orbit(BENCHMARK, "fixed_ankle", 20.0)
    assert row.max_multiplier == pytest.approx(direct.max_multiplier, abs=1e-6)
    # the map's stable flag agrees with the minimum stride frequency at that width
    r = min_stride_frequency(BENCHMARK, "fixed_ankle")
    col = df[df.hip_width == 0.45]
    assert (col[col.omega > r.omega + 0.5].stable).all()
    assert not col[col.omega < r.omega - 0.5].stable.any()


def test_natural_frequency_grid_keeps_mass():
    p = with_value(BENCHMARK, "natural_frequency", 14.0)
    assert p.mass == BENCHMARK.mass
    assert p.natural_frequency == pytest.approx(14.0)


def test_bad_grid_is_rejected():
    with pytest.raises(ValueError, match="exactly one"):
        stability_map(BENCHMARK, omegas=[20.0], hip_width=[0.4], mass=[80.0])
    with pytest.raises(ValueError, match="grid parameter"):
        stability_map(BENCHMARK, omegas=[20.0], knee=[1.0])


def test_band_summary_is_consistent():
    s = band_summary(BENCHMARK, "fixed_hip")
    assert s["omega_min"] <= s["recommended_low"] <= s["recommended_high"]
    assert math.isnan(s["upper_edge"]) or s["recommended_high"] <= s["upper_edge"] + 1e-9
    assert 0 <= s["margin_min"] <= s["margin_max"] < 1
    best = periodic_orbit(BENCHMARK, "fixed_hip", s["omega_best"])
    assert 1 - best.max_multiplier == pytest.approx(s["margin_max"], abs=1e-6)


def test_top_level_api():
    import frontal
    import frontal.analysis.sweeps as sweep_module

    import inspect

    assert sweep_module.map_points is frontal.map_points
    # plain functions, not callable modules
    for f in (frontal.simulate, frontal.sweep, frontal.map_points, frontal.simulate_orbit):
        assert inspect.isfunction(f), f
    tr = frontal.simulate(BENCHMARK, "fixed_ankle", 20.0, strides=1)
    assert isinstance(tr, frontal.analysis.simulation.Trajectory)
    df = frontal.sweep([BENCHMARK], "fixed_ankle", executor="serial", progress=False)
    assert df.omega_min.iloc[0] == pytest.approx(min_stride_frequency(BENCHMARK, "fixed_ankle").omega)
