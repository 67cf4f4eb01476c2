"""Extended model (paper Fig. 1c): free ankles and hips, massive legs.

Bodies and parameters (book/conventions.md, "The three models")
    * torso + pelvis: one rigid body carrying ``1 - 2 f`` of the total mass
      ``m`` (f = ``leg_mass_fraction``, default 0.15, so 70 %), roll inertia
      I_T = m_T r_g^2 about the torso point. r_g is
      ``params.gyration_radius`` when that is > 0, otherwise
      :data:`GYRATION_RADIUS` = 0.3 m (the paper's anthropometric value;
      the simple models' default r_g = 0 would make the pelvis a massless bar
      here, which the paper's Fig. 1c model does not have).
    * each leg: a point mass ``f m`` at ``l_m = leg_mass_offset`` (default
      0.3 m) from its point foot, on a rigid shank below the spring-damper.
      0.3 m is about a third of l0 = 0.9 m: the shank-and-foot mass centre
      of a human leg lies roughly there, and it keeps the mass below the
      fully retracted leg (l0 (1 - 0.2) = 0.72 m) for every l0 in the
      paper's range (0.7-1.2 m). The spring-damper
      F = k(l_n - l) + b(l_n_dot - l_dot), b = 2 zeta sqrt(k m) with the
      *total* mass m, acts between hip and leg mass along the leg.

Coordinates (see :mod:`frontal.dynamics.derive_extended`): the paper's
q = [x, y, l_st, th_a,st, th_h,st, l_sw, th_h,sw]. In single and double
support the stance foot is pinned at the origin of the canonical frame, so
the torso position (x, y) is a function of the other five; the state is

    y = [l_st, th_a, th_h_st, l_sw, th_h_sw, and their five rates]

(fixed size 10 in both phases; in double support ``l_sw``/``th_h_sw`` are
the leading leg's). The equations are those of the 7 coordinates with the
feet on the ground as constraints, [M -J^T; J 0][qdd; lambda] = [Q - h;
-Jdot qd] with J the stacked Jacobians of the feet on the ground (stance
foot in single support, both in double support): lambda are the ground
reaction forces (N). :func:`solve_reference` solves that system as it
stands (a general 9x9 or 11x11 solve). The integrator uses the same
equations in reduced coordinates (:func:`solve`, derived in
:mod:`frontal.dynamics.derive_extended`): the stance foot's constraint is
eliminated, leaving the 5x5 mass matrix M_r(z) of z = y[:5] (single
support, one unrolled Cholesky solve); double support adds the leading
foot's two constraints by a 2x2 Schur complement on that factor (3 DoF).
The stance foot's force follows from the total momentum, lambda_1 =
dp/dt + (0, m g) - lambda_2. No arrays are allocated on that route; the two
agree to round-off (tests/test_extended_fast.py). The stance foot is pinned
exactly by construction (no drift); the leading foot in double support is
held at acceleration level, its drift is bounded by the integration error
(tests/test_extended.py).

:func:`jac` is the exact df/dy of :func:`rhs` in both phases (for the
variational equations of the Poincare map's Jacobian), from the sympy
derivatives of the same reduced terms (tests/test_jacobian_extended.py).

Angles: th_a is the stance-leg tilt from vertical (positive towards +x);
th_h are hip angles from the fixed-hip model's locked 90 deg posture; the
pelvis angle is beta = th_h_st - th_a and each leg's tilt is th_h - beta.

Joint torques
    swing hip (single support only): PD keeping the swing leg vertical,
    tau = -K_P gamma - K_D gamma_dot, gamma = th_h_sw - beta;
    stance ankle (active control): keep the stance leg vertical,
    tau = -K_P th_a - K_D th_a_dot;
    stance hip (active control): keep the pelvis level,
    tau = -K_P beta - K_D beta_dot.
    In double support the trailing (stance) leg's ankle/hip PDs stay on and
    the leading leg is passive (its swing PD ends at touchdown), unless
    ``control={"swing_pd_double_support": True}`` keeps the swing-hip PD on
    the leading leg through double support (an equally plausible reading of
    the paper; a row of the conventions study).

Events: touchdown when the swing foot height reaches 0 moving down
(plastic impact, impulses on both feet, the springs take none), armed only
once the released foot has risen above the clearance h_c after liftoff
(phase ``SS_RELEASED`` until then: scuffing is ignored); liftoff
when the trailing foot's normal force lambda_y reaches 0; failures: stance
normal force < 0 in single support (flight), leading foot's normal force
< 0 in double support (leading liftoff), leading normal force < 0 right
after touchdown (negative touchdown force), stance-leg or pelvis tilt
beyond 60 deg (fall).
"""
from __future__ import annotations

import math

import numpy as np
from .._jit import njit

from .. import status as st
from .. import validation
from ..gait import neutral_length
from ..layout import (P_B, P_D, P_FALL, P_G, P_HC, P_I, P_K, P_KD_ANK, P_KD_ST, P_KD_SW,
                      P_KP_ANK, P_KP_ST, P_KP_SW, P_L0, P_LM, P_M, P_MLEG, P_RHO, P_SWING_DS,
                      P_T, P_VARIANT)
from ..params import GRAVITY
from ._eom_extended import (chol5, chol5_solve, ext_bias, ext_energy, ext_foot1_jacobian,
                            ext_foot1_state, ext_foot2_jacobian, ext_foot2_state,
                            ext_mass_matrix, ext_momentum, ext_points, ext_red_dynamics,
                            ext_red_dynamics_jac, ext_red_foot2, ext_red_foot2_height,
                            ext_red_foot2_jac, ext_red_momentum, ext_torso_from_foot)
from .base import Model, shooting

SS, DS, SS_RELEASED = 0, 1, 2
"""Phases: single support, double support, and single support from liftoff until the
released foot first rises above the clearance h_c (the same vector field as single
support; touchdown not armed: scuffing is ignored, book/conventions.md "Contact")."""
LEVEL, LOCKED = 0, 1
"""Variants: LEVEL = the paper's PD targets (legs vertical, pelvis level);
LOCKED = PDs hold the hip *joint* angles at 0 (the fixed-hip posture; used
for the reduction check towards the fixed-hip model)."""

