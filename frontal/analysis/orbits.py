"""Symmetric periodic orbits and their Poincare multipliers.

Section (book/conventions.md): the clock time at which the swing leg is at mid-swing
(phase s/2), in single support. The map is P = mirror o flow over T/2; the
mirror is applied by the model's reset at the stance switch, so a fixed point
of P is the symmetric period-one cycle.
"""
from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field

import numpy as np

from ..dynamics import status as st
from ..dynamics import validation
from ..dynamics.engine import integrate
from ..dynamics.layout import P_T, pack
from ..dynamics.models import get_model
from ..dynamics.models.base import register_shooting
from ..dynamics.params import ModelParams, check_omega
from .margins import RECORD_STEPS

DEFAULT_RTOL = 1e-10
DEFAULT_ATOL = 1e-12
MAX_STEPS = 200_000


def map_inputs(params, model, omega, control=None):
    """Validated model, stride frequency and packed parameters for a Poincare map."""
    model = get_model(model)
    omega = check_omega(omega)
    if model.check is not None:
        model.check(params)
    gains = model.default_gains(params, control)
    return model, omega, pack(params, omega, gains, variant=model.variant)


def section_psi0(params) -> float:
    """Stance-clock offset at the Poincare section: the swing leg is at phase s/2."""
    return params.swing_fraction / 2 + 0.5


def half_stride_status(status, n_touchdown, n_switch, phase) -> int:
    """A flow's status as a step of the map: one touchdown, one switch, ending in single
    support with the released foot above its clearance h_c (phase 0; phase 2 is single
    support before the released foot has cleared h_c)."""
    if status == 0:
        if n_touchdown == 0:
            return st.NO_TOUCHDOWN
        if phase == 2 and n_switch > 0:
            return st.NOT_CLEARED
        if phase != 0 or n_switch == 0:
            return st.NO_LIFTOFF
    return int(status)


def section_status(model, x, psi0, p) -> int:
    """Why ``x`` is not a valid single-support section state (0 when it is).

    In single support every model's guards are [touchdown, flight, fall]
    (see :mod:`frontal.dynamics.models.base`); one already below zero means the model
    has fallen, the stance leg pulls, or the swing foot is under the ground
    (checked in that order).
    """
    g = np.zeros(4)
    model.guards(0, 0.0, np.asarray(x, dtype=float), psi0, p, g)
    for k, code in ((2, st.FALL), (1, st.FLIGHT), (0, st.SWING_FOOT_BELOW_GROUND)):
        if g[k] < 0.0:
            return code
    return st.OK


@dataclass
class MapContext:
    """Everything a Poincare-map evaluation needs (model, packed parameters, tolerances).

    ``nmaps`` counts half-stride runs (plain or variational), ``nfev`` the
    integrator stages they took (a variational stage also forms df/dy).
    """

    model: object
    params: ModelParams
    omega: float
    p: np.ndarray
    rtol: float = DEFAULT_RTOL
    atol: float = DEFAULT_ATOL
    nmaps: int = 0
    nfev: int = 0

    @classmethod
    def build(cls, params, model, omega, control=None, rtol=DEFAULT_RTOL, atol=DEFAULT_ATOL):
        model, omega, p = map_inputs(params, model, omega, control)
        return cls(model=model, params=params, omega=omega, p=p, rtol=rtol, atol=atol)

    def at(self, omega: float) -> "MapContext":
        """The same map at another stride frequency (a fresh context: only the period, the one
        packed parameter that depends on omega, changes)."""
        omega = check_omega(omega)
        p = self.p.copy()
        p[P_T] = 2.0 * math.pi / omega
        return MapContext(model=self.model, params=self.params, omega=omega, p=p,
                          rtol=self.rtol, atol=self.atol)

    @property
    def period(self) -> float:
        return float(self.p[P_T])

    @property
    def psi0(self) -> float:
        return section_psi0(self.params)

    def flow(self, x, t1=None, record=False, max_touchdowns=1, max_steps=MAX_STEPS):
        m = self.model
        t1 = 0.5 * self.period if t1 is None else t1
        args = (np.asarray(x, dtype=float), 0, self.psi0, self.p, 0.0, t1, self.rtol,
                self.atol, max_touchdowns, record, max_steps)
        if m.integrate is not None:
            out = m.integrate(*args)
        else:
            out = integrate(m.rhs, m.guards, m.reset, *args)
        self.nfev += int(out[7])
        return out

    def describe(self, x):
        """Phase durations and step width of the half stride from ``x`` (see :func:`describe`)."""
        return describe(self, x)

    def section_status(self, x) -> int:
        return section_status(self.model, x, self.psi0, self.p)

    def with_jacobian(self, x, record=False):
        """``(P(x), status, DP(x) or None, flow or None)`` from one run with the variational
        equations (the model must have them): what :meth:`__call__` returns, and the
        Jacobian (and the recorded run) with it."""
        s0 = self.section_status(x)
        if s0:
            self.nmaps += 1
            return np.asarray(x, dtype=float).copy(), s0, None, None
        return _variational(self, x, record)

    def __call__(self, x):
        """P(x) and a status code (0 when the half stride is a walking step)."""
        self.nmaps += 1
        s0 = self.section_status(x)
        if s0:
            return np.asarray(x, dtype=float).copy(), s0
        y, t, phase, psi, status, n_td, n_sw = self.flow(x)[:7]
        return y, half_stride_status(status, n_td, n_sw, phase)


