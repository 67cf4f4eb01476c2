"""Figures for the book: model geometry, neutral-length profile, sweeps, animation.

Every axis is labelled with its unit. Functions take an ``ax`` (or return a
figure) and never call ``plt.show``.
"""
from __future__ import annotations

import numpy as np

from ..dynamics.gait import neutral_profile
from ..dynamics.layout import pack
from ..dynamics.models import get_model

MODEL_LABELS = {"fixed_hip": "fixed hip", "fixed_ankle": "fixed ankle", "extended": "extended"}
MODEL_COLORS = {"fixed_hip": "#1f77b4", "fixed_ankle": "#e6750a", "extended": "#7b3f9e"}
"""The book's one colour per model (blue, orange, purple); every figure takes its model
colours from here."""
PAPER_COLOR = "#2ca02c"
"""Colour of the paper's predictions (eq. 5, eq. 3) in every figure."""
OMEGA_LABEL = r"$\omega_{s,\min}$ (rad/s)"
FIGURE_DPI = 2
"""Figures are rendered at this multiple of their display resolution (2: "retina")."""


def model_color(model: str) -> str:
    """The colour of ``model`` (``fixed_hip``, ``fixed_ankle`` or ``extended``)."""
    try:
        return MODEL_COLORS[model]
    except KeyError:
        raise ValueError(f"model must be one of {sorted(MODEL_COLORS)}, got {model!r}") from None


def book_style() -> None:
    """Matplotlib settings of the book's figures: PNGs at twice the display resolution,
    legends on a near-opaque white box, no font below 7 pt. Call once per chapter."""
    import matplotlib as mpl

    mpl.rcParams.update({"legend.framealpha": 0.9, "legend.fontsize": 8,
                         "savefig.dpi": 2 * 100, "figure.dpi": 100})
    try:
        from matplotlib_inline.backend_inline import set_matplotlib_formats

        set_matplotlib_formats("retina")
    except ImportError:  # not in a notebook kernel
        pass


def shades(model: str, n: int) -> list:
    """``n`` shades of ``model``'s colour, dark to light, for several curves of one model."""
    from matplotlib.colors import to_rgb

    base = np.array(to_rgb(model_color(model)))
    ts = np.linspace(-0.45, 0.45, n) if n > 1 else np.zeros(1)
    return [tuple(base * (1 + t)) if t < 0 else tuple(base + (1 - base) * t) for t in ts]


CURVE_MARKERS = ("o", "s", "^", "D", "v", "P")
"""Markers that tell apart the curves of one model (drawn in its shades)."""


def legend_below(ax, *args, ncol=2, **kw):
    """A legend under the axes, so that it never covers data (``args``: handles and
    labels, as :meth:`matplotlib.axes.Axes.legend` takes them)."""
    return ax.legend(*args, loc="upper center", bbox_to_anchor=(0.5, -0.2), ncol=ncol,
                     frameon=False, **kw)


PANEL_WIDTH = 6.4
"""Width (in) of a figure of panels stacked one above the other: a phone shows it at
about 60 % of its size, so that its labels stay legible."""


def stacked(n, height=3.4, fig=None, **kw):
    """``n`` axes stacked vertically in ``fig`` (a new figure :data:`PANEL_WIDTH` wide
    when None): the book's layout for a figure of several panels."""
    import matplotlib.pyplot as plt

    fig = fig or plt.figure(figsize=(PANEL_WIDTH, height * n))
    return fig, np.atleast_1d(fig.subplots(n, 1, **kw))


def _segments(pts):
    """Line segments of the stick figure from a dict of named points."""
    return [
        ("leg", pts["stance_foot"], pts["stance_hip"]),
        ("pelvis", pts["stance_hip"], pts["swing_hip"]),
        ("leg", pts["swing_hip"], pts["swing_foot"]),
        ("torso", tuple(0.5 * (np.asarray(pts["stance_hip"]) + np.asarray(pts["swing_hip"]))),
         pts["torso"]),
    ]


def draw_points(ax, pts, color="k", alpha=1.0, annotate=False):
    """Draw the stick figure given named points (stance_foot, stance_hip, swing_hip, torso, swing_foot)."""
    artists = []
    for kind, a, b in _segments(pts):
        lw = {"leg": 2.0, "pelvis": 3.0, "torso": 1.5}[kind]
        ls = "-" if kind != "torso" else ":"
        artists += ax.plot([a[0], b[0]], [a[1], b[1]], ls, color=color, lw=lw, alpha=alpha)
    tx, ty = pts["torso"]
    artists += ax.plot([tx], [ty], "o", color=color, ms=12, alpha=alpha)
    for k in ("stance_hip", "swing_hip"):
        artists += ax.plot(*pts[k], "o", mfc="white", mec=color, ms=5, alpha=alpha)
    artists += ax.plot(*pts["stance_foot"], "^", color=color, ms=7, alpha=alpha)
    if annotate:
        ax.annotate("torso mass m", pts["torso"], xytext=(8, 8), textcoords="offset points",
                    fontsize=8)
        ax.annotate("stance foot", pts["stance_foot"], xytext=(-20, -14),
                    textcoords="offset points", fontsize=8)
        ax.annotate("swing foot", pts["swing_foot"], xytext=(4, -14),
                    textcoords="offset points", fontsize=8)
    return artists