GYRATION_RADIUS = 0.3
"""Torso roll radius of gyration (m) used when ``params.gyration_radius`` is 0."""


SWING_KP = 400.0
"""Passive swing-hip K_P (N m/rad), middle of the paper's 300-500 range."""
CONTROL_KEYS = ("kp_ankle", "kp_hip", "kp_swing", "kd_ankle", "kd_hip", "kd_swing", "zeta",
                "clearance")
"""Numeric keys of the extended model's ``control`` (gains >= 0; ``clearance`` h_c in
(0, 0.05] m)."""

CONTROL_FLAGS = ("active", "swing_pd_double_support")
"""Boolean keys of the extended model's ``control``."""

ACTIVE_GAINS = {"kp_ankle": 150.0, "kp_hip": 300.0, "kp_swing": 500.0}
"""Active stance control K_P (N m/rad), paper section "Combination with active control"."""


@njit(cache=True)
def _bodies(p):
    """Torso mass, leg mass (kg), torso inertia (kg m^2)."""
    m = p[P_M]
    f = p[P_MLEG]
    mT = (1.0 - 2.0 * f) * m
    mL = f * m
    rg2 = p[P_I] / m
    if rg2 <= 0.0:
        rg2 = GYRATION_RADIUS * GYRATION_RADIUS
    return mT, mL, mT * rg2


@njit(cache=True)
def leg_force(clock, l, ld, p):
    """Spring-damper force F = k(l_n - l) + b(l_n_dot - l_dot) (N); > 0 pushes hip and leg mass apart."""
    ln, lnd = neutral_length(clock, p)
    return p[P_K] * (ln - l) + p[P_B] * (lnd - ld)


@njit(cache=True)
def lift(y, p):
    """The 7 coordinates and rates (stance foot at the origin) from the 10-state."""
    mT, mL, IT = _bodies(p)
    x, yy, xd, yd = ext_torso_from_foot(y[0], y[1], y[2], y[3], y[4], y[5], y[6], y[7], y[8],
                                        y[9], p[P_RHO], p[P_D], p[P_LM])
    q = np.array([x, yy, y[0], y[1], y[2], y[3], y[4]])
    qd = np.array([xd, yd, y[5], y[6], y[7], y[8], y[9]])
    return q, qd


@njit(cache=True)
def mass_matrix(q, p):
    """7x7 mass matrix M(q) (from the sympy Lagrangian)."""
    mT, mL, IT = _bodies(p)
    e = ext_mass_matrix(q[2], q[3], q[4], q[5], q[6], mT, mL, IT, p[P_RHO], p[P_D], p[P_LM])
    M = np.empty((7, 7))
    k = 0
    for i in range(7):
        for j in range(i, 7):
            M[i, j] = e[k]
            M[j, i] = e[k]
            k += 1
    return M


@njit(cache=True)
def _dyn_args(q, qd, p):
    mT, mL, IT = _bodies(p)
    return (q[2], q[3], q[4], q[5], q[6], qd[0], qd[1], qd[2], qd[3], qd[4], qd[5], qd[6],
            mT, mL, IT, p[P_G], p[P_RHO], p[P_D], p[P_LM])


@njit(cache=True)
def bias(q, qd, p):
    """h(q, qd): Coriolis, centrifugal and gravity terms, M qdd + h = Q."""
    a = _dyn_args(q, qd, p)
    return np.array(ext_bias(a[0], a[1], a[2], a[3], a[4], a[5], a[6], a[7], a[8], a[9], a[10],
                             a[11], a[12], a[13], a[14], a[15], a[16], a[17], a[18]))


@njit(cache=True)
def foot_jacobian(foot, q, qd, p):
    """Jacobian J (2x7) of foot 1 (stance) or 2 (swing/leading) and Jdot qd (2)."""
    a = _dyn_args(q, qd, p)
    if foot == 1:
        e = ext_foot1_jacobian(a[0], a[1], a[2], a[3], a[4], a[5], a[6], a[7], a[8], a[9], a[10],
                               a[11], a[12], a[13], a[14], a[15], a[16], a[17], a[18])
    else:
        e = ext_foot2_jacobian(a[0], a[1], a[2], a[3], a[4], a[5], a[6], a[7], a[8], a[9], a[10],
                               a[11], a[12], a[13], a[14], a[15], a[16], a[17], a[18])
    J = np.empty((2, 7))
    for r in range(2):
        for c in range(7):
            J[r, c] = e[7 * r + c]
    return J, np.array([e[14], e[15]])


@njit(cache=True)
def foot_state(foot, q, qd, p):
    """Position (x, y) and velocity (vx, vy) of foot 1 or 2 (m, m/s)."""
    a = _dyn_args(q, qd, p)
    if foot == 1:
        return ext_foot1_state(q[0], q[1], a[0], a[1], a[2], a[3], a[4], a[5], a[6], a[7], a[8],
                               a[9], a[10], a[11], a[12], a[13], a[14], a[15], a[16], a[17],
                               a[18])
    return ext_foot2_state(q[0], q[1], a[0], a[1], a[2], a[3], a[4], a[5], a[6], a[7], a[8],
                           a[9], a[10], a[11], a[12], a[13], a[14], a[15], a[16], a[17], a[18])


@njit(cache=True)
def momentum(q, qd, p):
    """Total linear momentum matrix P (2x7), p = P qd, and Pdot qd (2)."""
    a = _dyn_args(q, qd, p)
    e = ext_momentum(a[0], a[1], a[2], a[3], a[4], a[5], a[6], a[7], a[8], a[9], a[10], a[11],
                     a[12], a[13], a[14], a[15], a[16], a[17], a[18])
    P = np.empty((2, 7))
    for r in range(2):
        for c in range(7):
            P[r, c] = e[7 * r + c]
    return P, np.array([e[14], e[15]])


