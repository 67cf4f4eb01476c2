"""Speed targets: measured against the limits, met or not.

Run from the repository root::

    python benchmarks/bench_targets.py            # ~1 minute after the numba cache is warm
    python benchmarks/bench_targets.py --full     # also the full SciPy reference search (fixed hip, ~15 s)

Targets (one core, BENCHMARK parameters):

1. fixed-hip ``min_stride_frequency`` (omega_s,min to 0.01 rad/s) under 20 ms;
2. extended-model ``min_stride_frequency`` under 0.3 s, one Poincare map under 0.5 ms;
3. full recompute of every chapter under 3 minutes on 2 cores. This one is
   *not* rerun (it takes minutes and rewrites ``data/``): it is the wall time
   that the last ``python -m frontal reproduce --recompute`` of every chapter
   recorded in ``book/run_times.json`` (with its date, how many chapters ran
   at a time and on how many cores). The run times the caches recorded
   (``runtime_s`` in ``data/*.json``) are summarised for information.

Two opt-in variants are printed for information: the search with
``max_step = 4 step`` (steps grow where the largest multiplier is far from 1;
it can miss a band narrower than the step) and with ``refine=True`` (the steps
coarser than the branch's curves are halved).

Each measured value is printed with the limit, met/not, the ratio to the
earlier figures (:data:`PREVIOUS`) and, where it applies,
to the SciPy reference route (:mod:`frontal.analysis.reference`) in the same run.
Times are the best process CPU time of several runs, pinned to one core;
the load average is printed because the machine may be shared.
"""
from __future__ import annotations

import argparse
import glob
import json
import os
import sys
import time

import single_core  # noqa: E402,F401  (first: one thread before numpy loads)

from frontal import BENCHMARK, periodic_orbit  # noqa: E402
from frontal.analysis.reference import reference_min_stride_frequency  # noqa: E402
from frontal.analysis.search import min_stride_frequency  # noqa: E402
from frontal.book.reproduce import ALL_CHAPTERS  # noqa: E402
from frontal.dynamics.validation import default_omega_max, search_options  # noqa: E402
from frontal.book.rerun import run_times  # noqa: E402

from bench_core import count_orbit_solves, fmt_t, map_cost  # noqa: E402  (benchmarks/ is on the path)
from bench_core import timeit as best_cpu  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
OMEGA = 20.0
BENCHMARK_STEP = search_options(omega_max=default_omega_max(BENCHMARK), omega_min=None,
                                step=None, resolution=0.01)["step"]
"""The search's default continuation step at the benchmark parameters (rad/s)."""

TARGETS = {
    "fixed_hip_search": 0.020,
    "extended_search": 0.3,
    "extended_map": 0.5e-3,
    "recompute": 180.0,
}
"""Limits (s)."""

PREVIOUS = {
    "fixed_hip_search": 0.068,
    "fixed_hip_map": 70e-6,
    "extended_search": 0.88,
    "extended_map": 2.3e-3,
    "recompute": 5.5 * 60,
}
"""Earlier figures (s), idle 2-core machine, before the reduced-coordinate extended solve."""


def search_cost(model, repeat, **kw):
    min_stride_frequency(BENCHMARK, model, **kw)  # warm (numba, seeds)
    t, (res, calls) = best_cpu(
        lambda: count_orbit_solves(lambda: min_stride_frequency(BENCHMARK, model, **kw)), repeat)
    return t, res, len(calls)


def adaptive_row(model, repeat, default):
    """The opt-in adaptive walk (max_step = 4 step), against the default search."""
    step = BENCHMARK_STEP
    t, res, n = search_cost(model, repeat, max_step=4 * step)
    alike = len(res.bands) == len(default.bands) and all(
        abs(a.omega_low - b.omega_low) <= 0.02 and abs(a.omega_high - b.omega_high) <= 0.02
        and (a.lower.kind, a.upper.kind) == (b.lower.kind, b.upper.kind)
        for a, b in zip(res.bands, default.bands))
    same = "same bands (edges within 0.02 rad/s, same kinds)" if alike else \
        f"bands differ: {res.bands_text()} vs {default.bands_text()}"
    return [f"{model} search, max_step = 4 step (info)", fmt_t(t), "-", "-", "-", "-",
            f"{res.nmaps} maps, {n} solves, omega_min {res.omega:.4f}; {same}"]


def refine_row(model, repeat, default):
    """The search with refine=True (steps coarser than the curves halved), against the default."""
    t, res, n = search_cost(model, repeat, refine=True)
    return [f"{model} search, refine=True (info)", fmt_t(t), "-", "-", "-", "-",
            f"{res.nmaps} maps, {n} solves, omega_min {res.omega:.4f}, {res.n_bands} band(s) "
            f"(default {default.n_bands}); coarse steps {len(default.unresolved)} -> "
            f"{len(res.unresolved)}"]


def recompute_record():
    """Serial sum of the caches' recorded run times (s), the longest, and their provenance."""
    rows = []
    for f in sorted(glob.glob(os.path.join(ROOT, "data", "*.json"))):
        try:
            d = json.load(open(f))
        except (OSError, ValueError):
            continue
        if "runtime_s" in d:
            rows.append((os.path.basename(f)[:-5], float(d["runtime_s"]), d.get("date", "?"),
                         d.get("git_commit", "?")[:8]))
    return rows


