"""The claims ledger: the paper's claims C1–C19 against this implementation's numbers.

A chapter that tests a claim calls :func:`record` with one row per claim id
(the paper's value, ours, the difference, a verdict and the criterion used);
rows go to ``data/claims.csv`` during a full recompute, to ``claims.quick.csv``
in the quick-run directory for quick runs (so CI never overwrites the full
results), and to the scratch directory otherwise (see :mod:`frontal.book.cache`).
The read-merge-write runs under a file lock, so chapters recording at once
lose no row. :func:`ledger` joins them with the list of claims, :data:`CLAIMS`
(rendered in the book's appendix "The paper's claims", ``book/claims_list.md``,
by :func:`claims_list_markdown`); a claim without a row is "not yet computed".
Nothing in the ledger is typed by hand.

For every "not" and "partly" verdict, the chapter "Why the paper and this
reproduction disagree" writes one generated sentence with :func:`record_why`
(``data/claims_why.csv``); :func:`ledger` shows it as the ``why`` column, with
``why_link`` pointing at the section that shows its numbers. The same chapter
records with :func:`record_robust` (``data/claims_robust.csv``) whether each verdict
stays the same under a tighter and a looser integrator tolerance and under each
single-convention change (:mod:`frontal.book.studies_robust`); :func:`ledger` shows
it as the ``robust`` column ("holds in 7 of 9 variants", with the variants that change
it in ``robust_changed_by``).

Verdicts: ``reproduced`` (our number meets the paper's statement),
``partly`` (same direction or order of magnitude, but outside the stated
value), ``not`` (contradicted), ``not yet computed``. Each row says which
criterion decided it.
"""
from __future__ import annotations

import io
import math
import re

import numpy as np
import pandas as pd

from .cache import (QUICK_DIR, ROOT, SCRATCH_DIR, _atomic_write_bytes, data_dir, file_lock,
                    is_committed, note, recompute_requested)

CLAIMS = [
    ("C1", "mass", "ω_s,min falls as mass rises (50–100 kg), nonlinearly, in both simple models", "trend"),
    ("C2", "inertia", "torso roll inertia (r_g = 0.3 m) leaves ω_s,min nearly unchanged", "nearly identical"),
    ("C3", "stiffness", "doubling $k$ raises ω_s,min by about 30–40 % (6–20 kN/m), all models", "30–40 %"),
    ("C4", "hip width", "fixed hip, ω_n = 11 rad/s: $w$ 0.36 → 0.34 m raises ω_s,min 3 %; 0.54 → 0.52 m, 0.1 %", "3 %, 0.1 %"),
    ("C5", "hip width", "fixed hip, ω_n = 14 rad/s: the same reductions raise it 1 % and 0.04 %", "1 %, 0.04 %"),
    ("C6", "hip width", "fixed ankle: sensitive at narrow widths for low and high ω_n; at high ω_n wide hips need higher ω_s", "trend"),
    ("C7", "hip width", "a threshold width exists below which no stable cycle exists; larger for fixed hip than fixed ankle", "ordering"),
    ("C8", "threshold", "fixed hip: √l_eq/ρ_min linear in ω_n, R² = 0.997, slope ≈ 0.5, intercept ≈ 0, so $w_{\\min} \\approx 4\\sqrt{l_{eq}}/\\omega_n$", "eq. 3"),
    ("C9", "leg length", "leg length l0 (0.7–1.2 m) changes ω_s,min little; longer legs slightly higher", "trend"),
    ("C10", "natural frequency", "50 random models (Table I): ω_s,min linear in ω_n, R² = 0.99, narrow 95 % prediction band", "R² 0.99"),
    ("C11", "natural frequency", "equal ω_n from different $(m, k)$ gives identical ω_s,min (same l0, $w$)", "identical"),
    ("C12", "prediction", "$\\hat\\omega_s$ linear in $\\sqrt{\\hat k}$, R² = 0.99, slope ≈ 1, intercept ≈ 1, so ω_s,min ≈ ω_n + ω_p", "eqs. 4–5"),
    ("C13", "prediction", "10 fresh random models: predicted vs computed differ by at most about 1 rad/s (0.16 Hz)", "≤ 1 rad/s"),
    ("C14", "extended", "five parameter sets: fixed ankle and fixed hip within 1 % of each other", "< 1 %"),
    ("C15", "extended", "the extended model's ω_s,min is close to both simple models'", "closely aligned"),
    ("C16", "active", "fixed hip with stance-ankle PD (K_P = 150): improvement below 1 %", "< 1 %"),
    ("C17", "active", "fixed ankle with stance-hip PD (K_P = 300): ω_s,min about 85 % lower", "≈ 85 %"),
    ("C18", "active", "extended with stance PD: about 15 % better than the controlled fixed hip, short of the fixed ankle", "≈ 15 %"),
    ("C19", "active", "gains above the human quasi-stiffness range often destabilise all models", "trend"),
]
"""(id, section, claim, paper's figure): every checkable claim of the paper."""

SHORT = {
    "C1": "ω_s,min falls with mass, nonlinearly",
    "C2": "torso roll inertia changes little",
    "C3": "doubling $k$ raises ω_s,min 30–40 %",
    "C4": "hip-width sensitivity at ω_n = 11 rad/s",
    "C5": "hip-width sensitivity at ω_n = 14 rad/s",
    "C6": "fixed ankle: sensitive at narrow hips",
    "C7": "threshold width, fixed hip above fixed ankle",
    "C8": "threshold fit, eq. 3",
    "C9": "leg length changes ω_s,min little",
    "C10": "ω_s,min linear in ω_n over random models",
    "C11": "equal ω_n gives equal ω_s,min",
    "C12": "dimensionless fit, eqs. 4–5",
    "C13": "eq. 5 within 1 rad/s on fresh models",
    "C14": "fixed ankle and fixed hip within 1 %",
    "C15": "extended model close to the simple ones",
    "C16": "stance-ankle PD helps the fixed hip < 1 %",
    "C17": "stance-hip PD lowers fixed ankle ≈ 85 %",
    "C18": "extended with PD ≈ 15 % better than fixed hip",
    "C19": "high gains destabilise",
}
"""A short title per claim, for the compact ledger."""

