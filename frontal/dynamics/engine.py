"""The hybrid integrator: adaptive Dormand-Prince 5(4) or 8(5,3) with event location.

This module knows nothing about legs. A model (see :mod:`frontal.dynamics.models.base`)
hands it three compiled functions,

``rhs(phase, t, y, psi, p, dy)``
    fills ``dy`` with dy/dt in the continuous phase ``phase``;
``guards(phase, t, y, psi, p, g)``
    fills ``g``; a guard fires when its value falls from >= 0 to < 0;
``reset(phase, k, t, y, psi, p)``
    applies guard ``k``'s jump to ``y`` in place and returns
    ``(new_phase, kind, status)``: ``kind`` 1 = touchdown, 2 = stance switch
    (the mirror: the clock offset ``psi`` advances by 1/2), 3 = a switch of the
    guards only (the state does not jump and the vector field is the same on
    both sides, so the saltation matrix is the identity; e.g. the released foot
    clearing h_c), 0 = other;
    ``status`` > 0 ends the run with that reason (see :mod:`frontal.dynamics.status`).

:func:`integrate` is Dormand & Prince's 5(4) pair (1980) with the step-size control
and dense output of ``scipy.integrate.RK45``; :func:`integrate_dop853` their 8th-order
method with Hairer's 5th- and 3rd-order error estimators and 7th-order dense output
(DOP853; Hairer, Norsett & Wanner, *Solving Ordinary Differential Equations I*, 2nd
ed., 1993) as in ``scipy.integrate.DOP853``. Each model module's generated
integrators use one of them (:data:`METHODS`). Events are located on the
dense output by the Illinois method (safeguarded by bisection), so the flow map is smooth in the
initial state (needed for finite-difference Jacobians).

The right-hand side depends on time through the neutral-length clocks of
:mod:`frontal.dynamics.gait` (offsets ``psi`` and ``psi + 1/2``, a set the
mirror leaves unchanged), whose profile has breakpoints where a higher
derivative jumps. A step straddling one loses the method's order, so steps are
clipped to end exactly on each breakpoint (:func:`~frontal.dynamics.gait.next_breakpoint`).
The right-hand side itself is continuous there, so the last stage of the
clipped step still serves as the first of the next (FSAL).
"""
from __future__ import annotations

import numpy as np
from ._jit import njit

from . import status as st
from .gait import next_breakpoint

_C = np.array([0.0, 1 / 5, 3 / 10, 4 / 5, 8 / 9, 1.0])
_A = np.array([
    [0, 0, 0, 0, 0],
    [1 / 5, 0, 0, 0, 0],
    [3 / 40, 9 / 40, 0, 0, 0],
    [44 / 45, -56 / 15, 32 / 9, 0, 0],
    [19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729, 0],
    [9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656],
], dtype=np.float64)
_B = np.array([35 / 384, 0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84])
_E = np.array([-71 / 57600, 0, 71 / 16695, -71 / 1920, 17253 / 339200, -22 / 525, 1 / 40])
_P = np.array([
    [1, -8048581381 / 2820520608, 8663915743 / 2820520608, -12715105075 / 11282082432],
    [0, 0, 0, 0],
    [0, 131558114200 / 32700410799, -68118460800 / 10900136933, 87487479700 / 32700410799],
    [0, -1754552775 / 470086768, 14199869525 / 1410260304, -10690763975 / 1880347072],
    [0, 127303824393 / 49829197408, -318862633887 / 49829197408, 701980252875 / 199316789632],
    [0, -282668133 / 205662961, 2019193451 / 616988883, -1453857185 / 822651844],
    [0, 40617522 / 29380423, -110615467 / 29380423, 69997945 / 29380423],
], dtype=np.float64)

# Dormand & Prince 8(5,3), the coefficients of scipy.integrate.DOP853
# (scipy/integrate/_ivp/dop853_coefficients.py, after Hairer's dop853.f): 12 stages
# per step, stage 13 = f(t + h, y_new) (the next step's first), and 3 more stages
# (rows 13-15 of _A8) for the 7th-order dense output.
_N_STAGES = 12
_N_STAGES_EXTENDED = 16
_INTERPOLATOR_POWER = 7

_C8 = np.array([0.0,
               0.526001519587677318785587544488e-01,
               0.789002279381515978178381316732e-01,
               0.118350341907227396726757197510,
               0.281649658092772603273242802490,
               0.333333333333333333333333333333,
               0.25,
               0.307692307692307692307692307692,
               0.651282051282051282051282051282,
               0.6,
               0.857142857142857142857142857142,
               1.0,
               1.0,
               0.1,
               0.2,
               0.777777777777777777777777777778])

_A8 = np.zeros((_N_STAGES_EXTENDED, _N_STAGES_EXTENDED))
_A8[1, 0] = 5.26001519587677318785587544488e-2

_A8[2, 0] = 1.97250569845378994544595329183e-2
_A8[2, 1] = 5.91751709536136983633785987549e-2

_A8[3, 0] = 2.95875854768068491816892993775e-2
_A8[3, 2] = 8.87627564304205475450678981324e-2

_A8[4, 0] = 2.41365134159266685502369798665e-1
_A8[4, 2] = -8.84549479328286085344864962717e-1
_A8[4, 3] = 9.24834003261792003115737966543e-1

_A8[5, 0] = 3.7037037037037037037037037037e-2
_A8[5, 3] = 1.70828608729473871279604482173e-1
_A8[5, 4] = 1.25467687566822425016691814123e-1

_A8[6, 0] = 3.7109375e-2
_A8[6, 3] = 1.70252211019544039314978060272e-1
_A8[6, 4] = 6.02165389804559606850219397283e-2
_A8[6, 5] = -1.7578125e-2

