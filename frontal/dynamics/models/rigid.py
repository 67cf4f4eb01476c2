"""The single-rigid-body family: fixed-hip and fixed-ankle models (paper Fig. 1a,b).

Legs are massless, so the body (torso point mass m with roll inertia I) is
the only inertia and the state is the same in both models:

single support (phase 0)
    y = [l, theta, l_dot, theta_dot, l_sw]: stance length, tilt (stance-leg
    tilt for the fixed hip, pelvis tilt for the fixed ankle), their rates
    and the swing leg's length, which obeys F = 0,
    l_sw_dot = l_n_dot + (k/b)(l_n - l_sw) (book/conventions.md, "Contact").
double support (phase 1)
    y = [l, theta, l_dot, 0, l_2]: theta is frozen by the two contacts and
    the body moves along the one direction left (along the legs for the
    fixed hip, vertically for the fixed ankle); l_2 is the leading leg.
single support, released foot not yet clear (phase 2)
    the same state and the same vector field as phase 0, from liftoff until
    the released (new swing) foot first rises above the clearance h_c
    (``p[P_HC]``): scuffing is ignored, the touchdown guard is not armed
    (book/conventions.md, "Contact"). The clearance event's reset is the
    identity and the vector field is the same on both sides, so its saltation
    matrix is the identity.

Equations of motion come from :mod:`frontal.dynamics.derive` (generated into
:mod:`frontal.dynamics.models._eom`), and so do the derivatives of M and h
behind :func:`jac`, the exact df/dy of :func:`rhs` used by the variational
equations. The stance clock is phi = t/T + psi, the swing
clock phi + 1/2.
"""
from __future__ import annotations

import math

import numpy as np
from .._jit import njit

from .. import status as st
from ..gait import neutral_length
from ..layout import (P_B, P_D, P_FALL, P_G, P_HC, P_I, P_K, P_KD_ST, P_KP_ST, P_M, P_RHO,
                      P_T, P_VARIANT)
from ._eom import (fixed_ankle_bias, fixed_ankle_bias_grad, fixed_ankle_energy,
                   fixed_ankle_kinematics, fixed_ankle_mass_matrix, fixed_ankle_mass_matrix_grad,
                   fixed_ankle_points, fixed_hip_bias, fixed_hip_bias_grad, fixed_hip_energy,
                   fixed_hip_kinematics, fixed_hip_mass_matrix, fixed_hip_mass_matrix_grad,
                   fixed_hip_points)

SS, DS, SS_RELEASED = 0, 1, 2
"""Phases: single support, double support, single support before the released foot clears h_c."""
FIXED_HIP, FIXED_ANKLE = 0, 1


@njit(cache=True)
def _kin(l, th, lsw, p):
    if p[P_VARIANT] == FIXED_HIP:
        return fixed_hip_kinematics(l, th, lsw, p[P_RHO], p[P_D])
    return fixed_ankle_kinematics(l, th, lsw, p[P_RHO], p[P_D])


@njit(cache=True)
def _mass(l, th, p):
    if p[P_VARIANT] == FIXED_HIP:
        return fixed_hip_mass_matrix(l, th, p[P_M], p[P_RHO], p[P_D], p[P_I])
    return fixed_ankle_mass_matrix(l, th, p[P_M], p[P_RHO], p[P_D], p[P_I])


@njit(cache=True)
def _bias(l, th, ld, thd, p):
    if p[P_VARIANT] == FIXED_HIP:
        return fixed_hip_bias(l, th, ld, thd, p[P_M], p[P_G], p[P_RHO], p[P_D], p[P_I])
    return fixed_ankle_bias(l, th, ld, thd, p[P_M], p[P_G], p[P_RHO], p[P_D], p[P_I])


