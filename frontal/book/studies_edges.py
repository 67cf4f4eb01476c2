"""Chapter "Stability edges and bands": what ends each stable band, study by study.

* :func:`edge_margin_study`: two followed branches with their event margins,
  a fixed-ankle set whose band ends in flight (a grazing edge) and the
  fixed-hip benchmark (flip edges), cached.
* :func:`edge_kinds`: the count of lower-edge kinds in every cached study.
* :func:`rule_comparison`: the ledger's verdicts for claims C14-C19 with
  omega_s,min from the lowest stable band (the baseline) and from the first
  band met on the way down (the earlier rule).
* :func:`swing_pd_rows`: the extended model with its swing-hip PD switched off
  at touchdown (baseline) or kept on through double support.
"""
from __future__ import annotations

import pandas as pd

from .cache import Cache
from ..dynamics.params import BENCHMARK
from ..analysis.search import CROSSING, min_stride_frequency

GRAZING_SET = BENCHMARK.replace(hip_width=0.54)
"""Fixed-ankle set (the sweeps' wide hips) whose stable band ends where the
stance-leg force at touchdown falls to zero."""

STUDIES = {
    "branches": "ch. 2 branches at the benchmark",
    "mass_sweep": "ch. 3 mass",
    "inertia_sweep": "ch. 3 torso inertia",
    "stiffness_sweep": "ch. 4 stiffness",
    "hip_width_sweep": "ch. 5 hip width",
    "leg_length_sweep": "ch. 6 leg length",
    "random_models_seed1": "ch. 7 random models",
    "random_models_seed2": "ch. 8 random models (validation)",
    "same_natural_frequency": "ch. 7 equal natural frequency",
    "conventions": "ch. 9 conventions",
    "compare_passive": "ch. 10 three models, passive",
    "leg_mass_offset": "ch. 10 leg-mass offset",
    "compare_active": "ch. 11 three models, stance PD",
    "gain_sweep": "ch. 11 gain sweep",
    "design": "ch. 13 design",
}
"""Cached studies whose rows are searches for omega_s,min (key -> label)."""

KIND_OF_CROSSING = {v: k for k, v in CROSSING.items()}
KIND_OF_CROSSING.update({"complex": "torus", "lost": "lost (unnamed)", "error": "error"})


TWO_BANDS_SET = BENCHMARK.replace(hip_width=0.36, gyration_radius=0.3)
"""Fixed-ankle set (narrow hips, torso inertia) whose branch has a second, low stable band."""

CASES = (("fixed ankle, w = 0.54 m", "fixed_ankle", GRAZING_SET),
         ("fixed hip, w = 0.45 m", "fixed_hip", BENCHMARK),
         ("fixed ankle, w = 0.36 m, r_g = 0.3 m", "fixed_ankle", TWO_BANDS_SET))


def _edge_branch(params, model, case=""):
    r = min_stride_frequency(params, model)
    b = r.branch[r.branch.accepted].copy()
    b["case"] = case
    b["model"] = model
    b["hip_width"] = params.hip_width
    b["edge_kind"] = r.edge.kind if r.edge else ""
    b["edge_event"] = (r.edge.event or "") if r.edge else ""
    b["edge_omega"] = r.edge.omega if r.edge else float("nan")
    b["omega_min"] = r.omega
    b["branch_end"] = r.branch_end.kind if r.branch_end else ""
    b["branch_end_omega"] = r.branch_end.omega if r.branch_end else float("nan")
    b["bands"] = r.bands_text()
    b["omega_min_first_band"] = r.omega_first_band
    return b


def edge_margin_study(recompute=False, quick=False):
    """Followed branches with their margins (one row per accepted orbit), for :data:`CASES`:
    fixed ankle at w = 0.54 m (grazing), the fixed-hip benchmark (flips) and a
    fixed-ankle set with two stable bands."""
    from .studies import _cached

    p = {"cases": [{"case": c, "model": m, "params": q} for c, m, q in CASES]}
    return _cached("edge_margins", p, lambda: pd.concat(
        [_edge_branch(q, m, c) for c, m, q in CASES], ignore_index=True), recompute, quick)