_A8[7, 0] = 3.70920001185047927108779319836e-2
_A8[7, 3] = 1.70383925712239993810214054705e-1
_A8[7, 4] = 1.07262030446373284651809199168e-1
_A8[7, 5] = -1.53194377486244017527936158236e-2
_A8[7, 6] = 8.27378916381402288758473766002e-3

_A8[8, 0] = 6.24110958716075717114429577812e-1
_A8[8, 3] = -3.36089262944694129406857109825
_A8[8, 4] = -8.68219346841726006818189891453e-1
_A8[8, 5] = 2.75920996994467083049415600797e1
_A8[8, 6] = 2.01540675504778934086186788979e1
_A8[8, 7] = -4.34898841810699588477366255144e1

_A8[9, 0] = 4.77662536438264365890433908527e-1
_A8[9, 3] = -2.48811461997166764192642586468
_A8[9, 4] = -5.90290826836842996371446475743e-1
_A8[9, 5] = 2.12300514481811942347288949897e1
_A8[9, 6] = 1.52792336328824235832596922938e1
_A8[9, 7] = -3.32882109689848629194453265587e1
_A8[9, 8] = -2.03312017085086261358222928593e-2

_A8[10, 0] = -9.3714243008598732571704021658e-1
_A8[10, 3] = 5.18637242884406370830023853209
_A8[10, 4] = 1.09143734899672957818500254654
_A8[10, 5] = -8.14978701074692612513997267357
_A8[10, 6] = -1.85200656599969598641566180701e1
_A8[10, 7] = 2.27394870993505042818970056734e1
_A8[10, 8] = 2.49360555267965238987089396762
_A8[10, 9] = -3.0467644718982195003823669022

_A8[11, 0] = 2.27331014751653820792359768449
_A8[11, 3] = -1.05344954667372501984066689879e1
_A8[11, 4] = -2.00087205822486249909675718444
_A8[11, 5] = -1.79589318631187989172765950534e1
_A8[11, 6] = 2.79488845294199600508499808837e1
_A8[11, 7] = -2.85899827713502369474065508674
_A8[11, 8] = -8.87285693353062954433549289258
_A8[11, 9] = 1.23605671757943030647266201528e1
_A8[11, 10] = 6.43392746015763530355970484046e-1

_A8[12, 0] = 5.42937341165687622380535766363e-2
_A8[12, 5] = 4.45031289275240888144113950566
_A8[12, 6] = 1.89151789931450038304281599044
_A8[12, 7] = -5.8012039600105847814672114227
_A8[12, 8] = 3.1116436695781989440891606237e-1
_A8[12, 9] = -1.52160949662516078556178806805e-1
_A8[12, 10] = 2.01365400804030348374776537501e-1
_A8[12, 11] = 4.47106157277725905176885569043e-2

_A8[13, 0] = 5.61675022830479523392909219681e-2
_A8[13, 6] = 2.53500210216624811088794765333e-1
_A8[13, 7] = -2.46239037470802489917441475441e-1
_A8[13, 8] = -1.24191423263816360469010140626e-1
_A8[13, 9] = 1.5329179827876569731206322685e-1
_A8[13, 10] = 8.20105229563468988491666602057e-3
_A8[13, 11] = 7.56789766054569976138603589584e-3
_A8[13, 12] = -8.298e-3

_A8[14, 0] = 3.18346481635021405060768473261e-2
_A8[14, 5] = 2.83009096723667755288322961402e-2
_A8[14, 6] = 5.35419883074385676223797384372e-2
_A8[14, 7] = -5.49237485713909884646569340306e-2
_A8[14, 10] = -1.08347328697249322858509316994e-4
_A8[14, 11] = 3.82571090835658412954920192323e-4
_A8[14, 12] = -3.40465008687404560802977114492e-4
_A8[14, 13] = 1.41312443674632500278074618366e-1

_A8[15, 0] = -4.28896301583791923408573538692e-1
_A8[15, 5] = -4.69762141536116384314449447206
_A8[15, 6] = 7.68342119606259904184240953878
_A8[15, 7] = 4.06898981839711007970213554331
_A8[15, 8] = 3.56727187455281109270669543021e-1
_A8[15, 12] = -1.39902416515901462129418009734e-3
_A8[15, 13] = 2.9475147891527723389556272149
_A8[15, 14] = -9.15095847217987001081870187138


_B8 = _A8[_N_STAGES, :_N_STAGES].copy()

_E83 = np.zeros(_N_STAGES + 1)
_E83[:-1] = _B8
_E83[0] -= 0.244094488188976377952755905512
_E83[8] -= 0.733846688281611857341361741547
_E83[11] -= 0.220588235294117647058823529412e-1

_E85 = np.zeros(_N_STAGES + 1)
_E85[0] = 0.1312004499419488073250102996e-1
_E85[5] = -0.1225156446376204440720569753e+1
_E85[6] = -0.4957589496572501915214079952
_E85[7] = 0.1664377182454986536961530415e+1
_E85[8] = -0.3503288487499736816886487290
_E85[9] = 0.3341791187130174790297318841
_E85[10] = 0.8192320648511571246570742613e-1
_E85[11] = -0.2235530786388629525884427845e-1

# the dense output's last 4 coefficient rows (the first 3 come from y_old, y_new, f_old, f_new)
_P8 = np.zeros((_INTERPOLATOR_POWER - 3, _N_STAGES_EXTENDED))
_P8[0, 0] = -0.84289382761090128651353491142e+1
_P8[0, 5] = 0.56671495351937776962531783590
_P8[0, 6] = -0.30689499459498916912797304727e+1
_P8[0, 7] = 0.23846676565120698287728149680e+1
_P8[0, 8] = 0.21170345824450282767155149946e+1
_P8[0, 9] = -0.87139158377797299206789907490
_P8[0, 10] = 0.22404374302607882758541771650e+1
_P8[0, 11] = 0.63157877876946881815570249290
_P8[0, 12] = -0.88990336451333310820698117400e-1
_P8[0, 13] = 0.18148505520854727256656404962e+2
_P8[0, 14] = -0.91946323924783554000451984436e+1
_P8[0, 15] = -0.44360363875948939664310572000e+1

