"""Chapter "Stability edges and bands": what ends each stable band, study by study.

* :func:`edge_margin_study`: two followed branches with their event margins,
  a fixed-ankle set whose band ends in flight (a grazing edge) and the
  fixed-hip benchmark (flip edges), cached.
* :func:`liftoff_tangency_study`: the extended benchmark's cycle followed
  from both sides into the gap near 16.2 rad/s where it is lost (the
  trailing leg's liftoff grazes), cached.
* :func:`tolerance_study`: omega_s,min of the benchmark searches, and of the
  extended model on the light-soft set, as the integrator tolerance tightens,
  cached; :func:`tolerance_summary` per case, :func:`largest_scuff` over every
  cached table.
* :func:`edge_kinds`: the count of lower-edge kinds in every cached study.
* :func:`rule_comparison`: the ledger's verdicts for claims C14-C19 with
  omega_s,min from the lowest stable band (the baseline) and from the first
  band met on the way down (the first-band rule).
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
    "compare_passive": "ch. 9 three models, passive",
    "leg_mass_offset": "ch. 9 leg-mass offset",
    "compare_active": "ch. 10 three models, stance PD",
    "gain_sweep": "ch. 10 gain sweep",
    "conventions": "ch. 11 conventions",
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


def _liftoff_force_rate(ctx, x, model) -> float:
    """d/dt of the trailing leg's normal force at its liftoff (N/s), one-sided.

    From the force 1e-5 s and 2e-5 s before liftoff: F(-d) = a d - b d^2 / 2
    gives the rate a = (4 F(-d) - F(-2d)) / (2 d) (the force falls to zero,
    so the rate at liftoff is the slope of that descent, reported positive).
    """
    import numpy as np

    from ..analysis.orbits import describe

    d, _ = describe(ctx, x)
    if not d:
        return float("nan")
    t_lo, dt = d["liftoff"], 1e-5
    f = []
    for k in (1, 2):
        out = ctx.flow(x, t1=t_lo - k * dt)
        g = np.zeros(4)
        model.guards(out[2], t_lo - k * dt, out[0], out[3], ctx.p, g)
        f.append(g[0])
    return float((4 * f[0] - f[1]) / (2 * dt))


def _follow_sheet(params, start, stop, steps, seed_from):
    """Orbits from ``start`` towards ``stop`` (rad/s) with the step ``steps[0]``, then
    ``steps[1]`` within ``5 steps[0]`` of ``stop`` and beyond, until the cycle is lost.
    Warm-started along the way from a cycle found at ``seed_from`` (rad/s)."""
    import math

    import numpy as np

    from ..analysis.orbits import MapContext
    from ..dynamics.models import get_model
    from ..analysis.orbits import periodic_orbit

    model = get_model("extended")
    sign = 1.0 if stop > start else -1.0
    r = periodic_orbit(params, "extended", seed_from, describe_orbit=False)
    for om in np.linspace(seed_from, start, 6)[1:]:
        r = periodic_orbit(params, "extended", float(om), guess=r.state, describe_orbit=False)
    rows, om = [], start
    lost = math.nan
    while True:
        q = periodic_orbit(params, "extended", om, guess=r.state, describe_orbit=False)
        if not q.exists:
            lost = om
            break
        r = q
        ctx = MapContext.build(params, "extended", om)
        dip = r.margins.get("trailing_force_dip")
        rows.append({"omega": om, "max_multiplier": r.max_multiplier, "stable": r.stable,
                     "dip_force": dip.value if dip is not None else math.nan,
                     "liftoff_rate": _liftoff_force_rate(ctx, r.state, model),
                     "liftoff_at_dip": dip is None})
        h = steps[0] if sign * (stop - om) > 5 * steps[0] else steps[1]
        om = om + sign * h
        if len(rows) > 2000:
            break
    return rows, lost


def liftoff_tangency_study(recompute=False, quick=False):
    """The extended benchmark's cycle on both sides of the gap near 16.2 rad/s.

    Followed down from 16.4 rad/s (the middle band) and up from 16.0 rad/s (the
    lowest band) in small steps until each is lost: largest |mu|, the trailing
    leg's force at its dip in double support (``dip_force``: absent where
    liftoff happens at the dip itself) and the force's rate at liftoff. One
    row per orbit, with the search's edge between them in every row.
    """
    from .studies import _cached

    steps = (0.01, 0.001) if quick else (0.004, 0.0002)
    p = {"params": BENCHMARK, "model": "extended", "above": [16.4, 16.2], "below": [16.0, 16.22],
         "steps": list(steps)}

    def compute():
        r = min_stride_frequency(BENCHMARK, "extended")
        # the middle band's lower edge: where the trailing leg's force dip reaches zero
        lost = [e for e in r.special_points if e.kind == "grazing"
                and e.event == "trailing_force_dip"]
        e = lost[0] if lost else None
        out = []
        for sheet, (a, b), seed in (("from above", p["above"], 17.0),
                                    ("from below", p["below"], 15.5)):
            rows, end = _follow_sheet(BENCHMARK, a, b, steps, seed)
            for row in rows:
                row.update(sheet=sheet, lost_at=end)
            out += rows
        df = pd.DataFrame(out)
        df["edge_kind"] = e.kind if e else ""
        df["edge_event"] = (e.event or "") if e else ""
        df["edge_omega"] = e.omega if e else float("nan")
        df["edge_low"] = e.bracket[0] if e else float("nan")
        df["edge_high"] = e.bracket[1] if e else float("nan")
        df["omega_min"] = r.omega
        df["bands"] = r.bands_text()
        return df

    return _cached("liftoff_tangency", p, compute, recompute, quick)


TOLERANCES = (1e-8, 1e-9, 1e-10, 1e-11, 1e-12)
"""Integrator rtol values of :func:`tolerance_study` (atol = rtol / 100); 1e-10 is the default."""

TOLERANCE_CASES = (("fixed hip, passive", "benchmark", "fixed_hip", False),
                   ("fixed ankle, passive", "benchmark", "fixed_ankle", False),
                   ("extended, passive", "benchmark", "extended", False),
                   ("extended, stance PD", "benchmark", "extended", True),
                   ("light-soft extended, passive", "light_soft", "extended", False),
                   ("light-soft extended, stance PD", "light_soft", "extended", True))
"""(case, parameter set, model, stance PD at the paper's gains) searched at every tolerance:
the benchmark and chapter 9's light-soft set (:data:`frontal.book.studies_extended.PARAM_SETS`)."""

TOLERANCE_AGREEMENT = 0.01
"""rad/s: how closely omega_s,min must agree across :data:`TOLERANCES` to count as converged
(the search locates edges to 0.01 rad/s)."""


def _tolerance_params(name):
    from .studies_extended import PARAM_SETS

    return BENCHMARK if name == "benchmark" else PARAM_SETS[name]


def _tolerance_point(item) -> dict:
    from .studies_compare import gain_control, tolerance_row

    case, name, model, active, rtol = item
    control = gain_control(model, 1.0) if active else None
    return {"case": case, "set": name, "model": model, "stance_pd": active,
            **tolerance_row(_tolerance_params(name), model, control, rtol)}


def tolerance_study(recompute=False, quick=False, executor=None):
    """omega_s,min of the benchmark and light-soft searches at integrator tolerances 1e-8 ... 1e-12.

    The modelling conventions expect results to converge as the tolerance
    tightens; one row per (case, rtol) of :data:`TOLERANCE_CASES` x
    :data:`TOLERANCES` with omega_s,min, its lower edge, the bands and the
    deepest scuff of the released foot. :func:`tolerance_summary` gives each
    case's spread.
    """
    from .studies import _cached
    from ..analysis.sweeps import map_points

    tols = TOLERANCES[1:4] if quick else TOLERANCES
    cases = TOLERANCE_CASES[2:4] if quick else TOLERANCE_CASES
    items = [(c, n, m, a, t) for c, n, m, a in cases for t in tols]

    def compute():
        out = map_points(_tolerance_point, items, executor=executor, progress=False,
                         key=lambda it: (it[0], it[4]))
        return out.drop(columns=[c for c in ("ok", "time_s", "error") if c in out])

    p = {"params": {n: _tolerance_params(n) for n in dict.fromkeys(c[1] for c in cases)},
         "cases": [list(c) for c in cases], "rtol": list(tols), "atol": "rtol / 100"}
    return _cached("edge_tolerance", p, compute, recompute, quick)


def tolerance_summary(df: pd.DataFrame) -> pd.DataFrame:
    """Per case of a :func:`tolerance_study` table: the range of omega_s,min over the
    tolerances (rad/s), its edge kinds, whether it agrees to :data:`TOLERANCE_AGREEMENT`
    with one edge kind (``converged``), and the deepest scuff (m) along the branches and
    over their stable cycles."""
    rows = []
    for case, g in df.groupby("case", sort=False):
        kinds = list(dict.fromkeys(str(k) for k in g.edge_kind))
        spread = float(g.omega_min.max() - g.omega_min.min())
        rows.append({"case": case, "omega_min_low": float(g.omega_min.min()),
                     "omega_min_high": float(g.omega_min.max()), "spread": spread,
                     "edge_kinds": ", ".join(kinds),
                     "converged": bool(spread <= TOLERANCE_AGREEMENT and len(kinds) == 1
                                       and g.omega_min.notna().all()),
                     "scuff_depth_max": float(g.scuff_depth_max.max())
                     if "scuff_depth_max" in g else float("nan"),
                     "scuff_depth_max_stable": float(g.scuff_depth_max_stable.max())
                     if "scuff_depth_max_stable" in g else float("nan")})
    return pd.DataFrame(rows)


def _scuff_values(df: pd.DataFrame, stable: bool) -> pd.Series:
    """The scuff depths (m) a cached table records: per search, the deepest along its
    branch (``scuff_depth_max``) or over its stable cycles (``scuff_depth_max_stable``);
    per orbit, its own (``scuff_depth``, with its ``stable`` column)."""
    parts = []
    col = "scuff_depth_max_stable" if stable else "scuff_depth_max"
    if col in df:
        parts.append(pd.to_numeric(df[col], errors="coerce"))
    if "scuff_depth" in df:
        v = pd.to_numeric(df["scuff_depth"], errors="coerce")
        if stable:
            v = v[df["stable"].astype(str).str.lower().isin(["true", "1", "1.0"])] \
                if "stable" in df else v.iloc[:0]
        parts.append(v)
    return pd.concat(parts) if parts else pd.Series(dtype=float)


def largest_scuff(quick=False, directory=None) -> dict:
    """The deepest scuff of the released foot (m) in every cached table of the book that
    records it: ``depth`` over every cycle found (unstable ones too) and ``depth_stable``
    over the stable cycles, with the cache names ``study`` and ``study_stable`` they are
    in, and ``n_tables`` read (depths nan when no table records them)."""
    probe = Cache("largest_scuff", quick=quick, directory=directory)
    suffix = ".quick.csv" if quick else ".csv"
    out = {"depth": float("nan"), "study": "", "depth_stable": float("nan"),
           "study_stable": "", "n_tables": 0}
    for path in sorted(probe.dir.glob("*.csv")):
        if quick != path.name.endswith(".quick.csv"):
            continue
        try:
            df = pd.read_csv(path)
        except (pd.errors.ParserError, UnicodeDecodeError, pd.errors.EmptyDataError):
            continue
        if not any(c in df for c in ("scuff_depth_max", "scuff_depth")):
            continue
        out["n_tables"] += 1
        for key, stable in (("depth", False), ("depth_stable", True)):
            v = _scuff_values(df, stable).max()
            if pd.notna(v) and not (v <= out[key]):
                out[key] = float(v)
                out["study" + key[5:]] = path.name[:-len(suffix)]
    return out


# --------------------------------------------------------------------------
# is the branch sampled finely enough?
# --------------------------------------------------------------------------
SAMPLING_CASES = (("benchmark", "fixed_hip", 1), ("benchmark", "fixed_ankle", 1),
                  ("benchmark", "extended", 1), ("benchmark, max_step = 4 step", "extended", 4))
"""(case, model, max_step as a multiple of the default step) searched at the benchmark."""


def _steps(r, case, model, refined):
    """The resolution ratio of every step of a search's sampled branch (rows for the figure)."""
    return [{"row": "step", "case": case, "model": model, "refined": refined,
             "omega": float(x.omega), "omega_from": float(x.omega_from),
             "resolution": float(x.resolution), "stable": bool(x.stable)}
            for x in r.steps.itertuples()]


def _sampling_point(item) -> dict:
    """One search's default and refined runs: omega_s,min, bands and how well each sampled."""
    from ..dynamics.params import ModelParams
    from ..dynamics.validation import default_omega_max

    case, model, factor, index, prm, with_steps = item
    params = ModelParams(**prm)
    kw = {} if factor == 1 else {"max_step": factor * default_omega_max(params) / 60}
    a = min_stride_frequency(params, model, **kw)
    b = min_stride_frequency(params, model, refine=True, **kw)
    ua, ub = a.unresolved, b.unresolved
    worst = ua.loc[ua.resolution.idxmax()] if len(ua) else None
    near = float("nan")  # from the worst step to the nearest edge or branch end, in steps
    if worst is not None and a.special_points:
        step = default_omega_max(params) / 60
        lo, hi = float(worst.omega), float(worst.omega_from)
        near = min(max(0.0, lo - e.omega, e.omega - hi) for e in a.special_points) / step
    out = {"row": "search", "case": case, "model": model, "index": index,
           "max_step_factor": factor,
           "omega_min": a.omega, "omega_min_refined": b.omega,
           "edge_kind": a.edge.kind if a.edge else "",
           "edge_kind_refined": b.edge.kind if b.edge else "",
           "n_bands": a.n_bands, "n_bands_refined": b.n_bands,
           "bands": a.bands_text(), "bands_refined": b.bands_text(),
           "n_unresolved": len(ua), "n_unresolved_refined": len(ub),
           "max_ratio": float(worst.resolution) if worst is not None else 0.0,
           "worst_low": float(worst.omega) if worst is not None else float("nan"),
           "worst_high": float(worst.omega_from) if worst is not None else float("nan"),
           "worst_to_special_steps": near,
           "solves": len(a.branch), "solves_refined": len(b.branch),
           "refine_solves": int((b.branch.route == "refine").sum())}
    if with_steps:
        out["steps"] = _steps(a, case, model, False) + _steps(b, case, model, True)
    return out


def sampling_study(cohort=None, recompute=False, quick=False, executor=None):
    """Does the walk's sampling hide anything? Each search run as the book runs it and with
    ``refine=True`` (steps coarser than the branch's curves halved down to step / 8).

    ``cohort``: the random cohort's table (:func:`frontal.book.studies.random_study`,
    by default its cache: 50 models, seed 1, or 6 quick), whose final parameter sets
    (hip width above the threshold) are searched again for both fixed models; plus :data:`SAMPLING_CASES` at the benchmark. Rows with
    ``row == "search"``: omega_s,min, edge kinds and bands of both runs, the number
    of steps coarser than the curves (resolution ratio above 1) and the largest ratio;
    rows with ``row == "step"``: every step's ratio for the benchmark cases.
    """
    from .studies import _cached
    from ..analysis.sweeps import map_points
    from ..dynamics.params import ModelParams

    if cohort is None:
        from .studies import random_study

        cohort = random_study(n_models=6 if quick else 50, seed=1, quick=quick).frame
    fields = list(ModelParams.__dataclass_fields__)
    items = [(c, m, f, -1, dict(BENCHMARK.__dict__), True) for c, m, f in SAMPLING_CASES]
    rows = cohort.drop_duplicates(["index", "model"]) if len(cohort) else cohort
    items += [("cohort (seed 1)", str(r.model), 1, int(r["index"]),
               {k: (r[k] if isinstance(r[k], str) else float(r[k])) for k in fields}, False)
              for _, r in rows.iterrows()]

    def compute():
        res = map_points(_sampling_point, items, executor=executor, progress=False,
                         key=lambda it: (it[0], it[1], it[3]))
        steps = [s for lst in res.pop("steps").dropna() for s in lst] if "steps" in res else []
        res = res.drop(columns=[c for c in ("ok", "time_s", "error") if c in res])
        return pd.concat([res, pd.DataFrame(steps)], ignore_index=True)

    p = {"params": BENCHMARK, "cases": [list(c) for c in SAMPLING_CASES],
         "cohort": [[int(r["index"]), str(r.model)] + [r[k] if isinstance(r[k], str) else float(r[k])
                                                    for k in fields]
                    for _, r in rows.iterrows()]}
    return _cached("sampling", p, compute, recompute, quick)