def _dimension(ax, a, b, text, offset, fontsize, color="0.25"):
    """A dimension line from ``a`` to ``b`` shifted by ``offset`` (m), labelled at its middle."""
    a, b, off = np.asarray(a, float), np.asarray(b, float), np.asarray(offset, float)
    ax.annotate("", xy=b + off, xytext=a + off,
                arrowprops=dict(arrowstyle="<->", color=color, lw=1.0, shrinkA=0, shrinkB=0))
    for q in (a, b):
        ax.plot([q[0], q[0] + 1.15 * off[0]], [q[1], q[1] + 1.15 * off[1]], "-", color=color, lw=0.5)
    mid = 0.5 * (a + b) + 1.9 * off
    ax.text(mid[0], mid[1], text, ha="center", va="center", fontsize=fontsize, color=color)


def annotate_geometry(ax, pts, model="fixed_hip", fontsize=12):
    """Label the drawing as the paper's Fig. 1: leg length $l$, hip width $w$, hip offset
    $\\rho = w/2$, torso height $d$, torso mass $m$ and the tilt angle ($\\theta_a$ at the
    stance ankle for the fixed hip, $\\theta_h$ at the stance hip for the fixed ankle)."""
    from matplotlib.patches import Arc

    foot, hs, hw = (np.asarray(pts[k], float) for k in ("stance_foot", "stance_hip", "swing_hip"))
    torso = np.asarray(pts["torso"], float)
    centre = 0.5 * (hs + hw)
    leg = hs - foot
    nrm = np.array([-leg[1], leg[0]]) / np.linalg.norm(leg)
    mid = foot + 0.5 * leg - 0.07 * nrm
    ax.text(mid[0], mid[1], "$l$", ha="center", va="center", fontsize=fontsize)
    pel = (hw - hs) / np.linalg.norm(hw - hs)
    up = np.array([-pel[1], pel[0]])
    _dimension(ax, hs, hw, "$w$", -0.09 * up, fontsize)
    _dimension(ax, hs, centre, r"$\rho$", 0.05 * up, fontsize)
    ax.plot(*centre, "o", color="k", ms=2.5)
    _dimension(ax, centre, torso, "$d$", 0.06 * pel, fontsize)
    ax.annotate("$m$", torso, xytext=(-22, -4), textcoords="offset points", fontsize=fontsize)
    ax.set_ylim(top=max(ax.get_ylim()[1], torso[1] + 0.08))
    tilt = float(np.degrees(np.arctan2(leg[0], leg[1])))
    if model == "fixed_ankle":  # pelvis angle from the horizontal, at the stance hip
        ax.plot([hs[0], hs[0] + 0.28], [hs[1], hs[1]], "--", color="0.4", lw=0.8)
        ang = float(np.degrees(np.arctan2(pel[1], pel[0])))
        ax.add_patch(Arc(hs, 0.36, 0.36, theta1=min(0, ang), theta2=max(0, ang), color="C3", lw=1.2))
        ax.text(hs[0] + 0.3, hs[1] - 0.035 if ang < 0 else hs[1] + 0.035, r"$\theta_h$",
                fontsize=fontsize, color="C3", va="center")
    else:  # stance leg from the vertical, at the ankle
        ax.plot([0, 0], [0, 0.35], "--", color="0.4", lw=0.8)
        ax.add_patch(Arc(foot, 0.5, 0.5, theta1=90 - max(tilt, 0), theta2=90 - min(tilt, 0),
                         color="C3", lw=1.2))
        ax.text(foot[0] + 0.06, foot[1] + 0.3, r"$\theta_a$", fontsize=fontsize, color="C3")
    return ax


def draw_model(ax, params, model="fixed_hip", state=None, omega=20.0, phase=0,
               annotate=True, color="k", tilt=None):
    """Draw ``model`` at a section ``state`` (default: upright at the static length).

    Positions are in the canonical frame (stance foot at the origin), in m. With
    ``tilt`` (rad) the drawing is tilted by that angle (to show the angle). With
    ``annotate`` the geometry is labelled as the paper's Fig. 1
    (:func:`annotate_geometry`).
    """
    m = get_model(model)
    p = pack(params, omega)
    y = m.initial_state(params, omega, p) if state is None else np.asarray(state, float)
    if tilt is not None:
        y = np.array(y, float)
        y[1] = tilt
    pts = m.points(y, phase, p)
    draw_points(ax, pts, color=color, annotate=False)
    if annotate:
        annotate_geometry(ax, pts, m.name)
    ax.axhline(0, color="0.5", lw=1)
    ax.set_aspect("equal")
    ax.set_xlabel("lateral position x (m)")
    ax.set_ylabel("height y (m)")
    ax.set_title(MODEL_LABELS.get(m.name, m.name))
    return ax