def _kind_column(df: pd.DataFrame) -> pd.Series:
    """Lower-edge kind per row; ``"no stable cycle"`` where the search found none."""
    if "crossing" in df:
        k = df["crossing"].astype(str).map(lambda c: KIND_OF_CROSSING.get(c, c))
    else:
        k = df["edge_kind"].astype(str)
    if "found" in df:
        none = ~df["found"].astype(str).str.lower().isin(["true", "1", "1.0"])
    elif "omega_min" in df:
        none = df["omega_min"].isna()
    else:
        return k
    return k.where(~none | (k == "error"), "no stable cycle")


def edge_kinds(quick=False, directory=None, studies=STUDIES) -> pd.DataFrame:
    """Lower-edge kinds per cached study: one row per study, one column per kind.

    Rows are the searches each study's table holds (for ``branches``: one per
    model). Studies without a cache (e.g. not yet run) are left out.
    """
    rows = []
    for key, label in studies.items():
        entry = Cache(key, quick=quick, directory=directory).load()
        if entry is None:
            continue
        df = entry.frame
        if key == "branches":
            df = df.groupby("model", sort=False).first().reset_index()
        if "crossing" not in df and "edge_kind" not in df:
            continue
        counts = _kind_column(df).value_counts().to_dict()
        rows.append({"study": label, "key": key, "searches": len(df), **counts})
    out = pd.DataFrame(rows).fillna(0)
    order = ["study", "key", "searches", "flip", "fold", "torus", "grazing", "fall",
             "scan_limit", "no stable cycle", "solver_failure", "lost (unnamed)", "error"]
    cols = [c for c in order if c in out] + [c for c in out if c not in order]
    out = out[cols] if len(out) else out
    for c in out.columns[2:]:
        out[c] = out[c].astype(int)
    return out


def grazing_events(quick=False, directory=None, studies=STUDIES) -> pd.DataFrame:
    """Which margin vanishes at the grazing edges, per study (where the table names it)."""
    rows = []
    for key, label in studies.items():
        entry = Cache(key, quick=quick, directory=directory).load()
        if entry is None or "edge_event" not in entry.frame:
            continue
        df = entry.frame
        g = df[_kind_column(df).isin(["grazing", "fall"])]
        for ev, n in g.edge_event.fillna("").astype(str).value_counts().items():
            rows.append({"study": label, "event": ev or "(not recorded)", "edges": int(n)})
    return pd.DataFrame(rows, columns=["study", "event", "edges"])


def rule_comparison(passive: pd.DataFrame, active: pd.DataFrame, gains=None) -> pd.DataFrame:
    """Verdicts of C14-C19 with the lowest-band rule and with the first-band rule."""
    from .studies_compare import assess_active, assess_passive, first_band_frame

    def verdicts(p, a):
        rows = assess_passive(p) + assess_active(p, a, gains)
        return {r["id"]: (r["verdict"], r["ours"]) for r in rows}

    low = verdicts(passive, active)
    first = verdicts(first_band_frame(passive), first_band_frame(active))
    out = []
    for cid in sorted(set(low) | set(first), key=lambda c: int(c[1:])):
        lv, lo = low.get(cid, ("", ""))
        fv, fo = first.get(cid, ("", ""))
        out.append({"id": cid, "verdict_lowest_band": lv, "verdict_first_band": fv,
                    "changes": lv != fv, "ours_lowest_band": lo, "ours_first_band": fo})
    return pd.DataFrame(out)


def rule_differences(df: pd.DataFrame) -> pd.DataFrame:
    """Rows of a comparison table where the two rules give different omega_s,min."""
    if "omega_min_first" not in df:
        return df.iloc[0:0]
    d = df[(df.omega_min_first - df.omega_min).abs() > 1e-9]
    cols = [c for c in ("set", "model", "omega_min", "edge_kind", "omega_min_first",
                        "edge_kind_first", "n_bands", "band_edges") if c in d]
    return d[cols]


def swing_pd_rows(conventions: pd.DataFrame) -> pd.DataFrame:
    """The conventions table's extended-model rows: baseline (swing PD off in double
    support) and the variant that keeps it on."""
    g = conventions[(conventions.model == "extended")
                    & (conventions.variant.isin(["baseline"])
                       | conventions.variant.astype(str).str.startswith("extended"))]
    cols = [c for c in ("variant", "omega_n", "omega_min", "crossing", "n_bands",
                        "omega_min_first_band", "omega_ref", "max_multiplier_ref", "bands")
            if c in g]
    return g[cols]
