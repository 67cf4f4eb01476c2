"""Simulation over many strides, in the world frame, as a result object."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from ..dynamics import status as st
from ..dynamics import validation
from .orbits import DEFAULT_ATOL, DEFAULT_RTOL, MAX_STEPS, MapContext
from ..dynamics.params import ModelParams

PHASE_NAMES = {0: "single", 1: "double", 2: "single, released foot below h_c"}


@dataclass
class Trajectory:
    """A simulated run.

    Attributes
    ----------
    t : ndarray
        Time (s) from the first Poincare section.
    phase : ndarray of int
        0 single support, 1 double support.
    stance : ndarray of int
        Which physical leg is the stance (trailing) leg: 0 left, 1 right.
    y : ndarray
        State in the stance leg's (canonical) frame, columns ``state_names``.
    points : dict of ndarray
        World-frame positions (n x 2) of ``torso``, ``stance_foot``,
        ``stance_hip``, ``swing_hip``, ``swing_foot`` (x lateral, y up; m).
    forces : ndarray
        (n x 2) stance/trailing and swing/leading leg forces (N).
    events : list of (t, kind)
        ``touchdown``, ``liftoff`` or a failure reason.
    status : int, reason : str
        Why the run ended early (0 / "ok" when it reached the end).
    """

    model: str
    params: ModelParams
    omega: float
    t: np.ndarray
    phase: np.ndarray
    stance: np.ndarray
    y: np.ndarray
    state_names: tuple
    points: dict
    forces: np.ndarray
    events: list
    status: int

    @property
    def reason(self) -> str:
        return st.reason(self.status)

    def to_frame(self) -> pd.DataFrame:
        """One row per recorded instant: time, phase, state, forces, world positions."""
        df = pd.DataFrame(self.y, columns=list(self.state_names))
        df.insert(0, "t", self.t)
        df.insert(1, "phase", [PHASE_NAMES.get(int(k), str(k)) for k in self.phase])
        df.insert(2, "stance_leg", np.where(self.stance == 0, "left", "right"))
        df["F_stance"] = self.forces[:, 0]
        df["F_swing"] = self.forces[:, 1]
        for name, xy in self.points.items():
            df[f"{name}_x"] = xy[:, 0]
            df[f"{name}_y"] = xy[:, 1]
        return df

    def plot(self, fig=None):
        """Torso sway, leg lengths, tilt and leg forces against time."""
        import matplotlib.pyplot as plt

        fig = fig or plt.figure(figsize=(8, 7))
        axs = fig.subplots(4, 1, sharex=True)
        t = self.t
        axs[0].plot(t, self.points["torso"][:, 0], label="torso x")
        axs[0].set_ylabel("torso lateral\nposition $x$ (m)")
        axs[1].plot(t, self.y[:, 0], label="stance leg")
        axs[1].plot(t, self.y[:, 4], label="swing / leading leg")
        axs[1].set_ylabel("leg length (m)")
        axs[1].legend(fontsize=8)
        axs[2].plot(t, np.degrees(self.y[:, 1]))
        tilt = self.state_names[1]
        axs[2].set_ylabel({"theta_a": r"leg tilt $\theta_a$ (deg)",
                           "theta_h": r"pelvis tilt $\theta_h$ (deg)"}.get(tilt, f"{tilt} (deg)"))
        axs[3].plot(t, self.forces[:, 0], label="stance / trailing")
        axs[3].plot(t, self.forces[:, 1], label="leading")
        axs[3].set_ylabel("leg force (N)")
        axs[3].set_xlabel("time (s)")
        axs[3].legend(fontsize=8)
        ds = self.phase == 1
        for ax in axs:
            ax.fill_between(t, 0, 1, where=ds, transform=ax.get_xaxis_transform(),
                            color="0.9", lw=0)
        axs[0].set_title(f"{self.model.replace('_', ' ')} model, $\\omega_s$ = {self.omega:.2f} rad/s "
                         "(grey: double support)")
        fig.tight_layout()
        return fig


def simulate(params: ModelParams, model="fixed_hip", omega: float = 20.0, state=None,
             strides: float = 10, control=None, rtol=DEFAULT_RTOL, atol=DEFAULT_ATOL,
             stop_on_early_touchdown=False) -> Trajectory:
    """Simulate ``strides`` strides from a Poincare-section state.

    Parameters
    ----------
    params : ModelParams
    model : str
    omega : float
        Stride frequency omega_s (rad/s).
    state : array_like, optional
        Section state (single support at mid-swing, left leg in stance);
        default: the model's rough initial state.
    strides : float
        Duration in strides (one stride T = 2 pi / omega_s = two steps), in
        (0, 10000] (:data:`frontal.dynamics.validation.MAX_STRIDES`).
    control : dict, optional
        Active stance control (see :func:`frontal.periodic_orbit`).

    Returns
    -------
    Trajectory
        In the world frame: the left foot starts at x = -w/2 (the pelvis
        centre over x = 0 when upright).
    """
    opts = validation.check_simulate(params, model, omega, state=state, strides=strides,
                                     control=control, rtol=rtol, atol=atol,
                                     stop_on_early_touchdown=stop_on_early_touchdown)
    omega, strides, state = opts["omega"], opts["strides"], opts["state"]
    stop_on_early_touchdown = opts["stop_on_early_touchdown"]
    ctx = MapContext.build(params, model, omega, control, opts["rtol"], opts["atol"])
    m = ctx.model
    x0 = m.initial_state(params, omega, ctx.p) if state is None else state
    t1 = strides * ctx.period
    big = 10**9
    out = ctx.flow(x0, t1=t1, record=True, max_touchdowns=big if not stop_on_early_touchdown
                   else 2 * int(np.ceil(strides)) + 1)
    status = int(out[4])
    rt, ry, rph, rpsi, nrec = out[8], out[9], out[10], out[11], int(out[12])
    if nrec >= len(rt):
        status = status or st.MAX_STEPS
    ev_t, ev_kind, n_ev = out[13], out[14], int(out[15])
    t = rt[:nrec].copy()
    y = ry[:nrec].copy()
    ph = rph[:nrec].copy()
    psi = rpsi[:nrec].copy()
    n = nrec
    # world frame: stance foot at X, canonical x mirrored by sign s at each switch
    X = -params.rho
    sgn = 1.0
    leg = 0
    names = ("stance_foot", "stance_hip", "swing_hip", "torso", "swing_foot")
    points = m.points
    if points is None and "points" in m.extra:  # models that draw from (y, p) only
        def points(yy, phase, p, _f=m.extra["points"]):
            c = dict(_f(yy, p))
            c.setdefault("stance_foot", (0.0, 0.0))
            return c
    pts = {k: np.zeros((n, 2)) for k in names}
    forces = np.zeros((n, 2))
    stance = np.zeros(n, dtype=int)
    for i in range(n):
        if i > 0 and psi[i] != psi[i - 1]:
            # stance switch recorded at the same instant: the leading foot is the new stance foot
            fx = points(y[i - 1], ph[i - 1], ctx.p)["swing_foot"][0]
            X = X + sgn * fx
            sgn = -sgn
            leg = 1 - leg
        c = points(y[i], ph[i], ctx.p)
        for k in names:
            px, py = c[k]
            pts[k][i] = (X + sgn * px, py)
        forces[i] = m.forces(ph[i], t[i], y[i], psi[i], ctx.p) if m.forces else (np.nan, np.nan)
        stance[i] = leg
    kinds = {1: "touchdown", 2: "liftoff", 3: "clearance", 0: "event"}
    events = [(float(ev_t[i]), kinds.get(int(ev_kind[i]), st.SHORT.get(-int(ev_kind[i]), "?")))
              for i in range(min(n_ev, 512))]
    return Trajectory(model=m.name, params=params, omega=ctx.omega, t=t, phase=ph,
                      stance=stance, y=y, state_names=m.state_names, points=pts,
                      forces=forces, events=events, status=status)


__all__ = ["simulate", "Trajectory", "MAX_STEPS"]


def simulate_orbit(orbit, strides: float = 3, **kw) -> Trajectory:
    """Simulate ``strides`` strides from the section state of ``orbit`` (an
    :class:`frontal.analysis.orbits.OrbitResult`), with its model, frequency and control.

    Refuses (``ValueError``) an orbit that is not a walking cycle (``exists`` False): its
    state is where a solve stopped, not a cycle."""
    if not orbit.exists:
        raise ValueError(f"orbit must be a walking cycle; at {orbit.omega:.4g} rad/s "
                         f"({orbit.model}) there is none: {orbit.reason}")
    return simulate(orbit.params, orbit.model, orbit.omega, state=orbit.state,
                    strides=strides, control=orbit.control, **kw)


def stance_friction(orbit, rtol=None, atol=None) -> pd.DataFrame:
    """The friction coefficient the no-slip contact needs along one stance of a cycle.

    ``orbit`` is an extended-model :class:`~frontal.analysis.orbits.OrbitResult` (a
    walking cycle). A foot's stance runs from its touchdown (as the leading foot, in
    double support) through single support to its liftoff (as the trailing foot);
    on the symmetric cycle that is the leading foot from touchdown to the section,
    then the stance foot of the next half stride from the section to liftoff. One
    row per recorded point (the integrator's steps and its dense-output points):
    ``tau`` (s since touchdown), ``to_liftoff`` (s until liftoff), the ground
    force's tangential ``F_t`` and normal ``F_n`` components (N) and the ratio
    ``mu_needed`` = |F_t| / F_n. The feet do not slip in the model: where the ratio
    exceeds a real coefficient of friction the foot would slide.
    """
    if orbit.model != "extended" or not orbit.exists:
        raise ValueError(f"orbit must be a walking cycle of the extended model, got "
                         f"{orbit.model!r} ({orbit.reason})")
    ctx = MapContext.build(orbit.params, orbit.model, orbit.omega, orbit.control,
                           DEFAULT_RTOL if rtol is None else rtol,
                           DEFAULT_ATOL if atol is None else atol)
    solve = ctx.model.extra["solve"]
    out = ctx.flow(orbit.state, record=True)
    n = int(out[12])
    t, y, ph, psi = out[8][:n], out[9][:n], out[10][:n], out[11][:n]
    i_td = next(i for i in range(1, n) if ph[i - 1] == 0 and ph[i] == 1)
    i_lo = next(i for i in range(i_td + 1, n) if ph[i - 1] == 1 and ph[i] != 1)
    t_td, t_lo, half = float(t[i_td]), float(t[i_lo]), 0.5 * ctx.period
    rows = []
    for i in range(n):
        lam = solve(int(ph[i]), float(t[i]), y[i], float(psi[i]), ctx.p)[1]
        if i_td <= i < i_lo:  # double support: this foot leads
            rows.append((float(t[i]) - t_td, lam[2], lam[3]))
        elif i >= i_lo and t[i] < half:  # after liftoff: the stance foot until the section
            rows.append((float(t[i]) - t_td, lam[0], lam[1]))  # (where the next half starts)
        if i < i_lo:  # the next half stride, section to liftoff: the stance (trailing) foot
            rows.append((half - t_td + float(t[i]), lam[0], lam[1]))
    df = pd.DataFrame(rows, columns=["tau", "F_t", "F_n"]).sort_values("tau", kind="stable")
    df = df.drop_duplicates("tau", keep="last").reset_index(drop=True)
    df["F_t"] = df.F_t.abs()
    df["to_liftoff"] = (half - t_td + t_lo) - df.tau
    with np.errstate(divide="ignore", invalid="ignore"):
        df["mu_needed"] = np.where(df.F_n > 0, df.F_t / df.F_n, np.inf)
    return df[["tau", "to_liftoff", "F_t", "F_n", "mu_needed"]]


def friction_summary(df: pd.DataFrame, mu=1.0) -> dict:
    """From a :func:`stance_friction` table: ``before_liftoff``, how long (s) before liftoff
    the needed coefficient last rises above ``mu`` (0 if it never does);
    ``after_touchdown``, how long (s) after touchdown it stays above ``mu`` (0 if it starts
    below); ``max_between``, its largest value between those two stretches (above ``mu``
    only if it also exceeds ``mu`` somewhere in mid-stance; nan if the stretches meet) and
    ``above_between``, how long (s) it is above ``mu`` there;
    ``median``, its median over the recorded points of the
    stance; ``stance``, the stance duration (s)."""
    r = df.mu_needed.to_numpy()
    tau, to_lo = df.tau.to_numpy(), df.to_liftoff.to_numpy()
    above = r > mu
    k = len(r) - 1
    while k >= 0 and above[k]:
        k -= 1
    before = 0.0
    if k < len(r) - 1:  # the crossing between points k and k + 1 (linear in the ratio)
        if k < 0:
            before = float(to_lo[0])
        else:
            f = (mu - r[k]) / (r[k + 1] - r[k]) if np.isfinite(r[k + 1]) else 0.0
            before = float(to_lo[k] - f * (to_lo[k] - to_lo[k + 1]))
    j = 0
    while j < len(r) and above[j]:
        j += 1
    after = 0.0
    if 0 < j < len(r):
        f = (r[j - 1] - mu) / (r[j - 1] - r[j]) if np.isfinite(r[j - 1]) else 1.0
        after = float(tau[j - 1] + f * (tau[j] - tau[j - 1]))
    # between the two ends: the points after the touchdown stretch and before the liftoff one
    mid = r[j:k + 1] if j <= k else r[:0]
    between = 0.0  # time above mu there, the ratio linear between recorded points
    for i in range(j, k):
        a, b, dt = r[i] - mu, r[i + 1] - mu, tau[i + 1] - tau[i]
        if a > 0 and b > 0:
            between += dt
        elif (a > 0) != (b > 0):
            between += dt * (a if a > 0 else b) / (a - b if a > 0 else b - a)
    return {"before_liftoff": before, "after_touchdown": after,
            "max_between": float(np.max(mid)) if len(mid) else float("nan"),
            "above_between": float(between),
            "median": float(np.median(r)) if len(r) else float("nan"),
            "stance": float(tau[-1] + to_lo[-1]) if len(tau) else float("nan")}
