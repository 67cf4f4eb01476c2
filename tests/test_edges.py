"""Named edges, event margins, bands and the continuation's robustness."""
import math

import numpy as np
import pytest

from frontal import BENCHMARK, periodic_orbit
from frontal.dynamics import status as st
from frontal.analysis.continuation import EDGE_KINDS, ContinuationSettings, Edge, arclength
from frontal.dynamics.layout import P_T
from frontal.dynamics.models import get_model, rigid
from frontal.analysis.orbits import MapContext, jacobian_fd, newton, settle
from frontal.analysis.search import min_stride_frequency

WIDE = BENCHMARK.replace(hip_width=0.54)
"""Fixed-ankle set whose stable band ends in flight (a grazing edge)."""


@pytest.fixture(scope="module")
def ankle_edge():
    return min_stride_frequency(WIDE, "fixed_ankle")


@pytest.fixture(scope="module")
def hip_edge():
    return min_stride_frequency(BENCHMARK, "fixed_hip")


# ---------------------------------------------------------------- named edges
def test_fixed_ankle_band_ends_where_the_touchdown_stance_force_vanishes(ankle_edge):
    r = ankle_edge
    assert r.found and r.edge.kind == "grazing"
    assert r.edge.event == "stance_force_touchdown"
    assert r.crossing == "grazing" and "lost" not in r.crossing
    # the last orbit is stable, with almost no stance force left at touchdown
    assert r.orbit.stable
    f = r.orbit.margins["stance_force_touchdown"].value
    assert 0 < f < 0.05 * WIDE.mass * 9.81
    lo, hi = r.edge.bracket
    assert hi - lo <= 0.01 and lo <= r.edge.omega <= hi
    d = r.to_dict()
    assert d["edge_kind"] == "grazing" and d["edge_event"] == "stance_force_touchdown"
    assert d["n_bands"] == len(r.bands) >= 1
    assert "margin_stance_force_touchdown" in d


def test_grazing_edge_agrees_with_bisection_of_the_map_status(ankle_edge):
    """Independent route: plain iteration of the map at fixed omega from the last orbit.

    Above the edge the iteration settles on the (stable) cycle; below it the
    iterates hit flight. Bisecting that outcome in omega finds the same edge.
    """
    r = ankle_edge
    x0 = r.orbit.state

    def exists(om):
        ctx = MapContext.build(WIDE, "fixed_ankle", om)
        x, s = settle(ctx, x0, 300)
        if s:
            return False
        y, s = ctx(x)
        return s == 0 and np.max(np.abs(y - x)) < 1e-7

    lo, hi = r.omega - 0.2, r.orbit.omega  # the stable side of the located edge
    assert exists(hi) and not exists(lo)
    while hi - lo > 1e-3:
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if exists(mid) else (mid, hi)
    assert abs(0.5 * (lo + hi) - r.edge.omega) < 0.01


@pytest.mark.parametrize("case", ["ankle", "hip"])
def test_edge_does_not_depend_on_step_or_tolerance(case, ankle_edge, hip_edge):
    params, model, ref = ((WIDE, "fixed_ankle", ankle_edge) if case == "ankle"
                          else (BENCHMARK, "fixed_hip", hip_edge))
    kind = ref.edge.kind
    assert kind == ("grazing" if case == "ankle" else "flip")
    for step in (0.25, 0.7, 1.3):
        for rtol in (1e-10, 1e-9):
            if rtol == 1e-9 and step != 0.7:
                continue
            r = min_stride_frequency(params, model, step=step, rtol=rtol, atol=rtol * 1e-2)
            assert r.edge.kind == kind, (step, rtol, r)
            assert abs(r.edge.omega - ref.edge.omega) <= 0.01, (step, rtol, r.edge, ref.edge)


def test_fixed_hip_flip_edges_and_band(hip_edge):
    r = hip_edge
    assert r.edge.kind == "flip"
    assert r.edge.evidence["mu_unstable"].real < -1 < r.edge.evidence["mu_stable"].real + 1e-3 \
        or r.edge.evidence["mu_unstable"].real < -1
    assert len(r.bands) == 1
    band = r.bands[0]
    assert band.upper.kind == "flip" and band.lower.kind == "flip"
    # the branch goes on below the band (unstable) until a margin vanishes
    assert r.branch_end.kind in ("grazing", "fall", "scan_limit", "fold")
    assert r.branch_end.omega < r.omega
    assert r.rule == "lowest" and r.omega_first_band == r.omega_lowest_band == r.omega


def test_edge_record_validates_its_kind():
    assert set(EDGE_KINDS) >= {"flip", "fold", "torus", "grazing", "fall", "scan_limit",
                               "solver_failure"}
    with pytest.raises(ValueError, match="kind"):
        Edge("lost", 1.0)


@pytest.mark.parametrize("kw,name", [({"step_min": 0.0}, "step_min"),
                                     ({"step_min": 0.5}, "step_min"),
                                     ({"rule": "middle"}, "rule"),
                                     ({"omega_min": 50.0}, "omega_min")])