_P8[1, 0] = 0.10427508642579134603413151009e+2
_P8[1, 5] = 0.24228349177525818288430175319e+3
_P8[1, 6] = 0.16520045171727028198505394887e+3
_P8[1, 7] = -0.37454675472269020279518312152e+3
_P8[1, 8] = -0.22113666853125306036270938578e+2
_P8[1, 9] = 0.77334326684722638389603898808e+1
_P8[1, 10] = -0.30674084731089398182061213626e+2
_P8[1, 11] = -0.93321305264302278729567221706e+1
_P8[1, 12] = 0.15697238121770843886131091075e+2
_P8[1, 13] = -0.31139403219565177677282850411e+2
_P8[1, 14] = -0.93529243588444783865713862664e+1
_P8[1, 15] = 0.35816841486394083752465898540e+2

_P8[2, 0] = 0.19985053242002433820987653617e+2
_P8[2, 5] = -0.38703730874935176555105901742e+3
_P8[2, 6] = -0.18917813819516756882830838328e+3
_P8[2, 7] = 0.52780815920542364900561016686e+3
_P8[2, 8] = -0.11573902539959630126141871134e+2
_P8[2, 9] = 0.68812326946963000169666922661e+1
_P8[2, 10] = -0.10006050966910838403183860980e+1
_P8[2, 11] = 0.77771377980534432092869265740
_P8[2, 12] = -0.27782057523535084065932004339e+1
_P8[2, 13] = -0.60196695231264120758267380846e+2
_P8[2, 14] = 0.84320405506677161018159903784e+2
_P8[2, 15] = 0.11992291136182789328035130030e+2

_P8[3, 0] = -0.25693933462703749003312586129e+2
_P8[3, 5] = -0.15418974869023643374053993627e+3
_P8[3, 6] = -0.23152937917604549567536039109e+3
_P8[3, 7] = 0.35763911791061412378285349910e+3
_P8[3, 8] = 0.93405324183624310003907691704e+2
_P8[3, 9] = -0.37458323136451633156875139351e+2
_P8[3, 10] = 0.10409964950896230045147246184e+3
_P8[3, 11] = 0.29840293426660503123344363579e+2
_P8[3, 12] = -0.43533456590011143754432175058e+2
_P8[3, 13] = 0.96324553959188282948394950600e+2
_P8[3, 14] = -0.39177261675615439165231486172e+2
_P8[3, 15] = -0.14972683625798562581422125276e+3

# the two error estimators, stacked: row 0 = E3 (3rd order), row 1 = E5 (5th order)
_E8 = np.array([_E83, _E85])

MAX_GUARDS = 4

SAMPLES = 8
"""Interior points x = 1/9 .. 8/9 of each DOP853 step at which the guards are screened for
a dip below zero, and which a recorded run stores (in an event step, as many points evenly
spaced before the event)."""


@njit(cache=True)
def _dense(y_old, h, K, P, x, out):
    """Dense output y(t_old + x h) from the stages ``K`` (7 x n)."""
    n = y_old.shape[0]
    x2 = x * x
    x3 = x2 * x
    x4 = x3 * x
    for i in range(n):
        acc = 0.0
        for j in range(7):
            kj = K[j, i]
            acc += kj * (P[j, 0] * x + P[j, 1] * x2 + P[j, 2] * x3 + P[j, 3] * x4)
        out[i] = y_old[i] + h * acc


@njit(cache=True)
def _hermite(y_old, F, x, out):
    """The cubic Hermite interpolant y_old + x (F0 + (1 - x) (F1 + x F2)) of a DOP853 step."""
    n = y_old.shape[0]
    for i in range(n):
        out[i] = y_old[i] + x * (F[0, i] + (1.0 - x) * (F[1, i] + x * F[2, i]))


@njit(cache=True)
def _dense8(y_old, F, x, out):
    """DOP853's 7th-order dense output y(t_old + x h) from its coefficients ``F`` (7 x n).

    scipy's nested form,
    y_old + x (F0 + (1 - x) (F1 + x (F2 + (1 - x) (F3 + x (F4 + (1 - x) (F5 + x F6)))))).
    """
    n = y_old.shape[0]
    m = F.shape[0]
    for i in range(n):
        acc = 0.0
        for r in range(m - 1, -1, -1):
            acc += F[r, i]
            if (m - 1 - r) % 2 == 0:
                acc *= x
            else:
                acc *= 1.0 - x
        out[i] = y_old[i] + acc


@njit(cache=True, inline="always")
def _dense_any(y_old, h, K, P, F, x, out):
    """The dense output of either scheme: DOPRI5's from its stages ``K`` (``F`` empty),
    DOP853's from its coefficients ``F``."""
    if F.shape[0] == 0:
        _dense(y_old, h, K, P, x, out)
    else:
        _dense8(y_old, F, x, out)


@njit(cache=True, inline="always")
def _arm(g):
    """A guard starting at its boundary (below zero) is armed: it counts as zero."""
    for i in range(MAX_GUARDS):
        if g[i] < 0.0:
            g[i] = 0.0


@njit(cache=True, inline="always")
def _push(record, rec_t, rec_y, rec_phase, rec_psi, n_rec, t, y, phase, psi):
    """Append a point to the record (while it has room); returns the new ``n_rec``."""
    if record and n_rec < rec_t.shape[0]:
        rec_t[n_rec] = t
        rec_y[n_rec] = y
        rec_phase[n_rec] = phase
        rec_psi[n_rec] = psi
        n_rec += 1
    return n_rec


