"""Which verdicts of the claims ledger are robust (chapter "Why the paper and this
reproduction disagree", section on robust verdicts).

Each claim's verdict is recomputed under :data:`VARIANTS`: the integrator tolerance
tightened or loosened by a factor 10 from its default (rtol 1e-10), and each
single-convention change of chapter 11 (the swing fraction, the retraction profile,
the damping ratio, the extended model's swing-hip PD in double support, and the
first-band rule for ω_s,min). A verdict *holds* under a variant when the ledger's own
criterion, applied to the numbers computed under that variant, gives the same verdict
as the same computation under the baseline conventions.

Where the numbers come from:

* **C3, C4, C5** (:data:`INVERSE_CLAIMS`): the inverse reproduction
  (:func:`frontal.book.studies_why.inverse_study`) already has them under every
  convention change and both ω_s,min rules; only the two tolerances are solved here,
  with the inverse reproduction's own solves. C4 and C5 are the ledger's numbers;
  C3 uses one stiffness doubling per simple model (7 → 14 kN/m) instead of the whole
  stiffness sweep.
* **C10, C11, C12, C13** (:data:`ROBOT_CLAIMS`): the ledger's robots (the 50-model
  cohort of seed 1, the equal-ω_n robots, the ten fresh models of seed 2), solved here
  under each variant; the committed tables give the baseline and the first-band rule.
* **C14–C19** (:data:`COMPARE_CLAIMS`): the ledger's own comparison (five parameter
  sets, three models, passive and with the paper's stance PDs) and gain sweep, solved here
  under each variant. The committed tables give the baseline and (from the same searches)
  the first-band rule; the C18 tolerance study gives the controlled models of the
  comparison at both tolerances.
* The other claims rest on whole sweeps (mass, inertia, hip widths, thresholds, leg
  length); redoing them under nine variants would cost about as much as the whole book,
  so they are not tested here (:data:`NOT_TESTED`).

A variant that cannot change a claim's computation (the extended model's swing-hip PD
for a claim about the simple models) is not counted for that claim.
"""
from __future__ import annotations

import math

import numpy as np
import pandas as pd

from . import claims as C
from ..dynamics.params import BENCHMARK, ModelParams

VARIANTS = (
    ("rtol 1e-9", "tolerance", {"rtol": 1e-9}),
    ("rtol 1e-11", "tolerance", {"rtol": 1e-11}),
    ("swing fraction 0.3", "convention", {"params": {"swing_fraction": 0.3}}),
    ("swing fraction 0.5", "convention", {"params": {"swing_fraction": 0.5}}),
    ("sinusoid profile", "convention", {"params": {"profile": "sinusoid"}}),
    ("damping ratio 0.05", "convention", {"params": {"damping_ratio": 0.05}}),
    ("damping ratio 0.2", "convention", {"params": {"damping_ratio": 0.2}}),
    ("extended: swing PD on in double support", "convention",
     {"control": {"swing_pd_double_support": True}}),
    ("first-band rule", "rule", {"rule": "first"}),
)
"""(name, kind, change) of every variant: an integrator ``rtol`` (atol = rtol / 100),
:class:`~frontal.dynamics.params.ModelParams` changes, an extended-model ``control``
flag, or the ω_s,min ``rule``. The convention names are those of chapter 11's table."""

QUICK_VARIANTS = ("rtol 1e-9", "sinusoid profile", "first-band rule")
"""The variants of a quick run (the quick inverse reproduction has only the sinusoid)."""

INVERSE_CLAIMS = ("C3", "C4", "C5")
ROBOT_CLAIMS = ("C10", "C11", "C12", "C13")
COMPARE_CLAIMS = ("C14", "C15", "C16", "C17", "C18", "C19")
EXTENDED_CLAIMS = ("C15", "C18", "C19")
"""Claims whose numbers involve the extended model (the only ones an extended-model
control flag can change)."""

NOT_TESTED = tuple(c for c in C.CLAIM_IDS
                   if c not in INVERSE_CLAIMS + ROBOT_CLAIMS + COMPARE_CLAIMS)

