"""Minimum stride frequency (continuation in omega_s) and minimum hip width (bisection).

The cycle is followed from a high stride frequency downwards, each solve
warm-started from a polynomial predictor through the last orbits (quartic
through five) and the last two exact Jacobians extrapolated as Newton's chord
matrix, with steps of at most ``step`` (``max_step`` lets them grow where the largest
multiplier is far from 1), shortened where the largest multiplier or an event
margin nears its threshold (down to ``width``, the narrowest band or gap the
search is built to find), near a vanishing margin or after a failure (floor far
below the resolution). A branch that ends at a grazing edge is tried again just
beyond it (a short gap without an orbit, where the contact sequence changes). A failed step is retried by
other routes (fresh variational Jacobian from the last orbit, finite
differences with margin-aware probes, plain iteration of the map, Nelder-Mead
for the small models) and, where a real multiplier approaches +1, by
pseudo-arclength continuation in (state, omega), which follows a fold around.
The branch's end is named by what ends it: the event margin that vanishes
(grazing, fall), a fold, the end of the scan, or, only when every route
failed, a solver failure. Stability edges are located between two orbits that
exist, where the largest multiplier interpolated through the orbits around
them crosses 1 (about three solves per edge; bisection when that stalls), and
named by the multiplier that crossed (flip, fold, torus). Each step of the
sampled branch has a resolution ratio (how well the orbits at its ends are
predicted from the orbits beyond, against the bump that would hide a band
there); steps above 1 are reported (``unresolved``), and ``refine=True``
halves them before the edges are located.

omega_s,min is the lower edge of the lowest stable band on the followed branch
(``rule="lowest"``); ``rule="first"`` keeps the earlier baseline, the lower
edge of the first band met on the way down. Both are reported.
"""
from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from . import margins as mg
from ..dynamics import status as st
from ..dynamics import validation
from ..dynamics.validation import default_omega_max  # noqa: F401  (re-exported)
from .continuation import (Band, ContinuationSettings, Edge, arclength, curve_step,
                           extrapolate, multiplier_step, resolution_ratios)
from ..dynamics.models import get_model
from .orbits import MapContext, OrbitResult, multiplier_kind, periodic_orbit, shoot
from ..dynamics.params import ModelParams

CROSSING = {"flip": "flip", "fold": "fold", "torus": "torus", "grazing": "grazing",
            "fall": "fall", "scan_limit": "none", "solver_failure": "solver_failure"}
"""``MinFrequencyResult.crossing`` from the edge kind (``"none"``: stable to the scan's end)."""

GRAZING_REL = 0.05
"""A margin below this fraction of its natural scale (:func:`frontal.analysis.margins.scales`)
at the last orbit of a branch, with the branch failing within ``step_min``
below, is taken as the margin that vanishes there."""


