"""Tables as the book shows them: rounded, units in the headers, no index column, nothing cut off.

(And :func:`prose`: a generated sentence shown as text, not as program output.)

:func:`table` turns a result frame (or a pivot of one) into a pandas
``Styler``: a non-trivial index becomes ordinary columns, multi-level column
labels are joined, known column names get a readable header with their unit
(:data:`HEADERS`), floats are rounded to ``digits`` significant digits, and
cells wrap instead of being truncated.
"""
from __future__ import annotations

import math
import numbers
import re

import numpy as np
import pandas as pd

HEADERS = {
    "omega": "ω_s (rad/s)",
    "omega_min": "ω_s,min (rad/s)",
    "omega_min_lowest": "lowest band's lower edge (rad/s)",
    "omega_pred": "eq. 5: $\\omega_n+\\omega_p$ (rad/s)",
    "omega_n": "ω_n (rad/s)",
    "omega_n_target": "ω_n (rad/s)",
    "omega_p": "ω_p (rad/s)",
    "upper_edge": "upper edge (rad/s)",
    "crossing": "kind of the lower edge",
    "mass": "mass $m$ (kg)",
    "stiffness": "stiffness $k$ (N/m)",
    "leg_length": "leg length l0 (m)",
    "hip_width": "hip width $w$ (m)",
    "w_threshold": "threshold width $w$ (m)",
    "w_min": "threshold width w_min (m)",
    "w_min_eq3": "eq. 3: w_min (m)",
    "gyration_radius": "gyration radius r_g (m)",
    "max_multiplier": "largest multiplier |μ|",
    "rise_pct": "rise (%)",
    "change_pct": "change (%)",
    "difference_pct": "difference (%)",
    "margin_min": "smallest margin 1 − max|μ|",
    "margin_max": "largest margin 1 − max|μ|",
    "recommended_low": "recommended from (rad/s)",
    "recommended_high": "recommended to (rad/s)",
    "prediction": "eq. 5 (rad/s)",
    "leg_mass_offset": "leg-mass offset l_m (m)",
    "factor": "K_P / paper's K_P",
    "w_from": "$w$ from (m)",
    "w_to": "$w$ to (m)",
    "omega_from": "ω_s,min at $w$ from (rad/s)",
    "omega_to": "ω_s,min at $w$ to (rad/s)",
    "k_hat": "k̂ (−)",
    "omega_hat": "ω̂_s,min (−)",
    "found": "stable cycle found",
    "reason": "reason",
    "bands": "stable bands (rad/s)",
    "sqrt_leq_over_rho": "√l_eq/ρ_min ($\\sqrt{\\mathrm{m}}$/m)",
    "model": "model",
    "curve": "curve",
    "set": "parameter set",
    "variant": "variant",
    "index": "#",
    "rho_min": "half the threshold width ρ_min (m)",
    "omega_min_first_band": "first band's lower edge (rad/s)",
    "omega_ref": "reference ω_s (rad/s)",
    "max_multiplier_ref": "largest multiplier |μ| at the reference ω_s",
    "edge_kind": "what ends the band below",
    "edge_event": "the margin that vanishes there",
}
"""Readable headers (with units) for the column names the studies use."""

# ---------------------------------------------------------------------------
# symbols as math, identifiers as words: the one mapping every table and figure uses
# ---------------------------------------------------------------------------
SYMBOLS = {
    "ω̂_s,min": r"\hat\omega_{s,\min}", "ω_s,min": r"\omega_{s,\min}", "ω_max": r"\omega_{\max}",
    "ω_n²": r"\omega_n^2", "ω_n": r"\omega_n", "ω_p": r"\omega_p", "ω_s": r"\omega_s",
    "ω_b": r"\omega_b", "√l_eq/ρ_min": r"\sqrt{l_{eq}}/\rho_{\min}", "l_eq": r"l_{eq}",
    "ρ_min": r"\rho_{\min}", "w_min": r"w_{\min}", "r_g": "r_g", "l_m": "l_m", "l0": "l_0",
    "K_P": "K_P", "max |μ|": r"\max|\mu|", "max|μ|": r"\max|\mu|", "|μ|": r"|\mu|",
    "k̂": r"\hat k", "θ_a": r"\theta_a", "1 − max|μ|": r"1-\max|\mu|",
}
"""Plain-text symbols (as the studies' labels write them) and their TeX."""