@dataclass
class OrbitResult:
    """A symmetric period-one cycle (or why there is none).

    Attributes
    ----------
    model : str
    omega : float
        Stride frequency omega_s (rad/s).
    state : ndarray
        Section state (single support at mid-swing), named by ``state_names``.
    residual : float
        max abs(P(x) - x) at ``state``.
    multipliers : ndarray
        Eigenvalues of DP (complex), largest modulus first.
    max_multiplier : float
        Largest multiplier modulus.
    stable : bool
        Walking cycle with ``max_multiplier < 1``.
    status : int, reason : str
        0 / "ok" when a walking cycle exists, otherwise why not.
    durations : dict
        Single-support and double-support time per step (s).
    step_width : float
        Distance between the feet (m).
    margins : Margins
        Event margins along the cycle (:mod:`frontal.analysis.margins`), name -> Margin;
        empty when there is no walking cycle or they were not asked for.
    near_event : int
        When the solve failed: the status most of its rejected trial points
        and probes had (e.g. flight), 0 when none was an event. Tells
        "an event is near" from "no orbit found".
    jacobian_error, multiplier_error : float
        When DP came from finite differences: the estimated error of its
        entries (largest) and of its eigenvalues (first-order bound), see
        :func:`jacobian_fd_from_noise`; ``nan`` for the variational DP (exact to
        the integrator's tolerance).
    continued_from : float
        When the orbit was found (or lost) by continuation from another stride
        frequency because the default start did not converge (see
        :func:`periodic_orbit`): that frequency (rad/s); ``nan`` otherwise.
    history : list of float
        Residuals of the accepted Newton iterates.
    """

    model: str
    omega: float
    params: ModelParams
    state: np.ndarray
    state_names: tuple
    residual: float
    multipliers: np.ndarray
    status: int
    iterations: int = 0
    nmaps: int = 0
    method: str = "newton"
    jacobian: np.ndarray | None = None
    durations: dict = field(default_factory=dict)
    step_width: float = float("nan")
    control: dict | None = None
    margins: dict = field(default_factory=dict)
    near_event: int = 0
    history: list = field(default_factory=list)
    continued_from: float = math.nan
    jacobian_error: float = math.nan
    multiplier_error: float = math.nan

    @property
    def reason(self) -> str:
        """What the result is: ``"ok"``; for ``NO_CONVERGENCE``, that no cycle was found
        from the start(s) tried (and which event the solver's trial points met); for an
        event status, that the followed cycle itself has that event at ``omega``."""
        if self.status == st.NO_CONVERGENCE:
            where = "from this start"
            if math.isfinite(self.continued_from):
                where = f"from this start or by continuation from {self.continued_from:.4g} rad/s"
            text = f"no periodic orbit found {where} (shooting did not converge)"
            if self.near_event:
                text += f"; its trial points met: {st.reason(self.near_event)}"
            return text
        if self.status != st.OK and math.isfinite(self.continued_from):
            return (f"the cycle followed from {self.continued_from:.4g} rad/s ends above this "
                    f"frequency: {st.reason(self.status)}")
        return st.reason(self.status)

    @property
    def exists(self) -> bool:
        return self.status == st.OK

    @property
    def max_multiplier(self) -> float:
        mu = self.multipliers
        memo = self.__dict__.get("_max_mu")
        if memo is not None and memo[0] is mu:  # searches ask for it many times
            return memo[1]
        v = float("nan") if mu is None or len(mu) == 0 else float(np.max(np.abs(mu)))
        self.__dict__["_max_mu"] = (mu, v)
        return v

    @property
    def stable(self) -> bool:
        return self.exists and self.max_multiplier < 1.0

    @property
    def scuff_depth(self) -> float:
        """Deepest dip (m) of the released foot below the ground before it cleared h_c
        (:func:`frontal.analysis.margins.scuff_depth`); nan without margins."""
        return float(getattr(self.margins, "scuff_depth", math.nan))

    @property
    def frequency_hz(self) -> float:
        return self.omega / (2 * math.pi)

    @property
    def crossing(self) -> str:
        """Kind of the dominant multiplier: ``flip`` (real < 0), ``fold`` (real > 0), ``complex``."""
        return multiplier_kind(self.multipliers)

    def to_dict(self) -> dict:
        d = {"model": self.model, "omega": self.omega, "status": self.status,
             "reason": self.reason, "residual": self.residual,
             "max_multiplier": self.max_multiplier, "stable": self.stable,
             "dominant": self.crossing, "step_width": self.step_width,
             "iterations": self.iterations, "nmaps": self.nmaps}
        d.update({f"x_{n}": float(v) for n, v in zip(self.state_names, self.state)})
        d.update({f"t_{k}": v for k, v in self.durations.items()})
        d.update({f"margin_{k}": m.value for k, m in self.margins.items()})
        d["scuff_depth"] = self.scuff_depth
        return d

    def __repr__(self):
        mu = ", ".join(f"{abs(m):.4f}" for m in (self.multipliers if self.multipliers is not None else [])[:3])
        return (f"OrbitResult({self.model}, omega={self.omega:.4f} rad/s, {self.reason}, "
                f"max|mu|={self.max_multiplier:.4f}, stable={self.stable}, |mu|=[{mu}])")