@njit(cache=True)
def generalized_forces(phase, t, y, psi, p):
    """Q (7): leg forces on l_st, l_sw; ankle and hip torques on th_a, th_h_st, th_h_sw."""
    phi = t / p[P_T] + psi
    Q = np.zeros(7)
    Q[2] = leg_force(phi, y[0], y[5], p)
    Q[5] = leg_force(phi + 0.5, y[3], y[8], p)
    ta, t1, t2 = y[1], y[2], y[4]
    tad, t1d, t2d = y[6], y[7], y[9]
    beta, betad = t1 - ta, t1d - tad
    Q[3] = -p[P_KP_ANK] * ta - p[P_KD_ANK] * tad
    if p[P_VARIANT] == LOCKED:
        Q[4] = -p[P_KP_ST] * t1 - p[P_KD_ST] * t1d
        Q[6] = -p[P_KP_SW] * t2 - p[P_KD_SW] * t2d
    else:
        Q[4] = -p[P_KP_ST] * beta - p[P_KD_ST] * betad
        if phase != DS or p[P_SWING_DS] > 0.0:
            # swing-hip PD: single support only, unless kept on in double support
            Q[6] = -p[P_KP_SW] * (t2 - beta) - p[P_KD_SW] * (t2d - betad)
    return Q


@njit(cache=True)
def solve_reference(phase, t, y, psi, p):
    """Accelerations qdd (7) and ground forces lam (4: stance x, y, leading x, y; N).

    The general route: solves [M -J^T; J 0][qdd; lam] = [Q - h; -Jdot qd]
    with the feet on the ground in ``phase`` (the leading foot's forces are
    0 in single support) by a dense LU solve. Kept as the reference that
    the fast reduced-coordinate route (:func:`solve`) is tested against.
    """
    q, qd = lift(y, p)
    M = mass_matrix(q, p)
    h = bias(q, qd, p)
    Q = generalized_forces(phase, t, y, psi, p)
    J1, c1 = foot_jacobian(1, q, qd, p)
    nc = 4 if phase == DS else 2
    n = 7 + nc
    A = np.zeros((n, n))
    r = np.zeros(n)
    A[:7, :7] = M
    r[:7] = Q - h
    for i in range(2):
        for c in range(7):
            A[7 + i, c] = J1[i, c]
            A[c, 7 + i] = -J1[i, c]
        r[7 + i] = -c1[i]
    if phase == DS:
        J2, c2 = foot_jacobian(2, q, qd, p)
        for i in range(2):
            for c in range(7):
                A[9 + i, c] = J2[i, c]
                A[c, 9 + i] = -J2[i, c]
            r[9 + i] = -c2[i]
    sol = np.linalg.solve(A, r)
    lam = np.zeros(4)
    for i in range(nc):
        lam[i] = sol[7 + i]
    return sol[:7], lam


@njit(cache=True)
def _reduced_forces(phase, t, y, psi, p):
    """Generalised forces on z = [l_st, th_a, th_h_st, l_sw, th_h_sw] (Q[2:7] of
    :func:`generalized_forces`, as scalars)."""
    phi = t / p[P_T] + psi
    f1 = leg_force(phi, y[0], y[5], p)
    f2 = leg_force(phi + 0.5, y[3], y[8], p)
    ta, t1, t2 = y[1], y[2], y[4]
    tad, t1d, t2d = y[6], y[7], y[9]
    beta, betad = t1 - ta, t1d - tad
    qa = -p[P_KP_ANK] * ta - p[P_KD_ANK] * tad
    qsw = 0.0
    if p[P_VARIANT] == LOCKED:
        qst = -p[P_KP_ST] * t1 - p[P_KD_ST] * t1d
        qsw = -p[P_KP_SW] * t2 - p[P_KD_SW] * t2d
    else:
        qst = -p[P_KP_ST] * beta - p[P_KD_ST] * betad
        if phase != DS or p[P_SWING_DS] > 0.0:
            qsw = -p[P_KP_SW] * (t2 - beta) - p[P_KD_SW] * (t2d - betad)
    return f1, qa, qst, f2, qsw


@njit(cache=True)
def _accel(phase, t, y, psi, p):
    """Reduced accelerations zdd (5-tuple) and the leading foot's force (N; 0, 0 in single support).

    Single support: M_r zdd = Q_r - h_r, one unrolled Cholesky solve.
    Double support: the leading foot's constraint J2 zdd = -Jdot2 zd adds
    two multipliers mu (its ground force): zdd = u + W mu with u = M_r^-1 f,
    W = M_r^-1 J2^T, (J2 W) mu = -Jdot2 zd - J2 u. Scalars only.
    """
    L, u = _free_solve(phase, t, y, psi, p)
    if phase != DS:
        return u, 0.0, 0.0
    e = _foot2(y, p)
    z, mu0, mu1, _b0, _b1, _w0, _w1, _s00, _s01, _s11, _det = _leading_foot(L, u, e)
    return z, mu0, mu1


@njit(cache=True)
def _free_solve(phase, t, y, psi, p):
    """The Cholesky factor L of M_r and u = M_r^-1 (Q_r - h_r): the single-support
    accelerations, and the free part of the double-support solution."""
    mT, mL, IT = _bodies(p)
    rho, d, lm, g = p[P_RHO], p[P_D], p[P_LM], p[P_G]
    e = ext_red_dynamics(y[0], y[1], y[2], y[3], y[4], y[5], y[6], y[7], y[8], y[9],
                         mT, mL, IT, g, rho, d, lm)
    L = chol5(e[0], e[1], e[2], e[3], e[4], e[5], e[6], e[7], e[8], e[9], e[10], e[11], e[12],
              e[13], e[14])
    Q = _reduced_forces(phase, t, y, psi, p)
    f = (Q[0] - e[15], Q[1] - e[16], Q[2] - e[17], Q[3] - e[18], Q[4] - e[19])
    return L, chol5_solve(*(L + f))


@njit(cache=True)
def _foot2(y, p):
    """:func:`ext_red_foot2` at state ``y``: the leading foot's J2 rows and Jdot2 zd."""
    mT, mL, IT = _bodies(p)
    return ext_red_foot2(y[0], y[1], y[2], y[3], y[4], y[5], y[6], y[7], y[8], y[9],
                         mT, mL, IT, p[P_G], p[P_RHO], p[P_D], p[P_LM])


