"""Physics and behaviour of the core engine and the two simple models."""
import math
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from frontal import BENCHMARK, ModelParams, periodic_orbit
from frontal.dynamics import status as st
from frontal.dynamics.gait import neutral_length, neutral_profile
from frontal.dynamics.layout import pack
from frontal.dynamics.models import get_model, rigid
from frontal.analysis.orbits import MapContext
from frontal.analysis.search import min_stride_frequency
from frontal.analysis.simulation import simulate

ROOT = Path(__file__).resolve().parent.parent
MODELS = ["fixed_hip", "fixed_ankle"]


# ---------------------------------------------------------------- derivation
def test_generated_eom_is_current():
    from frontal.dynamics.derive import generate

    assert (ROOT / "frontal/dynamics/models/_eom.py").read_text() == generate()


def test_specialised_engine_is_current():
    from frontal.dynamics.engine import SPECIALISED, specialised_source

    for mod, path in SPECIALISED.items():
        assert (ROOT / path).read_text() == specialised_source(mod)


@pytest.mark.parametrize("model", MODELS)
def test_single_support_conserves_energy_without_damping(model):
    """zeta = 0, constant neutral length: T + V + spring energy is constant."""
    params = BENCHMARK.replace(damping_ratio=0.0, retraction=0.0)
    m = get_model(model)
    p = pack(params, 20.0, variant=m.variant)
    l0, k = params.leg_length, params.stiffness

    def f(t, y):
        dy = np.zeros(5)
        m.rhs(0, t, y, 0.7, p, dy)
        return dy

    def energy(y):
        T, V = rigid.energy(y[0], y[1], y[2], y[3], p)
        return T + V + 0.5 * k * (y[0] - l0) ** 2

    y0 = np.array([0.85, 0.05, 0.3, -0.4, 0.8])
    sol = solve_ivp(f, (0, 0.12), y0, method="DOP853", rtol=1e-12, atol=1e-12, dense_output=True)
    E = [energy(sol.sol(t)) for t in np.linspace(0, 0.12, 50)]
    assert np.ptp(E) < 1e-7 * abs(E[0])
    # and the motion is not trivial: energy moves between its forms
    assert np.ptp([rigid.energy(*sol.sol(t)[:4], p)[0] for t in np.linspace(0, 0.12, 50)]) > 1.0


# ---------------------------------------------------------------- the clock
@pytest.mark.parametrize("profile", ["quintic", "sinusoid"])
def test_neutral_length_profile(profile):
    params = BENCHMARK.replace(profile=profile)
    omega = 2 * math.pi / 0.3  # T = 0.3 s, paper Fig. 2
    p = pack(params, omega)
    s, l0, delta = params.swing_fraction, params.leg_length, params.retraction_depth
    assert neutral_length(0.0, p)[0] == pytest.approx(l0)
    assert neutral_length(s / 2, p)[0] == pytest.approx(l0 - delta)  # full retraction 0.18 m
    assert neutral_length(0.7, p) == (l0, 0.0)
    t = np.linspace(0, 0.6, 20001)
    ln, lnd = neutral_profile(params, omega, t)
    assert ln.min() == pytest.approx(l0 - delta, abs=1e-4)
    # the rate is the time derivative of the length
    num = np.gradient(ln, t)
    assert np.max(np.abs(num - lnd)[5:-5]) < 2e-3 * np.max(np.abs(lnd))
    # the two legs run half a period apart
    ln2, _ = neutral_profile(params, omega, t + 0.15)
    ln3, _ = neutral_profile(params, omega, t, offset=0.5)
    assert np.allclose(ln2, ln3)


# ---------------------------------------------------------------- impact
@pytest.mark.parametrize("model", MODELS)
def test_impact_projects_onto_double_support_and_loses_energy(model):
    m = get_model(model)
    p = pack(BENCHMARK, 20.0, variant=m.variant)
    y = np.array([0.84, 0.03, -0.2, 0.6, 0.8])
    before = y.copy()
    new_phase, kind, status = m.reset(0, 0, 0.05, y, 0.7, p)
    assert (new_phase, kind) == (rigid.DS, 1)
    # impulse only along the new constraint: first row of M (qd+ - qd-) vanishes
    m11, m12, m22 = rigid._mass(y[0], y[1], p)
    dq = y[2:4] - before[2:4]
    assert abs(m11 * dq[0] + m12 * dq[1]) < 1e-12
    # the new constraint holds: the leading hip moves only along the leading leg
    def hip2(q):
        return np.array(m.points(np.array([q[0], q[1], 0, 0, before[4]]), 0, p)["swing_hip"])
    eps = 1e-7
    J = np.column_stack([(hip2(y[:2] + e) - hip2(y[:2] - e)) / (2 * eps)
                         for e in np.eye(2) * eps])
    v_hip = J @ y[2:4]
    foot = np.array(m.points(before, 0, p)["swing_foot"])
    leg_dir = (np.array(hip2(y[:2])) - foot) / np.linalg.norm(np.array(hip2(y[:2])) - foot)
    assert abs(leg_dir[0] * v_hip[1] - leg_dir[1] * v_hip[0]) < 1e-9
    # kinetic energy does not rise
    T0, _ = rigid.energy(*before[:4], p)
    T1, _ = rigid.energy(*y[:4], p)
    assert T1 <= T0 + 1e-12
    assert T1 < T0  # a real loss here: the tilt rate was non-zero