def multiplier_kind(mu) -> str:
    if mu is None or len(mu) == 0:
        return "none"
    m = mu[int(np.argmax(np.abs(mu)))]
    if abs(m.imag) > 1e-9 * max(1.0, abs(m)):
        return "complex"
    return "flip" if m.real < 0 else "fold"


FD_STEP = 5e-4
"""Relative finite-difference step of :func:`jacobian_fd` (Newton's chord matrices), and
the first of the two steps from which :func:`jacobian_fd_from_noise` estimates the
truncation error before it chooses the step for the multipliers (at this step the
truncation error of DP reaches 1.7e-2 on the extended benchmark at 17 rad/s, while steps
of 1e-6 are dominated by the adaptive integrator's noise, about rtol / step). Near an
event boundary a probe this long can cross the event (then it measures the event, not
the derivative): :func:`jacobian_fd` shortens such probes."""

FD_MIN_STEP = 1e-7
"""Shortest relative probe :func:`jacobian_fd` tries before it gives up."""

NOISE_FACTOR = 1.0
"""The map's noise at the integrator tolerance, in units of rtol x |x| + atol
(measured: about 0.4-2 x rtol at the benchmark cycles). Newton stops once the
residual is below it, or when no step decreases a residual already within
:data:`STAGNATION` x noise (a smaller residual is not resolvable by the
integrator; demanding it made the line search fail near events)."""

STAGNATION = 100.0

MAX_RESIDUAL = 1e-5
"""Largest residual, relative to max(1, |x|), that counts as a fixed point on
stagnation, whatever the tolerances: a noise floor above it means the
integrator cannot resolve the cycle (a millimetre-scale sway)."""

STALL_ITERATIONS = 6
"""Newton gives up when this many iterations in a row have not halved the residual
(above the noise floor): no solution is near, or DP - I is nearly singular there."""

STALL_MAPS = 30
"""... or when this many trial points (line-search steps included) have not halved it."""

MAX_EVENT_TRIALS = 12
"""Newton gives up after this many trial points that were not walking steps."""


def map_noise(P, x) -> float:
    """Residual level below which |P(x) - x| is integrator noise (see :data:`NOISE_FACTOR`)."""
    rtol = float(getattr(P, "rtol", DEFAULT_RTOL))
    atol = float(getattr(P, "atol", DEFAULT_ATOL))
    return NOISE_FACTOR * (rtol * max(1.0, float(np.max(np.abs(x)))) + atol)


def jacobian_variational(ctx: "MapContext", x, record=False):
    """DP at ``x`` from the variational equations with saltation matrices.

    Returns ``None`` when the model offers no variational integrator or the
    half stride from ``x`` is not a walking step. With ``record=True`` returns
    ``(DP or None, flow)``: ``flow`` is the run as :meth:`MapContext.flow`
    with ``record=True`` returns it, states only. The sensitivities do not
    take part in the step-size control, so the states and events are those of
    the plain flow, and the event margins can be read from this record
    (:func:`frontal.analysis.margins.compute`) without another run.
    """
    if ctx.model.integrate_variational is None:
        return (None, None) if record else None
    _fx, _s, J, flow = _variational(ctx, x, record)
    return (J, flow) if record else J


def _variational(ctx: "MapContext", x, record):
    """One half stride with the variational equations: ``(P(x), status, DP or None, flow)``,
    ``P(x)`` and the status bit-identical to the plain map's (``flow`` is ``None``
    unless ``record``)."""
    m = ctx.model
    n = len(x)
    ya = np.concatenate([np.asarray(x, float), np.eye(n).ravel()])
    args = (ya, 0, ctx.psi0, ctx.p, 0.0, 0.5 * ctx.period, ctx.rtol, ctx.atol, 1)
    out = m.integrate_variational(*args, record, RECORD_STEPS if record else MAX_STEPS)
    if record and out[4] == st.MAX_STEPS:
        out = m.integrate_variational(*args, True, MAX_STEPS)
    ctx.nmaps += 1
    ctx.nfev += int(out[7])
    ok = not (out[4] != 0 or out[5] != 1 or out[6] != 1 or out[2] != 0)
    J = out[0][n:].reshape(n, n).copy() if ok else None
    status = half_stride_status(int(out[4]), int(out[5]), int(out[6]), int(out[2]))
    flow = None
    if record:
        n_rec = int(out[12])
        flow = (out[0][:n].copy(), *out[1:9], np.ascontiguousarray(out[9][:n_rec, :n]),
                *out[10:])
    return out[0][:n].copy(), status, J, flow


