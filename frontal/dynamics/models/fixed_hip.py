"""Fixed-hip model (paper Fig. 1a): hips locked at 90 deg, the body pivots on the stance ankle."""
from . import _engine_rigid, rigid
from .. import validation
from .base import Model

MODEL_NAME = "fixed_hip"
CONTROL_KEYS = ("kp", "kd", "clearance")
"""Keys of ``control``: stance PD gains K_P (N m/rad) and K_D (N m s/rad), both >= 0, and
the released foot's clearance h_c (m, in (0, 0.05], default 1 mm; see
:func:`frontal.dynamics.models.rigid.guards`)."""


def _gains(params, control):
    """Passive by default; ``control={"kp": 150}`` adds the stance-ankle PD (paper: 150 N m/rad);
    ``control={"clearance": h_c}`` alone changes only the released foot's clearance."""
    ctl = validation.gains(MODEL_NAME, control, CONTROL_KEYS)
    out = {"clearance": ctl.pop("clearance")} if "clearance" in ctl else {}
    if not ctl:
        return out
    kp = ctl.get("kp", 150.0)
    kd = ctl.get("kd")
    kd = rigid.default_kd(params, rigid.FIXED_HIP, kp) if kd is None else kd
    return {**out, "kp_stance": kp, "kd_stance": kd}


MODEL = Model(
    name="fixed_hip", rhs=rigid.rhs, guards=rigid.guards, reset=rigid.reset,
    variant=rigid.FIXED_HIP,
    state_names=("l_st", "theta_a", "l_st_dot", "theta_a_dot", "l_sw"), section_dim=5,
    initial_state=rigid.initial_state, kinematics=rigid.kinematics, default_gains=_gains,
    points=rigid.points, forces=rigid.forces, integrate=_engine_rigid.integrate,
    integrate_variational=_engine_rigid.integrate_variational,
    guards_along=_engine_rigid.guards_along,
    energy=lambda y, p: rigid.energy(y[0], y[1], y[2], y[3], p), tilt_name="theta_a",
    description="fixed hip: stance leg, pelvis and torso one rigid body on the stance ankle",
)
