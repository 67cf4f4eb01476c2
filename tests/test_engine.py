"""The integrator: its schemes (DOPRI5, DOP853) and the profile's breakpoints.

The clock's profile is C^2 (quintic) or C^1 (sinusoid) but not smooth at its
breakpoints; the engine ends a step exactly on each of them, for both legs.
A wrong coefficient lowers the order (more steps, or errors that do not follow
the tolerance); a broken dense output misplaces the events.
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
    assert a[15] == b[15] == 3  # touchdown, stance switch, the released foot clearing h_c
    assert np.max(np.abs(a[13][:3] - b[13][:3])) < 1e-9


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
    this was 1e-10..3e-9 (the step sequence changes with x); with them as stops, 1e-13
    (DOPRI5 and DOP853 alike; at most 1.2e-12 over 300 draws)."""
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
    assert worst < 2e-12


@pytest.mark.parametrize("model, omega, bound", [("fixed_hip", 20.0, 3e-11),
                                                 ("fixed_hip", 14.0, 3e-11),
                                                 ("fixed_ankle", 20.0, 3e-11),
                                                 ("extended", 20.0, 2e-10),
                                                 ("extended", 14.0, 2e-10)])
def test_map_error_against_a_tight_run(model, omega, bound):
    """P(x) at the default tolerance against rtol 1e-13: 8e-10 (fixed hip) and 2.3e-9
    (extended) when steps straddled the breakpoints, ~1e-10 (up to 1e-9 fixed ankle) with
    DOPRI5 ending steps on them, 3e-12..4e-11 with DOP853."""
    ctx, x = _cycle(model, omega)
    tight = MapContext.build(BENCHMARK, model, omega, rtol=1e-13, atol=1e-15)
    y, s = ctx(x)
    yt, st_ = tight(x)
    assert s == st_ == st.OK
    assert np.max(np.abs(y - yt)) < bound


# --- the schemes ---------------------------------------------------------------------
from frontal.dynamics import engine  # noqa: E402
from frontal.dynamics.engine import integrate_dop853  # noqa: E402


def test_dop853_coefficients_are_scipys():
    from scipy.integrate._ivp import dop853_coefficients as c

    assert np.array_equal(engine._A8, c.A) and np.array_equal(engine._C8, c.C)
    assert np.array_equal(engine._B8, c.B)
    assert np.array_equal(engine._E8[0], c.E3) and np.array_equal(engine._E8[1], c.E5)
    assert np.array_equal(engine._P8, c.D)


def test_generated_engines_use_the_chosen_scheme():
    from frontal.dynamics.models import _engine_extended, _engine_rigid

    for mod, eng in (("rigid", _engine_rigid), ("extended", _engine_extended)):
        assert eng.METHOD == engine.METHODS[mod]
        assert engine.METHODS[mod] in engine.INTEGRATORS
        # either scheme can be generated for either module
        for method in engine.INTEGRATORS:
            src = engine.specialised_source(mod, method)
            assert f"METHOD = {method!r}" in src
            compile(src, f"_engine_{mod}.py", "exec")


@pytest.fixture(scope="module")
def single_support():
    """The fixed-hip cycle at 20 rad/s, its event times, and the time (in the first single
    support, before any breakpoint) up to which the flow is smooth."""
    ctx, x = _cycle("fixed_hip")
    out = ctx.flow(x)
    # touchdown, stance switch, the released foot clearing h_c
    assert out[15] == 3 and list(out[14][:3]) == [1, 2, 3]
    ev_t = out[13][:2].copy()
    t1 = 0.95 * min(ev_t[0], next_breakpoint(0.0, ctx.psi0, ctx.p))
    return ctx, x, ev_t, t1


def _scipy_rhs(ctx):
    m = ctx.model

    def f(t, y):
        dy = np.empty_like(y)
        m.rhs(0, t, y, ctx.psi0, ctx.p, dy)
        return dy
    return f


