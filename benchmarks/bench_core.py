"""Core timings: the numba engine against the SciPy routes (targets below).

Run from the repository root::

    python benchmarks/bench_core.py            # everything (a few minutes)
    python benchmarks/bench_core.py --quick    # fewer repeats, no full slow searches

Sections
    (a) one ``periodic_orbit`` with multipliers at omega = 20 rad/s, fixed hip,
        BENCHMARK parameters: engine vs the SciPy reference route;
    (b) one ``min_stride_frequency`` (resolution 0.01 rad/s), fixed hip:
        engine vs the package's SciPy reference route (same search, orbits by
        ``solve_ivp`` DOP853 + Newton) vs the paper's route (``solve_ivp``
        RK45, i.e. ``ode45``, + Nelder-Mead on |P(x) - x|^2, i.e.
        ``fminsearch``); the paper's route is timed on single orbit solves and
        multiplied by the number of orbit solves the search needed;
    (c) the same for the extended model when ``get_model("extended")`` exists;
    (d) memory of a 10,000-point sweep result table.

All runs are single-threaded (one core). Numba is warmed up before timing.
Times are the best of several runs of the process CPU time (``time.process_time``),
which other jobs on a shared machine disturb much less than wall time; the
load average is printed so the numbers can be judged.
"""
from __future__ import annotations

import argparse
import gc
import math
import os
import tempfile
import sys
import time
import tracemalloc

import numpy as np

from frontal import BENCHMARK, periodic_orbit
from frontal.analysis import search as _search
from frontal.analysis.orbits import MapContext
from frontal.analysis.reference import ReferenceMap, reference_min_stride_frequency, reference_orbit
from frontal.analysis.search import min_stride_frequency

OMEGA = 20.0
RESOLUTION = 0.01


CPU_TIMES = {}


def timeit(fn, repeat=1):
    """Best (minimum) process CPU time (s) of ``repeat`` calls and the last result.

    CPU time of this (single-threaded) process, not wall time, so that other
    jobs sharing the machine inflate the numbers as little as possible; the
    best wall time is kept in ``CPU_TIMES["wall"]`` for the record.
    """
    cpu, wall = [], []
    out = None
    for _ in range(repeat):
        c0, t0 = time.process_time(), time.perf_counter()
        out = fn()
        cpu.append(time.process_time() - c0)
        wall.append(time.perf_counter() - t0)
    CPU_TIMES["wall"] = min(wall)
    return min(cpu), out


def table(rows, headers):
    widths = [max(len(str(h)), *(len(str(r[i])) for r in rows)) for i, h in enumerate(headers)]
    line = "  ".join(f"{h:<{w}}" for h, w in zip(headers, widths))
    print(line)
    print("-" * len(line))
    for r in rows:
        print("  ".join(f"{str(c):<{w}}" for c, w in zip(r, widths)))
    print()


def fmt_t(t):
    if not math.isfinite(t):
        return "-"
    if t < 1e-3:
        return f"{t * 1e6:.0f} us"
    if t < 1:
        return f"{t * 1e3:.1f} ms"
    if t < 600:
        return f"{t:.2f} s"
    return f"{t / 60:.1f} min"


def count_orbit_solves(fn):
    """Run ``fn()`` counting the orbit solves made by :mod:`frontal.analysis.search` (its calls
    of ``shoot`` on a built map context, and of ``periodic_orbit`` for custom orbit routes)."""
    calls = []
    real = {name: getattr(_search, name) for name in ("shoot", "periodic_orbit")}

    def counting(real_fn):
        def wrapped(*a, **k):
            r = real_fn(*a, **k)
            calls.append(r.nmaps)
            return r
        return wrapped

    for name, f in real.items():
        setattr(_search, name, counting(f))
    try:
        out = fn()
    finally:
        for name, f in real.items():
            setattr(_search, name, f)
    return out, calls


def map_cost(model, repeat_engine=200, repeat_ref=10):
    """Seconds per Poincare map on the cycle at OMEGA: engine, DOP853, RK45."""
    r = periodic_orbit(BENCHMARK, model, OMEGA)
    ctx = MapContext.build(BENCHMARK, model, OMEGA)
    x = r.state
    ctx(x)
    t_e, _ = timeit(lambda: ctx(x), repeat_engine)
    ref = ReferenceMap.build(BENCHMARK, model, OMEGA)
    t_d, _ = timeit(lambda: ref(x), repeat_ref)
    rk = ReferenceMap.build(BENCHMARK, model, OMEGA, method="RK45")
    t_r, _ = timeit(lambda: rk(x), repeat_ref)
    return r, t_e, t_d, t_r


