"""Linear (Floquet) theory of the lateral motion of the simple models.

The stable cycles of the fixed-hip and fixed-ankle models sway by fractions
of a degree, so the lateral motion is nearly linear, driven by the vertical
bounce of the neutral-length clock. This module computes that linear
theory:

1. the *upright bouncing gait*, the period-one cycle of the models with the
   tilt held at zero (a vertical spring-mass hopper with the same clock,
   touchdown when the swing leg reaches the ground, double support on two
   vertical legs, liftoff when the trailing leg's force vanishes; one
   motion for both models, since M11 = m and h1 = m g at zero tilt);
2. the first-order dynamics of the full hybrid model about it, derived
   symbolically once (:mod:`frontal.analysis.derive_linear`): single- and
   double-support Jacobians, and at touchdown and liftoff the saltation
   matrices S = R_x + (f+ - R_x f-) g_x / (dg/dt) that carry how touchdown
   timing depends on the tilt (the swing foot's height changes by -/+ 2 rho
   per radian) and how the plastic impact turns tilt rate into leg rate;
3. the monodromy matrix of this linear time-periodic hybrid system over a
   half stride (section to section, mirror included), whose eigenvalues are
   the linear theory's Floquet multipliers, and from them a linear
   omega_s,min (:func:`linear_min_stride_frequency`).

Both parts are integrated together by a fixed-step classical Runge-Kutta
scheme (``steps`` per half stride) with events located by the Illinois
method on the step, so the monodromy is exact up to O(h^4).

The linear theory is a model of the nonlinear one, not a shortcut to it: the
reference is not the true cycle (the true cycle sways, the reference does
not), so the linear multipliers differ from the nonlinear ones by an amount
that vanishes with the sway amplitude (for example as the hip width goes to
zero, where the upright motion becomes an exact solution).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import pandas as pd
from ..dynamics._jit import njit

from . import _linear_eom as E
from ._fixed_step import fixed_point, make_steps
from ..dynamics import status as st
from ..dynamics.gait import neutral_length
from ..dynamics.layout import (P_B, P_D, P_DELTA, P_G, P_I, P_K, P_KD_ST, P_KP_ST, P_M, P_PROFILE,
                     P_RHO, P_S, P_T, P_VARIANT)
from .orbits import map_inputs, section_psi0
from ..dynamics.params import ModelParams

DEFAULT_STEPS = 400
"""Runge-Kutta steps per half stride (multipliers agree with 3000 steps to ~1e-8)."""

SS, DS = 0, 1
NZ = 3          # reference state: [l, l_dot, l_sw] (single support) or [l, l_dot, l_2] (double)
NX = 5          # linear state: [l, theta, l_dot, theta_dot, l_sw]
NY = NZ + NX * NX

_MIRROR = np.zeros((NX, NX))
_MIRROR[0, 4] = 1.0   # new stance = old leading leg
_MIRROR[1, 1] = -1.0  # x -> -x
_MIRROR[2, 2] = 1.0
_MIRROR[4, 0] = 1.0   # new swing = old trailing leg


# --------------------------------------------------------------------------
# compiled pieces
# --------------------------------------------------------------------------
@njit(cache=True)
def _neutral_accel(phase, p):
    """Second time derivative of the neutral length (m/s^2) at leg phase ``phase``."""
    phi = phase - math.floor(phase)
    s = p[P_S]
    if phi >= s:
        return 0.0
    u = phi / s
    if p[P_PROFILE] == 1:
        hdd = 2.0 * math.pi ** 2 * math.cos(2.0 * math.pi * u)
    else:
        x = 2.0 * u if u <= 0.5 else 2.0 - 2.0 * u
        hdd = 4.0 * 60.0 * x * (1.0 - x) * (1.0 - 2.0 * x)
    return -p[P_DELTA] * hdd / (s * p[P_T]) ** 2


@njit(cache=True)
def _kb(p):
    return p[P_K] / p[P_B] if p[P_B] > 0.0 else 0.0


@njit(cache=True)
def _eval(which, variant, l, ld, lsw, ln, lnd, ln2, lnd2, p, out):
    """Call the generated function ``which`` of model ``variant`` (0 fixed hip, 1 fixed ankle)."""
    m, g, rho, d, I, k, b = p[P_M], p[P_G], p[P_RHO], p[P_D], p[P_I], p[P_K], p[P_B]
    kb, kp, kd = _kb(p), p[P_KP_ST], p[P_KD_ST]
    a = (l, ld, lsw, ln, lnd, ln2, lnd2, m, g, rho, d, I, k, b, kb, kp, kd)
    if variant == 0:
        if which == 0:
            E.fixed_hip_A_ss(*a, out)
        elif which == 1:
            E.fixed_hip_f_ss(*a, out)
        elif which == 2:
            E.fixed_hip_A_ds(*a, out)
        elif which == 3:
            E.fixed_hip_f_ds(*a, out)
        elif which == 4:
            E.fixed_hip_g_td(*a, out)
        elif which == 5:
            E.fixed_hip_R_td(*a, out)
        elif which == 6:
            E.fixed_hip_g_lo(*a, out)
        elif which == 7:
            E.fixed_hip_acc_ss(*a, out)
        elif which == 8:
            E.fixed_hip_acc_ds(*a, out)
        else:
            E.fixed_hip_td_ref(*a, out)
    else:
        if which == 0:
            E.fixed_ankle_A_ss(*a, out)
        elif which == 1:
            E.fixed_ankle_f_ss(*a, out)
        elif which == 2:
            E.fixed_ankle_A_ds(*a, out)
        elif which == 3:
            E.fixed_ankle_f_ds(*a, out)
        elif which == 4:
            E.fixed_ankle_g_td(*a, out)
        elif which == 5:
            E.fixed_ankle_R_td(*a, out)
        elif which == 6:
            E.fixed_ankle_g_lo(*a, out)
        elif which == 7:
            E.fixed_ankle_acc_ss(*a, out)
        elif which == 8:
            E.fixed_ankle_acc_ds(*a, out)
        else:
            E.fixed_ankle_td_ref(*a, out)


W_A_SS, W_F_SS, W_A_DS, W_F_DS, W_G_TD, W_R_TD, W_G_LO, W_ACC_SS, W_ACC_DS, W_TD = range(10)


@njit(cache=True)
def _clocks(t, psi, p):
    ln, lnd = neutral_length(t / p[P_T] + psi, p)
    ln2, lnd2 = neutral_length(t / p[P_T] + psi + 0.5, p)
    return ln, lnd, ln2, lnd2


NO_TIMING = 1
"""Ablation flag: touchdown timing does not depend on the tilt (g_x[theta] = 0)."""
NO_IMPACT_TRANSFER = 2
"""Ablation flag: the impact kills the tilt rate without moving it into the leg rate."""
FROZEN_TILT_STIFFNESS = 4
"""Ablation flag: the tilt stiffness d(theta_ddot)/d(theta) in single support is held at
``a31`` (its single-support mean along the reference) instead of following the bounce."""
NO_BOUNCE_COUPLING = 8
"""Ablation flag: the leg's length and rate do not enter the tilt equation."""