PAPER_SECTION = {
    "mass": "Effect of mass and inertia", "inertia": "Effect of mass and inertia",
    "stiffness": "Effect of leg stiffness", "hip width": "Effect of hip width",
    "threshold": "Effect of hip width", "leg length": "Effect of maximum resting leg length",
    "natural frequency": "Effect of natural frequency",
    "prediction": "Minimum stride frequency prediction for feedforward stability",
    "extended": "Comparison with the extended model",
    "active": "Combination with active stance phase control",
}
"""The paper's section for each claim's ``section``."""

TESTED_IN = {
    "C1": "03_mass_inertia", "C2": "03_mass_inertia", "C3": "04_stiffness",
    "C4": "05_hip_width", "C5": "05_hip_width", "C6": "05_hip_width", "C7": "05_hip_width",
    "C8": "05_hip_width", "C9": "06_leg_length", "C10": "07_natural_frequency",
    "C11": "07_natural_frequency", "C12": "08_prediction", "C13": "08_prediction",
    "C14": "09_extended", "C15": "09_extended", "C16": "10_active", "C17": "10_active",
    "C18": "10_active", "C19": "10_active",
}
"""The chapter (notebook stem) whose section ``claim-cN`` tests each claim."""


def anchor(cid: str) -> str:
    """The HTML id of the section that tests claim ``cid`` (``"claim-c1"``)."""
    return f"claim-{cid.lower()}"


def claims_list_markdown() -> str:
    """The book's appendix page listing the claims (``book/claims_list.md``), from :data:`CLAIMS`."""
    out = ["(claims-list)=", "# The paper's claims", "",
           "Every quantitative or checkable claim of the paper, with the id the claims",
           "ledger of the [first page](index.ipynb) uses. Per id, the ledger gives",
           "the paper's value, ours, the difference, a verdict (reproduced / partly / not /",
           "not yet computed), the criterion that decided it, and a link to the section that",
           "tests it. A claim is never dropped for disagreeing.", "",
           "This page is generated from `frontal.book.claims.CLAIMS` by",
           "`frontal.book.claims.claims_list_markdown()`; a test keeps the two equal.", ""]
    from .tables import math_text

    titles = chapter_titles()
    for cid, section, text, paper in CLAIMS:
        ch = TESTED_IN[cid]
        first = text[0].upper() if text[0].isascii() and text[0].isalpha() else text[0]
        out += [f"({cid.lower()})=", f"## {cid}: {math_text(SHORT[cid])}", "",
                f"{math_text(first + text[1:])}.", "",
                f"- paper's figure: {paper}",
                f"- paper's section: *{PAPER_SECTION[section]}*",
                f"- tested in: {{ref}}`{titles.get(ch, ch)} <{anchor(cid)}>`", ""]
    return "\n".join(out)


def chapter_titles(book_dir=None) -> dict:
    """``{page stem: its first '# ' heading}`` for the pages under ``book/`` (notebooks
    and Markdown pages)."""
    import json
    from pathlib import Path

    book_dir = Path(book_dir) if book_dir else ROOT / "book"
    out = {}
    for md in sorted(book_dir.glob("*.md")):
        heads = [ln[2:].strip() for ln in md.read_text().splitlines() if ln.startswith("# ")]
        if heads:
            out[md.stem] = heads[0]
    for nb in sorted(book_dir.glob("*.ipynb")):
        try:
            cells = json.loads(nb.read_text())["cells"]
        except (OSError, ValueError, KeyError):
            continue
        for c in cells:
            if c.get("cell_type") != "markdown":
                continue
            heads = [ln[2:].strip() for ln in "".join(c["source"]).splitlines()
                     if ln.startswith("# ")]
            if heads:
                out[nb.stem] = heads[0]
                break
    return out

CLAIM_IDS = [c[0] for c in CLAIMS]
COLUMNS = ["id", "paper", "ours", "difference", "verdict", "criterion", "chapter"]
VERDICTS = ("reproduced", "partly", "not", "not yet computed")


def _path(quick=False, directory=None):
    d = data_dir(directory)
    if quick and directory is None and is_committed(d):
        d = QUICK_DIR  # quick rows never land in the committed data/
    return d / ("claims.quick.csv" if quick else "claims.csv")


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
    path = _write_path(quick, directory)
    if path.parent == SCRATCH_DIR:  # a normal run: data/ is not written
        committed = _read(_path(False, directory))
        merged = _merge(committed, new)[0]
        if set(COLUMNS) <= set(committed.columns) and \
                merged[COLUMNS].equals(committed[COLUMNS].reset_index(drop=True)):
            return merged  # data/claims.csv already says this
        note(f"claims of {chapter} differ from data/claims.csv; recorded into {SCRATCH_DIR} "
             "(data/ is rewritten only by 'python -m frontal reproduce --recompute')")
    # read, merge and write under one lock: two chapters recording at once lose no row
    with file_lock(path.parent, path.name):
        old = _read(path)
        out, payload = _merge(old, new)
        if _bytes_of(path) != payload:
            _atomic_write_bytes(path, payload)
    return out


def _merge(old: pd.DataFrame, new: pd.DataFrame):
    """``(table, csv bytes)``: ``old`` with the rows of ``new`` inserted or replaced."""
    old = old[~old["id"].isin(new["id"])]
    out = pd.concat([old, new[COLUMNS].astype(str)], ignore_index=True)
    out["_o"] = out["id"].map({c: i for i, c in enumerate(CLAIM_IDS)})
    out = out.sort_values("_o").drop(columns="_o").reset_index(drop=True)
    buf = io.StringIO()
    out.to_csv(buf, index=False)
    return out, buf.getvalue().encode()