@njit(inline="always")  # not cached: numba cannot cache functions taking functions
def _start(rhs, guards, phase, t, y, psi, p, K, g_old, t0, t1):
    """First stage, armed guards, first breakpoint and initial step of a run.

    Returns ``(h, t_bp, t_last_bp)``; fills ``K[0]`` with f(t, y) (one evaluation).
    """
    rhs(phase, t, y, psi, p, K[0])
    # initial step size (Hairer's rule, simplified)
    span = t1 - t0
    h = min(span, 1e-3)
    guards(phase, t, y, psi, p, g_old)
    _arm(g_old)
    t_bp = next_breakpoint(t, psi, p)
    t_last_bp = t1 - 1e-12 * max(1.0, abs(t1))  # a breakpoint past this is t1 itself
    return h, t_bp, t_last_bp


@njit(cache=True, inline="always")
def _clip(t, t1, h, steps, max_steps, t_bp, t_last_bp):
    """The next step's size, ending on ``t1`` or exactly on the next breakpoint of the clocks.

    Returns ``(status, h, h_free, t_new, clipped)``: ``status`` > 0 ends the run
    (too many steps, or a step too small); ``h_free`` is the size before the clip.
    """
    if steps >= max_steps:
        return st.MAX_STEPS, h, h, t, False
    if h > t1 - t:
        h = t1 - t
    if h < 1e-14 * max(1.0, abs(t)):
        return st.STEP_TOO_SMALL, h, h, t, False
    # a step ends exactly on the next breakpoint of the clocks
    h_free = h
    t_new = t + h
    clipped = t_bp < t_last_bp and t_new >= t_bp
    if clipped:
        h = t_bp - t
        t_new = t_bp
    return 0, h, h_free, t_new, clipped


@njit(cache=True, inline="always")
def _crossings(g_old, g_new, x_hi, g_hi):
    """Mark the guards that change sign over the step (``x_hi`` = 1, else 2); any?"""
    crossed = False
    for k in range(MAX_GUARDS):
        x_hi[k] = 2.0
        if g_old[k] >= 0.0 and g_new[k] < 0.0:
            x_hi[k] = 1.0
            g_hi[k] = g_new[k]
            crossed = True
    return crossed


@njit(inline="always")  # not cached: numba cannot cache functions taking functions
def _locate(guards, phase, t, h, y, psi, p, K, P, F, g_old, x_hi, g_hi, yd, g_tmp):
    """The first guard crossing inside the step, on the dense output.

    Each guard ``k`` with ``x_hi[k] <= 1`` is below zero at ``x_hi[k]`` (value
    ``g_hi[k]``) of the step; its crossing is located on [0, x_hi]. Returns
    ``(first, x_first)``: the guard crossing first (-1 if none) and where, as a
    fraction of the step (the first point past the boundary).
    """
    first = -1
    x_first = 2.0
    for k in range(MAX_GUARDS):
        if x_hi[k] <= 1.0:
            # Illinois false position on x in [0, x_hi], with a bisection
            # every third iteration so the bracket always shrinks
            a = 0.0
            fa = g_old[k]
            b = x_hi[k]
            fb = g_hi[k]
            side = 0
            for it in range(200):
                if it % 3 == 2:
                    xr = 0.5 * (a + b)
                    bis = True
                else:
                    xr = (a * fb - b * fa) / (fb - fa)
                    bis = False
                _dense_any(y, h, K, P, F, xr, yd)
                guards(phase, t + xr * h, yd, psi, p, g_tmp)
                fr = g_tmp[k]
                if fr < 0.0:
                    b = xr
                    fb = fr
                    if side == -1 and not bis:
                        fa *= 0.5
                    side = -1
                else:
                    a = xr
                    fa = fr
                    if side == 1 and not bis:
                        fb *= 0.5
                    side = 1
                if fr == 0.0:
                    b = xr  # landed on the boundary itself
                    break
                if (b - a) * h < 1e-16 * max(1.0, abs(t)):
                    break
            xr = b  # the first point past the boundary
            if xr < x_first:
                x_first = xr
                first = k
    return first, x_first


@njit(inline="always")  # not cached: numba cannot cache functions taking functions
def _event(rhs, guards, reset, first, x_first, phase, t, h, y, psi, p, K, P, F, yd, g_old,
           max_touchdowns, n_td, n_sw, nfev, record, rec_t, rec_y, rec_phase, rec_psi, n_rec,
           ev_t, ev_kind, n_ev):
    """Move to guard ``first``'s crossing at ``x_first`` of the step and apply its reset.

    Records both sides of the event and logs it; restarts the step (``K[0]``,
    armed ``g_old``) in the new phase. Returns ``(t, phase, psi, status, n_td,
    n_sw, nfev, n_rec, n_ev, t_bp)``; ``status`` > 0 ends the run.
    """
    t_ev = t + x_first * h
    _dense_any(y, h, K, P, F, x_first, yd)
    y[:] = yd
    t = t_ev
    n_rec = _push(record, rec_t, rec_y, rec_phase, rec_psi, n_rec, t, y, phase, psi)
    new_phase, kind, status = reset(phase, first, t, y, psi, p)
    if n_ev < 512:
        ev_t[n_ev] = t
        ev_kind[n_ev] = kind if status == 0 else -status
        n_ev += 1
    if status != 0:
        return t, phase, psi, status, n_td, n_sw, nfev, n_rec, n_ev, t
    phase = new_phase
    if kind == 1:
        n_td += 1
        if n_td > max_touchdowns:
            status = st.EARLY_TOUCHDOWN
    elif kind == 2:
        n_sw += 1
        psi += 0.5
        if psi >= 1.0:
            psi -= 1.0
    n_rec = _push(record, rec_t, rec_y, rec_phase, rec_psi, n_rec, t, y, phase, psi)
    rhs(phase, t, y, psi, p, K[0])
    nfev += 1
    guards(phase, t, y, psi, p, g_old)
    _arm(g_old)
    t_bp = next_breakpoint(t, psi, p)
    return t, phase, psi, status, n_td, n_sw, nfev, n_rec, n_ev, t_bp