def test_continuation_settings_are_validated(kw, name):
    base = dict(omega_max=30.0, omega_min=6.0, step=0.5, step_min=0.001, resolution=0.01)
    with pytest.raises(ValueError, match=name):
        ContinuationSettings(**{**base, **kw})


# ---------------------------------------------------------------- margins
def test_margins_agree_with_a_direct_simulation(ankle_edge):
    """Margins of the engine's cycle against the SciPy reference integration of it."""
    from frontal.analysis.reference import reference_flow

    om = ankle_edge.omega + 0.3
    r = periodic_orbit(WIDE, "fixed_ankle", om, guess=ankle_edge.orbit.state)
    assert r.exists
    ctx = MapContext.build(WIDE, "fixed_ankle", om)
    out = reference_flow(ctx.model, ctx.p, r.state, 0.5 * ctx.period, ctx.psi0, rtol=1e-11,
                         atol=1e-12)
    td = [(t, yb) for t, kind, yb in out.events if kind == 1]
    lo = [t for t, kind, _ in out.events if kind == 2]
    assert len(td) == 1 and len(lo) == 1
    t_td, y_td = td[0]
    f_td = rigid.leg_force(t_td / ctx.p[P_T] + ctx.psi0, y_td[0], y_td[2], ctx.p)
    m = r.margins
    assert m["stance_force_touchdown"].value == pytest.approx(f_td, rel=1e-5, abs=1e-3)
    assert m["double_support_time"].value == pytest.approx(lo[0] - t_td, abs=1e-7)
    assert m["liftoff_before_section"].value == pytest.approx(0.5 * ctx.period - lo[0],
                                                              abs=1e-7)
    assert m["stance_force_min"].value <= m["stance_force_touchdown"].value + 1e-9
    assert 0 < m["tilt_margin"].value <= math.radians(60)
    assert m["swing_clearance"].value > 0
    assert m["stance_force_touchdown"].unit == "N" and m["tilt_margin"].unit == "rad"


def test_margins_shrink_towards_the_grazing_edge(ankle_edge):
    b = ankle_edge.branch
    ok = b[b.accepted & (b.omega > ankle_edge.omega)].sort_values("omega")
    f = ok["margin_stance_force_touchdown"].to_numpy()
    assert f[0] < 0.05 * f[-1]  # vanishing towards the edge from well above it



def _margins_reference(ctx, x) -> dict:
    """The margins as :func:`frontal.analysis.margins.compute` took them before its compiled
    guard pass: one Python call of the model's guards per recorded step."""
    from frontal.analysis import margins as mg

    m = ctx.model
    x = np.asarray(x, dtype=float)
    out = ctx.flow(x, record=True, max_steps=mg.RECORD_STEPS)
    if out[4] == st.MAX_STEPS:
        out = ctx.flow(x, record=True)
    status, n_td, n_sw = out[4], out[5], out[6]
    rec_t, rec_y, rec_ph, rec_psi, n_rec = out[8], out[9], out[10], out[11], out[12]
    if status != 0 or n_td != 1 or n_sw != 1 or out[2] != 0:
        return {}
    t, ph, psi, ys, p = rec_t[:n_rec], rec_ph[:n_rec], rec_psi[:n_rec], rec_y[:n_rec], ctx.p
    g = np.zeros(4)

    def guard(i):
        m.guards(int(ph[i]), float(t[i]), ys[i], float(psi[i]), p, g)
        return g.copy()

    def dip(v):
        mins = [v[k] for k in range(1, len(v) - 1) if v[k - 1] > v[k] <= v[k + 1]]
        return float(min(mins)) if mins else float("nan")

    i_td = next(i for i in range(1, n_rec) if ph[i - 1] == 0 and ph[i] == 1)
    i_lo = next(i for i in range(i_td + 1, n_rec) if ph[i - 1] == 1 and ph[i] != 1)
    i_cl = next(i for i in range(i_lo + 1, n_rec) if ph[i - 1] == 2 and ph[i] == 0)
    ss = [i for i in range(n_rec) if ph[i] != 1]
    ds = list(range(i_td, i_lo))
    gs_ss = [guard(i) for i in ss]
    gs_ds = [guard(i) for i in ds]
    g_pre, g_post = guard(i_td - 1), guard(i_td)
    f_ss = [gv[1] for i, gv in zip(ss, gs_ss) if i < i_td or i > i_lo]
    tilt = [gv[2] for gv in gs_ss] + [gv[2] for gv in gs_ds]
    g0 = np.zeros(4)
    m.guards(0, 0.0, x, ctx.psi0, p, g0)
    vals = {
        "trailing_force_dip": dip([gv[0] for gv in gs_ds]),
        "swing_dip": dip([gv[0] for i, gv in zip(ss, gs_ss) if i < i_td]),
        "stance_force_touchdown": g_pre[1],
        "stance_force_min": min(f_ss) if f_ss else g_pre[1],
        "leading_force_touchdown": g_post[1],
        "leading_force_min": min(gv[1] for gv in gs_ds) if gs_ds else g_post[1],
        "double_support_time": float(t[i_lo] - t[i_td]),
        "liftoff_before_section": float(0.5 * ctx.period - t[i_lo]),
        "clearance_before_section": float(0.5 * ctx.period - t[i_cl]),
        "swing_clearance": float(g0[0]),
        "tilt_margin": float(min(tilt)),
    }
    return {k: float(v) for k, v in vals.items() if math.isfinite(float(v))}