@njit(cache=True)
def _deriv(phase, t, y, psi, p, with_phi, flags, a31, dy, buf):
    """Reference state and (optionally) the monodromy's rate of change (``buf``: scratch
    of NX * NX values)."""
    variant = int(p[P_VARIANT])
    ln, lnd, ln2, lnd2 = _clocks(t, psi, p)
    l, ld, l2 = y[0], y[1], y[2]
    dy[0] = ld
    if phase == SS:
        _eval(W_ACC_SS, variant, l, ld, l2, ln, lnd, ln2, lnd2, p, buf)
        dy[1] = buf[0]
        dy[2] = lnd2 + _kb(p) * (ln2 - l2)
    else:
        _eval(W_ACC_DS, variant, l, ld, l2, ln, lnd, ln2, lnd2, p, buf)
        dy[1] = buf[0]
        dy[2] = ld
    if not with_phi:
        for i in range(NZ, dy.size):
            dy[i] = 0.0
    else:
        _eval(W_A_SS if phase == SS else W_A_DS, variant, l, ld, l2, ln, lnd, ln2, lnd2, p, buf)
        if phase == SS:
            if flags & FROZEN_TILT_STIFFNESS:
                buf[3 * NX + 1] = a31
            if flags & NO_BOUNCE_COUPLING:
                buf[3 * NX + 0] = 0.0
                buf[3 * NX + 2] = 0.0
        for i in range(NX):
            for j in range(NX):
                acc = 0.0
                for q in range(NX):
                    acc += buf[i * NX + q] * y[NZ + q * NX + j]
                dy[NZ + i * NX + j] = acc