@njit(cache=True)
def _mass_grad(l, th, p):
    """(dm11, dm12, dm22)/dl, then /dth."""
    if p[P_VARIANT] == FIXED_HIP:
        return fixed_hip_mass_matrix_grad(l, th, p[P_M], p[P_RHO], p[P_D], p[P_I])
    return fixed_ankle_mass_matrix_grad(l, th, p[P_M], p[P_RHO], p[P_D], p[P_I])


@njit(cache=True)
def _bias_grad(l, th, ld, thd, p):
    """dh1/d(l, th, ld, thd), then dh2/d(l, th, ld, thd)."""
    if p[P_VARIANT] == FIXED_HIP:
        return fixed_hip_bias_grad(l, th, ld, thd, p[P_M], p[P_G], p[P_RHO], p[P_D], p[P_I])
    return fixed_ankle_bias_grad(l, th, ld, thd, p[P_M], p[P_G], p[P_RHO], p[P_D], p[P_I])


@njit(cache=True)
def energy(l, th, ld, thd, p):
    """Kinetic and potential energy (J) of the body."""
    if p[P_VARIANT] == FIXED_HIP:
        return fixed_hip_energy(l, th, ld, thd, p[P_M], p[P_G], p[P_RHO], p[P_D], p[P_I])
    return fixed_ankle_energy(l, th, ld, thd, p[P_M], p[P_G], p[P_RHO], p[P_D], p[P_I])


@njit(cache=True)
def leg_force(phase_clock, l, ld, p):
    """Leg force F = k(l_n - l) + b(l_n_dot - l_dot) (N), > 0 pushes the body up."""
    ln, lnd = neutral_length(phase_clock, p)
    return p[P_K] * (ln - l) + p[P_B] * (lnd - ld)


@njit(cache=True)
def swing_rate(phase_clock, lsw, p):
    """Rate of a massless swing leg, F = 0: l_sw_dot = l_n_dot + (k/b)(l_n - l_sw)."""
    ln, lnd = neutral_length(phase_clock, p)
    if p[P_B] > 0.0:
        return lnd + p[P_K] / p[P_B] * (ln - lsw)
    return lnd


@njit(cache=True)
def rhs(phase, t, y, psi, p, dy):
    phi = t / p[P_T] + psi
    l, th, ld, thd = y[0], y[1], y[2], y[3]
    F = leg_force(phi, l, ld, p)
    if phase != DS:  # SS and SS_RELEASED: one vector field
        m11, m12, m22 = _mass(l, th, p)
        h1, h2 = _bias(l, th, ld, thd, p)
        tau = -p[P_KP_ST] * th - p[P_KD_ST] * thd  # active stance control (0 = passive)
        r1 = F - h1
        r2 = tau - h2
        det = m11 * m22 - m12 * m12
        dy[0] = ld
        dy[1] = thd
        dy[2] = (m22 * r1 - m12 * r2) / det
        dy[3] = (m11 * r2 - m12 * r1) / det
        dy[4] = swing_rate(phi + 0.5, y[4], p)
    else:
        F2 = leg_force(phi + 0.5, y[4], ld, p)
        m11, m12, m22 = _mass(l, th, p)
        h1, h2 = _bias(l, th, ld, 0.0, p)
        dy[0] = ld
        dy[1] = 0.0
        dy[2] = (F + F2 - h1) / m11
        dy[3] = 0.0
        dy[4] = ld