@pytest.mark.parametrize("model", ["fixed_hip", "fixed_ankle", "extended"])
def test_compiled_margins_equal_the_per_step_computation(model, ankle_edge):
    """The one-pass compiled guard evaluation gives every margin of the per-step loop."""
    import dataclasses

    from frontal.analysis import margins as mg

    cases, guess = [], None
    for om in (18.0, 20.0, 22.5, 25.0):
        r = periodic_orbit(BENCHMARK, model, om, guess=guess, multipliers=False,
                           describe_orbit=False, margins=False)
        if r.exists:
            cases.append((BENCHMARK, om, r.state))
            guess = r.state
    if model == "fixed_ankle":  # near its grazing edge (almost no stance force at touchdown)
        cases.append((WIDE, ankle_edge.orbit.omega, ankle_edge.orbit.state))
    if model == "extended":  # near a band end where the trailing force dips in double support
        from frontal.book.studies_extended import PARAM_SETS

        guess = None
        for om in (11.62, 12.0):
            r = periodic_orbit(PARAM_SETS["heavy_soft"], model, om, guess=guess,
                               multipliers=False, describe_orbit=False, margins=False)
            assert r.exists
            cases.append((PARAM_SETS["heavy_soft"], om, r.state))
            guess = r.state
    assert len(cases) >= 3
    seen = set()
    for params, om, x in cases:
        ctx = MapContext.build(params, model, om)
        ref = _margins_reference(ctx, x)
        got = mg.compute(ctx, x).values_dict()
        assert len(ref) >= 9 and got.keys() == ref.keys()
        seen.update(ref)
        for k, v in ref.items():
            assert got[k] == pytest.approx(v, rel=1e-12, abs=0.0), (om, k)
    if model == "extended":
        assert "trailing_force_dip" in seen  # the dip's path is exercised too
    if model == "fixed_hip":  # a model without a specialised guards_along: generic pass
        ctx = MapContext.build(BENCHMARK, model, cases[0][1])
        ctx.model = dataclasses.replace(ctx.model, guards_along=None)
        got = mg.compute(ctx, cases[0][2]).values_dict()
        assert got == pytest.approx(_margins_reference(ctx, cases[0][2]), rel=1e-12, abs=0.0)


def test_margin_reductions_equal_the_python_ones():
    """The compiled reductions of :mod:`frontal.analysis.margins` on awkward records (short
    phases, ties, nan anywhere) give what the Python loops gave."""
    from frontal.analysis import margins as mg

    def dip(v):
        mins = [v[k] for k in range(1, len(v) - 1) if v[k - 1] > v[k] <= v[k + 1]]
        return float(min(mins)) if mins else float("nan")

    def same(a, b):
        return (math.isnan(a) and math.isnan(b)) or a == b

    rng = np.random.default_rng(3)
    for v in ([], [1.0], [2.0, 1.0], [2.0, 1.0, 3.0], [1.0, 1.0, 1.0], [3.0, 1.0, 1.0, 2.0]):
        assert same(mg._interior_dip(np.array(v, dtype=float)), dip(v))
    for _ in range(300):
        n_ss, n_ds, n_rel, n_after = (rng.integers(1, 6), rng.integers(1, 6),
                                      rng.integers(1, 6), rng.integers(0, 6))
        ph = np.array([0] * n_ss + [1] * n_ds + [2] * n_rel + [0] * n_after)
        G = rng.integers(-2, 3, (ph.size, 4)).astype(float)
        G[rng.random(G.shape) < 0.15] = np.nan
        i_td, i_lo = n_ss, n_ss + n_ds
        i_cl = i_lo + n_rel if n_after else -1
        ss = [i for i in range(ph.size) if ph[i] != 1]
        f_ss = [G[i, 1] for i in ss if i < i_td or i > i_lo]
        want = (i_td, i_lo, i_cl, min(f_ss) if f_ss else math.nan, len(f_ss),
                min(G[i, 1] for i in range(i_td, i_lo)),
                min([G[i, 2] for i in ss] + [G[i, 2] for i in range(i_td, i_lo)]),
                dip([G[i, 0] for i in range(i_td, i_lo)]),
                dip([G[i, 0] for i in ss if i < i_td]))
        got = mg._reduce(G, ph)
        assert all(same(float(a), float(b)) for a, b in zip(got, want)), (ph, G, got, want)
    assert mg._reduce(np.zeros((3, 4)), np.array([0, 0, 0]))[:3] == (-1, -1, -1)