def verdict(value, limit):
    return "MET" if value < limit else "not met"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--full", action="store_true",
                    help="also run the full SciPy reference search (fixed hip)")
    ap.add_argument("--repeat", type=int, default=7, help="repeats of the fixed-hip search")
    args = ap.parse_args(argv)
    print(single_core.pin())
    t0 = time.perf_counter()
    periodic_orbit(BENCHMARK, "fixed_hip", OMEGA)
    periodic_orbit(BENCHMARK, "extended", OMEGA)
    print(f"warm-up (numba cache load / compile): {time.perf_counter() - t0:.1f} s\n")

    rows = []
    # fixed hip
    _, fh_map, fh_map_ref, _ = map_cost("fixed_hip", 200, 10)
    fh_t, fh_res, fh_solves = search_cost("fixed_hip", args.repeat)
    if args.full:
        fh_ref, _ = best_cpu(lambda: reference_min_stride_frequency(BENCHMARK, "fixed_hip"), 1)
        fh_ref_how = "measured"
    else:
        fh_ref = fh_map_ref * fh_res.nmaps
        fh_ref_how = "est. maps x SciPy map"
    rows.append(["fixed-hip search", fmt_t(fh_t), "< " + fmt_t(TARGETS["fixed_hip_search"]),
                 verdict(fh_t, TARGETS["fixed_hip_search"]),
                 f"{PREVIOUS['fixed_hip_search'] / fh_t:.2f}x",
                 f"{fh_ref / fh_t:.0f}x faster ({fh_ref_how})",
                 f"{fh_res.nmaps} maps, {fh_solves} solves, omega_min {fh_res.omega:.4f}"])
    rows.append(["fixed-hip map (info)", fmt_t(fh_map), "-", "-",
                 f"{PREVIOUS['fixed_hip_map'] / fh_map:.2f}x",
                 f"{fh_map_ref / fh_map:.0f}x faster (measured)", "one map on the 20 rad/s cycle"])
    # extended
    _, ex_map, ex_map_ref, _ = map_cost("extended", 50, 3)
    ex_t, ex_res, ex_solves = search_cost("extended", 3)
    ex_ref = ex_map_ref * ex_res.nmaps
    rows.append(["extended search", fmt_t(ex_t), "< " + fmt_t(TARGETS["extended_search"]),
                 verdict(ex_t, TARGETS["extended_search"]),
                 f"{PREVIOUS['extended_search'] / ex_t:.2f}x",
                 f"{ex_ref / ex_t:.0f}x faster (est. maps x SciPy map)",
                 f"{ex_res.nmaps} maps, {ex_solves} solves, omega_min {ex_res.omega:.4f}"])
    rows.append(["extended map", fmt_t(ex_map), "< " + fmt_t(TARGETS["extended_map"]),
                 verdict(ex_map, TARGETS["extended_map"]),
                 f"{PREVIOUS['extended_map'] / ex_map:.2f}x",
                 f"{ex_map_ref / ex_map:.0f}x faster (measured)", "one map on the 20 rad/s cycle"])
    rows.append(adaptive_row("fixed_hip", args.repeat, fh_res))
    rows.append(adaptive_row("extended", 3, ex_res))
    rows.append(refine_row("fixed_hip", args.repeat, fh_res))
    rows.append(refine_row("extended", 3, ex_res))
    # recompute: the wall time of the last full `reproduce --recompute`
    whole = run_times(ALL_CHAPTERS).get("recompute")
    if whole:
        wall = float(whole["seconds"])
        rows.append(["full recompute (last run)", fmt_t(wall) + " wall",
                     "< " + fmt_t(TARGETS["recompute"]) + " on 2 cores",
                     verdict(wall, TARGETS["recompute"]),
                     f"{PREVIOUS['recompute'] / wall:.2f}x", "-",
                     f"python -m frontal reproduce --recompute on {whole.get('date', '?')}, "
                     f"{whole.get('jobs', '?')} chapters at a time, {whole.get('cores', '?')} "
                     "cores (book/run_times.json)"])
    else:
        rows.append(["full recompute (last run)", "-", "< " + fmt_t(TARGETS["recompute"]),
                     "unknown (no whole run recorded)", "-", "-", ""])
    # the studies' own recorded times, for information
    rec = recompute_record()
    if rec:
        serial = sum(r[1] for r in rec)
        longest = max(rec, key=lambda r: r[1])
        two_core = max(serial / 2, longest[1])
        dates = sorted(r[2] for r in rec)
        commits = sorted({r[3] for r in rec})
        rows.append(["studies inside it (info)", fmt_t(serial) + " summed", "-", "-", "-", "-",
                     f"{len(rec)} studies, longest {longest[0]} {fmt_t(longest[1])}, "
                     f"2-core lower bound {fmt_t(two_core)}; recorded "
                     f"{dates[0][:16]} .. {dates[-1][:16]} by {len(commits)} commit(s)"])
    headers = ["target", "measured", "limit", "verdict", "speed-up vs earlier (earlier/now)",
               "vs SciPy reference", "notes"]
    widths = [max(len(str(h)), *(len(str(r[i])) for r in rows)) for i, h in enumerate(headers)]
    line = "  ".join(f"{h:<{w}}" for h, w in zip(headers, widths))
    print(line)
    print("-" * len(line))
    for r in rows:
        print("  ".join(f"{str(c):<{w}}" for c, w in zip(r, widths)))
    print("\nearlier figures (idle 2-core machine, before the reduced-coordinate extended "
          "solve): fixed-hip search 68 ms, map 70 us; extended search 0.88 s, map 2.3 ms; full "
          "recompute 5.5 min. A loaded machine inflates the measured times; compare the load "
          "average above.")
    met = [r[3].startswith("MET") for r in rows if r[2] != "-"]
    print(f"{sum(met)} of {len(met)} targets met")
    return 0


if __name__ == "__main__":
    sys.exit(main())
