"""The linear lateral theory's equations, derived once from the Lagrangians of :mod:`frontal.dynamics.derive`.

The simple models' reference motion is the *upright bouncing gait*: the tilt
held at zero (theta = theta_dot = 0) while the legs bounce vertically under
the neutral-length clock. With the tilt held, both models reduce to the same
vertical spring-mass hopper (M11 = m and h1 = m g at theta = 0), so the
reference is one motion for both. The lateral theory is the first-order
(variational) dynamics of the full hybrid model about that reference:

* single support: dx/dt = f_ss(x), A_ss = df_ss/dx at theta = theta_dot = 0,
  with x = [l, theta, l_dot, theta_dot, l_sw];
* double support: A_ds = df_ds/dx at theta = 0 (the tilt is frozen);
* touchdown: guard = swing-foot height, whose tilt derivative (-2 rho for the
  fixed hip, +2 rho for the fixed ankle) makes touchdown timing depend on the
  tilt; the plastic impact kills theta_dot and moves (M12/M11) theta_dot into
  l_dot (the plastic impact of chapter *Models*);
* liftoff: guard = trailing-leg force; then the mirror (x -> -x, legs swap).

The jumps enter through saltation matrices built from these pieces
(:mod:`frontal.analysis.linear`). ``python -m frontal.analysis.derive_linear`` writes the
compiled form, ``frontal/analysis/_linear_eom.py``; a test checks that the committed
file equals a fresh derivation.

Symbols: ``ln, lnd`` neutral length and rate of the stance (trailing) leg,
``ln2, lnd2`` of the swing (leading) leg, ``kb`` = k/b (0 without damping,
then a massless swing leg follows its neutral length), ``kp, kd`` the
optional stance PD gains.
"""
from __future__ import annotations

import sympy as sp

from ..dynamics.derive import geometry, lagrangian_terms, l, ld, lsw, th, thd

ln, lnd, ln2, lnd2 = sp.symbols("ln lnd ln2 lnd2", real=True)
k, b, kb, kp, kd = sp.symbols("k b kb kp kd", nonnegative=True)

ARGS = ["l", "ld", "lsw", "ln", "lnd", "ln2", "lnd2", "m", "g", "rho", "d", "I", "k", "b",
        "kb", "kp", "kd"]
"""Argument order of every generated function (then the output array)."""

MODELS = ("fixed_hip", "fixed_ankle")


def linear_terms(model: str) -> dict:
    """Sympy expressions of the linear theory for ``model``.

    Returns a dict with ``A_ss``, ``A_ds`` (5 x 5), ``f_ss``, ``f_ds`` (5,),
    the touchdown and liftoff guard gradients ``g_td``, ``g_lo`` (5,), the
    touchdown reset's Jacobian ``R_td`` (5 x 5), the reference
    accelerations ``acc_ss``, ``acc_ds`` (tilt held at zero) and the
    reference touchdown guard ``td_ref`` (swing-foot height at theta = 0),
    all evaluated on the upright reference (theta = theta_dot = 0).
    """
    if model not in MODELS:
        raise ValueError(f"model must be one of {MODELS}, got {model!r}")
    M, h, _, _ = lagrangian_terms(model)
    _, foot = geometry(model)
    x = sp.Matrix([l, th, ld, thd, lsw])
    F = k * (ln - l) + b * (lnd - ld)                # stance leg force (N)
    F2 = k * (ln2 - lsw) + b * (lnd2 - ld)           # leading leg force in double support
    tau = -kp * th - kd * thd                        # optional stance PD (0 = passive)
    acc = M.LUsolve(sp.Matrix([F, tau]) - h)
    sw_rate = lnd2 + kb * (ln2 - lsw)                # massless swing leg, F = 0
    f_ss = sp.Matrix([ld, thd, acc[0], acc[1], sw_rate])
    h_ds = h.subs(thd, 0)
    f_ds = sp.Matrix([ld, 0, (F + F2 - h_ds[0]) / M[0, 0], 0, ld])
    upright = {th: 0, thd: 0}

    def at0(e):
        return sp.simplify(e.subs(upright))

    g_td = sp.Matrix([foot[1]]).jacobian(x)
    R = sp.Matrix([l, th, ld + M[0, 1] / M[0, 0] * thd, 0, lsw])
    g_lo = sp.Matrix([F]).jacobian(x)
    return {
        "A_ss": at0(f_ss.jacobian(x)), "f_ss": at0(f_ss),
        "A_ds": at0(f_ds.jacobian(x)), "f_ds": at0(f_ds),
        "g_td": at0(g_td), "R_td": at0(R.jacobian(x)), "g_lo": at0(g_lo),
        "acc_ss": at0((F - h[0]) / M[0, 0]), "acc_ds": at0((F + F2 - h[0]) / M[0, 0]),
        "td_ref": at0(foot[1]),
    }


