"""Comparison of the three models (paper "Comparison with the Extended Model",
"Combination with Active Stance Phase Control"; claims C14-C18).

:func:`compare_models` computes omega_s,min for each parameter set and model,
passive or with the paper's active stance control, and returns one DataFrame
row per (set, model). Two numbers are reported per row:

``omega_min``
    the first-band definition: the lower edge of the *first* stable interval
    met on the way down from omega_max (:func:`frontal.search.min_stride_frequency`).
``omega_min_lowest``
    the lower edge of the lowest stable interval found by restarting the
    downward scan below each unstable gap (:func:`stable_bands`). The
    extended model's stable range can be split by a narrow gap where a
    lightly damped complex pair of multipliers creeps just above 1 (the
    benchmark: |mu| <= 1.009 for 24.4 < omega < 26.8 rad/s), so the two
    definitions can differ a lot; the fixed models usually have one band.
"""
from __future__ import annotations

import math
import time

import pandas as pd

from .params import BENCHMARK, ModelParams
from .search import min_stride_frequency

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
damping ratio 0.1; see :func:`frontal.models.extended.default_gains`)."""


def stable_bands(params, model, control=None, max_bands=4, max_gap=0.25, **kw):
    """Stable frequency intervals, top down, by restarting the scan below each gap.

    A further band counts only when the unstable gap above it is narrower
    than ``max_gap`` x the lower edge of the band above (a restart with a
    fresh initial state can land on an unrelated branch far below, e.g. a
    stable fixed-hip cycle at 2.6-4.1 rad/s for the ``heavy_soft`` set).

    Returns
    -------
    list of (MinFrequencyResult, upper)
        Each band's search result (its lower edge is ``result.omega``) and its
        upper edge (rad/s; the scan's start when the band reaches it).
    """
    out = []
    top = kw.pop("omega_max", None)
    while len(out) < max_bands:
        r = min_stride_frequency(params, model, control=control, omega_max=top, **kw)
        if not r.found:
            break
        upper = r.upper_edge if math.isfinite(r.upper_edge) else r.omega_max
        if out and out[-1][0].omega - upper > max_gap * out[-1][0].omega:
            break
        out.append((r, upper))
        if r.crossing in ("lost", "none"):
            break  # branch ended (flight, no orbit) or stable to the bottom
        top = r.bracket[0] - 0.05  # restart just below the unstable neighbour
    return out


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
        Also find the lowest stable band (``omega_min_lowest``, see module doc).
    hip_threshold : bool
        Add this implementation's fixed-hip minimum hip width (m) per set.

    Returns
    -------
    pandas.DataFrame
        One row per (set, model): ``omega_min`` (rad/s, first band met from above
        rule), ``crossing``, ``reason``, ``upper_edge``, ``omega_min_lowest``,
        ``bands`` (text), ``rel_to_fixed_hip`` (omega_min / fixed hip's - 1),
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
            from .search import min_hip_width

            thr = min_hip_width(params, "fixed_hip")
        for model in models:
            control = ACTIVE_CONTROL[model] if active else None
            t0 = time.time()
            if all_bands:
                bands = stable_bands(params, model, control=control)
            else:
                r = min_stride_frequency(params, model, control=control)
                bands = [(r, r.upper_edge)] if r.found else []
            if bands:
                first = bands[0][0]
                lowest = bands[-1][0]
                row = {"omega_min": first.omega, "crossing": first.crossing,
                       "reason": first.reason, "upper_edge": first.upper_edge,
                       "omega_min_lowest": lowest.omega, "crossing_lowest": lowest.crossing,
                       "n_bands": len(bands),
                       "bands": "; ".join(f"[{b.omega:.2f}, {u:.2f}]" for b, u in bands)}
            else:
                row = {"omega_min": math.nan, "crossing": "none", "reason": "no stable cycle",
                       "upper_edge": math.nan, "omega_min_lowest": math.nan,
                       "crossing_lowest": "none", "n_bands": 0, "bands": ""}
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
    return df


def extended_sensitivity(params=BENCHMARK, offsets=(0.2, 0.3, 0.4),
                         swing_gains=(300.0, 400.0, 500.0)) -> pd.DataFrame:
    """Effect of the leg-mass offset l_m and the swing-hip K_P on the extended model.

    The modelling conventions fix l_m = 0.3 m and call for its effect to be shown; the paper gives
    K_P only as a range (300-500 N m/rad). One row per case with the
    first-band and lowest-band omega_min (rad/s) and the bands.
    Benchmark (computed): l_m 0.2 / 0.3 / 0.4 m -> lowest edge 13.65 / 14.35 /
    16.18 rad/s; K_P 300 / 400 / 500 -> 14.14 / 14.35 / 14.75 rad/s.
    """
    rows = []
    cases = ([("leg_mass_offset", v) for v in offsets]
             + [("kp_swing", v) for v in swing_gains if v != 400.0])
    for what, v in cases:
        if what == "leg_mass_offset":
            b = stable_bands(params.replace(leg_mass_offset=v), "extended")
        else:
            b = stable_bands(params, "extended", control={"active": False, "kp_swing": v})
        rows.append({"parameter": what, "value": v,
                     "omega_min": b[0][0].omega if b else math.nan,
                     "omega_min_lowest": b[-1][0].omega if b else math.nan,
                     "crossing_lowest": b[-1][0].crossing if b else "none",
                     "bands": "; ".join(f"[{r.omega:.2f}, {u:.2f}]" for r, u in b)})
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