@njit(cache=True)
def _guards(phase, t, y, psi, p, flags, g):
    """SS: [touchdown (foot height), flight (stance force)]; DS: [liftoff, leading liftoff]."""
    variant = int(p[P_VARIANT])
    ln, lnd, ln2, lnd2 = _clocks(t, psi, p)
    F1 = p[P_K] * (ln - y[0]) + p[P_B] * (lnd - y[1])
    if phase == SS:
        buf = np.empty(1)
        _eval(W_TD, variant, y[0], y[1], y[2], ln, lnd, ln2, lnd2, p, buf)
        g[0] = buf[0]
        g[1] = F1
    else:
        g[0] = F1
        g[1] = p[P_K] * (ln2 - y[2]) + p[P_B] * (lnd2 - y[1])


_rk4, _locate, _advance = make_steps(_deriv, _guards, NX * NX)
"""One Runge-Kutta step, the event locator and a step cut at the first event of the
upright theory
(:func:`frontal.analysis._fixed_step.make_steps`)."""


@njit(cache=True)
def _full(phase, t, y, psi, p, which, out):
    """A 5-vector or 5 x 5 matrix of the linear theory at the reference state ``y``."""
    ln, lnd, ln2, lnd2 = _clocks(t, psi, p)
    _eval(which, int(p[P_VARIANT]), y[0], y[1], y[2], ln, lnd, ln2, lnd2, p, out)


@njit(cache=True)
def _saltation(Rx, fm, fp, gx, gdot):
    """S = R_x + (f+ - R_x f-) g_x^T / (dg/dt)."""
    n = fm.size
    Rf = Rx @ fm
    S = Rx.copy()
    for i in range(n):
        for j in range(n):
            S[i, j] += (fp[i] - Rf[i]) * gx[j] / gdot
    return S