BASIS = {
    "C3": "one doubling 7 → 14 kN/m per simple model (fixed hip w = 0.54 m, fixed ankle "
          "w = 0.36 m), not the whole stiffness sweep",
    "C4": "the ledger's computation (the four widths at ω_n = 11 rad/s)",
    "C5": "the ledger's computation (the four widths at ω_n = 14 rad/s)",
    "C10": "the ledger's computation (the 50-model cohort of seed 1, fixed hip)",
    "C11": "the ledger's computation (the equal-ω_n robots, both simple models)",
    "C12": "the ledger's computation (the 50-model cohort of seed 1, fixed hip)",
    "C13": "the ledger's computation (the ten fresh models of seed 2, fixed hip)",
    **{c: "the ledger's computation (five sets, three models, passive and with stance PD)"
       for c in COMPARE_CLAIMS if c != "C19"},
    "C19": "the ledger's computation (the gain sweep at the benchmark set, three models)",
}
"""What each tested claim's verdict is computed from under the variants."""

_INVERSE_TASKS = ("width_", "k_")
"""The inverse reproduction's solves that the inverse claims need (no thresholds)."""


def variants(quick=False) -> list:
    """The variants of a full or quick run."""
    return [v for v in VARIANTS if not quick or v[0] in QUICK_VARIANTS]


def _changes(spec) -> dict:
    return dict(spec.get("params", {}))


def _inverse_set(spec) -> str:
    """The inverse reproduction's name of a convention change."""
    from .studies_why import _set_name

    return _set_name(_changes(spec))


# ---------------------------------------------------------------------------
# the solves
# ---------------------------------------------------------------------------
def _tol(rtol) -> dict:
    return {"rtol": rtol, "atol": rtol * 1e-2} if rtol else {}


def _compare_point(item) -> dict:
    """One search of the comparison under a variant (the columns of the comparison table)."""
    from ..analysis.search import min_stride_frequency
    from .studies_extended import ACTIVE_CONTROL, PARAM_SETS

    _, variant, name, model, active, changes, flags, rtol = item
    params = PARAM_SETS[name].replace(**changes)
    control = ACTIVE_CONTROL[model] if active else None
    if flags:  # the extended model's control flags (only the extended model takes them)
        control = {"active": bool(active), **flags}
    r = min_stride_frequency(params, model, control=control, **_tol(rtol))
    bands = r.bands
    return {"group": "compare", "variant": variant, "name": name, "model": model,
            "active": bool(active),
            "omega_min": bands[-1].omega_low if bands else math.nan,
            "omega_min_first": bands[0].omega_low if bands else math.nan,
            "edge_kind": bands[-1].lower.kind if bands else "", "n_bands": len(bands),
            "found": bool(r.found)}


def _gains_point(item) -> dict:
    """One search of the gain sweep (benchmark set) under a variant."""
    from ..analysis.search import min_stride_frequency
    from .studies_compare import gain_control

    _, variant, name, model, factor, changes, flags, rtol = item
    control = {**gain_control(model, factor), **flags}
    r = min_stride_frequency(BENCHMARK.replace(**changes), model, control=control, **_tol(rtol))
    d = r.to_dict()
    return {"group": "gains", "variant": variant, "name": name, "model": model,
            "active": True, "factor": factor, "omega_min": r.omega,
            "omega_min_first": d.get("omega_min_first_band", r.omega),
            "edge_kind": d.get("edge_kind", r.crossing), "n_bands": r.n_bands,
            "found": bool(r.found)}


def _inverse_point(item) -> dict:
    """One of the inverse reproduction's solves at a tolerance."""
    from .studies_why import _solve_task

    _, variant, name, kind, model, params, extra = item
    r = _solve_task((variant, name, kind, model, params, extra))
    return {"group": "inverse", "variant": variant, "name": name, "model": model,
            "active": "control" in extra, "omega_min": r.get("value", math.nan),
            "omega_min_first": r.get("first", math.nan), "edge_kind": r.get("edge", ""),
            "n_bands": math.nan}


def _robot_point(item) -> dict:
    """One robot of a committed cohort under a variant; a band reaching the scan's end is no
    edge (as in the cohort's own table)."""
    from ..analysis.search import min_stride_frequency

    group, variant, name, model, params, rtol, resolution = item
    r = min_stride_frequency(params, model, resolution=resolution, **_tol(rtol))
    d = r.to_dict()
    edge = r.crossing != "none"
    return {"group": group, "variant": variant, "name": name, "model": model,
            "active": False, "omega_min": r.omega if edge else math.nan,
            "omega_min_first": d.get("omega_min_first_band", r.omega) if edge else math.nan,
            "edge_kind": d.get("edge_kind", r.crossing), "n_bands": r.n_bands,
            "found": bool(r.found)}