# ---------------------------------------------------------------- solver robustness
def test_probes_near_an_event_are_shortened_and_report_status(ankle_edge):
    """At the last orbit before flight the default probes cross the event."""
    x = ankle_edge.orbit.state
    ctx = MapContext.build(WIDE, "fixed_ankle", ankle_edge.orbit.omega)
    J, s = jacobian_fd(ctx, x, central=True, report=True)
    assert s == 0 and J is not None
    mu = np.linalg.eigvals(J)
    assert np.max(np.abs(mu)) == pytest.approx(ankle_edge.orbit.max_multiplier, abs=1e-3)
    # a point past the event: the Jacobian cannot be formed and says why
    bad = x.copy()
    ctx2 = MapContext.build(WIDE, "fixed_ankle", ankle_edge.orbit.omega - 0.3)
    y, s0 = ctx2(bad)
    assert s0 == st.FLIGHT
    J2, s2 = jacobian_fd(ctx2, bad, report=True)
    assert J2 is None and s2 == st.FLIGHT


def test_newton_reports_the_event_its_trials_hit(ankle_edge):
    om = ankle_edge.edge.bracket[0] - 0.05
    ctx = MapContext.build(WIDE, "fixed_ankle", om)
    out = newton(ctx, ankle_edge.orbit.state, J0=ankle_edge.orbit.jacobian)
    assert out[2] != st.OK
    assert out.near_event == st.FLIGHT or out[2] == st.FLIGHT


# ---------------------------------------------------------------- arclength
def test_arclength_goes_around_a_known_fold():
    """P(x) = x + x^2 - mu: fixed points x = +-sqrt(mu), a fold at mu = 0."""
    def F(z):
        x, mu = z[0], z[1]
        return np.array([x * x - mu]), 0

    z0 = np.array([math.sqrt(1.0), 1.0])
    z1 = np.array([math.sqrt(0.9), 0.9])
    res = arclength(F, z0, z1, ds=0.1, max_steps=200, stop_after_fold=15)
    assert len(res.folds) == 1
    assert res.folds[0]["lam"] == pytest.approx(0.0, abs=1e-8)
    assert res.folds[0]["z"][0] == pytest.approx(0.0, abs=1e-4)
    pts = res.points
    # it came back up on the other branch, x = -sqrt(mu)
    assert pts[-1, 0] < 0 and pts[-1, 1] > 0
    assert np.allclose(pts[:, 0] ** 2, pts[:, 1], atol=1e-8)


# ---------------------------------------------------------------- extended option
def test_swing_pd_in_double_support_is_an_option():
    from frontal.dynamics.models import extended as E

    g0 = E.default_gains(BENCHMARK, None)
    g1 = E.default_gains(BENCHMARK, {"swing_pd_double_support": True})
    assert g0["swing_pd_ds"] == 0.0 and g1["swing_pd_ds"] == 1.0
    assert {k: v for k, v in g1.items() if k != "swing_pd_ds"} == \
        {k: v for k, v in g0.items() if k != "swing_pd_ds"}  # still passive stance joints
    ga = E.default_gains(BENCHMARK, {"active": True, "swing_pd_double_support": True})
    assert ga["kp_ankle"] == 150.0 and ga["swing_pd_ds"] == 1.0
    m = get_model("extended")
    ctx0 = MapContext.build(BENCHMARK, m, 20.0)
    ctx1 = MapContext.build(BENCHMARK, m, 20.0, control={"swing_pd_double_support": True})
    r0 = periodic_orbit(BENCHMARK, "extended", 20.0, describe_orbit=False)
    assert r0.exists
    # the same section state flows differently once the leading leg's PD stays on
    y0, s0 = ctx0(r0.state)
    y1, s1 = ctx1(r0.state)
    assert s0 == s1 == 0
    assert np.max(np.abs(y1 - y0)) > 1e-4


def test_summary_lists_every_special_point(hip_edge):
    text = hip_edge.summary()
    assert text.count("flip") >= 2 and "grazing" in text
    coarse = 1 if len(hip_edge.unresolved) else 0  # a line for the coarse steps, if any
    assert len(text.splitlines()) == len(hip_edge.special_points) + 4 + coarse
    assert "resolves: scanned down to" in text
    assert ("coarser than the branch's curves" in text) == bool(coarse)


def test_extended_branch_end_is_named_by_a_margin():
    """An extended-model band that ends without a multiplier crossing: the trailing leg's
    force dips to zero in double support (its liftoff would jump earlier)."""
    from frontal.book.studies_extended import PARAM_SETS

    r = min_stride_frequency(PARAM_SETS["heavy_soft"], "extended")
    assert r.edge.kind == "grazing" and r.edge.event == "trailing_force_dip"
    assert 0 < r.orbit.margins["trailing_force_dip"].value < 0.01 * 90 * 9.81


