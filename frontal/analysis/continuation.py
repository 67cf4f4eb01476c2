"""Continuation vocabulary: settings, named edges, bands, pseudo-arclength.

A followed branch of cycles is a table of accepted steps plus a list of
special points. Every special point is an :class:`Edge` named by what
happens there (the modelling conventions' vocabulary, cf. AUTO's point types):

============== ===============================================================
``flip``       a real multiplier leaves the unit circle through -1
``fold``       a real multiplier through +1: the branch turns back
``torus``      a complex pair leaves the unit circle
``grazing``    the branch ends because an event margin reaches zero (e.g. the
               stance-leg force at touchdown falls to 0: below, flight)
``fall``       the branch ends because the tilt margin reaches zero
``scan_limit`` the end of the scanned frequency range
``solver_failure`` every route was tried and none found the orbit (carries
               the residual history); not a property of the model
============== ===============================================================

The kind of a stability edge is decided from what changed across its bracket
(the dominant multiplier on the unstable side), never from one side alone.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

EDGE_KINDS = ("flip", "fold", "torus", "grazing", "fall", "scan_limit", "solver_failure")
LONG_NAMES = {
    "flip": "a multiplier through -1 (flip, period doubling)",
    "fold": "a real multiplier through +1 (fold)",
    "torus": "a complex pair leaves the unit circle (torus)",
    "grazing": "an event margin reaches zero (grazing)",
    "fall": "the tilt reaches the fall limit",
    "scan_limit": "end of the scanned range",
    "solver_failure": "no route found the orbit (solver failure)",
}
MULTIPLIER_KINDS = ("flip", "fold", "torus")
BRANCH_END_KINDS = ("grazing", "fall", "fold", "scan_limit", "solver_failure")


@dataclass(frozen=True)
class ContinuationSettings:
    """Validated settings of a continuation in stride frequency.

    Attributes
    ----------
    omega_max, omega_min : float
        Scanned range (rad/s); the continuation runs downwards from ``omega_max``.
    step : float
        Continuation step (rad/s) wherever the largest multiplier is near 1.
    max_step : float or None
        Largest step (rad/s), taken only where the largest multiplier's
        distance from 1 is large against its change per step (see
        :func:`multiplier_step`); ``None`` means ``step`` (a fixed-step walk).
    step_min : float
        Step floor (rad/s): a branch end is located to this width; far below
        ``resolution`` by default (``resolution / 8``).
    resolution : float
        Width to which stability edges are bracketed (rad/s).
    rule : {"lowest", "first"}
        omega_s,min is the lower edge of the lowest stable band (default) or of
        the first band met on the way down (the earlier baseline).
    max_points : int
        Cap on orbit solves, so no search can run away.
    fold_window : float
        |mu - 1| below which a failing step is retried by pseudo-arclength (so is
        one whose real multiplier moved towards +1 over the last step, as it
        does near a fold).
    width : float
        The narrowest stable band or unstable gap the walk is built to find
        (rad/s): where the largest multiplier or an event margin approaches its
        threshold, the steps shrink (:func:`curve_step`) but never below
        ``min(width, step)``.
    """

    omega_max: float
    omega_min: float
    step: float
    step_min: float
    resolution: float = 0.01
    rule: str = "lowest"
    max_points: int = 3000
    fold_window: float = 0.2
    max_step: float | None = None
    width: float = 0.04

    @property
    def gap_width(self) -> float:
        """The shortest step the walk takes where a curve nears its threshold (rad/s)."""
        return min(self.width, self.step)

    def __post_init__(self):
        for name in ("omega_max", "omega_min", "step", "step_min", "resolution", "fold_window",
                     "width"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ValueError(f"{name} must be a finite number > 0, got {v!r}")
        if not self.omega_min < self.omega_max:
            raise ValueError(f"need 0 < omega_min < omega_max, got {self.omega_min!r}, "
                             f"{self.omega_max!r}")
        if self.max_step is not None:
            v = self.max_step
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= self.step):
                raise ValueError(f"max_step must be a finite number >= step ({self.step!r}), "
                                 f"got {v!r}")
        if self.step_min > self.step:
            raise ValueError(f"step_min must be <= step, got {self.step_min!r} > {self.step!r}")
        if self.step_min > self.width:
            raise ValueError(f"width must be >= step_min ({self.step_min!r}), got {self.width!r}")
        if self.step_min > self.resolution:
            raise ValueError(f"step_min must be <= resolution ({self.resolution!r}), "
                             f"got {self.step_min!r}")
        if self.rule not in ("lowest", "first"):
            raise ValueError(f"rule must be 'lowest' or 'first', got {self.rule!r}")
        if not (isinstance(self.max_points, int) and self.max_points >= 10):
            raise ValueError(f"max_points must be an integer >= 10, got {self.max_points!r}")


STEP_SAFETY = 0.25
"""A step may change the largest multiplier by at most this fraction of its distance from 1."""


def curve_step(omegas, values, threshold=0.0) -> float:
    """Largest step over which a sampled curve cannot cover :data:`STEP_SAFETY` of its
    distance from ``threshold`` (rad/s; ``inf`` for a flat curve).

    ``omegas``, ``values``: the last accepted orbits of a walk (at least two, most
    recent last). The change over a step h is predicted from the slope of the last
    two orbits plus the curvature seen over the last three:
    slope h + curv h^2 / 2 <= STEP_SAFETY |v - threshold|. ``nan`` when the curve
    is missing at the last two orbits.
    """
    w1, w0 = omegas[-1], omegas[-2]
    v1, v0 = values[-1] - threshold, values[-2] - threshold
    if not (math.isfinite(v1) and math.isfinite(v0)) or w1 == w0:
        return math.nan
    slope = abs((v1 - v0) / (w1 - w0))
    curv = 0.0
    if len(omegas) >= 3 and math.isfinite(values[-3]) and omegas[-3] != w0:
        s1 = (v1 - v0) / (w1 - w0)
        s0 = (v0 - (values[-3] - threshold)) / (w0 - omegas[-3])
        curv = abs(s1 - s0) / abs(0.5 * (w1 - omegas[-3]))
    budget = STEP_SAFETY * abs(v1)
    if curv > 0:
        return (-slope + math.sqrt(slope * slope + 2.0 * curv * budget)) / curv
    return budget / slope if slope > 0 else math.inf


def multiplier_step(omegas, mus, settings: "ContinuationSettings") -> float:
    """Largest next step allowed by the largest-multiplier curve m(omega) = max|mu|.

    ``omegas``, ``mus``: the last accepted orbits of a walk (at least two,
    most recent last). The step is :func:`curve_step` for m against 1: as long
    as the change of m predicted over the step (linear, plus the curvature seen
    over the last three orbits) stays below :data:`STEP_SAFETY` times m's
    distance from 1, a crossing of 1 (and with it a narrow stable or unstable
    band) cannot hide between two orbits unless m bends much more sharply than
    anywhere seen before. It is at most ``settings.step`` (``settings.max_step``
    when given: far from 1 the steps grow) and at least ``settings.gap_width``
    (near 1, where m approaches it fast, the steps shrink to that width). With
    too little history, the step is ``settings.step``.
    """
    s = settings
    if len(omegas) < 2:
        return s.step
    top = s.max_step if s.max_step is not None and s.max_step > s.step else s.step
    h = curve_step(omegas, mus, 1.0)
    if math.isnan(h):
        return s.step
    return min(max(h, s.gap_width), top)


def extrapolate(omegas, values, om):
    """The polynomial through ``(omegas[i], values[i])`` (arrays or floats), evaluated at ``om``
    (Newton's divided differences, most recent point first)."""
    w = list(omegas)[::-1]
    coef = list(values)[::-1]
    for k in range(1, len(w)):
        for i in range(len(w) - 1, k - 1, -1):
            coef[i] = (coef[i] - coef[i - 1]) / (w[i] - w[i - k])
    x = coef[-1]
    for i in range(len(w) - 2, -1, -1):
        x = coef[i] + (om - w[i]) * x
    return x


RESOLUTION_SAFETY = 0.25
"""A sampled curve counts as resolved at an orbit when the quadratic through orbits before it
predicts it within this fraction of its distance from its threshold."""


def _nodes(w, i, k, step):
    """Three orbits on one side of the step (i - 1, i) of the ordered ``w`` for predicting
    its end ``k`` (``i`` from above with ``step`` -1, ``i - 1`` from below with +1): the
    neighbour of the other end, then each next one at least half the step beyond the
    last taken, so the quadratic never extrapolates further than about twice its
    spacing. ``None`` if the branch ends first."""
    gap = 0.5 * abs(w[i] - w[i - 1])
    out = [k + step]
    j = k + 2 * step
    while 0 <= j < len(w) and len(out) < 3:
        if abs(w[j] - w[out[-1]]) >= gap:
            out.append(j)
        j += step
    return out if len(out) == 3 else None


def critical_bump(a, b):
    """The smallest bump that makes a curve cross its threshold twice between two orbits.

    ``a``, ``b``: the curve's offsets from its threshold at the two ends. With
    the curve the chord between them plus a parabolic bump of height E
    towards the threshold, E s (1 - s) 4 at the fraction s of the step, two
    crossings appear when E exceeds ((sqrt|a| + sqrt|b|) / 2)^2 for ends on
    one side (|a| for equal ends, |b| / 4 when ``a`` is 0: a step starting at a
    crossing still needs a bump a quarter of the way to the other end). For
    ends on opposite sides (one crossing, located between them) it is the
    larger offset: the bump that could add two more.
    """
    a = np.abs(a) * np.sign(a * b)
    aa, bb = np.abs(a), np.abs(b)
    return np.where(a >= 0, 0.25 * (np.sqrt(aa) + np.sqrt(bb)) ** 2, np.maximum(aa, bb))


def _quadratic_at(w, v, nodes, k):
    """Each row of ``nodes`` (m, 3): the quadratic through those orbits of ``(w, v)``
    evaluated at orbit ``k[row]`` (Lagrange form, vectorised)."""
    x = w[k]
    a, b, c = (w[nodes[:, j]] for j in range(3))
    la = (x - b) * (x - c) / ((a - b) * (a - c))
    lb = (x - a) * (x - c) / ((b - a) * (b - c))
    lc = (x - a) * (x - b) / ((c - a) * (c - b))
    return (la[:, None] * v[nodes[:, 0]] + lb[:, None] * v[nodes[:, 1]]
            + lc[:, None] * v[nodes[:, 2]])


def resolution_ratios(omegas, values, thresholds):
    """How well a sampled branch resolves the curves that decide what it shows.

    ``omegas`` (n,): the orbits in order along the branch (top down);
    ``values`` (n, k): curves sampled there (NaN where one is missing);
    ``thresholds`` (k,): where each switches (1 for a multiplier modulus, 0 for
    an event margin). For the step from orbit i-1 to orbit i, each end is
    predicted, curve by curve, by the quadratic through three orbits beyond the
    other end (:func:`_nodes`): i from the orbits above i-1, and i-1 from those
    below i. A prediction's ratio is its largest error over
    :data:`RESOLUTION_SAFETY` times the smallest bump that would make the
    curve cross its threshold twice within the step (:func:`critical_bump`;
    the prediction error stands for the bump that the step's sampling cannot
    see). The step's ratio is the smaller of the two sides': a side
    whose orbits lie across a kink of max|mu| (where another multiplier takes
    over, as at a stability edge) predicts badly though the step itself may
    be smooth.

    A ratio at most 1 means that the step resolves the curves: seen from
    either side, none bends between two orbits by as much as a fraction of its
    distance from switching, so a band or an event cannot hide between them
    unless it is much narrower than anything the orbits show. Above 1 the
    sampling is coarser than the curves' features there, and something
    narrower than the step may be missed. Returns an (n,) array (entry i for
    the step from i-1 to i), NaN where neither side has three orbits or no
    curve can be compared.
    """
    w = np.asarray(omegas, float)
    v = np.asarray(values, float).reshape(len(w), -1)
    thr = np.asarray(thresholds, float)
    out = np.full(len(w), np.nan)
    rows, ks, nodes = [], [], []
    for i in range(1, len(w)):
        if w[i] == w[i - 1]:
            continue
        for k, step in ((i, -1), (i - 1, +1)):
            nd = _nodes(w, i, k, step)
            if nd is not None:
                rows.append(i)
                ks.append(k)
                nodes.append(nd)
    if not rows:
        return out
    rows, ks, nodes = np.array(rows), np.array(ks), np.array(nodes)
    pred = _quadratic_at(w, v, nodes, ks)
    E = critical_bump(v[rows - 1] - thr, v[rows] - thr)
    with np.errstate(divide="ignore", invalid="ignore"):
        # a curve on its threshold at both ends (a double support that lasts no
        # time) says nothing about the step
        q = np.where(E > 0, np.abs(v[ks] - pred) / (RESOLUTION_SAFETY * E), np.nan)
    side = np.where(np.all(np.isnan(q), axis=1), np.nan,
                    np.max(np.where(np.isnan(q), -np.inf, q), axis=1))
    for i, x in zip(rows, side):  # the better-conditioned side of each step
        if not math.isnan(x):
            out[i] = x if math.isnan(out[i]) else min(out[i], x)
    return out


@dataclass
class Edge:
    """A special point of a branch: where a stable band starts or ends, and why.

    Attributes
    ----------
    kind : str
        One of :data:`EDGE_KINDS`.
    omega : float
        Best estimate of where it happens (rad/s): the crossing of max|mu| = 1
        interpolated in the bracket, the zero of the vanishing margin, or the
        turning point of a fold.
    bracket : (float, float)
        (lower, upper) frequencies of the two solves around it (rad/s).
    event : str or None
        For ``grazing``/``fall``: the name of the margin that vanishes
        (:mod:`frontal.analysis.margins`), e.g. ``"stance_force_touchdown"``.
    evidence : dict
        Both sides of the bracket: dominant multipliers (``mu_above``,
        ``mu_below``) or the margin's values (``margin_above``, ...).
    precision : float
        Width of the bracket (rad/s).
    history : list
        For ``solver_failure``: the residual histories of every route tried.
    """

    kind: str
    omega: float
    bracket: tuple = (math.nan, math.nan)
    event: str | None = None
    evidence: dict = field(default_factory=dict)
    precision: float = math.nan
    history: list = field(default_factory=list)

    def __post_init__(self):
        if self.kind not in EDGE_KINDS:
            raise ValueError(f"edge kind must be one of {EDGE_KINDS}, got {self.kind!r}")

    @property
    def value(self) -> float:
        """The evidence in one number: the critical multiplier's modulus on the unstable
        side, or the vanishing margin's value at the last orbit before the edge."""
        keys = ("margin_last", "mu_unstable") if self.kind in ("grazing", "fall") else (
            "mu_unstable", "margin_last")
        for k in keys:
            if k in self.evidence:
                v = self.evidence[k]
                return float(abs(v)) if k.startswith("mu") else float(v)
        return math.nan

    @property
    def label(self) -> str:
        if self.kind in ("grazing", "fall") and self.event:
            from .margins import BY_NAME

            spec = BY_NAME.get(self.event)
            what = spec.label if spec else self.event
            return f"{self.kind}: {what} reaches 0"
        return LONG_NAMES[self.kind]

    def to_dict(self, prefix="edge_") -> dict:
        return {f"{prefix}kind": self.kind, f"{prefix}event": self.event or "",
                f"{prefix}omega": self.omega, f"{prefix}value": self.value,
                f"{prefix}precision": self.precision}

    def __repr__(self):
        ev = f", event={self.event}" if self.event else ""
        return (f"Edge({self.kind}, omega={self.omega:.4f} rad/s{ev}, "
                f"bracket=[{self.bracket[0]:.4f}, {self.bracket[1]:.4f}], value={self.value:.4g})")


LOCATED_KINDS = ("flip", "fold", "torus", "grazing", "fall")
"""Edge kinds that are located between two solves (``omega`` inside the bracket)."""


def edge_omega(edge: Edge, orbit) -> float:
    """Where a band ends at ``edge`` (rad/s): the located edge, or for an edge that is
    not located (``scan_limit``, ``solver_failure``) the last stable ``orbit`` found."""
    if edge is not None and edge.kind in LOCATED_KINDS and math.isfinite(edge.omega):
        return float(edge.omega)
    return float(orbit.omega)


@dataclass
class Band:
    """A stable interval of the branch: [lower.omega, upper.omega] with both edges.

    ``low_orbit``/``high_orbit`` are the lowest and highest stable orbits found in it;
    ``omega_low``/``omega_high`` are its located edges.
    """

    lower: Edge
    upper: Edge
    low_orbit: object = field(repr=False, default=None)
    high_orbit: object = field(repr=False, default=None)

    @property
    def omega_low(self) -> float:
        """The band's lower edge as located (rad/s, ``lower.omega``); the lowest stable
        orbit found where the edge is not a located one (the end of the scan, a solver
        failure)."""
        return edge_omega(self.lower, self.low_orbit)

    @property
    def omega_high(self) -> float:
        """The band's upper edge as located (rad/s), as :attr:`omega_low`."""
        return edge_omega(self.upper, self.high_orbit)

    def __repr__(self):
        return (f"Band([{self.omega_low:.3f}, {self.omega_high:.3f}] rad/s, "
                f"lower={self.lower.kind}, upper={self.upper.kind})")


# ---------------------------------------------------------------- arclength
@dataclass
class ArclengthResult:
    """Points (columns: state..., parameter) and any folds (turning points in the parameter)."""

    points: np.ndarray
    folds: list
    status: str


def _fd_jac(F, z, h=1e-7):
    f0, s = F(z)
    if s:
        return None
    J = np.empty((f0.size, z.size))
    for i in range(z.size):
        e = np.zeros(z.size)
        e[i] = h * max(1.0, abs(z[i]))
        fp, s1 = F(z + e)
        fm, s2 = F(z - e)
        if s1 or s2:
            return None
        J[:, i] = (fp - fm) / (2 * e[i])
    return J


def arclength(F, z0, z1, ds=None, max_steps=60, tol=1e-10, jac=None, ds_min=None,
              stop_after_fold=3, max_newton=12):
    """Pseudo-arclength continuation of F(z) = 0, z = (x, lambda), from two branch points.

    Parameters
    ----------
    F : callable
        ``F(z) -> (residual (n,), status)``; ``status != 0`` marks a point
        where F is not defined (an event).
    z0, z1 : array_like (n + 1,)
        Two nearby solutions; the continuation goes from ``z0`` past ``z1``.
    ds : float, optional
        Arclength step (default |z1 - z0|), halved on failure down to ``ds_min``.
    jac : callable, optional
        ``jac(z) -> (n, n+1)`` Jacobian of F; default central differences.
    stop_after_fold : int
        Steps to take beyond the first fold (to show the branch turned).

    Returns
    -------
    ArclengthResult
        ``folds`` holds dicts with ``lam`` (the parameter at the turning point,
        from a quadratic through the three points around it), ``z`` and
        ``bracket`` (the parameters of the two points with opposite tangents).
    """
    jac = jac or (lambda z: _fd_jac(F, z))
    z0 = np.asarray(z0, float)
    z = np.asarray(z1, float)
    t = z - z0
    ds = float(np.linalg.norm(t)) if ds is None else float(ds)
    if not ds > 0:
        raise ValueError("z0 and z1 must differ")
    t /= np.linalg.norm(t)
    ds0 = ds
    ds_min = ds * 1e-4 if ds_min is None else ds_min
    pts = [z0.copy(), z.copy()]
    folds = []
    after = None
    status = "max_steps"

    def correct(zs, tt, dss):
        """Newton on [F(z); t.(z - z_pred)] = 0 from z_pred = zs + dss tt."""
        zp = zs + dss * tt
        zn = zp.copy()
        for _it in range(max_newton):
            f, s_ = F(zn)
            if s_:
                return None
            g = np.append(f, tt @ (zn - zp))
            if np.max(np.abs(g)) < tol:
                return zn
            Jz = jac(zn)
            if Jz is None:
                return None
            try:
                zn = zn - np.linalg.solve(np.vstack([Jz, tt]), g)
            except np.linalg.LinAlgError:
                return None
        return None

    def tangent(zn, tt):
        Jz = jac(zn)
        if Jz is None:
            return None
        rhs = np.zeros(zn.size)
        rhs[-1] = 1.0
        try:
            tn = np.linalg.solve(np.vstack([Jz, tt]), rhs)
        except np.linalg.LinAlgError:
            return None
        return tn / np.linalg.norm(tn)

    for _ in range(max_steps):
        zn = correct(z, t, ds)
        if zn is None:
            ds *= 0.5
            if ds < ds_min:
                status = "step_floor"
                break
            continue
        tn = tangent(zn, t)
        if tn is None:
            status = "event"
            break
        if tn[-1] * t[-1] < 0 and after is None:
            # turning point between z and zn: the zero of the tangent's parameter
            # component, by bisection in the arclength step
            a_, b_ = 0.0, ds
            zf, ta = zn, t[-1]
            for _k in range(40):
                m_ = 0.5 * (a_ + b_)
                zm = correct(z, t, m_)
                tm = tangent(zm, t) if zm is not None else None
                if tm is None:
                    break
                zf = zm
                if tm[-1] * ta > 0:
                    a_ = m_
                else:
                    b_ = m_
                if b_ - a_ < 1e-10 * max(1.0, ds):
                    break
            folds.append({"lam": float(zf[-1]), "z": zf.copy(),
                          "bracket": (float(z[-1]), float(zn[-1]))})
            after = 0
        pts.append(zn.copy())
        z, t = zn, tn
        if after is not None:
            after += 1
            if after >= stop_after_fold:
                status = "fold"
                break
        ds = min(ds * 1.5, 4 * ds0)
    return ArclengthResult(np.array(pts), folds, status if not folds else "fold")
