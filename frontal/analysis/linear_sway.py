"""The linear lateral theory about a swaying reference.

:mod:`frontal.analysis.linear` linearises the simple models about the
upright bouncing gait, whose tilt is zero. The true cycle sways: the leg
force acts on the tilt through the torso's offset rho, so at touchdown the
body is tilted by theta_td (a few milliradians for the fixed hip near its
edge). The terms this leaves out are first order in the sway, with
coefficients of order rho, and the fixed hip's lateral multiplier stays so
close to -1 that they decide its stability.

This module keeps the theory linear but moves the reference. The *swaying
reference* is the symmetric period-one cycle of the model's equations with
the tilt kept to first order: the bounce exactly as in the upright gait, the
tilt driven by the leg force and the gravity torque,

    theta_ddot = f_theta(l, l_dot) + A_theta_theta theta + A_theta_thetadot theta_dot,

with f and A the upright gait's vector field and Jacobian
(:mod:`frontal.analysis.derive_linear`, at zero tilt). The theory's monodromy is
then the first-order dynamics of the full model about that reference (the
exact Jacobians of :mod:`frontal.dynamics.models.rigid`, the touchdown guard's
gradient and the impact's Jacobian at the reference's tilt from
:func:`frontal.analysis.derive_linear.tilted_touchdown_terms`, and saltation
matrices at both events), as in the upright theory.

What the swaying reference adds comes in five terms, each of which can be
switched off (``terms``):

``bounce``
    the sway acts back on the reference's leg motion: the tilt terms of the
    leg's equation in single and double support, and at the impact the tilt
    rate moved into the leg rate;
``timing``
    the tilt moves the swing foot's height by dG/dtheta theta (-2 rho theta
    for the fixed hip, +2 rho theta for the fixed ankle), so the reference
    touches down early or late;
``preload``
    at touchdown the leading leg's length differs from the trailing one's by
    dG/dtheta theta_td (2 rho tan theta_td, to first order), so double support
    starts with one leg preloaded against the other;
``touchdown_tilt``
    the touchdown guard's gradient, the impact, double support and liftoff
    are linearised at the reference's tilt theta_td (and tilt rate) instead of
    at zero;
``stance_sway``
    the single-support Jacobian is taken at the reference's tilt and tilt rate
    instead of at zero.

With no term the reference's leg motion is the upright gait's and every
linearisation is taken at zero tilt: the theory is then the upright one
(:func:`frontal.analysis.linear.linear_multipliers`), to rounding. With every
term it is the linearisation of the full model about a cycle that differs
from the true one only at second order in the sway, so its multipliers
approach the nonlinear ones faster as the sway vanishes.
"""
from __future__ import annotations

import numpy as np

from ..dynamics import status as st
from ..dynamics._jit import njit
from ..dynamics.layout import P_B, P_D, P_G, P_I, P_K, P_M, P_RHO, P_T, P_VARIANT
from ..dynamics.models.rigid import jac as _jac
from ..dynamics.models.rigid import rhs as _rhs
from . import _linear_eom as E
from ._fixed_step import fixed_point, make_steps
from .linear import (DS, NX, SS, W_A_DS, W_A_SS, W_ACC_SS, W_F_DS, W_F_SS, W_G_TD, W_R_TD, W_TD, _MIRROR,
                     DEFAULT_STEPS, LinearResult, _check_steps, _clocks, _eval, _inputs,
                     _neutral_accel, _saltation, upright_gait)
from .orbits import section_psi0

BOUNCE, TIMING, PRELOAD, TOUCHDOWN_TILT, STANCE_SWAY = 1, 2, 4, 8, 16
TERMS = {"bounce": BOUNCE, "timing": TIMING, "preload": PRELOAD,
         "touchdown_tilt": TOUCHDOWN_TILT, "stance_sway": STANCE_SWAY}
"""The terms the swaying reference adds to the upright theory (module docstring)."""
ALL_TERMS = tuple(TERMS)