@dataclass
class MinFrequencyResult:
    """Outcome of :func:`min_stride_frequency`: a view over the followed branch.

    Attributes
    ----------
    omega : float
        omega_s,min (rad/s): the located lower edge of the chosen band (lowest
        band, or first band met with ``rule="first"``), ``edge.omega``; at a
        ``scan_limit`` edge the lowest stable orbit found (an upper bound, see
        :attr:`at_scan_limit`); ``nan`` when no stable cycle was met.
    bracket : (float, float)
        (other side of the edge, stable side) frequencies (rad/s): the two
        solves around the edge, ``omega`` lies between them.
    edge : Edge
        The band's lower edge: ``kind`` (flip, fold, torus, grazing, fall,
        scan_limit, solver_failure), ``event`` (the vanishing margin of a
        grazing edge), ``omega`` and the evidence.
    bands : list of Band
        Every stable band on the followed branch, top down, with both edges.
    special_points : list of Edge
        Every edge found along the branch (including those between unstable parts).
    crossing : str
        The edge kind for callers of the earlier interface (``"none"`` when
        the cycle was stable to the scan's end, see ``at_scan_limit``).
    reason : str
        What happens at the edge, in words.
    orbit : OrbitResult
        The lowest stable orbit found in the chosen band (at ``orbit.omega``, the
        stable side of ``bracket``).
    upper_edge : float
        Upper edge of the chosen band (rad/s), ``nan`` if it reaches the top of
        the scan (``omega_max``).
    omega_first_band, omega_lowest_band : float
        omega_s,min by the two rules (rad/s), located edges as ``omega``.
    branch : pandas.DataFrame
        Every solve (accepted and rejected): omega, max_multiplier, stable,
        status, reason, dominant, route, accepted and the event margins.

    What the search resolves (numbers, rad/s):

    omega_min_scan : float
        The bottom of the scan asked for (the walk stops there at the latest).
    lowest_scanned : float
        The lowest frequency at which the followed branch was solved: below it
        nothing is known (the branch ended above ``omega_min_scan``, or reached it).
    resolution : float
        Width to which every stability edge is bracketed.
    width : float
        The narrowest stable band or unstable gap the walk is built to find:
        where the largest multiplier or an event margin nears its threshold the
        steps shrink to this width (:func:`frontal.analysis.continuation.curve_step`),
        and a gap without an orbit narrower than ``step`` at a grazing end is
        stepped across. A band or gap at least this wide is found unless its
        curves bend much more sharply than anywhere the orbits around it show.
    step, max_step : float
        The walk's nominal and largest step.
    """

    model: str
    params: ModelParams
    omega: float
    bracket: tuple
    crossing: str
    reason: str
    orbit: OrbitResult | None
    upper_edge: float
    omega_max: float
    branch: pd.DataFrame = field(repr=False)
    control: dict | None = None
    nmaps: int = 0
    edge: Edge | None = None
    bands: list = field(default_factory=list)
    special_points: list = field(default_factory=list)
    rule: str = "lowest"
    omega_first_band: float = math.nan
    omega_lowest_band: float = math.nan
    branch_end: Edge | None = None
    omega_min_scan: float = math.nan
    lowest_scanned: float = math.nan
    resolution: float = math.nan
    width: float = math.nan
    step: float = math.nan
    max_step: float = math.nan

    @property
    def omega_hz(self) -> float:
        return self.omega / (2 * math.pi)

    @property
    def found(self) -> bool:
        return math.isfinite(self.omega)

    @property
    def at_scan_limit(self) -> bool:
        """True when the cycle was stable down to ``omega_min`` of the scan: then
        ``omega`` is an upper bound on omega_s,min, not an edge."""
        return self.found and self.edge is not None and self.edge.kind == "scan_limit"

    @property
    def n_bands(self) -> int:
        return len(self.bands)

    @property
    def scuff_depth_max(self) -> float:
        """The deepest scuff (m) of the released foot over every walking cycle the search
        solved (:attr:`frontal.analysis.orbits.OrbitResult.scuff_depth`); nan if none."""
        return _scuff_max(self.branch, stable=False)

    @property
    def scuff_depth_max_stable(self) -> float:
        """:attr:`scuff_depth_max` over the stable cycles only (nan if none)."""
        return _scuff_max(self.branch, stable=True)

    @functools.cached_property
    def steps(self) -> pd.DataFrame:
        """Every step of the sampled branch, top down: ``omega_from`` (the accepted orbit
        above), ``omega``, its ``resolution`` ratio (:func:`branch_resolution`) and whether
        the orbit at ``omega`` is ``stable``; steps without a ratio are left out."""
        b = self.branch
        if not len(b):
            return pd.DataFrame(columns=["omega_from", "omega", "resolution", "stable"])
        q = branch_resolution(b)
        acc = b[b.accepted & b.status.eq(st.OK)].sort_values("omega", ascending=False)
        out = pd.DataFrame({"omega_from": acc.omega.shift(1), "omega": acc.omega,
                            "resolution": q[acc.index], "stable": acc.stable})
        return out[out.resolution.notna()].reset_index(drop=True)

    @property
    def unresolved(self) -> pd.DataFrame:
        """The steps of the sampled branch that are coarser than its curves.

        One row per accepted orbit whose step from the accepted orbit above it
        has a resolution ratio above 1 (:attr:`steps`): ``omega_from``, ``omega``
        and ``resolution``. Between those two orbits a band or an event narrower
        than the step may hide; ``refine=True`` (or a smaller ``step``) samples
        them finer.
        """
        s = self.steps
        return s.loc[s.resolution > 1.0, ["omega_from", "omega", "resolution"]] \
            .reset_index(drop=True)

    def bands_text(self) -> str:
        """``[low, high] (lower kind / upper kind); ...`` in rad/s, top down."""
        return "; ".join(f"[{b.omega_low:.2f}, {b.omega_high:.2f}] ({b.lower.kind}/{b.upper.kind})"
                         for b in self.bands)

    def summary(self) -> str:
        """One line per special point of the branch (top down), then the bands and omega_s,min."""
        lines = [f"{self.model}: {len(self.branch)} solves, {self.nmaps} maps"]
        for e in self.special_points:
            ev = f" [{e.event}]" if e.event else ""
            lines.append(f"  {e.kind:<14s} omega = {e.omega:9.4f} rad/s  bracket "
                         f"[{e.bracket[0]:.4f}, {e.bracket[1]:.4f}]  value {e.value:.4g}{ev}")
        lines.append(f"  bands: {self.bands_text() or 'none'}")
        lines.append(f"  resolves: scanned down to {self.lowest_scanned:.4f} rad/s (scan bottom "
                     f"{self.omega_min_scan:.4f}); edges to {self.resolution:.3g} rad/s; bands "
                     f"and gaps from {self.width:.3g} rad/s wide (steps {self.width:.3g} to "
                     f"{self.max_step:.3g} rad/s)")
        u = self.unresolved
        if len(u):
            w = u.loc[u.resolution.idxmax()]
            lines.append(f"  {len(u)} steps coarser than the branch's curves (largest ratio "
                         f"{w.resolution:.3g}, [{w.omega:.4f}, {w.omega_from:.4f}] rad/s)")
        lines.append(f"  omega_s,min = {self.omega:.4f} rad/s, bracket [{self.bracket[0]:.4f}, "
                     f"{self.bracket[1]:.4f}] ({self.rule} band, lower edge {self.crossing})")
        return "\n".join(lines)

    def to_dict(self) -> dict:
        d = {"model": self.model, "omega_min": self.omega, "omega_min_hz": self.omega_hz,
             "bracket_low": self.bracket[0], "bracket_high": self.bracket[1],
             "crossing": self.crossing, "reason": self.reason,
             "upper_edge": self.upper_edge, "omega_max": self.omega_max,
             "at_scan_limit": self.at_scan_limit,
             "omega_min_orbit": self.orbit.omega if self.orbit else math.nan,
             "max_multiplier_at_edge": self.orbit.max_multiplier if self.orbit else math.nan,
             "nmaps": self.nmaps, "found": self.found, "rule": self.rule,
             "n_bands": self.n_bands, "omega_min_first_band": self.omega_first_band,
             "omega_min_lowest_band": self.omega_lowest_band, "bands": self.bands_text(),
             "branch_end": self.branch_end.kind if self.branch_end else "",
             "branch_end_event": (self.branch_end.event or "") if self.branch_end else "",
             "branch_end_omega": self.branch_end.omega if self.branch_end else math.nan,
             "omega_min_scan": self.omega_min_scan, "lowest_scanned": self.lowest_scanned,
             "resolution": self.resolution, "width": self.width, "step": self.step,
             "max_step": self.max_step,
             "scuff_depth_max": self.scuff_depth_max,
             "scuff_depth_max_stable": self.scuff_depth_max_stable}
        e = self.edge or Edge("scan_limit", math.nan)
        d.update(e.to_dict() if self.edge else {k: (math.nan if "omega" in k or "value" in k
                                                     or "precision" in k else "")
                                                for k in e.to_dict()})
        if self.orbit is not None:
            d.update(self.orbit.margins.flat() if hasattr(self.orbit.margins, "flat") else {})
        return d

    def plot(self, ax=None):
        """Largest multiplier modulus along the branch: stable parts solid, unstable dotted."""
        import matplotlib.pyplot as plt

        ax = ax or plt.gca()
        b = self.branch[self.branch.accepted].sort_values("omega")
        mu = b.max_multiplier.to_numpy()
        om = b.omega.to_numpy()
        line, = ax.plot(om, np.where(b.stable, mu, np.nan), "-", label=f"{self.model}")
        ax.plot(om, mu, ":", color=line.get_color())
        ax.axhline(1.0, color="k", lw=0.8)
        if self.found:
            ax.axvline(self.omega, color="C3", ls="--", lw=0.8)
        ax.set_xlabel(r"stride frequency $\omega_s$ (rad/s)")
        ax.set_ylabel(r"largest $|\mu|$")
        return ax

    def __repr__(self):
        ev = f" ({self.edge.event})" if self.edge is not None and self.edge.event else ""
        return (f"MinFrequencyResult({self.model}: omega_min={self.omega:.3f} rad/s "
                f"({self.omega_hz:.3f} Hz), edge={self.crossing}{ev}, "
                f"upper_edge={self.upper_edge:.3f}, bands={self.n_bands})")


def _scuff_max(b, stable) -> float:
    """The deepest scuff (m) in a branch table's ``scuff_depth`` column (stable rows only
    if ``stable``); nan when there is none."""
    if b is None or "scuff_depth" not in b:
        return math.nan
    v = b.scuff_depth[b.stable.astype(bool)] if stable else b.scuff_depth
    return float(v.max()) if v.notna().any() else math.nan


def _dominant(r: OrbitResult):
    mu = r.multipliers
    if mu is None or len(mu) == 0:
        return complex(math.nan)
    return complex(mu[int(np.argmax(np.abs(mu)))])


def _row(r: OrbitResult, route: str, accepted: bool) -> dict:
    d = {"omega": r.omega, "max_multiplier": r.max_multiplier, "stable": r.stable,
         "status": r.status, "reason": st.SHORT.get(r.status, str(r.status)),
         "dominant": _kind(r.multipliers) if r.exists else "none", "route": route,
         "accepted": accepted, "iterations": r.iterations,
         "near_event": st.SHORT.get(r.near_event, "") if r.near_event else ""}
    if r.exists and r.margins:
        d.update(r.margins.flat())
        d["scuff_depth"] = r.scuff_depth
    return d


def _rate(r: OrbitResult):
    """The first contraction of ``r``'s Newton solve (residual after / before its first
    step), or ``None``: what a neighbouring solve from a like guess may expect."""
    h = r.history
    return h[1] / h[0] if h is not None and len(h) >= 2 and h[0] > 0 else None


def _margin_kind(name: str) -> str:
    """Edge kind where margin ``name`` vanishes: ``fall`` for the tilt, else ``grazing``."""
    return "fall" if name == "tilt_margin" else "grazing"


