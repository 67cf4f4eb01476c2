"""Comparison of the three models (paper "Comparison with the Extended Model",
"Combination with Active Stance Phase Control"; claims C14-C18), and the friction the
extended model's no-slip contact needs (:func:`friction_study`).

:func:`compare_models` computes omega_s,min for each parameter set and model,
passive or with the paper's active stance control, and returns one DataFrame
row per (set, model). Both rules for omega_s,min come from one continuation
of the cycle (:func:`frontal.analysis.search.min_stride_frequency`), which records
every stable band on the followed branch:

``omega_min_lowest``
    the lower edge of the lowest stable band (the baseline definition);
``omega_min``
    the lower edge of the *first* band met on the way down from omega_max
    (the earlier baseline). The extended model's stable range can be split by
    a narrow gap where a lightly damped complex pair of multipliers creeps
    just above 1, so the two rules can differ a lot; the fixed models usually
    have one band.
"""
from __future__ import annotations

import math
import time

import pandas as pd

from ..dynamics.params import BENCHMARK, ModelParams
from ..analysis.search import min_stride_frequency

PARAM_SETS = {
    "benchmark": BENCHMARK,
    "light_soft": ModelParams(mass=60.0, stiffness=8_000.0, leg_length=0.8, hip_width=0.40),
    "heavy_stiff": ModelParams(mass=100.0, stiffness=15_000.0, leg_length=1.0, hip_width=0.45),
    "long_leg": ModelParams(mass=70.0, stiffness=12_000.0, leg_length=1.1, hip_width=0.50),
    "heavy_soft": ModelParams(mass=90.0, stiffness=7_000.0, leg_length=0.85, hip_width=0.50),
}
"""Five sets in the paper's ranges (m 50-100 kg, k 6-20 kN/m, l0 0.7-1.2 m).

Hip widths are at least 1.25 x the paper's eq. 3 threshold 4 sqrt(l_eq)/omega_n
(0.36, 0.32, 0.32 (x1.6), 0.39 (x1.3) m for the last four; benchmark 0.45 m is
the benchmark robot's width); :func:`compare_models` can also report this
implementation's fixed-hip threshold (``hip_threshold=True``)."""

MODELS = ("fixed_hip", "fixed_ankle", "extended")

ACTIVE_CONTROL = {"fixed_hip": {"kp": 150.0}, "fixed_ankle": {"kp": 300.0}, "extended": True}
"""The paper's gains: stance ankle 150 N m/rad (fixed hip), stance hip 300
(fixed ankle), extended: ankle 150, stance hip 300, swing hip 500 (K_D from
damping ratio 0.1; see :func:`frontal.dynamics.models.extended.default_gains`)."""


def stable_bands(params, model, control=None, **kw):
    """Stable frequency intervals on the followed branch, top down.

    Returns
    -------
    (MinFrequencyResult, list of Band)
        The search (``rule="lowest"``) and its bands; each
        :class:`frontal.analysis.continuation.Band` has both edges and their kinds.
    """
    r = min_stride_frequency(params, model, control=control, **kw)
    return r, r.bands


def _crossing(edge):
    from ..analysis.search import CROSSING

    return CROSSING[edge.kind]


def _bands_text(bands):
    return "; ".join(f"[{b.omega_low:.2f}, {b.omega_high:.2f}]" for b in bands)