_SYMBOL_RE = re.compile(r"(?<![\w$\\])(" + "|".join(
    re.escape(k) for k in sorted(SYMBOLS, key=len, reverse=True)) + r")(?![\w])")

WORDS = {
    # models and parameter sets
    "fixed_hip": "fixed hip", "fixed_ankle": "fixed ankle", "extended": "extended",
    "light_soft": "light, soft", "heavy_stiff": "heavy, stiff", "long_leg": "long leg",
    "heavy_soft": "heavy, soft",
    # convention variants
    "damping_ratio": "damping ratio", "swing_fraction": "swing fraction",
    "torso_offset": "torso offset", "gyration_radius": "gyration radius",
    "leg_length": "leg length",
    # how a stable band ends
    "scan_limit": "end of the scan", "solver_failure": "solver failure",
    "max_step": "largest step",
    # event margins that name an edge
    "stance_force_touchdown": "stance force before touchdown",
    "stance_force_min": "smallest stance force",
    "leading_force_touchdown": "leading-leg force after touchdown",
    "leading_force_min": "smallest leading-leg force",
    "trailing_force_dip": "trailing-leg force dip",
    "swing_lift": "swing-foot lift", "swing_clearance": "swing-foot clearance",
    "swing_dip": "swing-foot dip", "tilt_margin": "tilt margin",
    "double_support_time": "double-support time",
    # why no cycle exists
    "early_touchdown": "early touchdown", "leading_liftoff": "leading leg lifts off",
    "negative_touchdown_force": "negative touchdown force",
    "swing_foot_below_ground": "swing foot below ground", "no_orbit": "no cycle found",
    "no_liftoff": "no liftoff", "no_touchdown": "no touchdown",
    "max_steps": "step limit", "step_too_small": "step too small",
    # the fitted claim features
    "C3_fixed_hip": "C3, fixed hip", "C3_fixed_ankle": "C3, fixed ankle",
    "C4_narrow": "C4, narrow hips", "C4_wide": "C4, wide hips",
    "C5_narrow": "C5, narrow hips", "C5_wide": "C5, wide hips",
    "C8_11": "C8, ω_n = 11 rad/s", "C8_14": "C8, ω_n = 14 rad/s",
    "C13_0": "C13, fresh model 1", "C13_1": "C13, fresh model 2", "C13_2": "C13, fresh model 3",
    "claim_ssr": "squared residual of the claim", "ssr": "total squared residual",
    "omega_min": "ω_s,min", "omega_max": "ω_max", "t_liftoff": "liftoff time",
}
"""Words for the identifiers the studies write into their frames (the one mapping)."""

_WORD_RE = re.compile(r"(?<![\w.])(" + "|".join(
    re.escape(k) for k in sorted(WORDS, key=len, reverse=True)) + r")(?![\w])")


def words(text) -> str:
    """``text`` with every identifier of :data:`WORDS` replaced by its words."""
    return _WORD_RE.sub(lambda m: WORDS[m.group(1)], str(text)) if isinstance(text, str) else text


def math_text(text, html: bool = False) -> str:
    """``text`` with the plain-text symbols of :data:`SYMBOLS` as math: ``$...$`` (MyST
    and matplotlib mathtext), or ``\\(...\\)`` with ``html`` (inside HTML tables)."""
    if not isinstance(text, str):
        return text
    a, b = (r"\(", r"\)") if html else ("$", "$")
    parts = re.split(r"(\$[^$]+\$)", text)  # math already written as math stays as it is
    return "".join((a + q[1:-1] + b) if q.startswith("$") and q.endswith("$") and len(q) > 1
                   else _SYMBOL_RE.sub(lambda m: a + SYMBOLS[m.group(1)] + b, q)
                   for q in parts)


_VARIABLE_RE = re.compile(r"(?<![\w$\\])([A-Za-z])(?= = )")
"""A one-letter variable given a value in a label ("k = 10 kN/m, w = 0.36 m")."""


def label(text) -> str:
    """A figure or legend label as the book shows it: identifiers as words, symbols as math
    (a one-letter variable given a value, as in "k = 10 kN/m", in italics)."""
    if not isinstance(text, str):
        return text
    parts = re.split(r"(\$[^$]+\$)", words(text))  # math already written as math stays
    return math_text("".join(q if q.startswith("$") and len(q) > 1 else
                             _VARIABLE_RE.sub(r"$\1$", q) for q in parts))