@njit(cache=True)
def jac(phase, t, y, psi, p, A):
    """Fill ``A`` (5 x 5) with the exact df/dy of :func:`rhs`, A[i, j] = d dy[i] / d y[j].

    The neutral lengths depend on the clock only, so dF/dl = -k, dF/dl_dot = -b
    (and the same for the second leg in its own length). In single support
    [l_ddot, theta_ddot] = M^-1 r with r = [F - h1, tau - h2], so
    d(M^-1 r) = M^-1 (dr - dM M^-1 r).
    """
    k = p[P_K]
    b = p[P_B]
    l, th, ld, thd = y[0], y[1], y[2], y[3]
    for i in range(5):
        for j in range(5):
            A[i, j] = 0.0
    A[0, 2] = 1.0
    if phase != DS:
        phi = t / p[P_T] + psi
        F = leg_force(phi, l, ld, p)
        m11, m12, m22 = _mass(l, th, p)
        h1, h2 = _bias(l, th, ld, thd, p)
        dm11_l, dm12_l, dm22_l, dm11_th, dm12_th, dm22_th = _mass_grad(l, th, p)
        h1_l, h1_th, h1_ld, h1_thd, h2_l, h2_th, h2_ld, h2_thd = _bias_grad(l, th, ld, thd, p)
        kp = p[P_KP_ST]
        kd = p[P_KD_ST]
        r1 = F - h1
        r2 = -kp * th - kd * thd - h2
        det = m11 * m22 - m12 * m12
        a1 = (m22 * r1 - m12 * r2) / det
        a2 = (m11 * r2 - m12 * r1) / det
        # dr - dM a, column by column (l, th, ld, thd; l_sw does not enter)
        c1_l = -k - h1_l - (dm11_l * a1 + dm12_l * a2)
        c2_l = -h2_l - (dm12_l * a1 + dm22_l * a2)
        c1_th = -h1_th - (dm11_th * a1 + dm12_th * a2)
        c2_th = -kp - h2_th - (dm12_th * a1 + dm22_th * a2)
        c1_ld = -b - h1_ld
        c2_ld = -h2_ld
        c1_thd = -h1_thd
        c2_thd = -kd - h2_thd
        A[2, 0] = (m22 * c1_l - m12 * c2_l) / det
        A[3, 0] = (m11 * c2_l - m12 * c1_l) / det
        A[2, 1] = (m22 * c1_th - m12 * c2_th) / det
        A[3, 1] = (m11 * c2_th - m12 * c1_th) / det
        A[2, 2] = (m22 * c1_ld - m12 * c2_ld) / det
        A[3, 2] = (m11 * c2_ld - m12 * c1_ld) / det
        A[2, 3] = (m22 * c1_thd - m12 * c2_thd) / det
        A[3, 3] = (m11 * c2_thd - m12 * c1_thd) / det
        A[1, 3] = 1.0
        if b > 0.0:
            A[4, 4] = -k / b  # swing_rate
    else:
        # l_ddot = (F + F2 - h1(l, th, l_dot, 0)) / m11(l, th), F2 = F2(l_2, l_dot)
        phi = t / p[P_T] + psi
        F = leg_force(phi, l, ld, p)
        F2 = leg_force(phi + 0.5, y[4], ld, p)
        m11, _, _ = _mass(l, th, p)
        h1, _ = _bias(l, th, ld, 0.0, p)
        dm11_l, _, _, dm11_th, _, _ = _mass_grad(l, th, p)
        h1_l, h1_th, h1_ld, _, _, _, _, _ = _bias_grad(l, th, ld, 0.0, p)
        a1 = (F + F2 - h1) / m11
        A[2, 0] = (-k - h1_l - dm11_l * a1) / m11
        A[2, 1] = (-h1_th - dm11_th * a1) / m11
        A[2, 2] = (-2.0 * b - h1_ld) / m11
        A[2, 4] = -k / m11
        A[4, 2] = 1.0


@njit(cache=True)
def guards(phase, t, y, psi, p, g):
    phi = t / p[P_T] + psi
    if phase == SS:
        _, _, _, foot_y = _kin(y[0], y[1], y[4], p)
        g[0] = foot_y                                   # touchdown
        g[1] = leg_force(phi, y[0], y[2], p)             # flight
        g[2] = p[P_FALL] - abs(y[1])                     # fall
        g[3] = 1.0
    elif phase == SS_RELEASED:
        _, _, _, foot_y = _kin(y[0], y[1], y[4], p)
        g[0] = 1.0                                      # touchdown not armed yet
        g[1] = leg_force(phi, y[0], y[2], p)             # flight
        g[2] = p[P_FALL] - abs(y[1])                     # fall
        g[3] = p[P_HC] - foot_y                          # the released foot clears h_c
    else:
        g[0] = leg_force(phi, y[0], y[2], p)             # trailing liftoff
        g[1] = leg_force(phi + 0.5, y[4], y[2], p)       # leading liftoff
        g[2] = 1.0
        g[3] = 1.0


