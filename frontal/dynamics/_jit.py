"""The package's compiler decorator: ``numba.njit`` under NumPy's error model.

Numba's default ("python") error model checks the divisor of every floating
point division and raises ``ZeroDivisionError`` when it is zero: a compare and
a branch (and an exception path) at each division of the right-hand sides,
guards and Jacobians, which also keeps LLVM from optimising across them.
Under the "numpy" model a division by zero gives inf or nan as IEEE 754 and
NumPy do. For every non-zero divisor the result is the same, bit for bit. The
integrators treat a non-finite error estimate as a rejected step and cut it,
so a right-hand side that divides by zero ends its run with the status "step
too small" instead of an exception.

Numba's on-disk cache is keyed by each function's source file, not by its
compile options: a change here must come with a change of every file that
uses it (or ``__pycache__`` cleared) to take effect.
"""
from __future__ import annotations

import functools

import numba

ERROR_MODEL = "numpy"

njit = functools.partial(numba.njit, error_model=ERROR_MODEL)
"""``numba.njit`` with ``error_model="numpy"``: ``@njit``, ``@njit(cache=True, ...)``."""