def compare_models(param_sets=None, active=False, models=MODELS, all_bands=True,
                   hip_threshold=False) -> pd.DataFrame:
    """omega_s,min of every model for every parameter set.

    Parameters
    ----------
    param_sets : dict of name -> ModelParams or list of ModelParams, optional
        Default :data:`PARAM_SETS`.
    active : bool
        Use :data:`ACTIVE_CONTROL` (paper's stance PDs) instead of passive.
    models : sequence of str
    all_bands : bool
        Ignored (every search records all bands); kept for callers.
    hip_threshold : bool
        Add this implementation's fixed-hip minimum hip width (m) per set.

    Returns
    -------
    pandas.DataFrame
        One row per (set, model): ``omega_min`` (rad/s, lower edge of the
        lowest stable band), ``crossing``, ``edge_kind``, ``edge_event``,
        ``reason``, ``upper_edge`` of that band, ``omega_min_lowest`` (the
        same), ``omega_min_first`` and ``edge_kind_first`` (first band met from
        above), ``n_bands``, ``bands`` and ``band_edges`` (text),
        ``rel_to_fixed_hip`` (omega_min / fixed hip's - 1),
        ``rel_lowest_to_fixed_hip``, ``omega_pred`` = omega_n + omega_p (paper
        eq. 5), ``seconds`` (wall time of the row).
    """
    if param_sets is None:
        param_sets = PARAM_SETS
    if not isinstance(param_sets, dict):
        param_sets = {f"set{i}": p for i, p in enumerate(param_sets)}
    rows = []
    for name, params in param_sets.items():
        thr = math.nan
        if hip_threshold:
            from ..analysis.search import min_hip_width

            thr = min_hip_width(params, "fixed_hip")
        for model in models:
            control = ACTIVE_CONTROL[model] if active else None
            t0 = time.time()
            r, bands = stable_bands(params, model, control=control)
            if bands:
                first, lowest = bands[0], bands[-1]
                top = (lambda b: math.nan if b.upper.kind == "scan_limit" else b.upper.omega)
                row = {"omega_min": lowest.omega_low, "crossing": _crossing(lowest.lower),
                       "reason": lowest.lower.label, "upper_edge": top(lowest),
                       "edge_kind": lowest.lower.kind, "edge_event": lowest.lower.event or "",
                       "omega_min_lowest": lowest.omega_low,
                       "crossing_lowest": _crossing(lowest.lower),
                       "omega_min_first": first.omega_low,
                       "crossing_first": _crossing(first.lower),
                       "edge_kind_first": first.lower.kind,
                       "edge_event_first": first.lower.event or "",
                       "upper_edge_first": top(first),
                       "n_bands": len(bands), "bands": _bands_text(bands),
                       "band_edges": r.bands_text()}
            else:
                row = {"omega_min": math.nan, "crossing": "none", "reason": "no stable cycle",
                       "upper_edge": math.nan, "edge_kind": "", "edge_event": "",
                       "omega_min_lowest": math.nan, "crossing_lowest": "none",
                       "omega_min_first": math.nan, "crossing_first": "none",
                       "edge_kind_first": "", "edge_event_first": "",
                       "upper_edge_first": math.nan, "n_bands": 0, "bands": "",
                       "band_edges": ""}
            rows.append({"set": name, "model": model, "active": bool(active),
                         "mass": params.mass, "stiffness": params.stiffness,
                         "leg_length": params.leg_length, "hip_width": params.hip_width,
                         "omega_n": params.natural_frequency,
                         "omega_pred": params.natural_frequency + params.pendulum_frequency,
                         "hip_threshold_fixed_hip": thr, **row,
                         "seconds": time.time() - t0})
    df = pd.DataFrame(rows)
    ref = df[df.model == "fixed_hip"].set_index("set")
    if len(ref):
        df["rel_to_fixed_hip"] = df.omega_min / df.set.map(ref.omega_min) - 1
        df["rel_lowest_to_fixed_hip"] = (df.omega_min_lowest / df.set.map(ref.omega_min_lowest)
                                         - 1)
        df["rel_first_to_fixed_hip"] = df.omega_min_first / df.set.map(ref.omega_min_first) - 1
    return df


def extended_sensitivity(params=BENCHMARK, offsets=(0.2, 0.3, 0.4),
                         swing_gains=(300.0, 400.0, 500.0)) -> pd.DataFrame:
    """Effect of the leg-mass offset l_m and the swing-hip K_P on the extended model.

    The modelling conventions fix l_m = 0.3 m and call for its effect to be shown; the paper gives
    K_P only as a range (300-500 N m/rad). One row per case with the
    first-band and lowest-band omega_min (rad/s) and the bands.
    """
    rows = []
    cases = ([("leg_mass_offset", v) for v in offsets]
             + [("kp_swing", v) for v in swing_gains if v != 400.0])
    for what, v in cases:
        if what == "leg_mass_offset":
            _, b = stable_bands(params.replace(leg_mass_offset=v), "extended")
        else:
            _, b = stable_bands(params, "extended", control={"active": False, "kp_swing": v})
        rows.append({"parameter": what, "value": v,
                     "omega_min": b[0].omega_low if b else math.nan,
                     "omega_min_lowest": b[-1].omega_low if b else math.nan,
                     "crossing_lowest": _crossing(b[-1].lower) if b else "none",
                     "edge_kind_lowest": b[-1].lower.kind if b else "",
                     "bands": _bands_text(b)})
    return pd.DataFrame(rows)


def active_vs_passive(passive: pd.DataFrame, active: pd.DataFrame, column="omega_min_lowest"):
    """Per (set, model): passive and active omega_min and the relative change.

    Also the extended model's active omega_min relative to the active fixed
    hip (paper C18: about 15 % lower).
    """
    a = active.set_index(["set", "model"])[column]
    p = passive.set_index(["set", "model"])[column]
    out = pd.DataFrame({"passive": p, "active": a})
    out["change"] = out.active / out.passive - 1
    fh = out.xs("fixed_hip", level="model").active
    out["active_rel_to_active_fixed_hip"] = [
        out.active.loc[(s, m)] / fh.loc[s] - 1 for s, m in out.index]
    return out.reset_index()


if __name__ == "__main__":  # pragma: no cover
    import sys

    pd.set_option("display.width", 200)
    act = "--active" in sys.argv
    df = compare_models(active=act)
    cols = ["set", "model", "omega_min", "crossing", "omega_min_lowest", "bands",
            "rel_to_fixed_hip", "rel_lowest_to_fixed_hip", "omega_pred", "seconds"]
    print(df[cols].to_string())
    out = "/tmp/compare_%s.csv" % ("active" if act else "passive")
    df.to_csv(out, index=False)
    print("wrote", out)