NR = 5                  # reference state: [l, theta, l_dot, theta_dot, l_sw] (l_2 in double support)
NY = NR + NX * NX


# --------------------------------------------------------------------------
# compiled pieces
# --------------------------------------------------------------------------
@njit(cache=True)
def _tilted(which, variant, x, p, out):
    """Touchdown guard gradient (which 0) or impact Jacobian (which 1) at the state ``x``."""
    a = (x[0], x[1], x[2], x[3], x[4], p[P_M], p[P_G], p[P_RHO], p[P_D], p[P_I])
    if variant == 0:
        if which == 0:
            E.fixed_hip_g_td_tilted(*a, out)
        else:
            E.fixed_hip_R_td_tilted(*a, out)
    else:
        if which == 0:
            E.fixed_ankle_g_td_tilted(*a, out)
        else:
            E.fixed_ankle_R_td_tilted(*a, out)


@njit(cache=True)
def _deriv(phase, t, y, psi, p, with_phi, flags, a31, dy, work):
    """The swaying reference (tilt to first order) and the monodromy's rate of change
    (``a31`` is not used: the signature of :mod:`frontal.analysis._fixed_step`; ``work``:
    scratch of 2 NX * NX + NX values)."""
    buf = work[:NX * NX]
    A = work[NX * NX:2 * NX * NX].reshape((NX, NX))
    ye = work[2 * NX * NX:2 * NX * NX + NX]
    variant = int(p[P_VARIANT])
    ln, lnd, ln2, lnd2 = _clocks(t, psi, p)
    l, th, ld, thd, l2 = y[0], y[1], y[2], y[3], y[4]
    bounce = 1.0 if flags & BOUNCE else 0.0
    if phase == SS:
        # the leg's acceleration with the tilt held (the upright gait) and, with the
        # bounce term, what the free tilt adds to first order: the reaction of the
        # tilt's own acceleration through M12 and the tilt columns of the Jacobian
        _eval(W_ACC_SS, variant, l, ld, l2, ln, lnd, ln2, lnd2, p, buf)
        held = buf[0]
        _eval(W_F_SS, variant, l, ld, l2, ln, lnd, ln2, lnd2, p, buf)
        f2, f3, f4 = buf[2], buf[3], buf[4]
        _eval(W_A_SS, variant, l, ld, l2, ln, lnd, ln2, lnd2, p, buf)
        dy[0] = ld
        dy[1] = thd
        dy[2] = held + bounce * (f2 - held + buf[2 * NX + 1] * th + buf[2 * NX + 3] * thd)
        dy[3] = f3 + buf[3 * NX + 1] * th + buf[3 * NX + 3] * thd
        dy[4] = f4
        sway = 1.0 if flags & STANCE_SWAY else 0.0
    else:
        _eval(W_F_DS, variant, l, ld, l2, ln, lnd, ln2, lnd2, p, buf)
        f2 = buf[2]
        _eval(W_A_DS, variant, l, ld, l2, ln, lnd, ln2, lnd2, p, buf)
        dy[0] = ld
        dy[1] = 0.0
        dy[2] = f2 + bounce * buf[2 * NX + 1] * th
        dy[3] = 0.0
        dy[4] = ld
        sway = 1.0 if flags & TOUCHDOWN_TILT else 0.0
    if not with_phi:
        for i in range(NR, dy.size):
            dy[i] = 0.0
        return
    ye[0], ye[1], ye[2], ye[3], ye[4] = l, sway * th, ld, sway * thd, l2
    _jac(phase, t, ye, psi, p, A)
    for i in range(NX):
        for j in range(NX):
            acc = 0.0
            for q in range(NX):
                acc += A[i, q] * y[NR + q * NX + j]
            dy[NR + i * NX + j] = acc


