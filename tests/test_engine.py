"""The integrator's handling of the neutral-length profile's breakpoints.

The clock's profile is C^2 (quintic) or C^1 (sinusoid) but not smooth at its
breakpoints; the engine ends a step exactly on each of them, for both legs.
"""
import math

import numpy as np
import pytest

from frontal import BENCHMARK, periodic_orbit
from frontal.analysis.orbits import MapContext, jacobian_variational
from frontal.dynamics import status as st
from frontal.dynamics.gait import BREAK_TOL, neutral_length, next_breakpoint
from frontal.dynamics.layout import pack

MODELS = ["fixed_hip", "fixed_ankle", "extended"]


def _breakpoints(params, omega, psi, t0, t1):
    """All breakpoint times in (t0, t1) by brute force over the phase grid."""
    T = 2 * math.pi / omega
    s = params.swing_fraction
    phases = (0.0, s) if params.profile == "sinusoid" else (0.0, s / 2, s)
    out = set()
    for offset in (0.0, 0.5):
        for b in phases:
            for k in range(-3, 10):
                t = (k + b - psi - offset) * T
                if t0 < t < t1:
                    out.add(round(t, 13))
    return sorted(out)


def _walk(p, psi, t0, t1):
    out, t = [], t0
    while True:
        t = next_breakpoint(t, psi, p)
        if t >= t1:
            return out
        out.append(t)


@pytest.mark.parametrize("profile", ["quintic", "sinusoid"])
@pytest.mark.parametrize("psi", [0.0, 0.25, 0.7, 0.95])
def test_next_breakpoint_lists_both_legs_breakpoints(profile, psi):
    params = BENCHMARK.replace(profile=profile)
    omega = 17.0
    p = pack(params, omega)
    T = p[10]
    got = _walk(p, psi, -0.3, 3 * T)
    want = _breakpoints(params, omega, psi, -0.3, 3 * T)
    assert len(got) == len(want)
    assert np.allclose(got, want, rtol=0, atol=1e-13)
    # a breakpoint is not returned again from itself (nor from just before it)
    for tb in got[:4]:
        assert next_breakpoint(tb, psi, p) > tb + 1e-3 * T
        assert next_breakpoint(tb - 0.1 * BREAK_TOL, psi, p) > tb + 1e-3 * T
        assert next_breakpoint(tb - 1e-9, psi, p) == pytest.approx(tb, abs=1e-15)


def test_flat_profile_has_no_breakpoints():
    p = pack(BENCHMARK.replace(retraction=0.0), 20.0)
    assert next_breakpoint(0.0, 0.7, p) == math.inf


@pytest.mark.parametrize("profile", ["quintic", "sinusoid"])
def test_profile_is_continuous_at_its_breakpoints(profile):
    """l_n and its rate are continuous where the engine stops, so FSAL holds across them."""
    p = pack(BENCHMARK.replace(profile=profile), 20.0)
    s = BENCHMARK.swing_fraction
    for b in (0.0, s / 2, s, 1.0):
        lo, hi = neutral_length(b - 1e-12, p), neutral_length(b + 1e-12, p)
        assert lo[0] == pytest.approx(hi[0], abs=1e-9)
        assert lo[1] == pytest.approx(hi[1], abs=1e-7)


def _cycle(model, omega=20.0):
    r = periodic_orbit(BENCHMARK, model, omega)
    assert r.exists
    return MapContext.build(BENCHMARK, model, omega), np.asarray(r.state, float)


@pytest.mark.parametrize("model", MODELS)
def test_steps_end_on_the_breakpoints(model):
    ctx, x = _cycle(model)
    T = ctx.period
    want = _breakpoints(ctx.params, ctx.omega, ctx.psi0, 0.0, T / 2)
    assert len(want) == 2  # the swing leg's end of retraction, the stance leg's start
    for out in (ctx.flow(x, record=True),
                jacobian_variational(ctx, x, record=True)[1]):
        assert out[4] == st.OK
        rec_t = out[8][:out[12]]
        for tb in want:
            assert np.min(np.abs(rec_t - tb)) < 1e-13
    # the exact breakpoint, as the engine computes it, is a step end
    rec_t = ctx.flow(x, record=True)[8]
    tb = next_breakpoint(0.0, ctx.psi0, ctx.p)
    assert tb in rec_t


@pytest.mark.parametrize("model", ["fixed_hip", "extended"])
def test_runs_ending_or_starting_on_a_breakpoint(model):
    """A run may end on, just past, or start on a breakpoint (no step shrinks to nothing)."""
    ctx, x = _cycle(model)
    tb = next_breakpoint(0.0, ctx.psi0, ctx.p)
    ref = ctx.flow(x)
    for t1 in (tb, tb + 1e-13, tb - 1e-13, tb + 1e-9):
        out = ctx.flow(x, t1=t1)
        assert out[4] == st.OK and out[1] == t1
    # split the half stride at the breakpoint: the same map
    mid = ctx.flow(x, t1=tb)
    args = (mid[0], mid[2], mid[3], ctx.p, mid[1], 0.5 * ctx.period, ctx.rtol, ctx.atol, 1,
            False, 100_000)
    end = ctx.model.integrate(*args)
    assert end[4] == st.OK and end[2] == ref[2]
    assert np.max(np.abs(end[0] - ref[0])) < 1e-9