def section_orbit(model, quick, label):
    print(f"=== ({label}) periodic_orbit with multipliers, {model}, omega = {OMEGA} rad/s, "
          f"BENCHMARK params ===")
    r, t_map_e, t_map_d, t_map_r = map_cost(model, 50 if quick else 200, 3 if quick else 10)
    rep_e = 3 if quick else 10
    t_e, re = timeit(lambda: periodic_orbit(BENCHMARK, model, OMEGA), rep_e)
    t_s, rs = timeit(lambda: reference_orbit(BENCHMARK, model, OMEGA), 1 if quick else 3)
    # paper's route from the same start (the model's rough initial state, settled)
    t_p, rp = timeit(lambda: reference_orbit(BENCHMARK, model, OMEGA, method="nelder-mead",
                                             integrator="RK45"), 1)
    gap = float(np.max(np.abs(rs.state - re.state)))
    gap_p = float(np.max(np.abs(rp.state - re.state))) if rp.exists else math.nan
    table([
        ["engine (numba DOP853 + Newton)", fmt_t(t_e), re.nmaps, fmt_t(t_map_e), "1",
         f"{re.max_multiplier:.6f}", "-"],
        ["scipy reference (DOP853 + Newton)", fmt_t(t_s), rs.nmaps, fmt_t(t_map_d),
         f"{t_s / t_e:.0f}x", f"{rs.max_multiplier:.6f}", f"{gap:.1e}"],
        ["paper's route (RK45 + Nelder-Mead)", fmt_t(t_p), rp.nmaps, fmt_t(t_map_r),
         f"{t_p / t_e:.0f}x", f"{rp.max_multiplier:.6f}", f"{gap_p:.1e}"],
    ], ["route", "cpu time", "maps", "time/map", "ratio", "max|mu|", "|x - x_engine|"])
    print(f"per-map ratio: DOP853 {t_map_d / t_map_e:.0f}x, RK45 {t_map_r / t_map_e:.0f}x "
          f"the engine (rtol 1e-10, atol 1e-12 in all three)\n")
    return {"orbit_engine": t_e, "orbit_scipy": t_s, "orbit_paper": t_p,
            "map_engine": t_map_e, "map_dop853": t_map_d, "map_rk45": t_map_r}


def paper_orbit_cost(model):
    """One continuation-style orbit solve by the paper's route: Nelder-Mead from a warm start.

    The search warm-starts each solve from the neighbouring frequency; here
    the start is the engine's cycle at OMEGA + 0.5 rad/s, solved at OMEGA.
    """
    warm = periodic_orbit(BENCHMARK, model, OMEGA + 0.5)
    t, r = timeit(lambda: reference_orbit(BENCHMARK, model, OMEGA, guess=warm.state,
                                          method="nelder-mead", integrator="RK45"), 1)
    return t, r


def section_search(model, quick, label, full_reference=True):
    print(f"=== ({label}) min_stride_frequency (resolution {RESOLUTION} rad/s), {model}, "
          f"BENCHMARK params ===")
    t_e, (res_e, solves) = timeit(
        lambda: count_orbit_solves(lambda: min_stride_frequency(BENCHMARK, model)),
        3 if quick else 7)
    n_solves = len(solves)
    wall_e = CPU_TIMES["wall"]
    rows = [["engine", fmt_t(t_e), "measured", res_e.nmaps, n_solves, "1",
             f"{res_e.omega:.4f}"]]
    t_e9, res_e9 = timeit(lambda: min_stride_frequency(BENCHMARK, model, rtol=1e-9, atol=1e-11),
                          3 if quick else 7)
    rows.append(["engine, rtol 1e-9 / atol 1e-11", fmt_t(t_e9), "measured", res_e9.nmaps, "-",
                 f"{t_e9 / t_e:.2f}x", f"{res_e9.omega:.4f}"])
    t_warm_e, _ = timeit(lambda: periodic_orbit(
        BENCHMARK, model, OMEGA, guess=periodic_orbit(BENCHMARK, model, OMEGA + 0.5).state), 1)
    out = {"search_engine": t_e, "search_engine_wall": wall_e, "search_solves": n_solves,
           "search_maps": res_e.nmaps, "search_engine_1e9": t_e9,
           "omega_gap_1e9": abs(res_e9.omega - res_e.omega)}
    if full_reference and not quick:
        t_s, res_s = timeit(lambda: reference_min_stride_frequency(BENCHMARK, model), 1)
        rows.append(["scipy reference (DOP853 + Newton)", fmt_t(t_s), "measured (full search)",
                     res_s.nmaps, n_solves, f"{t_s / t_e:.0f}x", f"{res_s.omega:.4f}"])
    else:
        warm = periodic_orbit(BENCHMARK, model, OMEGA + 0.5)
        t_orb_s, r_orb_s = timeit(lambda: reference_orbit(BENCHMARK, model, OMEGA,
                                                          guess=warm.state), 1)
        t_s = t_orb_s * n_solves
        rows.append(["scipy reference (DOP853 + Newton)", fmt_t(t_s),
                     f"estimated: {fmt_t(t_orb_s)}/orbit ({r_orb_s.nmaps} maps) x {n_solves} "
                     "solves", r_orb_s.nmaps * n_solves, n_solves, f"{t_s / t_e:.0f}x", "-"])
    out["search_scipy"] = t_s
    t_orb, r_orb = paper_orbit_cost(model)
    t_p = t_orb * n_solves
    rows.append(["paper's route (RK45 + Nelder-Mead)", fmt_t(t_p),
                 f"estimated: {fmt_t(t_orb)}/orbit ({r_orb.nmaps} maps) x {n_solves} solves",
                 r_orb.nmaps * n_solves, n_solves, f"{t_p / t_e:.0f}x", "-"])
    out["search_paper"] = t_p
    table(rows, ["route", "cpu time", "how", "maps", "orbit solves", "ratio", "omega_min"])
    print(f"engine: best wall time {fmt_t(wall_e)} (cpu {fmt_t(t_e)}); "
          f"{res_e.nmaps} maps in {n_solves} orbit solves, "
          f"{t_e / res_e.nmaps * 1e3:.3f} ms per map overall "
          f"(a warm-started engine orbit solve with multipliers: {fmt_t(t_warm_e)})\n")
    return out