def _bytes_of(path):
    try:
        return path.read_bytes()
    except OSError:
        return None


def _read(path) -> pd.DataFrame:
    try:
        return pd.read_csv(path, dtype=str, keep_default_na=False)
    except (FileNotFoundError, pd.errors.EmptyDataError):
        return pd.DataFrame(columns=COLUMNS)


def _write_path(quick=False, directory=None):
    """Where :func:`record` writes: as :func:`_path`, but the committed ``data/`` only
    during a full recompute (quick rows go to the quick directory, other rows to
    the scratch directory)."""
    from ..dynamics import validation

    path = _path(validation.flag("quick", quick), directory)
    if directory is None and is_committed(path.parent) and not recompute_requested():
        return SCRATCH_DIR / path.name
    return path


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
    return _join_robust(_join_why(pd.DataFrame(rows), quick, directory), quick, directory)


# ---------------------------------------------------------------------------
# the "why" column: a generated mechanism for each "not" / "partly" verdict
# ---------------------------------------------------------------------------
WHY_COLUMNS = ["id", "verdict", "why", "section", "evidence", "checks", "chapter"]
WHY_CHAPTER = "15_disagreements"
"""The chapter whose sections show the mechanisms with numbers."""


def _why_name(quick=False) -> str:
    return "claims_why.quick.csv" if quick else "claims_why.csv"


def _why_path(quick=False, directory=None):
    """Where the why rows are read: beside the ledger rows (:func:`_path`)."""
    return _path(quick, directory).with_name(_why_name(quick))


def load_why(quick=False, directory=None) -> pd.DataFrame:
    """The recorded "why" rows (possibly empty)."""
    try:
        w = pd.read_csv(_why_path(quick, directory), dtype=str, keep_default_na=False)
    except FileNotFoundError:
        return pd.DataFrame(columns=WHY_COLUMNS)
    for c in WHY_COLUMNS:  # tables written before the evidence column have none
        if c not in w:
            w[c] = ""
    return w[WHY_COLUMNS]


def record_why(rows, quick: bool = False, directory=None, chapter: str = WHY_CHAPTER) -> pd.DataFrame:
    """Write the "why" table (one row per claim id: ``id``, ``verdict``, ``why``, ``section``,
    and optionally ``evidence``, the generated text behind a sentence the chapter wrote, and
    ``checks``, the comparisons that sentence states).

    The table is generated whole from the current ledger, so it replaces the
    previous one. ``verdict`` is the verdict the sentence explains; ``section``
    is the label of the section of ``chapter`` that shows the numbers.
    """
    new = pd.DataFrame(list(rows))
    for c in WHY_COLUMNS:
        if c not in new and c != "chapter":
            new[c] = ""
    new = new[[c for c in WHY_COLUMNS if c != "chapter"]].fillna("")
    bad = set(new["id"]) - set(CLAIM_IDS)
    if bad:
        raise ValueError(f"unknown claim id(s) {sorted(bad)}")
    if new["id"].duplicated().any():
        raise ValueError(f"duplicate claim id(s) {sorted(set(new.id[new.id.duplicated()]))}")
    if (new["why"].astype(str).str.strip() == "").any():
        raise ValueError("every why row needs a sentence")
    new["chapter"] = chapter
    new["_o"] = new["id"].map({c: i for i, c in enumerate(CLAIM_IDS)})
    new = new.sort_values("_o").drop(columns="_o")
    buf = io.StringIO()
    new[WHY_COLUMNS].astype(str).to_csv(buf, index=False)
    payload = buf.getvalue().encode()
    # the ledger's write policy: data/ only during a full recompute
    path = _write_path(quick, directory).with_name(_why_name(quick))
    if path.parent == SCRATCH_DIR:
        if _bytes_of(_why_path(False, directory)) == payload:
            return new[WHY_COLUMNS]  # data/claims_why.csv already says this
        note(f"why sentences differ from data/claims_why.csv; recorded into {SCRATCH_DIR} "
             "(data/ is rewritten only by 'python -m frontal reproduce --recompute')")
    with file_lock(path.parent, path.name):
        if _bytes_of(path) != payload:
            _atomic_write_bytes(path, payload)
    return new[WHY_COLUMNS]


def why_link(row) -> str:
    """Relative URL of the section that shows a why row's numbers (pages of ``book/``)."""
    return f"{row['chapter']}.html#{row['section']}" if row["section"] else ""


def why_table(quick: bool = False, directory=None) -> pd.DataFrame:
    """The why rows with a ``link`` column and ``current`` (False when the ledger's verdict
    has changed since the sentence was generated)."""
    w = load_why(quick, directory)
    led = load(quick, directory).set_index("id")
    w["link"] = [why_link(r) for r in w.to_dict("records")] if len(w) else []
    w["current"] = [led.verdict.get(r.id, "") == r.verdict for r in w.itertuples()]
    return w


def _join_why(df: pd.DataFrame, quick, directory) -> pd.DataFrame:
    """Add the ``why`` and ``why_link`` columns to the ledger (empty where there is none)."""
    w = why_table(quick, directory)
    w = w[w.current] if len(w) else w
    why = dict(zip(w.id, w.why)) if len(w) else {}
    link = dict(zip(w.id, w.link)) if len(w) else {}
    ev = dict(zip(w.id, w.evidence)) if len(w) else {}
    df["why"] = [why.get(i, "") for i in df["id"]]
    df["why_link"] = [link.get(i, "") for i in df["id"]]
    df["why_evidence"] = [ev.get(i, "") for i in df["id"]]
    return df


def why_linked(df: pd.DataFrame) -> pd.DataFrame:
    """The ledger with its ``why`` sentences as HTML links to their evidence (for display)."""
    df = df.copy()
    if "why" in df and "why_link" in df:
        df["why"] = [f'<a href="{u}">{w}</a>' if w and u else w
                     for w, u in zip(df["why"], df["why_link"])]
    return df


