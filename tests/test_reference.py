"""The compiled engine against the independent solve_ivp route (frontal.analysis.reference)."""
import numpy as np
import pytest

from frontal import BENCHMARK, periodic_orbit
from frontal.dynamics import status as st
from frontal.analysis.orbits import MapContext
from frontal.analysis.reference import ReferenceMap, reference_min_stride_frequency, reference_orbit
from frontal.analysis.search import min_stride_frequency

MODELS = ["fixed_hip", "fixed_ankle"]
OMEGA = 20.0
PERTURB = np.array([2e-3, 1e-3, -5e-3, 5e-3, -2e-3])


@pytest.fixture(scope="module", params=MODELS)
def orbit(request):
    r = periodic_orbit(BENCHMARK, request.param, OMEGA)
    assert r.exists and r.residual < 1e-10
    return r


def _maps(model, rtol=1e-10, atol=1e-12):
    return (MapContext.build(BENCHMARK, model, OMEGA, rtol=rtol, atol=atol),
            ReferenceMap.build(BENCHMARK, model, OMEGA, rtol=rtol, atol=atol))


def test_maps_agree_at_fixed_point_and_perturbed_state(orbit):
    ctx, ref = _maps(orbit.model)
    x0 = orbit.state
    x1 = x0 + PERTURB
    for x in (x0, x1):
        ye, se = ctx(x)
        yr, sr = ref(x)
        assert se == st.OK and sr == st.OK
        np.testing.assert_allclose(yr, ye, rtol=0, atol=1e-7)
    # the perturbed state really is off the cycle: agreement is not the fixed point's
    y1, _ = ref(x1)
    assert np.max(np.abs(y1 - x1)) > 1e-4
    assert ref.nmaps == 3 and ref.nfev > 0


def test_gap_shrinks_as_engine_tolerance_tightens(orbit):
    """Both routes converge to the same map as the tolerances tighten."""
    x = orbit.state + PERTURB
    ref = ReferenceMap.build(BENCHMARK, orbit.model, OMEGA, rtol=1e-13, atol=1e-14)
    yr, _ = ref(x)
    gaps = []
    for rtol in (1e-8, 1e-12):
        ctx = MapContext.build(BENCHMARK, orbit.model, OMEGA, rtol=rtol, atol=rtol * 1e-2)
        ye, s = ctx(x)
        assert s == st.OK
        gaps.append(np.max(np.abs(ye - yr)))
    assert gaps[1] < 1e-9
    assert gaps[1] < gaps[0] / 100


@pytest.mark.parametrize("delta", [
    [0, 0, 1.5, 0, 0],     # fast leg extension: flight
    [0, -0.5, 0, 0, 0],    # tilted away from the swing side
    [0, 1.2, 0, 0, 0],     # far beyond the fall angle after the step
    [0, 0, 0, 0, 0.15],    # swing foot below the ground at the section
    [0, 0, 0, 3.0, 0],     # fast tilt rate
])
def test_failure_statuses_agree(orbit, delta):
    ctx, ref = _maps(orbit.model)
    x = orbit.state + np.array(delta, dtype=float)
    ye, se = ctx(x)
    yr, sr = ref(x)
    assert se == sr
    if se == st.OK:
        np.testing.assert_allclose(yr, ye, atol=1e-6)


def test_some_failures_are_detected():
    """The status cases above are not all 'ok' (the comparison above would then be weak)."""
    r = periodic_orbit(BENCHMARK, "fixed_hip", OMEGA)
    ref = ReferenceMap.build(BENCHMARK, "fixed_hip", OMEGA)
    assert ref(r.state + np.array([0, 0, 1.5, 0, 0]))[1] == st.FLIGHT
    assert ref(r.state + np.array([0, 0, 0, 0, 0.15]))[1] == st.SWING_FOOT_BELOW_GROUND
    assert ref(r.state + np.array([0, 1.2, 0, 0, 0]))[1] == st.FALL


def test_newton_and_nelder_mead_find_the_same_orbit(orbit):
    """Nelder-Mead (engine map) and Newton (SciPy map) from the same off-cycle guess."""
    guess = orbit.state + PERTURB
    nm = periodic_orbit(BENCHMARK, orbit.model, OMEGA, guess=guess, method="nelder-mead")
    nw = reference_orbit(BENCHMARK, orbit.model, OMEGA, guess=guess, method="newton")
    assert nm.exists and nw.exists
    # Newton stops at the map's noise level (about 2e-10 at rtol 1e-10, frontal.analysis.orbits.map_noise)
    assert nw.residual < 5e-10
    np.testing.assert_allclose(nm.state, nw.state, rtol=0, atol=1e-7)
    np.testing.assert_allclose(nm.state, orbit.state, rtol=0, atol=1e-8)
    # same multipliers (central differences on either map)
    np.testing.assert_allclose(np.abs(nw.multipliers), np.abs(orbit.multipliers), atol=1e-4)
    assert nw.stable == orbit.stable
    assert nw.durations["double_support"] == pytest.approx(
        orbit.durations["double_support"], abs=1e-7)
    assert nw.step_width == pytest.approx(orbit.step_width, abs=1e-7)


def test_reference_min_stride_frequency_matches_engine():
    """Same search, SciPy orbits: same edge and crossing (coarse resolution, for speed)."""
    kw = dict(resolution=0.5, omega_max=22.0, omega_min=12.0, step=1.5)
    e = min_stride_frequency(BENCHMARK, "fixed_hip", **kw)
    r = reference_min_stride_frequency(BENCHMARK, "fixed_hip", **kw)
    assert e.found and r.found
    # the edge probes sit where the interpolated max|mu| crosses 1; the SciPy route's
    # multipliers come from central differences (about 1e-6 off), which moves the
    # probes by about 1e-6 / (d max|mu| / d omega): far below the resolution (0.5)
    assert r.omega == pytest.approx(e.omega, abs=1e-4)
    assert r.crossing == e.crossing
    assert r.orbit.max_multiplier == pytest.approx(e.orbit.max_multiplier, abs=1e-4)


@pytest.mark.parametrize("model,kp", [("fixed_hip", 150.0), ("fixed_ankle", 300.0)])
def test_maps_agree_with_active_stance_control(model, kp):
    """The PD gains reach the reference route too (the controlled cycle differs from the passive one)."""
    control = {"kp": kp}
    r = periodic_orbit(BENCHMARK, model, OMEGA, control=control)
    passive = periodic_orbit(BENCHMARK, model, OMEGA)
    assert r.exists
    assert np.max(np.abs(r.state - passive.state)) > 1e-4
    ctx = MapContext.build(BENCHMARK, model, OMEGA, control=control)
    ref = ReferenceMap.build(BENCHMARK, model, OMEGA, control=control)
    x = r.state + PERTURB
    ye, se = ctx(x)
    yr, sr = ref(x)
    assert se == sr == st.OK
    np.testing.assert_allclose(yr, ye, rtol=0, atol=1e-7)