@njit(cache=True)
def _leading_foot(L, u, e):
    """Double support: the leading foot's two constraints added to the
    single-support solution ``u`` by the 2x2 Schur complement.

    ``L``: the Cholesky factor of M_r; ``e``: :func:`ext_red_foot2` (J2 rows
    ``b0``, ``b1`` and Jdot2 zd). Returns ``(z, mu0, mu1, b0, b1, w0, w1, s00,
    s01, s11, det)``: the accelerations, the leading foot's force, and the
    pieces :func:`jac` solves its derivatives with.
    """
    b0 = (e[2], e[3], e[4], e[5], e[6])
    b1 = (e[7], e[8], e[9], e[10], e[11])
    w0 = chol5_solve(*(L + b0))
    w1 = chol5_solve(*(L + b1))
    s00 = 0.0
    s01 = 0.0
    s11 = 0.0
    r0 = -e[12]
    r1 = -e[13]
    for i in range(5):
        s00 += b0[i] * w0[i]
        s01 += b0[i] * w1[i]
        s11 += b1[i] * w1[i]
        r0 -= b0[i] * u[i]
        r1 -= b1[i] * u[i]
    det = s00 * s11 - s01 * s01
    mu0 = (s11 * r0 - s01 * r1) / det
    mu1 = (s00 * r1 - s01 * r0) / det
    z = (u[0] + w0[0] * mu0 + w1[0] * mu1, u[1] + w0[1] * mu0 + w1[1] * mu1,
         u[2] + w0[2] * mu0 + w1[2] * mu1, u[3] + w0[3] * mu0 + w1[3] * mu1,
         u[4] + w0[4] * mu0 + w1[4] * mu1)
    return z, mu0, mu1, b0, b1, w0, w1, s00, s01, s11, det


@njit(cache=True)
def _stance_force(y, z, mu0, mu1, p):
    """The stance (trailing) foot's ground force (N): dp/dt + (0, m g) minus the leading foot's."""
    mT, mL, IT = _bodies(p)
    e = ext_red_momentum(y[0], y[1], y[2], y[3], y[4], y[5], y[6], y[7], y[8], y[9],
                         mT, mL, IT, p[P_G], p[P_RHO], p[P_D], p[P_LM])
    px = e[10]
    py = e[11]
    for i in range(5):
        px += e[i] * z[i]
        py += e[5 + i] * z[i]
    return px - mu0, py + p[P_M] * p[P_G] - mu1


@njit(cache=True)
def solve(phase, t, y, psi, p):
    """Accelerations qdd (7) and ground forces lam (4: stance x, y, leading x, y; N).

    The fast route (reduced coordinates, see :func:`_accel`); the same
    equations as :func:`solve_reference`. The torso's acceleration
    qdd[0:2] follows from the pinned stance foot, -(J1_z zdd + Jdot1 qd).
    """
    z, mu0, mu1 = _accel(phase, t, y, psi, p)
    lx, ly = _stance_force(y, z, mu0, mu1, p)
    q, qd = lift(y, p)
    J1, c1 = foot_jacobian(1, q, qd, p)
    qdd = np.zeros(7)
    for i in range(5):
        qdd[2 + i] = z[i]
    for r in range(2):
        acc = c1[r]
        for c in range(5):
            acc += J1[r, 2 + c] * z[c]
        qdd[r] = -acc
    return qdd, np.array([lx, ly, mu0, mu1])


@njit(cache=True)
def rhs(phase, t, y, psi, p, dy):
    z = _accel(phase, t, y, psi, p)[0]
    for i in range(5):
        dy[i] = y[5 + i]
        dy[5 + i] = z[i]


@njit(cache=True)
def _force_jac(phase, p, A):
    """dQ_r/dy into rows 5..9 of ``A`` (every entry of those rows written).

    The neutral lengths depend on the clock only, so dF/dl = -k and
    dF/dl_dot = -b for each leg; the PD torques are linear in the state.
    """
    for i in range(5, 10):
        for j in range(10):
            A[i, j] = 0.0
    k, b = p[P_K], p[P_B]
    A[5, 0] = -k
    A[5, 5] = -b
    A[8, 3] = -k
    A[8, 8] = -b
    kp, kd = p[P_KP_ANK], p[P_KD_ANK]
    A[6, 1] = -kp
    A[6, 6] = -kd
    kp, kd = p[P_KP_ST], p[P_KD_ST]
    ks, ds = p[P_KP_SW], p[P_KD_SW]
    if p[P_VARIANT] == LOCKED:
        A[7, 2] = -kp
        A[7, 7] = -kd
        A[9, 4] = -ks
        A[9, 9] = -ds
    else:
        # beta = t1 - ta
        A[7, 2] = -kp
        A[7, 1] = kp
        A[7, 7] = -kd
        A[7, 6] = kd
        if phase != DS or p[P_SWING_DS] > 0.0:
            # gamma = t2 - t1 + ta
            A[9, 4] = -ks
            A[9, 2] = ks
            A[9, 1] = -ks
            A[9, 9] = -ds
            A[9, 7] = ds
            A[9, 6] = -ds