# ---------------------------------------------------------------------------
# the "robust" column: does the verdict survive the tolerance and each convention?
# ---------------------------------------------------------------------------
ROBUST_COLUMNS = ["id", "verdict", "holds", "variants", "changed_by", "robust", "section",
                  "chapter"]
ROBUST_SECTION = "why-robust"
"""The label of the section of :data:`WHY_CHAPTER` that shows the variants' verdicts."""


def _robust_name(quick=False) -> str:
    return "claims_robust.quick.csv" if quick else "claims_robust.csv"


def robust_rows(table: pd.DataFrame) -> list:
    """One row per claim C1–C19 from a table of verdicts under variants (columns ``claim``,
    ``variant``, ``verdict``, ``baseline``, ``holds``; see
    :func:`frontal.book.studies_robust.verdict_table`).

    ``holds`` counts the variants whose verdict equals the baseline's, ``variants`` the
    variants computed for the claim, ``changed_by`` lists the others with their verdicts
    (``"rtol 1e-11: not → partly"``), and ``robust`` reads ``"holds in 7 of 9 variants"``
    (``"not tested"`` for a claim without rows). Where a reduced design stands in for the
    ledger's computation (column ``design_baseline``, its verdict under the baseline
    conventions) and gives another verdict than the ledger's, the variants cannot say
    whether the ledger's verdict holds: ``robust`` says so ("not tested: ...").
    """
    rows = []
    for cid in CLAIM_IDS:
        g = table[table.claim == cid] if len(table) else table
        if not len(g):
            rows.append({"id": cid, "verdict": "", "holds": 0, "variants": 0, "changed_by": "",
                         "robust": "not tested", "section": ROBUST_SECTION})
            continue
        if "design_baseline" in g:
            off = g[g.design_baseline != g.baseline]
            if len(off):
                r = off.iloc[0]
                rows.append({"id": cid, "verdict": str(r.baseline), "holds": 0,
                             "variants": int(len(g)), "changed_by": "",
                             "robust": f"not tested: its reduced design gives "
                                       f"\u201c{r.design_baseline}\u201d under the baseline "
                                       f"conventions, the ledger \u201c{r.baseline}\u201d",
                             "section": ROBUST_SECTION})
                continue
        held = g["holds"].astype(bool)
        changed = "; ".join(f"{r.variant}: {r.baseline} → {r.verdict}"
                            for r in g[~held].itertuples())
        rows.append({"id": cid, "verdict": str(g.baseline.iloc[0]), "holds": int(held.sum()),
                     "variants": int(len(g)), "changed_by": changed,
                     "robust": f"holds in {int(held.sum())} of {len(g)} variants",
                     "section": ROBUST_SECTION})
    return rows


def load_robust(quick=False, directory=None) -> pd.DataFrame:
    """The recorded robustness rows (possibly empty)."""
    try:
        return pd.read_csv(_path(quick, directory).with_name(_robust_name(quick)), dtype=str,
                           keep_default_na=False)
    except FileNotFoundError:
        return pd.DataFrame(columns=ROBUST_COLUMNS)


def record_robust(rows, quick: bool = False, directory=None,
                  chapter: str = WHY_CHAPTER) -> pd.DataFrame:
    """Write the robustness table (:func:`robust_rows`; it replaces the previous one), with
    the ledger's write policy (``data/`` only during a full recompute)."""
    new = pd.DataFrame(list(rows), columns=[c for c in ROBUST_COLUMNS if c != "chapter"])
    bad = set(new["id"]) - set(CLAIM_IDS)
    if bad:
        raise ValueError(f"unknown claim id(s) {sorted(bad)}")
    new["chapter"] = chapter
    buf = io.StringIO()
    new[ROBUST_COLUMNS].astype(str).to_csv(buf, index=False)
    payload = buf.getvalue().encode()
    path = _write_path(quick, directory).with_name(_robust_name(quick))
    if path.parent == SCRATCH_DIR:
        if _bytes_of(_path(False, directory).with_name(_robust_name(False))) == payload:
            return new[ROBUST_COLUMNS]
        note(f"robustness rows differ from data/claims_robust.csv; recorded into {SCRATCH_DIR} "
             "(data/ is rewritten only by 'python -m frontal reproduce --recompute')")
    with file_lock(path.parent, path.name):
        if _bytes_of(path) != payload:
            _atomic_write_bytes(path, payload)
    return new[ROBUST_COLUMNS]


def _join_robust(df: pd.DataFrame, quick, directory) -> pd.DataFrame:
    """Add ``robust``, ``robust_changed_by`` and ``robust_link`` to the ledger. A claim
    without a row, or whose recorded verdict differs from the ledger's (the ledger changed
    since), reads "not tested"."""
    r = load_robust(quick, directory)
    r = r.set_index("id") if len(r) else r
    verdict = dict(zip(df["id"], df["verdict"]))
    cur = {i: row for i, row in r.iterrows()
           if row["verdict"] == verdict.get(i) and row["robust"] != "not tested"} if len(r) else {}
    df["robust"] = [cur[i]["robust"] if i in cur else "not tested" for i in df["id"]]
    df["robust_changed_by"] = [cur[i]["changed_by"] if i in cur else "" for i in df["id"]]
    # every recorded row links to the section, which also says why a claim is not tested
    df["robust_link"] = [f"{r.loc[i, 'chapter']}.html#{r.loc[i, 'section']}"
                         if len(r) and i in r.index else "" for i in df["id"]]
    return df