def synthetic_row(i, rng):
    """A row shaped like ``sweep``'s (ModelParams fields + MinFrequencyResult.to_dict())."""
    p = BENCHMARK.replace(stiffness=float(rng.uniform(5e3, 3e4)),
                          mass=float(rng.uniform(40, 120)))
    row = p.to_dict()
    w = float(rng.uniform(10, 40))
    row.update({"model": "fixed_hip", "omega_min": w, "omega_min_hz": w / (2 * math.pi),
                "bracket_low": w - 0.01, "bracket_high": w, "crossing": "flip",
                "reason": "ok", "upper_edge": math.nan, "omega_max": 2.5 * w,
                "max_multiplier_at_edge": float(rng.uniform(0.9, 1)), "nmaps": 800,
                "found": True, "ok": True, "time_s": 0.3, "rule": "lowest", "n_bands": 1,
                "omega_min_first_band": w, "omega_min_lowest_band": w,
                "bands": f"[{w:.2f}, {2 * w:.2f}] (flip/flip)", "branch_end": "grazing",
                "branch_end_event": "stance_force_min", "branch_end_omega": 0.5 * w,
                "edge_kind": "flip", "edge_event": "", "edge_omega": w - 0.005,
                "edge_value": 1.0, "edge_precision": 0.01})
    row.update({f"margin_{k}": float(rng.uniform(0, 1)) for k in (
        "stance_force_touchdown", "stance_force_min", "leading_force_touchdown",
        "leading_force_min", "double_support_time", "liftoff_before_section",
        "swing_clearance", "tilt_margin")})
    return row


def section_memory(quick):
    import pandas as pd

    from pathlib import Path

    from frontal.analysis.sweeps import _params_key, checkpoint_bytes, load_checkpoint, sweep

    print("=== (d) memory of a sweep result table ===")
    n = 10_000
    rng = np.random.default_rng(0)
    gc.collect()
    tracemalloc.start()
    rows = [synthetic_row(i, rng) for i in range(n)]
    ckpt = {_params_key(BENCHMARK.replace(stiffness=r["stiffness"], mass=r["mass"])): r
            for r in rows}
    df = pd.DataFrame.from_records(rows)
    cur, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    blob = checkpoint_bytes({}, ckpt)
    with tempfile.TemporaryDirectory() as tmp:
        ck = Path(tmp) / "ck.jsonl"
        ck.write_bytes(blob)
        t0 = time.perf_counter()
        load_checkpoint(ck)
        t_load = time.perf_counter() - t0
    print(f"(d1) measured directly: {n} rows of {len(rows[0])} fields as row dicts + checkpoint "
          f"index + DataFrame: {cur / 2**20:.1f} MiB held, {peak / 2**20:.1f} MiB peak "
          f"(tracemalloc); DataFrame alone {df.memory_usage(deep=True).sum() / 2**20:.1f} MiB; "
          f"checkpoint file {len(blob) / 2**20:.1f} MiB, loads in {fmt_t(t_load)}")
    mem_10k = cur / 2**20
    del rows, ckpt, df, blob
    # a real serial sweep, measured and extrapolated
    m = 6 if quick else 20
    pts = [BENCHMARK.replace(stiffness=float(k)) for k in np.linspace(9e3, 2e4, m)]
    sweep(pts[:1], "fixed_hip", executor="serial", progress=False)  # warm-up
    gc.collect()
    tracemalloc.start()
    t0 = time.perf_counter()
    df = sweep(pts, "fixed_hip", executor="serial", progress=False)
    t_sweep = time.perf_counter() - t0
    cur, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    per = cur / m
    print(f"(d2) real serial sweep of {m} points: {cur / 2**10:.0f} KiB held after, "
          f"{peak / 2**20:.1f} MiB peak while running (tracemalloc), {t_sweep:.1f} s; "
          f"extrapolated held memory for {n} points: {per * n / 2**20:.1f} MiB "
          f"(target < 1024 MiB); found {int(df.found.sum())}/{m}")
    rss = _rss_mib()
    if rss:
        print(f"     process peak RSS so far (includes numba, scipy, pandas): {rss:.0f} MiB")
    print()
    return {"mem_10k_mib": mem_10k, "mem_10k_extrapolated_mib": per * n / 2**20}


