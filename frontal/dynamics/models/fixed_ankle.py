"""Fixed-ankle model (paper Fig. 1b): stance leg vertical, the pelvis pivots on the stance hip."""
import math

from . import _engine_rigid, rigid
from .. import validation
from .base import Model

MODEL_NAME = "fixed_ankle"
CONTROL_KEYS = ("kp", "kd", "clearance")
"""Keys of ``control``: stance PD gains K_P (N m/rad) and K_D (N m s/rad), both >= 0, and
the released foot's clearance h_c (m, in (0, 0.05], default 1 mm; see
:func:`frontal.dynamics.models.rigid.guards`)."""


def _gains(params, control):
    """Passive by default; ``control={"kp": 300}`` adds the stance-hip PD (paper: 300 N m/rad);
    ``control={"clearance": h_c}`` alone changes only the released foot's clearance."""
    ctl = validation.gains(MODEL_NAME, control, CONTROL_KEYS)
    out = {"clearance": ctl.pop("clearance")} if "clearance" in ctl else {}
    if not ctl:
        return out
    kp = ctl.get("kp", 300.0)
    kd = ctl.get("kd")
    kd = rigid.default_kd(params, rigid.FIXED_ANKLE, kp) if kd is None else kd
    return {**out, "kp_stance": kp, "kd_stance": kd}


SINGULAR_RATIO = 1e-5
"""Smallest sqrt(d^2 + r_g^2) / l0 accepted: below about 1e-6 the mass matrix is singular
in double precision and the integrator divides by zero."""


def _check(params):
    """With d = 0 and I = 0 the torso sits on the pelvis line: at zero tilt, l and theta
    move it the same way and the mass matrix is singular (det = m^2 rho^2 sin^2 theta);
    a torso offset and radius of gyration both within float noise of 0 are singular too."""
    lever = math.hypot(params.torso_offset, params.gyration_radius)
    if lever < SINGULAR_RATIO * params.leg_length:
        raise ValueError(
            f"torso_offset = {params.torso_offset:g} m with gyration_radius = "
            f"{params.gyration_radius:g} m makes the fixed-ankle model singular; need "
            f"sqrt(torso_offset^2 + gyration_radius^2) >= {SINGULAR_RATIO:g} * leg_length = "
            f"{SINGULAR_RATIO * params.leg_length:g} m")


MODEL = Model(
    name="fixed_ankle", rhs=rigid.rhs, guards=rigid.guards, reset=rigid.reset,
    variant=rigid.FIXED_ANKLE,
    state_names=("l_st", "theta_h", "l_st_dot", "theta_h_dot", "l_sw"), section_dim=5,
    initial_state=rigid.initial_state, kinematics=rigid.kinematics, default_gains=_gains,
    points=rigid.points, forces=rigid.forces, integrate=_engine_rigid.integrate,
    integrate_variational=_engine_rigid.integrate_variational,
    guards_along=_engine_rigid.guards_along,
    energy=lambda y, p: rigid.energy(y[0], y[1], y[2], y[3], p), tilt_name="theta_h",
    description="fixed ankle: stance leg vertical, pelvis rotates about the stance hip",
    check=_check,
)
