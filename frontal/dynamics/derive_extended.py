"""Equations of motion of the extended model (paper Fig. 1c), derived once with sympy.

Bodies (book/conventions.md, "The three models")
    * torso + pelvis: one rigid body, mass ``mT`` at the torso point, roll
      inertia ``IT`` about it; the pelvis is a bar of half width ``rho`` whose
      centre sits ``d`` below the torso point along the pelvis normal;
    * each leg: a point mass ``mL`` at distance ``lm`` from its (massless,
      point) foot, on the leg axis, i.e. *below* the spring-damper, which acts
      between the hip joint and the leg mass; the segment foot-mass is rigid.

Generalised coordinates (the paper's ``q``, 7 DoF in flight)
    q = [x, y, l1, ta, t1, l2, t2]
    x, y
        torso position;
    l1 = l_st, l2 = l_sw
        hip-to-foot lengths of the stance and swing legs;
    ta = theta_a,st
        stance-leg tilt from vertical, positive towards +x (as the fixed-hip
        model's theta);
    t1 = theta_h,st, t2 = theta_h,sw
        hip angles, measured from the locked 90 deg posture of the fixed-hip
        model, so that the pelvis angle (anticlockwise from +x) is
        beta = t1 - ta and every leg's tilt is ``theta_h - beta``.

    With t1 = t2 = 0 the geometry is the fixed-hip model's; with ta = 0 and
    t2 = beta it is the fixed-ankle model's (theta_h = t1 = beta).

Geometry: a = (cos b, sin b), n = (-sin b, cos b), b = t1 - ta;
pelvis centre C = (x, y) - d n; hips H1,2 = C -/+ rho a; leg i points from
its foot to its hip along e_i = (sin g_i, cos g_i) with g_1 = ta,
g_2 = t2 - b; foot_i = H_i - l_i e_i; leg mass_i = H_i - (l_i - lm) e_i.

Generalised forces (applied in :mod:`frontal.dynamics.models.extended`): the leg force
F_i acts on l_i (it pushes hip and leg mass apart, whether or not the foot
is down); ankle and hip torques act on ta, t1, t2 directly, because ta is the
stance leg's absolute angle and t1, t2 are relative (joint) angles.

The contacts are holonomic constraints foot_i(q) = const, enforced with
multipliers (the ground reaction forces):
[M J^T; J 0][qdd; -lambda] = [Q - h; -Jdot qd].

Reduced coordinates (the fast route of :mod:`frontal.dynamics.models.extended`): with
the stance foot pinned at the origin every point is a function of the five
coordinates z = [l1, ta, t1, l2, t2] alone. The Lagrangian in z gives the
5x5 mass matrix M_r(z) and bias h_r(z, zd) directly (M_r = Phi^T M Phi with
Phi = dq/dz; the stance-foot constraint is eliminated, not solved for), and
the generalised forces are Q[2:7] unchanged (x and y carry none). Double
support adds the leading foot's position constraint: its Jacobian J2_r (2x5)
and Jdot2_r zd. The ground forces follow from the total linear momentum
p = P_r(z) zd: lambda_1 + lambda_2 = dp/dt + (0, m g). :func:`solver_source`
emits an unrolled, allocation-free Cholesky solve of the 5x5 system for numba.
For the exact df/dy (:func:`frontal.dynamics.models.extended.jac`) the
first derivatives of these terms are emitted too, contracted with the
accelerations and the leading foot's force so that they stay small
(:func:`reduced_jacobian_terms`).

``python -m frontal.dynamics.derive_extended`` writes ``frontal/dynamics/models/_eom_extended.py``.
"""
from __future__ import annotations

import sympy as sp

from .derive import _emit as _emit_raw


def _emit(name, args, exprs):
    """:func:`frontal.dynamics.derive._emit` with integer constants written as floats.

    numba can index a returned tuple only when every entry has one type; an
    exact ``0`` entry of a mass matrix would otherwise be an int.
    """
    return _emit_raw(name, args, [sp.Float(e) if e.is_Number else e
                                  for e in (sp.sympify(v) for v in exprs)])

x, y, l1, ta, t1, l2, t2 = sp.symbols("x y l1 ta t1 l2 t2", real=True)
xd, yd, l1d, tad, t1d, l2d, t2d = sp.symbols("xd yd l1d tad t1d l2d t2d", real=True)
mT, mL, IT, g, rho, d, lm = sp.symbols("mT mL IT g rho d lm", positive=True)