def _fd_steps(x, step=None):
    return (FD_STEP if step is None else np.asarray(step, float)) * np.maximum(1.0, np.abs(x))


class ProbeFailure(float):
    """Marker for a Jacobian that could not be formed: carries the probes' status."""


def jacobian_fd(P, x, central=True, fx=None, report=False, step=None):
    """Finite-difference Jacobian of the map ``P`` at ``x``.

    A probe whose half stride is not a walking step (it crossed an event:
    the event is near) is shortened by factors of 10 down to
    :data:`FD_MIN_STEP`, and a central difference falls back to a one-sided
    one on the side that stays inside the event margin. Returns ``J``, or
    ``None`` when some column cannot be formed; with ``report=True``
    returns ``(J or None, status)``, ``status`` being the failing probes'
    status (0 when ``J`` was formed). ``step``: the relative step (a number,
    or one per column), default :data:`FD_STEP`.
    """
    x = np.asarray(x, dtype=float)
    n = x.size
    J = np.empty((n, n))
    hs = _fd_steps(x, step) * np.ones(n)
    bad = 0
    if fx is None:
        fx, s = P(x)
        if s:
            return (None, s) if report else None
    for i in range(n):
        h = hs[i]
        col = None
        while h >= FD_MIN_STEP * max(1.0, abs(x[i])) * 0.999:
            e = np.zeros(n)
            e[i] = h
            fp, s1 = P(x + e)
            if central:
                fm, s2 = P(x - e)
                if s1 == 0 and s2 == 0:
                    col = (fp - fm) / (2 * h)
                    break
                if s1 == 0 and h <= hs[i] * 1e-2:
                    col = (fp - fx) / h  # one-sided, on the side inside the margin
                    break
                if s2 == 0 and h <= hs[i] * 1e-2:
                    col = (fx - fm) / h
                    break
                bad = s1 or s2
            else:
                if s1 == 0:
                    col = (fp - fx) / h
                    break
                fm, s2 = P(x - e)
                if s2 == 0:
                    col = (fx - fm) / h
                    break
                bad = s1
            h *= 0.1
        if col is None:
            return (None, int(bad) or st.NO_CONVERGENCE) if report else None
        J[:, i] = col
    return (J, 0) if report else J


FD_STEP_RANGE = (1e-6, 4e-3)
"""Relative steps :func:`jacobian_fd_from_noise` may choose (a step outside would measure the
integrator's noise, or reach across the nearest event)."""


def jacobian_fd_from_noise(P, x, fx=None):
    """Central-difference DP at ``x`` with each column's step chosen from the map's noise.

    A central difference at step h has a truncation error C h^2 and a noise error
    eps / h, eps the map's noise (:func:`map_noise`, as in the Newton stop). C is
    estimated per column from the differences at :data:`FD_STEP` and half of it
    (Richardson: their difference is 3/4 C h^2); the step minimising C h^2 + eps / h,
    h = (eps / 2C)^(1/3) (within :data:`FD_STEP_RANGE`), is taken and the error
    estimated there. Returns ``(J or None, status, err)``, ``err`` the estimated
    error of each column of ``J`` (its largest entry), ``nan`` when ``J`` is None.
    """
    x = np.asarray(x, dtype=float)
    n = x.size
    J1, s1 = jacobian_fd(P, x, central=True, fx=fx, report=True)
    if J1 is None:
        return None, s1, np.full(n, np.nan)
    J2, s2 = jacobian_fd(P, x, central=True, fx=fx, report=True, step=0.5 * FD_STEP)
    if J2 is None:
        return J1, 0, np.full(n, np.nan)
    scale = np.maximum(1.0, np.abs(x))
    h1 = FD_STEP * scale
    eps = map_noise(P, x)
    # truncation constant per column (in absolute steps), from the Richardson difference
    C = np.max(np.abs(J1 - J2), axis=0) * 4.0 / 3.0 / h1 ** 2
    lo, hi = FD_STEP_RANGE
    with np.errstate(divide="ignore"):
        h = np.where(C > 0, np.cbrt(eps / (2.0 * np.where(C > 0, C, 1.0))), hi * scale)
    rel = np.clip(h / scale, lo, hi)
    err2 = C * (0.5 * h1) ** 2 + eps / (0.5 * h1)
    if np.all(np.abs(np.log(rel / (0.5 * FD_STEP))) < math.log(1.5)):
        return J2, 0, err2  # the half step is as good as the chosen one: no third Jacobian
    J, s = jacobian_fd(P, x, central=True, fx=fx, report=True, step=rel)
    if J is None:
        return J2, 0, err2
    hh = rel * scale
    return J, 0, C * hh ** 2 + eps / hh