@pytest.mark.parametrize("model", ["fixed_hip", "fixed_ankle", "extended"])
def test_margins_from_the_variational_record_equal_a_plain_recorded_flow(model):
    """The orbit's margins are read from the recorded variational run (the
    sensitivities take no part in the step control, so the states and events
    are those of the plain flow): equal, to the last bit, to a fresh plain run's."""
    from frontal.analysis import margins as mg
    from frontal.analysis.orbits import jacobian_variational

    r = periodic_orbit(BENCHMARK, model, 21.0)
    ctx = MapContext.build(BENCHMARK, model, 21.0)
    fresh = mg.compute(ctx, r.state)
    assert r.margins and set(r.margins) == set(fresh)
    for k in fresh:
        assert r.margins[k].value == fresh[k].value, k
    J, flow = jacobian_variational(ctx, r.state, record=True)
    plain = ctx.flow(r.state, record=True, max_steps=mg.RECORD_STEPS)
    n = int(plain[12])
    assert int(flow[12]) == n and np.array_equal(flow[9], plain[9][:n])
    assert np.array_equal(flow[0], plain[0])
    assert np.allclose(J, r.jacobian, rtol=0, atol=0)


# ---------------------------------------------------------------- walk steps
def test_adaptive_walk_finds_the_fixed_step_answer_with_fewer_solves(hip_edge):
    """max_step lets the walk grow where max|mu| is far from 1: the same band, edges within
    the resolution, fewer orbit solves (two routes to one answer)."""
    from frontal.dynamics.validation import default_omega_max

    step = default_omega_max(BENCHMARK) / 60
    r = min_stride_frequency(BENCHMARK, "fixed_hip", max_step=4 * step)
    assert len(r.bands) == len(hip_edge.bands) == 1
    for a, b in zip(r.bands, hip_edge.bands):
        assert abs(a.omega_low - b.omega_low) <= 0.01
        assert abs(a.omega_high - b.omega_high) <= 0.01
        assert (a.lower.kind, a.upper.kind) == (b.lower.kind, b.upper.kind)
    assert abs(r.omega - hip_edge.omega) <= 0.01
    assert len(r.branch[r.branch.accepted]) < len(hip_edge.branch[hip_edge.branch.accepted])


def test_multiplier_step_grows_only_far_from_a_crossing():
    from frontal.analysis.continuation import STEP_SAFETY, multiplier_step

    s = ContinuationSettings(omega_max=30.0, omega_min=6.0, step=0.5, step_min=0.001,
                             max_step=2.0)
    # far below 1 and flat: the largest step
    assert multiplier_step([20.5, 20.0], [0.50, 0.50], s) == 2.0
    # a slope that would reach 1 within two steps: shorter than the step, so a band or
    # gap near the crossing is not stepped over (never below the stated width)
    assert multiplier_step([20.5, 20.0], [0.70, 0.80], s) == pytest.approx(
        STEP_SAFETY * 0.2 / 0.2)
    assert multiplier_step([20.5, 20.0], [0.98, 0.999], s) == s.gap_width == 0.04
    # in between: the step that changes m by STEP_SAFETY of its distance from 1
    h = multiplier_step([20.5, 20.0], [0.60, 0.65], s)
    assert h == pytest.approx(STEP_SAFETY * 0.35 / 0.1)
    # curvature seen over three orbits shortens it
    assert 0.5 < multiplier_step([21.0, 20.5, 20.0], [0.60, 0.60, 0.65], s) < h
    # a fixed-step walk, or too little history: the step
    assert multiplier_step([20.0], [0.5], s) == 0.5
    s0 = ContinuationSettings(omega_max=30.0, omega_min=6.0, step=0.5, step_min=0.001)
    assert multiplier_step([20.5, 20.0], [0.5, 0.5], s0) == 0.5


# ---------------------------------------------------------------- resolution of the sampling
def test_critical_bump_is_where_a_parabolic_bump_first_crosses_twice():
    from frontal.analysis.continuation import critical_bump

    s = np.linspace(0.0, 1.0, 200001)
    for a, b in [(0.3, 0.3), (0.02, 0.5), (0.0, 0.4), (-0.1, -0.7), (0.2, 0.05)]:
        E = float(critical_bump(a, b))
        toward = -np.sign(b) if b != 0 else -1.0
        for f, twice in ((0.98, False), (1.02, True)):
            curve = a + (b - a) * s + toward * f * E * 4 * s * (1 - s)
            inside = curve[1:-1] * np.sign(b)
            assert bool(np.any(inside < 0)) == twice, (a, b, f)
    # a crossing step: the larger offset
    assert critical_bump(-0.1, 0.3) == pytest.approx(0.3)