@njit(cache=True)
def half_stride(z0, p, psi0, steps, with_phi, flags=0, a31=0.0):
    """Reference flow over half a stride from the section and its monodromy.

    Parameters
    ----------
    z0 : ndarray (3,)
        Reference section state [l, l_dot, l_sw] (m, m/s, m).
    p : ndarray
        Packed parameters (:func:`frontal.dynamics.layout.pack`).
    psi0 : float
        Stance-clock offset at the section.
    steps : int
        Runge-Kutta steps per half stride.
    with_phi : bool
        Also integrate the 5 x 5 monodromy of the linear theory.
    flags, a31 : int, float
        Ablations of the linear theory (``NO_TIMING`` | ``NO_IMPACT_TRANSFER`` |
        ``FROZEN_TILT_STIFFNESS`` | ``NO_BOUNCE_COUPLING``); 0 is the theory itself.

    Returns
    -------
    z1 : ndarray (3,), Phi : ndarray (5, 5), status : int, t_td, t_lo : float,
    a31_mean : float
        The last is the single-support mean of d(theta_ddot)/d(theta) (1/s^2).
    """
    half = 0.5 * p[P_T]
    h = half / steps
    y = np.zeros(NY)
    y[:NZ] = z0
    for i in range(NX):
        y[NZ + i * NX + i] = 1.0
    ynew = np.empty(NY)
    g0 = np.empty(2)
    fm = np.empty(NX)
    fp = np.empty(NX)
    gx = np.empty(NX)
    Rx = np.empty(NX * NX)
    buf25 = np.empty(NX * NX)
    a_int = 0.0
    t_int = 0.0
    phase = SS
    psi = psi0
    t = 0.0
    n_td = 0
    n_lo = 0
    t_td = np.nan
    t_lo = np.nan
    status = st.OK
    _guards(phase, t, y, psi, p, flags, g0)
    if g0[0] < 0.0:
        status = st.SWING_FOOT_BELOW_GROUND
    elif g0[1] < 0.0:
        status = st.FLIGHT
    while status == st.OK and t < half * (1.0 - 1e-14):
        hh = min(h, half - t)
        # the step, cut at the first guard to fire within it
        kfire, sfire = _advance(phase, t, y, hh, psi, p, with_phi, flags, a31, ynew)
        if phase == SS and with_phi:  # trapezoidal single-support mean of the tilt stiffness
            _full(SS, t, y, psi, p, W_A_SS, buf25)
            a0 = buf25[3 * NX + 1]
            _full(SS, t + sfire, ynew, psi, p, W_A_SS, buf25)
            a_int += 0.5 * (a0 + buf25[3 * NX + 1]) * sfire
            t_int += sfire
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
            # touchdown: the reference keeps l_dot (theta_dot = 0); the swing leg leads
            ln, lnd, ln2, lnd2 = _clocks(t, psi, p)
            if p[P_K] * (ln2 - y[2]) + p[P_B] * (lnd2 - y[1]) < 0.0:
                status = st.NEGATIVE_TOUCHDOWN_FORCE
                break
            if with_phi:
                _full(SS, t, y, psi, p, W_F_SS, fm)
                _full(DS, t, y, psi, p, W_F_DS, fp)
                _full(SS, t, y, psi, p, W_G_TD, gx)
                _full(SS, t, y, psi, p, W_R_TD, Rx)
                if flags & NO_TIMING:
                    gx[1] = 0.0
                if flags & NO_IMPACT_TRANSFER:
                    Rx[2 * NX + 3] = 0.0
                gdot = 0.0
                for j in range(NX):
                    gdot += gx[j] * fm[j]
                S = _saltation(Rx.reshape(NX, NX), fm, fp, gx, gdot)
                Phi = S @ y[NZ:].reshape(NX, NX)
                y[NZ:] = Phi.ravel()
            phase = DS
            n_td += 1
            t_td = t
        else:
            if kfire == 1:
                status = st.LEADING_LIFTOFF
                break
            # liftoff of the trailing leg, then the mirror (legs swap, psi += 1/2)
            if with_phi:
                _full(DS, t, y, psi, p, W_F_DS, fm)
                _full(DS, t, y, psi, p, W_G_LO, gx)
                ln, lnd, ln2, lnd2 = _clocks(t, psi, p)
                lndd = _neutral_accel(t / p[P_T] + psi, p)
                gdot = 0.0
                for j in range(NX):
                    gdot += gx[j] * fm[j]
                gdot += p[P_K] * lnd + p[P_B] * lndd      # the guard's explicit time dependence
                ymir = y.copy()
                ymir[0], ymir[2] = y[2], y[0]
                _full(SS, t, ymir, psi + 0.5, p, W_F_SS, fp)
                S = _saltation(_MIRROR, fm, fp, gx, gdot)
                Phi = S @ y[NZ:].reshape(NX, NX)
                y[NZ:] = Phi.ravel()
            y[0], y[2] = y[2], y[0]
            psi += 0.5
            phase = SS
            n_lo += 1
            t_lo = t
    if status == st.OK:
        if n_td == 0:
            status = st.NO_TOUCHDOWN
        elif n_lo == 0:
            status = st.NO_LIFTOFF
    a_mean = a_int / t_int if t_int > 0.0 else np.nan
    return y[:NZ].copy(), y[NZ:].reshape(NX, NX).copy(), status, t_td, t_lo, a_mean


# --------------------------------------------------------------------------
# Python interface
# --------------------------------------------------------------------------
SIMPLE_MODELS = ("fixed_hip", "fixed_ankle")
ABLATIONS = {"timing": NO_TIMING, "impact": NO_IMPACT_TRANSFER,
             "modulation": FROZEN_TILT_STIFFNESS, "coupling": NO_BOUNCE_COUPLING}


def _inputs(params, model, omega, control):
    m, omega, p = map_inputs(params, model, omega, control)
    if m.name not in SIMPLE_MODELS:
        raise ValueError(f"model must be one of {SIMPLE_MODELS} for the linear theory, "
                         f"got {m.name!r}")
    return m, omega, p


def _check_steps(steps):
    if int(steps) != steps or steps < 50:
        raise ValueError(f"steps must be an integer >= 50, got {steps!r}")
    return int(steps)