def multiplier_error(J, col_err):
    """First-order error bound on the dominant eigenvalue of ``J`` (largest modulus, the
    one that decides stability) for an error of up to ``col_err[j]`` in every entry of
    column ``j``: ||E||_F / |y^H x| with unit left and right eigenvectors y, x
    (``nan`` if unknown)."""
    col_err = np.asarray(col_err, float)
    if J is None or not np.all(np.isfinite(col_err)):
        return math.nan
    mu, V = np.linalg.eig(J)
    try:
        W = np.linalg.inv(V).conj().T  # left eigenvectors, y_k^H x_k = 1 for these
    except np.linalg.LinAlgError:
        return math.inf
    n = len(mu)
    E = math.sqrt(n * float(np.sum(col_err ** 2)))  # Frobenius norm of the error bound
    k = int(np.argmax(np.abs(mu)))
    cond = float(np.linalg.norm(W[:, k]) * np.linalg.norm(V[:, k]))
    return cond * E


class NewtonOutcome(tuple):
    """``(x, residual, status, iterations, J)`` plus a report of the solve.

    Attributes
    ----------
    history : list of float
        Residual max abs(P(x) - x) after each accepted iterate.
    trial_statuses : dict
        Status code -> count of rejected trial points and probes that were not
        walking steps (an event near the iterates), e.g. ``{1: 3}`` (flight).
    tol : float
        The stopping level actually used (the larger of ``tol`` and the map noise).
    exact : tuple or None
        ``(DP, flow)`` at the returned ``x`` when its map was evaluated with the
        variational equations (see ``exact`` of :func:`newton`).
    """

    def __new__(cls, x, res, status, it, J, history=(), trials=None, tol=math.nan,
                exact=None):
        obj = super().__new__(cls, (x, res, status, it, J))
        obj.history = list(history)
        obj.trial_statuses = dict(trials or {})
        obj.tol = tol
        obj.exact = exact
        return obj

    @property
    def near_event(self) -> int:
        """Most frequent event status among rejected trials (0 if none)."""
        ev = {k: v for k, v in self.trial_statuses.items() if k not in (0, st.NO_CONVERGENCE)}
        return max(ev, key=ev.get) if ev else 0


def _default_jac(P):
    """Variational Jacobian where the map offers one, else margin-aware finite differences."""
    if isinstance(P, MapContext) and P.model.integrate_variational is not None:
        def jac(x, fx):
            J = jacobian_variational(P, x)
            if J is None:
                return jacobian_fd(P, x, central=False, fx=fx, report=True)
            return J, 0
        return jac
    return lambda x, fx: jacobian_fd(P, x, central=False, fx=fx, report=True)