def _kind(mu) -> str:
    k = multiplier_kind(mu)
    return "torus" if k == "complex" else k


EDGE_GRAZING_REL = 1e-3
"""A stability edge whose stable side has a margin below this fraction of its scale is named
by that margin (grazing): the multiplier leaves the unit circle because the event is met
there (on the extended benchmark, 3e-5 of m g at the middle band's lower edge)."""

MAX_JUMPS = 4
"""Steps per walk shortened to land just before a margin's predicted zero."""


MAX_EDGE_FAILURES = 8
"""Solves without an orbit that an edge location spends before it settles for the bracket."""


REFINE_FLOOR = 1 / 8
"""With ``refine``, a step coarser than the branch's curves is halved down to this fraction of
``step``."""

MAX_REFINE = 120
"""With ``refine``, at most this many orbit solves refine the sampled branch."""

PREDICTOR_POINTS = 5
"""Orbits the walk's predictor extrapolates through (a quartic)."""

CHORD_POINTS = 3
"""Orbits whose exact Jacobians the chord matrix extrapolates through (a quadratic)."""


def _spread(pts, om):
    """The last orbits of ``pts`` (oldest first) that a polynomial may extrapolate to ``om``
    through: it extrapolates well only about as far as its points are spaced, so the
    oldest are dropped where the orbits are crowded (a shortened step) against the step
    about to be taken."""
    h = abs(om - pts[-1].omega)
    while len(pts) > 2 and abs(pts[-1].omega - pts[0].omega) < 0.9 * (len(pts) - 1) * h:
        pts = pts[1:]
    return pts


def _real_gap(r: OrbitResult) -> float:
    """Distance from +1 of the orbit's real positive multiplier nearest to it (``inf``
    when it has none)."""
    real = [m.real for m in r.multipliers if abs(m.imag) < 1e-9 and m.real > 0]
    return min((abs(x - 1) for x in real), default=math.inf)


def _fold_candidate(prev: OrbitResult, last: OrbitResult, window: float) -> bool:
    """Whether a failure past ``last`` may be a fold: a real multiplier within ``window``
    of +1 at ``last``, or one that moved towards +1 from ``prev`` to ``last``. Near a fold
    the multiplier approaches +1 like the square root of the frequency's distance from
    it, so the last orbit a step floor short of the fold can still be far from 1."""
    g1 = _real_gap(last)
    return g1 <= window or (math.isfinite(g1) and g1 < _real_gap(prev))