@pytest.mark.skipif(engine.METHODS["rigid"] != "dop853", reason="rigid models on DOPRI5")
def test_smooth_flow_error_follows_the_tolerance_at_eighth_order(single_support):
    """Single support before the first breakpoint: a smooth flow, against scipy's DOP853."""
    from scipy.integrate import solve_ivp

    ctx, x, _, t1 = single_support
    f = _scipy_rhs(ctx)
    ref = solve_ivp(f, [0.0, t1], x, method="DOP853", rtol=1e-13, atol=1e-15).y[:, -1]
    err, nfev = {}, {}
    for rtol in (1e-7, 1e-11):
        c = MapContext.build(BENCHMARK, "fixed_hip", 20.0, rtol=rtol, atol=1e-2 * rtol)
        out = c.flow(x, t1=t1)
        assert out[4] == 0 and out[15] == 0 and out[1] == t1
        err[rtol] = np.max(np.abs(out[0] - ref))
        nfev[rtol] = out[7]
        # the same scheme as scipy's DOP853: as many right-hand sides, give or take a step
        sp = solve_ivp(f, [0.0, t1], x, method="DOP853", rtol=rtol, atol=1e-2 * rtol)
        assert abs(nfev[rtol] - sp.nfev) <= 12
        assert err[rtol] < 10 * rtol
    # the error follows the tolerance ...
    assert err[1e-7] / err[1e-11] > 10 ** 2.5
    # ... at a cost growing like tol^(-1/8) (3.2x per 1e4; a 5th-order method needs 6.3x)
    assert nfev[1e-11] / nfev[1e-7] < 4.0


def test_events_located_on_the_dense_output_agree_with_a_tight_run(single_support):
    ctx, x, ev_t, _ = single_support
    tight = MapContext.build(BENCHMARK, "fixed_hip", 20.0, rtol=1e-13, atol=1e-15)
    out = tight.flow(x)
    assert out[15] == 3
    assert np.max(np.abs(out[13][:2] - ev_t)) < 1e-11
    # and so does the state at the touchdown, on the dense output

    def at_touchdown(o):
        rec_t, rec_y, rec_phase, n = o[8], o[9], o[10], o[12]
        i = int(np.argmax(rec_phase[:n] == 1))  # first point after the reset
        return rec_t[i - 1], rec_y[i - 1]
    (ta, ya), (tb, yb) = (at_touchdown(c.flow(x, t1=0.5 * c.period, record=True))
                          for c in (ctx, tight))
    assert ta == ev_t[0] and abs(ta - tb) < 1e-11
    assert np.max(np.abs(ya - yb)) < 1e-10


@pytest.mark.skipif(engine.METHODS["rigid"] != "dop853", reason="rigid models on DOPRI5")
def test_the_dense_output_stages_are_computed_only_in_event_steps(single_support):
    """nfev = 1 + 12 per step tried + (3 dense stages + 1 restart) per event; a recorded run
    computes the dense output in every accepted step and stores SAMPLES points inside each."""
    ctx, x, _, _ = single_support
    out = ctx.flow(x)
    assert (out[7] - 1 - 4 * out[15]) % 12 == 0
    rec = ctx.flow(x, record=True)
    assert np.array_equal(rec[0], out[0])  # recording changes nothing
    n_ev = rec[15]
    assert (rec[7] - out[7]) % 3 == 0
    steps = (rec[7] - out[7]) // 3  # accepted steps without an event
    assert steps > 10
    # the start; each step's inner points and end; each event step's inner points and
    # both sides of its event
    assert rec[12] == 1 + (engine.SAMPLES + 1) * steps + (engine.SAMPLES + 2) * n_ev
    assert np.all(np.diff(rec[8][:rec[12]]) >= 0)


# a guard that dips below zero and recovers inside one step: y1 = t, g0 = (t - tc)^2 - w^2
@njit(cache=True)
def _dip_rhs(phase, t, y, psi, p, dy):
    dy[0] = 0.0
    dy[1] = 1.0


@njit(cache=True)
def _dip_guards(phase, t, y, psi, p, g):
    g[0] = (y[1] - p[0]) ** 2 - p[1] ** 2
    g[1] = 1.0
    g[2] = 1.0
    g[3] = 1.0


@pytest.mark.parametrize("tc, w", [(0.37, 0.06), (0.55, 0.06), (0.85, 0.07)])
def test_a_guard_dipping_inside_a_step_is_seen(tc, w):
    """A linear flow: steps growing tenfold up to one over [0.111, 1], at whose ends the guard
    is positive; it is negative on (tc - w, tc + w), wider than the spacing of the screened
    points: the event is located at tc - w."""
    p = np.zeros(12)  # retraction p[P_DELTA] = 0: no breakpoints
    p[0], p[1] = tc, w
    out = integrate_dop853(_dip_rhs, _dip_guards, _toy_reset, np.zeros(2), 0, 0.0, p, 0.0,
                           1.0, 1e-10, 1e-12, 1, True, 100)
    assert out[4] == 99
    assert out[1] == pytest.approx(tc - w, abs=1e-13)
    # the record: the step's inner points before the event, evenly spaced
    rec_t = out[8][:out[12]]
    assert np.all(np.diff(rec_t) >= 0) and np.all(rec_t <= out[1])