def newton(P, x0, tol=None, max_iter=40, J0=None, jac=None, exact=None, rate=None):
    """Damped Newton (chord) shooting for P(x) = x.

    Parameters
    ----------
    P : callable
        ``P(x) -> (P(x), status)``.
    x0 : array_like
    tol : float, optional
        Residual to reach; never below the map's noise (:func:`map_noise`),
        which is also the default.
    max_iter : int
    J0 : ndarray, optional
        A Jacobian of P to start with (reused as the chord matrix while
        convergence is fast, e.g. from the neighbouring frequency).
    jac : callable, optional
        ``jac(x, P(x)) -> (J or None, status)``; default: the variational
        Jacobian (with saltation matrices) for engine maps, finite
        differences with margin-aware probes otherwise.
    exact : callable, optional
        ``exact(x) -> (P(x), status, DP(x) or None, extra)``, the map evaluated
        with its Jacobian (:meth:`MapContext.with_jacobian`). A full step whose
        residual is predicted to reach ``tol`` is evaluated with it instead of
        ``P``: if it converges, the Jacobian the caller wants at the orbit
        comes with the last map (``NewtonOutcome.exact``); if not, it is the
        next chord matrix. The prediction is the residual times the last
        contraction rate of this solve, or ``rate`` before the first.
    rate : float, optional
        Expected ratio of the residuals after and before the first step (e.g.
        from the previous solve of a continuation).

    Returns
    -------
    NewtonOutcome
        Unpacks to ``(x, residual, status, iterations, J)``; ``J`` is the last
        Jacobian of P used (Broyden-updated along the accepted steps). Stops on the residual, or on stagnation (a full
        Newton step shorter than the noise level); gives up when
        :data:`STALL_ITERATIONS` iterations (or :data:`STALL_MAPS` trial
        points) in a row have not halved the residual above the noise floor.
    """
    jac = jac or _default_jac(P)
    x = np.array(x0, dtype=float)
    trials: dict = {}
    fx, s = P(x)
    if s:
        # the start is not a walking step: no cycle found from it (its event is a trial's)
        trials[int(s)] = 1
        return NewtonOutcome(x, math.inf, st.NO_CONVERGENCE, 0, None, [], trials)
    noise = map_noise(P, x)
    tol = noise if tol is None else max(float(tol), noise)
    r = fx - x
    res = float(np.max(np.abs(r)))
    hist = [res]
    J = J0
    fresh = False
    it = 0
    stagnated = False
    ref_res, ref_it = res, 0  # the residual to halve, and since when
    n_trials = ref_trials = 0
    was_slow = False
    exact_at = None  # (DP, extra) at x, when x's map came with its Jacobian
    while res > tol and it < max_iter:
        it += 1
        if (it - ref_it > STALL_ITERATIONS or n_trials - ref_trials > STALL_MAPS) and \
                res > STAGNATION * noise:
            return NewtonOutcome(x, res, st.NO_CONVERGENCE, it, J, hist, trials, tol)
        if J is None:
            J, js = jac(x, fx)
            fresh = True
            if J is None:
                trials[int(js)] = trials.get(int(js), 0) + 1
                return NewtonOutcome(x, res, st.NO_CONVERGENCE, it, None, hist, trials, tol)
        A = J - np.eye(x.size)
        try:
            dx = -np.linalg.solve(A, r)
        except np.linalg.LinAlgError:
            if fresh:
                return NewtonOutcome(x, res, st.NO_CONVERGENCE, it, J, hist, trials, tol)
            J = None
            continue
        if not np.all(np.isfinite(dx)):
            return NewtonOutcome(x, res, st.NO_CONVERGENCE, it, J, hist, trials, tol)
        lam = 1.0
        accepted = False
        scale = max(1.0, float(np.max(np.abs(x))))
        floor = res <= min(STAGNATION * noise, MAX_RESIDUAL * scale)
        q = hist[-1] / hist[-2] if len(hist) >= 2 and hist[-2] > 0 else rate
        with_exact = exact is not None and q is not None and q * res <= tol
        for k in range(14):
            xt = x + lam * dx
            if with_exact and k == 0:
                ft, s, Jt, extra = exact(xt)
            else:
                ft, s, Jt = *P(xt), None
            n_trials += 1
            if s == 0:
                rt = ft - xt
                rest = float(np.max(np.abs(rt)))
                # sufficient decrease, or any point at the noise floor
                if rest < (1.0 - 1e-4 * lam) * res or rest <= tol:
                    accepted = True
                    break
                if floor and k >= 3:
                    break  # near the noise floor damping does not help: stagnation
            else:
                trials[int(s)] = trials.get(int(s), 0) + 1
                if sum(trials.values()) >= MAX_EVENT_TRIALS:
                    # the iterates keep hitting an event: the orbit (if any) is past it
                    return NewtonOutcome(x, res, st.NO_CONVERGENCE, it, J, hist, trials, tol)
            lam *= 0.5
        if not accepted:
            if fresh and floor:
                stagnated = True  # at the noise floor: no resolvable decrease left
                break
            if fresh:
                return NewtonOutcome(x, res, st.NO_CONVERGENCE, it, J, hist, trials, tol)
            J = None  # stale chord matrix: recompute and retry
            continue
        slow = rest > 0.2 * res
        if Jt is not None:
            # the map at xt came with its Jacobian: the orbit's, if xt converged,
            # else the next (fresh) chord matrix
            J, exact_at, slow = Jt, (Jt, extra), False
        else:
            exact_at = None
            # Broyden's rank-one update of the chord matrix along the step taken
            # (no map evaluations; turns the chord's linear rate superlinear)
            sx = xt - x
            ss = float(sx @ sx)
            if ss > 0.0:
                J = J + np.outer((ft - fx) - J @ sx, sx) / ss
        x, fx, r, res = xt, ft, rt, rest
        hist.append(res)
        if res <= 0.5 * ref_res:
            ref_res, ref_it, ref_trials = res, it, n_trials
        # a slow step discards the chord matrix for a fresh Jacobian; near the
        # noise floor one slow step may be noise, so only two in a row do
        if slow and not fresh and not (floor and not was_slow):
            J = None
        else:
            fresh = Jt is not None
        was_slow = slow
    status = st.OK if (res <= tol or stagnated) else st.NO_CONVERGENCE
    return NewtonOutcome(x, res, status, it, J, hist, trials, tol, exact_at)