_CSS = [
    {"selector": "", "props": "border-collapse: collapse; font-size: 0.85em;"},
    {"selector": "th", "props": "white-space: normal; text-align: left; vertical-align: bottom;"
                                " padding: 2px 8px; max-width: 14em;"},
    {"selector": "td", "props": "white-space: normal; padding: 2px 8px; max-width: 40em;"},
]


def header(name) -> str:
    """Readable header of a column name (tuples from pivots are joined with ", ")."""
    if isinstance(name, tuple):
        parts = [header(n) if i == 0 else _label(n) for i, n in enumerate(name)
                 if str(n) != ""]
        return ", ".join(parts)
    name = str(name)
    if name in HEADERS:
        return HEADERS[name]
    name = words(name)
    # an identifier becomes words; a header already written for people keeps its symbols
    return name.replace("_", " ") if name.isascii() and name.isidentifier() else name


def _label(v) -> str:
    if isinstance(v, str):
        v = words(v)
        return v.replace("_", " ") if v.isidentifier() else v
    if isinstance(v, float):
        return f"{v:g}"
    return str(v)


def round_sig(v, digits=4):
    """``v`` rounded to ``digits`` significant digits (non-finite values unchanged)."""
    if not isinstance(v, numbers.Real) or isinstance(v, bool) or not math.isfinite(v) or v == 0:
        return v
    return round(v, digits - 1 - int(math.floor(math.log10(abs(v)))))


DASH = "—"
"""How a table shows a cell without a value. It has one meaning per table, said under
the table (:data:`MISSING`); where one table holds missing values of two meanings, its
cells say them in words instead."""

MISSING = {
    "no_cycle": "no stable cycle was found",
    "not_computed": "not computed",
    "not_applicable": "does not apply",
    "no_threshold": "no threshold width below the widths scanned",
    "no_edge": "no upper edge: the band reaches the top of the scan",
    "no_case": "no robot falls in this group",
}
"""What a missing value means, by the key a table is given (``table(..., missing=key)``);
the one list every table of the book takes its words from."""

MISSING_SHORT = {"no_cycle": "no stable cycle", "not_computed": "not computed",
                 "not_applicable": "does not apply", "no_threshold": "none found",
                 "no_edge": "top of the scan", "no_case": "no robot"}
"""The same meanings as short words, for cells of a table that has more than one."""


def _is_missing(v) -> bool:
    return v is None or (isinstance(v, numbers.Real) and not isinstance(v, (bool, np.bool_))
                         and not math.isfinite(v))


def _fmt(digits):
    def f(v):
        if v is None or (isinstance(v, float) and math.isnan(v)):
            return DASH
        if isinstance(v, (bool, np.bool_)):
            return "yes" if v else "no"
        if isinstance(v, numbers.Integral):
            return f"{int(v):d}"
        if isinstance(v, numbers.Real):
            if not math.isfinite(v):
                return DASH
            r = round_sig(float(v), digits)
            if r == 0:
                return "0"
            dec = max(0, digits - 1 - int(math.floor(math.log10(abs(r)))))
            txt = f"{r:,.{dec}f}"
            return txt.rstrip("0").rstrip(".") if "." in txt else txt
        return math_text(words(v), html=True) if isinstance(v, str) else str(v)
    return f


def _fixed(decimals, fallback):
    """Floats with exactly ``decimals`` decimals (one precision for a quantity)."""
    def f(v):
        if isinstance(v, numbers.Real) and not isinstance(v, (bool, np.bool_, numbers.Integral)) \
                and math.isfinite(v):
            return f"{float(v):,.{decimals}f}"
        return fallback(v)
    return f


UNIT_DECIMALS = {"(rad/s)": 2}
"""Decimals of a quantity by the unit its header ends with: every stride frequency in
the book's tables has two (a table about convergence asks for more with ``decimals``)."""


def _level_label(name, value) -> str:
    """A column-level value with its quantity: ``omega_n_target``, 11 -> "ω_n = 11 rad/s"."""
    import re

    h = HEADERS.get(str(name)) if name is not None else None
    m = re.fullmatch(r"(.+?) \((.+)\)", h or "")
    if m and isinstance(value, numbers.Real) and not isinstance(value, bool):
        unit = m.group(2)
        return f"{m.group(1)} = {value:g}" + ("" if unit in ("−", "-") else f" {unit}")
    return _label(value)


