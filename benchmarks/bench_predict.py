"""The bounce's resonance edge omega_b: the root find against the scan it replaces.

Run from the repository root::

    python benchmarks/bench_predict.py            # benchmark robot and 10 cohort-like robots
    python benchmarks/bench_predict.py --quick    # benchmark robot only, fewer repeats

Times (best process CPU time of several runs, single thread, numba warmed up):

* ``frontal.predict.bounce_resonance``: a root find on the upright bounce's
  3 x 3 map with its exact Jacobian (variational equations at rho = 0);
* ``frontal.analysis.linear.bounce_resonance``: the scan it replaces (steps of
  0.25 rad/s down from 2 (omega_n + omega_p), finite-difference Jacobians,
  bisection to 0.01 rad/s), in the same process; the ratio is old / new;
* for scale, one ``min_stride_frequency`` of the fixed-hip model, the
  nonlinear search whose result omega_b predicts.

Target: omega_b in at most a few tens of milliseconds (aim 30 ms) at the benchmark.
"""
from __future__ import annotations

import argparse
import os
import sys

sys.path.insert(0, os.path.dirname(__file__))

from bench_core import fmt_t, table, timeit  # noqa: E402

from frontal import BENCHMARK, predict  # noqa: E402
from frontal.analysis import linear as L  # noqa: E402
from frontal.analysis.search import min_stride_frequency  # noqa: E402

TARGET = 0.030
"""Aim for one omega_b at the benchmark (s of CPU time)."""


def robots(n: int):
    """``n`` robots in the paper's ranges (omega_n 9-20 rad/s, l0 0.7-1.2 m; at omega_n = 8 rad/s
    and l0 = 0.7 m the retraction is shallower than the static sag: no upright gait)."""
    out = []
    for i in range(n):
        wn = 9.0 + 11.0 * i / max(1, n - 1)
        l0 = 0.7 + 0.5 * ((i * 7) % n) / max(1, n - 1)
        out.append(BENCHMARK.replace(leg_length=l0, hip_width=0.5 * l0,
                                     mass=BENCHMARK.stiffness / wn ** 2))
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="benchmark robot only, fewer repeats")
    a = ap.parse_args(argv)
    rep = 3 if a.quick else 7
    print(f"load average {os.getloadavg()[0]:.2f} ({os.cpu_count()} cores)\n")
    # warm the compiled code
    predict.bounce_resonance(BENCHMARK)
    L.bounce_resonance(BENCHMARK, step=2.0)
    min_stride_frequency(BENCHMARK, "fixed_hip")
    rows = []
    for k, p in enumerate([BENCHMARK] + ([] if a.quick else robots(10))):
        t_new, new = timeit(lambda: predict.bounce_resonance(p), rep)
        t_old, old = timeit(lambda: L.bounce_resonance(p), max(1, rep // 3))
        name = "benchmark" if k == 0 else f"robot {k}"
        rows.append([name, f"{p.natural_frequency:.2f}", f"{new.omega:.4f}", f"{old:.4f}",
                     fmt_t(t_new), str(new.evaluations), fmt_t(t_old), f"{t_old / t_new:.0f}x"])
        if k == 0:
            t_bench = t_new
    t_search, res = timeit(lambda: min_stride_frequency(BENCHMARK, "fixed_hip"), rep)
    table(rows, ["robot", "omega_n (rad/s)", "omega_b new (rad/s)", "old scan (rad/s)",
                 "new", "gaits solved", "old scan", "old / new"])
    print(f"for scale: one fixed-hip min_stride_frequency at the benchmark {fmt_t(t_search)} "
          f"(omega_s,min = {res.omega:.3f} rad/s), {t_search / t_bench:.0f}x omega_b's time")
    ok = t_bench <= TARGET
    print(f"target: omega_b at the benchmark <= {fmt_t(TARGET)}: {fmt_t(t_bench)} -> "
          f"{'met' if ok else 'NOT met'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
