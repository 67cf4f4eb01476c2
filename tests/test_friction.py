"""The friction study (chapter 9): each set sampled inside its own stable band, and the
summary of where the needed friction coefficient exceeds a given one."""
import math

import numpy as np
import pandas as pd
import pytest

from frontal.analysis.simulation import friction_summary
from frontal.book.cache import DATA_DIR
from frontal.book.studies_extended import NO_STABLE_BAND, PARAM_SETS, friction_table


def _stance(r):
    tau = np.linspace(0.0, 1.0, len(r))
    return pd.DataFrame({"tau": tau, "to_liftoff": 1.0 - tau, "mu_needed": np.asarray(r, float)})


def test_summary_finds_the_ends_and_a_mid_stance_stretch():
    # above 1 at touchdown (0 to 0.1), in mid-stance (0.3 to 0.5 crossing linearly) and at liftoff
    s = friction_summary(_stance([2, 0.5, 0.5, 0.5, 1.5, 1.5, 0.5, 0.5, 0.5, 0.5, 3.0]), 1.0)
    assert s["after_touchdown"] == pytest.approx(0.1 * 2 / 3)
    assert s["before_liftoff"] == pytest.approx(0.1 * 2 / 2.5)
    assert s["above_between"] == pytest.approx(0.2)
    assert s["max_between"] == 1.5
    # without the mid-stance bump nothing lies above 1 between the ends
    s = friction_summary(_stance([2, 0.5, 0.5, 0.5, 0.9, 0.9, 0.5, 0.5, 0.5, 0.5, 3.0]), 1.0)
    assert s["above_between"] == 0.0 and s["max_between"] == 0.9


def _committed():
    path = DATA_DIR / "stance_friction.csv"
    if not path.exists():
        pytest.skip("no committed friction study")
    return pd.read_csv(path)


def test_committed_rows_are_cycles_inside_their_band_or_no_band():
    df = _committed()
    assert set(df.status) <= {"ok", NO_STABLE_BAND}
    assert not df.status.str.contains("did not converge|shooting").any()
    # every set and condition is there, once sampled or once marked as having no band
    got = {(s, bool(a)) for s, a in zip(df.set, df.stance_pd)}
    assert got == {(n, a) for n in PARAM_SETS for a in (False, True)}
    ok = df[df.status == "ok"]
    assert ((ok.band_low < ok.omega) & (ok.omega < ok.band_high)).all()
    assert np.allclose(ok.omega, 0.5 * (ok.band_low + ok.band_high))
    assert (ok.max_multiplier < 1.0).all()
    nob = df[df.status == NO_STABLE_BAND]
    assert nob.omega.isna().all() and (nob.groupby(["set", "stance_pd"]).size() == 1).all()


def test_committed_bands_are_the_comparisons_lowest_bands():
    """The bands the friction study samples are those of the three-model comparison
    (two runs of the same search): same lowest band, same sets without one."""
    df = _committed()
    for active, key in ((False, "compare_passive"), (True, "compare_active")):
        path = DATA_DIR / f"{key}.csv"
        if not path.exists():
            pytest.skip(f"no committed {key}")
        cmp = pd.read_csv(path)
        cmp = cmp[cmp.model == "extended"].set_index("set")
        g = df[df.stance_pd.astype(bool) == active].groupby("set").first()
        for name, row in g.iterrows():
            c = cmp.loc[name]
            if row.status == NO_STABLE_BAND:
                assert c.n_bands == 0, name
            else:
                assert abs(row.band_low - c.omega_min_lowest) < 1e-6, name
                low_band = str(c.bands).split("; ")[-1]
                assert abs(row.band_high - float(low_band.strip("[]").split(",")[1])) < 0.006


def test_committed_table_mu_exceeds_one_near_liftoff_in_every_cycle():
    ft = friction_table(_committed())
    assert len(ft) and (ft.before_liftoff_ms > 0).all()
    assert np.isfinite(ft.mu_median).all() and (ft.mu_median < 1.0).all()
    # where it is also above 1 between the ends, the largest value there says so
    assert ((ft.mid_stance_ms > 0) == (ft.mu_max_between > 1.0)).all()