@njit(cache=True)
def jac(phase, t, y, psi, p, A):
    """Fill ``A`` (10 x 10) with the exact df/dy of :func:`rhs`, A[i, j] = d dy[i] / d y[j].

    Single support: M_r zdd = Q_r - h_r, so column j of d zdd / dy is
    M_r^-1 (dQ_r/dy_j - d(M_r a + h_r)/dy_j) at a = zdd (one Cholesky factor
    for the ten solves). Double support: zdd and the leading foot's force mu
    solve M_r zdd - J2^T mu = Q_r - h_r, J2 zdd = -Jdot2 zd; their
    derivatives solve the same system with right-hand sides
    dQ_r/dy_j - d(M_r a + h_r - J2^T mu)/dy_j and -d(J2 a + Jdot2 zd)/dy_j
    (a, mu held at their values), by the same Schur complement as :func:`_accel`.
    The derivatives of M_r, h_r, J2, Jdot2 zd come from the sympy derivation
    (``ext_red_dynamics_jac``, ``ext_red_foot2_jac``).
    """
    mT, mL, IT = _bodies(p)
    rho, d, lm, g = p[P_RHO], p[P_D], p[P_LM], p[P_G]
    l1, ta, t1, l2, t2 = y[0], y[1], y[2], y[3], y[4]
    l1d, tad, t1d, l2d, t2d = y[5], y[6], y[7], y[8], y[9]
    for i in range(5):
        for j in range(10):
            A[i, j] = 0.0
        A[i, 5 + i] = 1.0
    _force_jac(phase, p, A)
    L, u = _free_solve(phase, t, y, psi, p)
    if phase != DS:
        a = u
    else:
        a, mu0, mu1, b0, b1, w0, w1, s00, s01, s11, det = _leading_foot(L, u, _foot2(y, p))
    D = ext_red_dynamics_jac(l1, ta, t1, l2, t2, l1d, tad, t1d, l2d, t2d, a[0], a[1], a[2],
                             a[3], a[4], mT, mL, IT, g, rho, d, lm)
    for i in range(5):
        for j in range(5):
            A[5 + i, j] -= D[5 * i + j]
            A[5 + i, 5 + j] -= D[25 + 5 * i + j]
    if phase != DS:
        for j in range(10):
            v = chol5_solve(*(L + (A[5, j], A[6, j], A[7, j], A[8, j], A[9, j])))
            for i in range(5):
                A[5 + i, j] = v[i]
        return
    F = ext_red_foot2_jac(l1, ta, t1, l2, t2, l1d, tad, t1d, l2d, t2d, a[0], a[1], a[2], a[3],
                          a[4], mu0, mu1, mT, mL, IT, g, rho, d, lm)
    for i in range(5):
        for j in range(5):
            A[5 + i, j] += F[5 * i + j]
    for j in range(10):
        v = chol5_solve(*(L + (A[5, j], A[6, j], A[7, j], A[8, j], A[9, j])))
        # the leading foot's constraint row: -d(J2 a + Jdot2 zd)/dy_j - J2 v
        if j < 5:
            c0 = -F[25 + j]
            c1 = -F[30 + j]
        else:
            c0 = -F[35 + j - 5]
            c1 = -F[40 + j - 5]
        for i in range(5):
            c0 -= b0[i] * v[i]
            c1 -= b1[i] * v[i]
        m0 = (s11 * c0 - s01 * c1) / det
        m1 = (s00 * c1 - s01 * c0) / det
        for i in range(5):
            A[5 + i, j] = v[i] + w0[i] * m0 + w1[i] * m1


@njit(cache=True)
def rhs_reference(phase, t, y, psi, p, dy):
    """:func:`rhs` by the general constrained solve (:func:`solve_reference`)."""
    qdd, lam = solve_reference(phase, t, y, psi, p)
    for i in range(5):
        dy[i] = y[5 + i]
        dy[5 + i] = qdd[2 + i]


@njit(cache=True)
def _tilt_margin(y, p):
    """60 deg minus the larger of the stance-leg tilt and the pelvis tilt (rad)."""
    return p[P_FALL] - max(abs(y[1]), abs(y[2] - y[1]))


@njit(cache=True)
def guards(phase, t, y, psi, p, g):
    z, mu0, mu1 = _accel(phase, t, y, psi, p)
    lx, ly = _stance_force(y, z, mu0, mu1, p)
    if phase != DS:
        fy = ext_red_foot2_height(y[0], y[1], y[2], y[3], y[4], p[P_RHO], p[P_D], p[P_LM])[0]
        g[1] = ly                           # flight: stance normal force
        g[2] = _tilt_margin(y, p)           # fall
        if phase == SS:
            g[0] = fy                       # touchdown
            g[3] = 1.0
        else:
            g[0] = 1.0                      # touchdown not armed yet
            g[3] = p[P_HC] - fy             # the released foot clears h_c
    else:
        g[0] = ly                           # trailing liftoff
        g[1] = mu1                          # leading liftoff (failure)
        g[2] = _tilt_margin(y, p)
        g[3] = 1.0


@njit(cache=True)
def guards_reference(phase, t, y, psi, p, g):
    """:func:`guards` by the general constrained solve (:func:`solve_reference`)."""
    qdd, lam = solve_reference(phase, t, y, psi, p)
    if phase != DS:
        q, qd = lift(y, p)
        fx, fy, vx, vy = foot_state(2, q, qd, p)
        g[0] = fy if phase == SS else 1.0
        g[1] = lam[1]
        g[2] = _tilt_margin(y, p)
        g[3] = 1.0 if phase == SS else p[P_HC] - fy
    else:
        g[0] = lam[1]
        g[1] = lam[3]
        g[2] = _tilt_margin(y, p)
        g[3] = 1.0


@njit(cache=True)
def impact(y, p):
    """Plastic touchdown of foot 2: qd+ = (I - M^-1 J^T (J M^-1 J^T)^-1 J) qd- in place.

    J stacks both feet (the stance foot stays pinned through the impact and
    takes an impulse too). Returns the impulses (4, N s).
    """
    q, qd = lift(y, p)
    M = mass_matrix(q, p)
    J1, c1 = foot_jacobian(1, q, qd, p)
    J2, c2 = foot_jacobian(2, q, qd, p)
    J = np.empty((4, 7))
    J[:2] = J1
    J[2:] = J2
    MiJt = np.linalg.solve(M, J.T)
    G = J @ MiJt
    imp = np.linalg.solve(G, -(J @ qd))
    qdp = qd + MiJt @ imp
    for i in range(5):
        y[5 + i] = qdp[2 + i]
    return imp


