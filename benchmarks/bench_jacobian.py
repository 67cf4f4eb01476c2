"""Poincare Jacobian: variational equations vs central finite differences.

For each model at the benchmark parameters: the time of one Jacobian by each
route at the default tolerance, and each route's distance from a reference
Jacobian (variational at rtol 1e-12). This is the evidence behind
``periodic_orbit(..., jacobian="auto")`` taking the variational route.

    python benchmarks/bench_jacobian.py
"""
from __future__ import annotations

import time

import numpy as np

import frontal.analysis.orbits as O
from frontal import BENCHMARK
from frontal.analysis.orbits import MapContext, periodic_orbit

CASES = [("fixed_hip", 18.0), ("fixed_ankle", 20.0), ("extended", 28.0)]


def best(fn, repeat):
    ts = []
    out = None
    for _ in range(repeat):
        t0 = time.process_time()
        out = fn()
        ts.append(time.process_time() - t0)
    return min(ts), out


def main():
    print(f"{'model':12s} {'route':26s} {'cpu time':>10s} {'max|J - J_ref|':>15s} "
          f"{'max|mu| error':>14s}")
    for model, omega in CASES:
        r = periodic_orbit(BENCHMARK, model, omega)
        ref_ctx = MapContext.build(BENCHMARK, model, omega, rtol=1e-12, atol=1e-14)
        J_ref = O.jacobian_variational(ref_ctx, r.state)
        mu_ref = np.max(np.abs(np.linalg.eigvals(J_ref)))
        ctx = MapContext.build(BENCHMARK, model, omega)
        repeat = 3 if model == "extended" else 20
        routes = [("variational (default)", lambda: O.jacobian_variational(ctx, r.state))]
        for step in (5e-4, 1e-6):
            def fd(step=step):
                old = O.FD_STEP
                O.FD_STEP = step
                try:
                    return O.jacobian_fd(ctx, r.state, central=True)
                finally:
                    O.FD_STEP = old
            routes.append((f"central FD, step {step:g}", fd))
        for name, fn in routes:
            t, J = best(fn, repeat)
            err = np.max(np.abs(J - J_ref))
            mu_err = abs(np.max(np.abs(np.linalg.eigvals(J))) - mu_ref)
            print(f"{model:12s} {name:26s} {t * 1e3:8.2f} ms {err:15.2e} {mu_err:14.2e}")


if __name__ == "__main__":
    main()