Q7 = sp.Matrix([x, y, l1, ta, t1, l2, t2])
QD7 = sp.Matrix([xd, yd, l1d, tad, t1d, l2d, t2d])
Q_ARGS = ["l1", "ta", "t1", "l2", "t2"]
QD_ARGS = ["xd", "yd", "l1d", "tad", "t1d", "l2d", "t2d"]


def geometry():
    """Named points (sympy 2-vectors) and the pelvis angle as functions of q."""
    b = t1 - ta
    a = sp.Matrix([sp.cos(b), sp.sin(b)])
    n = sp.Matrix([-sp.sin(b), sp.cos(b)])
    T = sp.Matrix([x, y])
    C = T - d * n
    H1 = C - rho * a
    H2 = C + rho * a
    e1 = sp.Matrix([sp.sin(ta), sp.cos(ta)])
    gam = t2 - b
    e2 = sp.Matrix([sp.sin(gam), sp.cos(gam)])
    return {
        "torso": T, "hip1": H1, "hip2": H2,
        "foot1": H1 - l1 * e1, "foot2": H2 - l2 * e2,
        "mass1": H1 - (l1 - lm) * e1, "mass2": H2 - (l2 - lm) * e2,
        "beta": b, "gamma": gam,
    }


def _vel(r):
    return r.jacobian(Q7) * QD7


def lagrangian_terms():
    """Mass matrix M (7x7), bias h (M qdd + h = Q), kinetic T, gravity potential V."""
    G = geometry()
    vT, v1, v2 = _vel(G["torso"]), _vel(G["mass1"]), _vel(G["mass2"])
    bd = sp.diff(G["beta"], ta) * tad + sp.diff(G["beta"], t1) * t1d
    T = (sp.Rational(1, 2) * mT * (vT.T * vT)[0] + sp.Rational(1, 2) * IT * bd ** 2
         + sp.Rational(1, 2) * mL * ((v1.T * v1)[0] + (v2.T * v2)[0]))
    V = g * (mT * G["torso"][1] + mL * (G["mass1"][1] + G["mass2"][1]))
    M = sp.hessian(T, QD7).applyfunc(sp.expand).applyfunc(sp.trigsimp)
    L = T - V
    dLdqd = sp.Matrix([sp.diff(L, s) for s in QD7])
    h = dLdqd.jacobian(Q7) * QD7 - sp.Matrix([sp.diff(L, s) for s in Q7])
    return M, h, T, V


def constraint_terms(point):
    """Contact Jacobian J (2x7) of ``point`` and the term Jdot qd (2)."""
    r = geometry()[point]
    J = r.jacobian(Q7)
    Jdqd = (J * QD7).jacobian(Q7) * QD7
    return J, Jdqd


def momentum_terms():
    """Total linear momentum p = P(q) qd: the matrix P (2x7) and Pdot qd (2)."""
    G = geometry()
    P = (mT * G["torso"].jacobian(Q7) + mL * G["mass1"].jacobian(Q7)
         + mL * G["mass2"].jacobian(Q7))
    Pdqd = (P * QD7).jacobian(Q7) * QD7
    return P, Pdqd


Z5 = sp.Matrix([l1, ta, t1, l2, t2])
ZD5 = sp.Matrix([l1d, tad, t1d, l2d, t2d])


def pinned_geometry():
    """Named points as functions of z alone, stance foot (foot1) at the origin."""
    G = geometry()
    shift = {x: -(G["foot1"][0] - x), y: -(G["foot1"][1] - y)}
    out = {}
    for k in ("torso", "hip1", "hip2", "foot1", "foot2", "mass1", "mass2"):
        out[k] = G[k].subs(shift).applyfunc(sp.simplify)
    out["beta"] = G["beta"]
    return out


def _vel5(r):
    return r.jacobian(Z5) * ZD5