class _Branch:
    """The stride-frequency continuation of one cycle (see :func:`min_stride_frequency`)."""

    def __init__(self, params, model, control, settings, kw, orbit_fn, until_stable=False):
        self.params, self.model, self.control = params, model, control
        self.s = settings
        self.kw = kw
        self.orbit = orbit_fn or periodic_orbit
        self.engine = orbit_fn is None
        self.rows = []
        self.nmaps = 0
        self.nsolves = 0
        self.acc = []        # accepted orbits, in the order found
        self.special = []
        self.hops = []       # (grazing edge, last orbit before, first orbit beyond) per hop
        self.scales = mg.scales(params)
        self.until_stable = until_stable  # stop walking at the first stable orbit
        self.refine_steps = False  # halve the steps coarser than the curves (refine)
        self._context = None  # the search's map context (its tolerances and control), see _call

    # ------------------------------------------------------------ solves
    def _call(self, omega, route, **kw):
        self.nsolves += 1
        kw = {**self.kw, **kw}
        if self.engine:
            # the engine's shooting directly: the search validated its inputs once,
            # and every guess is a state of this model's section
            tol = {k: kw.pop(k) for k in ("rtol", "atol") if k in kw}
            if self._context is None:  # validated and packed once; each solve changes the period
                self._context = MapContext.build(self.params, self.model, omega,
                                                 kw.get("control"), **tol)
            r = shoot(self._context.at(omega), self.params, **kw)
        else:
            r = self.orbit(self.params, self.model, omega, **kw)
        self.nmaps += r.nmaps
        return r

    def solve(self, omega, guess, J=None, route="predictor", rate=None):
        """One warm-started solve (a stale chord matrix is retried with a fresh Jacobian)."""
        r = self._call(omega, route, guess=guess, _jacobian=J, _rate=rate)
        if not r.exists and J is not None and not r.near_event:
            r = self._call(omega, route, guess=guess)
        return r

    def retry(self, omega, last, hist, expensive=False):
        """Other routes from the last orbit before a step is declared failed.

        The cheap routes (a fresh Jacobian from the last orbit, finite
        differences) come first; plain iteration of the map and Nelder-Mead
        (small models) only when no event margin explains the failure. A fresh
        start (the model's rough initial state) is never tried: it may jump to
        another branch.
        """
        if not expensive:
            routes = [("last_state", dict(guess=last.state))]
            if self.engine:
                routes.append(("finite_differences", dict(guess=last.state, jacobian="fd")))
        else:
            routes = [("map_iteration", None)] if self.engine else []
            if len(last.state) <= 5:
                routes.append(("nelder_mead", dict(guess=last.state, method="nelder-mead")))
        for name, kw in routes:
            if kw is None:
                guess = self._settled(omega, last.state)
                if guess is None:
                    continue
                kw = dict(guess=guess)
            r = self._call(omega, name, **kw)
            if name == "nelder_mead" and r.exists:
                # polish the Nelder-Mead point with Newton (and its multipliers)
                r2 = self._call(omega, name, guess=r.state)
                r = r2 if r2.exists else r
            hist.append((name, r.history, r.near_event))
            if r.exists:
                return r, name, hist
            self.rows.append(_row(r, name, False))
        return None, None, hist

    def _settled(self, omega, x0, n=40):
        from .orbits import MapContext, settle

        ctx = MapContext.build(self.params, self.model, omega, self.control,
                               **{k: v for k, v in self.kw.items() if k in ("rtol", "atol")})
        x, s = settle(ctx, x0, n)
        self.nmaps += ctx.nmaps
        return None if s else x

    def accept(self, r, route):
        self.acc.append(r)
        self.rows.append(_row(r, route, True))

    # ------------------------------------------------------------ the walk
    def first_orbit(self, max_starts=None):
        """The first orbit: at omega_max, else at the middle of the scan, else walking down
        (at most ``max_starts`` cold starts when given)."""
        s = self.s
        tried = []
        cands = [s.omega_max, 0.5 * (s.omega_max + s.omega_min)]
        om = s.omega_max - s.step
        while om >= s.omega_min - 1e-12:
            cands.append(om)
            om -= s.step
        for om in cands:
            if any(abs(om - t) < 0.5 * s.step for t in tried):
                continue
            if max_starts is not None and len(tried) >= max_starts:
                break
            tried.append(om)
            r = self._call(om, "start", guess=None)
            if r.exists:
                self.accept(r, "start")
                return r
            self.rows.append(_row(r, "start", False))
        return None

    def predictor(self, seq, om):
        """Extrapolated state at ``om``: the polynomial through the last orbits.

        Through the last :data:`PREDICTOR_POINTS` orbits of the walk (fewer
        at its start): along a smooth branch the first Newton residual then
        falls like the step to the fifth power, and one chord iteration
        usually reaches the map's noise.
        """
        pts = _spread(seq[-PREDICTOR_POINTS:], om)
        if len(pts) < 2:
            return seq[-1].state
        return extrapolate([r.omega for r in pts], [r.state for r in pts], om)

    @staticmethod
    def chord(seq, om):
        """Chord matrix for Newton at ``om``: the last exact Jacobians extrapolated.

        A quadratic through the last :data:`CHORD_POINTS` orbits' Jacobians
        (a line where they are crowded against the step, as in
        :meth:`predictor`, or where fewer have one).
        """
        pts = []
        for r in reversed(seq[-CHORD_POINTS:]):
            if r.jacobian is None:
                break
            pts.insert(0, r)
        if not pts:
            return seq[-1].jacobian
        pts = _spread(pts, om)
        J = 0.0
        for i, a in enumerate(pts):  # Lagrange form
            w = 1.0
            for j, b in enumerate(pts):
                if j != i:
                    w *= (om - b.omega) / (a.omega - b.omega)
            J = J + w * a.jacobian
        return J

    def _margin_root(self, seq, h):
        """Where the margin closest to zero is predicted to vanish (secant), if within ``h``."""
        if len(seq) < 2 or not seq[-1].margins or not seq[-2].margins:
            return None
        a, b = seq[-1], seq[-2]
        best = None
        for n, m in a.margins.items():
            if n not in b.margins:
                continue
            m1, m2 = m.value, b.margins[n].value
            if not (0 < m1 < m2):
                continue
            root = a.omega + m1 * (a.omega - b.omega) / (m2 - m1)
            dist = abs(root - a.omega)
            if dist < h and (best is None or dist < best):
                best = dist
        return best

    def margin_step(self, seq):
        """Largest next step allowed by the event margins (rad/s): for each margin at the
        last orbits, and for the released foot's initial lift
        (:attr:`frontal.analysis.margins.Margins.release_lift`),
        :func:`frontal.analysis.continuation.curve_step` against 0, at least
        ``gap_width``; ``inf`` when none limits it."""
        if len(seq) < 2:
            return math.inf
        names = set(seq[-1].margins or {}) & set(seq[-2].margins or {})
        om = [r.omega for r in seq]
        curves = [[r.margins[n].value if r.margins and n in r.margins else math.nan for r in seq]
                  for n in names]
        # the released foot's initial lift: a monitor, not a margin (it names no edge), whose
        # zero announces the trailing-force dip of a liftoff turning tangential
        curves.append([getattr(r.margins, "release_lift", math.nan) if r.margins is not None
                       else math.nan for r in seq])
        h = math.inf
        for v in curves:
            hn = curve_step(om, v, 0.0)
            if math.isfinite(hn):
                h = min(h, hn)
        return max(h, self.s.gap_width)

    def walk(self, seq, direction=-1):
        """Continue from ``seq[-1]`` in ``direction`` (-1 down, +1 up); the Edge that ends it."""
        s = self.s
        h = s.step
        bound = s.omega_min if direction < 0 else s.omega_max
        jumps = 0
        while self.nsolves < s.max_points:
            last = seq[-1]
            if abs(last.omega - bound) <= 1e-9:
                return Edge("scan_limit", bound, tuple(sorted((bound, last.omega))),
                            evidence={"mu_last": _dominant(last)}, precision=0.0)
            hs = h
            d = self._margin_root(seq, h) if jumps < MAX_JUMPS else None
            if d is not None and d > 0.75 * s.step_min:
                hs = max(0.5 * s.step_min, d - 0.5 * s.step_min)  # land just before the zero
                jumps += 1
            om = last.omega + direction * hs
            om = max(om, bound) if direction < 0 else min(om, bound)
            r = self.solve(om, self.predictor(seq, om), self.chord(seq, om), rate=_rate(last))
            if r.exists:
                self.accept(r, "predictor")
                seq.append(r)
                if self.until_stable and r.stable:
                    return None
                cap = min(multiplier_step([x.omega for x in seq[-3:]],
                                          [x.max_multiplier for x in seq[-3:]], s),
                          self.margin_step(seq[-3:]))
                h = min(cap, 1.6 * h)
                continue
            self.rows.append(_row(r, "predictor", False))
            if abs(last.omega - om) > s.step_min * 1.0001:
                h = max(s.step_min, 0.5 * abs(last.omega - om))
                continue
            hist = [("predictor", r.history, r.near_event)]
            graze = self.explained_end(last, r)
            near = [r.near_event]
            if graze is None:
                r2, route, hist = self.retry(om, last, hist)
                if r2 is None:
                    graze = self.vanishing_margin(last, hist)
                    near = [x[2] for x in hist if x[2]]
            if graze is not None:
                end = self.grazing(seq, om, graze, near)
                r2 = self.hop(seq, om, direction) if end.kind == "grazing" else None
                if r2 is None:
                    return end
                self.hops.append((end, last, r2))
                seq[:] = [r2]  # the cycle beyond the gap: a new predictor sequence
                h = s.step
                continue
            if r2 is None:
                r2, route, hist = self.retry(om, last, hist, expensive=True)
            if r2 is not None:
                self.accept(r2, route)
                seq.append(r2)
                continue
            return self.classify_end(seq, om, hist)
        last = seq[-1]
        return Edge("solver_failure", last.omega, (last.omega, last.omega),
                    evidence={"note": "solve cap reached"}, history=[])

    def hop(self, seq, om_fail, direction):
        """Across a grazing end: the cycle beyond a gap narrower than the step, or ``None``.

        Where a margin vanishes and the contact sequence changes (e.g. liftoff jumps
        to the trailing leg's force dip), the cycle can continue beyond a short
        frequency gap without an orbit. Solves at 2, 4, 8, ... times ``gap_width``
        beyond the failure (and at ``step``), from the predictor through the last
        orbits; the first that converges is accepted (route ``hop``) and the walk
        goes on from it. The gap itself becomes an edge between the two sides
        (:meth:`locate_edge`).
        """
        s = self.s
        bound = s.omega_min if direction < 0 else s.omega_max
        ds, d = [], 2 * s.gap_width
        while d < s.step:
            ds.append(d)
            d *= 2
        ds.append(s.step)
        for d in ds:
            om = om_fail + direction * d
            if (om - bound) * direction > 1e-12:
                break
            r = self.solve(om, self.predictor(seq, om), self.chord(seq, om), rate=_rate(seq[-1]))
            if r.exists:
                self.accept(r, "hop")
                return r
            self.rows.append(_row(r, "hop", False))
        return None

    # ------------------------------------------------------------ naming the end
    def explained_end(self, last, r):
        """The vanishing margin that explains a failure at the step floor, or ``None``.

        When the solve one floor step below ``last`` failed by hitting an
        event, and a margin that guards that event is below
        :data:`GRAZING_REL` of its scale at ``last``, the cycle ends there:
        the other routes (:meth:`retry`) start from worse guesses than the
        predictor and would meet the same event.
        """
        if not r.near_event:
            return None
        name = self.vanishing_margin(last, [("predictor", r.history, r.near_event)])
        if name is None or name not in mg.STATUS_MARGINS.get(r.near_event, ()):
            return None
        return name

    def vanishing_margin(self, last, hist):
        """Name of the margin that vanishes at the branch end, or ``None``.

        A margin below :data:`GRAZING_REL` of its scale at the last orbit; the
        one the failing trials' statuses point at first, then the smallest.
        """
        near = [x[2] for x in hist if x[2]]
        mar = last.margins or {}
        sc = self.scales
        pointed = set()
        for code in near:
            pointed.update(mg.STATUS_MARGINS.get(code, ()))
        cand = [(m.value / sc.get(n, 1.0), n) for n, m in mar.items()
                if m.value / sc.get(n, 1.0) < GRAZING_REL and n not in mg.ONLY_WHEN_POINTED]
        if not cand:
            # margins that are only meaningful next to the failure they guard
            cand = [(m.value / sc.get(n, 1.0), n) for n, m in mar.items()
                    if n in mg.ONLY_WHEN_POINTED and n in pointed
                    and m.value / sc.get(n, 1.0) < GRAZING_REL]
        if not cand:
            return None
        cand.sort(key=lambda c: (c[1] not in pointed, c[0]))
        name = cand[0][1]
        if name == "stance_force_min" and "stance_force_touchdown" in mar and (
                mar["stance_force_touchdown"].value - mar[name].value <= 1e-6 * sc[name]):
            name = "stance_force_touchdown"  # the smallest force is the one at touchdown
        return name

    def classify_end(self, seq, om_fail, hist):
        last = seq[-1]
        near = [x[2] for x in hist if x[2]]
        mar = last.margins or {}
        fold = self.fold(seq, om_fail)
        if fold is not None:
            return fold
        return Edge("solver_failure", 0.5 * (last.omega + om_fail),
                    tuple(sorted((om_fail, last.omega))),
                    evidence={"mu_last": _dominant(last),
                              "near_event": [st.SHORT.get(c, c) for c in near],
                              "margins_last": {k: v.value for k, v in mar.items()}},
                    precision=abs(last.omega - om_fail),
                    history=[(n, list(x)) for n, x, _ in hist])

    def grazing(self, seq, om_fail, name, near):
        """Edge where margin ``name`` vanishes: its zero by a secant through the last orbits."""
        last = seq[-1]
        m1 = last.margins[name].value
        om_root = last.omega
        prev = [r for r in seq[-3:-1] if r.exists and name in r.margins]
        if prev:
            p = prev[-1]
            m2 = p.margins[name].value
            if m2 != m1:
                om_root = last.omega + (0.0 - m1) * (p.omega - last.omega) / (m2 - m1)
        lo, hi = sorted((om_fail, last.omega))
        om_root = min(max(om_root, lo), hi)
        return Edge(_margin_kind(name), om_root, (lo, hi), event=name,
                    evidence={"margin_last": m1, "margin_unit": last.margins[name].unit,
                              "mu_last": _dominant(last),
                              "near_event": [st.SHORT.get(c, c) for c in near]},
                    precision=hi - lo)

    def fold(self, seq, om_fail):
        """Pseudo-arclength from the last two orbits when a real multiplier is near +1
        (:func:`_fold_candidate`); a fold is named only where the continuation turns."""
        if not self.engine or len(seq) < 2:
            return None
        last = seq[-1]
        if not _fold_candidate(seq[-2], last, self.s.fold_window):
            return None
        from .orbits import MapContext, jacobian_variational

        kwt = {k: v for k, v in self.kw.items() if k in ("rtol", "atol")}
        ctxs = {}

        def ctx(om):
            key = round(om, 12)
            if key not in ctxs:
                ctxs[key] = MapContext.build(self.params, self.model, om, self.control, **kwt)
            return ctxs[key]

        def F(z):
            c = ctx(z[-1])
            y, s = c(z[:-1])
            self.nmaps += 1
            return y - z[:-1], s

        def jac(z):
            x, om = z[:-1], z[-1]
            J = jacobian_variational(ctx(om), x)
            if J is None:
                return None
            d = 1e-6 * om
            fp, s1 = ctx(om + d)(x)
            fm, s2 = ctx(om - d)(x)
            if s1 or s2:
                return None
            return np.column_stack([J - np.eye(len(x)), (fp - fm) / (2 * d)])

        prev = seq[-2]
        z0 = np.append(prev.state, prev.omega)
        z1 = np.append(last.state, last.omega)
        res = arclength(F, z0, z1, ds=min(np.linalg.norm(z1 - z0), 4 * self.s.step_min),
                        max_steps=80, tol=1e-9, jac=jac)
        if not res.folds:
            return None
        f = res.folds[0]
        # the turning point is itself a solved orbit, beyond both points with opposite
        # tangents (an extremum of omega along the curve): it bounds the bracket
        lo, hi = min(f["lam"], *f["bracket"]), max(f["lam"], *f["bracket"])
        return Edge("fold", f["lam"], (lo, hi),
                    evidence={"mu_last": _dominant(last), "points": len(res.points),
                              "turn": f["lam"]},
                    precision=hi - lo)

    # ------------------------------------------------------------ stability edges
    def _solve_between(self, om, a, b):
        """One solve at ``om`` from the interpolated state, with the nearer side's
        Jacobian as the chord matrix (a failure is narrowed from each side, see
        :meth:`locate_edge`, rather than retried here)."""
        near = a if abs(om - a.omega) <= abs(om - b.omega) else b
        guess = a.state + (b.state - a.state) * (om - a.omega) / (b.omega - a.omega)
        return self._call(om, "bisection", guess=guess, _jacobian=near.jacobian,
                          _rate=_rate(near))

    def _crossing(self, a, b):
        """Where max|mu| = 1 between ``a`` (above) and ``b`` (below), by interpolation.

        A quadratic through the bracket's ends and the accepted orbit nearest
        to them (the multiplier curve is smooth along a branch), its root in
        the bracket; the secant of the two ends when the quadratic has none.
        """
        lo, hi = b.omega, a.omega
        fa, fb = a.max_multiplier - 1.0, b.max_multiplier - 1.0
        sec = hi + fa * (lo - hi) / (fb - fa) if fb != fa else 0.5 * (lo + hi)
        mid = 0.5 * (lo + hi)
        third = [r for r in self.acc if abs(r.omega - lo) > 1e-12 and abs(r.omega - hi) > 1e-12
                 and math.isfinite(r.max_multiplier)]
        if not third:
            return sec
        c = min(third, key=lambda r: abs(r.omega - mid))
        w = np.array([hi, lo, c.omega])
        f = np.array([fa, fb, c.max_multiplier - 1.0])
        # Newton form: f = f0 + d1 (w - w0) + d2 (w - w0)(w - w1)
        d1 = (f[1] - f[0]) / (w[1] - w[0])
        d2 = ((f[2] - f[1]) / (w[2] - w[1]) - d1) / (w[2] - w[0])
        # as a polynomial in u = w - w0: d2 u^2 + (d1 - d2 (w1 - w0)) u + f0
        A, B, C = d2, d1 - d2 * (w[1] - w[0]), f[0]
        if abs(A) < 1e-14 * max(abs(B), 1e-300):
            return sec
        disc = B * B - 4 * A * C
        if disc < 0:
            return sec
        q = -0.5 * (B + math.copysign(math.sqrt(disc), B))
        roots = [q / A] + ([C / q] if q != 0 else [])
        inside = [hi + u for u in roots if lo < hi + u < hi]
        if not inside:
            return sec
        return min(inside, key=lambda x: abs(x - sec))

    def locate_edge(self, a, b):
        """Narrow a stability change between existing orbits ``a`` (above) and ``b`` (below).

        Each round solves a pair of orbits at +-0.45 resolution around where
        the interpolated multiplier curve crosses 1 (:meth:`_crossing`; the
        midpoint when two rounds have not halved the bracket): a right
        estimate closes the bracket at once, a wrong one leaves an orbit next
        to the crossing for a better one, so a smooth crossing is located in
        two to four solves.

        Where no orbit is found between them (the cycle the stable side
        follows ceases to exist, e.g. where an event margin vanishes and the
        contact sequence changes), each side is narrowed towards the
        failures from its own orbits, and the edge is put where the stable
        side's cycle is lost (:meth:`_lost_edge`).
        """
        res = self.s.resolution
        width_before = math.inf
        k = 0
        fails = []  # frequencies between a and b where no orbit was found
        while abs(a.omega - b.omega) > res and self.nsolves < self.s.max_points:
            inside = [f for f in fails if b.omega < f < a.omega]
            if inside:
                if len(fails) >= MAX_EDGE_FAILURES:
                    break
                hi_f, lo_f = max(inside), min(inside)
                targets = [(0.5 * (a.omega + hi_f), a)] if a.omega - hi_f > res else []
                if lo_f - b.omega > res:
                    targets.append((0.5 * (lo_f + b.omega), b))
                if not targets:
                    break
                for om, side in targets:
                    r = self._call(om, "bisection", guess=side.state, _jacobian=side.jacobian)
                    a, b = self._narrow(r, a, b, fails)
                continue
            k += 1
            lo, hi = b.omega, a.omega
            c = self._crossing(a, b)
            if k > 2 and hi - lo > 0.5 * width_before:  # slow progress: bisect
                c = 0.5 * (lo + hi)
            width_before = hi - lo
            # a pair around the estimate: closes the bracket when it is right, and
            # leaves a point next to the crossing for the next estimate when not
            c = min(max(c, lo + 0.5 * res), hi - 0.5 * res)
            targets = [t for t in (c + 0.45 * res, c - 0.45 * res) if lo < t < hi]
            for om in targets:
                if not (b.omega < om < a.omega):
                    continue
                r = self._solve_between(om, a, b)
                a, b = self._narrow(r, a, b, fails)
                if not r.exists:
                    break
        sta, uns = (a, b) if a.stable else (b, a)
        inside = [f for f in fails if b.omega < f < a.omega]
        if inside:
            return self._lost_edge(a, b, sta, uns, inside), sta
        kind = _kind(uns.multipliers)
        ma, mb = a.max_multiplier, b.max_multiplier
        om = a.omega + (1.0 - ma) * (b.omega - a.omega) / (mb - ma) if mb != ma else a.omega
        om = min(max(om, b.omega), a.omega)
        ev = {"mu_stable": _dominant(sta), "mu_unstable": _dominant(uns),
              "mu_above": _dominant(a), "mu_below": _dominant(b)}
        name = self.vanishing_margin(sta, [])
        if name is not None and sta.margins[name].value > EDGE_GRAZING_REL * self.scales.get(name, 1.0):
            name = None
        if name is not None:
            # the multiplier leaves the unit circle where an event margin vanishes (within
            # the bracket's width): the edge is that grazing, whichever multiplier the
            # last unstable orbit shows
            ev.update(margin_last=sta.margins[name].value, margin_unit=sta.margins[name].unit)
            return Edge(_margin_kind(name), om, (b.omega, a.omega), event=name, evidence=ev,
                        precision=a.omega - b.omega), sta
        return Edge(kind, om, (b.omega, a.omega), evidence=ev,
                    precision=a.omega - b.omega), sta

    def _narrow(self, r, a, b, fails):
        """The bracket ``(a, b)`` after probe ``r``: ``r`` replaces the side whose
        stability it shares; a failed probe is recorded in ``fails`` instead."""
        if not r.exists:
            self.rows.append(_row(r, "bisection", False))
            fails.append(r.omega)
            return a, b
        self.accept(r, "bisection")
        return (r, b) if r.stable == a.stable else (a, r)

    def _lost_edge(self, a, b, sta, uns, fails):
        """Edge where the stable side's cycle is lost: no orbit was found at ``fails``.

        The stable cycle is followed to within the resolution of the nearest
        failure; the edge lies between them. Named ``grazing`` by the margin
        that vanishes at the stable side's last orbit (the contact sequence
        changes there), else by the unstable side's dominant multiplier.
        """
        near = max(fails) if sta is a else min(fails)
        lo, hi = sorted((near, sta.omega))
        name = self.vanishing_margin(sta, [])
        ev = {"mu_stable": _dominant(sta), "mu_unstable": _dominant(uns),
              "mu_above": _dominant(a), "mu_below": _dominant(b),
              "no_orbit_found": sorted(fails), "other_side": uns.omega}
        if name is not None:
            ev.update(margin_last=sta.margins[name].value, margin_unit=sta.margins[name].unit)
            return Edge(_margin_kind(name), 0.5 * (lo + hi), (lo, hi), event=name, evidence=ev,
                        precision=hi - lo)
        return Edge(_kind(uns.multipliers), 0.5 * (lo + hi), (lo, hi), evidence=ev,
                    precision=hi - lo)

    def resolution(self, pts):
        """The resolution ratio of each step between the orbits ``pts`` (top down), see
        :func:`frontal.analysis.continuation.resolution_ratios`."""
        names = sorted({n for r in pts if r.margins for n in r.margins})
        v = np.array([[r.max_multiplier] + [r.margins[n].value if r.margins and n in r.margins
                                            else math.nan for n in names] for r in pts])
        return resolution_ratios([r.omega for r in pts], v, [1.0] + [0.0] * len(names))

    def refine(self):
        """Halve every step of the sampled branch that is coarser than its curves.

        A step whose resolution ratio exceeds 1 gets an orbit at its middle
        (from the cubic through the two orbits on each side), and the ratios
        are recomputed, until every step is resolved or narrower than
        :data:`REFINE_FLOOR` times ``step`` (or :data:`MAX_REFINE` solves). Where
        the middle has no orbit (a gap in the branch), the quarter points are
        tried instead, and that step is not split again.
        Stability changes that the finer sampling reveals are located as usual.
        """
        floor = 2 * REFINE_FLOOR * self.s.step
        tried = set()
        n = 0
        while n < MAX_REFINE:
            pts = sorted(self.acc, key=lambda r: -r.omega)
            q = self.resolution(pts)
            todo = [i for i in range(1, len(pts)) if q[i] > 1.0
                    and pts[i - 1].omega - pts[i].omega > floor * 0.9999
                    and (pts[i - 1].omega, pts[i].omega) not in tried]
            if not todo:
                break
            for i in todo:
                a, b = pts[i - 1], pts[i]
                tried.add((a.omega, b.omega))
                nodes = pts[max(0, i - 2):i + 2]
                # the middle; where it has no orbit, the quarter points (from each side)
                for f in (0.5, 0.25, 0.75):
                    if n >= MAX_REFINE:
                        return
                    om = a.omega + f * (b.omega - a.omega)
                    guess = extrapolate([r.omega for r in nodes], [r.state for r in nodes], om)
                    side = a if f <= 0.5 else b
                    r = self._call(om, "refine", guess=guess, _jacobian=side.jacobian,
                                   _rate=_rate(side))
                    n += 1
                    if r.exists:
                        self.accept(r, "refine")
                    else:
                        self.rows.append(_row(r, "refine", False))
                    if f == 0.5 and r.exists:
                        break

    def run(self):
        top = self.first_orbit()
        if top is None:
            return None, []
        top_end = None
        if top.omega < self.s.omega_max - 1e-9:
            top_end = self.walk([top], +1)  # where the branch begins, above the start
        end = self.walk([top], -1)
        if self.refine_steps:
            self.refine()
        pts = sorted(self.acc, key=lambda r: -r.omega)
        changes = [(pts[i], pts[i + 1]) for i in range(len(pts) - 1)
                   if pts[i].stable != pts[i + 1].stable]
        edges = {}
        for a, b in changes:
            e, sta = self.locate_edge(a, b)
            edges[(a.omega, b.omega)] = (e, sta)
        pts = sorted(self.acc, key=lambda r: -r.omega)
        # bands: maximal runs of stable orbits
        bands = []
        i = 0
        top_edge = top_end or Edge("scan_limit", self.s.omega_max,
                                   (pts[0].omega, self.s.omega_max), precision=0.0)
        specials = [e for e, _ in edges.values()] + ([top_end] if top_end else [])
        while i < len(pts):
            if not pts[i].stable:
                i += 1
                continue
            j = i
            while j + 1 < len(pts) and pts[j + 1].stable and \
                    self._hop_between(pts[j], pts[j + 1]) is None:
                j += 1
            hi, lo = pts[i], pts[j]
            upper = top_edge if i == 0 else (self._hop_between(pts[i - 1], hi)
                                             or self._edge_between(edges, pts[i - 1], hi))
            lower = end if j == len(pts) - 1 else (self._hop_between(lo, pts[j + 1])
                                                   or self._edge_between(edges, lo, pts[j + 1]))
            bands.append(Band(lower=lower, upper=upper, low_orbit=lo, high_orbit=hi))
            i = j + 1
        specials += [e for e, a, b in self.hops if a.stable and b.stable]
        self.special = sorted(specials + [end], key=lambda e: -e.omega)
        return end, bands

    def _hop_between(self, a, b):
        """The grazing edge the walk hopped across between neighbouring orbits ``a`` and
        ``b`` when both are stable (two bands with a gap without an orbit between), else
        ``None`` (a stability change there is located as any other)."""
        if not (a.stable and b.stable):
            return None
        for e, x, y in self.hops:
            if {id(x), id(y)} == {id(a), id(b)}:
                return e
        return None

    @staticmethod
    def _edge_between(edges, a, b):
        # the bisection points are in the sorted list: the edge whose bracket
        # holds this neighbouring pair, or lies between them (an edge where the
        # stable cycle is lost is bracketed by its last orbit and a failure)
        lo, hi = min(a.omega, b.omega), max(a.omega, b.omega)
        for (oa, ob), (e, _) in edges.items():
            holds = e.bracket[0] <= lo + 1e-12 and e.bracket[1] >= hi - 1e-12
            within = e.bracket[0] >= lo - 1e-12 and e.bracket[1] <= hi + 1e-12
            if holds or within:
                return e
        kind = _kind((b if not b.stable else a).multipliers)
        return Edge(kind, 0.5 * (a.omega + b.omega), (b.omega, a.omega),
                    precision=a.omega - b.omega)