def nelder_mead(P, x0, tol=1e-10, max_iter=20000):
    """The paper's route (MATLAB ``fminsearch``): minimise |P(x) - x|^2 by Nelder-Mead."""
    from scipy.optimize import minimize

    def cost(x):
        fx, s = P(x)
        if s:
            return 1e6
        return float(np.sum((fx - x) ** 2))

    scale = np.maximum(1e-3, 0.05 * np.abs(np.asarray(x0)))
    simplex = np.vstack([x0] + [x0 + np.eye(len(x0))[i] * scale[i] for i in range(len(x0))])
    r = minimize(cost, x0, method="Nelder-Mead",
                 options={"xatol": 1e-13, "fatol": tol ** 2, "maxiter": max_iter,
                          "maxfev": max_iter, "initial_simplex": simplex, "adaptive": True})
    x = r.x
    fx, s = P(x)
    res = float(np.max(np.abs(fx - x))) if s == 0 else math.inf
    return x, res, st.OK if s == 0 and res <= max(tol, 1e-8) else st.NO_CONVERGENCE, r.nit


def settle(P, x0, n=30):
    """Iterate the map ``n`` times from ``x0`` (a cheap guess when the cycle attracts)."""
    x = np.array(x0, dtype=float)
    for _ in range(n):
        fx, s = P(x)
        if s:
            return x, s
        x = fx
    return x, 0


def describe(ctx: MapContext, x):
    """Phase durations and step width along the half stride from section state ``x``."""
    out = ctx.flow(x, record=False)
    ev_t, ev_kind, n_ev = out[13], out[14], out[15]
    td = [ev_t[i] for i in range(n_ev) if ev_kind[i] == 1]
    lo = [ev_t[i] for i in range(n_ev) if ev_kind[i] == 2]
    half = 0.5 * ctx.period
    if not td or not lo:
        return {}, float("nan")
    t_ds = lo[0] - td[0]
    # foot position at touchdown: rerun up to the touchdown instant
    y_td = ctx.flow(x, t1=td[0] * (1 - 1e-12))[0]
    _, _, fx, _ = ctx.model.kinematics(y_td, 0, ctx.p)
    return {"single_support": half - t_ds, "double_support": t_ds,
            "touchdown": td[0], "liftoff": lo[0]}, float(fx)


def periodic_orbit(params: ModelParams, model="fixed_hip", omega: float = 20.0, guess=None,
                   method="newton", control=None, rtol=DEFAULT_RTOL, atol=DEFAULT_ATOL,
                   tol=None, multipliers=True, jacobian="auto", describe_orbit=True,
                   margins=True, continuation=True, _jacobian=None) -> OrbitResult:
    """The symmetric period-one walking cycle at stride frequency ``omega``.

    Parameters
    ----------
    params : ModelParams
    model : str
        ``"fixed_hip"``, ``"fixed_ankle"`` or ``"extended"``.
    omega : float
        Stride frequency omega_s (rad/s), T = 2 pi / omega_s.
    guess : array_like, optional
        Section state to start from; by default the map is iterated from the
        model's rough initial state, and where that finds no cycle the cycle is
        followed to ``omega`` from the frequency where
        :func:`frontal.min_stride_frequency` starts its branch (``continuation``).
    method : {"newton", "nelder-mead"}
        Newton shooting (default) or the paper's Nelder-Mead route.
    control : dict, optional
        Active stance control, e.g. ``{"kp": 150}`` (K_D from damping ratio 0.1
        unless ``"kd"`` is given).
    rtol, atol : float
        Integrator tolerances.
    tol : float, optional
        Residual max abs(P(x) - x) to reach; by default (and at least) the map's
        noise level at the integrator tolerance (:func:`map_noise`).
    jacobian : {"auto", "variational", "fd"}
        How DP is computed, for Newton and for the multipliers: variational
        equations with saltation matrices, or finite differences of the map
        (probes shortened near events). ``"auto"`` takes the variational
        route where the model has one.
    margins : bool
        Compute the event margins along the cycle (one recorded flow).
    describe_orbit : bool
        Fill ``durations`` and ``step_width`` (two more flows; searches skip it).
    continuation : bool
        Without a ``guess``, when the default start finds no cycle, follow the
        search's branch to ``omega`` (:func:`frontal.analysis.search.follow_to`;
        ``continued_from`` on the result says from where). Where that branch
        ends above ``omega`` because an event margin vanishes, the result's
        status is that event (the cycle itself has it); where no cycle is
        found, the status is "no periodic orbit found", with the event the
        solver's trial points met in ``near_event``.

    Returns
    -------
    OrbitResult
    """
    validation.check_orbit(params, model, omega, guess=guess, method=method, control=control,
                           rtol=rtol, atol=atol, tol=tol, multipliers=multipliers,
                           jacobian=jacobian, describe_orbit=describe_orbit)
    continuation = validation.flag("continuation", continuation)
    ctx = MapContext.build(params, model, omega, control, rtol, atol)
    opts = dict(method=method, control=control, tol=tol, multipliers=multipliers,
                jacobian=jacobian, describe_orbit=describe_orbit, margins=margins)
    r = shoot(ctx, params, guess=guess, _jacobian=_jacobian, **opts)
    if r.exists or guess is not None or not continuation:
        return r
    return _continued(params, ctx, r, opts)