def _rss_mib():
    try:
        import resource

        return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    except Exception:  # noqa: BLE001
        return None


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="fewer repeats, estimate slow routes")
    ap.add_argument("--skip-extended", action="store_true")
    args = ap.parse_args(argv)
    print(f"python {sys.version.split()[0]}, {os.cpu_count()} cores, single-threaded runs")
    t0 = time.perf_counter()
    periodic_orbit(BENCHMARK, "fixed_hip", OMEGA)  # warm up numba (compile or load cache)
    min_stride_frequency(BENCHMARK, "fixed_hip")
    print(f"numba warm-up (compile or load from cache): {time.perf_counter() - t0:.1f} s\n")

    try:
        print(f"load average: {', '.join(f'{x:.1f}' for x in os.getloadavg())}\n")
    except OSError:
        pass
    out = section_orbit("fixed_hip", args.quick, "a")
    out.update(section_search("fixed_hip", args.quick, "b"))

    if not args.skip_extended:
        try:
            from frontal.dynamics.models import get_model

            get_model("extended")
            have_ext = True
        except ValueError as exc:
            print(f"=== (c) extended model: skipped ({exc}) ===\n")
            have_ext = False
        if have_ext:
            try:
                t0 = time.perf_counter()
                periodic_orbit(BENCHMARK, "extended", OMEGA)
                print(f"extended warm-up: {time.perf_counter() - t0:.1f} s")
                ext = section_orbit("extended", True, "c")
                if not args.quick:
                    ext.update(section_search("extended", True, "c", full_reference=False))
                out.update({f"ext_{k}": v for k, v in ext.items()})
            except Exception as exc:  # noqa: BLE001 - report and go on
                print(f"=== (c) extended model: failed, skipped: {type(exc).__name__}: {exc} ===\n")
    out.update(section_memory(args.quick))

    print("=== summary against the speed targets (fixed hip, BENCHMARK params) ===")
    e = out["search_engine"]
    checks = [
        ("min_stride_frequency, engine, one core", fmt_t(e), "< 0.2 s", e < 0.2),
        ("  same, engine at rtol 1e-9 (omega_min change "
         f"{out['omega_gap_1e9']:.1e} rad/s)", fmt_t(out["search_engine_1e9"]), "< 0.2 s",
         out["search_engine_1e9"] < 0.2),
        ("  same, against the aim", fmt_t(e), "~ 50 ms (aim)", e < 0.05),
    ]
    if "ext_search_engine" in out:
        checks.append(("min_stride_frequency, extended, engine", fmt_t(out["ext_search_engine"]),
                       "< 5 s", out["ext_search_engine"] < 5.0))
    checks += [
        ("paper's route / engine", f"{out['search_paper'] / e:.0f}x", ">= 100x",
         out["search_paper"] / e >= 100),
        ("scipy reference / engine", f"{out['search_scipy'] / e:.0f}x", ">= 20x",
         out["search_scipy"] / e >= 20),
        ("10,000-row table memory (measured, d1)", f"{out['mem_10k_mib']:.0f} MiB",
         "< 1024 MiB", out["mem_10k_mib"] < 1024),
        ("10,000-point sweep memory (extrapolated, d2)",
         f"{out['mem_10k_extrapolated_mib']:.0f} MiB", "< 1024 MiB",
         out["mem_10k_extrapolated_mib"] < 1024),
    ]
    table([[a, b, c, "met" if ok else "NOT met"] for a, b, c, ok in checks],
          ["quantity", "measured", "target", ""])
    return out


if __name__ == "__main__":
    main()
