"""How the book shows results: one colour per model, identifiers as words, symbols as math."""
from __future__ import annotations

import json
import re
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.colors as mcolors  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
import pytest  # noqa: E402

from frontal.book import plots, tables  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
MODELS = ("fixed_hip", "fixed_ankle", "extended")


def _same(a, b) -> bool:
    return np.allclose(mcolors.to_rgba(a)[:3], mcolors.to_rgba(b)[:3])


def test_palette_gives_each_model_its_own_colour():
    cols = [plots.model_color(m) for m in MODELS]
    assert len({mcolors.to_hex(c) for c in cols}) == 3
    assert all(not _same(c, plots.PAPER_COLOR) for c in cols)
    with pytest.raises(ValueError, match="model"):
        plots.model_color("fixed_knee")


def _lines_by_label(ax):
    return {h.get_label(): h for h in ax.get_lines() + list(ax.patches) if h.get_label()}


def test_per_model_figures_take_the_palette_colour():
    """A figure that draws models draws each in its palette colour, whatever the row order
    of its data (a groupby in alphabetical order once swapped two models' colours)."""
    gains = pd.DataFrame({"model": ["fixed_hip", "extended", "fixed_ankle"] * 2,
                          "factor": [1.0] * 3 + [2.0] * 3,
                          "omega_min": [15.0, 14.0, 13.0, 14.5, 13.5, 12.5],
                          "found": [True] * 6})
    fig, ax = plt.subplots()
    plots.gain_plot(ax, gains.iloc[::-1])
    for m in MODELS:
        (line,) = [ln for ln in ax.get_lines() if ln.get_label() == plots.MODEL_LABELS[m]]
        assert _same(line.get_color(), plots.MODEL_COLORS[m])
    plt.close(fig)

    vals = pd.DataFrame({"extended": [14.0, 15.0], "fixed_hip": [15.0, 16.0],
                         "fixed_ankle": [15.1, 16.1]}, index=["benchmark", "long_leg"])
    fig, ax = plt.subplots()
    plots.model_bars(ax, vals, prediction=[16.0, 17.0])
    for cont in ax.containers:
        m = {v: k for k, v in plots.MODEL_LABELS.items()}[cont.get_label()]
        assert all(_same(b.get_facecolor(), plots.MODEL_COLORS[m]) for b in cont)
    plt.close(fig)

    both = pd.DataFrame({"set": ["benchmark"] * 3, "model": list(MODELS),
                         "passive": [15.0, 15.1, 14.0], "active": [15.0, 14.0, 13.0]})
    fig, ax = plt.subplots()
    handles = plots.passive_active_bars(ax, both)
    for cont in ax.containers:
        for bar, m in zip(cont, both.model):
            assert _same(bar.get_facecolor(), plots.MODEL_COLORS[m])
    assert {h.get_label() for h in handles} >= {plots.MODEL_LABELS[m] for m in MODELS}
    plt.close(fig)


def _code_cells():
    for nb in sorted((ROOT / "book").glob("[0-9][0-9]_*.ipynb")):
        for cell in json.loads(nb.read_text())["cells"]:
            if cell["cell_type"] == "code":
                yield nb.name, "".join(cell["source"])


def test_no_chapter_picks_its_own_model_colours():
    """Model colours come from plots.MODEL_COLORS only: no chapter or package module maps a
    model to a colour itself, and no chapter plots one model per colour-cycle entry."""
    own_map = re.compile(r"[\"'](fixed_hip|fixed_ankle|extended)[\"']\s*:\s*[\"'](C\d|#|tab:)")
    cycle_by_model = re.compile(r"color\s*=\s*[\"']C\d[\"']\s+if\s+\w+\s*==\s*[\"']fixed_")
    for name, src in _code_cells():
        assert not own_map.search(src), name
        assert not cycle_by_model.search(src), name
        for line in src.splitlines():  # a per-model loop that leaves the colour to the cycle
            if re.search(r"label\s*=\s*\w+\.replace\(\"_\", \" \"\)", line):
                assert "color=" in line, f"{name}: {line.strip()}"
    for py in (ROOT / "frontal").rglob("*.py"):
        if py.name != "plots.py":
            assert not own_map.search(py.read_text()), py