# ------------------------------------------------ friction the no-slip contact needs
FRICTION_MU = 1.0
"""Coefficient of friction against which the needed |F_t| / F_n is compared (a generous
one: rubber on dry concrete is about 0.6-0.9)."""


NO_STABLE_BAND = "no stable band"
"""The ``status`` of a :func:`friction_study` row for a set and condition whose followed
branch has no stable band (no cycle to sample)."""


def friction_frequency(params, control=None):
    """Where :func:`friction_study` samples a set: the middle of the lowest stable band.

    Returns ``(omega, band)``: the midpoint (rad/s) of the lowest stable band of the
    extended model's followed branch (:func:`stable_bands`) and that
    :class:`frontal.analysis.continuation.Band`; ``(nan, None)`` when there is no band.
    """
    _, bands = stable_bands(params, "extended", control=control)
    if not bands:
        return math.nan, None
    b = bands[-1]
    return 0.5 * (b.omega_low + b.omega_high), b


def _band_cycle(params, control, omega, band):
    """The stable extended-model cycle at ``omega`` inside ``band``: Newton from the band's
    highest and lowest stable orbits (the nearer first), then the search's branch followed
    to ``omega``; ``None`` if none of them gives a stable cycle."""
    from ..analysis.orbits import periodic_orbit
    from ..analysis.search import follow_to

    ends = sorted((o for o in (band.high_orbit, band.low_orbit) if o is not None),
                  key=lambda o: abs(o.omega - omega))
    for o in ends:
        r = periodic_orbit(params, "extended", omega, control=control, guess=o.state,
                           describe_orbit=False)
        if r.exists and r.max_multiplier < 1.0:
            return r
    r, _, _ = follow_to(params, "extended", omega, control=control)
    return r if r is not None and r.exists and r.max_multiplier < 1.0 else None


def _friction_point(item) -> pd.DataFrame:
    from ..analysis.simulation import stance_friction

    name, active = item
    params = PARAM_SETS[name]
    control = ACTIVE_CONTROL["extended"] if active else None
    omega, band = friction_frequency(params, control)
    head = {"set": name, "stance_pd": active, "omega": omega,
            "band_low": band.omega_low if band else math.nan,
            "band_high": band.omega_high if band else math.nan}
    if band is None:
        return pd.DataFrame([{**head, "status": NO_STABLE_BAND}])
    r = _band_cycle(params, control, omega, band)
    if r is None:
        raise RuntimeError(f"{name}: no stable cycle found at {omega:.4f} rad/s inside the "
                           f"band [{band.omega_low:.4f}, {band.omega_high:.4f}] rad/s")
    df = stance_friction(r)
    for i, (k, v) in enumerate(head.items()):
        df.insert(i, k, v)
    df["max_multiplier"] = r.max_multiplier
    df["status"] = "ok"
    return df


def friction_study(recompute=False, quick=False):
    """The friction coefficient the extended model's no-slip contact needs along a stance,
    for every set of :data:`PARAM_SETS`, passive and with the paper's stance PDs, each in
    the middle of its own lowest stable band (:func:`friction_frequency`): one row per
    recorded point of each stance (:func:`frontal.analysis.simulation.stance_friction`),
    with the band's edges (``band_low``, ``band_high``, rad/s) and the cycle's largest
    multiplier modulus; a set and condition without a stable band has one row with status
    :data:`NO_STABLE_BAND`. :func:`friction_table` summarises it."""
    from .studies import _cached

    names = list(PARAM_SETS)[:2] if quick else list(PARAM_SETS)
    items = [(n, a) for n in names for a in (False, True)]

    def compute():
        return pd.concat([_friction_point(it) for it in items], ignore_index=True)

    p = {"sets": {n: PARAM_SETS[n].to_dict() for n in names}, "control": ACTIVE_CONTROL["extended"],
         "omega": "middle of the lowest stable band"}
    return _cached("stance_friction", p, compute, recompute, quick)


def friction_table(df: pd.DataFrame, mu=FRICTION_MU) -> pd.DataFrame:
    """Per (set, stance PD) of a :func:`friction_study` table with a cycle: the frequency
    (rad/s), the stance time (s), from how long before liftoff (ms) and until how long
    after touchdown (ms) the needed coefficient exceeds ``mu``, how long (ms) it exceeds
    ``mu`` between those two stretches, its largest value there and its median over the
    stance (sets without a stable band are left out)."""
    from ..analysis.simulation import friction_summary

    rows = []
    for (name, active), g in df.groupby(["set", "stance_pd"], sort=False):
        if "mu_needed" not in g or g.mu_needed.isna().all():
            continue
        s = friction_summary(g.sort_values("tau"), mu)
        rows.append({"set": name, "stance_pd": bool(active), "omega": float(g.omega.iloc[0]),
                     "stance_s": s["stance"], "before_liftoff_ms": 1e3 * s["before_liftoff"],
                     "after_touchdown_ms": 1e3 * s["after_touchdown"],
                     "mid_stance_ms": 1e3 * s["above_between"],
                     "mu_max_between": s["max_between"], "mu_median": s["median"]})
    return pd.DataFrame(rows)