def neutral_length_figure(params, period=0.3, strides=2):
    """Neutral length l_n(t) and its rate for both legs (paper Fig. 2)."""
    import matplotlib.pyplot as plt

    omega = 2 * np.pi / period
    t = np.linspace(0, strides * period, 800)
    fig, axs = plt.subplots(2, 1, sharex=True, figsize=(6.5, 4.2))
    for off, name, ls in ((0.0, "leg 1", "-"), (0.5, "leg 2", "--")):
        ln, lnd = neutral_profile(params, omega, t, offset=off)
        axs[0].plot(t, ln, ls, label=name)
        axs[1].plot(t, lnd, ls, label=name)
    axs[0].set_ylabel(r"neutral length $l_n$ (m)")
    axs[1].set_ylabel(r"$\dot l_n$ (m/s)")
    axs[1].set_xlabel("time t (s)")
    legend_below(axs[1], fontsize=8)
    axs[0].set_title(f"T = {period:g} s, $l_0$ = {params.leg_length:g} m, "
                     f"retraction {params.retraction_depth:.2f} m, {params.profile}")
    fig.tight_layout()
    return fig


NON_MULTIPLIER_EDGES = ("grazing", "fall", "solver_failure")
"""``crossing`` values of edges where the branch ends rather than a multiplier crossing."""


def sweep_plot(ax, df, x, xlabel, by="curve", y="omega_min", xscale=1.0, prediction=False,
               ylabel=OMEGA_LABEL, marker="o"):
    """omega_s,min (or ``y``) against column ``x``, one line per value of ``by``.

    Open markers: the stable band ends because the branch of cycles ends (an
    event margin reaches zero, a fall or a fold), not by a multiplier leaving
    the unit circle.
    """
    from .tables import label as _words

    any_lost = False
    bases = []
    for label, g in df.groupby(by, sort=False):
        base, _, variant = str(label).partition(", w = ")
        if base not in bases:
            bases.append(base)
    models = list(dict.fromkeys(df.model)) if "model" in df else []
    one = models[0] if len(models) == 1 and models[0] in MODEL_COLORS else None
    tones = shades(one, len(bases)) if one else None
    for label, g in df.groupby(by, sort=False):
        # "<curve>, w = ... m" variants share their curve's colour, dashed; the curves of
        # one model are shades of its colour, told apart by their markers
        base, _, variant = str(label).partition(", w = ")
        i = bases.index(base)
        if by == "model" and label in MODEL_COLORS:
            col, mk = model_color(label), marker
        elif tones is not None:
            col, mk = tones[i], CURVE_MARKERS[i % len(CURVE_MARKERS)]
        else:
            col, mk = f"C{i}", marker
        g = g.sort_values(x)
        ax.plot(g[x] * xscale, g[y], mk + ("--" if variant else "-"), ms=4, color=col,
                label=_words(MODEL_LABELS.get(label, str(label))))
        if "crossing" in g:
            lost = g[g.crossing.isin(NON_MULTIPLIER_EDGES)]
            ax.plot(lost[x] * xscale, lost[y], mk, ms=6, mfc="white", color=col)
            any_lost = any_lost or len(lost) > 0
        if prediction and not variant:
            ax.plot(g[x] * xscale, g["omega_pred"], ":", color=col, lw=1)
    if prediction:
        ax.plot([], [], "k:", lw=1, label=r"paper eq. 5: $\omega_n+\omega_p$")
    if any_lost:
        ax.plot([], [], marker, mfc="white", color="k", ms=6,
                label="edge where the branch ends (no multiplier crossing)")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.grid(alpha=0.3)
    legend_below(ax, ncol=2, fontsize=7)
    return ax


def model_panels(df, x, xlabel, by="curve", models=("fixed_hip", "fixed_ankle"),
                 prediction=False, xscale=1.0, height=4.2, sharey=True):
    """One :func:`sweep_plot` panel per model, one above the other (paper Figs. 3, 5, 6)."""
    fig, axs = stacked(len(models), height=height, sharey=sharey)
    for ax, (letter, m) in zip(axs, zip("abcdef", models)):
        sweep_plot(ax, df[df.model == m], x, xlabel, by=by, prediction=prediction,
                   xscale=xscale)
        ax.set_title(f"({letter}) {MODEL_LABELS.get(m, m)}")
    fig.tight_layout()
    return fig