def test_resolution_ratios_flag_a_dip_between_samples_and_not_a_smooth_curve():
    from frontal.analysis.continuation import resolution_ratios

    w = np.arange(30.0, 10.0, -0.6)
    smooth = 0.9 + 1e-4 * (w - 20.0) ** 2 + 1e-6 * (w - 20.0) ** 3
    q = resolution_ratios(w, smooth[:, None], [1.0])
    assert np.nanmax(q) < 1e-3  # a cubic: each side's quadratic misses by the cubic term only
    # the same curve sampled with a cluster (as around a located edge) stays resolved
    wc = np.sort(np.concatenate([w, [20.004, 20.002, 19.999]]))[::-1]
    smooth_c = 0.9 + 1e-4 * (wc - 20.0) ** 2 + 1e-6 * (wc - 20.0) ** 3
    assert np.nanmax(resolution_ratios(wc, smooth_c[:, None], [1.0])) < 1e-3
    # a narrow unstable bump between samples (its flank shows at the neighbours)
    bump = 0.97 + 0.05 * np.exp(-((w - 20.1) / 0.35) ** 2)
    q = resolution_ratios(w, bump[:, None], [1.0])
    flagged = w[np.nan_to_num(q) > 1.0]
    assert np.any((flagged > 19.0) & (flagged < 21.5))
    assert np.all(np.nan_to_num(q[(w > 23) | (w < 17)]) <= 1.0)
    # margins (threshold 0) are judged the same way, and a curve on its threshold is skipped
    both = np.column_stack([smooth, np.zeros_like(w)])
    assert np.nanmax(resolution_ratios(w, both, [1.0, 0.0])) < 1e-3


def test_benchmark_fixed_hip_steps_are_resolved_after_refinement(hip_edge):
    """The fixed-step walk's coarse steps sit next to the lower flip edge and the branch
    end; refining them changes neither the band nor omega_s,min beyond the resolution."""
    u = hip_edge.unresolved
    assert len(u) >= 1
    assert np.all(u.resolution > 1.0)
    r = min_stride_frequency(BENCHMARK, "fixed_hip", refine=True)
    assert r.unresolved.empty
    assert r.n_bands == hip_edge.n_bands == 1
    for a, b in zip(r.bands, hip_edge.bands):
        assert abs(a.omega_low - b.omega_low) <= 0.01
        assert abs(a.omega_high - b.omega_high) <= 0.01
        assert (a.lower.kind, a.upper.kind) == (b.lower.kind, b.upper.kind)
    assert abs(r.omega - hip_edge.omega) <= 0.01
    assert (r.branch.route == "refine").any()


def _middle_gap(r):
    """The extended benchmark's unstable sliver between its two lower bands: (upper band's
    lower edge, lower band's upper edge), or ``None`` when the bands run together."""
    low = [b for b in r.bands if b.omega_high < 25.0]
    if len(low) != 2:
        return None
    return low[0].omega_low, low[1].omega_high


BENCH_STEP = 36.080484262956645 / 60  # the default step at the benchmark (omega_max / 60)


@pytest.mark.parametrize("kw", [{}, {"max_step": 4 * BENCH_STEP}, {"step": 0.3}, {"step": 0.4},
                                {"step": 0.5}, {"step": 0.8}, {"rtol": 1e-9}, {"rtol": 1e-11}],
                         ids=lambda kw: ",".join(f"{k}={v:.3g}" for k, v in kw.items()) or "default")
def test_two_bands_close_together_stay_separate(kw):
    """The extended benchmark's middle band [16.21, 24.40] and lowest band [14.34, 16.14] are
    0.07 rad/s apart (the multiplier above 1 between them). Before the steps shrank where a
    curve nears its threshold, steps of 0.4, 0.8 or max_step = 4 step walked over the gap
    and merged the bands; now they stay separate, with the same edges, at every step and
    tolerance."""
    r = min_stride_frequency(BENCHMARK, "extended", **kw)
    gap = _middle_gap(r)
    assert gap is not None, r.summary()
    lo_of_upper, hi_of_lower = gap
    assert 16.18 < lo_of_upper < 16.24 and 16.12 < hi_of_lower < 16.17, r.summary()
    assert lo_of_upper - hi_of_lower > r.width  # the gap is wider than the stated width
    assert r.width == pytest.approx(0.04)
    assert abs(r.omega - 14.345) < 0.01


def test_refinement_keeps_the_bands_of_the_walk():
    """``refine=True`` halves the steps coarser than the curves: the bands the walk found
    (three on the extended benchmark) stay, with the same omega_s,min."""
    step = BENCH_STEP
    coarse = min_stride_frequency(BENCHMARK, "extended", max_step=4 * step)
    fine = min_stride_frequency(BENCHMARK, "extended", max_step=4 * step, refine=True)
    assert coarse.n_bands == fine.n_bands == 3
    assert len(fine.unresolved) <= len(coarse.unresolved)
    lows = sorted(b.omega_low for b in fine.bands)
    assert 16.1 < lows[1] < 16.3
    assert abs(fine.omega - coarse.omega) <= 0.01


