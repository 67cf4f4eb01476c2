"""Command line: ``python -m frontal {orbit,min-frequency,design,predict,reproduce} ...``.

Bad input prints one line naming the problem and exits with status 2; an output
that cannot be written one line and status 1; a closed pipe ends quietly.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import sys

from .dynamics.params import ModelParams


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, exit 2, no traceback
        self.exit(2, f"{self.prog}: error: {message}\n")


def _add_params(sp, models=True):
    g = sp.add_argument_group("model parameters (SI units)")
    if models:
        g.add_argument("--model", default="fixed-hip",
                       help="fixed-hip (default), fixed-ankle or extended")
    g.add_argument("--mass", type=float, required=True, help="total mass m (kg)")
    g.add_argument("--stiffness", type=float, required=True, help="leg stiffness k (N/m)")
    g.add_argument("--leg-length", type=float, required=True, help="stance neutral length l0 (m)")
    g.add_argument("--hip-width", type=float, required=True, help="hip width w (m)")
    g.add_argument("--torso-offset", type=float, default=0.2, help="torso offset d (m), 0.2")
    g.add_argument("--damping-ratio", type=float, default=0.1, help="leg damping ratio, 0.1")
    g.add_argument("--retraction", type=float, default=0.2, help="retraction / l0, 0.2")
    g.add_argument("--swing-fraction", type=float, default=0.4, help="swing fraction s, 0.4")
    g.add_argument("--gyration-radius", type=float, default=0.0, help="torso r_g (m), 0")
    g.add_argument("--profile", default="quintic", help="quintic (default) or sinusoid")
    g.add_argument("--control", type=float, default=None, metavar="KP",
                   help="active stance control with proportional gain KP (N m/rad)")
    sp.add_argument("--json", action="store_true", help="print JSON instead of a summary")


def _params(a) -> ModelParams:
    return ModelParams(mass=a.mass, stiffness=a.stiffness, leg_length=a.leg_length,
                       hip_width=a.hip_width, torso_offset=a.torso_offset,
                       damping_ratio=a.damping_ratio, retraction=a.retraction,
                       swing_fraction=a.swing_fraction, gyration_radius=a.gyration_radius,
                       profile=a.profile)


def _control(a):
    return None if a.control is None else {"kp": a.control}


def _clean(d):
    out = {}
    for k, v in d.items():
        if hasattr(v, "item"):
            v = v.item()
        if isinstance(v, float) and not math.isfinite(v):
            v = None
        out[k] = v
    return out


def cmd_orbit(a):
    from .analysis import predict
    from .dynamics.models import canonical_name
    from .analysis.orbits import periodic_orbit

    p = _params(a)
    model = canonical_name(a.model)
    r = periodic_orbit(p, model, a.omega, control=_control(a))
    d = _clean(r.to_dict())
    d["multipliers"] = [[float(m.real), float(m.imag)] for m in r.multipliers]
    if a.json:
        print(json.dumps(d, indent=2))
        return 0
    print(f"model            {model}")
    print(f"stride frequency {a.omega:.3f} rad/s ({a.omega / (2 * math.pi):.3f} Hz)")
    print(f"walking cycle    {'yes' if r.exists else 'no: ' + r.reason}")
    if r.exists:
        mus = ", ".join(f"{abs(m):.4f}" for m in r.multipliers)
        print(f"largest |mu|     {r.max_multiplier:.5f}  ({r.crossing})  -> "
              f"{'STABLE' if r.stable else 'unstable'}")
        print(f"|multipliers|    {mus}")
        print(f"residual         {r.residual:.2e}")
        print(f"step width       {r.step_width:.4f} m")
        dur = r.durations
        print(f"single/double    {dur['single_support']:.4f} s / {dur['double_support']:.4f} s")
        print(f"section state    " + ", ".join(f"{n}={v:.5g}" for n, v in
                                              zip(r.state_names, r.state)))
    print(f"paper's omega_s,min prediction (omega_n + omega_p): "
          f"{predict.min_stride_frequency(p):.3f} rad/s")
    return 0


def _min_summary(p, model, r):
    from .analysis import predict

    pred = predict.min_stride_frequency(p)
    lines = [f"model                  {model}"]
    if r.found:
        lines.append(f"omega_s,min (computed) {r.omega:.3f} rad/s ({r.omega_hz:.3f} Hz), "
                     f"bracket [{r.bracket[0]:.3f}, {r.bracket[1]:.3f}]")
        lines.append(f"omega_n + omega_p      {pred:.3f} rad/s (paper eq. 5), difference "
                     f"{r.omega - pred:+.3f} rad/s ({100 * (r.omega - pred) / pred:+.1f} %)")
        how = (f"multiplier crossed ({r.crossing})" if r.crossing in ("flip", "fold", "torus")
               else r.reason)
        lines.append(f"below the edge         {how}")
        up = ("none below the scan top %.1f rad/s" % r.omega_max if not math.isfinite(r.upper_edge)
              else f"{r.upper_edge:.3f} rad/s")
        lines.append(f"upper edge of band     {up}")
        if r.n_bands > 1:
            lines.append(f"stable bands           {r.bands_text()}")
    lines.append(f"search resolves        scanned down to {r.lowest_scanned:.3f} rad/s; edges to "
                 f"{r.resolution:.3g} rad/s; bands and gaps from {r.width:.3g} rad/s wide")
    u = r.unresolved
    if len(u):
        w = u.loc[u.resolution.idxmax()]
        lines.append(f"coarse steps           {len(u)} coarser than the branch's curves (worst "
                     f"[{w.omega:.3f}, {w.omega_from:.3f}] rad/s); --refine samples them finer")
    if not r.found:
        lines.append(f"no stable cycle found: {r.reason}")
        lines.append(f"omega_n + omega_p      {pred:.3f} rad/s (paper eq. 5)")
    return "\n".join(lines)


def cmd_min_frequency(a):
    from .dynamics.models import canonical_name
    from .analysis.search import min_stride_frequency

    p = _params(a)
    model = canonical_name(a.model)
    r = min_stride_frequency(p, model, control=_control(a), resolution=a.resolution,
                             refine=a.refine)
    if a.json:
        from .analysis import predict

        d = _clean(r.to_dict())
        d["prediction"] = predict.min_stride_frequency(p)
        d["coarse_steps"] = [_clean(x) for x in r.unresolved.to_dict("records")]
        print(json.dumps(d, indent=2))
    else:
        print(_min_summary(p, model, r))
    return 0


def cmd_design(a):
    from .analysis.design import design_table

    from .dynamics.models import MODEL_NAMES, canonical_name

    p = _params(a)
    models = MODEL_NAMES if a.models == "all" else [canonical_name(m) for m in a.models.split(",")]
    df = design_table(p, control=_control(a), models=models)
    if a.json:
        print(df.to_json(orient="records", indent=2))
    else:
        print(df.to_string(index=False, float_format=lambda v: f"{v:.3f}"))
    return 0


def cmd_predict(a):
    """``predict``: eq. 5, the bounce's resonance edge omega_b and (``--compute``) omega_s,min."""
    from .analysis import predict

    p = _params(a)
    eq5 = predict.min_stride_frequency(p)
    b = predict.bounce_resonance(p)
    groups = predict.bounce_groups(p)
    out = {"eq5": eq5, "omega_n": p.natural_frequency, "omega_p": p.pendulum_frequency,
           "omega_b": b.omega, "omega_b_bracket": list(b.bracket), "omega_b_reason": b.reason,
           "retraction_over_sag": groups["retraction_over_sag"], "computed": {}}
    if a.compute:
        from .analysis.search import min_stride_frequency

        for model in ("fixed_hip", "fixed_ankle"):
            r = min_stride_frequency(p, model, control=_control(a))
            out["computed"][model] = {"omega_min": r.omega, "crossing": r.crossing,
                                      "reason": r.reason, "found": r.found}
    if a.json:
        out["computed"] = {k: _clean(v) for k, v in out["computed"].items()}
        print(json.dumps(_clean(out), indent=2))
        return 0
    print(f"eq. 5             {eq5:8.3f} rad/s  the paper's fit: omega_n + omega_p = "
          f"{p.natural_frequency:.3f} + {p.pendulum_frequency:.3f} rad/s")
    if b.found:
        print(f"omega_b           {b.omega:8.3f} rad/s  derived: the upright bounce's multiplier pair "
              f"meets the negative real axis ({b.ratio:.4f} omega_n; D = "
              f"{groups['retraction_over_sag']:.3f})")
    else:
        print(f"omega_b                nan        no bounce resonance edge: {b.reason}")
    for model, r in out["computed"].items():
        name = model.replace("_", " ")
        if r["found"]:
            print(f"computed, {name:<11} {r['omega_min']:6.3f} rad/s  lower edge of the lowest "
                  f"stable band, by continuation ({r['crossing']} below it)")
        else:
            print(f"computed, {name:<11}    nan        no stable cycle found: {r['reason']}")
    return 0


