"""Equations of motion of the extended model (paper Fig. 1c), derived once with sympy.

Bodies (book/conventions.md, "Extended")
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

Generalised forces (applied in :mod:`frontal.models.extended`): the leg force
F_i acts on l_i (it pushes hip and leg mass apart, whether or not the foot
is down); ankle and hip torques act on ta, t1, t2 directly, because ta is the
stance leg's absolute angle and t1, t2 are relative (joint) angles.

The contacts are holonomic constraints foot_i(q) = const, enforced with
multipliers (the ground reaction forces):
[M J^T; J 0][qdd; -lambda] = [Q - h; -Jdot qd].

``python -m frontal.derive_extended`` writes ``frontal/models/_eom_extended.py``.
"""
from __future__ import annotations

import sympy as sp

from .derive import _emit as _emit_raw


def _emit(name, args, exprs):
    """:func:`frontal.derive._emit` with integer constants written as floats.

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


def generate() -> str:
    """The source of ``frontal/models/_eom_extended.py``."""
    G = geometry()
    M, h, T, V = lagrangian_terms()
    kin_args = Q_ARGS + ["rho", "d", "lm"]
    dyn_args = Q_ARGS + QD_ARGS + ["mT", "mL", "IT", "g", "rho", "d", "lm"]
    # torso position and velocity with the stance foot pinned at the origin:
    # (x, y) = torso - foot1 evaluated at x = y = 0 (translation invariance)
    rel = G["torso"] - G["foot1"]
    rel_v = rel.jacobian(Q7) * QD7
    chunks = [
        '"""Generated by ``python -m frontal.derive_extended``: do not edit by hand."""',
        "from math import cos, sin  # noqa: F401",
        "",
        "from numba import njit",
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
    body = "\n\n".join(c for c in chunks if c != "")
    # the emitted functions take every argument; unused ones are harmless
    return body + "\n"


if __name__ == "__main__":  # pragma: no cover
    from pathlib import Path

    out = Path(__file__).parent / "models" / "_eom_extended.py"
    out.write_text(generate())
    print(f"wrote {out}")