@njit(cache=True)
def _guard_slope(variant, y, t, psi, p):
    """dG/dtheta of the swing foot's height at zero tilt (-2 rho fixed hip, +2 rho fixed ankle)."""
    buf = np.empty(NX)
    ln, lnd, ln2, lnd2 = _clocks(t, psi, p)
    _eval(W_G_TD, variant, y[0], y[2], y[4], ln, lnd, ln2, lnd2, p, buf)
    return buf[1]


@njit(cache=True)
def _guards(phase, t, y, psi, p, flags, g):
    """SS: [touchdown (foot height, tilt to first order), flight]; DS: [liftoff, leading liftoff]."""
    variant = int(p[P_VARIANT])
    ln, lnd, ln2, lnd2 = _clocks(t, psi, p)
    F1 = p[P_K] * (ln - y[0]) + p[P_B] * (lnd - y[2])
    if phase == SS:
        buf = np.empty(1)
        _eval(W_TD, variant, y[0], y[2], y[4], ln, lnd, ln2, lnd2, p, buf)
        g[0] = buf[0]
        if flags & TIMING:
            g[0] += _guard_slope(variant, y, t, psi, p) * y[1]
        g[1] = F1
    else:
        g[0] = F1
        g[1] = p[P_K] * (ln2 - y[4]) + p[P_B] * (lnd2 - y[2])


_rk4, _locate, _advance = make_steps(_deriv, _guards, 2 * NX * NX + NX)
"""One Runge-Kutta step, the event locator and a step cut at the first event of the
swaying theory
(:func:`frontal.analysis._fixed_step.make_steps`)."""