@dataclass
class LinearResult:
    """The linear theory at one stride frequency.

    Attributes
    ----------
    model : str
    omega : float
        Stride frequency omega_s (rad/s).
    reference : ndarray (3,)
        Section state [l, l_dot, l_sw] of the upright bouncing gait (m, m/s, m).
    monodromy : ndarray (5, 5)
        Linear half-stride map (section to section, mirror included) in the
        coordinates [l, theta, l_dot, theta_dot, l_sw].
    multipliers : ndarray
        Its eigenvalues, largest modulus first.
    status : int
        0 when the upright bouncing gait exists, else why not (:mod:`frontal.dynamics.status`).
    durations : dict
        Touchdown and liftoff times after the section and the double-support time (s).
    """

    model: str
    omega: float
    params: ModelParams
    reference: np.ndarray
    monodromy: np.ndarray | None
    multipliers: np.ndarray
    status: int
    durations: dict = field(default_factory=dict)
    residual: float = math.nan

    @property
    def exists(self) -> bool:
        return self.status == st.OK

    @property
    def reason(self) -> str:
        return st.reason(self.status)

    @property
    def max_multiplier(self) -> float:
        return float(np.max(np.abs(self.multipliers))) if len(self.multipliers) else math.nan

    @property
    def stable(self) -> bool:
        return self.exists and self.max_multiplier < 1.0

    @property
    def crossing(self) -> str:
        from .orbits import multiplier_kind

        return multiplier_kind(self.multipliers) if self.exists else "none"

    def to_dict(self) -> dict:
        return {"model": self.model, "omega": self.omega, "status": self.status,
                "reason": st.SHORT.get(self.status, str(self.status)),
                "max_multiplier": self.max_multiplier, "stable": self.stable,
                "dominant": self.crossing, **{f"t_{k}": v for k, v in self.durations.items()}}

    def __repr__(self):
        mu = ", ".join(f"{m:.4f}" for m in self.multipliers[:3])
        return (f"LinearResult({self.model}, omega={self.omega:.4f} rad/s, {self.reason}, "
                f"max|mu|={self.max_multiplier:.4f}, mu=[{mu}])")


def upright_gait(params: ModelParams, omega: float, model="fixed_hip", guess=None,
                 steps=DEFAULT_STEPS, tol=1e-11, control=None):
    """Section state of the upright bouncing gait (tilt held at zero).

    Newton shooting (:func:`frontal.analysis._fixed_step.fixed_point`: a
    finite-difference Jacobian of the cheap 3-state map, Broyden-updated while the
    steps converge fast), started from a few iterations of the map.

    Returns
    -------
    z : ndarray (3,)
        [l, l_dot, l_sw] at the section (m, m/s, m).
    status : int
    residual : float
    """
    steps = _check_steps(steps)
    _, omega, p = _inputs(params, model, omega, control)
    psi0 = section_psi0(params)

    def P(z):
        z1, _, s, _, _, _ = half_stride(np.asarray(z, float), p, psi0, steps, False)
        return z1, s

    if guess is None:
        z = np.array([params.equilibrium_length, 0.0,
                      neutral_length(params.swing_fraction / 2, p)[0]])
        for _ in range(8):
            z1, s = P(z)
            if s:
                break
            z = z1
    else:
        z = np.asarray(guess, dtype=float).copy()
    return fixed_point(P, z, tol)


