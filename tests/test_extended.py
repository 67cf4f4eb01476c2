"""Physical checks of the extended model (frontal.dynamics.models.extended).

Energy, Newton's law on the whole system, the plastic impact, the liftoff
event, the constraint drift and the reduction towards the fixed-hip model.
Each check compares the sympy-derived equations with an independent
consequence of mechanics, so a wrong sign or term in the EOM fails them.
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from frontal.dynamics.layout import P_T, pack
from frontal.dynamics.models import extended as E
from frontal.dynamics.models import get_model
from frontal.analysis.orbits import MapContext, periodic_orbit
from frontal.dynamics.params import BENCHMARK, GRAVITY

MODEL = get_model("extended")
OMEGA = 20.0
TEN_STRIDES = 10 * 2 * math.pi / OMEGA  # s
CONSERVATIVE = BENCHMARK.replace(damping_ratio=0.0, retraction=0.0)
"""zeta = 0 and l_n = l0 held constant: no leg dissipation, no actuation."""


def _p(params, variant=E.LOCKED, **gains):
    """Packed parameters with the given K_P (N m/rad) and every K_D = 0.

    The LOCKED variant's PDs act on the joint coordinates themselves, so with
    K_D = 0 they are conservative springs (1/2 K_P angle^2 is in the energy).
    The paper's LEVEL targets are not: a hip torque driven by the pelvis'
    *absolute* angle acts on the relative hip coordinate only, so it has no
    potential (the energy test would fail with it, rightly).
    """
    ctl = {"active": False, "kp_swing": 0.0, "kd_ankle": 0.0, "kd_hip": 0.0, "kd_swing": 0.0}
    ctl.update(gains)
    return pack(params, OMEGA, E.default_gains(params, ctl), variant=variant)


def _integrate(phase, y0, p, t1, n_out=200):
    """Integrate one continuous phase (no events) with scipy's DOP853."""
    sol = solve_ivp(lambda t, y: _f(phase, t, y, p), (0.0, t1), y0, method="DOP853",
                    rtol=1e-11, atol=1e-12, t_eval=np.linspace(0.0, t1, n_out))
    assert sol.success
    return sol.y.T


def _f(phase, t, y, p):
    dy = np.empty(10)
    E.rhs(phase, t, y, 0.0, p, dy)
    return dy


def _energy(y, p):
    T, V = MODEL.energy(y, p)
    return T + V


Y_SS = np.array([0.84, 0.03, 0.05, 0.91, -0.04, 0.1, -0.2, 0.3, 0.05, 0.1])
"""A generic single-support state (leg lengths in m, angles in rad, rates /s)."""


@pytest.fixture(scope="module")
def orbit():
    """The benchmark's passive periodic orbit at omega = 20 rad/s and its recorded half stride."""
    r = periodic_orbit(BENCHMARK, "extended", OMEGA)
    assert r.exists, r.reason
    ctx = MapContext.build(BENCHMARK, "extended", OMEGA)
    out = ctx.flow(r.state, record=True)
    n = out[12]
    return r, ctx, out[8][:n], out[9][:n], out[10][:n], out[11][:n]


# --------------------------------------------------------------- energy
@pytest.mark.parametrize("gains, t1", [
    ({"kp_ankle": 2000.0, "kp_hip": 500.0, "kp_swing": 400.0}, TEN_STRIDES),
    ({}, 0.25),  # fully passive: it topples, so only a quarter second
    ({"variant": E.LEVEL}, 0.25),  # same, through the paper's variant
])
def test_single_support_conserves_energy(gains, t1):
    """zeta = 0, constant l_n, K_D = 0: kinetic + gravity + leg springs + PD springs is constant.

    Bound: 1e-7 J (of ~700 J) over ten strides' worth of time (3.1 s).
    """
    p = _p(CONSERVATIVE, **gains)
    ys = _integrate(0, Y_SS, p, t1)
    e = np.array([_energy(y, p) for y in ys])
    assert np.ptp(ys[:, 1]) > 0.01  # it does move
    assert np.max(np.abs(e - e[0])) < 1e-7


def test_energy_detects_damping():
    """The same run with zeta = 0.1 loses energy: the check can fail."""
    p = _p(BENCHMARK.replace(retraction=0.0), kp_ankle=2000.0, kp_hip=500.0, kp_swing=400.0)
    ys = _integrate(0, Y_SS, p, 0.5)
    assert _energy(ys[-1], p) < _energy(ys[0], p) - 1.0


def test_energy_detects_nonconservative_pd():
    """The paper's pelvis-level hip PD has no potential: energy is not conserved with it."""
    p = _p(CONSERVATIVE, variant=E.LEVEL, kp_ankle=2000.0, kp_hip=500.0, kp_swing=400.0)
    ys = _integrate(0, Y_SS, p, 0.5)
    e = np.array([_energy(y, p) for y in ys])
    assert np.max(np.abs(e - e[0])) > 1.0


