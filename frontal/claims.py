"""The claims ledger: the paper's claims C1–C19 against this implementation's numbers.

A chapter that tests a claim calls :func:`record` with one row per claim id
(the paper's value, ours, the difference, a verdict and the criterion used);
rows go to ``data/claims.csv`` (``data/claims.quick.csv`` for quick runs, so
CI never overwrites the full results). :func:`ledger` joins them with the
list of claims (``shared/CLAIMS.md``); a claim without a row is "not yet
computed". Nothing in the ledger is typed by hand.

Verdicts: ``reproduced`` (our number meets the paper's statement),
``partly`` (same direction or order of magnitude, but outside the stated
value), ``not`` (contradicted), ``not yet computed``. Each row says which
criterion decided it.
"""
from __future__ import annotations

import io
import math

import numpy as np
import pandas as pd

from .cache import _atomic_write_bytes, data_dir

CLAIMS = [
    ("C1", "mass", "ω_s,min falls as mass rises (50–100 kg), nonlinearly, in both simple models", "trend"),
    ("C2", "inertia", "torso roll inertia (r_g = 0.3 m) leaves ω_s,min nearly unchanged", "nearly identical"),
    ("C3", "stiffness", "doubling k raises ω_s,min by about 30–40 % (6–20 kN/m), all models", "30–40 %"),
    ("C4", "hip width", "fixed hip, ω_n = 11 rad/s: w 0.36 → 0.34 m raises ω_s,min 3 %; 0.54 → 0.52 m, 0.1 %", "3 %, 0.1 %"),
    ("C5", "hip width", "fixed hip, ω_n = 14 rad/s: the same reductions raise it 1 % and 0.04 %", "1 %, 0.04 %"),
    ("C6", "hip width", "fixed ankle: sensitive at narrow widths for low and high ω_n; at high ω_n wide hips need higher ω_s", "trend"),
    ("C7", "hip width", "a threshold width exists below which no stable cycle exists; larger for fixed hip than fixed ankle", "ordering"),
    ("C8", "threshold", "fixed hip: √l_eq/ρ_min linear in ω_n, R² = 0.997, slope ≈ 0.5, intercept ≈ 0, so w_min ≈ 4√l_eq/ω_n", "eq. 3"),
    ("C9", "leg length", "l0 (0.7–1.2 m) changes ω_s,min little; longer legs slightly higher", "trend"),
    ("C10", "natural frequency", "50 random models (Table I): ω_s,min linear in ω_n, R² = 0.99, narrow 95 % prediction band", "R² 0.99"),
    ("C11", "natural frequency", "equal ω_n from different (m, k) gives identical ω_s,min (same l0, w)", "identical"),
    ("C12", "prediction", "ω̂_s linear in √k̂, R² = 0.99, slope ≈ 1, intercept ≈ 1, so ω_s,min ≈ ω_n + ω_p", "eqs. 4–5"),
    ("C13", "prediction", "10 fresh random models: predicted vs computed differ by at most about 1 rad/s (0.16 Hz)", "≤ 1 rad/s"),
    ("C14", "extended", "five parameter sets: fixed ankle and fixed hip within 1 % of each other", "< 1 %"),
    ("C15", "extended", "the extended model's ω_s,min is close to both simple models'", "closely aligned"),
    ("C16", "active", "fixed hip with stance-ankle PD (K_P = 150): improvement below 1 %", "< 1 %"),
    ("C17", "active", "fixed ankle with stance-hip PD (K_P = 300): ω_s,min about 85 % lower", "≈ 85 %"),
    ("C18", "active", "extended with stance PD: about 15 % better than the controlled fixed hip, short of the fixed ankle", "≈ 15 %"),
    ("C19", "active", "gains above the human quasi-stiffness range often destabilise all models", "trend"),
]
"""(id, section, claim, paper's figure), as in ``shared/CLAIMS.md``."""

CLAIM_IDS = [c[0] for c in CLAIMS]
COLUMNS = ["id", "paper", "ours", "difference", "verdict", "criterion", "chapter"]
VERDICTS = ("reproduced", "partly", "not", "not yet computed")


def _path(quick=False, directory=None):
    return data_dir(directory) / ("claims.quick.csv" if quick else "claims.csv")