@pytest.mark.parametrize("bad", [0.1, -1.0, float("nan"), "big"])
def test_max_step_is_validated(bad):
    with pytest.raises(ValueError, match="max_step"):
        min_stride_frequency(BENCHMARK, "fixed_hip", max_step=bad)


def test_newton_gives_up_early_where_no_fixed_point_is_near():
    """P(x) = x + 1 + 0.1 x^2 has no fixed point: the residual stalls at 1. Newton stops
    after a bounded number of trial points instead of its iteration cap."""
    from frontal.analysis.orbits import STALL_ITERATIONS, STALL_MAPS

    calls = []

    def P(x):
        calls.append(1)
        return x + 1.0 + 0.1 * x * x, 0

    out = newton(P, np.array([0.3, -0.2]), max_iter=1000)
    assert out[2] == st.NO_CONVERGENCE
    assert out[1] > 0.5
    # the finite-difference Jacobians (2 probes each) included
    assert len(calls) <= 3 * (STALL_MAPS + 2 * STALL_ITERATIONS)

    # and a solvable map still converges from the same start
    out = newton(lambda x: (0.5 * x + 0.1, 0), np.array([0.3, -0.2]))
    assert out[2] == st.OK and np.allclose(out[0], 0.2, atol=1e-9)


def test_min_hip_width_brackets_the_threshold_and_returns_a_stable_lo():
    from frontal.analysis.search import has_stable_cycle, min_hip_width

    res = 4e-3
    w = min_hip_width(BENCHMARK, "fixed_hip", lo=0.2, hi=0.9, resolution=res)
    assert has_stable_cycle(BENCHMARK.replace(hip_width=w), "fixed_hip")
    assert not has_stable_cycle(BENCHMARK.replace(hip_width=w - res), "fixed_hip")
    # a bracket whose lower end is already stable: that end (probed last)
    assert min_hip_width(BENCHMARK, "fixed_hip", lo=w + 0.02, hi=0.9, resolution=res) == w + 0.02


def test_a_branch_end_explained_by_its_event_is_named_without_other_routes(hip_edge):
    """One floor step below the last orbit the solve hits flight while the stance force
    is almost gone: that is the grazing end, and no other route is spent on it."""
    from types import SimpleNamespace

    from frontal.analysis import search

    end = hip_edge.branch_end
    assert end.kind == "grazing" and end.event in ("stance_force_min", "stance_force_touchdown")
    routes = set(hip_edge.branch.route)
    assert not routes & {"last_state", "finite_differences", "map_iteration", "nelder_mead"}
    last = periodic_orbit(BENCHMARK, "fixed_hip", 10.0, describe_orbit=False)
    for om in (9.0, 8.4, 8.0, 7.8, 7.77, end.bracket[1]):  # down the branch to its last orbit
        last = periodic_orbit(BENCHMARK, "fixed_hip", om, guess=last.state, describe_orbit=False)
    assert last.exists
    br = search._Branch(BENCHMARK, get_model("fixed_hip"), None, ContinuationSettings(
        omega_max=30.0, omega_min=5.0, step=0.5, step_min=0.01 / 8), {}, None)
    flight = SimpleNamespace(near_event=st.FLIGHT, history=[])
    assert br.explained_end(last, flight) == end.event
    # a failure the small margin does not guard, or none at all, is not explained
    other = SimpleNamespace(near_event=st.SWING_FOOT_BELOW_GROUND, history=[])
    assert br.explained_end(last, other) is None
    assert br.explained_end(last, SimpleNamespace(near_event=0, history=[])) is None
    # far from the end no margin is small: not explained either
    mid = periodic_orbit(BENCHMARK, "fixed_hip", 20.0, describe_orbit=False)
    assert br.explained_end(mid, flight) is None


def test_an_edge_where_the_stable_cycle_is_lost_is_named_by_its_vanishing_margin():
    """The extended benchmark's middle band ends near 16.21 rad/s where the trailing
    leg's force dip in double support reaches zero: liftoff jumps to the dip, and no
    stable orbit is found just below (the multiplier shoots up in the last 1e-3 rad/s before).
    The edge is located to the resolution and named by that margin; the walk steps across
    the short gap without an orbit onto the cycle that lifts off at the dip."""
    r = min_stride_frequency(BENCHMARK, "extended")
    band = next(b for b in r.bands if 16.1 < b.omega_low < 16.3)
    e = band.lower
    assert e.kind == "grazing" and e.event == "trailing_force_dip", r.summary()
    assert e.precision <= 0.01 and e.bracket[0] <= e.omega <= e.bracket[1]
    assert e.value == e.evidence["margin_last"] > 0  # the margin, not the multiplier beyond
    # the band above ends there, at a stable orbit with almost no dip force left
    assert band.low_orbit.stable and abs(band.low_orbit.omega - e.bracket[1]) < 1e-9
    assert band.omega_low == e.omega  # the band's edge is the located one
    assert 0 < band.low_orbit.margins["trailing_force_dip"].value < 0.01 * 9.81
    # just below the bracket, continuation from the band's last orbit finds no stable cycle
    # (none at all, or the unstable one whose liftoff has jumped to the dip)
    below = periodic_orbit(BENCHMARK, "extended", e.bracket[0] - 0.01,
                           guess=band.low_orbit.state, describe_orbit=False)
    assert not (below.exists and below.stable)
    # the walk went on beyond the gap (a hop), and the lowest band is unaffected
    assert (r.branch.route == "hop").any()
    assert r.bands[-1].upper.kind == "torus" and r.bands[-1].omega_high < e.bracket[0]