@njit(cache=True)
def half_stride_sway(z0, p, psi0, steps, with_phi, flags):
    """The swaying reference over half a stride from the section, and its monodromy.

    Parameters
    ----------
    z0 : ndarray (5,)
        Reference section state [l, theta, l_dot, theta_dot, l_sw] (m, rad, m/s, rad/s, m).
    p : ndarray
        Packed parameters (:func:`frontal.dynamics.layout.pack`).
    psi0 : float
        Stance-clock offset at the section.
    steps : int
        Runge-Kutta steps per half stride.
    with_phi : bool
        Also integrate the 5 x 5 monodromy of the linear theory.
    flags : int
        The terms switched on (``BOUNCE | TIMING | ...``; 0: the upright theory).

    Returns
    -------
    z1 : ndarray (5,), Phi : ndarray (5, 5), status : int, t_td, t_lo, theta_td : float
    """
    variant = int(p[P_VARIANT])
    half = 0.5 * p[P_T]
    h = half / steps
    y = np.zeros(NY)
    y[:NR] = z0
    for i in range(NX):
        y[NR + i * NX + i] = 1.0
    ynew = np.empty(NY)
    g0 = np.empty(2)
    gx = np.empty(NX)
    Rx = np.empty(NX * NX)
    buf = np.empty(NX * NX)
    ye = np.empty(NX)
    tt = 1.0 if flags & TOUCHDOWN_TILT else 0.0
    phase = SS
    psi = psi0
    t = 0.0
    n_td = 0
    n_lo = 0
    t_td = np.nan
    t_lo = np.nan
    th_td = np.nan
    status = st.OK
    _guards(phase, t, y, psi, p, flags, g0)
    if g0[0] < 0.0:
        status = st.SWING_FOOT_BELOW_GROUND
    elif g0[1] < 0.0:
        status = st.FLIGHT
    while status == st.OK and t < half * (1.0 - 1e-14):
        hh = min(h, half - t)
        kfire, sfire = _advance(phase, t, y, hh, psi, p, with_phi, flags, 0.0, ynew)
        if kfire < 0:
            t += hh
            y[:] = ynew
            continue
        t += sfire
        y[:] = ynew
        if phase == SS:
            if kfire == 1:
                status = st.FLIGHT
                break
            if n_lo > 0:
                status = st.EARLY_TOUCHDOWN
                break
            # touchdown of the swaying reference: plastic impact to first order in the tilt
            ln, lnd, ln2, lnd2 = _clocks(t, psi, p)
            _eval(W_R_TD, variant, y[0], y[2], y[4], ln, lnd, ln2, lnd2, p, buf)
            r0 = buf[2 * NX + 3]
            pre = y[:NR].copy()
            th_td = y[1]
            if flags & BOUNCE:
                y[2] += r0 * y[3]
            y[3] = 0.0
            y[4] = y[0]
            if flags & PRELOAD:
                y[4] += _guard_slope(variant, pre, t, psi, p) * th_td
            if p[P_K] * (ln2 - y[4]) + p[P_B] * (lnd2 - y[2]) < 0.0:
                status = st.NEGATIVE_TOUCHDOWN_FORCE
                break
            if with_phi:
                ye[0], ye[1], ye[2], ye[3], ye[4] = pre[0], tt * pre[1], pre[2], tt * pre[3], pre[4]
                fm = np.empty(NX)
                _rhs(SS, t, ye, psi, p, fm)
                _tilted(0, variant, ye, p, gx)
                _tilted(1, variant, ye, p, Rx)
                yp = np.empty(NX)
                yp[0], yp[1], yp[2], yp[3], yp[4] = y[0], tt * y[1], y[2], 0.0, y[4]
                fp = np.empty(NX)
                _rhs(DS, t, yp, psi, p, fp)
                gdot = 0.0
                for j in range(NX):
                    gdot += gx[j] * fm[j]
                S = _saltation(Rx.reshape(NX, NX), fm, fp, gx, gdot)
                Phi = S @ y[NR:].reshape(NX, NX)
                y[NR:] = Phi.ravel()
            phase = DS
            n_td += 1
            t_td = t
        else:
            if kfire == 1:
                status = st.LEADING_LIFTOFF
                break
            # liftoff of the trailing leg, then the mirror (legs swap, x -> -x, psi += 1/2)
            if with_phi:
                ye[0], ye[1], ye[2], ye[3], ye[4] = y[0], tt * y[1], y[2], 0.0, y[4]
                fm = np.empty(NX)
                _rhs(DS, t, ye, psi, p, fm)
                ln, lnd, ln2, lnd2 = _clocks(t, psi, p)
                lndd = _neutral_accel(t / p[P_T] + psi, p)
                for j in range(NX):
                    gx[j] = 0.0
                gx[0] = -p[P_K]
                gx[2] = -p[P_B]
                gdot = gx[0] * fm[0] + gx[2] * fm[2] + p[P_K] * lnd + p[P_B] * lndd
                ymir = np.empty(NX)
                ymir[0], ymir[1], ymir[2], ymir[3], ymir[4] = y[4], -tt * y[1], y[2], 0.0, y[0]
                fp = np.empty(NX)
                _rhs(SS, t, ymir, psi + 0.5, p, fp)
                S = _saltation(_MIRROR, fm, fp, gx, gdot)
                Phi = S @ y[NR:].reshape(NX, NX)
                y[NR:] = Phi.ravel()
            l_trail = y[0]
            y[0] = y[4]
            y[1] = -y[1]
            y[3] = 0.0
            y[4] = l_trail
            psi += 0.5
            phase = SS
            n_lo += 1
            t_lo = t
    if status == st.OK:
        if n_td == 0:
            status = st.NO_TOUCHDOWN
        elif n_lo == 0:
            status = st.NO_LIFTOFF
    return y[:NR].copy(), y[NR:].reshape(NX, NX).copy(), status, t_td, t_lo, th_td


# --------------------------------------------------------------------------
# Python interface
# --------------------------------------------------------------------------
def term_flags(terms) -> int:
    """The flags of an iterable of term names (a ValueError names the unknown ones)."""
    if isinstance(terms, str):
        terms = (terms,)
    terms = tuple(terms)
    unknown = set(terms) - set(TERMS)
    if unknown:
        raise ValueError(f"terms must be a subset of {sorted(TERMS)}, got {sorted(unknown)}")
    flags = 0
    for name in terms:
        flags |= TERMS[name]
    return flags