@njit(cache=True)
def mirror(y):
    """Stance switch: x -> -x and swap the legs (canonical frame of the new stance leg).

    With beta = th_h_st - th_a and gamma = th_h_sw - beta:
    (l1, th_a, th_h1, l2, th_h2) -> (l2, -gamma, -th_h2, l1, -th_h1), rates alike.
    """
    for o in (0, 5):
        l1, ta, t1, l2, t2 = y[o], y[o + 1], y[o + 2], y[o + 3], y[o + 4]
        gam = t2 - (t1 - ta)
        y[o] = l2
        y[o + 1] = -gam
        y[o + 2] = -t2
        y[o + 3] = l1
        y[o + 4] = -t1


@njit(cache=True)
def reset(phase, k, t, y, psi, p):
    if phase == SS:
        if k == 0:
            impact(y, p)
            mu1 = _accel(DS, t, y, psi, p)[2]
            if mu1 < 0.0:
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
        mirror(y)
        return SS_RELEASED, 2, st.OK
    if k == 1:
        return DS, 0, st.LEADING_LIFTOFF
    return DS, 0, st.FALL


@njit(cache=True)
def reset_reference(phase, k, t, y, psi, p):
    """:func:`reset` with the leading foot's force by :func:`solve_reference`."""
    if phase == SS and k == 0:
        impact(y, p)
        qdd, lam = solve_reference(DS, t, y, psi, p)
        if lam[3] < 0.0:
            return DS, 1, st.NEGATIVE_TOUCHDOWN_FORCE
        return DS, 1, st.OK
    return reset(phase, k, t, y, psi, p)


# ---------------------------------------------------------------- energy
@njit(cache=True)
def energy_terms(y, p):
    """Kinetic energy, gravity potential, spring potential, PD-spring potential (J).

    Spring potential 1/2 k (l0 - l)^2 of both legs, i.e. for a constant
    neutral length l_n = l0 (the conservation test's setting); PD springs
    1/2 K_P e^2 of every active joint PD in single support (LEVEL targets).
    """
    q, qd = lift(y, p)
    a = _dyn_args(q, qd, p)
    T, V = ext_energy(q[0], q[1], a[0], a[1], a[2], a[3], a[4], a[5], a[6], a[7], a[8], a[9],
                      a[10], a[11], a[12], a[13], a[14], a[15], a[16], a[17], a[18])
    k, l0 = p[P_K], p[P_L0]
    Vs = 0.5 * k * ((l0 - y[0]) ** 2 + (l0 - y[3]) ** 2)
    beta = y[2] - y[1]
    if p[P_VARIANT] == LOCKED:
        Vpd = 0.5 * (p[P_KP_ANK] * y[1] ** 2 + p[P_KP_ST] * y[2] ** 2 + p[P_KP_SW] * y[4] ** 2)
    else:
        Vpd = 0.5 * (p[P_KP_ANK] * y[1] ** 2 + p[P_KP_ST] * beta ** 2
                     + p[P_KP_SW] * (y[4] - beta) ** 2)
    return T, V, Vs, Vpd


def energy(y, p):
    """``(kinetic, potential)`` (J) in single support; potential = gravity + leg springs + PD springs."""
    T, V, Vs, Vpd = energy_terms(np.asarray(y, dtype=float), p)
    return T, V + Vs + Vpd


# ---------------------------------------------------------------- helpers
def points(y, phase, p):
    """Named canonical-frame positions (m) as (x, y) pairs, for drawing.

    ``torso``, ``stance_hip``, ``swing_hip``, ``stance_foot``, ``swing_foot``,
    ``stance_mass``, ``swing_mass`` (the leg point masses); the same for
    ``phase`` 0 and 1 (in double support "swing" is the leading leg).
    """
    q, _ = lift(np.asarray(y, dtype=float), p)
    v = ext_points(q[0], q[1], q[2], q[3], q[4], q[5], q[6], p[P_RHO], p[P_D], p[P_LM])
    names = ("torso", "stance_hip", "swing_hip", "stance_foot", "swing_foot", "stance_mass",
             "swing_mass")
    return {n: (v[2 * i], v[2 * i + 1]) for i, n in enumerate(names)}


def forces(phase, t, y, psi, p):
    """Spring-damper forces (N) of the stance/trailing and swing/leading legs."""
    phi = t / p[P_T] + psi
    return (leg_force(phi, y[0], y[5], p), leg_force(phi + 0.5, y[3], y[8], p))


def ground_forces(phase, t, y, psi, p):
    """Ground reaction forces (N): (stance x, stance y, leading x, leading y)."""
    return solve(phase, t, np.asarray(y, dtype=float), psi, p)[1]


def kinematics(y, phase, p):
    """Torso and swing/leading-foot positions in the canonical frame (stance foot at 0)."""
    pts = points(y, phase, p)
    return pts["torso"][0], pts["torso"][1], pts["swing_foot"][0], pts["swing_foot"][1]


def upright_inertias(params):
    """Inertias (kg m^2) used for the PD K_D, in the upright posture.

    Upright: both legs vertical at the static length l_eq = l0 - m g / k,
    pelvis level, swing leg rigidly attached to the pelvis.

    Returns
    -------
    dict
        ``ankle``: everything about the stance ankle,
        I_T + m_T (rho^2 + (l_eq + d)^2) + m_L l_m^2 + m_L ((2 rho)^2 + l_m^2);
        ``hip``: pelvis, torso and swing leg about the stance hip,
        I_T + m_T (rho^2 + d^2) + m_L ((2 rho)^2 + (l_eq - l_m)^2);
        ``swing``: the swing leg about its hip at the stance length l0,
        m_L (l0 - l_m)^2.
    """
    m, f = params.mass, params.leg_mass_fraction
    mT, mL = (1 - 2 * f) * m, f * m
    rg = params.gyration_radius if params.gyration_radius > 0 else GYRATION_RADIUS
    IT = mT * rg ** 2
    rho, d, lm, leq, l0 = (params.rho, params.torso_offset, params.leg_mass_offset,
                           params.equilibrium_length, params.leg_length)
    return {
        "ankle": IT + mT * (rho ** 2 + (leq + d) ** 2) + mL * lm ** 2
        + mL * ((2 * rho) ** 2 + lm ** 2),
        "hip": IT + mT * (rho ** 2 + d ** 2) + mL * ((2 * rho) ** 2 + (leq - lm) ** 2),
        "swing": mL * (l0 - lm) ** 2,
    }