def reduced_terms():
    """Reduced mass matrix M_r (5x5), bias h_r (M_r zdd + h_r = Q[2:7]), P_r, Pdot_r zd,
    leading-foot position, Jacobian J2_r (2x5) and Jdot2_r zd."""
    G = pinned_geometry()
    vT, v1, v2 = _vel5(G["torso"]), _vel5(G["mass1"]), _vel5(G["mass2"])
    bd = tad * sp.diff(G["beta"], ta) + t1d * sp.diff(G["beta"], t1)
    T = (sp.Rational(1, 2) * mT * (vT.T * vT)[0] + sp.Rational(1, 2) * IT * bd ** 2
         + sp.Rational(1, 2) * mL * ((v1.T * v1)[0] + (v2.T * v2)[0]))
    V = g * (mT * G["torso"][1] + mL * (G["mass1"][1] + G["mass2"][1]))
    M = sp.hessian(T, ZD5).applyfunc(sp.expand).applyfunc(sp.trigsimp)
    L = T - V
    dLdzd = sp.Matrix([sp.diff(L, s_) for s_ in ZD5])
    h = dLdzd.jacobian(Z5) * ZD5 - sp.Matrix([sp.diff(L, s_) for s_ in Z5])
    P = (mT * G["torso"].jacobian(Z5) + mL * G["mass1"].jacobian(Z5)
         + mL * G["mass2"].jacobian(Z5))
    Pd = (P * ZD5).jacobian(Z5) * ZD5
    f2 = G["foot2"]
    J2 = f2.jacobian(Z5)
    J2d = (J2 * ZD5).jacobian(Z5) * ZD5
    return M, h, P, Pd, f2, J2, J2d


A5 = sp.Matrix(sp.symbols("a0:5", real=True))
MU2 = sp.Matrix(sp.symbols("mu0 mu1", real=True))


def reduced_jacobian_terms(M, h, J2, J2d):
    """First derivatives for the exact df/dy (:func:`frontal.dynamics.models.extended.jac`).

    With ``a`` standing for the accelerations zdd and ``mu`` for the leading
    foot's force (both held fixed while differentiating):
    ``D_z = d(M_r a + h_r)/dz``, ``D_zd = dh_r/dzd`` (5x5 each; the mass
    matrix depends on z only), ``F_z = d(J2_r^T mu)/dz`` (5x5),
    ``C_z = d(J2_r a + Jdot2_r zd)/dz`` and ``C_zd = d(Jdot2_r zd)/dzd`` (2x5 each).
    """
    Dz = (M * A5 + h).jacobian(Z5)
    Dzd = h.jacobian(ZD5)
    Fz = (J2.T * MU2).jacobian(Z5)
    c = J2 * A5 + J2d
    return Dz, Dzd, Fz, c.jacobian(Z5), J2d.jacobian(ZD5)


def solver_source(n=5, nc=2) -> str:
    """Unrolled Cholesky factorisation and solves of an ``n`` x ``n`` SPD system (numba, scalars only).

    ``chol{n}(a00, a01, ..., a{n-1}{n-1})`` (upper triangle, row by row)
    returns the factor L (lower, row by row: l00, l10, l11, ...) with the
    *reciprocal* diagonal; ``chol{n}_solve(L..., b0, ...)`` solves L L^T x = b.
    """
    up = [f"a{i}{j}" for i in range(n) for j in range(i, n)]
    lo = [f"l{i}{j}" for i in range(n) for j in range(i + 1)]
    lines = ["@njit(cache=True, fastmath=False)", f"def chol{n}({', '.join(up)}):"]
    for j in range(n):
        acc = " - ".join([f"a{j}{j}"] + [f"l{j}{k} * l{j}{k}" for k in range(j)])
        lines.append(f"    l{j}{j} = 1.0 / sqrt({acc})")
        for i in range(j + 1, n):
            acc = " - ".join([f"a{j}{i}"] + [f"l{i}{k} * l{j}{k}" for k in range(j)])
            lines.append(f"    l{i}{j} = ({acc}) * l{j}{j}")
    lines.append(f"    return {', '.join(lo)}")
    lines += ["", "", "@njit(cache=True, fastmath=False)",
              f"def chol{n}_solve({', '.join(lo + [f'b{i}' for i in range(n)])}):"]
    for i in range(n):  # forward: L w = b
        acc = " - ".join([f"b{i}"] + [f"l{i}{k} * w{k}" for k in range(i)])
        lines.append(f"    w{i} = ({acc}) * l{i}{i}")
    for i in reversed(range(n)):  # backward: L^T x = w
        acc = " - ".join([f"w{i}"] + [f"l{k}{i} * v{k}" for k in range(i + 1, n)])
        lines.append(f"    v{i} = ({acc}) * l{i}{i}")
    lines.append(f"    return {', '.join(f'v{i}' for i in range(n))}")
    return "\n".join(lines)


