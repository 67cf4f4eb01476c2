"""The hybrid integrator: adaptive Dormand-Prince 5(4) with event location.

This module knows nothing about legs. A model (see :mod:`frontal.dynamics.models.base`)
hands it three compiled functions,

``rhs(phase, t, y, psi, p, dy)``
    fills ``dy`` with dy/dt in the continuous phase ``phase``;
``guards(phase, t, y, psi, p, g)``
    fills ``g``; a guard fires when its value falls from >= 0 to < 0;
``reset(phase, k, t, y, psi, p)``
    applies guard ``k``'s jump to ``y`` in place and returns
    ``(new_phase, kind, status)``: ``kind`` 1 = touchdown, 2 = stance switch
    (the mirror: the clock offset ``psi`` advances by 1/2), 0 = other;
    ``status`` > 0 ends the run with that reason (see :mod:`frontal.dynamics.status`).

The step-size control and the dense output are those of Dormand & Prince
(1980) as used by ``scipy.integrate.RK45``; events are located on the
dense output by the Illinois method (safeguarded by bisection), so the flow map is smooth in the
initial state (needed for finite-difference Jacobians).

The right-hand side depends on time through the neutral-length clocks of
:mod:`frontal.dynamics.gait` (offsets ``psi`` and ``psi + 1/2``, a set the
mirror leaves unchanged), whose profile has breakpoints where a higher
derivative jumps. A step straddling one loses the method's order, so steps are
clipped to end exactly on each breakpoint (:func:`~frontal.dynamics.gait.next_breakpoint`).
The right-hand side itself is continuous there, so the last stage of the
clipped step still serves as the first of the next (FSAL).
"""
from __future__ import annotations

import numpy as np
from numba import njit

from . import status as st
from .gait import next_breakpoint

_C = np.array([0.0, 1 / 5, 3 / 10, 4 / 5, 8 / 9, 1.0])
_A = np.array([
    [0, 0, 0, 0, 0],
    [1 / 5, 0, 0, 0, 0],
    [3 / 40, 9 / 40, 0, 0, 0],
    [44 / 45, -56 / 15, 32 / 9, 0, 0],
    [19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729, 0],
    [9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656],
], dtype=np.float64)
_B = np.array([35 / 384, 0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84])
_E = np.array([-71 / 57600, 0, 71 / 16695, -71 / 1920, 17253 / 339200, -22 / 525, 1 / 40])
_P = np.array([
    [1, -8048581381 / 2820520608, 8663915743 / 2820520608, -12715105075 / 11282082432],
    [0, 0, 0, 0],
    [0, 131558114200 / 32700410799, -68118460800 / 10900136933, 87487479700 / 32700410799],
    [0, -1754552775 / 470086768, 14199869525 / 1410260304, -10690763975 / 1880347072],
    [0, 127303824393 / 49829197408, -318862633887 / 49829197408, 701980252875 / 199316789632],
    [0, -282668133 / 205662961, 2019193451 / 616988883, -1453857185 / 822651844],
    [0, 40617522 / 29380423, -110615467 / 29380423, 69997945 / 29380423],
], dtype=np.float64)

MAX_GUARDS = 4


@njit(cache=True)
def _dense(y_old, h, K, P, x, out):
    """Dense output y(t_old + x h) from the stages ``K`` (7 x n)."""
    n = y_old.shape[0]
    x2 = x * x
    x3 = x2 * x
    x4 = x3 * x
    for i in range(n):
        acc = 0.0
        for j in range(7):
            kj = K[j, i]
            acc += kj * (P[j, 0] * x + P[j, 1] * x2 + P[j, 2] * x3 + P[j, 3] * x4)
        out[i] = y_old[i] + h * acc


