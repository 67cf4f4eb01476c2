"""``python -m frontal reproduce`` runs chapters side by side, each after the chapters it reads."""
from __future__ import annotations

import threading
import time
from pathlib import Path

import pytest

from frontal.book import reproduce as R


def _by_stem(deps):
    return {c.stem: {d.stem for d in v} for c, v in deps.items()}


def test_dependencies_follow_the_caches_the_chapters_read():
    deps = _by_stem(R.dependencies(R.chapters()))
    chs = [c.stem for c in R.chapters() if c.suffix == ".ipynb"]
    # the introduction assembles the ledger: after every other chapter
    assert deps[chs[0]] == set(chs[1:])
    # chapter 8 reads chapter 7's cohort; chapter 10 reads chapter 9's passive comparison
    assert "07_natural_frequency" in deps["08_prediction"]
    assert "09_extended" in deps["10_active"]
    # chapter 15 explains every claim of the ledger: after every chapter that records one
    recorders = {c.stem for c in R.chapters() if c.suffix == ".ipynb"
                 and "claims.record(" in R._code(c)}
    assert recorders and recorders <= deps["15_disagreements"] | {"15_disagreements"}
    # chapter 14 counts the edge kinds of every cached study
    assert {"03_mass_inertia", "11_open_questions", "13_design"} <= deps["14_edges"]
    # a chapter that only produces waits for nobody
    assert deps["02_models"] == set()


def test_no_chapter_waits_for_itself_or_in_a_cycle():
    deps = R.dependencies(R.chapters())
    done, left = set(), set(deps)
    while left:
        ready = {c for c in left if deps[c] <= done}
        assert ready, f"cycle among {[c.stem for c in left]}"
        done |= ready
        left -= ready


def test_every_read_study_has_a_producing_chapter():
    chs = [c for c in R.chapters() if c.suffix == ".ipynb"]
    produced = set().union(*(R.study_calls(c)[0] for c in chs))
    for c in chs:
        _, reads = R.study_calls(c)
        assert reads <= produced, f"{c.stem} reads {sorted(reads - produced)}, which no chapter makes"


def _fake(tmp_path, names, deps):
    nbs = {n: tmp_path / f"{n}.ipynb" for n in names}
    for p in nbs.values():
        p.write_text("{}")
    return nbs, {nbs[k]: {nbs[d] for d in v} for k, v in deps.items()}


@pytest.mark.parametrize("jobs", [1, 2, 3])
def test_scheduler_respects_dependencies_and_the_job_limit(tmp_path, jobs):
    nbs, deps = _fake(tmp_path, ["a", "b", "c", "d", "e"],
                      {"a": set(), "b": set(), "c": {"a"}, "d": {"a", "b"}, "e": {"c", "d"}})
    lock = threading.Lock()
    live, peak, spans = [0], [0], {}

    def runner(nb, out_dir, recompute, quick):
        with lock:
            live[0] += 1
            peak[0] = max(peak[0], live[0])
            t0 = time.perf_counter()
        time.sleep(0.05)
        with lock:
            live[0] -= 1
            spans[nb.stem] = (t0, time.perf_counter())
        return 0, "", 0.05

    times = R._run_chapters(list(nbs.values()), deps, tmp_path, False, False, jobs,
                            log=lambda m: None, runner=runner)
    assert set(t.stem for t in times) == set(nbs)
    assert peak[0] <= jobs
    if jobs > 1:
        assert peak[0] > 1  # independent chapters did run side by side
    for c, ds in deps.items():
        for d in ds:
            assert spans[d.stem][1] <= spans[c.stem][0], f"{c.stem} started before {d.stem} ended"


def test_a_failing_chapter_stops_the_run_and_is_named(tmp_path):
    nbs, deps = _fake(tmp_path, ["a", "b", "c"], {"a": set(), "b": {"a"}, "c": set()})
    ran, msgs = [], []

    def runner(nb, out_dir, recompute, quick):
        ran.append(nb.stem)
        return (1, "Traceback ...\nValueError: boom", 0.0) if nb.stem == "a" else (0, "", 0.0)

    with pytest.raises(RuntimeError, match="a failed"):
        R._run_chapters([nbs["a"], nbs["b"], nbs["c"]], deps, tmp_path, False, False, 1,
                        log=msgs.append, runner=runner)
    assert "b" not in ran  # its dependency failed: never started
    assert any("boom" in m for m in msgs)


def test_jobs_option_is_validated(capsys):
    with pytest.raises(SystemExit) as e:
        R.main(["--jobs", "0", "--no-build"])
    assert e.value.code == 2
    assert "--jobs" in capsys.readouterr().err


def test_selection_outside_dependencies_runs_alone(tmp_path):
    # a dependency that is not selected is taken as already run (its cache is read)
    nbs, deps = _fake(tmp_path, ["a", "b"], {"a": set(), "b": {"a"}})
    seen = []
    R._run_chapters([nbs["b"]], deps, tmp_path, False, False, 2, log=lambda m: None,
                    runner=lambda nb, *a: (seen.append(nb.stem), (0, "", 0.0))[1])
    assert seen == ["b"]
    assert isinstance(Path(tmp_path), Path)


def test_the_head_of_the_longest_chain_starts_first(tmp_path):
    # x -> y -> z is a chain of three; p, q stand alone: with one lane x must come
    # first, else the chain would end last (list scheduling on the critical path)
    nbs, deps = _fake(tmp_path, ["p", "q", "x", "y", "z"],
                      {"p": set(), "q": set(), "x": set(), "y": {"x"}, "z": {"y"}})
    order = []
    R._run_chapters([nbs[k] for k in ("p", "q", "x", "y", "z")], deps, tmp_path, False, False,
                    1, log=lambda m: None,
                    runner=lambda nb, *a: (order.append(nb.stem), (0, "", 0.0))[1])
    assert order[0] == "x"
    assert order.index("y") < order.index("z")