def branch_resolution(branch: pd.DataFrame) -> pd.Series:
    """How well a search's sampled branch resolves its curves, step by step.

    ``branch``: a :attr:`MinFrequencyResult.branch` table. For each accepted
    orbit (top down) the resolution ratio of the step from the accepted orbit
    above it, over the largest multiplier modulus and the event margins
    (:func:`frontal.analysis.continuation.resolution_ratios`); NaN for the
    other rows. Above 1 the step is coarser than the curves' features.
    """
    out = pd.Series(np.nan, index=branch.index, name="resolution")
    if not len(branch):
        return out
    b = branch[branch.accepted & branch.status.eq(st.OK)].sort_values("omega", ascending=False)
    cols = ["max_multiplier"] + [c for c in b.columns if c.startswith("margin_")]
    out[b.index] = resolution_ratios(b.omega.to_numpy(float), b[cols].to_numpy(float),
                                     [1.0] + [0.0] * (len(cols) - 1))
    return out


def _reason(edge: Edge) -> str:
    if edge is None:
        return "no stable cycle between omega_min and omega_max"
    if edge.kind == "scan_limit":
        return "stable down to omega_min"
    if edge.kind == "solver_failure":
        return "solver failure: no route found the orbit below this frequency"
    return edge.label


def min_stride_frequency(params: ModelParams, model="fixed_hip", control=None,
                         omega_max=None, omega_min=None, step=None, resolution=0.01,
                         rtol=None, atol=None, orbit_fn=None, rule="lowest", step_min=None,
                         max_points=3000, max_step=None, refine=False,
                         width=None) -> MinFrequencyResult:
    """Minimum stride frequency omega_s,min for a stable symmetric cycle.

    Parameters
    ----------
    params : ModelParams
    model : str
        ``"fixed_hip"``, ``"fixed_ankle"`` or ``"extended"``.
    control : dict, optional
        Active stance control gains (see :func:`frontal.periodic_orbit`).
    omega_max : float, optional
        Where the downward continuation starts (rad/s); default
        :func:`default_omega_max`.
    omega_min : float, optional
        Where it stops (rad/s); default 0.2 x omega_max.
    step : float, optional
        Continuation step (rad/s) where the largest multiplier is near 1;
        default omega_max / 60.
    max_step : float, optional
        Largest continuation step (rad/s), taken where the largest
        multiplier is far from 1 against its change per step (see
        :func:`frontal.analysis.continuation.multiplier_step`); default
        ``step`` (a fixed-step walk). Larger values save orbit solves but can
        miss a band narrower than the step whose multiplier curve rises
        sharply from far below 1 (the extended benchmark has one, 0.08 rad/s wide).
    refine : bool
        Halve every step of the sampled branch that is coarser than the
        branch's curves (its resolution ratio exceeds 1, see
        :attr:`MinFrequencyResult.unresolved`) down to ``step / 8``, before the
        stability edges are located: slower, and a band narrower than
        ``step`` that the walk stepped over is found where the curves show it.
    resolution : float
        Width to which stability edges are bracketed (rad/s), default 0.01.
    width : float, optional
        The narrowest stable band or unstable gap to find (rad/s): the shortest
        step where the largest multiplier or a margin nears its threshold;
        default ``4 x resolution``, at most ``step`` (see
        :attr:`MinFrequencyResult.width`).
    step_min : float, optional
        Step floor (rad/s) to which a branch end is located; default
        ``resolution / 8``.
    rule : {"lowest", "first"}
        omega_s,min from the lowest stable band (default) or the first band
        met on the way down.
    orbit_fn : callable, optional
        Orbit solver with the signature of :func:`frontal.periodic_orbit`
        (default); :mod:`frontal.analysis.reference` passes its SciPy route here.
    max_points : int
        Cap on the number of orbit solves.

    Returns
    -------
    MinFrequencyResult
    """
    opts = validation.check_search(params, model, control=control, omega_max=omega_max,
                                   omega_min=omega_min, step=step, resolution=resolution,
                                   rtol=rtol, atol=atol, rule=rule, step_min=step_min,
                                   max_points=max_points, max_step=max_step, refine=refine)
    model = get_model(model)
    # validated, with the defaults filled in (omega_max, 0.2 omega_max, omega_max / 60)
    omega_max, omega_min, step, resolution = (opts[k] for k in ("omega_max", "omega_min",
                                                                "step", "resolution"))
    step_min = min(resolution / 8, step) if step_min is None else float(step_min)
    max_step = opts.get("max_step", step)
    width = 4 * float(resolution) if width is None else \
        validation.number("width", width, 0, None, lo_open=True)
    settings = ContinuationSettings(omega_max=omega_max, omega_min=omega_min, step=step,
                                    step_min=step_min, resolution=float(resolution), rule=rule,
                                    max_points=int(max_points), max_step=float(max_step),
                                    width=width)
    kw = {"control": control, "describe_orbit": False}
    if rtol is not None:
        kw["rtol"] = rtol
    if atol is not None:
        kw["atol"] = atol
    br = _Branch(params, model, control, settings, kw, orbit_fn)
    br.refine_steps = refine
    end, bands = br.run()
    branch = pd.DataFrame(br.rows)
    if len(branch):
        branch = branch.sort_values("omega", ascending=False, ignore_index=True)
    scope = {"omega_min_scan": omega_min, "resolution": float(resolution),
             "width": settings.gap_width, "step": step, "max_step": float(max_step),
             "lowest_scanned": float(branch.omega.min()) if len(branch) else math.nan}
    first = bands[0] if bands else None
    lowest = bands[-1] if bands else None
    chosen = lowest if rule == "lowest" else first
    if chosen is None:
        return MinFrequencyResult(model.name, params, math.nan, (math.nan, math.nan), "none",
                                  _reason(None), None, math.nan, omega_max, branch, control,
                                  br.nmaps, None, [], br.special, rule, math.nan, math.nan,
                                  end, **scope)
    hi = chosen.low_orbit
    e = chosen.lower
    bracket = (e.bracket[0], hi.omega) if e.kind != "scan_limit" else (omega_min, hi.omega)
    upper = math.nan if chosen.upper.kind == "scan_limit" else chosen.upper.omega
    if hi.exists and hi.margins is not None:  # durations and step width for the edge orbit
        from .orbits import MapContext, describe

        ctx = MapContext.build(params, model, hi.omega, control,
                               **{k: v for k, v in kw.items() if k in ("rtol", "atol")})
        hi.durations, hi.step_width = describe(ctx, hi.state)
    return MinFrequencyResult(model.name, params, chosen.omega_low, bracket,
                              CROSSING[e.kind], _reason(e), hi, upper, omega_max, branch,
                              control, br.nmaps, e, bands, br.special, rule,
                              first.omega_low, lowest.omega_low, end, **scope)