ROBOT_GROUPS = ("fresh", "cohort", "same")
"""The committed robot tables the study searches again (:func:`robot_frame`)."""

ROBOT_RESOLUTION = {"fresh": 0.01, "cohort": 0.01, "same": 1e-3}
"""The search resolution (rad/s) each robot table was computed with."""

_POINTS = {"compare": _compare_point, "gains": _gains_point, "inverse": _inverse_point,
           **{g: _robot_point for g in ROBOT_GROUPS}}


def _point(item) -> dict:
    return _POINTS[item[0]](item)


def robot_frame(group: str, quick=False) -> pd.DataFrame:
    """A committed table of robots as its chapter reads it, one row per search with a
    ``name`` (``"<group>_<i>"``): ``fresh`` (chapter 8's fresh models, seed 2, fixed hip),
    ``cohort`` (chapter 7's 50 random models, seed 1, fixed hip), ``same`` (chapter 7's
    equal-ω_n robots, both simple models)."""
    from .studies import random_study, same_omega_study
    from .studies_why import FRESH_COHORT

    if group == "fresh":
        size = FRESH_COHORT["quick" if quick else "full"]
        df = random_study(n_models=size, seed=2, quick=quick).frame
        df = df[df.model == "fixed_hip"].sort_values("index")
        names = [f"fresh_{int(i)}" for i in df["index"]]
    elif group == "cohort":
        df = random_study(n_models=6 if quick else 50, seed=1, quick=quick).frame
        df = df[df.model == "fixed_hip"].sort_values("index")
        names = [f"cohort_{int(i)}" for i in df["index"]]
    elif group == "same":
        df = same_omega_study(quick=quick).frame
        df = df.sort_values(["model", "omega_n_target", "mass"], kind="stable")
        names = [f"same_{i}" for i in range(len(df))]
    else:
        raise ValueError(f"group must be one of {ROBOT_GROUPS}, got {group!r}")
    return df.assign(name=names).reset_index(drop=True)


def fresh_frame(quick=False) -> pd.DataFrame:
    """:func:`robot_frame` ``("fresh")``."""
    return robot_frame("fresh", quick)


def _params(row) -> ModelParams:
    return ModelParams.from_dict({k: row[k] for k in ModelParams.__dataclass_fields__})


def items(quick=False) -> list:
    """Every solve of the study: ``("compare", variant, set, model, active, changes, flags,
    rtol)``, ``("gains", variant, name, model, factor, changes, flags, rtol)``,
    ``("inverse", variant, task, kind, model, params, extra)`` or ``(group, variant, name,
    model, params, rtol, resolution)`` for a robot group."""
    from .studies_compare import GAIN_FACTORS, _sets
    from .studies_extended import MODELS
    from .studies_why import _tasks

    out = []
    sets = list(_sets(quick))
    robots = None
    factors = (1.0, 4.0) if quick else GAIN_FACTORS
    gain_models = ("fixed_hip", "fixed_ankle") if quick else MODELS
    for name, kind, spec in variants(quick):
        if kind == "rule":
            continue  # every search reports both rules
        rtol = spec.get("rtol")
        flags = spec.get("control", {})
        ch = _changes(spec)
        models = ("extended",) if flags else MODELS
        for s in sets:
            for m in models:
                for active in (False, True):
                    if rtol and active:
                        continue  # the C18 tolerance study has the controlled models
                    out.append(("compare", name, s, m, active, ch, flags, rtol))
        for m in gain_models:
            if flags and m != "extended":
                continue
            for f in factors:
                out.append(("gains", name, f"gains_{m}_{f:g}", m, f, ch, flags, rtol))
        if flags:
            continue  # the rest are simple models
        if robots is None:
            robots = {g: robot_frame(g, quick) for g in ROBOT_GROUPS}
        for g, df in robots.items():
            for r in df.to_dict("records"):
                out.append((g, name, r["name"], r["model"], _params(r).replace(**ch), rtol,
                            ROBOT_RESOLUTION[g]))
        if rtol:  # the inverse reproduction's solves at this tolerance
            for t in _tasks({}, [], with_extended=False,
                            omega_ns=(11.0,) if quick else (11.0, 14.0)):
                if t[0].startswith(_INVERSE_TASKS):
                    extra = {**t[4], **_tol(rtol)}
                    out.append(("inverse", name) + t[:4] + (extra,))
    return out