def robust_cell(r) -> str:
    """The ledger's robustness cell (HTML): the count, linked to its section, and a dropdown
    with the variants that change the verdict."""
    import html

    e = html.escape
    text, link = getattr(r, "robust", ""), getattr(r, "robust_link", "")
    changed = getattr(r, "robust_changed_by", "")
    if not text:
        return ""
    cell = f'<a href="{e(link)}">{e(text)}</a>' if link else e(text)
    if changed:
        items = "".join(f"<li>{e(c)}</li>" for c in changed.split("; "))
        cell += f"<details><summary>changed by</summary><ul>{items}</ul></details>"
    return cell


BADGE_COLORS = {"reproduced": ("#1e7b34", "#ffffff"), "partly": ("#f3c623", "#1a1a1a"),
                "not": ("#b3261e", "#ffffff"), "not yet computed": ("#9e9e9e", "#ffffff")}
"""(background, text) colour of each verdict badge."""


def badge(verdict: str) -> str:
    """An HTML badge for a verdict."""
    import html

    bg, fg = BADGE_COLORS.get(verdict, ("#9e9e9e", "#ffffff"))
    return (f'<span class="verdict verdict-{verdict.replace(" ", "-")}" style="background:{bg};'
            f'color:{fg};border-radius:0.8em;padding:0.1em 0.6em;white-space:nowrap;'
            f'font-size:0.85em">{html.escape(verdict)}</span>')


def short_text(text: str, limit: int = 70) -> str:
    """The first clause of ``text`` (up to the first "; "), cut at a word before ``limit``."""
    t = str(text).split("; ")[0].strip()
    if len(t) <= limit:
        return t
    cut = t[:limit].rsplit(" ", 1)[0].rstrip(",:;(")
    # never end on a number whose unit or partner was cut off ("0.424 vs …", "15.46 …")
    while re.search(r"[\d.%]$", cut) and " " in cut:
        cut = cut.rsplit(" ", 1)[0].rstrip(",:;(=≈–→")
    return cut + " …"


def compact(df: pd.DataFrame | None = None, quick: bool = False, directory=None) -> str:
    """The compact ledger as an HTML table (for the book's first page).

    One row per claim: id (linked to the claims list), a short claim, the paper's
    figure, ours (first clause), a verdict badge and a link to the section that
    tests it, and the "why" sentence (for "not" and "partly" verdicts) linked to
    the section that shows its numbers, and the robustness count linked to the
    section that shows the variants (those that change the verdict in a dropdown).
    The full claim, our full result, the difference, the criterion and the why are
    in a dropdown under the short claim.
    """
    import html

    from .tables import math_text, words

    led = ledger(quick, directory) if df is None else df

    def e(text):  # escaped, symbols typeset, identifiers in words
        return math_text(words(html.escape(str(text))), html=True)

    titles = chapter_titles()
    rows = []
    for r in led.itertuples():
        ch = r.chapter or TESTED_IN.get(r.id, "")
        w, wl = getattr(r, "why", ""), getattr(r, "why_link", "")
        ev = getattr(r, "why_evidence", "") or ""
        why = e(w or "")  # the whole sentence, in the dropdown
        # the chapter's own sentence is short and shown whole; a generated one by its
        # first clause, cut at a word
        why_cell = (e(w) if ev else e(short_text(w, 90))) if w else ""
        if w and wl:
            why_cell += f' <a href="{html.escape(wl)}">(evidence)</a>'
            why += f' <a href="{html.escape(wl)}">(evidence)</a>'

        link = (f'<a href="{ch}.html#{anchor(r.id)}">{e(titles.get(ch, ch))}</a>'
                if ch else "")
        details = (f"<details><summary>{e(SHORT.get(r.id, r.claim))}</summary>"
                   f"<p><b>Claim.</b> {e(r.claim)}</p><p><b>Paper.</b> {e(r.paper)}</p>"
                   f"<p><b>Ours.</b> {e(r.ours)}</p>"
                   f"<p><b>Difference.</b> {e(r.difference)}</p>"
                   f"<p><b>Criterion.</b> {e(r.criterion or '—')}</p>"
                   + (f"<p><b>Why.</b> {why}</p>" if why else "")
                   + (f"<p><b>Evidence.</b> {e(ev)}</p>" if ev else "") + "</details>")
        rows.append(f'<tr><td><a href="claims_list.html#{r.id.lower()}">{r.id}</a></td>'
                    f"<td>{badge(r.verdict)}</td><td>{details}</td><td>{e(r.paper)}</td>"
                    f"<td>{e(short_text(r.ours))}</td><td>{link}</td><td>{why_cell}</td>"
                    f"<td>{robust_cell(r)}</td></tr>")
    head = ("<thead><tr><th>id</th><th>verdict</th><th>claim (click for the full text and "
            "the criterion)</th><th>paper</th><th>ours</th><th>tested in</th>"
            "<th>why (the mechanism; the full sentence in the dropdown)</th>"
            "<th>robust (same verdict under the tolerance and convention variants; those "
            "that change it in the dropdown)</th></tr></thead>")
    return ('<table class="ledger table tex2jax_process" style="font-size:0.85em">' + head + "<tbody>"
            + "".join(rows) + "</tbody></table>")


def summary(df: pd.DataFrame | None = None, quick: bool = False, directory=None) -> str:
    """A paragraph (Markdown) saying which claims hold and which do not, from the ledger."""
    led = ledger(quick, directory) if df is None else df
    groups = {v: led[led.verdict == v] for v in VERDICTS}

    from .tables import math_text

    def names(g):
        return "; ".join(f"{r.id} ({math_text(SHORT.get(r.id, r.claim))})" for r in g.itertuples())

    n = len(led)
    parts = [f"Of the paper's {n} claims, {len(groups['reproduced'])} are reproduced, "
             f"{len(groups['partly'])} partly and {len(groups['not'])} not"]
    if len(groups["not yet computed"]):
        parts[0] += f"; {len(groups['not yet computed'])} are not yet computed"
    parts[0] += "."
    if len(groups["reproduced"]):
        parts.append(f"**Holds:** {names(groups['reproduced'])}.")
    if len(groups["partly"]):
        parts.append(f"**Holds in part:** {names(groups['partly'])}.")
    if len(groups["not"]):
        parts.append(f"**Does not hold here:** {names(groups['not'])}.")
    if len(groups["not yet computed"]):
        parts.append(f"**Not yet computed:** {names(groups['not yet computed'])}.")
    return " ".join(parts)


