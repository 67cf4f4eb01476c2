"""The claims list page and the compact ledger the book's first page shows."""
from __future__ import annotations

import re
from pathlib import Path

import pandas as pd

from frontal.book import claims, tables

ROOT = Path(__file__).resolve().parent.parent


def test_claims_list_page_matches_the_claims():
    """book/claims_list.md is generated from frontal.book.claims.CLAIMS and must not drift."""
    page = ROOT / "book" / "claims_list.md"
    assert page.read_text() == claims.claims_list_markdown(), (
        "regenerate with: python -c \"from frontal.book import claims; "
        "open('book/claims_list.md', 'w').write(claims.claims_list_markdown())\"")


def test_every_claim_has_a_short_title_and_a_chapter():
    ids = [c[0] for c in claims.CLAIMS]
    assert set(claims.SHORT) == set(ids) == set(claims.TESTED_IN)
    for cid, ch in claims.TESTED_IN.items():
        nb = ROOT / "book" / f"{ch}.ipynb"
        assert nb.exists(), f"{cid}: chapter {ch} missing"
        assert f"({claims.anchor(cid)})=" in nb.read_text(), f"{cid}: no anchor in {ch}"


def _ledger(verdicts):
    rows = claims.ledger(directory="/nonexistent-frontal-dir")
    rows["verdict"] = verdicts
    rows["ours"] = ["a first clause; and a second one"] * len(rows)
    return rows


def test_compact_ledger_links_and_badges():
    v = (["reproduced", "partly", "not", "not yet computed"] * 5)[:19]
    html = claims.compact(_ledger(v))
    assert html.count("<tr>") == 20  # header + 19 claims
    for c in claims.CLAIM_IDS:
        assert f'href="claims_list.html#{c.lower()}"' in html
        assert f"#{claims.anchor(c)}\"" in html
    assert html.count("verdict-not-yet-computed") == v.count("not yet computed")
    assert "a second one" not in re.sub(r"<details>.*?</details>", "", html)  # only in the dropdown
    assert "a second one" in html


def test_summary_counts_follow_the_ledger():
    v = ["reproduced"] * 3 + ["not"] * 16
    text = claims.summary(_ledger(v))
    assert text.startswith("Of the paper's 19 claims, 3 are reproduced, 0 partly and 16 not.")
    assert "**Holds:** C1" in text and "Holds in part" not in text


def test_short_text_cuts_at_a_word():
    s = claims.short_text("word " * 40, limit=30)
    assert len(s) <= 32 and s.endswith("…") and "wor …" not in s


def test_table_rounds_flattens_and_names_units():
    df = pd.DataFrame({"mass": [50.0, 60.0], "model": ["fixed_hip", "fixed_ankle"],
                       "omega_min": [15.456353, float("nan")]})
    piv = df.pivot_table(index="mass", columns="model", values="omega_min")
    out = tables.flat(piv)
    assert list(out.columns)[0] == "mass $m$ (kg)"  # the index became a column with its unit
    html = tables.table(df, digits=4, missing="no_cycle").to_html()
    assert "15.46" in html and "15.456353" not in html and "—" in html
    assert "—: no stable cycle was found" in html  # the dash's meaning, under the table
    assert r"\(\omega_{s,\min}\) (rad/s)" in html and "fixed hip" in html
    assert 'class="tex2jax_process"' in html  # the page typesets the math in it


def test_rerun_box_lists_every_parameter_and_its_tables(tmp_path):
    """The box quotes the chapter's own parameters and defaults, the recorded run time and
    links each cache's CSV; a parameter the chapter does not have is not offered."""
    import json

    from frontal.book import rerun
    from frontal.book.cache import CacheEntry

    entry = CacheEntry(pd.DataFrame({"a": [1]}), {"key": "mass_sweep", "format": "csv",
                                                  "runtime_s": 125.0, "date": "2026-01-02T03:04:05"},
                       hit=True)
    box = rerun.rerun_box("07_natural_frequency", [entry], {"n_models": "cohort size"})
    assert "papermill book/07_natural_frequency.ipynb" in box
    assert "| `n_models` | `50` | cohort size |" in box and "| `seed` | `1` |" in box
    assert "2 min" in box and "2026-01-02" in box  # 125 s from the cache record
    assert "mass_sweep.csv" in box
    assert "strides" not in box
    times = tmp_path / "t.json"
    rerun.record_run_time("07_natural_frequency", "quick", 12.3, path=times)
    assert json.loads(times.read_text())["07_natural_frequency"]["quick"]["seconds"] == 12.3
    import pytest

    with pytest.raises(ValueError, match="mode"):
        rerun.record_run_time("x", "fast", 1.0, path=times)


def test_rerun_command_fits_a_phone_and_is_the_only_instruction():
    """The command is one command split with backslashes into lines a 390 px screen shows
    whole, runs from the repository root with the kernel in book/, and carries every
    parameter the chapter declares; the box gives no second, different rerun recipe."""
    from frontal.book import rerun

    for chapter in ("07_natural_frequency", "08_prediction", "02_models"):
        cmd = rerun.rerun_command(chapter)
        lines = cmd.split(" \\\n")
        assert len(lines) > 1 and all(len(ln) <= 60 for ln in lines), cmd
        flat = " ".join(ln.strip() for ln in lines)
        assert flat.startswith(f"papermill book/{chapter}.ipynb out.ipynb --cwd book "
                               "-p recompute True -p quick False")
        for k, v in rerun._defaults(chapter).items():
            if v != "None":
                assert f"-p {k} " in flat, (k, flat)
        box = rerun.rerun_box(chapter, [])
        assert "reproduce --chapter" not in box
        assert "<rerun-a-chapter>" in box  # the box links the page that says more


def test_short_text_never_ends_on_a_number_without_its_unit():
    s = claims.short_text("fixed hip vs fixed ankle threshold (l0 = 0.9 m): ω_n 8: 0.529 vs 0.247 m, "
                          "ω_n 11: 0.424 vs 0.184 m", limit=60)
    assert s.endswith("…")
    assert not re.search(r"\d …$", s), s