@njit(cache=True, inline="always")
def _grow(h, err, expo, clipped, h_free):
    """The step size after an accepted step of error ``err`` (factor 0.9 err^expo in [0.2, 10])."""
    fac = 10.0 if err == 0.0 else min(10.0, max(0.2, 0.9 * err ** expo))
    h *= fac
    if clipped and h < h_free:
        h = h_free  # the clip, not the error, set the last step
    return h


@njit  # not cached: numba cannot cache functions taking functions (see below)
def integrate(rhs, guards, reset, y0, phase0, psi0, p, t0, t1, rtol, atol,
              max_touchdowns, record, max_steps):
    """Integrate the hybrid system from ``t0`` to ``t1``.

    Returns
    -------
    y, t, phase, psi, status, n_touchdown, n_switch, nfev, rec_t, rec_y, rec_phase,
    rec_psi, n_rec, ev_t, ev_kind, n_ev
        ``rec_*`` hold every accepted step (and both sides of every event)
        when ``record`` is true.
    """
    C = _C
    A = _A
    B = _B
    E = _E
    P = _P
    n = y0.shape[0]
    nerr = n  # components under error control
    y = y0.copy()
    t = t0
    phase = phase0
    psi = psi0
    K = np.zeros((7, n))
    ytmp = np.zeros(n)
    ynew = np.zeros(n)
    yd = np.zeros(n)
    g_old = np.zeros(MAX_GUARDS)
    g_new = np.zeros(MAX_GUARDS)
    g_tmp = np.zeros(MAX_GUARDS)
    F = np.zeros((0, n))  # no dense-output coefficients: DOPRI5's come from K
    x_hi = np.zeros(MAX_GUARDS)
    g_hi = np.zeros(MAX_GUARDS)
    nrec = max_steps + 64 if record else 1
    rec_t = np.zeros(nrec)
    rec_y = np.zeros((nrec, n))
    rec_phase = np.zeros(nrec, dtype=np.int64)
    rec_psi = np.zeros(nrec)
    ev_t = np.zeros(512)
    ev_kind = np.zeros(512, dtype=np.int64)
    n_ev = 0
    n_rec = _push(record, rec_t, rec_y, rec_phase, rec_psi, 0, t, y, phase, psi)
    n_td = 0
    n_sw = 0
    status = 0
    h, t_bp, t_last_bp = _start(rhs, guards, phase, t, y, psi, p, K, g_old, t0, t1)
    nfev = 1
    steps = 0
    while t < t1 and status == 0:
        status, h, h_free, t_new, clipped = _clip(t, t1, h, steps, max_steps, t_bp, t_last_bp)
        if status != 0:
            break
        # --- one Dormand-Prince step (FSAL: K[0] holds f(t, y)) ---
        for s in range(1, 6):
            for i in range(n):
                acc = 0.0
                for j in range(s):
                    acc += A[s, j] * K[j, i]
                ytmp[i] = y[i] + h * acc
            rhs(phase, t + C[s] * h, ytmp, psi, p, K[s])
        for i in range(n):
            acc = 0.0
            for j in range(6):
                acc += B[j] * K[j, i]
            ynew[i] = y[i] + h * acc
        rhs(phase, t_new, ynew, psi, p, K[6])
        nfev += 6
        err = 0.0
        for i in range(nerr):
            acc = 0.0
            for j in range(7):
                acc += E[j] * K[j, i]
            sc = atol + rtol * max(abs(y[i]), abs(ynew[i]))
            e = h * acc / sc
            err += e * e
        err = np.sqrt(err / nerr)
        if not np.isfinite(err):
            h *= 0.2
            steps += 1
            continue
        if err > 1.0:
            h *= max(0.2, 0.9 * err ** -0.2)
            steps += 1
            continue
        steps += 1
        # --- accepted: look for guard crossings inside the step ---
        guards(phase, t_new, ynew, psi, p, g_new)
        first = -1
        x_first = 2.0
        if _crossings(g_old, g_new, x_hi, g_hi):
            first, x_first = _locate(guards, phase, t, h, y, psi, p, K, P, F, g_old, x_hi, g_hi,
                                     yd, g_tmp)
        if first >= 0:
            t, phase, psi, status, n_td, n_sw, nfev, n_rec, n_ev, t_bp = _event(
                rhs, guards, reset, first, x_first, phase, t, h, y, psi, p, K, P, F, yd, g_old,
                max_touchdowns, n_td, n_sw, nfev, record, rec_t, rec_y, rec_phase, rec_psi,
                n_rec, ev_t, ev_kind, n_ev)
            if status != 0:
                break
            clipped = False
        else:
            t = t_new
            if clipped:
                t_bp = next_breakpoint(t, psi, p)
            y[:] = ynew
            for i in range(n):
                K[0, i] = K[6, i]
            for i in range(MAX_GUARDS):
                g_old[i] = g_new[i]
            n_rec = _push(record, rec_t, rec_y, rec_phase, rec_psi, n_rec, t, y, phase, psi)
        h = _grow(h, err, -0.2, clipped, h_free)
    return (y, t, phase, psi, status, n_td, n_sw, nfev, rec_t, rec_y, rec_phase, rec_psi,
            n_rec, ev_t, ev_kind, n_ev)