@njit  # not cached: numba cannot cache functions taking functions (see below)
def integrate(rhs, guards, reset, y0, phase0, psi0, p, t0, t1, rtol, atol,
              max_touchdowns, record, max_steps):
    """Integrate the hybrid system from ``t0`` to ``t1``.

    Returns
    -------
    y, t, phase, psi, status, n_touchdown, n_switch, nfev, rec_t, rec_y, rec_phase,
    rec_psi, n_rec, ev_t, ev_kind, n_ev
        ``rec_*`` hold every accepted step (and both sides of every event)
        when ``record`` is true.
    """
    C = _C
    A = _A
    B = _B
    E = _E
    P = _P
    n = y0.shape[0]
    nerr = n  # components under error control
    y = y0.copy()
    t = t0
    phase = phase0
    psi = psi0
    K = np.zeros((7, n))
    ytmp = np.zeros(n)
    ynew = np.zeros(n)
    yd = np.zeros(n)
    g_old = np.zeros(MAX_GUARDS)
    g_new = np.zeros(MAX_GUARDS)
    g_tmp = np.zeros(MAX_GUARDS)
    nrec = max_steps + 64 if record else 1
    rec_t = np.zeros(nrec)
    rec_y = np.zeros((nrec, n))
    rec_phase = np.zeros(nrec, dtype=np.int64)
    rec_psi = np.zeros(nrec)
    ev_t = np.zeros(512)
    ev_kind = np.zeros(512, dtype=np.int64)
    n_ev = 0
    n_rec = 0
    if record:
        rec_t[0] = t
        rec_y[0] = y
        rec_phase[0] = phase
        rec_psi[0] = psi
        n_rec = 1
    nfev = 0
    n_td = 0
    n_sw = 0
    status = 0
    # initial step size (Hairer's rule, simplified)
    rhs(phase, t, y, psi, p, K[0])
    nfev += 1
    span = t1 - t0
    h = min(span, 1e-3)
    guards(phase, t, y, psi, p, g_old)
    for i in range(MAX_GUARDS):
        if g_old[i] < 0.0:
            g_old[i] = 0.0  # a guard starting at its boundary is armed
    t_bp = next_breakpoint(t, psi, p)
    t_last_bp = t1 - 1e-12 * max(1.0, abs(t1))  # a breakpoint past this is t1 itself
    steps = 0
    while t < t1 and status == 0:
        if steps >= max_steps:
            status = st.MAX_STEPS
            break
        if h > t1 - t:
            h = t1 - t
        if h < 1e-14 * max(1.0, abs(t)):
            status = st.STEP_TOO_SMALL
            break
        # a step ends exactly on the next breakpoint of the clocks
        h_free = h
        t_new = t + h
        clipped = t_bp < t_last_bp and t_new >= t_bp
        if clipped:
            h = t_bp - t
            t_new = t_bp
        # --- one Dormand-Prince step (FSAL: K[0] holds f(t, y)) ---
        for s in range(1, 6):
            for i in range(n):
                acc = 0.0
                for j in range(s):
                    acc += A[s, j] * K[j, i]
                ytmp[i] = y[i] + h * acc
            rhs(phase, t + C[s] * h, ytmp, psi, p, K[s])
        for i in range(n):
            acc = 0.0
            for j in range(6):
                acc += B[j] * K[j, i]
            ynew[i] = y[i] + h * acc
        rhs(phase, t_new, ynew, psi, p, K[6])
        nfev += 6
        err = 0.0
        for i in range(nerr):
            acc = 0.0
            for j in range(7):
                acc += E[j] * K[j, i]
            sc = atol + rtol * max(abs(y[i]), abs(ynew[i]))
            e = h * acc / sc
            err += e * e
        err = np.sqrt(err / nerr)
        if not np.isfinite(err):
            h *= 0.2
            steps += 1
            continue
        if err > 1.0:
            h *= max(0.2, 0.9 * err ** -0.2)
            steps += 1
            continue
        steps += 1
        # --- accepted: look for guard crossings inside the step ---
        guards(phase, t_new, ynew, psi, p, g_new)
        first = -1
        x_first = 2.0
        for k in range(MAX_GUARDS):
            if g_old[k] >= 0.0 and g_new[k] < 0.0:
                # Illinois false position on x in [0, 1], with a bisection
                # every third iteration so the bracket always shrinks
                a = 0.0
                fa = g_old[k]
                b = 1.0
                fb = g_new[k]
                side = 0
                for it in range(200):
                    if it % 3 == 2:
                        xr = 0.5 * (a + b)
                        bis = True
                    else:
                        xr = (a * fb - b * fa) / (fb - fa)
                        bis = False
                    _dense(y, h, K, P, xr, yd)
                    guards(phase, t + xr * h, yd, psi, p, g_tmp)
                    fr = g_tmp[k]
                    if fr < 0.0:
                        b = xr
                        fb = fr
                        if side == -1 and not bis:
                            fa *= 0.5
                        side = -1
                    else:
                        a = xr
                        fa = fr
                        if side == 1 and not bis:
                            fb *= 0.5
                        side = 1
                    if fr == 0.0:
                        b = xr  # landed on the boundary itself
                        break
                    if (b - a) * h < 1e-14:
                        break
                xr = b  # the first point past the boundary
                if xr < x_first:
                    x_first = xr
                    first = k
        if first >= 0:
            t_ev = t + x_first * h
            _dense(y, h, K, P, x_first, yd)
            y[:] = yd
            t = t_ev
            if record and n_rec < nrec:
                rec_t[n_rec] = t
                rec_y[n_rec] = y
                rec_phase[n_rec] = phase
                rec_psi[n_rec] = psi
                n_rec += 1
            new_phase, kind, status = reset(phase, first, t, y, psi, p)
            if n_ev < 512:
                ev_t[n_ev] = t
                ev_kind[n_ev] = kind if status == 0 else -status
                n_ev += 1
            if status != 0:
                break
            phase = new_phase
            if kind == 1:
                n_td += 1
                if n_td > max_touchdowns:
                    status = st.EARLY_TOUCHDOWN
            elif kind == 2:
                n_sw += 1
                psi += 0.5
                if psi >= 1.0:
                    psi -= 1.0
            if record and n_rec < nrec:
                rec_t[n_rec] = t
                rec_y[n_rec] = y
                rec_phase[n_rec] = phase
                rec_psi[n_rec] = psi
                n_rec += 1
            rhs(phase, t, y, psi, p, K[0])
            nfev += 1
            guards(phase, t, y, psi, p, g_old)
            for i in range(MAX_GUARDS):
                if g_old[i] < 0.0:
                    g_old[i] = 0.0
            t_bp = next_breakpoint(t, psi, p)
            clipped = False
        else:
            t = t_new
            if clipped:
                t_bp = next_breakpoint(t, psi, p)
            y[:] = ynew
            for i in range(n):
                K[0, i] = K[6, i]
            for i in range(MAX_GUARDS):
                g_old[i] = g_new[i]
            if record and n_rec < nrec:
                rec_t[n_rec] = t
                rec_y[n_rec] = y
                rec_phase[n_rec] = phase
                rec_psi[n_rec] = psi
                n_rec += 1
        fac = 10.0 if err == 0.0 else min(10.0, max(0.2, 0.9 * err ** -0.2))
        h *= fac
        if clipped and h < h_free:
            h = h_free  # the clip, not the error, set the last step
    return (y, t, phase, psi, status, n_td, n_sw, nfev, rec_t, rec_y, rec_phase, rec_psi,
            n_rec, ev_t, ev_kind, n_ev)