FOLLOW_MAX_POINTS = 300
"""Cap on the orbit solves of one :func:`follow_to` (a cold start's continuation)."""

FOLLOW_MAX_STARTS = 6
"""Cold starts :func:`follow_to` tries for its first orbit, the first of them the search's own
start at the top of its scan (so a failing cold start stays cheap)."""


def follow_to(params: ModelParams, model, omega: float, control=None, rtol=None, atol=None):
    """The followed branch's cycle at ``omega``, by the search's own continuation.

    The branch :func:`min_stride_frequency` follows (same start, at the top of the
    default scan, and same steps) is walked from its first orbit to ``omega``.
    Returns ``(orbit, end, start)``: the orbit at ``omega`` (``None`` when the
    branch ends first), the :class:`Edge` that ended the walk there, and the
    frequency the walk started from (``nan`` when no start converged).
    :func:`frontal.periodic_orbit` calls this when its default start finds no cycle.
    """
    model = get_model(model)
    omega = float(omega)
    top_default = default_omega_max(params)
    step = top_default / 60
    # starts are tried only between omega and the top of the default scan
    hi = max(top_default, omega)
    lo = min(omega, top_default - step)
    base = ContinuationSettings(omega_max=hi, omega_min=lo, step=step,
                                step_min=min(0.01 / 8, step), max_points=FOLLOW_MAX_POINTS)
    kw = {"control": control, "describe_orbit": False}
    if rtol is not None:
        kw["rtol"] = rtol
    if atol is not None:
        kw["atol"] = atol
    br = _Branch(params, model, control, base, kw, None)
    top = br.first_orbit(max_starts=FOLLOW_MAX_STARTS)
    if top is None:
        return None, None, math.nan
    if abs(top.omega - omega) <= 1e-12:
        return top, None, top.omega
    import dataclasses

    if top.omega > omega:
        br.s = dataclasses.replace(base, omega_min=omega)
        end = br.walk([top], -1)
    else:
        br.s = dataclasses.replace(base, omega_max=omega)
        end = br.walk([top], +1)
    hit = [r for r in br.acc if abs(r.omega - omega) <= 1e-9]
    return (hit[-1] if hit else None), end, top.omega