def load(quick=False, directory=None) -> pd.DataFrame:
    """The recorded rows (possibly empty)."""
    try:
        return pd.read_csv(_path(quick, directory), dtype=str, keep_default_na=False)
    except FileNotFoundError:
        return pd.DataFrame(columns=COLUMNS)


def record(rows, chapter: str, quick: bool = False, directory=None) -> pd.DataFrame:
    """Insert or replace the rows of some claims (atomic rewrite of the CSV).

    ``rows``: iterable of dicts with ``id``, ``paper``, ``ours``,
    ``difference``, ``verdict`` and ``criterion``.
    """
    new = pd.DataFrame(list(rows))
    for c in COLUMNS:
        if c not in new:
            new[c] = chapter if c == "chapter" else ""
    new["chapter"] = chapter
    bad = set(new["id"]) - set(CLAIM_IDS)
    if bad:
        raise ValueError(f"unknown claim id(s) {sorted(bad)}")
    badv = set(new["verdict"]) - set(VERDICTS)
    if badv:
        raise ValueError(f"verdict must be one of {VERDICTS}, got {sorted(badv)}")
    old = load(quick, directory)
    old = old[~old["id"].isin(new["id"])]
    out = pd.concat([old, new[COLUMNS].astype(str)], ignore_index=True)
    out["_o"] = out["id"].map({c: i for i, c in enumerate(CLAIM_IDS)})
    out = out.sort_values("_o").drop(columns="_o")
    buf = io.StringIO()
    out.to_csv(buf, index=False)
    _atomic_write_bytes(_path(quick, directory), buf.getvalue().encode())
    return out


def ledger(quick: bool = False, directory=None) -> pd.DataFrame:
    """One row per claim C1–C19 (recorded values, or "not yet computed")."""
    rec = load(quick, directory).set_index("id")
    rows = []
    for cid, section, text, paper in CLAIMS:
        if cid in rec.index:
            r = rec.loc[cid]
            rows.append({"id": cid, "section": section, "claim": text,
                         "paper": r["paper"] or paper, "ours": r["ours"],
                         "difference": r["difference"], "verdict": r["verdict"],
                         "criterion": r["criterion"], "chapter": r["chapter"]})
        else:
            rows.append({"id": cid, "section": section, "claim": text, "paper": paper,
                         "ours": "—", "difference": "—", "verdict": "not yet computed",
                         "criterion": "", "chapter": ""})
    return pd.DataFrame(rows)


def styled(df: pd.DataFrame):
    """The ledger as a pandas Styler with the verdict coloured."""
    colors = {"reproduced": "#d8f0d8", "partly": "#fff3c4", "not": "#f8d0d0",
              "not yet computed": "#eeeeee"}
    return (df.style.hide(axis="index")
            .map(lambda v: f"background-color: {colors.get(v, '')}", subset=["verdict"]))


# ---------------------------------------------------------------------------
# verdict helpers (the criteria, written once)
# ---------------------------------------------------------------------------
def fmt(v, digits=3, unit=""):
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "n/a"
    return f"{v:.{digits}g}{(' ' + unit) if unit else ''}"


def in_range(v, lo, hi, slack=0.5):
    """reproduced inside [lo, hi]; partly within the range widened by ``slack`` × its width
    on each side; not otherwise (or when v is not finite)."""
    if v is None or not np.isfinite(v):
        return "not"
    if lo <= v <= hi:
        return "reproduced"
    w = (hi - lo) if hi > lo else abs(hi) or 1.0
    if lo - slack * w <= v <= hi + slack * w:
        return "partly"
    return "not"


def same_order(ours, paper):
    """reproduced within a factor 1.5 of the paper; partly within a factor 3 (same sign)."""
    if ours is None or not np.isfinite(ours) or ours * paper <= 0:
        return "not"
    r = max(ours / paper, paper / ours)
    return "reproduced" if r <= 1.5 else ("partly" if r <= 3 else "not")


def combine(verdicts):
    """All reproduced -> reproduced; all not -> not; else partly."""
    v = list(verdicts)
    if all(x == "reproduced" for x in v):
        return "reproduced"
    if all(x == "not" for x in v):
        return "not"
    return "partly"