def animate(traj, frames=40, interval=60, figsize=(10.0, 5.0), dpi=80, zoom=True):
    """A matplotlib animation of a :class:`frontal.analysis.simulation.Trajectory` stick figure.

    Drawn to true scale (nothing exaggerated). With ``zoom``, a second panel
    follows the torso with the lateral axis stretched, so the sway of a few
    centimetres is visible; the torso's path so far is traced in both panels.
    Returns a ``FuncAnimation``; ``anim.to_jshtml()`` embeds it in a page.
    """
    import matplotlib.pyplot as plt
    from matplotlib.animation import FuncAnimation

    pts = traj.points
    t = traj.t
    ts = np.linspace(t[0], t[-1], frames)
    idx = np.searchsorted(t, ts).clip(0, len(t) - 1)
    allx = np.concatenate([v[:, 0] for v in pts.values()])
    ally = np.concatenate([v[:, 1] for v in pts.values()])
    torso = pts["torso"]
    if zoom:
        fig, (ax, az) = plt.subplots(1, 2, figsize=figsize, dpi=dpi,
                                     gridspec_kw={"width_ratios": [1.3, 1]})
    else:
        fig, ax = plt.subplots(figsize=figsize, dpi=dpi)
        az = None
    pad = 0.1
    tx0, tx1 = torso[:, 0].min(), torso[:, 0].max()
    ty0, ty1 = torso[:, 1].min(), torso[:, 1].max()
    sx = max(tx1 - tx0, 1e-3)
    sy = max(ty1 - ty0, 1e-3)
    name = MODEL_LABELS.get(traj.model, traj.model)
    settled = []

    def frame(j):
        i = idx[j]
        ax.cla()
        draw_points(ax, {k: tuple(v[i]) for k, v in pts.items()})
        ax.plot(torso[: i + 1, 0], torso[: i + 1, 1], "-", color="C3", lw=1, label="torso path")
        ax.axhline(0, color="0.5", lw=1)
        ax.set_xlim(allx.min() - pad, allx.max() + pad)
        ax.set_ylim(-0.05, ally.max() + pad)
        ax.set_aspect("equal")
        ax.set_xlabel("lateral position x (m)")
        ax.set_ylabel("height y (m)")
        legend_below(ax, fontsize=8)
        ax.set_title(f"{name}, t = {t[i]:.2f} s (true scale)", fontsize=10)
        if az is not None:
            az.cla()
            az.plot(torso[: i + 1, 0] * 100, torso[: i + 1, 1] * 100, "-", color="C3", lw=1,
                    label="torso path")
            az.plot([torso[i, 0] * 100], [torso[i, 1] * 100], "o", color="k", ms=10,
                    label="torso mass")
            az.set_xlim(100 * (tx0 - 0.15 * sx), 100 * (tx1 + 0.15 * sx))
            az.set_ylim(100 * (ty0 - 0.15 * sy), 100 * (ty1 + 0.15 * sy))
            az.set_xlabel("torso x (cm)")
            az.set_ylabel("torso y (cm)")
            az.grid(alpha=0.3)
            legend_below(az, fontsize=8)
            az.set_title("torso, zoomed (axes not to scale)", fontsize=10)
        if not settled:
            # every frame has the same limits, ticks, labels and title sizes, so once a
            # tight_layout leaves the subplot parameters as they were, every later call
            # would too: skip them (they were most of a frame's drawing time)
            sp = fig.subplotpars
            before = (sp.left, sp.right, sp.bottom, sp.top, sp.wspace, sp.hspace)
            fig.tight_layout()
            if (sp.left, sp.right, sp.bottom, sp.top, sp.wspace, sp.hspace) == before:
                settled.append(True)
        return []

    anim = FuncAnimation(fig, frame, frames=frames, interval=interval, blit=False)
    plt.close(fig)
    return anim


def cycle_panel(ax, orbit, strides=1):
    """One stride of a walking cycle: torso lateral position and swing-foot height (cm)
    over t / T, titled with the model, omega_s and the largest |mu|.

    Refuses (``ValueError``) an orbit that is not a walking cycle, and a run from its
    state that does not complete the strides."""
    from ..analysis.simulation import simulate_orbit

    tr = simulate_orbit(orbit, strides=strides)
    if tr.status != 0 or not np.isfinite(orbit.max_multiplier):
        raise ValueError(f"the run from the {orbit.model} cycle at {orbit.omega:.4g} rad/s "
                         f"did not complete {strides} stride(s): {tr.reason}")
    period = 2 * np.pi / orbit.omega
    ax.plot(tr.t / period, tr.points["torso"][:, 0] * 100, label="torso x")
    ax.plot(tr.t / period, tr.points["swing_foot"][:, 1] * 100, label="swing foot height")
    ax.set_title(f"{MODEL_LABELS.get(orbit.model, orbit.model)}, $\\omega_s$ = "
                 f"{orbit.omega:.1f} rad/s, |μ| = {orbit.max_multiplier:.3f}", fontsize=9)
    ax.set_xlabel("time t / stride period T (−)")
    ax.grid(alpha=0.3)
    return ax