def linear_multipliers(params: ModelParams, model="fixed_hip", omega: float = 20.0,
                       guess=None, steps=DEFAULT_STEPS, control=None, ablate=()) -> LinearResult:
    """Floquet multipliers of the linear lateral theory at stride frequency ``omega``.

    Parameters
    ----------
    params : ModelParams
    model : {"fixed_hip", "fixed_ankle"}
    omega : float
        Stride frequency omega_s (rad/s).
    guess : array_like (3,), optional
        Start for the upright gait's section state [l, l_dot, l_sw].
    steps : int
        Runge-Kutta steps per half stride (>= 50).
    control : dict, optional
        Stance PD gains as for :func:`frontal.periodic_orbit` (``{"kp": ...}``).
    ablate : iterable of str
        Terms to remove from the theory, to see what each does: ``"timing"``
        (touchdown timing independent of the tilt), ``"impact"`` (no transfer of
        tilt rate into leg rate at the impact), ``"modulation"`` (the tilt
        stiffness held at its single-support mean instead of following the
        bounce: no parametric excitation), ``"coupling"`` (leg length and rate
        do not enter the tilt equation).

    Returns
    -------
    LinearResult
    """
    steps = _check_steps(steps)
    unknown = set(ablate) - set(ABLATIONS)
    if unknown:
        raise ValueError(f"ablate must be a subset of {sorted(ABLATIONS)}, got {sorted(unknown)}")
    flags = 0
    for a in ablate:
        flags |= ABLATIONS[a]
    m, omega, p = _inputs(params, model, omega, control)
    z, status, res = upright_gait(params, omega, m.name, guess, steps, control=control)
    if status != st.OK:
        return LinearResult(m.name, omega, params, z, None, np.array([]), status, residual=res)
    psi0 = section_psi0(params)
    _, Phi, s, t_td, t_lo, a_mean = half_stride(z, p, psi0, steps, True, 0, 0.0)
    if s == st.OK and flags:
        _, Phi, s, t_td, t_lo, _ = half_stride(z, p, psi0, steps, True, flags, a_mean)
    if s != st.OK:
        return LinearResult(m.name, omega, params, z, None, np.array([]), s, residual=res)
    mu = np.linalg.eigvals(Phi)
    mu = mu[np.argsort(-np.abs(mu))]
    dur = {"touchdown": float(t_td), "liftoff": float(t_lo),
           "double_support": float(t_lo - t_td),
           "single_support": float(0.5 * p[P_T] - (t_lo - t_td)),
           "tilt_stiffness": float(a_mean)}
    return LinearResult(m.name, omega, params, z, Phi, mu, st.OK, dur, res)


@dataclass
class LinearMinFrequency:
    """The linear theory's stable bands and omega_s,min along a downward scan.

    Attributes
    ----------
    omega : float
        Lower edge of the lowest stable band (rad/s), ``nan`` if none.
    first_band_edge : float
        Lower edge of the first stable band met on the way down (rad/s).
    crossing : str
        What ends the lowest band below ``omega``: ``flip``, ``fold``,
        ``complex``, ``lost`` (the upright gait stops existing, see
        ``reason``) or ``none`` (stable to the bottom of the scan).
    bands : list of (low, high)
        Every stable band, highest first (``high`` = top of the scan if open).
    scan : pandas.DataFrame
        Every evaluation (omega, max_multiplier, stable, status, dominant).
    """

    model: str
    params: ModelParams
    omega: float
    first_band_edge: float
    crossing: str
    reason: str
    bands: list
    scan: pd.DataFrame = field(repr=False)
    edge_result: LinearResult | None = field(default=None, repr=False)

    @property
    def found(self) -> bool:
        return math.isfinite(self.omega)

    def to_dict(self) -> dict:
        return {"model": self.model, "omega_lin": self.omega,
                "omega_lin_first_band": self.first_band_edge, "crossing_lin": self.crossing,
                "reason_lin": self.reason, "n_bands_lin": len(self.bands),
                "first_band_top_lin": self.bands[0][1] if self.bands else math.nan}


