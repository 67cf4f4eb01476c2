"""Where the time of one ``min_stride_frequency`` goes (cProfile, one core).

Run from the repository root::

    python benchmarks/profile_search.py                # fixed hip and extended
    python benchmarks/profile_search.py fixed_hip --top 20

For each model: one warm search (numba loaded, seeds found) is profiled and
its CPU time split into the Poincare maps (the compiled integrator: plain maps
and maps with the variational equations), linear algebra (``numpy.linalg``:
Newton steps, eigenvalues), compiled model functions called from Python
(event margins along each orbit), and the rest (Python bookkeeping of the
search, continuation and margins). cProfile's own overhead lands in the
Python part, so that share is an upper bound; the total is printed next to
an unprofiled run's time, and the split of unprofiled runs whose two
integrators are timed where the search calls them (a map at a low stride
frequency covers a longer half stride and costs more than one at 20 rad/s).
"""
from __future__ import annotations

import argparse
import contextlib
import cProfile
import io
import pstats
import sys
import time

import single_core  # noqa: E402,F401  (first: one thread before numpy loads)

from frontal import BENCHMARK  # noqa: E402
from frontal.analysis.search import min_stride_frequency  # noqa: E402


def split(stats):
    """Seconds per category and call counts from a :class:`pstats.Stats`."""
    out = {"plain maps": 0.0, "variational maps": 0.0, "linear algebra": 0.0,
           "compiled model calls from Python": 0.0, "Python": 0.0}
    n = {"plain": 0, "variational": 0}
    for (path, _line, name), (_cc, nc, tt, _ct, _callers) in stats.stats.items():
        p = path.replace("\\", "/")
        if "/_engine_" in p and name == "integrate":
            out["plain maps"] += tt
            n["plain"] += nc
        elif "/_engine_" in p and name == "integrate_variational":
            out["variational maps"] += tt
            n["variational"] += nc
        elif "/linalg/" in p:
            out["linear algebra"] += tt
        elif "/frontal/models/" in p:
            out["compiled model calls from Python"] += tt
        else:
            out["Python"] += tt
    return out, n


@contextlib.contextmanager
def timed_maps(model):
    """Inside: the model's two compiled integrators add their CPU time and calls to the
    yielded ``{"plain": [s, n], "variational": [s, n]}`` (restored on exit)."""
    from frontal.dynamics.models import get_model

    m = get_model(model)
    acc = {"plain": [0.0, 0], "variational": [0.0, 0]}
    saved = {a: getattr(m, a) for a in ("integrate", "integrate_variational")}

    def wrap(f, key):
        def timed(*args):
            t0 = time.process_time()
            out = f(*args)
            acc[key][0] += time.process_time() - t0
            acc[key][1] += 1
            return out
        return timed

    try:
        # the model is a frozen dataclass: the benchmark swaps its fields for the run only
        object.__setattr__(m, "integrate", wrap(saved["integrate"], "plain"))
        object.__setattr__(m, "integrate_variational", wrap(saved["integrate_variational"], "variational"))
        yield acc
    finally:
        for a, f in saved.items():
            object.__setattr__(m, a, f)


def in_search_split(model, repeat=5):
    """``(total, {"plain": [s, n], "variational": [s, n]})`` of the fastest of ``repeat``
    unprofiled searches, the maps timed where the search calls them (at every frequency of
    the branch, not only on the 20 rad/s cycle)."""
    best = None
    for _ in range(repeat):
        with timed_maps(model) as acc:
            t0 = time.process_time()
            min_stride_frequency(BENCHMARK, model)
            total = time.process_time() - t0
        if best is None or total < best[0]:
            best = (total, acc)
    return best


def profile(model, top):
    from bench_core import timeit

    min_stride_frequency(BENCHMARK, model)  # warm: numba, seeds
    # best of three: other jobs on the machine count less
    plain_run = timeit(lambda: min_stride_frequency(BENCHMARK, model), 3)[0]
    pr = cProfile.Profile(time.process_time)  # CPU time: other jobs on the machine count less
    pr.enable()
    res = min_stride_frequency(BENCHMARK, model)
    pr.disable()
    calls = res.branch  # one row per orbit solve
    stats = pstats.Stats(pr)
    parts, n = split(stats)
    total = sum(parts.values())
    print(f"=== {model}: omega_min {res.omega:.4f} rad/s, {res.nmaps} maps "
          f"({n['plain']} plain, {n['variational']} with variational equations), "
          f"{len(calls)} orbit solves ===")
    print(f"unprofiled CPU time {plain_run * 1e3:.1f} ms; profiled {total * 1e3:.1f} ms")
    for k, v in parts.items():
        extra = ""
        if k == "plain maps" and n["plain"]:
            extra = f"  ({v / n['plain'] * 1e3:.3f} ms each)"
        if k == "variational maps" and n["variational"]:
            extra = f"  ({v / n['variational'] * 1e3:.3f} ms each)"
        print(f"  {k:<34} {v * 1e3:8.1f} ms  {100 * v / total:5.1f} %{extra}")
    compiled = total - parts["Python"]
    py = max(plain_run - compiled, 0.0)
    print(f"  Python without the profiler's overhead (unprofiled time minus the rest): "
          f"{py * 1e3:.1f} ms, {100 * py / plain_run:.0f} % of {plain_run * 1e3:.1f} ms")
    # the profiler slows the compiled calls too: the same split from unprofiled searches
    # whose two integrators are timed where the search calls them
    run, acc = in_search_split(model)
    rest = run - acc["plain"][0] - acc["variational"][0]
    parts_ = [f"plain maps {acc['plain'][1]} calls {acc['plain'][0] * 1e3:.1f} ms "
              f"({100 * acc['plain'][0] / run:.0f} %)",
              f"variational {acc['variational'][1]} calls {acc['variational'][0] * 1e3:.1f} ms "
              f"({100 * acc['variational'][0] / run:.0f} %)",
              f"the rest (event margins, linear algebra, Python) {rest * 1e3:.1f} ms "
              f"({100 * rest / run:.0f} %)"]
    print(f"  unprofiled split of a {run * 1e3:.1f} ms search (best of 5, maps timed in the "
          f"search): " + ", ".join(parts_))
    if top:
        s = io.StringIO()
        pstats.Stats(pr, stream=s).sort_stats("tottime").print_stats(top)
        print(s.getvalue())
    print()


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("models", nargs="*", default=["fixed_hip", "extended"])
    ap.add_argument("--top", type=int, default=0, help="also print the top N functions")
    args = ap.parse_args(argv)
    print(single_core.pin() + "\n")
    for m in args.models:
        profile(m, args.top)
    return 0


if __name__ == "__main__":
    sys.exit(main())
