"""Symmetric periodic orbits and their Poincare multipliers.

Section (book/conventions.md): the clock time at which the swing leg is at mid-swing
(phase s/2), in single support. The map is P = mirror o flow over T/2; the
mirror is applied by the model's reset at the stance switch, so a fixed point
of P is the symmetric period-one cycle.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from . import status as st
from . import validation
from .engine import integrate
from .layout import P_T, pack
from .models import get_model
from .params import ModelParams, check_omega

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
    """A flow's status as a step of the map: one touchdown, one switch, ending in single support."""
    if status == 0:
        if n_touchdown == 0:
            return st.NO_TOUCHDOWN
        if phase != 0 or n_switch == 0:
            return st.NO_LIFTOFF
    return int(status)


def section_status(model, x, psi0, p) -> int:
    """Why ``x`` is not a valid single-support section state (0 when it is).

    In single support every model's guards are [touchdown, flight, fall]
    (see :mod:`frontal.models.base`); one already below zero means the model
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
    """Everything a Poincare-map evaluation needs (model, packed parameters, tolerances)."""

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

    @property
    def period(self) -> float:
        return float(self.p[P_T])

    @property
    def psi0(self) -> float:
        return section_psi0(self.params)

    def flow(self, x, t1=None, record=False, max_touchdowns=1):
        m = self.model
        t1 = 0.5 * self.period if t1 is None else t1
        args = (np.asarray(x, dtype=float), 0, self.psi0, self.p, 0.0, t1, self.rtol,
                self.atol, max_touchdowns, record, MAX_STEPS)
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
        max |P(x) - x| at ``state``.
    multipliers : ndarray
        Eigenvalues of DP (complex), largest modulus first.
    max_multiplier : float
        Largest |multiplier|.
    stable : bool
        Walking cycle with ``max_multiplier < 1``.
    status : int, reason : str
        0 / "ok" when a walking cycle exists, otherwise why not.
    durations : dict
        Single-support and double-support time per step (s).
    step_width : float
        Distance between the feet (m).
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

    @property
    def reason(self) -> str:
        return st.reason(self.status)

    @property
    def exists(self) -> bool:
        return self.status == st.OK

    @property
    def max_multiplier(self) -> float:
        if self.multipliers is None or len(self.multipliers) == 0:
            return float("nan")
        return float(np.max(np.abs(self.multipliers)))

    @property
    def stable(self) -> bool:
        return self.exists and self.max_multiplier < 1.0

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
        return d

    def simulate(self, strides=3, **kw):
        """Simulate ``strides`` strides from the section state (see :func:`frontal.simulate`)."""
        from .simulate import simulate

        return simulate(self.params, self.model, self.omega, state=self.state,
                        strides=strides, control=self.control, **kw)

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
"""Relative finite-difference step. Central differences at this step have a
truncation error below 1e-6 in the multipliers here, while steps of 1e-6 are
dominated by the adaptive integrator's noise (about rtol / step); see
tests/test_core.py::test_multipliers_converge_as_tolerance_tightens."""


def jacobian_variational(ctx: "MapContext", x):
    """DP at ``x`` from the variational equations with saltation matrices.

    Returns ``None`` when the model offers no variational integrator or the
    half stride from ``x`` is not a walking step.
    """
    m = ctx.model
    if m.integrate_variational is None:
        return None
    n = len(x)
    ya = np.concatenate([np.asarray(x, float), np.eye(n).ravel()])
    out = m.integrate_variational(ya, 0, ctx.psi0, ctx.p, 0.0, 0.5 * ctx.period, ctx.rtol,
                                  ctx.atol, 1, False, MAX_STEPS)
    ctx.nmaps += 1
    ctx.nfev += int(out[7]) * (2 * n + 1)
    if out[4] != 0 or out[5] != 1 or out[6] != 1 or out[2] != 0:
        return None
    return out[0][n:].reshape(n, n).copy()


def _fd_steps(x):
    return FD_STEP * np.maximum(1.0, np.abs(x))


def jacobian_fd(P, x, central=True, fx=None):
    """Finite-difference Jacobian of the map ``P`` at ``x``; ``None`` if a probe fails."""
    n = x.size
    J = np.empty((n, n))
    hs = _fd_steps(x)
    if not central and fx is None:
        fx, s = P(x)
        if s:
            return None
    for i in range(n):
        e = np.zeros(n)
        e[i] = hs[i]
        fp, s1 = P(x + e)
        if s1:
            return None
        if central:
            fm, s2 = P(x - e)
            if s2:
                return None
            J[:, i] = (fp - fm) / (2 * hs[i])
        else:
            J[:, i] = (fp - fx) / hs[i]
    return J


def newton(P, x0, tol=1e-10, max_iter=30, J0=None):
    """Damped Newton (chord) shooting for P(x) = x.

    Returns ``(x, residual, status, iterations, J)``; ``J`` is the last
    Jacobian of P used (reused as the chord matrix while convergence is fast).
    """
    x = np.array(x0, dtype=float)
    fx, s = P(x)
    if s:
        return x, math.inf, s, 0, None
    r = fx - x
    res = float(np.max(np.abs(r)))
    J = J0
    fresh = False
    it = 0
    while res > tol and it < max_iter:
        it += 1
        if J is None:
            J = jacobian_fd(P, x, central=False, fx=fx)
            fresh = True
            if J is None:
                return x, res, st.NO_CONVERGENCE, it, None
        A = J - np.eye(x.size)
        try:
            dx = -np.linalg.solve(A, r)
        except np.linalg.LinAlgError:
            return x, res, st.NO_CONVERGENCE, it, J
        lam = 1.0
        accepted = False
        for _ in range(12):
            xt = x + lam * dx
            ft, s = P(xt)
            if s == 0:
                rt = ft - xt
                rest = float(np.max(np.abs(rt)))
                if rest < res:
                    accepted = True
                    break
            lam *= 0.5
        if not accepted:
            if fresh:
                return x, res, st.NO_CONVERGENCE, it, J
            J = None  # stale chord matrix: recompute and retry
            continue
        slow = rest > 0.2 * res
        x, fx, r, res = xt, ft, rt, rest
        if slow and not fresh:
            J = None
        else:
            fresh = False
    status = st.OK if res <= tol else st.NO_CONVERGENCE
    return x, res, status, it, J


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
    return x, res, (st.OK if res <= max(tol, 1e-8) else st.NO_CONVERGENCE) if s == 0 else s, r.nit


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
                   tol=1e-10, multipliers=True, jacobian="auto", describe_orbit=True,
                   _jacobian=None) -> OrbitResult:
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
        model's rough initial state.
    method : {"newton", "nelder-mead"}
        Newton shooting (default) or the paper's Nelder-Mead route.
    control : dict, optional
        Active stance control, e.g. ``{"kp": 150}`` (K_D from damping ratio 0.1
        unless ``"kd"`` is given).
    rtol, atol : float
        Integrator tolerances.
    tol : float
        Residual max |P(x) - x| to reach.
    jacobian : {"auto", "variational", "fd"}
        How DP (and so the multipliers) is computed: variational equations
        with saltation matrices, or central finite differences of the map.
        ``"auto"`` takes the variational route where the model has one.
    describe_orbit : bool
        Fill ``durations`` and ``step_width`` (two more flows; searches skip it).

    Returns
    -------
    OrbitResult
    """
    validation.check_orbit(params, model, omega, guess=guess, method=method, control=control, rtol=rtol, atol=atol, tol=tol, multipliers=multipliers, jacobian=jacobian, describe_orbit=describe_orbit)  # noqa: E501
    ctx = MapContext.build(params, model, omega, control, rtol, atol)
    return shoot(ctx, params, guess=guess, method=method, control=control, tol=tol,
                 multipliers=multipliers, jacobian=jacobian, describe_orbit=describe_orbit,
                 _jacobian=_jacobian)