@njit  # not cached: numba cannot cache functions taking functions (see below)
def integrate_dop853(rhs, guards, reset, y0, phase0, psi0, p, t0, t1, rtol, atol,
              max_touchdowns, record, max_steps):
    """:func:`integrate` with Dormand & Prince's 8(5,3) scheme (DOP853) instead of 5(4).

    The coefficients, error norm and step-size factors (safety 0.9, exponent
    -1/8, within [0.2, 10]) are those of ``scipy.integrate.DOP853``. A step costs
    12 right-hand sides (its last one, f(t + h, y_new), is the next step's
    first); the 3 further stages of the 7th-order dense output are computed only
    in steps in which some guard changed sign or dipped below zero and came back.
    The steps being about five times longer than DOPRI5's, the guards are also
    screened at :data:`SAMPLES` points inside every step (on the cubic Hermite
    interpolant, which costs no right-hand side), and a recorded run stores these
    points too (the event margins are read off the record), so that a record
    shows no guard below zero that the event detection did not see. Arguments
    and returns as :func:`integrate`, except that the record's arrays hold
    garbage past ``n_rec``; a recorded run computes the dense output in every step.
    """
    C = _C8
    A = _A8
    B = _B8
    E = _E8
    P = _P8
    n = y0.shape[0]
    nerr = n  # components under error control
    y = y0.copy()
    t = t0
    phase = phase0
    psi = psi0
    K = np.zeros((16, n))  # 12 stages, f(t + h, y_new), 3 dense-output stages
    F = np.zeros((7, n))  # dense-output coefficients of the current step
    ytmp = np.zeros(n)
    ynew = np.zeros(n)
    yd = np.zeros(n)
    g_old = np.zeros(MAX_GUARDS)
    g_new = np.zeros(MAX_GUARDS)
    g_tmp = np.zeros(MAX_GUARDS)
    x_hi = np.zeros(MAX_GUARDS)
    g_hi = np.zeros(MAX_GUARDS)
    # the record's buffers are not cleared (only the first n_rec rows are meaningful):
    # sized for SAMPLES + 1 points a step, clearing them would cost more than the run
    nrec = (SAMPLES + 1) * max_steps + 64 if record else 1
    rec_t = np.empty(nrec)
    rec_y = np.empty((nrec, n))
    rec_phase = np.empty(nrec, dtype=np.int64)
    rec_psi = np.empty(nrec)
    ev_t = np.zeros(512)
    ev_kind = np.zeros(512, dtype=np.int64)
    n_ev = 0
    n_rec = _push(record, rec_t, rec_y, rec_phase, rec_psi, 0, t, y, phase, psi)
    n_td = 0
    n_sw = 0
    status = 0
    h, t_bp, t_last_bp = _start(rhs, guards, phase, t, y, psi, p, K, g_old, t0, t1)
    nfev = 1
    steps = 0
    while t < t1 and status == 0:
        status, h, h_free, t_new, clipped = _clip(t, t1, h, steps, max_steps, t_bp, t_last_bp)
        if status != 0:
            break
        # --- one DOP853 step (K[0] holds f(t, y), the last step's f(t + h, y_new)) ---
        for s in range(1, 12):
            for i in range(n):
                acc = 0.0
                for j in range(s):
                    acc += A[s, j] * K[j, i]
                ytmp[i] = y[i] + h * acc
            rhs(phase, t + C[s] * h, ytmp, psi, p, K[s])
        for i in range(n):
            acc = 0.0
            for j in range(12):
                acc += B[j] * K[j, i]
            ynew[i] = y[i] + h * acc
        rhs(phase, t_new, ynew, psi, p, K[12])
        nfev += 12
        # scipy's DOP853 error norm: the 5th-order estimate, tempered by the 3rd
        e3 = 0.0
        e5 = 0.0
        for i in range(nerr):
            a3 = 0.0
            a5 = 0.0
            for j in range(13):
                a3 += E[0, j] * K[j, i]
                a5 += E[1, j] * K[j, i]
            sc = atol + rtol * max(abs(y[i]), abs(ynew[i]))
            a3 /= sc
            a5 /= sc
            e3 += a3 * a3
            e5 += a5 * a5
        if e5 == 0.0 and e3 == 0.0:
            err = 0.0
        else:
            err = h * e5 / np.sqrt((e5 + 0.01 * e3) * nerr)
        if not np.isfinite(err):
            h *= 0.2
            steps += 1
            continue
        if err > 1.0:
            h *= max(0.2, 0.9 * err ** -0.125)
            steps += 1
            continue
        steps += 1
        # --- accepted: look for guard crossings inside the step ---
        guards(phase, t_new, ynew, psi, p, g_new)
        # the far end x_hi of the bracket of each guard's crossing: the step's end
        # for a sign change over the step; for a guard >= 0 at both ends, the first
        # of the SAMPLES interior points of the cubic Hermite interpolant (the
        # first 3 rows of F: free) where it is below zero (a dip inside the step),
        # if the dense output confirms it
        for i in range(n):
            dy = ynew[i] - y[i]
            F[0, i] = dy
            F[1, i] = h * K[0, i] - dy
            F[2, i] = 2.0 * dy - h * (K[12, i] + K[0, i])
        crossed = _crossings(g_old, g_new, x_hi, g_hi)
        dipped = False
        for q in range(1, SAMPLES + 1):
            xq = q / (SAMPLES + 1)
            _hermite(y, F, xq, yd)
            guards(phase, t + xq * h, yd, psi, p, g_tmp)
            for k in range(MAX_GUARDS):
                if g_old[k] >= 0.0 and x_hi[k] > 1.5 and g_tmp[k] < 0.0:
                    x_hi[k] = xq
                    dipped = True
        if crossed or dipped or record:
            # an event is to be located (or the step sampled): the 3 extra stages
            # of the dense output
            for s in range(13, 16):
                for i in range(n):
                    acc = 0.0
                    for j in range(s):
                        acc += A[s, j] * K[j, i]
                    ytmp[i] = y[i] + h * acc
                rhs(phase, t + C[s] * h, ytmp, psi, p, K[s])
            nfev += 3
            for i in range(n):
                for r in range(4):
                    acc = 0.0
                    for j in range(16):
                        acc += P[r, j] * K[j, i]
                    F[3 + r, i] = h * acc
        if dipped:
            for k in range(MAX_GUARDS):
                if x_hi[k] < 1.0:
                    _dense8(y, F, x_hi[k], yd)
                    guards(phase, t + x_hi[k] * h, yd, psi, p, g_tmp)
                    if g_tmp[k] < 0.0:
                        g_hi[k] = g_tmp[k]
                    else:
                        x_hi[k] = 2.0
        first = -1
        x_first = 2.0
        if crossed or dipped:
            first, x_first = _locate(guards, phase, t, h, y, psi, p, K, P, F, g_old, x_hi, g_hi,
                                     yd, g_tmp)
        if record:  # the screened points (in an event step, as many before the event)
            x_end = x_first if first >= 0 else 1.0
            for q in range(1, SAMPLES + 1):
                xq = x_end * q / (SAMPLES + 1)
                if n_rec < nrec:
                    _dense8(y, F, xq, yd)
                    n_rec = _push(record, rec_t, rec_y, rec_phase, rec_psi, n_rec, t + xq * h,
                                  yd, phase, psi)
        if first >= 0:
            t, phase, psi, status, n_td, n_sw, nfev, n_rec, n_ev, t_bp = _event(
                rhs, guards, reset, first, x_first, phase, t, h, y, psi, p, K, P, F, yd, g_old,
                max_touchdowns, n_td, n_sw, nfev, record, rec_t, rec_y, rec_phase, rec_psi,
                n_rec, ev_t, ev_kind, n_ev)
            if status != 0:
                break
            clipped = False
        else:
            t = t_new
            if clipped:
                t_bp = next_breakpoint(t, psi, p)
            y[:] = ynew
            for i in range(n):
                K[0, i] = K[12, i]
            for i in range(MAX_GUARDS):
                g_old[i] = g_new[i]
            n_rec = _push(record, rec_t, rec_y, rec_phase, rec_psi, n_rec, t, y, phase, psi)
        h = _grow(h, err, -0.125, clipped, h_free)
    return (y, t, phase, psi, status, n_td, n_sw, nfev, rec_t, rec_y, rec_phase, rec_psi,
            n_rec, ev_t, ev_kind, n_ev)