def linear_min_stride_frequency(params: ModelParams, model="fixed_hip", omega_max=None,
                                omega_min=None, step=None, resolution=0.01,
                                steps=DEFAULT_STEPS, control=None, ablate=(),
                                terms=None) -> LinearMinFrequency:
    """omega_s,min of the linear theory: lower edge of its lowest stable band.

    The scan runs down from ``omega_max`` (default 2.5 (omega_n + omega_p),
    as :func:`frontal.min_stride_frequency`) to ``omega_min`` (default
    0.2 omega_max) in steps of ``step`` (default omega_max / 60), each upright
    gait warm-started from the previous one; every change of stability is
    bisected to ``resolution`` rad/s. ``ablate`` as for :func:`linear_multipliers`.
    ``terms``, when given, scans the theory about the swaying reference instead,
    with those of its terms (:func:`frontal.analysis.linear_sway.sway_multipliers`).
    """
    from ..dynamics import validation

    if terms is not None:
        from .linear_sway import sway_multipliers, term_flags

        term_flags(terms)
        if ablate:
            raise ValueError("ablate applies to the upright theory only: give ablate or terms")

    def theory(om, guess):
        if terms is None:
            return linear_multipliers(params, model, om, guess=guess, steps=steps,
                                      control=control, ablate=ablate)
        return sway_multipliers(params, model, om, terms, guess=guess, steps=steps,
                                control=control)

    # the same scan options, defaults and checks as the nonlinear search
    opts = validation.search_options(
        omega_max=validation.default_omega_max(params) if omega_max is None else omega_max,
        omega_min=omega_min, step=step, resolution=resolution)
    omega_max, omega_min, step, resolution = (opts[k] for k in ("omega_max", "omega_min",
                                                                "step", "resolution"))
    rows = []

    def solve(om, guess):
        r = theory(om, guess)
        if not r.exists and guess is not None:
            r = theory(om, None)
        rows.append(r.to_dict())
        return r

    pts = []
    om = omega_max
    prev = None
    while om >= omega_min - 1e-12:
        r = solve(om, prev.reference if prev is not None and prev.exists else None)
        pts.append(r)
        prev = r
        om -= step

    def refine(hi, lo):
        """Bisect between two scan points of different stability; returns (stable side, other)."""
        a, b = (hi, lo) if hi.stable else (lo, hi)
        while abs(a.omega - b.omega) > resolution:
            mid = solve(0.5 * (a.omega + b.omega), a.reference if a.exists else None)
            if mid.stable:
                a = mid
            else:
                b = mid
        return a, b

    bands, edges = [], []
    top = pts[0].omega if pts[0].stable else None
    for hi, lo in zip(pts[:-1], pts[1:]):
        if hi.stable == lo.stable:
            continue
        s, o = refine(hi, lo)
        if hi.stable:  # band ends below
            bands.append((s.omega, top))
            edges.append((s, o))
        else:
            top = s.omega
    if pts[-1].stable:
        bands.append((pts[-1].omega, top))
        edges.append((pts[-1], None))
    scan = pd.DataFrame(rows).sort_values("omega", ascending=False, ignore_index=True)
    if not bands:
        return LinearMinFrequency(_model_name(model), params, math.nan, math.nan, "none",
                                  "no stable band", [], scan)
    s, o = edges[-1]
    if o is None:
        crossing, reason = "none", "stable down to omega_min"
    elif o.exists:
        crossing, reason = o.crossing, "ok"
    else:
        crossing, reason = "lost", st.SHORT.get(o.status, str(o.status))
    return LinearMinFrequency(_model_name(model), params, bands[-1][0], bands[0][0], crossing,
                              reason, bands, scan, s)


def _model_name(model) -> str:
    from ..dynamics.models import get_model

    return get_model(model).name


def sway_amplitude(orbit) -> float:
    """Tilt (rad) of the frozen double-support posture of a nonlinear cycle.

    In the symmetric cycle single support runs from -theta_ds to +theta_ds, so
    this is the sway amplitude the linear theory neglects.
    """
    from .orbits import MapContext

    ctx = MapContext.build(orbit.params, orbit.model, orbit.omega, orbit.control)
    dur, _ = ctx.describe(orbit.state)
    if not dur:
        return math.nan
    y = ctx.flow(orbit.state, t1=dur["touchdown"] * (1 - 1e-12))[0]
    return abs(float(y[1]))


def vertical_multipliers(params: ModelParams, omega: float, guess=None, steps=DEFAULT_STEPS):
    """Multipliers of the upright bouncing gait alone (3 x 3 map of [l, l_dot, l_sw]).

    The tilt is held at zero, so these are the bounce's own multipliers, the
    same for both simple models. Returns ``(mu, z)``, ``mu`` empty when the
    upright gait does not exist.
    """
    steps = _check_steps(steps)
    _, omega, p = _inputs(params, "fixed_hip", omega, None)
    z, s, _ = upright_gait(params, omega, "fixed_hip", guess, steps)
    if s != st.OK:
        return np.array([]), z
    psi0 = section_psi0(params)
    J = np.empty((NZ, NZ))
    for j in range(NZ):
        e = np.zeros(NZ)
        e[j] = 1e-6
        a, sa = half_stride(z + e, p, psi0, steps, False)[:3:2]
        b, sb = half_stride(z - e, p, psi0, steps, False)[:3:2]
        if sa or sb:
            return np.array([]), z
        J[:, j] = (a - b) / 2e-6
    mu = np.linalg.eigvals(J)
    return mu[np.argsort(-np.abs(mu))], z


def _pair_is_real(mu) -> bool:
    return len(mu) >= 2 and abs(mu[0].imag) < 1e-9 and abs(mu[1].imag) < 1e-9