def test_table_cells_and_headers_have_words_and_math():
    df = pd.DataFrame({"set": ["light_soft", "benchmark"], "model": ["fixed_hip", "extended"],
                       "edge_event": ["swing_lift", "stance_force_touchdown"],
                       "crossing": ["scan_limit", "flip"], "omega_min": [15.456353, 9.0],
                       "omega_n": [11.0, 14.0]})
    html = tables.table(df).to_html()
    body = re.sub(r"<style.*?</style>", "", html, flags=re.S)
    for ident in ("light_soft", "fixed_hip", "swing_lift", "stance_force_touchdown",
                  "scan_limit", "ω_n"):
        assert ident not in body, ident
    assert r"\(\omega_n\) (rad/s)" in body and "light, soft" in body
    # one precision for a stride frequency, whatever its size
    assert ">15.46<" in body and ">9.00<" in body


def test_math_text_leaves_written_math_and_words_alone():
    assert tables.math_text("ω_s,min at ω_n = 11 rad/s") == r"$\omega_{s,\min}$ at $\omega_n$ = 11 rad/s"
    assert tables.math_text("$\\omega_n$ and l0", html=True) == r"\(\omega_n\) and \(l_0\)"
    assert tables.math_text("the l0s and xω_n") == "the l0s and xω_n"
    assert tables.words("C13_0 at scan_limit") == "C13, fresh model 1 at end of the scan"


def test_merged_gains_show_one_value_per_gain():
    """A (model, gain) computed by both gain sweeps takes the active-control chapter's value,
    and the far sweep fills in the gains only it has."""
    from frontal.book.studies_why import merged_gains

    near = pd.DataFrame({"model": ["extended", "extended"], "factor": [1.0, 2.0],
                         "omega_min": [14.0901, 11.63], "found": [True, True]})
    far = pd.DataFrame({"model": ["fixed_hip", "extended", "extended"], "factor": [0.0, 1.0, 16.0],
                        "omega_min": [15.46, 14.0897, 11.42], "found": [True, True, True]})
    g = merged_gains(near, far)
    assert g.duplicated(["model", "factor"]).sum() == 0
    ext = g[g.model == "extended"].set_index("factor").omega_min
    assert ext[1.0] == 14.0901 and ext[2.0] == 11.63 and ext[16.0] == 11.42
    assert list(g.model)[0] == "fixed_hip"


def _cells(sty) -> list:
    return re.findall(r"<td[^>]*>([^<]*)</td>", sty.to_html())


def test_a_missing_value_has_one_meaning_said_under_its_table():
    """A table that shows a missing value says what it means (no stable cycle, no upper
    edge, ...): with one meaning, a dash and a note under the table; with two, each cell
    in words; a row without a stable cycle has no edge either; unsaid, a warning."""
    df = pd.DataFrame({"model": ["fixed_hip", "fixed_ankle", "extended"],
                       "omega_min": [15.4, np.nan, 14.0], "upper_edge": [25.1, np.nan, np.nan]})
    with pytest.warns(tables.MissingMeaningWarning, match="missing="):
        bare = tables.table(df)
    assert "table-note" not in bare.to_html()   # what the book's check of its tables flags
    with pytest.raises(ValueError, match="missing"):
        tables.table(df, missing="no_stable")
    both = tables.table(df, missing={"omega_min": "no_cycle", "upper_edge": "no_edge"})
    cells = _cells(both)
    assert cells[3:6] == ["fixed ankle", tables.MISSING_SHORT["no_cycle"], tables.MISSING_SHORT["no_cycle"]]
    assert cells[8] == tables.MISSING_SHORT["no_edge"]
    assert tables.DASH not in cells and "table-note" not in both.to_html()
    one = tables.table(df.iloc[:2], missing={"omega_min": "no_cycle", "upper_edge": "no_edge"})
    assert _cells(one)[3:6] == ["fixed ankle", tables.DASH, tables.DASH]
    assert f"{tables.DASH}: {tables.MISSING['no_cycle']}" in one.to_html()
    edge = tables.table(df.iloc[[0, 2]], missing={"omega_min": "no_cycle", "upper_edge": "no_edge"})
    assert f"{tables.DASH}: {tables.MISSING['no_edge']}" in edge.to_html()
    full = tables.table(df.iloc[[0]])  # nothing missing, nothing to say
    assert "table-note" not in full.to_html()