def generate() -> str:
    """The source of ``frontal/dynamics/models/_eom_extended.py``."""
    G = geometry()
    M, h, T, V = lagrangian_terms()
    kin_args = Q_ARGS + ["rho", "d", "lm"]
    dyn_args = Q_ARGS + QD_ARGS + ["mT", "mL", "IT", "g", "rho", "d", "lm"]
    # torso position and velocity with the stance foot pinned at the origin:
    # (x, y) = torso - foot1 evaluated at x = y = 0 (translation invariance)
    rel = G["torso"] - G["foot1"]
    rel_v = rel.jacobian(Q7) * QD7
    chunks = [
        '"""Generated by ``python -m frontal.dynamics.derive_extended``: do not edit by hand."""',
        "from math import cos, sin, sqrt  # noqa: F401",
        "",
        "from .._jit import njit",
        "",
        _emit("ext_torso_from_foot", Q_ARGS + QD_ARGS[2:] + ["rho", "d", "lm"],
              [rel[0], rel[1], rel_v[0], rel_v[1]]),
        _emit("ext_points", ["x", "y"] + kin_args,
              [G[k][i] for k in ("torso", "hip1", "hip2", "foot1", "foot2", "mass1", "mass2")
               for i in (0, 1)]),
        _emit("ext_mass_matrix", Q_ARGS + ["mT", "mL", "IT", "rho", "d", "lm"],
              [M[i, j] for i in range(7) for j in range(i, 7)]),
        _emit("ext_bias", dyn_args, list(h)),
    ]
    for i, foot in ((1, "foot1"), (2, "foot2")):
        J, Jd = constraint_terms(foot)
        chunks.append(_emit(f"ext_foot{i}_jacobian", dyn_args,
                            [J[r, c] for r in range(2) for c in range(7)] + list(Jd)))
        fpos = G[foot]
        chunks.append(_emit(f"ext_foot{i}_state", ["x", "y"] + dyn_args,
                            [fpos[0], fpos[1], (J * QD7)[0], (J * QD7)[1]]))
    P, Pd = momentum_terms()
    chunks.append(_emit("ext_momentum", dyn_args,
                        [P[r, c] for r in range(2) for c in range(7)] + list(Pd)))
    chunks.append(_emit("ext_energy", ["x", "y"] + dyn_args, [T, V]))
    # reduced coordinates (stance foot pinned): the fast route
    Mr, hr, Pr, Prd, f2, J2r, J2rd = reduced_terms()
    red_args = Q_ARGS + QD_ARGS[2:] + ["mT", "mL", "IT", "g", "rho", "d", "lm"]
    # mass matrix and bias in one function: they share the trigonometry
    chunks.append(_emit("ext_red_dynamics", red_args,
                        [Mr[i, j] for i in range(5) for j in range(i, 5)] + list(hr)))
    # their first derivatives (the exact df/dy), contracted with a = zdd and mu
    Dz, Dzd, Fz, Cz, Czd = reduced_jacobian_terms(Mr, hr, J2r, J2rd)
    acc_args = Q_ARGS + QD_ARGS[2:] + ["a0", "a1", "a2", "a3", "a4"]
    par_args = ["mT", "mL", "IT", "g", "rho", "d", "lm"]
    chunks.append(_emit("ext_red_dynamics_jac", acc_args + par_args,
                        [Dz[i, j] for i in range(5) for j in range(5)]
                        + [Dzd[i, j] for i in range(5) for j in range(5)]))
    chunks.append(_emit("ext_red_foot2_jac", acc_args + ["mu0", "mu1"] + par_args,
                        [Fz[i, j] for i in range(5) for j in range(5)]
                        + [Cz[r, j] for r in range(2) for j in range(5)]
                        + [Czd[r, j] for r in range(2) for j in range(5)]))
    chunks.append(_emit("ext_red_momentum", red_args,
                        [Pr[r, c] for r in range(2) for c in range(5)] + list(Prd)))
    chunks.append(_emit("ext_red_foot2", red_args,
                        [f2[0], f2[1]] + [J2r[r, c] for r in range(2) for c in range(5)]
                        + list(J2rd)))
    chunks.append(_emit("ext_red_foot2_height", Q_ARGS + ["rho", "d", "lm"], [f2[1]]))
    chunks.append(solver_source())
    body = "\n\n".join(c for c in chunks if c != "")
    # the emitted functions take every argument; unused ones are harmless
    return body + "\n"


if __name__ == "__main__":  # pragma: no cover
    from pathlib import Path

    out = Path(__file__).parent / "models" / "_eom_extended.py"
    out.write_text(generate())
    print(f"wrote {out}")
