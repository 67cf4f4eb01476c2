"""Event margins: how far each "not a walking cycle" condition is from switching.

Along a cycle every event condition of the hybrid model has a distance to
its boundary: the stance leg's force before touchdown (flight when it falls
to 0), the leading leg's force after touchdown, the trailing leg's force at a
dip in double support (a dip to 0 is an earlier liftoff), the time spent in
double support, the time left between liftoff and the Poincare section, the time
left between the released foot clearing h_c and the section, the swing foot's
height at the section and the tilt against the fall limit. A branch of
cycles that ends without a multiplier leaving the unit circle ends because
one of these margins reaches zero (a *grazing* edge); continuation watches
them to find where and why (:mod:`frontal.analysis.continuation`).

Margins are computed from one recorded half stride (the engine's step record,
which holds both sides of every event), with the model's own guard functions,
so they measure exactly the conditions the engine switches on. In the extended
model the leg forces are the feet's normal forces (the constraint multipliers).

Each cycle also reports its *scuff depth* (:func:`scuff_depth`): how far the
released foot dips below the ground between liftoff and clearing h_c, where
scuffing is ignored. It is not a margin (nothing switches there).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from ..dynamics._jit import njit

from ..dynamics import status as st
from ..dynamics.engine import guards_along


@dataclass(frozen=True)
class MarginSpec:
    """What a margin measures: its name, unit, the status it guards against and a label."""

    name: str
    unit: str
    status: int
    label: str


SPECS = (
    MarginSpec("stance_force_touchdown", "N", st.FLIGHT,
               "stance-leg force just before touchdown"),
    MarginSpec("stance_force_min", "N", st.FLIGHT,
               "smallest stance-leg force in single support"),
    MarginSpec("leading_force_touchdown", "N", st.NEGATIVE_TOUCHDOWN_FORCE,
               "leading-leg force just after touchdown"),
    MarginSpec("leading_force_min", "N", st.LEADING_LIFTOFF,
               "smallest leading-leg force in double support"),
    MarginSpec("trailing_force_dip", "N", st.EARLY_TOUCHDOWN,
               "trailing-leg force at its dip in double support, before the final descent "
               "to liftoff"),
    MarginSpec("double_support_time", "s", st.LEADING_LIFTOFF,
               "double-support time"),
    MarginSpec("liftoff_before_section", "s", st.NO_LIFTOFF,
               "time from liftoff to the Poincare section"),
    MarginSpec("swing_clearance", "m", st.SWING_FOOT_BELOW_GROUND,
               "swing-foot height at the Poincare section (mid-swing)"),
    MarginSpec("swing_dip", "m", st.NEGATIVE_TOUCHDOWN_FORCE,
               "swing-foot height at a dip during swing, before its final descent"),
    MarginSpec("clearance_before_section", "s", st.NOT_CLEARED,
               "time from the released foot clearing h_c to the Poincare section"),
    MarginSpec("tilt_margin", "rad", st.FALL,
               "fall limit minus the largest tilt"),
)
BY_NAME = {s.name: s for s in SPECS}
NAMES = tuple(s.name for s in SPECS)

STATUS_MARGINS = {
    st.FLIGHT: ("stance_force_touchdown", "stance_force_min"),
    st.NEGATIVE_TOUCHDOWN_FORCE: ("leading_force_touchdown", "swing_dip"),
    st.LEADING_LIFTOFF: ("leading_force_min", "trailing_force_dip", "double_support_time"),
    st.NO_LIFTOFF: ("liftoff_before_section",),
    st.SWING_FOOT_BELOW_GROUND: ("swing_clearance",),
    st.EARLY_TOUCHDOWN: ("trailing_force_dip", "swing_clearance"),
    st.NOT_CLEARED: ("clearance_before_section",),
    st.NO_TOUCHDOWN: ("swing_clearance",),
    st.FALL: ("tilt_margin",),
}
"""Which margins a failure status points at (the first is the usual one)."""

ONLY_WHEN_POINTED = ()
"""Margins used to name a branch end only when the failing solves hit the event they
guard (none: every margin is measured on the cycle's own record)."""


@dataclass(frozen=True)
class Margin:
    """One event margin of a cycle: ``value`` (in ``unit``) > 0 means the event has not happened."""

    name: str
    value: float
    unit: str
    status: int
    label: str

    @property
    def event(self) -> str:
        """Short name of the failure this margin guards against (e.g. ``flight``)."""
        return st.SHORT.get(self.status, str(self.status))

    def __repr__(self):
        return f"Margin({self.name}={self.value:.6g} {self.unit})"


class Margins(dict):
    """Named :class:`Margin` objects of one cycle (a dict ``name -> Margin``).

    ``scuff_depth`` (m, >= 0; nan when not computed): the deepest dip of the
    released foot below the ground before it cleared h_c (:func:`scuff_depth`).
    """

    scuff_depth = float("nan")
    release_lift = float("nan")
    """The released foot's initial lift c (m/s^3), height = c (t - t_liftoff)^3 just after
    liftoff (:data:`LIFT_FRACTION`); nan when not computed. Not a margin: nothing switches
    where it crosses zero. It is a monitor: where it falls through zero the released foot
    starts downwards at liftoff, the liftoff turns tangential and the trailing leg's force
    develops the dip whose zero is a grazing edge, so the search shortens its steps
    while it approaches zero (:meth:`frontal.analysis.search._Branch.margin_step`)."""

    def values_dict(self) -> dict:
        return {k: m.value for k, m in self.items()}

    def flat(self, prefix="margin_") -> dict:
        """``{prefix + name: value}`` for tables."""
        return {prefix + k: m.value for k, m in self.items()}

    def smallest(self, scales=None) -> Margin | None:
        """The margin closest to its boundary, relative to ``scales`` (name -> scale) if given."""
        if not self:
            return None
        sc = scales or {}
        return min(self.values(), key=lambda m: m.value / sc.get(m.name, 1.0))

    def __repr__(self):
        return "Margins(" + ", ".join(f"{k}={m.value:.4g} {m.unit}" for k, m in self.items()) + ")"


def build(values: dict) -> Margins:
    out = Margins()
    for name in NAMES:
        if name in values:
            s = BY_NAME[name]
            out[name] = Margin(name, float(values[name]), s.unit, s.status, s.label)
    return out


def scales(params) -> dict:
    """Natural scales of the margins (m g for forces, T/2-ish for times, l0, 60 deg)."""
    from ..dynamics.params import GRAVITY

    f = params.mass * GRAVITY
    return {"stance_force_touchdown": f, "stance_force_min": f, "leading_force_touchdown": f,
            "trailing_force_dip": f,
            "leading_force_min": f, "double_support_time": 0.05, "liftoff_before_section": 0.05,
            "swing_clearance": 0.1 * params.leg_length, "swing_dip": 0.1 * params.leg_length,
            "clearance_before_section": 0.05,
            "tilt_margin": 1.0}


@njit(cache=True)
def _interior_dip(v) -> float:
    """Smallest interior local minimum of ``v`` (nan if none): a guard that dips towards
    zero and recovers before it finally crosses."""
    r = np.nan
    found = False
    for k in range(1, v.shape[0] - 1):
        if v[k - 1] > v[k] and v[k] <= v[k + 1]:
            if not found:
                r = v[k]
                found = True
            elif v[k] < r:  # Python's min: the first of equals, never replaced by nan
                r = v[k]
    return r


@njit(cache=True)
def _reduce(G, ph):
    """The reductions :func:`compute` needs from the guards ``G`` along a record with
    phases ``ph`` (both of length n_rec); minima taken as Python's ``min`` takes them.

    Phases: 0 single support, 1 double support, 2 single support before the released
    foot clears h_c. Returns ``(i_td, i_lo, i_cl, f_ss_min, n_f_ss, f_lead_min,
    tilt_min, dip, swing_dip)``: the first record points after touchdown, after
    liftoff and after the clearance (-1 if none), the smallest stance force in
    single support away from liftoff (over ``n_f_ss`` points), the smallest
    leading force in double support, the smallest tilt margin, and the
    trailing-force and swing-height dips (nan if none).
    """
    n = ph.shape[0]
    i_td = -1
    for i in range(1, n):
        if ph[i - 1] == 0 and ph[i] == 1:
            i_td = i
            break
    i_lo = -1
    if i_td >= 0:
        for i in range(i_td + 1, n):
            if ph[i - 1] == 1 and ph[i] != 1:
                i_lo = i
                break
    if i_lo < 0:
        return i_td, i_lo, -1, np.nan, 0, np.nan, np.nan, np.nan, np.nan
    i_cl = -1
    for i in range(i_lo + 1, n):
        if ph[i - 1] == 2 and ph[i] == 0:
            i_cl = i
            break
    f_ss = np.nan
    n_f = 0
    tilt = np.nan
    n_tilt = 0
    for i in range(n):  # single support, in record order
        if ph[i] != 1:
            if i < i_td or i > i_lo:
                if n_f == 0 or G[i, 1] < f_ss:
                    f_ss = G[i, 1]
                n_f += 1
            if n_tilt == 0 or G[i, 2] < tilt:
                tilt = G[i, 2]
            n_tilt += 1
    f_lead = G[i_td, 1]
    for i in range(i_td, i_lo):  # double support, after the single-support points
        if G[i, 1] < f_lead:
            f_lead = G[i, 1]
        if n_tilt == 0 or G[i, 2] < tilt:
            tilt = G[i, 2]
        n_tilt += 1
    dip = _interior_dip(G[i_td:i_lo, 0])
    sw = np.empty(i_td)
    n_sw = 0
    for i in range(i_td):
        if ph[i] == 0:
            sw[n_sw] = G[i, 0]
            n_sw += 1
    return i_td, i_lo, i_cl, f_ss, n_f, f_lead, tilt, dip, _interior_dip(sw[:n_sw])


LIFT_FRACTION = 1e-3
"""Flow length (fraction of the time from liftoff to the section) over which the
released foot's initial lift c in height = c (t - t_liftoff)^3 is measured."""

RECORD_STEPS = 4000
"""Step budget of the recorded half stride (a half stride takes about a hundred
steps at rtol 1e-10; the record's buffers are sized by this budget)."""

SCUFF_XTOL = 1e-6
"""Relative width (of the bracketing record interval) to which :func:`scuff_depth`
locates the released foot's lowest point."""


def compute(ctx, x, flow=None) -> Margins:
    """Event margins along the half stride from section state ``x``.

    ``ctx`` is a :class:`frontal.analysis.orbits.MapContext`. ``flow``: the
    recorded run from ``x`` if one was made already (as ``ctx.flow(x,
    record=True)`` returns it, e.g. by the variational run of
    :func:`frontal.analysis.orbits.jacobian_variational`); else one is made
    here. Returns an empty :class:`Margins` when the half stride is not a
    walking step; otherwise its ``scuff_depth`` is set too (:func:`scuff_depth`).
    """
    m = ctx.model
    x = np.asarray(x, dtype=float)
    out = flow
    if out is None:
        out = ctx.flow(x, record=True, max_steps=RECORD_STEPS)
        if out[4] == st.MAX_STEPS:
            out = ctx.flow(x, record=True)
    status, n_td, n_sw = out[4], out[5], out[6]
    rec_t, rec_y, rec_ph, rec_psi, n_rec = out[8], out[9], out[10], out[11], out[12]
    if status != 0 or n_td != 1 or n_sw != 1 or out[2] != 0:
        return Margins()
    p = ctx.p
    # the guards at every recorded point, in one compiled pass (row i: record point i)
    if m.guards_along is not None:
        G = m.guards_along(rec_t, rec_y, rec_ph, rec_psi, n_rec, p)
    else:
        G = guards_along(m.guards, rec_t, rec_y, rec_ph, rec_psi, n_rec, p)
    # the record holds both sides of each event: the phase switches give the
    # touchdown, liftoff and clearance points; stance force from the section to touchdown
    # (the new stance leg after the switch starts at the liftoff instant with the
    # trailing leg's force); the trailing leg's force in double support: an
    # interior minimum (a dip before its final descent to liftoff) reaching 0
    # would move liftoff earlier; the swing foot's height from the section to
    # touchdown: a dip to 0 before its final descent would be an earlier touchdown
    i_td, i_lo, i_cl, f_ss, n_f_ss, f_lead, tilt, dip, swing_dip = _reduce(G, rec_ph[:n_rec])
    if i_lo < 0 or i_cl < 0:  # pragma: no cover - a walking step's record has every switch
        raise RuntimeError("recorded half stride without a touchdown, a liftoff and a clearance")
    g_pre, g_post = G[i_td - 1], G[i_td]
    half = 0.5 * ctx.period
    vals = {
        "trailing_force_dip": dip,
        "swing_dip": swing_dip,
        "stance_force_touchdown": g_pre[1],
        "stance_force_min": f_ss if n_f_ss else g_pre[1],
        "leading_force_touchdown": g_post[1],
        "leading_force_min": f_lead,
        "double_support_time": float(rec_t[i_lo] - rec_t[i_td]),
        "liftoff_before_section": float(half - rec_t[i_lo]),
        "clearance_before_section": float(half - rec_t[i_cl]),
        # the record starts at the section state itself (phase 0, t = 0, psi0)
        "swing_clearance": float(G[0, 0]),
        "tilt_margin": tilt,
    }
    res = build({k: float(v) for k, v in vals.items() if math.isfinite(float(v))})
    res.scuff_depth = scuff_depth(ctx, rec_t, rec_y, rec_psi, G, i_lo, i_cl)
    res.release_lift = release_lift(ctx, rec_t, rec_y, rec_psi, G, i_lo)
    return res


def release_lift(ctx, rec_t, rec_y, rec_psi, G, i_lo) -> float:
    """The released foot's initial lift c (m/s^3): height = c (t - t_lo)^3 right after
    liftoff (record point ``i_lo``, phase 2), from a flow of :data:`LIFT_FRACTION` of the
    time left to the section; nan if that flow is not possible."""
    from ..dynamics.layout import P_HC

    t_lo = float(rec_t[i_lo])
    dt = LIFT_FRACTION * (0.5 * ctx.period - t_lo)
    if not dt > 0:
        return math.nan
    h0 = float(ctx.p[P_HC] - G[i_lo, 3])
    h1 = _released_height(ctx, rec_y[i_lo], t_lo, rec_psi[i_lo], t_lo + dt)
    return (h1 - h0) / dt ** 3


def _released_height(ctx, y0, t0, psi0, t) -> float:
    """Height (m) of the released foot at time ``t``, flowing in phase 2 from ``(t0, y0)``."""
    from ..dynamics.engine import integrate
    from ..dynamics.layout import P_HC

    m, p = ctx.model, ctx.p
    y, ph, psi = np.asarray(y0, dtype=float).copy(), 2, float(psi0)
    if t > t0:
        args = (y, 2, psi, p, float(t0), float(t), ctx.rtol, ctx.atol, 1, False, RECORD_STEPS)
        o = m.integrate(*args) if m.integrate is not None else integrate(
            m.rhs, m.guards, m.reset, *args)
        y, ph, psi = o[0], int(o[2]), float(o[3])
    g = np.zeros(4)
    m.guards(ph, float(t), y, psi, p, g)
    return float(p[P_HC] - g[3]) if ph == 2 else float(p[P_HC])


def scuff_depth(ctx, rec_t, rec_y, rec_psi, G, i_lo, i_cl) -> float:
    """The deepest dip (m, >= 0) of the released foot below the ground before it cleared h_c.

    From liftoff (record point ``i_lo``) to the clearance (``i_cl``), the foot's
    height is read off the record's points (for DOP853, :data:`~frontal.dynamics.engine.SAMPLES`
    dense-output points a step); where one is below zero, or where the first
    two points after liftoff say the foot starts downwards (the fit
    h = A (t - t_lo)^2 + B (t - t_lo)^3 has A < 0: a dip shorter than the
    first interval), the lowest point is located between the neighbouring
    record points by bounded minimisation of the height, each value from a
    flow of the model from the record point before (to the integrator's
    accuracy, not only at its steps).
    """
    from scipy.optimize import minimize_scalar

    from ..dynamics.layout import P_HC

    hc = float(ctx.p[P_HC])
    idx = np.arange(i_lo, i_cl)  # phase-2 points: liftoff .. just before the clearance
    if idx.size < 2:
        return 0.0
    h = hc - G[idx, 3]
    t = rec_t[idx]
    j = int(np.argmin(h))
    if h[j] < 0.0:
        a, b = max(j - 1, 0), min(j + 1, idx.size - 1)
    else:
        a = b = 0
        if idx.size >= 3:
            t1, t2 = t[1] - t[0], t[2] - t[0]
            h1, h2 = h[1] - h[0], h[2] - h[0]
            den = t1 * t1 * t2 * t2 * (t2 - t1)
            if t1 > 0 and t2 > t1 and (h1 * t2 ** 3 - h2 * t1 ** 3) / den < 0.0:
                b = 1
        if b == a:
            return 0.0
    ia = int(idx[a])
    y0, t0, psi0 = rec_y[ia], float(rec_t[ia]), float(rec_psi[ia])

    def height(tq):
        return _released_height(ctx, y0, t0, psi0, tq)

    lo, hi = float(t[a]), float(t[b])
    r = minimize_scalar(height, bounds=(lo, hi), method="bounded",
                        options={"xatol": SCUFF_XTOL * (hi - lo)})
    low = min(float(r.fun), float(h[j]))
    return max(0.0, -low)