def test_double_support_drift_and_energy(orbit):
    """Double support over ten strides' time: the leading foot stays put (drift < 1e-8 m)
    and the conservative system keeps its energy (< 1e-7 J).

    The stance foot is pinned exactly by the coordinates; the leading foot is
    held at acceleration level only, so its position drift is the check.
    """
    r, ctx, ts, ys, ph, ps = orbit
    i = int(np.argmax(ph == 1)) - 1  # last single-support sample = the touchdown state
    y0 = ys[i].copy()
    p = _p(CONSERVATIVE, kp_ankle=2000.0, kp_hip=500.0)
    E.impact(y0, p)
    out = _integrate(1, y0, p, TEN_STRIDES)
    feet = np.array([E.foot_state(2, *E.lift(y, p), p)[:2] for y in out])
    assert np.ptp(out[:, 1]) > 1e-3  # the stance-leg tilt does move in double support
    assert np.max(np.abs(feet - feet[0])) < 1e-8
    e = np.array([_energy(y, p) for y in out])
    assert np.max(np.abs(e - e[0])) < 1e-7


# --------------------------------------------------------------- Newton
def test_newton_on_total_system(orbit):
    """d/dt (total momentum) = ground forces + total weight, in both phases (to 1e-9 m g)."""
    r, ctx, ts, ys, ph, ps = orbit
    p = ctx.p
    mg = BENCHMARK.mass * GRAVITY
    checked = set()
    for t, y, phase, psi in zip(ts[::5], ys[::5], ph[::5], ps[::5]):
        qdd, lam = E.solve(phase, t, y, psi, p)
        q, qd = E.lift(y, p)
        P, Pd = E.momentum(q, qd, p)
        dp = P @ qdd + Pd
        force = np.array([lam[0] + lam[2], lam[1] + lam[3] - mg])
        assert np.allclose(dp, force, atol=1e-9 * mg, rtol=0)
        if phase == 1:
            assert lam[3] > 0.0  # the leading foot carries load
        checked.add(int(phase))
    assert checked == {0, 1, 2}  # phase 2: single support before the released foot clears h_c


# --------------------------------------------------------------- impact
def test_plastic_impact(orbit):
    """After touchdown both feet are at rest and kinetic energy did not rise."""
    r, ctx, ts, ys, ph, ps = orbit
    p = ctx.p
    i = int(np.argmax(ph == 1)) - 1
    y = ys[i].copy()
    assert abs(E.foot_state(2, *E.lift(y, p), p)[1]) < 1e-8  # located on the ground
    vy_before = E.foot_state(2, *E.lift(y, p), p)[3]
    assert vy_before < 0.0  # moving down
    T0 = E.energy_terms(y, p)[0]
    imp = E.impact(y, p)
    q, qd = E.lift(y, p)
    for foot in (1, 2):
        v = E.foot_state(foot, q, qd, p)[2:]
        assert np.max(np.abs(v)) < 1e-12
    T1 = E.energy_terms(y, p)[0]
    assert T1 <= T0
    assert T0 - T1 > 1e-6  # a real impact (the swing foot hits at ~0.1 m/s)
    assert imp[3] > 0.0  # the ground pushes the landing foot up
    # the state right after the event in the record is this post-impact state
    assert np.allclose(ys[i + 1][5:], y[5:], atol=1e-12)


# --------------------------------------------------------------- liftoff
def test_liftoff_where_normal_force_crosses_zero(orbit):
    """At the stance switch the trailing foot's normal force is 0 (|lam| < 1e-6 N), positive before."""
    r, ctx, ts, ys, ph, ps = orbit
    p = ctx.p
    # liftoff: double support to single support with the released foot below h_c
    sw = [k for k in range(len(ph) - 1) if ph[k] == 1 and ph[k + 1] == 2]
    assert len(sw) == 1
    k = sw[0]
    lam_at = E.solve(1, ts[k], ys[k], ps[k], p)[1][1]
    lam_before = E.solve(1, ts[k - 2], ys[k - 2], ps[k - 2], p)[1][1]
    assert abs(lam_at) < 1e-6
    assert lam_before > 0.0
    # after the mirror the new swing foot (old stance foot) sits at the origin's height
    y_new = ys[k + 1]
    assert abs(E.foot_state(2, *E.lift(y_new, p), p)[1]) < 1e-8


def test_mirror_is_an_involution():
    y = Y_SS.copy()
    E.mirror(y)
    assert not np.allclose(y, Y_SS)
    E.mirror(y)
    assert np.allclose(y, Y_SS, atol=1e-15)


def test_orbit_is_a_stable_walking_cycle(orbit):
    r = orbit[0]
    assert r.residual < 1e-10
    assert r.stable and 0.5 < r.max_multiplier < 1.0
    assert 0.0 < r.durations["double_support"] < r.durations["single_support"]