def item_key(it) -> tuple:
    """``(group, variant, name, model, active)`` of an item, as in the study's rows."""
    if it[0] == "compare":
        return it[:5]
    if it[0] == "inverse":
        return (it[0], it[1], it[2], it[4], "control" in it[6])
    if it[0] == "gains":
        return (it[0], it[1], it[2], it[3], True)
    return (it[0], it[1], it[2], it[3], False)


def robustness_study(recompute=False, quick=False, executor=None):
    """The solves the robustness column needs beyond the committed studies (see the module
    docstring): one row per search with ``group`` (``compare``, ``gains``, ``inverse``,
    ``fresh``, ``cohort``, ``same``), ``variant``, ``name`` (parameter set, task or robot),
    ``model``, ``active``, ``omega_min`` (lowest band), ``omega_min_first`` (first band
    from above), ``edge_kind``, ``n_bands`` and (gain sweep) ``factor``, ``found``.
    :func:`verdict_table` turns it into verdicts."""
    from .studies import _cached
    from .studies_compare import GAIN_FACTORS, _sets
    from .studies_why import FRESH_COHORT
    from ..analysis.sweeps import map_points

    def compute():
        its = items(quick)
        out = map_points(_point, its, executor=executor, progress=False, key=item_key)
        return out.drop(columns=[c for c in ("ok", "time_s", "error") if c in out])

    p = {"variants": [[n, k, s] for n, k, s in variants(quick)], "sets": list(_sets(quick)),
         "gain_factors": [1.0, 4.0] if quick else list(GAIN_FACTORS),
         "inverse_tasks": list(_INVERSE_TASKS),
         "robots": {"fresh": {"seed": 2, "n": FRESH_COHORT["quick" if quick else "full"]},
                    "cohort": {"seed": 1, "n": 6 if quick else 50}, "same": "chapter 7"},
         "resolution": ROBOT_RESOLUTION,
         "omega_ns": [11.0] if quick else [11.0, 14.0], "atol": "rtol / 100"}
    return _cached("robustness", p, compute, recompute, quick)


# ---------------------------------------------------------------------------
# from numbers to verdicts (the ledger's criteria)
# ---------------------------------------------------------------------------
def inverse_verdicts(nums: dict) -> dict:
    """``{claim: ledger row}`` of C3, C4 and C5 from the inverse reproduction's claim
    numbers (:func:`frontal.book.studies_why.claim_numbers`), by the ledger's criteria."""
    get = lambda k: nums.get(k, math.nan)  # noqa: E731
    d = pd.DataFrame([{"model": "fixed_hip", "hip_width": 0.54, "rise_pct": get("C3_fixed_hip")},
                      {"model": "fixed_ankle", "hip_width": 0.36,
                       "rise_pct": get("C3_fixed_ankle")}])
    sens = pd.DataFrame([{"model": "fixed_hip", "omega_n": wn, "w_from": w, "rise_pct": get(f)}
                         for wn, cid in ((11.0, "C4"), (14.0, "C5"))
                         for w, f in ((0.36, f"{cid}_narrow"), (0.54, f"{cid}_wide"))])
    rows = [C.assess_doubling(d), *C.assess_width_sensitivity(sens)]
    return {r["id"]: r for r in rows}


def robot_verdicts(robots: dict) -> dict:
    """``{claim: ledger row}`` of C10–C13 from the robot tables (``{"fresh": ..., "cohort":
    ..., "same": ...}``, each with ``omega_min`` in rad/s), by the ledger's criteria and
    fits (chapters 7 and 8); a missing table gives no rows."""
    from .regression import fit
    from .studies import derived_columns

    out = {}
    if robots.get("cohort") is not None:
        g = derived_columns(robots["cohort"].drop(columns=["omega_hat"], errors="ignore"))
        f = fit(g.omega_n, g.omega_min)
        b = f.band()
        hw = float(((b.pi_high - b.pi_low) / 2).mean())
        out["C10"] = C.assess_natural_frequency(f, hw, "fixed hip")
        out["C12"] = C.assess_dimensionless(fit(np.sqrt(g.k_hat), g.omega_hat))
    if robots.get("same") is not None:
        out["C11"] = C.assess_same_omega(robots["same"])
    if robots.get("fresh") is not None:
        fr = robots["fresh"]
        out["C13"] = C.assess_validation(fr.omega_pred - fr.omega_min)
    return out