def flat(df: pd.DataFrame) -> pd.DataFrame:
    """``df`` with a meaningful index moved into columns and readable column headers."""
    out = df.copy()
    if isinstance(out.columns, pd.MultiIndex) and any(n is not None for n in out.columns.names):
        names = out.columns.names
        out.columns = pd.MultiIndex.from_tuples(
            [tuple(_level_label(n, v) for n, v in zip(names, col)) for col in out.columns],
            names=[None] * len(names))
    if not isinstance(out.index, pd.RangeIndex) or out.index.name is not None:
        names = [n for n in out.index.names]
        if any(n is not None for n in names):
            out = out.reset_index()
        else:
            out = out.reset_index(drop=True)
    out.columns = [header(c) for c in out.columns]
    return out


def table(df: pd.DataFrame, digits: int = 4, headers: dict | None = None, caption: str | None = None,
          decimals: int | None = None, missing: str | dict | None = None):
    """The book's table: a Styler of :func:`flat` ``df`` rounded to ``digits`` significant digits.

    Parameters
    ----------
    df : pandas.DataFrame
        Any result frame or pivot; its index is shown as columns when it has a name.
    digits : int
        Significant digits of floats.
    headers : dict, optional
        Extra ``{column: header}`` renames, applied before the defaults.
    caption : str, optional
        Caption shown above the table.
    decimals : int, optional
        Decimals of the stride frequencies (columns in rad/s); default
        :data:`UNIT_DECIMALS`.
    missing : str or dict, optional
        What a missing (nan) value means: a key of :data:`MISSING` for every column, or
        ``{column: key}`` (columns as ``df`` names them, before ``headers``), with ``None``
        as the key of the other columns. Missing values show as :data:`DASH` with their
        meaning under the table; when they mean different things in one table, each
        cell says its meaning in words (:data:`MISSING_SHORT`). A table that shows a
        missing value without saying what it means warns
        (:class:`MissingMeaningWarning`); an unknown key is a ``ValueError``.

    Identifiers in cells become words (:data:`WORDS`) and symbols in headers and
    cells become math (:func:`math_text`), typeset in the page.
    """
    meaning = _missing_by_column(df, missing)
    if headers:
        df = df.rename(columns=headers)
        meaning = {headers.get(c, c) if not isinstance(c, tuple) else c: k
                   for c, k in meaning.items()}
    out = flat(df)
    keys = _flat_keys(df, meaning)  # the meaning of a missing value, per column of out
    shown = _say_what_is_missing(out, keys)
    base = _fmt(digits)
    fmts = []
    for c in out.columns:
        f = base
        for unit, dec in UNIT_DECIMALS.items():
            if str(c).endswith(unit):
                f = _fixed(dec if decimals is None else decimals, base)
        fmts.append(f)
    out.columns = [math_text(str(c), html=True) for c in out.columns]
    if out.columns.duplicated().any():
        raise ValueError(f"table columns must be unique after renaming, got {list(out.columns)}")
    sty = (out.style.hide(axis="index").format(dict(zip(out.columns, fmts)))
           .set_table_styles(_CSS).set_table_attributes('class="tex2jax_process"'))
    note = f"{DASH}: {MISSING[next(iter(shown))]}" if len(shown) == 1 else ""
    if caption or note:
        text = math_text(words(caption), html=True) if caption else ""
        if note:
            text += ("<br>" if text else "") + f'<span class="table-note">{note}</span>'
        sty = sty.set_caption(text)
    return sty


def _missing_by_column(df, missing) -> dict:
    """``{column of df: key of MISSING or None}`` from ``table``'s ``missing``."""
    keys = [missing] if isinstance(missing, str) or missing is None else list(missing.values())
    for k in keys:
        if k is not None and k not in MISSING:
            raise ValueError(f"missing must be one of {sorted(MISSING)} (or a dict of them), "
                             f"got {k!r}")
    if isinstance(missing, dict):
        unknown = [c for c in missing if c not in df.columns and c not in (df.index.names or [])]
        if unknown:
            raise ValueError(f"missing names columns {unknown} that the table does not have")
        return dict(missing)
    return {c: missing for c in df.columns}