def styled(df: pd.DataFrame):
    """The ledger as a pandas Styler with the verdict coloured."""
    colors = {"reproduced": "#d8f0d8", "partly": "#fff3c4", "not": "#f8d0d0",
              "not yet computed": "#eeeeee"}
    return (df.style.hide(axis="index")
            .map(lambda v: f"background-color: {colors.get(v, '')}", subset=["verdict"]))


# ---------------------------------------------------------------------------
# verdict helpers (the criteria, written once)
# ---------------------------------------------------------------------------
def pct(v, digits=2):
    """``"1.2 %"``, or ``"n/a"`` when ``v`` is not finite."""
    return "n/a" if v is None or not np.isfinite(v) else f"{v:.{digits}g} %"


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


# ---------------------------------------------------------------------------
# assessments: study tables -> ledger rows (criteria stated in each row)
# ---------------------------------------------------------------------------
def row(cid, ours, difference, verdict, criterion, paper=None) -> dict:
    """One ledger row for :func:`record` (``paper`` defaults to the paper's figure in :data:`CLAIMS`).

    For example, a chapter on the extended model records
    ``claims.record([claims.row("C15", "...", "...", "partly", "...")], "09_extended", quick=quick)``.
    """
    if verdict not in VERDICTS:
        raise ValueError(f"verdict must be one of {VERDICTS}, got {verdict!r}")
    paper = paper or dict((c[0], c[3]) for c in CLAIMS)[cid]
    return {"id": cid, "paper": paper, "ours": ours, "difference": difference,
            "verdict": verdict, "criterion": criterion}


def _quadratic_p(x, y):
    """p-value of the quadratic term of an OLS fit y ~ 1 + x + x²."""
    import statsmodels.api as sm

    x = np.asarray(x, float)
    xc = (x - x.mean()) / (x.std() or 1.0)
    X = np.column_stack([np.ones_like(xc), xc, xc ** 2])
    r = sm.OLS(np.asarray(y, float), X).fit()
    return float(r.pvalues[2]) if len(x) > 3 else float("nan")


def assess_mass(df):
    """C1 from the mass sweep."""
    dec, nonlin, n = 0, 0, 0
    for _, g in df.groupby(["model", "curve"]):
        g = g.sort_values("mass")
        y = g.omega_min.to_numpy()
        ok = np.isfinite(y)
        if ok.sum() < 3:
            continue
        n += 1
        dec += bool(np.all(np.diff(y[ok]) < 0))
        p = _quadratic_p(g.mass.to_numpy()[ok], y[ok])
        nonlin += bool(np.isfinite(p) and p < 0.05)
    v = ("reproduced" if n and dec == n and nonlin == n else
         "partly" if n and dec == n else "not")
    return row("C1", f"decreasing in {dec}/{n} curves; quadratic term significant in {nonlin}/{n}",
                "—", v, "reproduced: every curve strictly decreasing and its quadratic OLS term "
                "significant (p < 0.05); partly: decreasing only")


def assess_inertia(df):
    """C2 from the inertia sweep (curves 'no inertia' / 'r_g = 0.3 m'), per model."""
    worst, mean = {}, {}
    for (m, w), g in df.groupby(["model", "hip_width"]):
        m = f"{m}, w = {w:g} m"
        a = g[g.gyration_radius == 0].set_index("mass").omega_min
        b = g[g.gyration_radius > 0].set_index("mass").omega_min
        r = (100 * (b - a) / a).dropna()
        worst[m] = float(r.abs().max()) if len(r) else math.nan
        mean[m] = float(r.mean()) if len(r) else math.nan
    ok = {m: np.isfinite(w) and w <= 2 for m, w in worst.items()}
    v = "reproduced" if all(ok.values()) else ("partly" if any(ok.values()) else "not")
    ours = "; ".join(f"{m.replace('_', ' ')}: largest change {fmt(worst[m], 2)} % "
                     f"(mean {fmt(mean[m], 2)} %)" for m in worst)
    return row("C2", ours, ", ".join(f"{fmt(worst[m], 2)} %" for m in worst), v,
                "per model and hip width: 'nearly identical' if |change| <= 2 % at every mass; "
                "reproduced when every row meets it, partly when some do")


def assess_doubling(d):
    """C3 from :func:`frontal.book.studies.doubling_effect`, per model."""
    parts, vs = [], []
    if "hip_width" not in d:
        d = d.assign(hip_width=math.nan)
    for (m, w), g in d.groupby(["model", "hip_width"], dropna=False):
        m = f"{m}, w = {w:g} m"
        r = g.rise_pct.to_numpy()
        med = float(np.median(r))
        vs.append(in_range(med, 30, 40, slack=1.0))
        parts.append(f"{m.replace('_', ' ')}: median {fmt(med, 3)} % (range "
                     f"{fmt(float(r.min()), 3)}–{fmt(float(r.max()), 3)} %, {r.size} pairs)")
    meds = d.groupby(["model", "hip_width"], dropna=False).rise_pct.median()
    return row("C3", "; ".join(parts) if parts else "n/a",
                ", ".join(f"{fmt(v - 35, 2)}" for v in meds) + " points from the middle of 30–40 %",
                combine(vs) if vs else "not",
                "per model and hip width, the median rise over all (k, 2k) pairs: reproduced "
                "inside 30–40 %, partly within 20–50 %; the claim says 'all models', so every "
                "row must be reproduced for a full reproduction")