def multiplier_plot(ax, branches, models=("fixed_hip", "fixed_ankle")):
    """Largest |multiplier| against stride frequency along each model's branch."""
    for m in models:
        b = branches[(branches.model == m) & (branches.status == 0)].sort_values("omega")
        c = MODEL_COLORS.get(m)
        ax.plot(b.omega, b.max_multiplier, ".-", color=c, label=MODEL_LABELS.get(m, m))
        om = branches[branches.model == m].omega_min.iloc[0]
        if np.isfinite(om):
            ax.axvline(om, color=c, ls="--", lw=0.8)
    ax.axhline(1, color="k", lw=0.8)
    ax.set_xlabel(r"stride frequency $\omega_s$ (rad/s)")
    ax.set_ylabel(r"largest Floquet multiplier $|\mu|_{\max}$")
    ax.grid(alpha=0.3)
    legend_below(ax, fontsize=8)
    return ax


def claims_panel(ax, ledger):
    """The claims C1–C19 as coloured tiles by verdict (the book's first figure, right panel)."""
    from matplotlib.patches import Patch, Rectangle

    from .claims import BADGE_COLORS, SHORT, VERDICTS

    n = len(ledger)
    for i, r in enumerate(ledger.itertuples()):
        y = n - 1 - i
        bg, fg = BADGE_COLORS.get(r.verdict, ("#9e9e9e", "#ffffff"))
        ax.add_patch(Rectangle((0, y + 0.08), 1, 0.84, color=bg))
        ax.text(0.04, y + 0.5, f"{r.id}  {SHORT.get(r.id, '')}", va="center", ha="left",
                fontsize=8, color=fg)
    ax.set_xlim(0, 1)
    ax.set_ylim(0, n)
    ax.set_xticks([])
    ax.set_yticks([])
    for sp in ax.spines.values():
        sp.set_visible(False)
    counts = ledger.verdict.value_counts()
    ax.legend(handles=[Patch(color=BADGE_COLORS[v][0], label=f"{v} ({int(counts.get(v, 0))})")
                       for v in VERDICTS if counts.get(v, 0)],
              loc="upper center", bbox_to_anchor=(0.5, 0.0), ncol=2, fontsize=8, frameon=False)
    ax.set_title("(b) the paper's claims, by verdict", fontsize=10)
    return ax


def at_a_glance(branches, ledger, params, path=None):
    """The book's first figure: (a) the benchmark's largest multiplier against stride
    frequency, with our ω_s,min and the paper's eq. 5 prediction; (b) the claims by verdict.

    Saved to ``path`` (PNG, no time stamp in the file) when given.
    """
    import matplotlib.pyplot as plt

    from ..analysis.predict import min_stride_frequency as eq5

    # one panel above the other, so that a phone shows the figure legible
    fig, (a, b) = plt.subplots(2, 1, figsize=(PANEL_WIDTH, 10.5), gridspec_kw={"height_ratios": [1.2, 1]})
    multiplier_plot(a, branches)
    pred = float(eq5(params))
    a.axvline(pred, color=PAPER_COLOR, ls=":", lw=1.5, label=rf"paper eq. 5: $\omega_n+\omega_p$ = {pred:.2f} rad/s")
    for m in ("fixed_hip", "fixed_ankle"):
        om = branches[branches.model == m].omega_min
        if len(om) and np.isfinite(om.iloc[0]):
            a.plot([], [], "--", color=MODEL_COLORS[m], lw=0.8,
                   label=rf"ours, {MODEL_LABELS[m]}: $\omega_{{s,\min}}$ = {om.iloc[0]:.2f} rad/s")
    legend_below(a, ncol=1, fontsize=7)
    lo, hi = a.get_ylim()
    a.set_ylim(max(lo, 0.0), min(hi, 1.6))
    a.set_title(f"(a) stability against stride frequency: $m$ = {params.mass:g} kg, "
                f"$k$ = {params.stiffness / 1e3:g} kN/m,\n$l_0$ = {params.leg_length:g} m, "
                f"$w$ = {params.hip_width:g} m (stable below the line at 1)", fontsize=10)
    claims_panel(b, ledger)
    fig.tight_layout()
    if path is not None:
        from pathlib import Path

        Path(path).parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(path, dpi=220, metadata={"Software": None})
    return fig


def animation_html(anim, alt: str, caption: str | None = None) -> str:
    """``anim.to_jshtml()`` with alt text on its frame image and an optional caption below."""
    import html

    page = anim.to_jshtml(default_mode="loop")
    page = page.replace("<img id=", f'<img alt="{html.escape(alt)}" id=', 1)
    if caption:
        page += f'<p class="caption" style="font-size:0.9em">{caption}</p>'
    return page


