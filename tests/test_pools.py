"""frontal.book.pools: the studies of one chapter run share one process pool."""
import os

import pandas as pd
import pytest

import frontal.analysis.sweeps as sw
from frontal import BENCHMARK
from frontal.book import cache as C
from frontal.book import pools

POINTS = [BENCHMARK.replace(stiffness=k) for k in (10_000.0, 13_000.0)]


def _square(x):
    return {"x": x, "y": x * x, "pid": os.getpid()}


def _sweeps():
    a = sw.map_points(_square, range(6), progress=False)
    b = sw.sweep(POINTS, "fixed_hip", progress=False, resolution=0.2)
    return a, b


def _same(a, b):
    pd.testing.assert_frame_equal(a.drop(columns=["time_s", "pid"], errors="ignore"),
                                  b.drop(columns=["time_s", "pid"], errors="ignore"))


def test_a_shared_pool_gives_the_results_of_fresh_pools():
    fresh = _sweeps()
    pools.close()
    before = dict(pools.STATS)
    with pools.shared(active=True):
        first = _sweeps()
        again = _sweeps()
        assert sw._POOL_PROVIDER[-1] is pools.provide
    assert pools.provide not in sw._POOL_PROVIDER  # removed at the block's end
    assert pools.STATS["requested"] - before["requested"] == 4
    assert pools.STATS["started"] - before["started"] == 1
    for f, s, t in zip(fresh, first, again):
        _same(f, s)
        _same(f, t)
    # the same worker processes served every sweep
    p = pools.pool()
    assert set(first[0].pid) | set(again[0].pid) <= set(p._processes)
    pools.close()
    assert p._shutdown_thread


def test_shared_is_off_unless_asked(monkeypatch):
    monkeypatch.delenv(pools.ENV, raising=False)
    with pools.shared():
        assert pools.provide not in sw._POOL_PROVIDER
    monkeypatch.setenv(pools.ENV, "1")
    assert pools.enabled()
    with pools.shared():
        assert sw._POOL_PROVIDER[-1] is pools.provide
        with pools.shared():  # re-entrant
            assert sw._POOL_PROVIDER[-1] is pools.provide
        assert sw._POOL_PROVIDER[-1] is pools.provide
    assert pools.provide not in sw._POOL_PROVIDER
    pools.close()


def test_a_broken_shared_pool_is_replaced():
    with pools.shared(active=True):
        p = pools.pool()
        p.shutdown(wait=True)
        df = sw.map_points(_square, range(3), progress=False)
        assert df.ok.all() and pools.pool() is not p
    pools.close()


def test_cached_computes_under_the_shared_pool(tmp_path, monkeypatch):
    monkeypatch.setenv(pools.ENV, "1")
    seen = []

    def compute():
        seen.append(bool(sw._POOL_PROVIDER) and sw._POOL_PROVIDER[-1] is pools.provide)
        return sw.map_points(_square, range(4), progress=False).drop(columns=["time_s", "pid"])

    e = C.cached("shared_pool_toy", {"n": 4}, compute, directory=tmp_path)
    assert seen == [True] and e.frame.y.tolist() == [0, 1, 4, 9]
    assert pools.provide not in sw._POOL_PROVIDER
    pools.close()