def assess_width_sensitivity(sens, thresholds=None):
    """C4 (omega_n = 11) and C5 (omega_n = 14), fixed hip."""
    rows = []
    paper = {11.0: (3.0, 0.1), 14.0: (1.0, 0.04)}
    for cid, wn in (("C4", 11.0), ("C5", 14.0)):
        s = sens[(sens.model == "fixed_hip") & np.isclose(sens.omega_n, wn)]
        narrow = s[np.isclose(s.w_from, 0.36)].rise_pct.iloc[0]
        wide = s[np.isclose(s.w_from, 0.54)].rise_pct.iloc[0]
        vs = [same_order(narrow, paper[wn][0]), same_order(wide, paper[wn][1])]
        ours = f"{pct(narrow)}, {pct(wide)}"
        if not np.isfinite(narrow):
            thr = thresholds.get(wn, math.nan) if thresholds is not None else math.nan
            below = [w for w in (0.34, 0.36) if w < thr] if np.isfinite(thr) else []
            if below:  # the widths of the pair below the threshold have no cycle
                ours += (f" (no stable cycle at {' and '.join(f'{w:.2f} m' for w in below)}:"
                         f" threshold {fmt(thr, 3)} m)")
            else:
                ours += " (no stable cycle at 0.34 m or 0.36 m)"
        rows.append(row(cid, ours, f"narrow {fmt(narrow - paper[wn][0], 2)}, wide "
                         f"{fmt(wide - paper[wn][1], 2)} points", combine(vs),
                         "each figure: reproduced within a factor 1.5 of the paper's, partly "
                         "within a factor 3; not when no stable cycle exists there"))
    return rows


def assess_fixed_ankle_width(df):
    """C6: fixed ankle, sensitive at narrow widths; omega_min rising at wide hips for high omega_n.

    Narrow-width sensitivity: -d ln(omega_min)/dw (per m) over the narrowest
    pair of stable widths (positive when narrowing raises omega_min),
    compared with the median |d ln(omega_min)/dw| over all neighbouring pairs.
    """
    a = df[df.model == "fixed_ankle"]
    narrow, typical, slopes = {}, {}, {}
    for wn, g in a.groupby("omega_n_target"):
        g = g.dropna(subset=["omega_min"]).sort_values("hip_width")
        if len(g) < 4:
            narrow[wn] = typical[wn] = slopes[wn] = math.nan
            continue
        w = g.hip_width.to_numpy()
        y = np.log(g.omega_min.to_numpy())
        d = np.diff(y) / np.diff(w)
        narrow[wn] = float(-d[0])
        typical[wn] = float(np.median(np.abs(d)))
        wide = g[g.hip_width >= g.hip_width.max() - 0.1 - 1e-9]
        slopes[wn] = float(np.polyfit(wide.hip_width, wide.omega_min, 1)[0])
    wns = sorted(narrow)
    lo, hi = wns[0], wns[-1]
    narrow_ok = all(np.isfinite(narrow[w]) and narrow[w] > 0 and narrow[w] > typical[w]
                    for w in wns)
    # "unlike models with lower natural frequencies": no rise at the lower omega_n
    wide_ok = bool(np.isfinite(slopes[hi]) and slopes[hi] > 0 and
                   np.isfinite(slopes[lo]) and slopes[lo] <= 0)
    wide_partly = bool(np.isfinite(slopes[hi]) and slopes[hi] > 0 and slopes[hi] > slopes[lo])
    v = ("reproduced" if narrow_ok and wide_ok else
         "partly" if narrow_ok or wide_ok or wide_partly else "not")
    ours = "; ".join(f"ω_n = {w:g}: narrowing at the narrowest stable pair raises ω_s,min by "
                     f"{fmt(100 * narrow[w], 2)} %/m (median |change| {fmt(100 * typical[w], 2)} %/m), "
                     f"slope over the widest 0.1 m {fmt(slopes[w], 2)} rad/s per m" for w in wns)
    return row("C6", ours, "—", v, "reproduced: at both ω_n narrowing the hips at the "
                "narrowest stable pair raises ω_s,min faster than the median rate, and over the "
                "widest 0.1 m ω_s,min rises with w at the higher ω_n but not at the lower one "
                "('unlike models with lower natural frequencies'); partly: one of the two, or "
                "a rise at both ω_n that is steeper at the higher one")


def assess_threshold_order(thr_models):
    """C7: threshold exists; fixed hip's larger than fixed ankle's."""
    t = thr_models.pivot_table(index="omega_n", columns="model", values="w_min")
    n = len(t)
    exists = int(t["fixed_hip"].notna().sum())
    larger = int((t["fixed_hip"] > t["fixed_ankle"]).sum())
    v = "reproduced" if exists == n and larger == n else ("partly" if larger or exists else "not")
    ours = ", ".join(f"ω_n {w:g}: {fmt(r.fixed_hip, 3)} vs {fmt(r.fixed_ankle, 3)} m"
                     for w, r in t.iterrows())
    return row("C7", f"fixed hip vs fixed ankle threshold (l0 = 0.9 m): {ours}",
                f"fixed hip larger at {larger}/{n} ω_n", v,
                "reproduced: a finite fixed-hip threshold at every ω_n and larger than the "
                "fixed-ankle one at every ω_n (a fixed-ankle threshold of 0.01 m means stable "
                "down to the bracket's lower end)")


def _fit_verdicts(f, slope, slope_tol, intercept, intercept_tol, r2):
    vs = [in_range(f.slope, slope - slope_tol, slope + slope_tol, slack=2.0),
          in_range(f.intercept, intercept - intercept_tol, intercept + intercept_tol, slack=2.0),
          "reproduced" if f.r2 >= r2 - 0.005 else ("partly" if f.r2 >= 0.95 else "not")]
    return combine(vs)


