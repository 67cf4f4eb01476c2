"""Which verdicts of the claims ledger are robust (chapter "Why the paper and this
reproduction disagree", section on robust verdicts).

Each claim's verdict is recomputed under :data:`VARIANTS`: the integrator tolerance
tightened or loosened by a factor 10 from its default (rtol 1e-10), and each
single-convention change of chapter 9 (the swing fraction, the retraction profile,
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
* **C13**: the ledger's ten fresh models (seed 2, fixed hip), solved here under each
  variant; the committed cohort gives the baseline and the first-band rule.
* **C14–C18** (:data:`COMPARE_CLAIMS`): the ledger's own comparison (five parameter
  sets, three models, passive and with the paper's stance PDs), solved here under each
  variant. The committed comparison gives the baseline and (from the same searches) the
  first-band rule; the C18 tolerance study gives the controlled models at both
  tolerances.
* The other claims rest on whole sweeps (mass, inertia, widths, thresholds, leg length,
  cohorts, gains); redoing them under nine variants would cost about as much as the whole
  book, so they are not tested here (:data:`NOT_TESTED`).

A variant that cannot change a claim's computation (the extended model's swing-hip PD
for a claim about the simple models) is not counted for that claim.
"""
from __future__ import annotations

import math

import numpy as np
import pandas as pd

from . import claims as C
from ..dynamics.params import ModelParams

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
flag, or the ω_s,min ``rule``. The convention names are those of chapter 9's table."""

QUICK_VARIANTS = ("rtol 1e-9", "sinusoid profile", "first-band rule")
"""The variants of a quick run (the quick inverse reproduction has only the sinusoid)."""

INVERSE_CLAIMS = ("C3", "C4", "C5")
FRESH_CLAIMS = ("C13",)
COMPARE_CLAIMS = ("C14", "C15", "C16", "C17", "C18")
EXTENDED_CLAIMS = ("C15", "C18")
"""Claims whose numbers involve the extended model (the only ones an extended-model
control flag can change)."""

NOT_TESTED = tuple(c for c in C.CLAIM_IDS
                   if c not in INVERSE_CLAIMS + FRESH_CLAIMS + COMPARE_CLAIMS)