def _inside_legends(src: str) -> list:
    """Offsets of the ``.legend(...)`` calls in ``src`` placed inside their axes (no
    ``bbox_to_anchor`` among their arguments): such a legend may cover data."""
    out = []
    for m in re.finditer(r"\.legend\(", src):
        depth, j = 1, m.end()
        while depth and j < len(src):
            depth += {"(": 1, ")": -1}.get(src[j], 0)
            j += 1
        if "bbox_to_anchor" not in src[m.end():j]:
            out.append(m.start())
    return out

FIGURE_CHAPTERS = sorted(p.name for p in (ROOT / "book").glob("*.ipynb"))
"""The chapters whose figures this test reads: every one."""


def test_legends_sit_outside_the_axes():
    """Every legend of the shared plot functions and of the chapters' own figures is placed
    outside the axes (``plots.legend_below`` or an explicit anchor), so it covers no data."""
    found = []
    for name in FIGURE_CHAPTERS:
        nb = json.loads((ROOT / "book" / name).read_text())
        for i, c in enumerate(nb["cells"]):
            if c["cell_type"] == "code":
                src = "".join(c["source"])
                found += [f"{name} cell {i}: {src[k - 30:k + 40]!r}" for k in _inside_legends(src)]
    src = (ROOT / "frontal" / "book" / "plots.py").read_text()
    found += [f"plots.py line {src[:k].count(chr(10)) + 1}" for k in _inside_legends(src)]
    assert not found, "legends inside the axes:\n" + "\n".join(found)


def test_the_legend_check_finds_a_legend_inside_the_axes():
    assert len(_inside_legends('ax.legend(fontsize=7); bx.legend(handles=[Patch(color="r")], '
                               'loc="upper center", bbox_to_anchor=(0.5, 0))')) == 1


def test_a_legend_below_does_not_overlap_its_axes():
    fig, axs = plots.stacked(2, height=3.0)
    for ax in axs:
        for i in range(4):
            ax.plot([0, 1], [i, i + 1], label=f"curve {i}")
        ax.set_xlabel("x (m)")
        plots.legend_below(ax, fontsize=7)
    fig.tight_layout()
    fig.canvas.draw()
    r = fig.canvas.get_renderer()
    for ax in axs:
        leg, box = ax.get_legend().get_window_extent(r), ax.get_window_extent(r)
        assert leg.y1 <= box.y0 + 1, (leg, box)  # under the axes, not on the data
    low = axs[0].get_legend().get_window_extent(r)
    assert low.y0 >= axs[1].get_tightbbox(r).y1 - 1  # and not on the next panel either
    plt.close(fig)


def test_a_label_sets_one_letter_variables_as_math():
    assert tables.label("k = 10 kN/m, w = 0.36 m") == "$k$ = 10 kN/m, $w$ = 0.36 m"
    assert tables.label("fixed_hip, m = 80 kg") == "fixed hip, $m$ = 80 kg"
    # units, written math and longer names stay as they are
    assert tables.label("$k$ = 3 m") == "$k$ = 3 m"
    assert tables.label("ω_n = 11 rad/s") == r"$\omega_n$ = 11 rad/s"
    assert tables.label("mass = 80 kg") == "mass = 80 kg"
