"""One thread everywhere and one core: import this before numpy in a benchmark script.

Process CPU time would otherwise count BLAS or numba worker threads' spinning
as the timed code's.
"""
from __future__ import annotations

import math
import os
import sys

for _v in ("NUMBA_NUM_THREADS", "OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")


def pin() -> str:
    """Pin this process to its first allowed core; a line saying so, with the load average."""
    try:
        core = sorted(os.sched_getaffinity(0))[0]
        os.sched_setaffinity(0, {core})
        pinned = f"pinned to core {core}"
    except (AttributeError, OSError):  # pragma: no cover - not Linux
        pinned = "not pinned (no sched_setaffinity)"
    load = os.getloadavg() if hasattr(os, "getloadavg") else (math.nan,) * 3
    return (f"load average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}; {pinned}; "
            f"{os.cpu_count()} cores; python {sys.version.split()[0]}")