def _emit_body(name, args, exprs):
    """Python source for a numba function writing ``exprs`` into ``out`` (after CSE)."""
    repl, red = sp.cse(list(exprs), symbols=sp.numbered_symbols("x"))
    lines = ["@njit(cache=True, fastmath=False)", f"def {name}({', '.join(args)}, out):"]
    for s, ex in repl:
        lines.append(f"    {s} = {sp.pycode(ex, fully_qualified_modules=False)}")
    for i, ex in enumerate(red):
        if ex != 0:
            lines.append(f"    out[{i}] = {sp.pycode(ex, fully_qualified_modules=False)}")
        else:
            lines.append(f"    out[{i}] = 0.0")
    return "\n".join(lines)


OUTPUTS = ("A_ss", "f_ss", "A_ds", "f_ds", "g_td", "R_td", "g_lo", "acc_ss", "acc_ds", "td_ref")

ARGS_TILTED = ["l", "th", "ld", "thd", "lsw", "m", "g", "rho", "d", "I"]
"""Argument order of the touchdown terms at a tilted state (then the output array)."""

TILTED_OUTPUTS = ("g_td_tilted", "R_td_tilted")


def tilted_touchdown_terms(model: str) -> dict:
    """The touchdown guard's gradient and the impact's Jacobian at any state, tilt included.

    The linear theory about a swaying reference (:mod:`frontal.analysis.linear_sway`)
    meets touchdown at the reference's tilt theta_td and tilt rate, not at zero:
    ``g_td_tilted`` (5,) is the gradient of the swing foot's height and
    ``R_td_tilted`` (5 x 5) the Jacobian of the plastic impact
    [l, theta, l_dot + (M12/M11) theta_dot, 0, l_sw] there. At zero tilt they
    equal ``g_td`` and ``R_td`` of :func:`linear_terms`.
    """
    if model not in MODELS:
        raise ValueError(f"model must be one of {MODELS}, got {model!r}")
    M, _, _, _ = lagrangian_terms(model)
    _, foot = geometry(model)
    x = sp.Matrix([l, th, ld, thd, lsw])
    R = sp.Matrix([l, th, ld + M[0, 1] / M[0, 0] * thd, 0, lsw])
    return {"g_td_tilted": sp.simplify(sp.Matrix([foot[1]]).jacobian(x)),
            "R_td_tilted": sp.simplify(R.jacobian(x))}


def generate() -> str:
    """The source of ``frontal/analysis/_linear_eom.py``."""
    chunks = [
        '"""Generated by ``python -m frontal.analysis.derive_linear``: do not edit by hand.',
        "",
        "Each function fills ``out`` (row-major for matrices); see frontal.analysis.derive_linear.",
        '"""',
        "from math import cos, sin  # noqa: F401",
        "",
        "from ..dynamics._jit import njit",
        "",
    ]
    chunks = ["\n".join(chunks)]
    for model in MODELS:
        terms = linear_terms(model)
        for name in OUTPUTS:
            e = terms[name]
            exprs = list(e) if isinstance(e, sp.MatrixBase) else [e]
            chunks.append(_emit_body(f"{model}_{name}", ARGS, exprs))
        tilted = tilted_touchdown_terms(model)
        for name in TILTED_OUTPUTS:
            chunks.append(_emit_body(f"{model}_{name}", ARGS_TILTED, list(tilted[name])))
    return "\n\n\n".join(chunks) + "\n"


if __name__ == "__main__":  # pragma: no cover
    from pathlib import Path

    out = Path(__file__).parent / "_linear_eom.py"
    out.write_text(generate())
    print(f"wrote {out}")