@njit  # not cached: numba cannot cache functions taking functions (see below)
def guards_along(guards, rec_t, rec_y, rec_phase, rec_psi, n_rec, p):
    """The guards at the first ``n_rec`` recorded points of a run, an ``(n_rec, 4)`` array.

    ``rec_*`` and ``n_rec`` are the record :func:`integrate` returns; row ``i``
    holds the guard values at recorded point ``i`` (its phase, time, state and
    clock offset), exactly as the engine evaluates them.
    """
    G = np.empty((n_rec, MAX_GUARDS))
    for i in range(n_rec):
        guards(rec_phase[i], rec_t[i], rec_y[i], rec_psi[i], p, G[i])
    return G

# ---------------------------------------------------------------------------
# Specialisation. numba cannot cache a function that takes other compiled
# functions as arguments, so ``integrate`` above would be recompiled in every
# process (about 10 s). For each model module we therefore generate a copy of
# it in which rhs/guards/reset are module globals; that copy is cached on disk.
# A module that defines ``jac`` (exact df/dy) gets the variational right-hand
# side that calls it; the others the forward-difference one. Each copy is of
# the scheme named in METHODS (the one giving that model's cheapest map at equal
# accuracy), for the plain and the variational integrator alike. The helpers
# the integrators call are written out too (those taking functions bound twice,
# to the model and to the variational functions), so that a change to any of
# them changes the copy and so invalidates numba's cache of it.
# ``python -m frontal.dynamics.engine`` rewrites the copies; a test checks they are current.
# ---------------------------------------------------------------------------
SPECIALISED = {"rigid": "frontal/dynamics/models/_engine_rigid.py",
               "extended": "frontal/dynamics/models/_engine_extended.py"}

INTEGRATORS = {"dopri5": integrate, "dop853": integrate_dop853}
"""The generic integrators by scheme name (same arguments and returns)."""

METHODS = {"rigid": "dop853", "extended": "dop853"}
"""The scheme of each model module's specialised integrators (a key of :data:`INTEGRATORS`)."""

_COEFFICIENTS = {"dopri5": "_A, _B, _C, _E, _P, _dense, _dense8",
                 "dop853": "_A8, _B8, _C8, _E8, _P8, _dense, _dense8, _hermite"}

_HELPERS = (_dense_any, _arm, _push, _clip, _crossings, _grow)
"""The integrators' helpers that take no functions (copied as they are)."""

_BOUND_HELPERS = (_start, _locate, _event)
"""The integrators' helpers that take rhs/guards/reset (bound like the integrators)."""


