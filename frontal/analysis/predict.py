"""Predictors of the minimum stride frequency: the paper's fits and a derived one.

The paper's (fits to be tested, never used as inputs):

- Minimum hip width of the fixed-hip model, eq. 3: w_min ~ 4 sqrt(l_eq) / omega_n.
- Minimum stride frequency, eqs. 4-5: omega_hat_s ~ sqrt(k_hat) + 1, i.e.
  omega_s,min ~ omega_n + omega_p with omega_p = sqrt(g / l), l = sqrt(l0^2 + rho^2).

Derived from the models (:func:`bounce_resonance`): the bounce's resonance edge
omega_b, the stride frequency at which the upright bouncing gait's multiplier pair
meets the negative real axis, found by a root find on the bounce alone; it depends
on the robot only through omega_n and the dimensionless groups of
:func:`bounce_groups`, and optionally carries a correction for the hip width
against its threshold (:func:`width_correction`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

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


# --------------------------------------------------------------------------
# a derived predictor: the bounce's resonance edge omega_b
# --------------------------------------------------------------------------
BOUNCE_MODELS = ("fixed_hip", "fixed_ankle")
"""Models whose upright bouncing gait the bounce predictor uses (the same motion for both)."""


def bounce_groups(params: ModelParams) -> dict:
    """The dimensionless groups the upright bounce depends on.

    With time in units of 1/omega_n and lengths in units of the static sag
    m g / k, the tilt-free bounce (stance and swing leg lengths, the
    neutral-length clock, touchdown where the swing leg reaches the ground,
    liftoff where the trailing leg's force vanishes) depends only on

    * ``damping_ratio`` zeta = b / (2 sqrt(k m));
    * ``swing_fraction`` s;
    * ``retraction_over_sag`` D = Delta k / (m g), the swing leg's retraction
      depth Delta = retraction * l0 against the static sag;
    * ``profile``, the shape of the retraction;

    and on the stride frequency only as omega_s / omega_n. The hip width
    does not enter (the tilt is held at zero) and the leg length only
    through D, so omega_b / omega_n is a function of these groups alone.
    """
    validation.model_params(params)
    sag = params.mass * GRAVITY / params.stiffness
    return {"damping_ratio": params.damping_ratio, "swing_fraction": params.swing_fraction,
            "retraction_over_sag": params.retraction_depth / sag, "profile": params.profile}


WIDTH_CORRECTION = {"fixed_hip": (0.9724, -0.0200), "fixed_ankle": (0.9687, -0.0156)}
"""(a, b) of the hip-width correction omega_s,min ~ omega_b (a + b ln(w / w_thr - 1)), each
model's own threshold width w_thr: least squares on the computed omega_s,min (first band) of
eight random robots of the paper's ranges at 1.02-2 w_thr (book chapter "Predicting the
minimum stride frequency"; within about 1 % there)."""

WIDTH_RANGE = (1.02, 2.0)
"""Range of w / w_thr over which :data:`WIDTH_CORRECTION` was fitted."""


@dataclass(frozen=True)
class BounceResonance:
    """The bounce's resonance edge omega_b of one robot (:func:`bounce_resonance`).

    Attributes
    ----------
    omega : float
        omega_b (rad/s): the stride frequency at which the complex pair of
        bounce multipliers of the upright gait meets the negative real axis;
        ``nan`` when no crossing was found (see ``reason``).
    bracket : (float, float)
        (low, high) rad/s: the pair is real and negative at ``low`` and
        complex at ``high``; ``omega`` lies between, to ``xtol``.
    natural_frequency : float
        omega_n = sqrt(k/m) (rad/s).
    scanned : (float, float)
        The range searched, (omega_min, omega_max) in rad/s.
    reason : str
        ``"ok"``, or why no crossing was found in ``scanned``.
    multiplier : float
        The double real bounce multiplier at omega_b (about -0.7 in the
        paper's ranges); ``nan`` if none.
    evaluations : int
        Upright gaits solved (each with its 3 x 3 bounce Jacobian).
    model : str
        The model named in the call (the bounce is the same for both
        simple models).
    width_ratio : float
        w / w_thr when a threshold width was given, else ``nan``.
    corrected : float
        omega_b with the hip-width correction of ``model``
        (:data:`WIDTH_CORRECTION`) when a threshold width was given, else ``nan``.
    """

    omega: float
    bracket: tuple
    natural_frequency: float
    scanned: tuple
    reason: str
    multiplier: float
    evaluations: int
    model: str
    width_ratio: float = math.nan
    corrected: float = math.nan

    @property
    def found(self) -> bool:
        return math.isfinite(self.omega)

    @property
    def ratio(self) -> float:
        """omega_b / omega_n (-)."""
        return self.omega / self.natural_frequency

    def to_dict(self) -> dict:
        return {"model": self.model, "omega_b": self.omega, "omega_b_low": self.bracket[0],
                "omega_b_high": self.bracket[1], "ratio": self.ratio,
                "natural_frequency": self.natural_frequency, "omega_min": self.scanned[0],
                "omega_max": self.scanned[1], "reason": self.reason,
                "multiplier": self.multiplier, "evaluations": self.evaluations,
                "width_ratio": self.width_ratio, "omega_b_corrected": self.corrected}

    def __repr__(self):
        if not self.found:
            return f"BounceResonance(none in [{self.scanned[0]:.3f}, {self.scanned[1]:.3f}] " \
                   f"rad/s: {self.reason})"
        corr = (f", corrected for w/w_thr = {self.width_ratio:.3f}: {self.corrected:.4f} rad/s"
                if math.isfinite(self.corrected) else "")
        return (f"BounceResonance(omega_b={self.omega:.4f} rad/s = {self.ratio:.4f} omega_n, "
                f"bracket [{self.bracket[0]:.4f}, {self.bracket[1]:.4f}], "
                f"mu={self.multiplier:.4f}{corr})")


def _pair_split(mu) -> float:
    """(mu1 - mu2)^2 / |mu1 mu2| of the two largest bounce multipliers (real: a symmetric
    function of the pair): < 0 for a complex pair, > 0 for two distinct real ones, and
    smooth through their collision, so a root finder can locate it."""
    d = (mu[0] - mu[1]) ** 2 / abs(mu[0] * mu[1])
    return float(d.real)


def width_correction(model: str, width_ratio: float) -> float:
    """Factor a + b ln(w / w_thr - 1) by which omega_s,min exceeds omega_b (:data:`WIDTH_CORRECTION`).

    ``width_ratio`` = w / w_thr, the hip width over the model's threshold
    width, must lie in :data:`WIDTH_RANGE`, where the correction was fitted.
    """
    name = validation.model(model).name
    validation.choice("model", name, BOUNCE_MODELS)
    x = validation.number("width_ratio (hip width / hip_threshold)", width_ratio, *WIDTH_RANGE)
    a, b = WIDTH_CORRECTION[name]
    return a + b * math.log(x - 1.0)


def bounce_resonance(params: ModelParams, model: str = "fixed_hip", *, omega_max=None,
                     omega_min=None, xtol: float = 1e-4, steps: int = 200,
                     hip_threshold=None) -> BounceResonance:
    """The bounce's resonance edge omega_b: a derived predictor of omega_s,min.

    The upright bouncing gait (the simple models with the tilt held at zero,
    :func:`frontal.analysis.linear.upright_gait`) is parametrically excited:
    its leg stiffness alternates between k (single support) and 2k (double
    support) once per step. As omega_s falls, its complex pair of
    multipliers turns towards the negative real axis and meets it at
    omega_b, the upper edge of the principal resonance tongue; below it the
    bounce comes back with its sign reversed every step, and the lateral
    mode, which is stabilised through the bounce, loses stability near
    there (book chapter "A linear theory of the minimum stride frequency").

    The search is one-dimensional and uses only the 3 x 3 bounce map and its
    exact Jacobian (:func:`frontal.analysis.linear.upright_bounce`), no
    nonlinear cycle: from one evaluation the pair's angle arg(mu) gives the
    bounce's frequency and so a first point inside the tongue; between that
    point and the last complex one, Brent's method finds the root of the
    pair's squared splitting (negative while complex, positive once real).
    A downward scan in steps of 0.05 omega_n is the fallback when that first
    guess misses. About eight upright gaits, a few milliseconds.

    Parameters
    ----------
    params : ModelParams
    model : {"fixed_hip", "fixed_ankle"}
        Named for the record: the upright bounce is the same for both.
    omega_max, omega_min : float, optional
        Range searched (rad/s), default 2 omega_n down to omega_n.
    xtol : float
        Width of the final bracket (rad/s), default 1e-4.
    steps : int
        Runge-Kutta steps per half stride of the upright gait (>= 50); at
        the default 200, omega_b agrees with 3200 steps to about 1e-7 rad/s.
    hip_threshold : float, optional
        The model's threshold hip width w_thr (m), for example from
        :func:`frontal.min_hip_width`. Then ``corrected`` is omega_b times
        :func:`width_correction` of w / w_thr (allowed in :data:`WIDTH_RANGE`):
        omega_s,min lies above omega_b near the threshold and below it at
        wide hips.

    Returns
    -------
    BounceResonance
        ``found`` is False (``omega`` nan, ``reason`` says why) when the pair
        is already real at ``omega_max``, never meets the negative real axis
        above ``omega_min``, or the upright gait stops existing first.
    """
    from scipy.optimize import brentq

    from . import linear as L

    validation.model_params(params)
    name = validation.model(model).name
    validation.choice("model", name, BOUNCE_MODELS)
    wn = params.natural_frequency
    top = validation.number("omega_max", 2.0 * wn if omega_max is None else omega_max, 0, None,
                            lo_open=True)
    bottom = validation.number("omega_min", wn if omega_min is None else omega_min, 0, top,
                               lo_open=True, hi_open=True)
    # a bracket the floats can resolve, and narrower than the range searched
    xtol = validation.number("xtol", xtol, validation.MIN_RELATIVE_RESOLUTION * top, top - bottom)
    steps = validation.integer("steps", steps, 50, 100_000)
    ratio, factor = math.nan, math.nan
    if hip_threshold is not None:
        w_thr = validation.number("hip_threshold", hip_threshold, 0, None, lo_open=True)
        ratio = params.hip_width / w_thr
        if not WIDTH_RANGE[0] <= ratio <= WIDTH_RANGE[1]:
            raise ValueError(f"hip_threshold = {w_thr:g} m gives hip_width / hip_threshold = "
                             f"{ratio:.4g}, outside the correction's range "
                             f"[{WIDTH_RANGE[0]:g}, {WIDTH_RANGE[1]:g}]")
        factor = width_correction(name, ratio)
    evals = {}

    def bounce(om, near):
        """Bounce multipliers at ``om`` warm-started from the nearest solved gait."""
        guess = evals[min(evals, key=lambda o: abs(o - om))][1] if (near and evals) else None
        mu, z, _ = L.upright_bounce(params, om, guess, steps)
        evals[om] = (mu, z)
        return mu

    def inside(mu):
        return len(mu) >= 2 and _pair_split(mu) > 0 and mu[0].real < 0

    def result(omega=math.nan, bracket=(math.nan, math.nan), reason="ok", mult=math.nan):
        return BounceResonance(float(omega), tuple(float(b) for b in bracket), wn,
                               (bottom, top), reason, float(mult), len(evals), name,
                               ratio, float(omega) * factor)

    mu = bounce(top, False)
    if len(mu) < 2:
        return result(reason=f"no upright gait at omega_max = {top:.4g} rad/s")
    if inside(mu):
        return result(reason=f"the bounce pair is already real at omega_max = {top:.4g} rad/s")
    hi, lo = top, None
    # the pair turns by |arg mu| per half stride: at half a turn omega_s = omega_hi |arg mu| / pi
    guess = hi * abs(np.angle(mu[0])) / math.pi
    if bottom < guess < hi:
        mu_g = bounce(guess, True)
        if inside(mu_g):
            lo = guess
        elif len(mu_g) >= 2 and mu_g[0].imag != 0 and abs(np.angle(mu_g[0])) > abs(np.angle(mu[0])):
            hi = guess  # still above the tongue: scan down from here
    om = hi
    scan = 0.05 * wn
    while lo is None:
        om_next = max(om - scan, bottom)
        if om_next >= om:
            return result(reason=f"the bounce pair stays complex down to omega_min = "
                                 f"{bottom:.4g} rad/s")
        mu_n = bounce(om_next, True)
        if len(mu_n) < 2:
            return result(reason=f"the upright gait stops existing between {om_next:.4g} "
                                 f"and {om:.4g} rad/s")
        if inside(mu_n):
            lo = om_next
            hi = om
            break
        om = om_next
    # the last complex point above lo
    hi = min((o for o, (m, _) in evals.items() if o > lo and len(m) >= 2 and not inside(m)),
             default=hi)

    def f(om):
        mu_f = bounce(om, True)
        if len(mu_f) < 2:
            raise RuntimeError(f"upright gait lost at {om} rad/s inside the bracket")
        return _pair_split(mu_f)

    f_lo, f_hi = _pair_split(evals[lo][0]), _pair_split(evals[hi][0])
    try:
        root = brentq(f, lo, hi, xtol=xtol, rtol=4 * np.finfo(float).eps) if f_lo * f_hi < 0 \
            else lo
    except RuntimeError as exc:
        return result(reason=f"{exc} [{lo:.4g}, {hi:.4g}] rad/s")
    # the tightest bracket around the root among the points solved
    below = max((o for o, (m, _) in evals.items() if o <= root and inside(m)), default=lo)
    above = min((o for o, (m, _) in evals.items() if o >= root and len(m) >= 2
                 and not inside(m)), default=hi)
    mu_r = evals[min(evals, key=lambda o: abs(o - root))][0]
    return result(root, (below, above), mult=float(np.mean(mu_r[:2]).real))