def compare_verdicts(passive: pd.DataFrame, active: pd.DataFrame,
                     gains: pd.DataFrame | None = None) -> dict:
    """``{claim: ledger row}`` of C14–C18 (and C19 with ``gains``) from a passive and an
    active comparison (columns ``set``, ``model``, ``omega_min``) and a gain sweep (columns
    ``model``, ``factor``, ``omega_min``, ``found``), by the ledger's criteria."""
    from .studies_compare import assess_active, assess_passive

    rows = assess_passive(passive) + assess_active(passive, active, gains)
    return {r["id"]: r for r in rows}


def _inverse_numbers(inverse: pd.DataFrame, set_name: str, rule: str) -> dict | None:
    from .studies_why import BASE_EXT

    g = inverse[(inverse.set == set_name) & (inverse.rule == rule)
                & (inverse.extended == BASE_EXT)]
    if not len(g):
        return None
    return dict(zip(g.feature, pd.to_numeric(g.value, errors="coerce")))


def _solved_numbers(solves: pd.DataFrame, variant: str) -> dict | None:
    """The inverse claim numbers from this study's solves of one tolerance variant."""
    from .studies_why import claim_numbers

    g = solves[(solves.group == "inverse") & (solves.variant == variant)]
    if not len(g):
        return None
    return claim_numbers(dict(zip(g.name, g.omega_min.astype(float))), [], "lowest")


def _frame(rows: pd.DataFrame) -> pd.DataFrame:
    return rows.rename(columns={"name": "set"})[["set", "model", "omega_min"]]


def _first(df: pd.DataFrame, column="omega_min_first_band") -> pd.DataFrame:
    """A committed table under the first-band rule (no value where the lowest band has none)."""
    return df.assign(omega_min=df[column].where(np.isfinite(df.omega_min.astype(float))))


def _replaced(base: pd.DataFrame, solves: pd.DataFrame, group: str, variant: str):
    """``base`` with ``omega_min`` from this study's solves of ``group`` under ``variant``
    (matched by ``name``), or None when there are none."""
    g = solves[(solves.group == group) & (solves.variant == variant)]
    if not len(g):
        return None
    v = dict(zip(g.name, g.omega_min.astype(float)))
    return base.assign(omega_min=base.name.map(v))


def _gains_frame(solves, variant, base_gains, extended_only=False):
    g = solves[(solves.group == "gains") & (solves.variant == variant)]
    if not len(g):
        return None
    g = g[["model", "factor", "omega_min", "found"]]
    if extended_only:
        g = pd.concat([base_gains[base_gains.model != "extended"][list(g.columns)], g],
                      ignore_index=True)
    return g


def baseline_tables(quick=False) -> dict:
    """The committed tables the column compares with (computed where missing): the inverse
    reproduction, the comparisons, the C18 tolerance study, the gain sweep and the robots."""
    from .studies_compare import c18_tolerance_study, comparison_study, gain_study
    from .studies_why import inverse_study

    return {"inverse": inverse_study(quick=quick).frame,
            "passive": comparison_study(active=False, quick=quick).frame,
            "active": comparison_study(active=True, quick=quick).frame,
            "c18": c18_tolerance_study(quick=quick).frame,
            "gains": gain_study(quick=quick).frame,
            **{g: robot_frame(g, quick) for g in ROBOT_GROUPS}}