def threshold_fit(thr: pd.DataFrame):
    """C8's fit of a threshold table (columns ``omega_n``, ``w_min``, ``l_eq``,
    ``w_min_eq3``): ``(t, f, err)``, the rows with a finite threshold (with
    ``sqrt_leq_over_rho`` = √l_eq/ρ_min), the OLS :class:`~frontal.book.regression.Fit` of
    √l_eq/ρ_min on ω_n over them, and eq. 3's error (% of the computed width) per row."""
    from .regression import fit

    t = thr.dropna(subset=["w_min"])
    t = t.assign(sqrt_leq_over_rho=np.sqrt(t.l_eq.astype(float)) / (t.w_min / 2))
    return t, fit(t.omega_n, t.sqrt_leq_over_rho), 100 * (t.w_min_eq3 - t.w_min) / t.w_min


def assess_threshold_fit(f, max_eq3_error_pct):
    """C8 from the OLS of sqrt(l_eq)/rho_min on omega_n."""
    v = _fit_verdicts(f, 0.5, 0.05, 0.0, 0.25, 0.997)
    return row("C8", f"R² = {f.r2:.4f}, slope {f.slope:.3f} [{f.slope_ci[0]:.3f}, "
                      f"{f.slope_ci[1]:.3f}], intercept {f.intercept:.3f} "
                      f"[{f.intercept_ci[0]:.3f}, {f.intercept_ci[1]:.3f}]; eq. 3 off by up to "
                      f"{fmt(max_eq3_error_pct, 2)} %",
                f"slope {f.slope - 0.5:+.3f}, intercept {f.intercept:+.3f}, R² "
                f"{f.r2 - 0.997:+.4f}", v,
                "slope within 0.5 ± 0.05, intercept within 0 ± 0.25 (1/√m), R² >= 0.992 → "
                "reproduced each; within 3× those tolerances (R² >= 0.95) → partly")


def assess_leg_length(df):
    """C9: little change with l0, slightly higher for longer legs."""
    rel, pos, n = [], 0, 0
    for _, g in df.groupby(["model", "curve"]):
        g = g.dropna(subset=["omega_min"])
        if len(g) < 3:
            continue
        n += 1
        rel.append(100 * (g.omega_min.max() - g.omega_min.min()) / g.omega_min.mean())
        pos += bool(np.polyfit(g.leg_length, g.omega_min, 1)[0] > 0)
    worst = max(rel) if rel else math.nan
    small = np.isfinite(worst) and worst <= 10
    v = "reproduced" if small and pos == n else ("partly" if small or pos else "not")
    return row("C9", f"largest variation over 0.7–1.2 m: {fmt(worst, 2)} % of the mean; "
                      f"rising with l0 in {pos}/{n} curves", "—", v,
                "reproduced: variation <= 10 % of the mean in every curve and a positive "
                "OLS slope in every curve; partly: one of the two")


def assess_natural_frequency(f, band_halfwidth, model):
    """C10 from the OLS of omega_min on omega_n (random cohort)."""
    v = "reproduced" if f.r2 >= 0.985 else ("partly" if f.r2 >= 0.95 else "not")
    return row("C10", f"{model}: R² = {f.r2:.4f}, slope {f.slope:.3f}, intercept "
                       f"{f.intercept:.2f} rad/s, 95 % prediction band ± {band_halfwidth:.2f} "
                       f"rad/s (n = {f.n})", f"R² {f.r2 - 0.99:+.4f}", v,
                "R² >= 0.985 (0.99 to the paper's 2 digits) → reproduced, >= 0.95 → partly")


def assess_same_omega(df):
    """C11: spread of omega_min over (m, k) with equal omega_n."""
    spreads = []
    for _, g in df.groupby(["model", "omega_n_target"]):
        y = g.omega_min.dropna()
        if len(y) >= 2:
            spreads.append(100 * (y.max() - y.min()) / y.mean())
    worst = max(spreads) if spreads else math.nan
    v = ("reproduced" if worst <= 0.1 else "partly" if worst <= 1 else "not") \
        if np.isfinite(worst) else "not"
    return row("C11", f"largest spread {fmt(worst, 2)} % of ω_s,min", f"{fmt(worst, 2)} %", v,
                "spread (max − min)/mean over the masses: <= 0.1 % (the search resolution) → "
                "reproduced, <= 1 % → partly")


def assess_dimensionless(f):
    """C12 from the OLS of omega_hat on sqrt(k_hat)."""
    v = _fit_verdicts(f, 1.0, 0.1, 1.0, 0.2, 0.99)
    return row("C12", f"R² = {f.r2:.4f}, slope {f.slope:.3f} [{f.slope_ci[0]:.3f}, "
                       f"{f.slope_ci[1]:.3f}], intercept {f.intercept:.3f} "
                       f"[{f.intercept_ci[0]:.3f}, {f.intercept_ci[1]:.3f}]",
                f"slope {f.slope - 1:+.3f}, intercept {f.intercept - 1:+.3f}, R² "
                f"{f.r2 - 0.99:+.4f}", v,
                "slope within 1 ± 0.1, intercept within 1 ± 0.2, R² >= 0.985 → reproduced each; "
                "within 3× those tolerances (R² >= 0.95) → partly")


def assess_validation(dev):
    """C13 from |predicted - computed| (rad/s) on fresh models."""
    dev = np.asarray(dev, float)
    dev = dev[np.isfinite(dev)]
    worst = float(np.max(np.abs(dev))) if dev.size else math.nan
    v = in_range(worst, 0.0, 1.0, slack=1.0)
    return row("C13", f"largest |eq. 5 − computed| = {fmt(worst, 3)} rad/s "
                       f"({fmt(worst / (2 * math.pi), 2)} Hz), mean {fmt(float(np.mean(dev)), 3)} "
                       f"rad/s (signed), n = {dev.size}",
                f"{worst - 1.0:+.2f} rad/s beyond 1 rad/s" if np.isfinite(worst) else "n/a", v,
                "reproduced: largest deviation <= 1 rad/s; partly: <= 2 rad/s")


_row = row