def has_stable_cycle(params: ModelParams, model="fixed_hip", control=None, omega_max=None,
                     omega_min=None, step=None, rtol=None, atol=None, orbit_fn=None,
                     **_ignored) -> bool:
    """Whether the followed branch has a stable cycle anywhere in the scan.

    The same continuation as :func:`min_stride_frequency`, stopped at the first
    stable orbit (no edges are located).
    """
    model = get_model(model)
    omega_max = default_omega_max(params) if omega_max is None else float(omega_max)
    omega_min = 0.2 * omega_max if omega_min is None else float(omega_min)
    step = omega_max / 60 if step is None else float(step)
    settings = ContinuationSettings(omega_max=omega_max, omega_min=omega_min, step=step,
                                    step_min=min(0.01 / 8, step))
    kw = {"control": control, "describe_orbit": False}
    if rtol is not None:
        kw["rtol"] = rtol
    if atol is not None:
        kw["atol"] = atol
    br = _Branch(params, model, control, settings, kw, orbit_fn, until_stable=True)
    top = br.first_orbit()
    if top is None:
        return False
    if top.stable:
        return True
    br.walk([top], -1)
    if any(r.stable for r in br.acc):
        return True
    if top.omega < omega_max - 1e-9:
        br.walk([top], +1)
    return any(r.stable for r in br.acc)