def _bind(src: str, calls: dict, name: str | None = None, suffix: str = "") -> str:
    """Drop the leading function-valued parameters and rename the calls.

    The bound helpers' copies are named with ``suffix``, and so are the calls
    to them (which drop their function arguments too).
    """
    import re

    src = src.replace("@njit  # not cached: numba cannot cache functions taking functions "
                      "(see below)", "@njit(cache=True)")
    src = src.replace('@njit(inline="always")  # not cached: numba cannot cache functions '
                      "taking functions", '@njit(cache=True, inline="always")')
    src = re.sub(r"def (\w+)\((?:(?:rhs|jac|guards|reset), )+",
                 lambda m: f"def {name or m.group(1) + suffix}(", src, count=1)
    helpers = "|".join(f.__name__ for f in _BOUND_HELPERS)
    src = re.sub(rf"\b({helpers})\((\s*)(?:(?:rhs|guards|reset), )+",
                 lambda m: f"{m.group(1)}{suffix}({m.group(2)}", src)
    for old, new in calls.items():
        src = re.sub(rf"\b{old}\(", f"{new}(", src)
    return src


def _model_digest(model_module: str) -> str:
    """A digest of the model module's source and of the package modules it imports from.

    numba's on-disk cache of a function is keyed by its own source file only, not
    by the files of the compiled functions it calls: written into the generated
    copy, the digest makes a change to the model's equations, guards or resets
    change the copy too (and so recompile it), and the test that the copies are
    current fails until they are regenerated.
    """
    import ast
    import hashlib
    from pathlib import Path

    base = Path(__file__).parent
    seen, todo = [], [base / "models" / f"{model_module}.py"]
    while todo:
        path = todo.pop()
        if path in seen or not path.exists():
            continue
        seen.append(path)
        for node in ast.parse(path.read_text()).body:
            if isinstance(node, ast.ImportFrom) and node.level >= 1:
                root = path.parent
                for _ in range(node.level - 1):
                    root = root.parent
                if node.module:
                    todo.append(root.joinpath(*node.module.split(".")).with_suffix(".py"))
                else:
                    todo.extend(root / f"{a.name}.py" for a in node.names)
    h = hashlib.sha256()
    for path in sorted(seen):
        if base in path.parents:  # the dynamics package only
            h.update(path.read_bytes())
    return h.hexdigest()[:16]


def specialised_source(model_module: str, method: str | None = None) -> str:
    """Source of ``integrate`` (its variational twin and ``guards_along``) bound to a model module.

    The integrators' helpers come along: :data:`_HELPERS` as they are,
    :data:`_BOUND_HELPERS` bound twice (to the model, and with the suffix
    ``_variational`` to the variational functions).

    ``method`` (default :data:`METHODS` of the module) names the scheme; the
    copy records it as ``METHOD``.

    A module that defines ``jac`` (the exact df/dy) gets
    :func:`~frontal.dynamics.variational.var_rhs_exact` as its ``var_rhs``; the others
    the forward-difference :func:`~frontal.dynamics.variational.var_rhs`.
    """
    import ast
    import inspect
    from pathlib import Path

    from . import variational as var

    method = METHODS[model_module] if method is None else method
    integ = INTEGRATORS[method]
    tree = ast.parse((Path(__file__).parent / "models" / f"{model_module}.py").read_text())
    exact = any(isinstance(node, ast.FunctionDef) and node.name == "jac" for node in tree.body)
    plain = {"rhs": "_rhs", "guards": "_guards", "reset": "_reset"}
    variational = {"rhs": "var_rhs", "guards": "var_guards", "reset": "var_reset"}
    if exact:
        var_rhs = _bind(inspect.getsource(var.var_rhs_exact), {**plain, "jac": "_jac"},
                        name="var_rhs")
        imports = (f"from ..variational import H_REL, _dim\n"
                   f"from .{model_module} import guards as _guards, jac as _jac, "
                   "reset as _reset, rhs as _rhs\n\n")
    else:
        var_rhs = _bind(inspect.getsource(var.var_rhs), plain)
        imports = (f"from ..variational import H_FWD, H_REL, _dim\n"
                   f"from .{model_module} import guards as _guards, reset as _reset, "
                   "rhs as _rhs\n\n")
    chunks = [
        '"""Generated by ``python -m frontal.dynamics.engine`` from frontal/dynamics/engine.py and\n'
        'frontal/dynamics/variational.py: do not edit."""\n'
        f"# model sources: {_model_digest(model_module)}\n"
        "import numpy as np\n"
        "from .._jit import njit\n\n"
        "from .. import status as st\n"
        f"from ..engine import MAX_GUARDS, {_COEFFICIENTS[method]}\n"
        "from ..gait import next_breakpoint\n" + imports
        + f"METHOD = {method!r}\n"
        '"""The scheme of these integrators (a key of ``frontal.dynamics.engine.INTEGRATORS``)."""\n'
        # written out, not imported: numba's cache of this file would not see it change
        + (f"SAMPLES = {SAMPLES}\n" if method == "dop853" else ""),
        *(inspect.getsource(f) for f in _HELPERS),
        *(_bind(inspect.getsource(f), plain) for f in _BOUND_HELPERS),
        _bind(inspect.getsource(integ), plain, name="integrate"),
        var_rhs,
        _bind(inspect.getsource(var.var_guards), plain),
        _bind(inspect.getsource(var.var_reset), plain),
        *(_bind(inspect.getsource(f), variational, suffix="_variational")
          for f in _BOUND_HELPERS),
        # the sensitivities ride along: error control on the state only
        _bind(inspect.getsource(integ), variational, name="integrate_variational",
              suffix="_variational").replace(
                  "nerr = n  # components under error control", "nerr = _dim(n)"),
    ]
    # the guards along a recorded run (event margins)
    chunks.append(_bind(inspect.getsource(guards_along), plain))
    return "\n\n".join(chunks)


if __name__ == "__main__":  # pragma: no cover
    from pathlib import Path

    root = Path(__file__).resolve().parents[2]
    for mod, path in SPECIALISED.items():
        (root / path).write_text(specialised_source(mod))
        print(f"wrote {path}")