def _flat_keys(df, meaning) -> list:
    """The meaning key of each column of :func:`flat` ``df``: its index columns first (they
    hold no missing values that need a meaning: None), then the data columns."""
    n_index = 0
    if not isinstance(df.index, pd.RangeIndex) or df.index.name is not None:
        if any(n is not None for n in df.index.names):
            n_index = df.index.nlevels
    cols = [meaning.get(c, meaning.get(c[0]) if isinstance(c, tuple) else None) for c in df.columns]
    return [None] * n_index + cols


class MissingMeaningWarning(UserWarning):
    """A table shows a missing value without saying what it means."""


def _say_what_is_missing(out: pd.DataFrame, keys: list) -> set:
    """The meanings of the missing values ``out`` shows (keys of :data:`MISSING`).

    A row without a stable cycle (a missing value in a ``no_cycle`` column) has no upper
    edge or vanishing event either: its ``no_edge`` and ``not_applicable`` cells mean the same. When the table holds
    missing values of more than one meaning, each such cell of ``out`` is replaced, in
    place, by its meaning in words (:data:`MISSING_SHORT`). A column that shows a missing
    value whose meaning the caller did not give: :class:`MissingMeaningWarning`, and the
    table shows bare dashes.
    """
    miss = out.apply(lambda c: c.map(_is_missing)).to_numpy()
    what = np.where(miss, np.array(keys, dtype=object)[None, :], None)
    primary = [j for j, k in enumerate(keys) if k == "no_cycle"]
    if primary:  # an edge or an event of a search that found no cycle: none either
        rows = miss[:, primary].any(axis=1)
        dependent = np.isin(what, ("no_edge", "not_applicable")) & rows[:, None]
        what[dependent] = "no_cycle"
    unsaid = sorted({str(out.columns[j]) for i, j in zip(*np.nonzero(miss)) if what[i, j] is None})
    if unsaid:
        import warnings

        warnings.warn(f"the table shows missing values in columns {unsaid} without saying what "
                      f"they mean: give missing= (one of {sorted(MISSING)})", MissingMeaningWarning,
                      stacklevel=3)
        return set()  # dashes without a note: the book's check of its tables flags them
    shown = {w for w in what[miss]}
    if len(shown) > 1:
        for i, j in zip(*np.nonzero(miss)):
            if out.dtypes.iloc[j] != object:
                out.isetitem(j, out.iloc[:, j].astype(object))
            out.iat[i, j] = MISSING_SHORT[what[i, j]]
    return shown


def power_text(x: float) -> str:
    """A power of ten as prose writes it: ``1e-9``, not ``1e-09``."""
    return f"{x:.0e}".replace("e-0", "e-").replace("e+0", "e")


_MD_SPECIAL = re.compile(r"([\\`*_\[\]<>|$#~])")
_CLAIM_ID = re.compile(r"^(C\d+) ")
_BLOCK_START = re.compile(r"^(\d{1,9})([.)])|^([-+=])")


def escape_markdown(text: str) -> str:
    """``text`` (one line) with what Markdown, MyST or the book's dollar math would read as
    markup backslash-escaped, so that it shows as written: inline markup anywhere, and a
    line start that would open a list or a heading ("- ", "+ ", "1. ", "2) ", "===")."""
    out = _MD_SPECIAL.sub(r"\\\1", str(text))
    return _BLOCK_START.sub(lambda m: (m.group(1) + "\\" + m.group(2)) if m.group(1)
                            else "\\" + m.group(3), out, count=1)


def prose(text: str, title: str | None = None):
    """A generated sentence (or several, one per line) as the book's text.

    Each line is a paragraph; a line that opens with a claim id (``"C4 ..."``)
    shows the id in bold. With ``title`` the paragraphs sit in a note box of that
    title. Returns an ``IPython.display.Markdown`` (the book renders cell Markdown
    as MyST).
    """
    from IPython.display import Markdown

    paras = []
    for line in str(text).splitlines():
        line = line.strip()
        if not line:
            continue
        m = _CLAIM_ID.match(line)
        paras.append(f"**{m.group(1)}** {escape_markdown(line[m.end():])}" if m
                     else escape_markdown(line))
    body = "\n\n".join(paras)
    if title:
        body = f":::{{admonition}} {escape_markdown(title)}\n:class: note\n\n{body}\n:::"
    return Markdown(body)