BASIS = {
    "C3": "one doubling 7 → 14 kN/m per simple model (fixed hip w = 0.54 m, fixed ankle "
          "w = 0.36 m), not the whole stiffness sweep",
    "C4": "the ledger's computation (the four widths at ω_n = 11 rad/s)",
    "C5": "the ledger's computation (the four widths at ω_n = 14 rad/s)",
    "C13": "the ledger's computation (the fresh models of seed 2, fixed hip)",
    **{c: "the ledger's computation (five sets, three models, passive and with stance PD)"
       for c in COMPARE_CLAIMS},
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
def _compare_point(item) -> dict:
    """One search of the comparison under a variant (the columns of the comparison table)."""
    from ..analysis.search import min_stride_frequency
    from .studies_extended import ACTIVE_CONTROL, PARAM_SETS

    _, variant, name, model, active, changes, flags, rtol = item
    params = PARAM_SETS[name].replace(**changes)
    control = ACTIVE_CONTROL[model] if active else None
    if flags:  # the extended model's control flags (only the extended model takes them)
        control = {"active": bool(active), **flags}
    kw = {"rtol": rtol, "atol": rtol * 1e-2} if rtol else {}
    r = min_stride_frequency(params, model, control=control, **kw)
    bands = r.bands
    return {"group": "compare", "variant": variant, "name": name, "model": model,
            "active": bool(active),
            "omega_min": bands[-1].omega_low if bands else math.nan,
            "omega_min_first": bands[0].omega_low if bands else math.nan,
            "edge_kind": bands[-1].lower.kind if bands else "", "n_bands": len(bands)}


def _inverse_point(item) -> dict:
    """One of the inverse reproduction's solves at a tolerance."""
    from .studies_why import _solve_task

    _, variant, name, kind, model, params, extra = item
    r = _solve_task((variant, name, kind, model, params, extra))
    return {"group": "inverse", "variant": variant, "name": name, "model": model,
            "active": "control" in extra, "omega_min": r.get("value", math.nan),
            "omega_min_first": r.get("first", math.nan), "edge_kind": r.get("edge", ""),
            "n_bands": math.nan}


def _fresh_point(item) -> dict:
    """One fresh model (fixed hip) under a variant; a band reaching the scan's end is no edge."""
    from ..analysis.search import min_stride_frequency

    _, variant, index, params, rtol = item
    kw = {"rtol": rtol, "atol": rtol * 1e-2} if rtol else {}
    r = min_stride_frequency(params, "fixed_hip", **kw)
    d = r.to_dict()
    edge = r.crossing != "none"
    return {"group": "fresh", "variant": variant, "name": f"fresh_{index}", "model": "fixed_hip",
            "active": False, "omega_min": r.omega if edge else math.nan,
            "omega_min_first": d.get("omega_min_first_band", r.omega) if edge else math.nan,
            "edge_kind": d.get("edge_kind", r.crossing), "n_bands": r.n_bands}


_POINTS = {"compare": _compare_point, "inverse": _inverse_point, "fresh": _fresh_point}


def _point(item) -> dict:
    return _POINTS[item[0]](item)


def fresh_frame(quick=False) -> pd.DataFrame:
    """The fixed-hip rows of the fresh cohort (seed 2) as chapter 8 reads them."""
    from .studies import random_study
    from .studies_why import FRESH_COHORT

    size = FRESH_COHORT["quick" if quick else "full"]
    df = random_study(n_models=size, seed=2, quick=quick).frame
    return df[df.model == "fixed_hip"].sort_values("index").reset_index(drop=True)


def items(quick=False) -> list:
    """Every solve of the study: ``("compare", variant, set, model, active, changes, flags,
    rtol)`` or ``("inverse", variant, task, kind, model, params, extra)``."""
    from .studies_compare import _sets
    from .studies_extended import MODELS
    from .studies_why import _tasks

    out = []
    sets = list(_sets(quick))
    fresh = None
    for name, kind, spec in variants(quick):
        if kind == "rule":
            continue  # every search reports both rules
        rtol = spec.get("rtol")
        flags = spec.get("control", {})
        if flags:  # extended-model flags: the comparison's extended rows only
            for s in sets:
                for active in (False, True):
                    out.append(("compare", name, s, "extended", active, {}, flags, None))
            continue
        for s in sets:
            for m in MODELS:
                for active in (False, True):
                    if rtol and active:
                        continue  # the C18 tolerance study has the controlled models
                    out.append(("compare", name, s, m, active, _changes(spec), flags, rtol))
        if fresh is None:
            fresh = fresh_frame(quick)
        for r in fresh.to_dict("records"):
            p = ModelParams.from_dict({k: r[k] for k in ModelParams.__dataclass_fields__})
            out.append(("fresh", name, int(r["index"]), p.replace(**_changes(spec)), rtol))
        if rtol:  # the inverse reproduction's solves at this tolerance
            for t in _tasks({}, [], with_extended=False,
                            omega_ns=(11.0,) if quick else (11.0, 14.0)):
                if t[0].startswith(_INVERSE_TASKS):
                    extra = {**t[4], "rtol": rtol, "atol": rtol * 1e-2}
                    out.append(("inverse", name) + t[:4] + (extra,))
    return out


def robustness_study(recompute=False, quick=False, executor=None):
    """The solves the robustness column needs beyond the committed studies (see the module
    docstring): one row per search with ``group`` (``compare`` or ``inverse``),
    ``variant``, ``name`` (parameter set or inverse task), ``model``, ``active``,
    ``omega_min`` (lowest band), ``omega_min_first`` (first band from above),
    ``edge_kind`` and ``n_bands``. :func:`verdict_table` turns it into verdicts."""
    from .studies import _cached
    from ..analysis.sweeps import map_points

    from .studies_compare import _sets
    from .studies_why import FRESH_COHORT

    def compute():
        its = items(quick)
        out = map_points(_point, its, executor=executor, progress=False,
                         key=lambda it: it[:5] if it[0] == "compare" else it[:3])
        return out.drop(columns=[c for c in ("ok", "time_s", "error") if c in out])

    p = {"variants": [[n, k, s] for n, k, s in variants(quick)], "sets": list(_sets(quick)),
         "inverse_tasks": list(_INVERSE_TASKS),
         "fresh": {"seed": 2, "n": FRESH_COHORT["quick" if quick else "full"]},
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


def fresh_verdicts(fresh: pd.DataFrame, column="omega_min") -> dict:
    """``{"C13": ledger row}`` from fresh models (columns ``omega_pred`` and ``column``,
    rad/s), by the ledger's criterion on eq. 5 − computed."""
    return {"C13": C.assess_validation(fresh.omega_pred - fresh[column])}


def compare_verdicts(passive: pd.DataFrame, active: pd.DataFrame) -> dict:
    """``{claim: ledger row}`` of C14–C18 from a passive and an active comparison (columns
    ``set``, ``model``, ``omega_min``), by the ledger's criteria."""
    from .studies_compare import assess_active, assess_passive

    rows = assess_passive(passive) + assess_active(passive, active)
    return {r["id"]: r for r in rows}


def _inverse_numbers(inverse: pd.DataFrame, set_name: str, rule: str) -> dict | None:
    from .studies_why import BASE_EXT

    g = inverse[(inverse.set == set_name) & (inverse.rule == rule)
                & (inverse.extended == BASE_EXT)]
    if not len(g):
        return None
    return dict(zip(g.feature, pd.to_numeric(g.value, errors="coerce")))


def _solved_numbers(solves: pd.DataFrame, variant: str, quick=False) -> dict | None:
    """The inverse claim numbers from this study's solves of one tolerance variant."""
    from .studies_why import claim_numbers

    g = solves[(solves.group == "inverse") & (solves.variant == variant)]
    if not len(g):
        return None
    res = dict(zip(g.name, g.omega_min.astype(float)))
    return claim_numbers(res, [], "lowest")


def _frame(rows: pd.DataFrame) -> pd.DataFrame:
    return rows.rename(columns={"name": "set"})[["set", "model", "omega_min"]]


def verdict_table(solves: pd.DataFrame, inverse: pd.DataFrame, passive: pd.DataFrame,
                  active: pd.DataFrame, c18: pd.DataFrame, fresh: pd.DataFrame,
                  quick=False) -> pd.DataFrame:
    """One row per (tested claim, variant that can change it): ``claim``, ``variant``,
    ``kind``, ``verdict`` under the variant, ``baseline`` (the same computation under the
    baseline conventions), ``holds`` (the two equal), ``ours`` (the claim's number under
    the variant) and ``basis``. A variant whose numbers are missing (not in the tables
    given) has ``verdict`` "not computed" and ``holds`` False.

    ``solves``: :func:`robustness_study`; ``inverse``: the inverse reproduction's table;
    ``passive``, ``active``: the committed comparisons; ``c18``: the C18 tolerance study;
    ``fresh``: :func:`fresh_frame`.
    """
    from .studies_compare import first_band_frame

    base_inv = _inverse_numbers(inverse, "baseline", "lowest")
    base = {**(inverse_verdicts(base_inv) if base_inv is not None else {}),
            **fresh_verdicts(fresh), **compare_verdicts(passive, active)}
    pred = dict(zip(fresh["index"].astype(int).map(lambda i: f"fresh_{i}"), fresh.omega_pred))
    out = []
    for name, kind, spec in variants(quick):
        # the inverse claims (simple models only)
        if not spec.get("control"):
            if kind == "rule":
                nums = _inverse_numbers(inverse, "baseline", "first")
            elif kind == "tolerance":
                nums = _solved_numbers(solves, name, quick)
            else:
                nums = _inverse_numbers(inverse, _inverse_set(spec), "lowest")
            got = inverse_verdicts(nums) if nums is not None else {}
            for cid in INVERSE_CLAIMS:
                out.append(_row(cid, name, kind, got.get(cid), base.get(cid)))
            if kind == "rule":
                got = fresh_verdicts(fresh, "omega_min_first_band")
            else:
                f = solves[(solves.group == "fresh") & (solves.variant == name)]
                f = f.assign(omega_pred=f.name.map(pred))
                got = fresh_verdicts(f) if len(f) else {}
            for cid in FRESH_CLAIMS:
                out.append(_row(cid, name, kind, got.get(cid), base.get(cid)))
        # the comparison claims
        g = solves[(solves.group == "compare") & (solves.variant == name)]
        if kind == "rule":
            pv, av = first_band_frame(passive), first_band_frame(active)
        elif kind == "tolerance":
            ct = c18[np.isclose(c18.rtol.astype(float), spec["rtol"])]
            pv = _frame(g[~g.active.astype(bool)])
            av = ct[["set", "model", "omega_min"]]
            if not len(pv) or not len(av):
                pv = av = None
        elif spec.get("control"):  # extended rows only; the simple models as at the baseline
            ext = g[g.model == "extended"]
            pv = pd.concat([passive[passive.model != "extended"][["set", "model", "omega_min"]],
                            _frame(ext[~ext.active.astype(bool)])], ignore_index=True)
            av = pd.concat([active[active.model != "extended"][["set", "model", "omega_min"]],
                            _frame(ext[ext.active.astype(bool)])], ignore_index=True)
            if not len(ext):
                pv = av = None
        else:
            pv, av = _frame(g[~g.active.astype(bool)]), _frame(g[g.active.astype(bool)])
            if not len(pv):
                pv = av = None
        got = compare_verdicts(pv, av) if pv is not None else {}
        for cid in COMPARE_CLAIMS:
            if spec.get("control") and cid not in EXTENDED_CLAIMS:
                continue  # a flag of the extended model cannot change this claim
            out.append(_row(cid, name, kind, got.get(cid), base.get(cid)))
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
    from .studies_compare import c18_tolerance_study, comparison_study
    from .studies_why import inverse_study

    return verdict_table(robustness_study(quick=quick).frame,
                         inverse_study(quick=quick).frame,
                         comparison_study(active=False, quick=quick).frame,
                         comparison_study(active=True, quick=quick).frame,
                         c18_tolerance_study(quick=quick).frame, fresh_frame(quick),
                         quick=quick)


__all__ = ["VARIANTS", "INVERSE_CLAIMS", "FRESH_CLAIMS", "COMPARE_CLAIMS", "NOT_TESTED", "robustness_study",
           "verdict_table", "robustness_table", "inverse_verdicts", "fresh_verdicts",
           "compare_verdicts", "fresh_frame"]
