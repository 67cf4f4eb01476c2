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
    "omega_pred": "eq. 5: ω_n + ω_p (rad/s)",
    "omega_n": "ω_n (rad/s)",
    "omega_n_target": "ω_n (rad/s)",
    "omega_p": "ω_p (rad/s)",
    "upper_edge": "upper edge (rad/s)",
    "crossing": "lower edge",
    "mass": "m (kg)",
    "stiffness": "k (N/m)",
    "leg_length": "l0 (m)",
    "hip_width": "w (m)",
    "w_threshold": "threshold w (m)",
    "w_min": "threshold w_min (m)",
    "w_min_eq3": "eq. 3 w_min (m)",
    "gyration_radius": "r_g (m)",
    "max_multiplier": "max |μ|",
    "rise_pct": "rise (%)",
    "change_pct": "change (%)",
    "difference_pct": "difference (%)",
    "margin_min": "smallest margin 1 − max|μ|",
    "margin_max": "largest margin 1 − max|μ|",
    "recommended_low": "recommended from (rad/s)",
    "recommended_high": "recommended to (rad/s)",
    "prediction": "eq. 5 (rad/s)",
    "leg_mass_offset": "l_m (m)",
    "factor": "K_P / paper's K_P",
    "w_from": "w from (m)",
    "w_to": "w to (m)",
    "omega_from": "ω_s,min at w from (rad/s)",
    "omega_to": "ω_s,min at w to (rad/s)",
    "k_hat": "k̂ (−)",
    "omega_hat": "ω̂_s,min (−)",
    "found": "stable cycle found",
    "reason": "reason",
    "bands": "stable bands (rad/s)",
    "sqrt_leq_over_rho": "√l_eq/ρ_min (√m/m)",
    "model": "model",
    "curve": "curve",
    "set": "set",
    "variant": "variant",
    "index": "#",
}
"""Readable headers (with units) for the column names the studies use."""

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
    return HEADERS.get(str(name), str(name).replace("_", " "))


def _label(v) -> str:
    if isinstance(v, str):
        return v.replace("_", " ") if v.isidentifier() else v
    if isinstance(v, float):
        return f"{v:g}"
    return str(v)


def round_sig(v, digits=4):
    """``v`` rounded to ``digits`` significant digits (non-finite values unchanged)."""
    if not isinstance(v, numbers.Real) or isinstance(v, bool) or not math.isfinite(v) or v == 0:
        return v
    return round(v, digits - 1 - int(math.floor(math.log10(abs(v)))))


def _fmt(digits):
    def f(v):
        if v is None or (isinstance(v, float) and math.isnan(v)):
            return "—"
        if isinstance(v, (bool, np.bool_)):
            return "yes" if v else "no"
        if isinstance(v, numbers.Integral):
            return f"{int(v):d}"
        if isinstance(v, numbers.Real):
            if not math.isfinite(v):
                return "—"
            r = round_sig(float(v), digits)
            if r == 0:
                return "0"
            dec = max(0, digits - 1 - int(math.floor(math.log10(abs(r)))))
            txt = f"{r:,.{dec}f}"
            return txt.rstrip("0").rstrip(".") if "." in txt else txt
        return str(v).replace("_", " ") if isinstance(v, str) and v in _MODEL_WORDS else str(v)
    return f


_MODEL_WORDS = {"fixed_hip", "fixed_ankle", "extended"}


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


def table(df: pd.DataFrame, digits: int = 4, headers: dict | None = None, caption: str | None = None):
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
    """
    if headers:
        df = df.rename(columns=headers)
    out = flat(df)
    sty = (out.style.hide(axis="index").format(_fmt(digits))
           .set_table_styles(_CSS))
    if caption:
        sty = sty.set_caption(caption)
    return sty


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
