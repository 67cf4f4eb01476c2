"""Packed parameter vector shared by the compiled models and the engine.

Compiled code (numba) cannot take dataclasses, so :func:`pack` flattens a
:class:`~frontal.dynamics.params.ModelParams`, a stride frequency and the control gains
into one float64 array with the fixed slots below.
"""
from __future__ import annotations

import math

import numpy as np

from .params import GRAVITY, ModelParams, check_omega

(P_M, P_K, P_B, P_L0, P_RHO, P_D, P_I, P_G, P_DELTA, P_S, P_T, P_PROFILE,
 P_KP_ST, P_KD_ST, P_KP_SW, P_KD_SW, P_MLEG, P_LM, P_FALL, P_KP_ANK, P_KD_ANK,
 P_VARIANT, P_SWING_DS, P_HC) = range(24)
N_P = 24

FALL_ANGLE = math.radians(60.0)
"""Tilt beyond which a cycle counts as a fall (book/conventions.md)."""

CLEARANCE = 1e-3
"""Default clearance h_c (m): a released foot (the trailing foot after liftoff) can touch
down only after it has first risen above h_c; below it, scuffing is ignored
(book/conventions.md, "Contact")."""

CLEARANCE_MAX = 0.05
"""Largest clearance h_c accepted (m)."""


def pack(params: ModelParams, omega: float, gains=None, variant: int = 0) -> np.ndarray:
    """Flatten parameters, stride frequency omega (rad/s) and control gains.

    ``gains`` is a mapping with any of ``kp_stance``, ``kd_stance`` (stance hip
    or the single stance joint), ``kp_ankle``, ``kd_ankle`` (extended model's
    stance ankle), ``kp_swing``, ``kd_swing`` (N m/rad, N m s/rad); missing
    gains are zero; ``swing_pd_ds`` = 1 keeps the extended model's swing-hip PD
    on in double support (0: the leading leg is passive); ``clearance`` is the
    released foot's clearance h_c (m, default :data:`CLEARANCE`). ``variant`` selects a member of a model family (for
    example fixed hip / fixed ankle in :mod:`frontal.dynamics.models.rigid`).
    """
    omega = check_omega(omega)
    p = np.zeros(N_P)
    p[P_M] = params.mass
    p[P_K] = params.stiffness
    p[P_B] = params.damping
    p[P_L0] = params.leg_length
    p[P_RHO] = params.rho
    p[P_D] = params.torso_offset
    p[P_I] = params.inertia
    p[P_G] = GRAVITY
    p[P_DELTA] = params.retraction_depth
    p[P_S] = params.swing_fraction
    p[P_T] = 2.0 * math.pi / omega
    p[P_PROFILE] = 0.0 if params.profile == "quintic" else 1.0
    p[P_MLEG] = params.leg_mass_fraction
    p[P_LM] = params.leg_mass_offset
    p[P_FALL] = FALL_ANGLE
    p[P_VARIANT] = variant
    p[P_HC] = CLEARANCE
    if gains:
        slots = {"kp_stance": P_KP_ST, "kd_stance": P_KD_ST, "kp_swing": P_KP_SW,
                 "kd_swing": P_KD_SW, "kp_ankle": P_KP_ANK, "kd_ankle": P_KD_ANK,
                 "swing_pd_ds": P_SWING_DS, "clearance": P_HC}
        for name, value in gains.items():
            if name not in slots:
                raise ValueError(f"unknown gain {name!r}; known: {sorted(slots)}")
            v = float(value)
            if not math.isfinite(v) or v < 0:
                raise ValueError(f"{name} = {value!r} must be finite and >= 0")
            if name == "clearance" and not 0.0 < v <= CLEARANCE_MAX:
                raise ValueError(f"clearance = {value!r} m must be in (0, {CLEARANCE_MAX:g}] m")
            p[slots[name]] = v
    return p