# ---------------------------------------------------------------- events
@pytest.mark.parametrize("model", MODELS)
def test_touchdown_and_liftoff_are_located(model):
    r = periodic_orbit(BENCHMARK, model, 20.0)
    assert r.exists
    tr = simulate(BENCHMARK, model, 20.0, state=r.state, strides=2)
    assert tr.status == 0
    kinds = [k for _, k in tr.events]
    # the released foot clears h_c after each liftoff (then touchdown is armed)
    assert kinds[:6] == ["touchdown", "liftoff", "clearance"] * 2
    df = tr.to_frame()
    t_td = tr.events[0][0]
    at = df[np.isclose(df.t, t_td, atol=1e-12)]
    # at touchdown the swing foot is on the ground, before it is above
    assert abs(at.swing_foot_y.iloc[0]) < 1e-9
    assert (df[df.t < t_td - 1e-6].swing_foot_y > 0).all()
    # liftoff where the trailing leg force reaches zero
    t_lo = tr.events[1][0]
    rows = df[np.isclose(df.t, t_lo, atol=1e-12)]
    assert abs(rows.F_stance.iloc[0]) < 1e-6 * BENCHMARK.mass * 9.81
    assert (df[(df.t > t_td + 1e-6) & (df.t < t_lo - 1e-6)].F_stance > 0).all()


@pytest.mark.parametrize("model", MODELS)
def test_flight_is_detected(model):
    p = BENCHMARK
    lsw = neutral_length(0.2, pack(p, 20.0))[0]
    tr = simulate(p, model, 20.0, state=[p.equilibrium_length, 0.0, 2.5, 0.0, lsw], strides=1)
    assert tr.status == st.FLIGHT
    assert "flight" in tr.reason


# ---------------------------------------------------------------- invariants
@pytest.mark.parametrize("model", MODELS)
def test_equal_k_over_m_gives_the_same_cycle(model):
    a = periodic_orbit(BENCHMARK, model, 20.0)
    other = BENCHMARK.replace(mass=55.0, stiffness=10_000.0 * 55.0 / 80.0)
    b = periodic_orbit(other, model, 20.0, guess=a.state)
    assert a.exists and b.exists
    assert np.allclose(a.state, b.state, atol=1e-8)
    # multipliers from the variational equations: equal to solver precision
    assert abs(a.max_multiplier - b.max_multiplier) < 1e-7


def test_equal_k_over_m_gives_the_same_min_frequency():
    other = BENCHMARK.replace(mass=60.0, stiffness=7_500.0)
    a = min_stride_frequency(BENCHMARK, "fixed_ankle")
    b = min_stride_frequency(other, "fixed_ankle")
    assert a.found and b.found
    assert abs(a.omega - b.omega) <= 0.011


@pytest.mark.parametrize("model", MODELS)
def test_cycle_is_mirror_symmetric(model):
    """Half a stride later the motion is the mirror image: torso x(t + T/2) = -x(t)."""
    r = periodic_orbit(BENCHMARK, model, 20.0)
    tr = simulate(BENCHMARK, model, 20.0, state=r.state, strides=1.0)
    T = 2 * math.pi / 20.0
    tx = tr.points["torso"][:, 0]
    ty = tr.points["torso"][:, 1]
    ts = np.linspace(0.01, T / 2 - 0.01, 20)
    x1 = np.interp(ts, tr.t, tx)
    x2 = np.interp(ts + T / 2, tr.t, tx)
    y1 = np.interp(ts, tr.t, ty)
    y2 = np.interp(ts + T / 2, tr.t, ty)
    # mirror axis: midway between the two feet (the step width need not equal w)
    feet = tr.points["stance_foot"][:, 0]
    axis = 0.5 * (feet.min() + feet.max())
    assert np.max(np.abs((x1 - axis) + (x2 - axis))) < 2e-6
    assert np.max(np.abs(y1 - y2)) < 2e-4
    assert np.max(np.abs(x1)) > 1e-3  # the torso does sway
    # the stance leg alternates
    assert set(tr.stance) == {0, 1}


