"""One fact, one value: the README's results and the book's names agree with the caches
and with each other."""
from __future__ import annotations

import json
import math
import re
from pathlib import Path

import pandas as pd

ROOT = Path(__file__).resolve().parent.parent
MODEL_ROWS = {"fixed hip": "fixed_hip", "fixed ankle": "fixed_ankle", "extended": "extended"}
NUMBER = re.compile(r"(?<![\w.])\d+(?:\.\d+)?")


def _section(text: str, title: str) -> str:
    start = text.index(title)
    nxt = text.find("\n## ", start + 1)
    return text[start: nxt if nxt > 0 else None]


def _matches(shown: str, values) -> bool:
    d = len(shown.split(".")[1]) if "." in shown else 0
    x = float(shown)
    return any(math.isfinite(v) and (round(v, d) == x or (d == 0 and math.floor(v) == x))
               for v in values)


def test_readme_results_table_is_the_cached_comparison():
    """Every number of the README's "What it finds" table (and the extended model's band
    list under it) is the benchmark row of the cached comparison, at the digits shown."""
    sec = _section((ROOT / "README.md").read_text(), "## What it finds")
    cmp = pd.read_csv(ROOT / "data" / "compare_passive.csv")
    bench = cmp[cmp["set"] == "benchmark"].set_index("model")
    b = bench.iloc[0]
    head = sec.splitlines()[0]
    for shown, v in (("80", b.mass), ("10", b.stiffness / 1000), ("0.9", b.leg_length),
                     ("0.45", b.hip_width)):
        assert shown in NUMBER.findall(head) and _matches(shown, [v]), head
    rows = [ln for ln in sec.splitlines() if ln.startswith("| ") and ln.split("|")[1].strip() in MODEL_ROWS]
    assert len(rows) == 3, rows
    for ln in rows:
        m = MODEL_ROWS[ln.split("|")[1].strip()]
        r = bench.loc[m]
        edges = [float(x) for x in re.findall(r"\d+\.\d+", str(r.band_edges))]
        values = [r.omega_min, r.omega_min / (2 * math.pi), r.omega_pred, r.upper_edge,
                  r.omega_min_first, r.upper_edge_first, *edges]
        cells = "|".join(ln.split("|")[2:])
        nums = [n for n in NUMBER.findall(cells) if n not in ("1",)]  # "multiplier through −1"
        assert nums, ln
        for n in nums:
            assert _matches(n, values), f"README {m}: {n} is not in the cache ({values})"
        assert _matches(NUMBER.findall(cells)[0], [r.omega_min])  # the first number is omega_s,min
    ext = bench.loc["extended"]
    listed = re.findall(r"\[(\d+\.\d+), (\d+\.\d+)\]", sec)
    cached = re.findall(r"\[(\d+\.\d+), (\d+\.\d+)\]", str(ext.bands))
    assert listed and listed == cached, (listed, cached)


def test_the_integrator_is_named_one_way():
    """Wherever the book or the README names the integrator, it is Dormand–Prince 8(5,3)."""
    texts = {p.name: p.read_text() for p in [ROOT / "README.md", *(ROOT / "book").glob("*.md")]}
    for nb in (ROOT / "book").glob("*.ipynb"):
        texts[nb.name] = "\n".join("".join(c["source"]) for c in json.loads(nb.read_text())["cells"]
                                   if c["cell_type"] == "markdown")
    seen = 0
    for name, text in texts.items():
        for m in re.finditer(r"Dormand[-–]Prince[^\n]{0,12}", text):
            seen += 1
            assert "8(5,3)" in m.group(0), f"{name}: {m.group(0)!r}"
    assert seen >= 2


def test_the_ledger_quotes_the_bisected_threshold_width():
    """C4 and C5's "threshold" in the ledger is the fixed-hip threshold width found by
    bisection (the value chapter 15 quotes), not the narrowest stable width of the
    hip-width grid, a different quantity that chapter 5 names as such."""
    led = pd.read_csv(ROOT / "data" / "claims.csv").set_index("id")
    thr = pd.read_csv(ROOT / "data" / "threshold_widths_models.csv")
    fh = thr[thr.model == "fixed_hip"].set_index("omega_n").w_min
    hw = pd.read_csv(ROOT / "data" / "hip_width_sweep.csv")
    for cid, wn in (("C4", 11.0), ("C5", 14.0)):
        found = re.findall(r"threshold (\d+\.\d+) m", str(led.loc[cid, "ours"]))
        if not found:  # a stable cycle at both widths: the ledger quotes no threshold
            continue
        assert _matches(found[0], [fh.loc[wn]]), (cid, found, fh.loc[wn])
        g = hw[(hw.model == "fixed_hip") & (hw.omega_n_target == wn) & hw.omega_min.notna()]
        grid = float(g.hip_width.min())
        assert not _matches(found[0], [grid]) or math.isclose(grid, fh.loc[wn], abs_tol=5e-4)


def test_the_width_ledger_names_only_the_widths_without_a_cycle():
    """C4/C5 name the widths of the narrow pair that lie below the threshold (and so have no
    stable cycle), not both widths whatever the threshold."""
    import math

    import numpy as np
    import pandas as pd

    from frontal.book import claims as C

    sens = pd.DataFrame([
        {"model": "fixed_hip", "omega_n": wn, "w_from": w, "rise_pct": r}
        for wn in (11.0, 14.0) for w, r in ((0.36, np.nan), (0.54, 0.2))])
    rows = {r["id"]: r["ours"] for r in C.assess_width_sensitivity(
        sens, thresholds={11.0: 0.424, 14.0: 0.343})}
    assert "no stable cycle at 0.34 m and 0.36 m: threshold 0.424 m" in rows["C4"]
    assert "no stable cycle at 0.34 m: threshold 0.343 m" in rows["C5"]
    rows = {r["id"]: r["ours"] for r in C.assess_width_sensitivity(
        sens, thresholds={11.0: math.nan, 14.0: 0.30})}
    assert "no stable cycle at 0.34 m or 0.36 m)" in rows["C4"]  # no threshold: said as unknown
    assert "threshold" not in rows["C5"]  # a threshold below the pair does not explain the gap
