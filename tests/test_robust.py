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
    for cid in R.TESTED:
        base = set(table[table.claim == cid].baseline)
        assert base == {led[cid]}, (cid, base, led[cid])


def test_reduced_designs_give_the_ledgers_verdict(inputs, table):
    """The sweep claims' variants redo a subset of each sweep's grid; under the baseline
    conventions that subset gives the ledger's verdict (read from the committed sweeps),
    and every variant row is compared with it."""
    led = C.load().set_index("id").verdict
    check = R.design_check(inputs["base"])
    assert sorted(check) == sorted(R.SWEEP_CLAIMS)
    for cid, (whole, reduced) in check.items():
        assert whole == reduced == led[cid], (cid, whole, reduced, led[cid])
    g = table[table.claim.isin(R.SWEEP_CLAIMS)]
    assert (g.design_baseline == g.baseline).all()
    # each design is a part of its committed sweep, solved under every non-rule variant
    solves = inputs["solves"]
    for grp in R.SWEEP_GROUPS:
        part, whole = R.sweep_frame(grp), inputs["base"][grp]
        assert set(part.name) < set(whole.name)
        for v in {n for n, k, sp in R.VARIANTS if k != "rule" and not sp.get("control")}:
            got = solves[(solves.group == grp) & (solves.variant == v)]
            assert sorted(got.name) == sorted(part.name), (grp, v)


def test_every_variant_is_computed_and_only_where_it_can_matter(table):
    assert "not computed" not in set(table.verdict)
    names = [v[0] for v in R.VARIANTS]
    flag = [v[0] for v in R.VARIANTS if v[2].get("control")]
    rule = [v[0] for v in R.VARIANTS if v[1] == "rule"]
    for cid, g in table.groupby("claim"):
        want = [n for n in names if (n not in flag or cid in R.EXTENDED_CLAIMS)
                and (n not in rule or cid not in R.THRESHOLD_CLAIMS)]
        assert sorted(g.variant) == sorted(want), cid
    assert set(table.claim) == set(C.CLAIM_IDS) == set(R.TESTED)
    assert R.NOT_TESTED == ()
    rows = {r["id"]: r for r in C.robust_rows(table)}
    assert all(r["robust"].startswith("holds in ") for r in rows.values())


def _perturbed(inputs, group, variant, column, new):
    """The study's solves with ``column`` of ``group`` under ``variant`` set by
    ``new(rows)`` (rows of that group and variant, joined with the committed sweep)."""
    s = inputs["solves"].copy()
    sel = (s.group == group) & (s.variant == variant)
    base = inputs["base"][group].set_index("name")
    rows = base.loc[s.loc[sel, "name"]].reset_index()
    s.loc[sel, column] = new(rows)
    return s


def _c7_cross(r):  # fixed ankle's threshold above the fixed hip's at every ω_n
    fh = r[r.model == "fixed_hip"].set_index("omega_n").w_min
    return [w if m == "fixed_hip" else fh[n] + 0.05 for m, n, w in zip(r.model, r.omega_n, r.w_min)]


PERTURB = {
    # C1: one curve no longer falling with mass -> "not" (every curve must fall)
    "C1": ("mass", "omega_min",
           lambda r: [w if c != r.curve.iloc[0] else 10 + 0.01 * m
                      for c, m, w in zip(r.curve, r.mass, r.omega_min)], "not"),
    # C2: r_g = 0.3 m equal to r_g = 0 everywhere -> every row nearly identical
    "C2": ("inertia", "omega_min",
           lambda r: list(10 + 0.01 * r.mass), "reproduced"),
    # C6: ω_s,min flat in w at both ω_n -> neither feature
    "C6": ("width", "omega_min", lambda r: [10.0] * len(r), "not"),
    "C7": ("threshold_models", "w_min", _c7_cross, "partly"),
    # C8: thresholds exactly on eq. 3 -> slope 0.5, intercept 0, R² = 1
    "C8": ("threshold", "w_min", lambda r: list(4 * r.l_eq ** 0.5 / r.omega_n), "reproduced"),
    # C9: ω_s,min rising gently with l0 in every curve -> small and rising everywhere
    "C9": ("leg", "omega_min", lambda r: list(10 + 0.1 * r.leg_length), "reproduced"),
}


@pytest.mark.parametrize("cid", sorted(PERTURB))
def test_a_sweep_claims_verdict_follows_its_variant_numbers(inputs, table, cid):
    """Numbers of one variant moved across the ledger's criterion change that variant's
    verdict (and only that variant's), and the count names it."""
    v = "sinusoid profile"
    group, column, new, want = PERTURB[cid]
    flipped = R.verdict_table(**{**inputs, "solves": _perturbed(inputs, group, v, column, new)})
    row = flipped[(flipped.claim == cid) & (flipped.variant == v)].iloc[0]
    assert row.verdict == want != row.baseline and not row.holds, (cid, row.verdict)
    others = flipped[(flipped.claim == cid) & (flipped.variant != v)]
    assert others.verdict.tolist() == table[(table.claim == cid)
                                            & (table.variant != v)].verdict.tolist()
    assert f"{v}: {row.baseline} → {want}" in {r["id"]: r for r in
                                              C.robust_rows(flipped)}[cid]["changed_by"]


def test_a_reduced_design_that_disagrees_is_not_counted():
    t = pd.DataFrame([
        {"claim": "C8", "variant": "a", "verdict": "partly", "baseline": "partly",
         "design_baseline": "partly", "holds": True},
        {"claim": "C8", "variant": "b", "verdict": "not", "baseline": "partly",
         "design_baseline": "reproduced", "holds": False},
    ])
    row = {r["id"]: r for r in C.robust_rows(t)}["C8"]
    assert row["robust"].startswith("not tested: ") and "reproduced" in row["robust"]
    assert row["holds"] == 0 and row["verdict"] == "partly"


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


def test_the_ledger_computation_claims_redo_what_the_ledger_reads(inputs):
    """A claim counted among LEDGER_COMPUTATION redoes every row its ledger verdict reads
    (C6 reads the fixed-ankle part of the hip-width sweep); the other sweep claims redo a
    strict part of their sweep, and BASIS says which is which."""
    for grp, cid in R.SWEEP_GROUPS.items():
        whole = inputs["base"][grp]
        part = set(R.sweep_frame(grp).name)
        if cid in R.LEDGER_COMPUTATION:
            reads = whole[whole.model == "fixed_ankle"] if cid == "C6" else whole
            assert part == set(reads.name), cid
        else:
            assert part < set(whole.name), cid
    assert set(R.LEDGER_COMPUTATION) | set(R.REDUCED_CLAIMS) == set(R.TESTED)
    own = "the ledger's computation"
    assert all(R.BASIS[c].startswith(own) for c in R.LEDGER_COMPUTATION)
    assert not any(R.BASIS[c].startswith(own) for c in R.REDUCED_CLAIMS)