def edge_margin_figure(df, model="fixed_ankle", margin="stance_force_touchdown", window=2.0,
                       fig=None, case=None):
    """Largest |mu| and an event margin against omega near a branch's lower end.

    ``df`` is one model's rows of :func:`frontal.book.studies_edges.edge_margin_study`
    (accepted orbits). Stable orbits solid, unstable dotted; the named edge is
    marked. Returns the figure.
    """
    from ..analysis.margins import BY_NAME

    g = df[(df.model == model) & ((df.case == case) if case is not None else True)]
    g = g.sort_values("omega")
    edge = float(g.edge_omega.iloc[0])
    g = g[g.omega <= edge + window]
    fig, (ax1, ax2) = stacked(2, height=3.0, fig=fig, sharex=True)
    c = model_color(model)
    st_ = g.stable.astype(bool).to_numpy()
    mu = g.max_multiplier.to_numpy()
    ax1.plot(g.omega, np.where(st_, mu, np.nan), "-", color=c, label="stable")
    ax1.plot(g.omega, np.where(st_, np.nan, mu), ":", color=c, label="unstable")
    ax1.axhline(1.0, color="k", lw=0.8)
    ax1.set_ylabel(r"largest $|\mu|$")
    col = f"margin_{margin}"
    ax2.plot(g.omega, g[col], ".-", color=c, ms=3)
    ax2.axhline(0.0, color="k", lw=0.8)
    spec = BY_NAME.get(margin)
    ax2.set_ylabel(f"{spec.label if spec else margin} ({spec.unit if spec else ''})",
                   fontsize=8)
    kind, event = g.edge_kind.iloc[0], g.edge_event.iloc[0]
    for ax in (ax1, ax2):
        ax.axvline(edge, color="C3", ls="--", lw=0.8)
        ax.set_xlabel(r"stride frequency $\omega_s$ (rad/s)")
        ax.grid(alpha=0.3)
    legend_below(ax1, fontsize=7)
    what = f"{kind}" + (f" ({event})" if isinstance(event, str) and event else "")
    shown = float(g.omega_min.iloc[0]) if "omega_min" in g else edge  # ω_s,min as every chapter
    fig.suptitle(f"{MODEL_LABELS.get(model, model)}, $w$ = {g.hip_width.iloc[0]:.2f} m: "
                 f"lower edge {shown:.2f} rad/s, {what.replace('_', ' ')}", fontsize=9)
    fig.tight_layout()
    return fig


def band_figure(df, case, ax=None):
    """Largest |mu| along one followed branch with its stable bands shaded.

    ``df``: rows of :func:`frontal.book.studies_edges.edge_margin_study`; ``case`` one of its cases.
    """
    import matplotlib.pyplot as plt

    g = df[df.case == case].sort_values("omega")
    ax = ax or plt.gca()
    c = model_color(g.model.iloc[0])
    st_ = g.stable.astype(bool).to_numpy()
    mu = g.max_multiplier.to_numpy()
    om = g.omega.to_numpy()
    ax.plot(om, np.where(st_, mu, np.nan), "-", color=c, label="stable")
    ax.plot(om, np.where(st_, np.nan, mu), ":", color=c, label="unstable")
    ax.axhline(1.0, color="k", lw=0.8)
    # shade the runs of stable orbits
    i = 0
    while i < len(om):
        if st_[i]:
            j = i
            while j + 1 < len(om) and st_[j + 1]:
                j += 1
            ax.axvspan(om[i], om[j], color=c, alpha=0.12, lw=0)
            i = j + 1
        else:
            i += 1
    ax.set_xlabel(r"stride frequency $\omega_s$ (rad/s)")
    ax.set_ylabel(r"largest $|\mu|$")
    ax.set_title(f"{case}: {g.bands.iloc[0]}", fontsize=8)
    ax.grid(alpha=0.3)
    legend_below(ax, fontsize=7)
    return ax


