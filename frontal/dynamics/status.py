"""Reasons a run is not a walking cycle (book/conventions.md, "Not a walking cycle")."""

OK = 0
FLIGHT = 1
LEADING_LIFTOFF = 2
NEGATIVE_TOUCHDOWN_FORCE = 3
EARLY_TOUCHDOWN = 4
FALL = 5
NO_LIFTOFF = 6
NO_TOUCHDOWN = 7
MAX_STEPS = 8
STEP_TOO_SMALL = 9
NO_CONVERGENCE = 10
SWING_FOOT_BELOW_GROUND = 11
NOT_CLEARED = 12

REASONS = {
    OK: "ok",
    FLIGHT: "flight: the stance leg force fell to zero in single support",
    LEADING_LIFTOFF: "the leading leg lifted off first in double support",
    NEGATIVE_TOUCHDOWN_FORCE: "touchdown with a negative leg force",
    EARLY_TOUCHDOWN: "touchdown before the Poincare section",
    FALL: "fall: tilt beyond 60 degrees",
    NO_LIFTOFF: "still in double support at the Poincare section",
    NO_TOUCHDOWN: "no touchdown within half a stride",
    MAX_STEPS: "integrator step limit reached",
    STEP_TOO_SMALL: "integrator step size underflow",
    NO_CONVERGENCE: "no periodic orbit found (shooting did not converge)",
    SWING_FOOT_BELOW_GROUND: "swing foot below the ground at the section",
    NOT_CLEARED: "the released foot had not risen above the clearance by the Poincare section",
}

SHORT = {
    OK: "ok", FLIGHT: "flight", LEADING_LIFTOFF: "leading_liftoff",
    NEGATIVE_TOUCHDOWN_FORCE: "negative_touchdown_force", EARLY_TOUCHDOWN: "early_touchdown",
    FALL: "fall", NO_LIFTOFF: "no_liftoff", NO_TOUCHDOWN: "no_touchdown",
    MAX_STEPS: "max_steps", STEP_TOO_SMALL: "step_too_small", NO_CONVERGENCE: "no_orbit",
    SWING_FOOT_BELOW_GROUND: "swing_foot_below_ground", NOT_CLEARED: "not_cleared",
}


def reason(code: int) -> str:
    return REASONS.get(int(code), f"unknown status {code}")