def min_hip_width(params: ModelParams, model="fixed_hip", lo=0.01, hi=None, resolution=1e-3,
                  **kw) -> float:
    """Smallest hip width (m) at which a stable cycle exists at some stride frequency.

    Bisection on ``hip_width`` between ``lo`` and ``hi`` (default: 2 x the
    current width) with :func:`has_stable_cycle` as the test. Assumes one
    threshold in between (paper §"Effect of hip width"); returns ``nan`` if
    ``hi`` has no stable cycle, ``lo`` if ``lo`` already has one (probed only
    when every bisection probe was stable).
    """
    validation.model_params(params)
    kw = validation.search_kwargs("min_hip_width()", kw)
    hi = 2 * params.hip_width if hi is None else validation.number("hi", hi, 0, None, lo_open=True)
    lo = validation.number("lo", lo, 0, hi, lo_open=True, hi_open=True)
    # a bisection that the floats can finish: at least 1e-9 of the bracket's top
    resolution = validation.number("resolution", resolution, validation.MIN_RELATIVE_RESOLUTION * hi,
                                   hi - lo)
    if not has_stable_cycle(params.replace(hip_width=hi), model, **kw):
        return math.nan
    lo0 = lo
    lo_known_unstable = False
    while hi - lo > resolution:
        mid = 0.5 * (lo + hi)
        if has_stable_cycle(params.replace(hip_width=mid), model, **kw):
            hi = mid
        else:
            lo, lo_known_unstable = mid, True
    # lo itself is probed only when every probe was stable (with one threshold in
    # between, an unstable probe means lo is unstable too): the same answer as
    # probing it first, without the walk of a whole branch that has no stable cycle
    if not lo_known_unstable and has_stable_cycle(params.replace(hip_width=lo0), model, **kw):
        return lo0
    return hi