def build_parser():
    ap = _Parser(prog="python -m frontal", description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="cmd", required=True, parser_class=_Parser)
    o = sub.add_parser("orbit", help="periodic orbit and multipliers at one stride frequency")
    _add_params(o)
    o.add_argument("--omega", type=float, required=True, help="stride frequency (rad/s)")
    mf = sub.add_parser("min-frequency", help="minimum stride frequency for stability")
    _add_params(mf)
    mf.add_argument("--resolution", type=float, default=0.01, help="rad/s, 0.01")
    mf.add_argument("--refine", action="store_true",
                    help="halve the continuation steps that are coarser than the branch's "
                         "multiplier and margin curves (slower)")
    d = sub.add_parser("design", help="stable band and margins for all three models")
    _add_params(d, models=False)
    d.add_argument("--models", default="all",
                   help="comma-separated models (default all: fixed-hip,fixed-ankle,extended)")
    pr = sub.add_parser("predict", help="predicted minimum stride frequency: eq. 5 and the "
                                         "bounce's resonance edge (fast), computed on request")
    _add_params(pr, models=False)
    pr.add_argument("--compute", action="store_true",
                    help="also compute omega_s,min of the fixed-hip and fixed-ankle models "
                         "(continuation, about a second)")
    r = sub.add_parser("reproduce", help="rerun book chapters (papermill) and build the book",
                       add_help=False)
    r.add_argument("rest", nargs=argparse.REMAINDER)
    return ap