@njit  # not cached: numba cannot cache functions taking functions (see below)
def guards_along(guards, rec_t, rec_y, rec_phase, rec_psi, n_rec, p):
    """The guards at the first ``n_rec`` recorded points of a run, an ``(n_rec, 4)`` array.

    ``rec_*`` and ``n_rec`` are the record :func:`integrate` returns; row ``i``
    holds the guard values at recorded point ``i`` (its phase, time, state and
    clock offset), exactly as the engine evaluates them.
    """
    G = np.empty((n_rec, MAX_GUARDS))
    for i in range(n_rec):
        guards(rec_phase[i], rec_t[i], rec_y[i], rec_psi[i], p, G[i])
    return G

# ---------------------------------------------------------------------------
# Specialisation. numba cannot cache a function that takes other compiled
# functions as arguments, so ``integrate`` above would be recompiled in every
# process (about 10 s). For each model module we therefore generate a copy of
# it in which rhs/guards/reset are module globals; that copy is cached on disk.
# A module that defines ``jac`` (exact df/dy) gets the variational right-hand
# side that calls it; the others the forward-difference one.
# ``python -m frontal.dynamics.engine`` rewrites the copies; a test checks they are current.
# ---------------------------------------------------------------------------
SPECIALISED = {"rigid": "frontal/dynamics/models/_engine_rigid.py",
               "extended": "frontal/dynamics/models/_engine_extended.py"}