# --------------------------------------------------------------- reduction
def _locked_orbit(f, kp, fh):
    P = BENCHMARK.replace(gyration_radius=0.3, leg_mass_fraction=f)
    ctl = {"active": False, "kp_hip": kp, "kp_swing": kp, "zeta": 1.0}
    ctx = MapContext.build(P, E.locked_model(), OMEGA, control=ctl)
    r = periodic_orbit(P, E.locked_model(), OMEGA, control=ctl,
                       guess=E.from_fixed_hip(fh.state, P, OMEGA, ctx.p))
    assert r.exists, r.reason
    return r, ctx


def test_reduction_towards_fixed_hip():
    """Small leg masses, hips held by a very stiff, critically damped PD at 0.

    Leg lengths and event times converge to the fixed-hip cycle (the error
    falls about in proportion to the leg mass). The tilt rate does *not*: the
    fixed-hip double support freezes the tilt only because its hips are
    perfectly rigid -- near theta = 0 the two-foot constraint fixes the tilt
    only to second order (foot distance 2 rho / cos theta), so hip
    deflections of ~1e-5 rad let the tilt move by ~3e-3 rad in double
    support, and the section tilt rate differs by ~0.04 rad/s in the limit.
    """
    fh = periodic_orbit(BENCHMARK.replace(gyration_radius=0.3), "fixed_hip", OMEGA)
    assert fh.exists
    errs = []
    for f, kp in ((0.02, 2e4), (0.005, 4e5)):
        r, ctx = _locked_orbit(f, kp, fh)
        x = r.state
        errs.append((abs(x[0] - fh.state[0]), abs(x[3] - fh.state[4]),
                     abs(r.durations["touchdown"] - fh.durations["touchdown"]),
                     abs(r.durations["liftoff"] - fh.durations["liftoff"])))
    coarse, fine = np.array(errs[0]), np.array(errs[1])
    assert np.all(fine[:3] < 0.5 * coarse[:3])
    assert fine[0] < 5e-4 and fine[1] < 1e-2       # m
    assert fine[2] < 2e-3 and fine[3] < 5e-4       # s
    # why the tilt cannot converge: in double support it moves far more than the hips
    out = ctx.flow(r.state, record=True)
    n = out[12]
    ys, ph = out[9][:n], out[10][:n]
    ds = ys[ph == 1]
    assert np.ptp(ds[:, 1]) > 10 * np.max(np.abs(ds[:, [2, 4]]))


def test_mass_scaling_with_scaled_gains():
    """m and k halved (same omega_n) with the PD gains halved too: the same cycle.

    The equations depend on m and k only through k/m when every force scales
    with m (b = 2 zeta sqrt(k m), I = m_T r_g^2, leg masses f m) -- but the
    paper's PD gains are absolute (N m/rad), so the conventions' k/m invariant holds
    for the extended model only with gains proportional to m.
    """
    half = BENCHMARK.replace(mass=40.0, stiffness=5000.0)
    full = periodic_orbit(BENCHMARK, "extended", OMEGA, multipliers=False)
    g = E.default_gains(BENCHMARK, None)
    ctl = {"active": False, "kp_swing": 0.5 * g["kp_swing"], "kd_swing": 0.5 * g["kd_swing"]}
    r = periodic_orbit(half, "extended", OMEGA, guess=full.state, control=ctl,
                       multipliers=False)
    assert r.exists
    assert np.allclose(r.state, full.state, atol=1e-8)
    # with the absolute (unscaled) default gains the cycle differs
    r2 = periodic_orbit(half, "extended", OMEGA, guess=full.state, multipliers=False)
    assert r2.exists and np.max(np.abs(r2.state - full.state)) > 1e-4


def test_default_gains():
    """Passive: swing hip 400 N m/rad only; active: 150 / 300 / 500; K_D from zeta 0.1."""
    J = E.upright_inertias(BENCHMARK)
    g = E.default_gains(BENCHMARK, None)
    assert g["kp_swing"] == 400.0 and g["kp_ankle"] == 0.0 and g["kp_stance"] == 0.0
    assert g["kd_swing"] == pytest.approx(0.2 * math.sqrt(400.0 * J["swing"]))
    a = E.default_gains(BENCHMARK, True)
    assert (a["kp_ankle"], a["kp_stance"], a["kp_swing"]) == (150.0, 300.0, 500.0)
    assert a["kd_ankle"] == pytest.approx(0.2 * math.sqrt(150.0 * J["ankle"]))
    assert a["kd_stance"] == pytest.approx(0.2 * math.sqrt(300.0 * J["hip"]))
    with pytest.raises(ValueError):
        E.default_gains(BENCHMARK, {"kp": 150.0})