@njit(cache=True)
def reset(phase, k, t, y, psi, p):
    phi = t / p[P_T] + psi
    if phase == SS:
        if k == 0:
            # plastic impact, J = [0, 1]: the impulse kills theta_dot and,
            # through M, changes l_dot by (M12/M11) theta_dot (book/conventions.md)
            m11, m12, m22 = _mass(y[0], y[1], p)
            y[2] = y[2] + m12 / m11 * y[3]
            y[3] = 0.0
            if leg_force(phi + 0.5, y[4], y[2], p) < 0.0:
                return DS, 1, st.NEGATIVE_TOUCHDOWN_FORCE
            return DS, 1, st.OK
        if k == 1:
            return SS, 0, st.FLIGHT
        return SS, 0, st.FALL
    if phase == SS_RELEASED:
        if k == 3:
            return SS, 3, st.OK  # cleared: no jump, same vector field (kind 3)
        if k == 1:
            return SS_RELEASED, 0, st.FLIGHT
        return SS_RELEASED, 0, st.FALL
    if k == 0:
        # trailing leg lifts off: mirror x -> -x and swap the legs' roles
        l_trail = y[0]
        y[0] = y[4]
        y[1] = -y[1]
        y[3] = 0.0
        y[4] = l_trail
        return SS_RELEASED, 2, st.OK
    return DS, 0, st.LEADING_LIFTOFF


def initial_state(params, omega, p):
    """A rough single-support state at the section (mid-swing) to start from."""
    lsw = neutral_length(params.swing_fraction / 2, p)[0]
    return np.array([params.equilibrium_length, 0.0, 0.0, 0.0, lsw])


def kinematics(y, phase, p):
    """Torso and swing/leading-foot positions in the canonical frame (stance foot at 0)."""
    tx, ty, fx, fy = _kin(y[0], y[1], y[4], p)
    return tx, ty, fx, fy


def points(y, phase, p):
    """Canonical-frame points for drawing (stance foot at the origin)."""
    f = fixed_hip_points if p[P_VARIANT] == FIXED_HIP else fixed_ankle_points
    c = f(y[0], y[1], y[4], p[P_RHO], p[P_D])
    return {"stance_foot": (0.0, 0.0), "stance_hip": (c[0], c[1]), "swing_hip": (c[2], c[3]),
            "torso": (c[4], c[5]), "swing_foot": (c[6], c[7])}


def forces(phase, t, y, psi, p):
    """Stance (trailing) and swing (leading) leg forces (N); a swing leg carries none."""
    phi = t / p[P_T] + psi
    f1 = leg_force(phi, y[0], y[2], p)
    f2 = leg_force(phi + 0.5, y[4], y[2], p) if phase == DS else 0.0
    return f1, f2


def stance_inertia(params, variant):
    """Inertia (kg m^2) about the controlled stance joint in the upright posture.

    Fixed hip: about the stance ankle, I + m((l_eq + d)^2 + rho^2).
    Fixed ankle: about the stance hip, I + m(rho^2 + d^2).
    """
    m, I, d, rho = params.mass, params.inertia, params.torso_offset, params.rho
    if variant == FIXED_HIP:
        return I + m * ((params.equilibrium_length + d) ** 2 + rho ** 2)
    return I + m * (rho ** 2 + d ** 2)


def default_kd(params, variant, kp, zeta=0.1):
    """K_D = 2 zeta sqrt(K_P J) with J from :func:`stance_inertia`."""
    return 2.0 * zeta * math.sqrt(kp * stance_inertia(params, variant))