def _kd(kp, inertia, zeta):
    return 2.0 * zeta * math.sqrt(kp * inertia)


def default_gains(params, control=None):
    """Engine gains for the extended model.

    Parameters
    ----------
    params : ModelParams
    control : None, bool or dict
        ``None``/``False``: passive (only the swing-hip PD, K_P = 400 N m/rad).
        ``True`` or a dict: active stance control, K_P 150 (stance ankle),
        300 (stance hip), 500 (swing hip) N m/rad unless overridden by the
        keys ``kp_ankle``, ``kp_hip``, ``kp_swing``; a dict with
        ``"active": False`` keeps the stance joints passive (to change only
        the swing gain). ``kd_ankle``, ``kd_hip``, ``kd_swing`` override the
        K_D, which otherwise follow from damping ratio ``zeta`` (default 0.1)
        on :func:`upright_inertias`. ``"swing_pd_double_support": True``
        keeps the swing-hip PD on through double support (default off);
        ``clearance`` is the released foot's clearance h_c (m, default 1 mm);
        a dict with only these two keys stays passive.
    """
    if isinstance(control, bool):
        control = {"active": control}
    ctl = validation.gains("extended", control, CONTROL_KEYS, extra_flags=CONTROL_FLAGS)
    ds_pd = bool(ctl.pop("swing_pd_double_support", False))
    clearance = {"clearance": ctl.pop("clearance")} if "clearance" in ctl else {}
    active = bool(ctl) and ctl.pop("active", True)
    zeta = ctl.pop("zeta", 0.1)
    J = upright_inertias(params)
    kp = {"kp_ankle": 0.0, "kp_hip": 0.0, "kp_swing": SWING_KP}
    if active:
        kp.update(ACTIVE_GAINS)
    for key in ("kp_ankle", "kp_hip", "kp_swing"):
        if key in ctl:
            kp[key] = ctl.pop(key)
    kd = {"kd_ankle": _kd(kp["kp_ankle"], J["ankle"], zeta),
          "kd_hip": _kd(kp["kp_hip"], J["hip"], zeta),
          "kd_swing": _kd(kp["kp_swing"], J["swing"], zeta)}
    for key in ("kd_ankle", "kd_hip", "kd_swing"):
        if key in ctl:
            kd[key] = ctl.pop(key)
    if ctl:
        raise ValueError(f"unknown extended-model control keys {sorted(ctl)}")
    return {"kp_ankle": kp["kp_ankle"], "kd_ankle": kd["kd_ankle"],
            "kp_stance": kp["kp_hip"], "kd_stance": kd["kd_hip"],
            "kp_swing": kp["kp_swing"], "kd_swing": kd["kd_swing"],
            "swing_pd_ds": 1.0 if ds_pd else 0.0, **clearance}


def from_fixed_hip(x5, params, omega, p):
    """Map a fixed-hip section state [l, th, l_dot, th_dot, l_sw] to this model's.

    Stance hip at the locked posture (th_h_st = 0); swing leg vertical
    (gamma = 0) for the LEVEL variant, parallel to the stance leg
    (th_h_sw = 0) for LOCKED; swing leg rate from the massless-leg rule F = 0.
    """
    l, th, ld, thd, lsw = (float(v) for v in x5)
    phi_sw = params.swing_fraction / 2  # the swing leg is at mid-swing at the section
    ln, lnd = neutral_length(phi_sw, p)
    b = p[P_B]
    lswd = lnd + (p[P_K] / b * (ln - lsw) if b > 0 else 0.0)
    # the leg mass stretches the swing spring by m_L g / k (static)
    lsw = lsw + params.leg_mass_fraction * params.mass * GRAVITY / params.stiffness
    if p[P_VARIANT] == LOCKED:
        return np.array([l, th, 0.0, lsw, 0.0, ld, thd, 0.0, lswd, 0.0])
    beta, betad = -th, -thd
    return np.array([l, th, 0.0, lsw, beta, ld, thd, 0.0, lswd, betad])


_SEEDS: dict = {}
"""Converged section states per (params, packed parameters without T):
``key -> list of (omega, state)``; :func:`initial_state` continues from the
nearest one."""

_NO_SEED: set = set()
"""Keys for which no seed orbit was found."""
_DEAD: dict = {}
"""Frequencies where the continuation lost the branch, per key (not retried)."""

SEED_FACTORS = (1.4, 1.3, 1.5, 1.2, 1.6, 1.1, 1.7, 1.0, 1.8)
"""Where seeds are tried, in units of the paper's omega_n + omega_p."""


def _ctx(params, omega, p):
    MapContext = shooting("MapContext")

    q = np.array(p, dtype=float)
    q[P_T] = 2.0 * math.pi / omega
    model = locked_model() if p[P_VARIANT] == LOCKED else _specialised()
    return MapContext(model=model, params=params, omega=omega, p=q)


def _specialised():
    """``get_model("extended")``: MODEL with the cached specialised integrators attached."""
    from . import get_model

    return get_model("extended")


def locked_model():
    """:data:`MODEL_LOCKED` with the specialised (disk-cached) integrators attached."""
    import dataclasses

    m = _specialised()
    return dataclasses.replace(MODEL_LOCKED, integrate=m.integrate,
                               integrate_variational=m.integrate_variational,
                               guards_along=m.guards_along)


def _solve_at(params, omega, p, guess, settle_first=0):
    """Newton shooting at ``omega`` from ``guess`` (after ``settle_first`` map
    iterations); the state or ``None``."""
    newton, settle = shooting("newton"), shooting("settle")

    ctx = _ctx(params, omega, p)
    x0 = np.asarray(guess, dtype=float)
    if settle_first:
        x0, _ = settle(ctx, x0, settle_first)
    x, res, status, it, J = newton(ctx, x0)
    return x if status == st.OK else None