EXIT_BROKEN_PIPE = 141
"""Exit status when the reader of the output went away (128 + SIGPIPE, as a shell reports)."""


def main(argv=None) -> int:
    """Run one command; returns its exit status.

    Bad input: one line, status 2. An output that cannot be written (a full
    disk, an unwritable file): one line, status 1. A reader that closed the
    pipe (``| head``): quietly, status :data:`EXIT_BROKEN_PIPE`.
    """
    argv = sys.argv[1:] if argv is None else list(argv)
    cmd = argv[0] if argv else ""
    try:
        rc = _main(argv)
        sys.stdout.flush()  # a full disk or a closed pipe shows here, not at exit
        return rc
    except BrokenPipeError:
        _silence_stdout()
        return EXIT_BROKEN_PIPE
    except OSError as exc:
        _silence_stdout()
        where = f" ({exc.filename})" if getattr(exc, "filename", None) else ""
        print(f"python -m frontal {cmd}: error: {exc.strerror or exc}{where}", file=sys.stderr)
        return 1


def _silence_stdout() -> None:
    """Point stdout at /dev/null, so that the interpreter's last flush raises nothing."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)
    except (OSError, ValueError, AttributeError):
        pass


def _main(argv) -> int:
    from .analysis.sweeps import tie_to_parent

    tie_to_parent()  # a command a study starts ends with the study
    if argv[:1] == ["reproduce"]:
        from .book.reproduce import main as reproduce_main

        return int(reproduce_main(argv[1:]) or 0)
    ap = build_parser()
    a = ap.parse_args(argv)
    try:
        return {"orbit": cmd_orbit, "min-frequency": cmd_min_frequency,
                "design": cmd_design, "predict": cmd_predict}[a.cmd](a)
    except (ValueError, TypeError) as exc:
        print(f"python -m frontal {a.cmd}: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