def verdict_table(solves: pd.DataFrame, base: dict, quick=False) -> pd.DataFrame:
    """One row per (tested claim, variant that can change it): ``claim``, ``variant``,
    ``kind``, ``verdict`` under the variant, ``baseline`` (the same computation under the
    baseline conventions), ``holds`` (the two equal), ``ours`` (the claim's number under
    the variant), ``baseline_ours`` and ``basis``. A variant whose numbers are missing has
    ``verdict`` "not computed" and ``holds`` False.

    ``solves``: :func:`robustness_study`'s table; ``base``: :func:`baseline_tables`.
    """
    from .studies_compare import first_band_frame

    inverse, passive, active = base["inverse"], base["passive"], base["active"]
    gains, c18 = base["gains"], base["c18"]
    robots = {g: base[g] for g in ROBOT_GROUPS}
    base_inv = _inverse_numbers(inverse, "baseline", "lowest")
    ref = {**(inverse_verdicts(base_inv) if base_inv is not None else {}),
           **robot_verdicts(robots), **compare_verdicts(passive, active, gains)}
    out = []
    for name, kind, spec in variants(quick):
        flags = spec.get("control")
        got = {}
        if not flags:  # the simple-model claims
            if kind == "rule":
                nums = _inverse_numbers(inverse, "baseline", "first")
                rb = {g: _first(df) for g, df in robots.items()}
            elif kind == "tolerance":
                nums = _solved_numbers(solves, name)
                rb = {g: _replaced(df, solves, g, name) for g, df in robots.items()}
            else:
                nums = _inverse_numbers(inverse, _inverse_set(spec), "lowest")
                rb = {g: _replaced(df, solves, g, name) for g, df in robots.items()}
            got.update(inverse_verdicts(nums) if nums is not None else {})
            got.update(robot_verdicts(rb))
        g = solves[(solves.group == "compare") & (solves.variant == name)]
        if kind == "rule":
            pv, av = first_band_frame(passive), first_band_frame(active)
            gv = gains.assign(omega_min=gains.omega_min_first_band)
        elif kind == "tolerance":
            ct = c18[np.isclose(c18.rtol.astype(float), spec["rtol"])]
            pv, av = _frame(g[~g.active.astype(bool)]), ct[["set", "model", "omega_min"]]
            gv = _gains_frame(solves, name, gains)
        elif flags:  # extended rows only; the simple models as at the baseline
            ext = g[g.model == "extended"]
            keep = ["set", "model", "omega_min"]
            pv = pd.concat([passive[passive.model != "extended"][keep],
                            _frame(ext[~ext.active.astype(bool)])], ignore_index=True)
            av = pd.concat([active[active.model != "extended"][keep],
                            _frame(ext[ext.active.astype(bool)])], ignore_index=True)
            gv = _gains_frame(solves, name, gains, extended_only=True)
            if not len(ext):
                pv = None
        else:
            pv, av = _frame(g[~g.active.astype(bool)]), _frame(g[g.active.astype(bool)])
            gv = _gains_frame(solves, name, gains)
        if pv is not None and len(pv) and len(av):
            got.update(compare_verdicts(pv, av, gv))
        for cid in INVERSE_CLAIMS + ROBOT_CLAIMS + COMPARE_CLAIMS:
            if flags and cid not in EXTENDED_CLAIMS:
                continue  # a flag of the extended model cannot change this claim
            out.append(_row(cid, name, kind, got.get(cid), ref.get(cid)))
    order = {c: i for i, c in enumerate(C.CLAIM_IDS)}
    df = pd.DataFrame(out)
    return (df.assign(_o=df.claim.map(order)).sort_values("_o", kind="stable")
            .drop(columns="_o").reset_index(drop=True))


def _row(cid, variant, kind, got, base) -> dict:
    b = base["verdict"] if base else "not computed"
    v = got["verdict"] if got else "not computed"
    return {"claim": cid, "variant": variant, "kind": kind, "verdict": v, "baseline": b,
            "holds": bool(got and base and v == b), "ours": got["ours"] if got else "",
            "baseline_ours": base["ours"] if base else "", "basis": BASIS[cid]}


def robustness_table(quick=False) -> pd.DataFrame:
    """:func:`verdict_table` from the cached studies (computed where missing)."""
    return verdict_table(robustness_study(quick=quick).frame, baseline_tables(quick), quick)


__all__ = ["VARIANTS", "INVERSE_CLAIMS", "ROBOT_CLAIMS", "COMPARE_CLAIMS", "NOT_TESTED",
           "robustness_study", "verdict_table", "robustness_table", "baseline_tables",
           "inverse_verdicts", "robot_verdicts", "compare_verdicts", "robot_frame", "items"]
