"""frontal.book.cache: parameter matching, quick keys, atomic writes."""
import json
import os

import pandas as pd
import pytest

from frontal.book import cache as C


def _frame(v=1.0):
    return pd.DataFrame({"omega": [v, 2 * v], "name": ["a", "b"]})


def test_hit_and_parameter_miss(tmp_path):
    calls = []

    def compute(v):
        def f():
            calls.append(v)
            return _frame(v)
        return f

    p = {"masses": [50, 60.0], "model": "fixed_hip"}
    e1 = C.cached("sweep", p, compute(1.0), directory=tmp_path)
    assert not e1.hit and calls == [1.0]
    e2 = C.cached("sweep", p, compute(9.0), directory=tmp_path)
    assert e2.hit and calls == [1.0]
    pd.testing.assert_frame_equal(e1.frame, e2.frame)
    # a changed parameter misses and recomputes
    e3 = C.cached("sweep", {**p, "masses": [50, 61.0]}, compute(3.0), directory=tmp_path)
    assert not e3.hit and calls == [1.0, 3.0]
    assert e3.frame.omega.iloc[0] == 3.0
    # forced recompute
    e4 = C.cached("sweep", {**p, "masses": [50, 61.0]}, compute(4.0), recompute=True,
                  directory=tmp_path)
    assert not e4.hit and e4.frame.omega.iloc[0] == 4.0
    meta = json.loads((tmp_path / "sweep.json").read_text())
    for field in ("parameters", "package_version", "git_commit", "date", "runtime_s"):
        assert field in meta


def test_float_noise_does_not_miss(tmp_path):
    C.cached("k", {"x": 0.3}, lambda: _frame(), directory=tmp_path)
    assert C.cached("k", {"x": 0.1 + 0.2}, lambda: _frame(5.0), directory=tmp_path).hit


def test_quick_key_never_overwrites_full(tmp_path):
    C.cached("s", {"n": 50}, lambda: _frame(1.0), directory=tmp_path)
    q = C.cached("s", {"n": 3}, lambda: _frame(7.0), quick=True, directory=tmp_path)
    assert not q.hit and (tmp_path / "s.quick.csv").exists()
    full = C.Cache("s", directory=tmp_path).load({"n": 50})
    assert full is not None and full.frame.omega.iloc[0] == 1.0


def test_interrupted_write_keeps_old_cache(tmp_path, monkeypatch):
    C.cached("s", {"n": 1}, lambda: _frame(1.0), directory=tmp_path)
    before = (tmp_path / "s.csv").read_bytes(), (tmp_path / "s.json").read_bytes()

    # the computation itself fails: nothing is written
    def boom():
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        C.cached("s", {"n": 2}, boom, directory=tmp_path)

    # the process dies in the middle of writing the table
    real_fsync = os.fsync

    def dying_fsync(fd):
        raise KeyboardInterrupt

    monkeypatch.setattr(C.os, "fsync", dying_fsync)
    with pytest.raises(KeyboardInterrupt):
        C.cached("s", {"n": 2}, lambda: _frame(2.0), directory=tmp_path)
    monkeypatch.setattr(C.os, "fsync", real_fsync)

    after = (tmp_path / "s.csv").read_bytes(), (tmp_path / "s.json").read_bytes()
    assert after == before
    assert not [p for p in tmp_path.iterdir() if ".tmp" in p.name]  # temp files cleaned
    hit = C.Cache("s", directory=tmp_path).load({"n": 1})
    assert hit is not None and hit.frame.omega.iloc[0] == 1.0


def test_table_and_record_from_different_runs_do_not_match(tmp_path):
    C.cached("s", {"n": 1}, lambda: _frame(1.0), directory=tmp_path)
    # simulate a crash after the table was replaced but before the record was
    (tmp_path / "s.csv").write_text("omega,name\n9,z\n")
    assert C.Cache("s", directory=tmp_path).load({"n": 1}) is None
    e = C.cached("s", {"n": 1}, lambda: _frame(3.0), directory=tmp_path)
    assert not e.hit and e.frame.omega.iloc[0] == 3.0


def test_parquet_round_trip(tmp_path):
    e = C.cached("p", {"a": 1}, lambda: _frame(2.0), directory=tmp_path, fmt="parquet")
    assert C.cached("p", {"a": 1}, lambda: _frame(), directory=tmp_path, fmt="parquet").hit
    assert e.frame.omega.tolist() == [2.0, 4.0]


@pytest.mark.parametrize("fmt", ["csv", "parquet"])
def test_row_times_stay_out_of_the_table(tmp_path, fmt):
    """Two runs with the same results and different wall times write the same table;
    the record keeps each run's total and maximum row time."""
    def run(times):
        def f():
            return _frame().assign(time_s=times, seconds=[t / 2 for t in times])
        return f

    a = C.cached("t", {"n": 2}, run([0.5, 1.5]), recompute=True, directory=tmp_path, fmt=fmt)
    first = (tmp_path / f"t.{fmt}").read_bytes()
    b = C.cached("t", {"n": 2}, run([0.25, 3.0]), recompute=True, directory=tmp_path, fmt=fmt)
    assert (tmp_path / f"t.{fmt}").read_bytes() == first
    assert a.meta["sha256"] == b.meta["sha256"]
    assert b.meta["row_times"] == {"time_s": {"total": 3.25, "max": 3.0},
                                   "seconds": {"total": 1.625, "max": 1.5}}
    for entry in (a, b, C.Cache("t", directory=tmp_path, fmt=fmt).load({"n": 2})):
        assert list(entry.frame.columns) == ["omega", "name"]
    # a table without timing columns has no such record
    c = C.cached("u", {"n": 2}, lambda: _frame(), directory=tmp_path, fmt=fmt)
    assert "row_times" not in c.meta