def _bind(src: str, calls: dict, name: str | None = None) -> str:
    """Drop the leading function-valued parameters and rename the calls."""
    import re

    src = src.replace("@njit  # not cached: numba cannot cache functions taking functions "
                      "(see below)", "@njit(cache=True)")
    src = re.sub(r"def (\w+)\((?:(?:rhs|jac|guards|reset), )+",
                 lambda m: f"def {name or m.group(1)}(", src, count=1)
    for old, new in calls.items():
        src = re.sub(rf"\b{old}\(", f"{new}(", src)
    return src


def specialised_source(model_module: str) -> str:
    """Source of ``integrate`` (its variational twin and ``guards_along``) bound to a model module.

    A module that defines ``jac`` (the exact df/dy) gets
    :func:`~frontal.dynamics.variational.var_rhs_exact` as its ``var_rhs``; the others
    the forward-difference :func:`~frontal.dynamics.variational.var_rhs`.
    """
    import ast
    import inspect
    from pathlib import Path

    from . import variational as var

    tree = ast.parse((Path(__file__).parent / "models" / f"{model_module}.py").read_text())
    exact = any(isinstance(node, ast.FunctionDef) and node.name == "jac" for node in tree.body)
    plain = {"rhs": "_rhs", "guards": "_guards", "reset": "_reset"}
    if exact:
        var_rhs = _bind(inspect.getsource(var.var_rhs_exact), {**plain, "jac": "_jac"},
                        name="var_rhs")
        imports = (f"from ..variational import H_REL, _dim\n"
                   f"from .{model_module} import guards as _guards, jac as _jac, "
                   "reset as _reset, rhs as _rhs\n\n")
    else:
        var_rhs = _bind(inspect.getsource(var.var_rhs), plain)
        imports = (f"from ..variational import H_FWD, H_REL, _dim\n"
                   f"from .{model_module} import guards as _guards, reset as _reset, "
                   "rhs as _rhs\n\n")
    chunks = [
        '"""Generated by ``python -m frontal.dynamics.engine`` from frontal/dynamics/engine.py and\n'
        'frontal/dynamics/variational.py: do not edit."""\n'
        "import numpy as np\n"
        "from numba import njit\n\n"
        "from .. import status as st\n"
        "from ..engine import MAX_GUARDS, _A, _B, _C, _E, _P, _dense\n"
        "from ..gait import next_breakpoint\n" + imports,
        _bind(inspect.getsource(integrate), plain),
        var_rhs,
        _bind(inspect.getsource(var.var_guards), plain),
        _bind(inspect.getsource(var.var_reset), plain),
        # the sensitivities ride along: error control on the state only
        _bind(inspect.getsource(integrate),
              {"rhs": "var_rhs", "guards": "var_guards", "reset": "var_reset"},
              name="integrate_variational").replace(
                  "nerr = n  # components under error control", "nerr = _dim(n)"),
    ]
    # the guards along a recorded run (event margins)
    chunks.append(_bind(inspect.getsource(guards_along), plain))
    return "\n\n".join(chunks)


if __name__ == "__main__":  # pragma: no cover
    from pathlib import Path

    root = Path(__file__).resolve().parents[2]
    for mod, path in SPECIALISED.items():
        (root / path).write_text(specialised_source(mod))
        print(f"wrote {path}")