def _continued(params, ctx, failed, opts):
    """The cold start's fallback: the search's branch followed to ``ctx.omega``."""
    from .margins import BY_NAME
    from .search import follow_to

    found, end, start = follow_to(params, ctx.model, ctx.omega, control=opts["control"],
                                  rtol=ctx.rtol, atol=ctx.atol)
    if found is not None:
        r = shoot(ctx, params, guess=found.state, _jacobian=found.jacobian, **opts)
        if r.exists:
            r.continued_from = start
            r.nmaps = ctx.nmaps
            return r
    failed.continued_from = start
    if found is None and end is not None and end.kind in ("grazing", "fall") and end.event:
        # the followed cycle itself has this event below the branch's end
        failed.status = BY_NAME[end.event].status
        failed.near_event = 0
    return failed


def shoot(P, params: ModelParams, guess=None, method="newton", control=None, tol=None,
          multipliers=True, jacobian="auto", describe_orbit=True, label=None,
          margins=True, _jacobian=None, _rate=None) -> OrbitResult:
    """Fixed point of the Poincare map ``P`` and its multipliers.

    ``P`` is a :class:`MapContext` or any object with the same interface
    (``P(x) -> (P(x), status)``, ``.model``, ``.omega``, ``.p``, ``.nmaps``,
    ``.describe(x)``), such as :class:`frontal.analysis.reference.ReferenceMap`; a map
    without ``integrate_variational`` support falls back to finite differences.
    ``_jacobian`` and ``_rate`` are Newton's first chord matrix and expected first
    contraction (``J0`` and ``rate`` of :func:`newton`), from a continuation.
    """
    if method not in ("newton", "nelder-mead"):
        raise ValueError(f"method must be 'newton' or 'nelder-mead', got {method!r}")
    if jacobian not in ("auto", "variational", "fd"):
        raise ValueError(f"jacobian must be 'auto', 'variational' or 'fd', got {jacobian!r}")
    m = P.model
    if guess is None:
        x0 = m.initial_state(params, P.omega, P.p)
        x0, s0 = settle(P, x0, 20)
    else:
        x0 = np.asarray(guess, dtype=float)
        if x0.shape != (m.section_dim,):
            raise ValueError(f"guess must have shape ({m.section_dim},), got {x0.shape}")
    variational_ok = isinstance(P, MapContext) and m.integrate_variational is not None
    near, hist = 0, []
    exact_at = None
    if method == "newton":
        jac = exact = None
        if jacobian == "fd" or not variational_ok:
            jac = lambda x, fx: jacobian_fd(P, x, central=False, fx=fx, report=True)  # noqa: E731
        elif multipliers:
            # the map expected to converge runs with the variational equations (and the
            # record for the margins): the multipliers then cost no extra half stride
            exact = lambda x: P.with_jacobian(x, record=margins)  # noqa: E731
        out = newton(P, x0, tol=tol, J0=_jacobian, jac=jac, exact=exact, rate=_rate)
        x, res, status, it, J = out
        near, hist, exact_at = out.near_event, out.history, out.exact
    else:
        x, res, status, it = nelder_mead(P, x0, tol=1e-10 if tol is None else tol)
        if status != st.OK:
            near = P(x)[1]
    result = OrbitResult(model=m.name, omega=P.omega, params=params, state=x,
                         state_names=m.state_names, residual=res, multipliers=np.array([]),
                         status=status, iterations=it, method=label or method, control=control,
                         near_event=near, history=hist)
    flow = None  # the recorded variational run, reused for the margins
    if status == st.OK and multipliers:
        J = None
        if jacobian in ("auto", "variational"):
            if not variational_ok and jacobian == "variational":
                raise ValueError(f"model {m.name!r} has no variational integrator here; use 'fd'")
            if variational_ok and exact_at is not None:
                J, flow = exact_at
            elif variational_ok:
                J, flow = jacobian_variational(P, x, record=margins)
        if J is None and jacobian != "variational":
            J, js, col_err = jacobian_fd_from_noise(P, x)
            if J is None:
                result.near_event = js
            else:
                result.jacobian_error = float(np.max(col_err))
                result.multiplier_error = multiplier_error(J, col_err)
        if J is None:
            result.status = st.NO_CONVERGENCE
        else:
            mu = np.linalg.eigvals(J)
            result.multipliers = mu[np.argsort(-np.abs(mu))]
            result.jacobian = J
    if result.status == st.OK and describe_orbit:
        result.durations, result.step_width = P.describe(x)
    if result.status == st.OK and margins and isinstance(P, MapContext):
        from .margins import compute

        result.margins = compute(P, x, flow=flow)
    result.nmaps = P.nmaps
    return result


# The model layer seeds expensive initial states (extended model) with these;
# it may not import this module, so the tools are handed down.
register_shooting(MapContext=MapContext, newton=newton, settle=settle,
                  periodic_orbit=functools.partial(periodic_orbit, continuation=False))
