"""The ledger's robustness column: verdicts under the tolerance and convention variants.

The count of a claim is the number of variants whose verdict equals the baseline's
(read from the study's table), and a variant that flips a verdict is counted as
changed. The baseline of the same computation gives the ledger's own verdict.
"""
from __future__ import annotations

import pandas as pd
import pytest

from frontal.book import claims as C
from frontal.book import studies_robust as R


@pytest.fixture(scope="module")
def inputs():
    return {"solves": R.robustness_study().frame, "base": R.baseline_tables()}


@pytest.fixture(scope="module")
def table(inputs):
    return R.verdict_table(**inputs)


def test_count_is_the_number_of_variants_with_the_baseline_verdict(table):
    rows = {r["id"]: r for r in C.robust_rows(table)}
    for cid in C.CLAIM_IDS:
        g = table[table.claim == cid]
        if not len(g):
            assert rows[cid]["robust"] == "not tested"
            continue
        same = int((g.verdict == g.baseline).sum())
        assert rows[cid]["holds"] == same
        assert rows[cid]["variants"] == len(g)
        assert rows[cid]["robust"] == f"holds in {same} of {len(g)} variants"
        assert rows[cid]["changed_by"].count(": ") == len(g) - same


def test_baseline_is_the_ledgers_verdict(table):
    """Where the column redoes the ledger's own computation, its baseline verdict is the
    ledger's; C3, from one doubling per model, happens to agree too."""
    led = C.load().set_index("id").verdict
    for cid in R.INVERSE_CLAIMS + R.ROBOT_CLAIMS + R.COMPARE_CLAIMS:
        base = set(table[table.claim == cid].baseline)
        assert base == {led[cid]}, (cid, base, led[cid])


def test_every_variant_is_computed_and_only_where_it_can_matter(table):
    assert "not computed" not in set(table.verdict)
    names = [v[0] for v in R.VARIANTS]
    flag = [v[0] for v in R.VARIANTS if v[2].get("control")]
    for cid, g in table.groupby("claim"):
        want = [n for n in names if n not in flag or cid in R.EXTENDED_CLAIMS]
        assert sorted(g.variant) == sorted(want), cid
    assert set(table.claim) == set(R.INVERSE_CLAIMS + R.ROBOT_CLAIMS + R.COMPARE_CLAIMS)
    assert not set(table.claim) & set(R.NOT_TESTED)


def test_a_variant_that_flips_a_verdict_is_counted_as_changed(inputs, table):
    """Make the fixed ankle equal to the fixed hip in every set under one variant: C14
    (fixed ankle within 1 % of the fixed hip) becomes "reproduced" there, so the count
    drops by one if it held before and that variant is named."""
    v = "damping ratio 0.05"
    s = inputs["solves"].copy()
    sel = (s.group == "compare") & (s.variant == v)
    fh = s[sel & (s.model == "fixed_hip")].set_index(["name", "active"]).omega_min
    fa = sel & (s.model == "fixed_ankle")
    s.loc[fa, "omega_min"] = [fh[(n, a)] for n, a in zip(s.name[fa], s.active[fa])]
    flipped = R.verdict_table(**{**inputs, "solves": s})
    row = flipped[(flipped.claim == "C14") & (flipped.variant == v)].iloc[0]
    assert row.verdict == "reproduced" and row.baseline == "not" and not row.holds
    before = {r["id"]: r for r in C.robust_rows(table)}["C14"]
    after = {r["id"]: r for r in C.robust_rows(flipped)}["C14"]
    was = bool(table[(table.claim == "C14") & (table.variant == v)].holds.iloc[0])
    assert after["holds"] == before["holds"] - int(was)
    assert f"{v}: not → reproduced" in after["changed_by"]


def test_robust_rows_from_a_constructed_table():
    t = pd.DataFrame([
        {"claim": "C3", "variant": "a", "verdict": "partly", "baseline": "partly", "holds": True},
        {"claim": "C3", "variant": "b", "verdict": "not", "baseline": "partly", "holds": False},
        {"claim": "C3", "variant": "c", "verdict": "partly", "baseline": "partly", "holds": True},
    ])
    rows = {r["id"]: r for r in C.robust_rows(t)}
    assert rows["C3"]["robust"] == "holds in 2 of 3 variants"
    assert rows["C3"]["changed_by"] == "b: partly → not"
    assert rows["C1"]["robust"] == "not tested"


def test_ledger_shows_the_recorded_column(tmp_path, table):
    """Recorded rows appear in the ledger and in its HTML; a row whose verdict is no longer
    the ledger's is shown as not tested."""
    led = C.load()
    led.to_csv(tmp_path / "claims.csv", index=False)
    rows = C.robust_rows(table)
    C.record_robust(rows, directory=tmp_path)
    out = C.ledger(directory=tmp_path).set_index("id")
    want = {r["id"]: r for r in rows}
    for cid in C.CLAIM_IDS:
        assert out.loc[cid, "robust"] == want[cid]["robust"]
    html = C.compact(C.ledger(directory=tmp_path))
    assert "holds in" in html and "changed by" in html
    stale = [dict(r, verdict="reproduced" if r["verdict"] != "reproduced" else "not")
             if r["id"] == "C14" else r for r in rows]
    C.record_robust(stale, directory=tmp_path)
    assert C.ledger(directory=tmp_path).set_index("id").loc["C14", "robust"] == "not tested"