def _seed(params, p):
    """A first orbit, tried at the omegas of :data:`SEED_FACTORS`.

    1. the fixed-hip cycle mapped by :func:`from_fixed_hip`, iterated 20
       times and then Newton; 2. Newton straight from the mapped state;
    3. if both fail at every omega: homotopy in the leg mass, from 2 % of m
       per leg (nearly the massless-leg cycle) up to ``leg_mass_fraction``
       (steps halved on failure), at the same omegas.
    """
    periodic_orbit = shooting("periodic_orbit")

    base = params.natural_frequency + params.pendulum_frequency
    mapped = []
    for c in SEED_FACTORS:
        om = c * base
        try:
            r = periodic_orbit(params, "fixed_hip", om, multipliers=False)
        except Exception:  # pragma: no cover
            continue
        if not r.exists:
            continue
        mapped.append((om, r.state))
        x0 = from_fixed_hip(r.state, params, om, p)
        # iterating first helps when the mapped state is far (hip rates):
        # benchmark 4 + 35 maps instead of 29 slow Newton iterations
        x = _solve_at(params, om, p, x0, settle_first=20)
        if x is None:
            x = _solve_at(params, om, p, x0)
        if x is not None:
            return om, x
    f_target = params.leg_mass_fraction
    for om, xfh in mapped:
        x = _leg_mass_homotopy(params, om, p, xfh, f_target)
        if x is not None:
            return om, x
    return None


def _leg_mass_homotopy(params, omega, p, x_fixed_hip, f_target, f0=0.02):
    """Continue the cycle in the leg-mass fraction from ``f0`` to ``f_target``."""
    if f_target <= f0:
        return None
    q = np.array(p, dtype=float)

    def at(f, guess, first):
        q[P_MLEG] = f
        pf = params.replace(leg_mass_fraction=f)
        if first:
            g0 = from_fixed_hip(x_fixed_hip, pf, omega, q)
            x1 = _solve_at(pf, omega, q, g0, settle_first=20)
            return x1 if x1 is not None else _solve_at(pf, omega, q, g0)
        return _solve_at(pf, omega, q, guess)

    x = at(f0, None, True)
    if x is None:
        return None
    f, h = f0, 0.03
    while f < f_target - 1e-12:
        fn = min(f_target, f + h)
        xn = at(fn, x, False)
        if xn is None:
            h *= 0.5
            if h < 0.004:
                return None
            continue
        f, x = fn, xn
        h = min(0.03, 2 * h)
    return x


def initial_state(params, omega, p, max_step=None):
    """A section state to start the orbit search from (a converged orbit when possible).

    The massive legs and free hips make the cycle differ much from the
    fixed-hip one (the pelvis rolls at ~3 rad/s at mid-swing, the swing leg's
    length lags its neutral length), so a mapped fixed-hip state converges
    only near some frequencies. This function therefore (1) finds a seed
    orbit once per parameter set (:func:`_seed`), (2) continues in omega from
    the nearest converged orbit stored so far to ``omega`` (steps up to
    ``max_step``, default 5 % of omega, halved on failure down to 0.5 %),
    storing every converged orbit. Where the branch is lost on the way
    (flight, ...) it returns the last converged state, so the caller's solve
    at ``omega`` reports the failure.
    """
    key = (params, tuple(np.delete(np.asarray(p, dtype=float), P_T)))
    seeds = _SEEDS.setdefault(key, [])
    dead = _DEAD.setdefault(key, [])
    if not seeds:
        s = None if key in _NO_SEED else _seed(params, p)
        if s is None:
            _NO_SEED.add(key)  # do not search again for every omega
            ln = neutral_length(params.swing_fraction / 2, p)[0]
            return np.array([params.equilibrium_length, 0.0, 0.0, ln, 0.0, 0, 0, 0, 0, 0.0])
        seeds.append(s)
    om0, x = min(seeds, key=lambda s: abs(s[0] - omega))
    for d in dead:  # the branch was already lost between om0 and omega
        if (d - om0) * (omega - om0) > 0 and abs(d - om0) <= abs(omega - om0):
            return x.copy()
    h_max = 0.05 * omega if max_step is None else float(max_step)
    h = h_max
    while abs(omega - om0) > 1e-12:
        step = math.copysign(min(h, abs(omega - om0)), omega - om0)
        xn = _solve_at(params, om0 + step, p, x)
        if xn is None:
            h *= 0.5
            if h < 0.005 * omega:
                dead.append(om0 + step)
                break
            continue
        om0, x = om0 + step, xn
        seeds.append((om0, x))
        h = min(h_max, 2 * h)
    return x.copy()


STATE_NAMES = ("l_st", "theta_a", "theta_h_st", "l_sw", "theta_h_sw",
               "l_st_dot", "theta_a_dot", "theta_h_st_dot", "l_sw_dot", "theta_h_sw_dot")

MODEL = Model(
    name="extended", rhs=rhs, guards=guards, reset=reset, variant=LEVEL,
    state_names=STATE_NAMES, section_dim=10, initial_state=initial_state,
    kinematics=kinematics, default_gains=default_gains, energy=energy, points=points,
    forces=forces, tilt_name="theta_a",
    description="extended: free ankles and hips, torso+pelvis 70 %, leg point masses 15 % each",
    extra={"ground_forces": ground_forces, "solve": solve, "solve_reference": solve_reference,
           "rhs_reference": rhs_reference, "guards_reference": guards_reference,
           "reset_reference": reset_reference, "lift": lift, "impact": impact,
           "energy_terms": energy_terms, "upright_inertias": upright_inertias},
)

MODEL_LOCKED = Model(
    name="extended_locked", rhs=rhs, guards=guards, reset=reset, variant=LOCKED,
    state_names=STATE_NAMES, section_dim=10, initial_state=initial_state,
    kinematics=kinematics, default_gains=default_gains, energy=energy, points=points,
    forces=forces, tilt_name="theta_a",
    description="extended model whose hip PDs hold the hip joint angles at 0 (fixed-hip posture)",
    extra=MODEL.extra,
)
"""Same equations, PDs holding the hip joints at the fixed-hip posture (reduction
check); :func:`locked_model` gives it with the cached specialised integrators."""