@pytest.mark.parametrize("model", MODELS)
def test_multipliers_converge_as_tolerance_tightens(model):
    mus = {}
    for rtol in (1e-7, 1e-9, 1e-11):
        r = periodic_orbit(BENCHMARK, model, 18.0, rtol=rtol, atol=rtol * 1e-2)
        assert r.exists
        mus[rtol] = r.max_multiplier
    e1 = abs(mus[1e-7] - mus[1e-11])
    e2 = abs(mus[1e-9] - mus[1e-11])
    assert e2 < 1e-5
    assert e2 <= e1 + 1e-9


def test_fixed_point_is_a_fixed_point():
    r = periodic_orbit(BENCHMARK, "fixed_hip", 20.0)
    ctx = MapContext.build(BENCHMARK, "fixed_hip", 20.0)
    y, s = ctx(r.state)
    assert s == 0
    assert np.max(np.abs(y - r.state)) < 1e-9
    assert r.stable == (r.max_multiplier < 1)


# ---------------------------------------------------------------- search
def test_min_stride_frequency_brackets_a_stability_change():
    r = min_stride_frequency(BENCHMARK, "fixed_hip")
    assert r.found
    lo, hi = r.bracket
    assert hi - lo <= 0.0100001
    above = periodic_orbit(BENCHMARK, "fixed_hip", hi, guess=r.orbit.state)
    assert above.stable
    below = periodic_orbit(BENCHMARK, "fixed_hip", lo, guess=r.orbit.state)
    assert not below.stable
    assert r.crossing == r.edge.kind == "flip"
    assert set(r.branch.columns) >= {"omega", "max_multiplier", "stable", "status"}
    assert r.omega_hz == pytest.approx(r.omega / (2 * math.pi))


# ---------------------------------------------------------------- validation
@pytest.mark.parametrize("field,value", [
    ("mass", -1.0), ("mass", float("nan")), ("stiffness", 0.0), ("leg_length", -0.9),
    ("hip_width", 0.0), ("swing_fraction", 0.6), ("swing_fraction", 0.0),
    ("retraction", 1.0), ("damping_ratio", -0.1), ("torso_offset", float("inf")),
])
def test_invalid_parameters_name_the_field(field, value):
    kw = dict(mass=80.0, stiffness=10_000.0, leg_length=0.9, hip_width=0.45)
    kw[field] = value
    with pytest.raises(ValueError, match=field):
        ModelParams(**kw)


def test_too_soft_leg_is_rejected():
    with pytest.raises(ValueError, match="stiffness"):
        ModelParams(mass=100.0, stiffness=1000.0, leg_length=0.9, hip_width=0.45)


def test_bad_profile_and_model_and_omega():
    with pytest.raises(ValueError, match="profile"):
        BENCHMARK.replace(profile="cubic")
    with pytest.raises(ValueError, match="model"):
        periodic_orbit(BENCHMARK, "fixed_knee", 20.0)
    with pytest.raises(ValueError, match="omega"):
        periodic_orbit(BENCHMARK, "fixed_hip", -3.0)


def test_derived_quantities():
    p = BENCHMARK
    assert p.natural_frequency == pytest.approx(math.sqrt(125.0))
    assert p.equilibrium_length == pytest.approx(0.9 - 80 * 9.81 / 10_000)
    assert p.damping == pytest.approx(0.2 * math.sqrt(10_000 * 80))
    # paper eq. 4 <=> eq. 5: sqrt(k_hat) * omega_p = omega_n
    assert math.sqrt(p.dimensionless_stiffness) * p.pendulum_frequency == pytest.approx(
        p.natural_frequency)


# ---------------------------------------------------------------- exact Jacobians
@pytest.mark.parametrize("model,omega", [("fixed_hip", 18.0), ("fixed_ankle", 20.0)])
def test_variational_jacobian_agrees_with_finite_differences(model, omega):
    import frontal.analysis.orbits as O

    r = periodic_orbit(BENCHMARK, model, omega, jacobian="variational")
    ctx = MapContext.build(BENCHMARK, model, omega, rtol=1e-12, atol=1e-14)
    J_var = O.jacobian_variational(ctx, r.state)
    errs = []
    for step in (1e-2, 1e-3, 1e-4):
        old = O.FD_STEP
        O.FD_STEP = step
        try:
            J_fd = O.jacobian_fd(ctx, r.state, central=True)
        finally:
            O.FD_STEP = old
        errs.append(np.max(np.abs(J_fd - J_var)))
    # central differences converge towards the variational Jacobian as the step shrinks
    assert errs[1] < errs[0] and errs[2] < errs[1]
    assert errs[2] < 1e-6


