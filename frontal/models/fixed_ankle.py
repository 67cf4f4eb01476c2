"""Fixed-ankle model (paper Fig. 1b): stance leg vertical, the pelvis pivots on the stance hip."""
from . import _engine_rigid, rigid
from .. import validation
from .base import Model

MODEL_NAME = "fixed_ankle"
CONTROL_KEYS = ("kp", "kd")
"""Keys of ``control``: stance PD gains K_P (N m/rad) and K_D (N m s/rad), both >= 0."""


def _gains(params, control):
    """Passive by default; ``control={"kp": 300}`` adds the stance-hip PD (paper: 300 N m/rad)."""
    ctl = validation.gains(MODEL_NAME, control, CONTROL_KEYS)
    if not ctl:
        return {}
    kp = ctl.get("kp", 300.0)
    kd = ctl.get("kd")
    kd = rigid.default_kd(params, rigid.FIXED_ANKLE, kp) if kd is None else kd
    return {"kp_stance": kp, "kd_stance": kd}


def _check(params):
    """With d = 0 and I = 0 the torso sits on the pelvis line: at zero tilt, l and theta
    move it the same way and the mass matrix is singular (det = m^2 rho^2 sin^2 theta)."""
    if params.torso_offset == 0 and params.gyration_radius == 0:
        raise ValueError("torso_offset = 0 with gyration_radius = 0 makes the fixed-ankle "
                         "model singular; use torso_offset > 0 or gyration_radius > 0")


MODEL = Model(
    name="fixed_ankle", rhs=rigid.rhs, guards=rigid.guards, reset=rigid.reset,
    variant=rigid.FIXED_ANKLE,
    state_names=("l_st", "theta_h", "l_st_dot", "theta_h_dot", "l_sw"), section_dim=5,
    initial_state=rigid.initial_state, kinematics=rigid.kinematics, default_gains=_gains,
    points=rigid.points, forces=rigid.forces, integrate=_engine_rigid.integrate,
    integrate_variational=_engine_rigid.integrate_variational,
    energy=lambda y, p: rigid.energy(y[0], y[1], y[2], y[3], p), tilt_name="theta_h",
    description="fixed ankle: stance leg vertical, pelvis rotates about the stance hip",
    check=_check,
)