def test_chord_matrix_extrapolates_the_jacobians_to_third_order():
    """Along a smooth branch the quadratic through three exact Jacobians is far closer
    to the Jacobian at the next step than the line through two (error ~ h^3 vs h^2),
    and it falls back to the line where the orbits are crowded against the step."""
    from frontal.analysis.search import _Branch

    seq, g = [], None
    for om in (20.9, 20.6, 20.3):
        r = periodic_orbit(BENCHMARK, "fixed_hip", om, guess=g, describe_orbit=False)
        g = r.state
        seq.append(r)
    exact = periodic_orbit(BENCHMARK, "fixed_hip", 20.0, guess=g, describe_orbit=False).jacobian
    quad = _Branch.chord(seq, 20.0)
    line = _Branch.chord(seq[-2:], 20.0)
    e_quad, e_line = np.max(np.abs(quad - exact)), np.max(np.abs(line - exact))
    assert e_quad < 0.3 * e_line, (e_quad, e_line)
    # crowded: a step of 3 rad/s from orbits 0.3 apart takes the line through the last two
    assert np.allclose(_Branch.chord(seq, 17.3), _Branch.chord(seq[-2:], 17.3))


def test_the_lower_cycle_near_the_gap_loses_stability_as_its_liftoff_turns_tangential():
    """Approaching the gap near 16.2 rad/s from below, the extended cycle lifts off where
    the trailing leg's force dips to zero, ever more tangentially: the saltation at
    liftoff divides by the force's rate there, and the largest multiplier grows about
    affinely in 1 / rate until the cycle is lost."""
    from frontal.book.studies_edges import _follow_sheet

    rows, lost = _follow_sheet(BENCHMARK, 16.17, 16.21, (0.004, 0.0005), 16.0)
    assert 16.19 < lost < 16.212
    assert len(rows) >= 8 and all(r["liftoff_at_dip"] for r in rows)
    rate = np.array([r["liftoff_rate"] for r in rows])
    mu = np.array([r["max_multiplier"] for r in rows])
    assert np.all(np.diff(rate) < 0) and np.all(np.diff(mu) > 0)
    assert rate[-1] < 0.5 * rate[0] and mu[-1] > 1.3 * mu[0] and mu[0] > 1.0
    x = 1.0 / rate
    slope, icpt = np.polyfit(x, mu, 1)
    resid = mu - (slope * x + icpt)
    assert slope > 0 and np.max(np.abs(resid)) < 0.05 * mu.max(), (slope, icpt, resid)


SADDLE_NODE = BENCHMARK.replace(mass=60.0, stiffness=14000.0, hip_width=0.36, damping_ratio=0.2)
"""Fixed-ankle robot whose lower stable band (about 13.26 to 14.16 rad/s) ends where the
cycle meets another one and both vanish: a real multiplier rises steeply towards +1."""


def test_a_band_ending_in_a_fold_far_from_the_window_is_named_a_fold():
    r = min_stride_frequency(SADDLE_NODE, "fixed_ankle")
    low = r.bands[-1]
    assert low.lower.kind == "fold", low.lower
    # the last orbits: a real multiplier still far from +1, but rising to it faster and
    # faster, as it does when the frequency approaches a fold from the side with cycles
    mu = [abs(m.real - 1) for m in low.low_orbit.multipliers
          if abs(m.imag) < 1e-9 and m.real > 0]
    assert min(mu) > 0.2  # outside the fold window: the old end was an unnamed failure
    lo, hi = low.lower.bracket
    assert lo <= low.lower.omega <= hi < low.low_orbit.omega
    assert r.bracket[0] <= r.omega <= r.bracket[1]
    # the same fold when the walk reaches it from a different start and step
    near = min_stride_frequency(SADDLE_NODE, "fixed_ankle", omega_max=13.35,
                                omega_min=13.0, step=0.02)
    assert near.edge.kind == "fold"
    assert abs(near.edge.omega - low.lower.omega) < 1e-3
    # and no cycle a little below it, from the last orbit's state
    below = periodic_orbit(SADDLE_NODE, "fixed_ankle", low.lower.omega - 0.005,
                           guess=low.low_orbit.state)
    assert not below.exists
