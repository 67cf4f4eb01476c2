"""The paper's predictors (fits to be tested, never used as inputs).

- Minimum hip width of the fixed-hip model, eq. 3: w_min ~ 4 sqrt(l_eq) / omega_n.
- Minimum stride frequency, eqs. 4-5: omega_hat_s ~ sqrt(k_hat) + 1, i.e.
  omega_s,min ~ omega_n + omega_p with omega_p = sqrt(g / l), l = sqrt(l0^2 + rho^2).
"""
from __future__ import annotations

import math

from ..dynamics import validation
from ..dynamics.params import GRAVITY, ModelParams


def min_hip_width(params: ModelParams) -> float:
    """Paper eq. 3: w_min = 4 sqrt(l_eq) / omega_n (m).

    The formula mixes units (sqrt of a length over a frequency), as in the
    paper: l_eq in m, omega_n in rad/s.
    """
    validation.model_params(params)
    return 4.0 * math.sqrt(params.equilibrium_length) / params.natural_frequency


def min_stride_frequency(params: ModelParams) -> float:
    """Paper eq. 5: omega_s,min = omega_n + omega_p (rad/s)."""
    validation.model_params(params)
    return params.natural_frequency + params.pendulum_frequency


def dimensionless_frequency(params: ModelParams, omega: float) -> float:
    """omega_hat = omega / sqrt(g / l), l = sqrt(l0^2 + rho^2) (paper eq. 4)."""
    validation.model_params(params)
    omega = validation.omega(omega)
    return omega / math.sqrt(GRAVITY / params.pendulum_length)


def dimensionless_prediction(params: ModelParams) -> float:
    """Paper eq. 4: omega_hat_s,min = sqrt(k_hat) + 1."""
    validation.model_params(params)
    return math.sqrt(params.dimensionless_stiffness) + 1.0