@pytest.mark.parametrize("model,omega", [("fixed_hip", 18.0), ("fixed_ankle", 20.0)])
def test_variational_multipliers_do_not_move_with_tolerance(model, omega):
    a = periodic_orbit(BENCHMARK, model, omega, jacobian="variational")
    b = periodic_orbit(BENCHMARK, model, omega, guess=a.state, jacobian="variational",
                       rtol=1e-12, atol=1e-14)
    assert np.max(np.abs(a.jacobian - b.jacobian)) < 1e-7
    assert abs(a.max_multiplier - b.max_multiplier) < 1e-8


@pytest.mark.parametrize("model", MODELS)
def test_section_with_swing_foot_below_ground_is_rejected(model):
    r = periodic_orbit(BENCHMARK, model, 20.0)
    x = r.state.copy()
    x[4] = x[0] + 0.3  # a swing leg much longer than the stance leg: foot under the ground
    ctx = MapContext.build(BENCHMARK, model, 20.0)
    y, s = ctx(x)
    assert s == st.SWING_FOOT_BELOW_GROUND


def test_degenerate_fixed_ankle_is_rejected():
    p = BENCHMARK.replace(torso_offset=0.0)
    with pytest.raises(ValueError, match="torso_offset"):
        periodic_orbit(p, "fixed_ankle", 20.0)
    # the fixed hip is fine with d = 0 (its mass matrix stays regular)
    assert periodic_orbit(p, "fixed_hip", 20.0).exists


@pytest.mark.parametrize("model,omega", [("fixed_hip", 18.0), ("fixed_ankle", 20.0),
                                         ("extended", 20.0)])
def test_last_newton_map_with_the_variational_equations(model, omega):
    """A Newton step expected to converge runs with the variational equations: the orbit,
    its Jacobian and its margins are those of the separate run, with one map fewer."""
    import frontal.analysis.orbits as O

    ref = periodic_orbit(BENCHMARK, model, omega)
    guess = ref.state + 1e-6 * np.maximum(1.0, np.abs(ref.state))
    ctx = MapContext.build(BENCHMARK, model, omega)
    plain = O.shoot(ctx, BENCHMARK, guess=guess, describe_orbit=False)
    ctx2 = MapContext.build(BENCHMARK, model, omega)
    # the exact Jacobian as chord matrix: the first step contracts by far more than 1e-6
    fast = O.shoot(ctx2, BENCHMARK, guess=guess, describe_orbit=False, _jacobian=ref.jacobian,
                   _rate=1e-6)
    nmaps = fast.nmaps
    assert fast.exists and plain.exists
    assert np.max(np.abs(fast.state - ref.state)) <= 10 * O.map_noise(ctx, ref.state)
    # the Jacobian handed back is the one at the returned state, bit for bit
    assert np.array_equal(fast.jacobian, O.jacobian_variational(ctx2, fast.state))
    assert fast.margins.flat() == O.shoot(MapContext.build(BENCHMARK, model, omega), BENCHMARK,
                                          guess=fast.state, describe_orbit=False).margins.flat()
    # the first step converged with the exact run: one map for the residual, one with DP
    assert nmaps == 2
    assert plain.nmaps > nmaps
    assert fast.max_multiplier == pytest.approx(plain.max_multiplier, abs=1e-8)


@pytest.mark.parametrize("model,control", [("fixed_hip", None), ("fixed_ankle", {"kp": 150.0}),
                                           ("extended", None), ("extended", {"kp_ankle": 300.0})])
def test_map_context_at_another_frequency_is_the_built_one(model, control):
    """A search packs the parameters once and changes only the period per solve."""
    a = MapContext.build(BENCHMARK, model, 20.0, control).at(13.7)
    b = MapContext.build(BENCHMARK, model, 13.7, control)
    assert np.array_equal(a.p, b.p) and a.omega == b.omega and a.model is b.model
    x = periodic_orbit(BENCHMARK, model, 13.7, control=control).state
    assert np.array_equal(a(x)[0], b(x)[0])
    with pytest.raises(ValueError, match="omega"):
        b.at(-1.0)
