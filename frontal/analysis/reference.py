"""An independent plain-SciPy route to the Poincare map, periodic orbits and omega_s,min.

The compiled engine (:mod:`frontal.dynamics.engine`) is fast but hand-written. This
module computes the same quantities with :func:`scipy.integrate.solve_ivp`
so that the two can be checked against each other (``tests/test_reference.py``)
and timed against each other (``benchmarks/bench_core.py``):

* the continuous phases are integrated by ``solve_ivp`` (``DOP853`` by
  default, ``RK45`` for the paper's ``ode45`` route) calling the model's own
  ``rhs``;
* each of the model's guards is a terminal ``solve_ivp`` event with
  ``direction = -1`` (a guard fires when it falls through zero, as in the
  engine), located by SciPy's own root finder on SciPy's dense output;
* at an event the model's ``reset`` is applied exactly as the engine applies
  it: ``kind == 1`` counts a touchdown (more than one before the section is
  :data:`frontal.dynamics.status.EARLY_TOUCHDOWN`), ``kind == 2`` is the stance switch
  (mirror) and advances the clock offset ``psi`` by 1/2, a non-zero
  ``status`` ends the half stride with that reason.

Only the model equations (``rhs``/``guards``/``reset``) are shared with the
engine; the integrator, step control, dense output and event location are
SciPy's. Guards already negative when a phase starts follow the engine:

* clearly violated (below ``-VIOLATED``, e.g. a swing foot below the ground at
  the section): the engine fires it after its short first step (1 ms) at the
  start time, so the reference fires it at once, without integrating;
* rounding just after a reset: the guard counts as armed at zero (its event
  function returns max(g, 0) at the start time), so it fires at once if it is
  still negative after the first step and not at all if it rises.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.integrate import solve_ivp

from ..dynamics import status as st
from ..dynamics.engine import MAX_GUARDS
from ..dynamics.layout import P_T
from ..dynamics.models import get_model
from .orbits import (DEFAULT_ATOL, DEFAULT_RTOL, OrbitResult, half_stride_status, map_inputs,
                     section_psi0, section_status, shoot)
from ..dynamics.params import ModelParams

DEFAULT_METHOD = "DOP853"
"""SciPy integrator of the reference route (8th order, suits tight tolerances)."""

VIOLATED = 1e-9
"""A guard below -VIOLATED at the start of a phase fires at once (see module docstring)."""

MAX_EVENTS = 64
"""Events allowed per half stride before the run is declared stuck (as the engine's log)."""


@dataclass
class HalfStride:
    """The outcome of one reference flow over a half stride.

    Attributes
    ----------
    y : ndarray
        State at the end (after the mirror, if a stance switch happened).
    t : float
        End time (s).
    phase : int
        Continuous phase at the end (0 single support, 1 double support).
    psi : float
        Clock offset at the end.
    status : int
        0 or the reason the run ended early (:mod:`frontal.dynamics.status`).
    n_touchdown, n_switch : int
        Touchdowns (``kind == 1``) and stance switches (``kind == 2``).
    nfev : int
        Right-hand-side evaluations.
    events : list of (t, kind, y_before)
        Every event with the state just before its reset.
    """

    y: np.ndarray
    t: float
    phase: int
    psi: float
    status: int
    n_touchdown: int
    n_switch: int
    nfev: int
    events: list = field(default_factory=list)


class _Phase:
    """``solve_ivp`` callbacks for one continuous phase with the clock offset ``psi``."""

    def __init__(self, model, p, phase, psi, n, t_start):
        self.rhs_fn = model.rhs
        self.guards_fn = model.guards
        self.p = p
        self.phase = int(phase)
        self.psi = float(psi)
        self.n = n
        self.t_start = float(t_start)
        self.nfev = 0
        self._g = np.zeros(MAX_GUARDS)
        self._key = None
        self.events = [self._event(k) for k in range(MAX_GUARDS)]

    def fun(self, t, y):
        dy = np.empty(self.n)
        self.rhs_fn(self.phase, float(t), np.ascontiguousarray(y, dtype=np.float64),
                    self.psi, self.p, dy)
        self.nfev += 1
        return dy

    def _guards(self, t, y):
        # solve_ivp calls every event function with the same (t, y) in turn:
        # evaluate the model's guards once per point
        y = np.ascontiguousarray(y, dtype=np.float64)
        key = (float(t), y.tobytes())
        if key != self._key:
            self.guards_fn(self.phase, float(t), y, self.psi, self.p, self._g)
            self._key = key
        return self._g

    def _event(self, k):
        def g(t, y):
            v = float(self._guards(t, y)[k])
            if t == self.t_start and v < 0.0:
                return 0.0  # armed at its boundary, as in the engine
            return v

        g.terminal = True
        g.direction = -1.0
        return g


def reference_flow(model, p, x, t1, psi0, method=DEFAULT_METHOD, rtol=DEFAULT_RTOL,
                   atol=DEFAULT_ATOL, max_touchdowns=1, t0=0.0, phase0=0) -> HalfStride:
    """Integrate the hybrid system from ``t0`` to ``t1`` with ``solve_ivp``.

    Parameters
    ----------
    model : Model or str
    p : ndarray
        Packed parameters (:func:`frontal.dynamics.layout.pack`).
    x : array_like
        Initial state.
    t1 : float
        End time (s).
    psi0 : float
        Clock offset at ``t0``.
    method : str
        ``solve_ivp`` method, ``"DOP853"`` (default) or ``"RK45"``.
    rtol, atol : float
        Integrator tolerances.
    max_touchdowns : int
        More touchdowns than this end the run with ``EARLY_TOUCHDOWN``.

    Returns
    -------
    HalfStride
    """
    model = get_model(model)
    y = np.array(x, dtype=np.float64)
    n = y.size
    t = float(t0)
    phase = int(phase0)
    psi = float(psi0)
    status = st.OK
    n_td = n_sw = nfev = 0
    events = []
    while t < t1 and status == st.OK:
        if len(events) >= MAX_EVENTS:
            status = st.MAX_STEPS
            break
        cb = _Phase(model, p, phase, psi, n, t)
        g0 = cb._guards(t, y)
        violated = np.nonzero(g0 < -VIOLATED)[0]
        if violated.size:  # fires at the start time, lowest index first (as the engine)
            k_first = int(violated[0])
        else:
            sol = solve_ivp(cb.fun, (t, t1), y, method=method, rtol=rtol, atol=atol,
                            events=cb.events)
            nfev += cb.nfev
            if sol.status == -1:
                status = st.STEP_TOO_SMALL
                break
            if sol.status == 0:  # reached t1 without an event
                y = np.array(sol.y[:, -1], dtype=np.float64)
                t = float(sol.t[-1])
                break
            # a terminal event: the earliest one ended the run
            k_first, t_first = -1, math.inf
            for k, te in enumerate(sol.t_events):
                if len(te) and te[-1] < t_first:
                    k_first, t_first = k, float(te[-1])
            y = np.array(sol.y_events[k_first][-1], dtype=np.float64)
            t = t_first
        y_before = y.copy()
        new_phase, kind, status = model.reset(phase, k_first, t, y, psi, p)
        events.append((t, int(kind) if status == 0 else -int(status), y_before))
        if status != 0:
            break
        phase = int(new_phase)
        if kind == 1:
            n_td += 1
            if n_td > max_touchdowns:
                status = st.EARLY_TOUCHDOWN
        elif kind == 2:
            n_sw += 1
            psi += 0.5
            if psi >= 1.0:
                psi -= 1.0
    return HalfStride(y=y, t=t, phase=phase, psi=psi, status=int(status), n_touchdown=n_td,
                      n_switch=n_sw, nfev=nfev, events=events)


@dataclass
class ReferenceMap:
    """The Poincare map P computed with ``solve_ivp`` (drop-in for :class:`~frontal.analysis.orbits.MapContext`).

    ``ref(x) -> (P(x), status)`` with the status semantics of
    ``MapContext.__call__``: 0 for a walking half stride, otherwise the reason
    (``NO_TOUCHDOWN`` when the swing foot never landed, ``NO_LIFTOFF`` when the
    run is still in double support at the section).
    """

    model: object
    params: ModelParams
    omega: float
    p: np.ndarray
    method: str = DEFAULT_METHOD
    rtol: float = DEFAULT_RTOL
    atol: float = DEFAULT_ATOL
    nmaps: int = 0
    nfev: int = 0

    @classmethod
    def build(cls, params, model, omega, control=None, method=DEFAULT_METHOD,
              rtol=DEFAULT_RTOL, atol=DEFAULT_ATOL):
        """Pack ``params`` at stride frequency ``omega`` (rad/s) for ``model``."""
        model, omega, p = map_inputs(params, model, omega, control)
        return cls(model=model, params=params, omega=omega, p=p, method=method, rtol=rtol,
                   atol=atol)

    @property
    def period(self) -> float:
        """Stride period T = 2 pi / omega_s (s)."""
        return float(self.p[P_T])

    @property
    def psi0(self) -> float:
        """Stance-clock offset at the section (:func:`frontal.analysis.orbits.section_psi0`)."""
        return section_psi0(self.params)

    def flow(self, x, t1=None, max_touchdowns=1) -> HalfStride:
        """Flow from the section state ``x`` over half a stride (or to ``t1``)."""
        t1 = 0.5 * self.period if t1 is None else t1
        out = reference_flow(self.model, self.p, x, t1, self.psi0, self.method, self.rtol,
                             self.atol, max_touchdowns)
        self.nfev += out.nfev
        return out

    def __call__(self, x):
        """P(x) and a status code (0 when the half stride is a walking step)."""
        self.nmaps += 1
        s0 = section_status(self.model, x, self.psi0, self.p)
        if s0:
            return np.asarray(x, dtype=float).copy(), s0
        out = self.flow(x)
        return out.y, half_stride_status(out.status, out.n_touchdown, out.n_switch, out.phase)

    def describe(self, x):
        """Phase durations (s) and step width (m) along the half stride from ``x``."""
        out = self.flow(x)
        td = [(t, yb) for t, kind, yb in out.events if kind == 1]
        lo = [t for t, kind, _ in out.events if kind == 2]
        if not td or not lo:
            return {}, float("nan")
        half = 0.5 * self.period
        t_ds = lo[0] - td[0][0]
        _, _, fx, _ = self.model.kinematics(td[0][1], 0, self.p)
        return {"single_support": half - t_ds, "double_support": t_ds,
                "touchdown": td[0][0], "liftoff": lo[0]}, float(fx)


def reference_orbit(params: ModelParams, model="fixed_hip", omega: float = 20.0, guess=None,
                    method="newton", control=None, integrator=DEFAULT_METHOD,
                    rtol=DEFAULT_RTOL, atol=DEFAULT_ATOL, tol=1e-10, multipliers=True,
                    _jacobian=None) -> OrbitResult:
    """The symmetric period-one cycle by the SciPy route (cf. :func:`frontal.periodic_orbit`).

    Parameters
    ----------
    params : ModelParams
    model : str
        ``"fixed_hip"`` or ``"fixed_ankle"`` (any model with the engine contract).
    omega : float
        Stride frequency omega_s (rad/s).
    guess : array_like, optional
        Section state to start from; by default the map is iterated 20 times
        from the model's rough initial state.
    method : {"newton", "nelder-mead"}
        Root finder, shared with the engine route (:func:`frontal.analysis.orbits.newton`,
        :func:`frontal.analysis.orbits.nelder_mead`).
    control : dict, optional
        Active stance control gains.
    integrator : str
        ``solve_ivp`` method: ``"DOP853"`` (default) or ``"RK45"`` (MATLAB ``ode45``).
    rtol, atol : float
        Integrator tolerances.
    tol : float
        Residual max |P(x) - x| to reach.
    multipliers : bool
        Also compute the eigenvalues of DP (central differences).

    Returns
    -------
    OrbitResult
        With ``method`` set to ``"scipy-" + method``.
    """
    ref = ReferenceMap.build(params, model, omega, control, integrator, rtol, atol)
    return shoot(ref, params, guess=guess, method=method, control=control, tol=tol,
                 multipliers=multipliers, jacobian="fd", label="scipy-" + method,
                 _jacobian=_jacobian)


def reference_min_stride_frequency(params: ModelParams, model="fixed_hip", control=None,
                                   method="newton", integrator=DEFAULT_METHOD,
                                   rtol=DEFAULT_RTOL, atol=DEFAULT_ATOL, **kw):
    """omega_s,min by the search of :func:`frontal.analysis.search.min_stride_frequency` on the SciPy route.

    Parameters
    ----------
    params : ModelParams
    model : str
    control : dict, optional
    method : {"newton", "nelder-mead"}
        Orbit solver; ``"nelder-mead"`` with ``integrator="RK45"`` is the
        paper's route (``ode45`` + ``fminsearch``) and is very slow.
    integrator : str
        ``solve_ivp`` method.
    rtol, atol : float
        Integrator tolerances.
    **kw
        Passed to :func:`frontal.analysis.search.min_stride_frequency` (``omega_max``,
        ``omega_min``, ``step``, ``resolution``).

    Returns
    -------
    MinFrequencyResult
    """
    def orbit_fn(params_, model_, omega, guess=None, _jacobian=None, control=None, **okw):
        # the search's engine-only options (rtol/atol of the engine, jacobian=...) are dropped
        okw = {k: v for k, v in okw.items() if k in ("tol", "multipliers")}
        return reference_orbit(params_, model_, omega, guess=guess, method=method,
                               control=control, integrator=integrator, rtol=rtol, atol=atol,
                               _jacobian=_jacobian if method == "newton" else None, **okw)

    from .search import min_stride_frequency

    return min_stride_frequency(params, model, control=control, orbit_fn=orbit_fn, **kw)


__all__ = ["ReferenceMap", "HalfStride", "reference_flow", "reference_orbit",
           "reference_min_stride_frequency", "DEFAULT_METHOD"]