def shoot(P, params: ModelParams, guess=None, method="newton", control=None, tol=1e-10,
          multipliers=True, jacobian="auto", describe_orbit=True, label=None,
          _jacobian=None) -> OrbitResult:
    """Fixed point of the Poincare map ``P`` and its multipliers.

    ``P`` is a :class:`MapContext` or any object with the same interface
    (``P(x) -> (P(x), status)``, ``.model``, ``.omega``, ``.p``, ``.nmaps``,
    ``.describe(x)``), such as :class:`frontal.reference.ReferenceMap`; a map
    without ``integrate_variational`` support falls back to finite differences.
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
    if method == "newton":
        x, res, status, it, J = newton(P, x0, tol=tol, J0=_jacobian)
    else:
        x, res, status, it = nelder_mead(P, x0, tol=tol)
    result = OrbitResult(model=m.name, omega=P.omega, params=params, state=x,
                         state_names=m.state_names, residual=res, multipliers=np.array([]),
                         status=status, iterations=it, method=label or method, control=control)
    variational_ok = isinstance(P, MapContext) and m.integrate_variational is not None
    if status == st.OK and multipliers:
        J = None
        if jacobian in ("auto", "variational"):
            if not variational_ok and jacobian == "variational":
                raise ValueError(f"model {m.name!r} has no variational integrator here; use 'fd'")
            if variational_ok:
                J = jacobian_variational(P, x)
        if J is None and jacobian != "variational":
            J = jacobian_fd(P, x, central=True)
        if J is None:
            result.status = st.NO_CONVERGENCE
        else:
            mu = np.linalg.eigvals(J)
            result.multipliers = mu[np.argsort(-np.abs(mu))]
            result.jacobian = J
    if result.status == st.OK and describe_orbit:
        result.durations, result.step_width = P.describe(x)
    result.nmaps = P.nmaps
    return result