def bounce_resonance(params: ModelParams, omega_max=None, omega_min=None, step=0.25,
                     resolution=0.01, steps=DEFAULT_STEPS) -> float:
    """Stride frequency (rad/s) at which the bounce's complex multiplier pair meets the
    negative real axis, scanning down from ``omega_max`` (default 2 (omega_n + omega_p)).

    There the bounce turns through half a cycle per step and a half-stride
    perturbation of it comes back with its sign reversed: the upper boundary of
    the principal parametric-resonance tongue of the bounce, whose stiffness
    alternates between k (single support) and 2k (double support) once per
    step. ``nan`` if not met above ``omega_min`` (default 0.5 omega_n).
    """
    hi = 2.0 * (params.natural_frequency + params.pendulum_frequency) if omega_max is None \
        else float(omega_max)
    lo = 0.5 * params.natural_frequency if omega_min is None else float(omega_min)
    om, z = hi, None
    prev = None
    while om >= lo:
        mu, z1 = vertical_multipliers(params, om, z, steps)
        if len(mu) == 0:
            return math.nan
        z = z1
        if _pair_is_real(mu) and mu[0].real < 0:
            if prev is None:
                return math.nan  # already real at the top of the scan
            a, b = om, prev  # real at a, complex at b
            za = z
            while b - a > resolution:
                mid = 0.5 * (a + b)
                mu_m, zm = vertical_multipliers(params, mid, za, steps)
                if len(mu_m) and _pair_is_real(mu_m) and mu_m[0].real < 0:
                    a, za = mid, zm
                else:
                    b = mid
            return 0.5 * (a + b)
        prev = om
        om -= step
    return math.nan


_BOUNCE = [0, 2, 4]
"""Rows and columns of the bounce, [l, l_dot, l_sw], in the linear state."""


def upright_bounce(params: ModelParams, omega: float, guess=None, steps=DEFAULT_STEPS,
                   tol=1e-11):
    """The upright gait and its bounce multipliers from the exact 3 x 3 bounce Jacobian.

    The bounce does not depend on the hip offset rho (with the tilt at zero
    the swing foot's height is l - l_sw and the leg force acts along the
    vertical), while at rho = 0 the tilt decouples from it (the model is its
    own mirror image, so a bounce perturbation excites no tilt). So the
    linear theory's monodromy at rho = 0 is block-triangular and its bounce
    block is the Jacobian of the upright gait's map, from the variational
    equations rather than finite differences: the same multipliers as
    :func:`vertical_multipliers`, without its differencing noise and at a
    fraction of its cost. Newton's method on the 3-state map uses that same
    Jacobian (quadratic convergence, two or three flows from a warm start).

    Returns ``(mu, z, status)``: the bounce multipliers (largest modulus
    first; empty unless ``status`` is 0), the section state [l, l_dot, l_sw]
    (m, m/s, m) and the status (:mod:`frontal.dynamics.status`).
    """
    steps = _check_steps(steps)
    _, omega, p = _inputs(params, "fixed_hip", omega, None)
    p = p.copy()
    p[P_RHO] = 0.0
    psi0 = section_psi0(params)
    if guess is None:
        z, s, _ = upright_gait(params, omega, "fixed_hip", None, steps, tol)
        if s != st.OK:
            return np.array([]), z, s
    else:
        z = np.asarray(guess, dtype=float).copy()
    idx = np.ix_(_BOUNCE, _BOUNCE)
    for _ in range(30):
        z1, Phi, s, _, _, _ = half_stride(z, p, psi0, steps, True)
        if s != st.OK:
            if guess is not None:  # a warm start that failed: start afresh
                return upright_bounce(params, omega, None, steps, tol)
            return np.array([]), z, s
        J = Phi[idx]
        r = z1 - z
        if float(np.max(np.abs(r))) < tol:
            mu = np.linalg.eigvals(J)
            return mu[np.argsort(-np.abs(mu))], z, st.OK
        try:
            z = z - np.linalg.solve(J - np.eye(NZ), r)
        except np.linalg.LinAlgError:
            break
    if guess is not None:
        return upright_bounce(params, omega, None, steps, tol)
    return np.array([]), z, st.NO_CONVERGENCE
