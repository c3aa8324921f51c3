"""The command line of the design: ``python -m fricsym design --J ... --tau-C ... --t-s ... --out DIR``.

Prints the per-gain table of :func:`fricsym.design.design`, and writes it as ``design.csv``
with the chart ``design.png`` (:meth:`DesignResult.plot`). Negative numbers reach the range
checks whether given as ``--J=-1`` or ``--J -1``.
"""

from __future__ import annotations

import argparse
import math
import sys as _sys
from pathlib import Path

import numpy as np

from .result import format_cell
from .sweep import design

__all__ = ["main"]


def _range(text: str) -> tuple[float, float, int | None]:
    """'lo:hi' or 'lo:hi:n' -> (lo, hi, n or None)."""
    parts = text.split(":")
    if len(parts) not in (2, 3):
        raise argparse.ArgumentTypeError(f"expected LO:HI or LO:HI:N, got {text!r}")
    try:
        lo, hi = float(parts[0]), float(parts[1])
        n = int(parts[2]) if len(parts) == 3 else None
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected numbers in LO:HI[:N], got {text!r}") from None
    if not (0 < lo < hi < math.inf):
        raise argparse.ArgumentTypeError(f"need 0 < LO < HI, got {text!r}")
    if n is not None and n < 1:
        raise argparse.ArgumentTypeError(f"need N >= 1, got {text!r}")
    return lo, hi, n


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="python -m fricsym design",
        description="Gain design of a sampled position loop with Coulomb friction, in physical units: per "
        "k_p the largest step that settles, the settling time, the final error band.",
    )
    what = parser.add_argument_group("the plant (a rotation: --J/--tau-C; a slide: --m/--f-C)")
    what.add_argument("--J", type=float, help="inertia [kg m^2]")
    what.add_argument("--tau-C", type=float, help="Coulomb friction torque [N m]")
    what.add_argument("--m", type=float, help="mass [kg]")
    what.add_argument("--f-C", type=float, help="Coulomb friction force [N]")
    what.add_argument("--b", type=float, default=0.0, help="viscous damping [N s/m] (default 0)")
    what.add_argument("--k", type=float, default=0.0, help="physical stiffness [N/m] (default 0)")
    loop = parser.add_argument_group("the controller")
    loop.add_argument("--t-s", type=float, required=True, help="sampling time [s]")
    loop.add_argument("--delay", type=int, default=0, choices=(0, 1), help="samples of delay (default 0)")
    loop.add_argument(
        "--kp-range",
        type=_range,
        default=None,
        help="LO:HI[:N] gains k_p, N log-spaced (default N = 20; default range: p = 1e-3 .. 4)",
    )
    loop.add_argument("--kd", type=float, default=0.0, help="derivative gain [N s/m] (default 0)")
    loop.add_argument(
        "--ki",
        "--k-i",
        dest="ki",
        type=float,
        default=0.0,
        help="integral gain [N/(m s)] (default 0); with --f-S > --f-C the table gives the hunting",
    )
    what.add_argument(
        "--f-S",
        "--tau-S",
        dest="f_S",
        type=float,
        default=None,
        help="static friction [N or N m], >= f_C (default: = f_C)",
    )
    loop.add_argument("--quantum", type=float, default=0.0, help="encoder resolution [m or rad] (default 0)")
    loop.add_argument(
        "--step",
        type=float,
        default=None,
        help="step for the settling runs [m or rad] (default: half the largest safe step)",
    )
    track = parser.add_argument_group("tracking a ramp")
    track.add_argument(
        "--ramp",
        type=float,
        default=None,
        help="speed of a ramp to follow [m/s or rad/s], > 0: adds the tracking error, smooth or stick-slip, "
        "and the critical velocity per gain (default: no ramp)",
    )
    track.add_argument(
        "--compensation",
        type=float,
        default=0.0,
        help="friction compensation added by the controller [N or N m], >= 0 (default 0)",
    )
    parser.add_argument("--out", type=Path, required=True, help="output folder (table and figure)")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    return parser


def _join_negative_values(argv: list[str]) -> list[str]:
    """``--J -1`` -> ``--J=-1``: argparse takes a token like ``-431e-7`` for an option, so a
    negative value would never reach the range checks; joined to its option it does."""
    out: list[str] = []
    for token in argv:
        if out and out[-1].startswith("--") and "=" not in out[-1] and token.startswith("-") and _is_number(token):
            out[-1] = f"{out[-1]}={token}"
        else:
            out.append(token)
    return out


def _is_number(text: str) -> bool:
    """A number, or numbers joined by ':' (the LO:HI[:N] of --kp-range)."""
    try:
        [float(part) for part in text.split(":")]
    except ValueError:
        return False
    return True


def main(argv: list[str] | None = None) -> int:
    """``python -m fricsym design``: print the per-gain table, write ``design.csv`` and ``design.png``."""
    parser = _parser()
    args = parser.parse_args(_join_negative_values(_sys.argv[1:] if argv is None else list(argv)))
    rotation = args.J is not None or args.tau_C is not None
    slide = args.m is not None or args.f_C is not None
    if rotation == slide:
        parser.error("give --J and --tau-C (a rotation) or --m and --f-C (a slide)")
    mass = args.J if rotation else args.m
    if mass is None or mass <= 0:
        parser.error(f"--{'J' if rotation else 'm'} must be > 0")
    if args.kp_range is None:
        lo, hi, n = 1e-3 * mass / args.t_s**2, 4.0 * mass / args.t_s**2, 20
    else:
        lo, hi, n = args.kp_range
        n = 20 if n is None else n
    gains = np.geomspace(lo, hi, n)
    plant = dict(J=args.J, tau_C=args.tau_C) if rotation else dict(m=args.m, f_C=args.f_C)
    try:
        static = {} if args.f_S is None else ({"tau_S": args.f_S} if rotation else {"f_S": args.f_S})
        result = design(
            **plant,
            t_s=args.t_s,
            k_p=gains,
            k_d=args.kd,
            k_i=args.ki,
            delay=args.delay,
            b=args.b,
            k=args.k,
            quantum=args.quantum,
            ramp=args.ramp,
            compensation=args.compensation,
            step=args.step,
            progress=not args.no_progress,
            **static,
        )
    except (ValueError, TypeError) as exc:
        parser.error(str(exc))
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "design.csv").write_text(result.to_table("csv"), encoding="utf-8")
    import matplotlib

    matplotlib.use("Agg")  # a command line writes files; no window
    fig = result.plot()
    fig.savefig(args.out / "design.png", dpi=110, bbox_inches="tight")
    print(result.to_table("text"), end="")
    lim = result.limits
    p_limit = (
        "no formula for this loop"
        if math.isnan(lim.p_control_k_p_max)
        else "no k_p > 0 is stable"
        if lim.p_control_k_p_max == 0.0
        else f"stable up to k_p = {format_cell(lim.p_control_k_p_max)} {result.gain_unit}"
    )
    print(
        f"gain limits without friction: P control: {p_limit}; PD with the unit delay: up to "
        f"k_p = {format_cell(lim.pd_delayed_k_p_max)} {result.gain_unit} (at k_d = {format_cell(lim.pd_delayed_k_d)})"
    )
    print(f"wrote {args.out / 'design.csv'} and {args.out / 'design.png'}")
    return 0