def liftoff_tangency_figure(df, fig=None):
    """The extended benchmark's cycle on both sides of the gap near 16.2 rad/s.

    ``df``: rows of :func:`frontal.book.studies_edges.liftoff_tangency_study`.
    (a) largest |mu| of each side's cycle, (b) the trailing leg's force at its
    dip in double support (cycle from above), (c) that force's rate at
    liftoff. The search's edge bracket is shaded; crosses mark where each
    side's cycle is lost. Returns the figure.
    """
    fig, axes = stacked(3, height=2.8, fig=fig, sharex=True)
    colors = {"from above": "C0", "from below": "C1"}
    lo, hi = float(df.edge_low.iloc[0]), float(df.edge_high.iloc[0])
    for sheet, g in df.groupby("sheet", sort=False):
        g = g.sort_values("omega")
        c = colors.get(sheet, "C2")
        st_ = g.stable.astype(bool).to_numpy()
        mu = g.max_multiplier.to_numpy()
        axes[0].plot(g.omega, np.where(st_, mu, np.nan), "-", color=c, label=f"{sheet}, stable")
        axes[0].plot(g.omega, np.where(st_, np.nan, mu), ":", color=c, label=f"{sheet}, unstable")
        axes[1].plot(g.omega, g.dip_force, ".-", ms=2, color=c, label=sheet)
        axes[2].plot(g.omega, g.liftoff_rate, ".-", ms=2, color=c, label=sheet)
        lost = float(g.lost_at.iloc[0])
        for ax in axes:
            ax.axvline(lost, color=c, lw=0.6, ls="--")
    axes[0].axhline(1.0, color="k", lw=0.8)
    axes[0].set_ylabel(r"largest $|\mu|$")
    axes[1].axhline(0.0, color="k", lw=0.8)
    axes[1].set_ylabel("trailing-leg force at its dip (N)", fontsize=8)
    axes[2].axhline(0.0, color="k", lw=0.8)
    axes[2].set_ylabel("trailing-leg force rate at liftoff (N/s)", fontsize=8)
    for k, ax in enumerate(axes):
        ax.axvspan(lo, hi, color="C3", alpha=0.12, lw=0)
        ax.set_xlabel(r"stride frequency $\omega_s$ (rad/s)")
        ax.grid(alpha=0.3)
        ax.set_title(f"({'abc'[k]})", fontsize=9, loc="left")
    legend_below(axes[0], fontsize=7)
    from matplotlib.ticker import MaxNLocator

    for ax in axes:
        ax.xaxis.set_major_locator(MaxNLocator(4))
    om = df.omega
    axes[0].set_xlim(max(om.min(), lo - 0.08), min(om.max(), hi + 0.06))
    fig.tight_layout()
    return fig


def sampling_figure(df, cases=None, fig=None):
    """How finely each benchmark search samples its branch, step by step.

    ``df``: rows of :func:`frontal.book.studies_edges.sampling_study`. One panel per
    (case, model) with step rows: the resolution ratio of each step (at its
    middle) for the search as run (dots) and refined (crosses), on a log scale;
    above the line at 1 a step is coarser than the branch's curves. Steps ending
    on an unstable orbit are pale. Returns the figure.
    """
    st_ = df[df.row == "step"]
    keys = cases or list(dict.fromkeys(zip(st_.case, st_.model)))
    fig, axes = stacked(len(keys), height=2.8, fig=fig, sharey=True)
    for k, (ax, (case, model)) in enumerate(zip(axes, keys)):
        g = st_[(st_.case == case) & (st_.model == model)]
        for refined, marker, c in ((False, "o", "C0"), (True, "x", "C1")):
            h = g[g.refined.astype(bool) == refined]
            mid = 0.5 * (h.omega + h.omega_from)
            q = np.maximum(h.resolution.astype(float), 1e-6)
            stable = h.stable.astype(bool)
            label = "refined" if refined else "as run"
            ax.scatter(mid[stable], q[stable], marker=marker, s=14, color=c,
                       label=f"{label}, stable")
            ax.scatter(mid[~stable], q[~stable], marker=marker, s=14, color=c, alpha=0.35,
                       label=f"{label}, unstable")
        ax.axhline(1.0, color="k", lw=0.8)
        ax.set_yscale("log")
        ax.set_xlabel(r"stride frequency $\omega_s$ (rad/s)")
        ax.set_title(f"({'abcdef'[k]}) {MODEL_LABELS.get(model, model)}, {case}", fontsize=9,
                     loc="left")
        ax.grid(alpha=0.3)
    from matplotlib.ticker import MaxNLocator

    for ax in axes:
        ax.xaxis.set_major_locator(MaxNLocator(5, prune="both"))
    for ax in axes:
        ax.set_ylabel("resolution ratio of the step")
    legend_below(axes[-1], ncol=2, fontsize=7)
    fig.tight_layout()
    return fig