@pytest.mark.parametrize("model", MODELS)
def test_events_are_still_located_inside_clipped_steps(model):
    """Events and breakpoints together: the event times do not move with the tolerance."""
    ctx, x = _cycle(model)
    tight = MapContext.build(BENCHMARK, model, 20.0, rtol=1e-13, atol=1e-15)
    a, b = ctx.flow(x), tight.flow(x)
    assert a[15] == b[15] == 2
    assert np.max(np.abs(a[13][:2] - b[13][:2])) < 1e-9


# a toy model for the generic engine: y0' = dl_n/dt on the stance clock, y1' = 1 (the
# time again); guard 0 fires at y1 = p[P_KP_ST] and ends the run with status 99
from numba import njit  # noqa: E402

from frontal.dynamics.engine import integrate  # noqa: E402
from frontal.dynamics.layout import P_KP_ST, P_T  # noqa: E402


@njit(cache=True)
def _toy_rhs(phase, t, y, psi, p, dy):
    dy[0] = neutral_length(t / p[P_T] + psi, p)[1]
    dy[1] = 1.0


@njit(cache=True)
def _toy_guards(phase, t, y, psi, p, g):
    g[0] = p[P_KP_ST] - y[1]
    g[1] = 1.0
    g[2] = 1.0
    g[3] = 1.0


@njit(cache=True)
def _toy_reset(phase, k, t, y, psi, p):
    return phase, 0, 99


@pytest.mark.parametrize("after", [-1e-6, 1e-6])
def test_event_next_to_a_breakpoint(after):
    """An event just before a breakpoint lies inside the step clipped to it; one just after,
    in the step that starts there: both are located on the dense output."""
    p = pack(BENCHMARK, 20.0)
    psi = 0.3
    T = p[P_T]
    tb = next_breakpoint(0.0, psi, p)
    t_ev = tb + after * T
    p[P_KP_ST] = t_ev
    y0 = np.array([neutral_length(psi, p)[0], 0.0])
    out = integrate(_toy_rhs, _toy_guards, _toy_reset, y0, 0, psi, p, 0.0, T, 1e-6, 1e-9, 1,
                    True, 10_000)
    assert out[4] == 99
    assert out[1] == pytest.approx(t_ev, abs=1e-13)
    assert out[0][0] == pytest.approx(neutral_length(t_ev / T + psi, p)[0], abs=1e-8)
    rec_t = out[8][:out[12]]
    before = rec_t[rec_t < t_ev - 1e-14]
    if after < 0:  # the last step before the event was bound for the breakpoint
        assert tb - before[-1] > 100 * abs(after) * T
    else:
        assert tb in rec_t


@pytest.mark.parametrize("model, omega", [("fixed_hip", 20.0), ("fixed_ankle", 20.0),
                                          ("extended", 14.0)])
def test_map_noise_is_round_off(model, omega):
    """|P(x + d) - P(x) - DP d| for tiny d: with steps straddling the profile's breakpoints
    this was 1e-10..3e-9 (the step sequence changes with x); with them as stops, 1e-13."""
    ctx, x = _cycle(model, omega)
    y0, s0 = ctx(x)
    J = jacobian_variational(ctx, x)
    assert s0 == st.OK and J is not None
    rng = np.random.default_rng(1)
    worst = 0.0
    for _ in range(12):
        d = rng.standard_normal(len(x))
        d *= 10 ** rng.uniform(-9, -7) / np.max(np.abs(d))
        y1, s1 = ctx(x + d)
        assert s1 == st.OK
        worst = max(worst, float(np.max(np.abs(y1 - y0 - J @ d))))
    assert worst < 5e-12


@pytest.mark.parametrize("model, omega, bound", [("fixed_hip", 20.0, 3e-10),
                                                 ("extended", 20.0, 5e-10)])
def test_map_error_against_a_tight_run(model, omega, bound):
    """P(x) at the default tolerance against rtol 1e-13: 8e-10 (fixed hip) and 2.3e-9
    (extended) when steps straddled the breakpoints, ~1e-10 now."""
    ctx, x = _cycle(model, omega)
    tight = MapContext.build(BENCHMARK, model, omega, rtol=1e-13, atol=1e-15)
    y, s = ctx(x)
    yt, st_ = tight(x)
    assert s == st_ == st.OK
    assert np.max(np.abs(y - yt)) < bound