def swaying_gait(params, omega, model="fixed_hip", terms=ALL_TERMS, guess=None,
                 steps=DEFAULT_STEPS, tol=1e-11, control=None):
    """Section state of the swaying reference (tilt to first order), by Newton shooting.

    Started from the upright gait (:func:`frontal.analysis.linear.upright_gait`)
    with zero tilt unless ``guess`` (5 values) is given.

    Returns
    -------
    z : ndarray (5,)
        [l, theta, l_dot, theta_dot, l_sw] at the section (m, rad, m/s, rad/s, m).
    status : int
    residual : float
    """
    steps = _check_steps(steps)
    flags = term_flags(terms)
    m, omega, p = _inputs(params, model, omega, control)
    psi0 = section_psi0(params)
    if guess is None:
        z3, s, res = upright_gait(params, omega, m.name, None, steps, control=control)
        if s != st.OK:
            return np.array([z3[0], 0.0, z3[1], 0.0, z3[2]]), s, res
        z = np.array([z3[0], 0.0, z3[1], 0.0, z3[2]])
    else:
        z = np.asarray(guess, dtype=float).copy()
        if z.shape != (NR,):
            raise ValueError(f"guess must have {NR} values [l, theta, l_dot, theta_dot, l_sw], "
                             f"got shape {z.shape}")

    def P(x):
        z1, _, s, _, _, _ = half_stride_sway(np.asarray(x, float), p, psi0, steps, False, flags)
        return z1, s

    return fixed_point(P, z, tol)


def sway_multipliers(params, model="fixed_hip", omega: float = 20.0, terms=ALL_TERMS,
                     guess=None, steps=DEFAULT_STEPS, control=None) -> LinearResult:
    """Floquet multipliers of the linear theory about the swaying reference.

    Parameters
    ----------
    params : ModelParams
    model : {"fixed_hip", "fixed_ankle"}
    omega : float
        Stride frequency omega_s (rad/s).
    terms : iterable of str
        Which of the sway's terms to keep (``ALL_TERMS`` by default; ``()`` gives
        the upright theory): ``"bounce"``, ``"timing"``, ``"preload"``,
        ``"touchdown_tilt"``, ``"stance_sway"`` (module docstring).
    guess : array_like (5,), optional
        Start for the reference's section state [l, theta, l_dot, theta_dot, l_sw].
    steps : int
        Runge-Kutta steps per half stride (>= 50).
    control : dict, optional
        Stance PD gains as for :func:`frontal.periodic_orbit`.

    Returns
    -------
    LinearResult
        ``reference`` is the 5-state section state of the swaying reference and
        ``durations`` also has its touchdown tilt ``theta_td`` (rad).
    """
    steps = _check_steps(steps)
    flags = term_flags(terms)
    m, omega, p = _inputs(params, model, omega, control)
    z, status, res = swaying_gait(params, omega, m.name, terms, guess, steps, control=control)
    if status != st.OK:
        return LinearResult(m.name, omega, params, z, None, np.array([]), status, residual=res)
    psi0 = section_psi0(params)
    _, Phi, s, t_td, t_lo, th_td = half_stride_sway(z, p, psi0, steps, True, flags)
    if s != st.OK:
        return LinearResult(m.name, omega, params, z, None, np.array([]), s, residual=res)
    mu = np.linalg.eigvals(Phi)
    mu = mu[np.argsort(-np.abs(mu))]
    dur = {"touchdown": float(t_td), "liftoff": float(t_lo),
           "double_support": float(t_lo - t_td),
           "single_support": float(0.5 * p[P_T] - (t_lo - t_td)),
           "theta_td": float(th_td)}
    return LinearResult(m.name, omega, params, z, Phi, mu, st.OK, dur, res)