def c18_tolerance_figure(df, summary, fig=None):
    """Claim C18 against the integrator tolerance.

    ``df``: rows of :func:`frontal.book.studies_compare.c18_tolerance_study`;
    ``summary``: :func:`frontal.book.studies_compare.c18_by_tolerance` of it. Left: each
    set's controlled extended-model omega_s,min against rtol; an open marker where its
    lower edge is a grazing edge (an event margin reaches zero). Right: C18's number (median of
    1 - extended / fixed hip, %) against rtol, with the paper's 10-20 % band. Returns
    the figure.
    """
    fig, (ax, bx) = stacked(2, height=3.6, fig=fig)
    ext = df[df.model == "extended"]
    for j, (name, g) in enumerate(ext.groupby("set", sort=False)):
        g = g.sort_values("rtol")
        col = f"C{j}"
        ax.plot(g.rtol, g.omega_min, "-", color=col, lw=1, label=name)
        graze = g.edge_kind.fillna("").eq("grazing")
        ax.scatter(g.rtol[~graze], g.omega_min[~graze], color=col, s=22, zorder=3)
        ax.scatter(g.rtol[graze], g.omega_min[graze], facecolors="white", edgecolors=col, s=22,
                   zorder=3)
    ax.scatter([], [], facecolors="white", edgecolors="k", s=22, label="edge: grazing")
    ax.set_xscale("log")
    ax.set_xlabel("integrator rtol (atol = rtol / 100)")
    ax.set_ylabel(OMEGA_LABEL)
    ax.set_title("(a) extended model with stance PD, per set", fontsize=9, loc="left")
    legend_below(ax, ncol=3, fontsize=7)
    ax.grid(alpha=0.3)
    s = summary.sort_values("rtol")
    bx.axhspan(10, 20, color="0.85", label="the paper's claim (10–20 %)")
    bx.plot(s.rtol, s.median_pct, "o-", color=MODEL_COLORS["extended"],
            label="ours: median over the sets")
    bx.axhline(0, color="k", lw=0.8)
    bx.set_xscale("log")
    bx.set_xlabel("integrator rtol (atol = rtol / 100)")
    bx.set_ylabel("extended below fixed hip (%)")
    bx.set_title("(b) claim C18's number", fontsize=9, loc="left")
    legend_below(bx, fontsize=7)
    bx.grid(alpha=0.3)
    for a in (ax, bx):
        a.invert_xaxis()
    fig.tight_layout()
    return fig


def model_bars(ax, values, first=None, prediction=None, models=("fixed_hip", "fixed_ankle", "extended")):
    """Grouped bars of one quantity per parameter set (rows) and model (columns).

    ``values``: a frame indexed by set with one column per model (omega_s,min in rad/s);
    ``first``: the same for the first band met from above (black ticks); ``prediction``:
    one value per set (the paper's eq. 5, stars).
    """
    xs = np.arange(len(values))
    present = [m for m in models if m in values]
    wdt = 0.8 / max(len(present), 1)
    for i, m in enumerate(present):
        off = (i - (len(present) - 1) / 2) * wdt
        ax.bar(xs + off, values[m], wdt * 0.92, color=model_color(m), label=MODEL_LABELS[m])
        if first is not None and m in first:
            ax.plot(xs + off, first.loc[values.index, m], "k_", ms=12)
    if first is not None:
        ax.plot([], [], "k_", ms=12, label="first band met from above")
    if prediction is not None:
        ax.plot(xs, prediction, "*", color=PAPER_COLOR, mec="k", mew=0.5, ms=11,
                label=r"paper eq. 5: $\omega_n+\omega_p$")
    ax.set_xticks(xs, [str(v) for v in values.index])
    ax.set_ylabel(OMEGA_LABEL)
    ax.grid(alpha=0.3, axis="y")
    return ax


def passive_active_bars(ax, both):
    """omega_s,min without (pale) and with (solid) the stance PD, per set and model.

    ``both``: rows of :func:`frontal.book.studies_extended.active_vs_passive` (columns
    set, model, passive, active).
    """
    from matplotlib.patches import Patch

    xs = np.arange(len(both))
    cols = [model_color(m) for m in both.model]
    ax.bar(xs - 0.2, both.passive, 0.4, color=cols, alpha=0.4)
    ax.bar(xs + 0.2, both.active, 0.4, color=cols)
    ax.set_xticks(xs, [f"{s}\n{MODEL_LABELS.get(m, m)}" for s, m in zip(both.set, both.model)],
                  fontsize=7, rotation=90)
    ax.set_ylabel(OMEGA_LABEL)
    handles = [Patch(color=model_color(m), label=MODEL_LABELS[m])
               for m in dict.fromkeys(both.model)]
    handles += [Patch(color="0.6", alpha=0.4, label="passive (pale)"),
                Patch(color="0.3", label="stance PD (solid)")]
    ax.grid(alpha=0.3, axis="y")
    return handles


def gain_plot(ax, gains):
    """omega_s,min against the stance gain (relative to the paper's), one line per model;
    a cross at the bottom where no stable cycle is found. ``gains``: rows of
    :func:`frontal.book.studies_compare.gain_study` (model, factor, omega_min, found)."""
    for m in [m for m in MODEL_COLORS if m in set(gains.model)]:
        g = gains[gains.model == m].sort_values("factor")
        ax.plot(g.factor, g.omega_min, "o-", color=model_color(m), label=MODEL_LABELS[m])
    lost = gains[~gains.found.astype(bool)]
    lo = ax.get_ylim()[0]
    ax.plot(lost.factor, [lo] * len(lost), "x", color="k", label="no stable cycle")
    ax.set_xscale("log", base=2)
    ax.set_xlabel(r"stance gain $K_P$ / paper's $K_P$ (−)")
    ax.set_ylabel(OMEGA_LABEL)
    ax.grid(alpha=0.3)
    return ax
