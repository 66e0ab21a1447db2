"""``pinflex modes``: natural frequencies at a pose (mechanical, or the coupled closed loop)."""

from __future__ import annotations

import argparse
import sys

from pinflex.cli.common import add_config, add_json, add_pose, emit, fmt, robot
from pinflex.cli.common import pose as pose_of
from pinflex.exceptions import ConfigError
from pinflex.servo.names import LOOPS


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``modes`` command."""
    p = subparsers.add_parser(
        "modes",
        description=(
            "Without --coupled: the mechanical subsystem (rigid bodies, flexible rods, "
            "gearbox springs, motor rotors; servo loops open, no electrics), undamped, "
            "ascending, rigid-body modes (< 1 Hz) left out; damping ratios are the modal "
            "estimates. With --coupled: every oscillatory eigenvalue pair of the whole "
            "linearised system (mechanics, motors, electrics, controllers of --loop), "
            "ascending by |lambda|/2pi [Hz], damping -Re(lambda)/|lambda|, and the real "
            "poles [1/s] under real_poles. Labels say what moves most."
        ),
    )
    add_config(p)
    add_pose(p, required=False, home=True)
    p.add_argument("--coupled", action="store_true", help="the coupled closed-loop system")
    p.add_argument("--loop", choices=LOOPS, default="position",
                   help="servo configuration with --coupled (default: position)")
    p.add_argument("--count", type=int, default=None, metavar="N",
                   help="report only the N lowest modes")
    add_json(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run ``pinflex modes``."""
    if args.count is not None and args.count < 1:
        raise ConfigError(f"--count {args.count}: must be a whole number >= 1", key="--count")
    delta = robot(args)
    pose = pose_of(args, delta)
    if args.coupled:
        from pinflex.coupled.linearization import coupled_modes
        from pinflex.coupled.system import CoupledSystem

        coupled = coupled_modes(CoupledSystem(delta, args.loop), pose, args.count)
        real_poles = coupled.real_poles
        stability = coupled.stability
        result = {"pose": pose, "frequencies_hz": coupled.frequencies_hz,
                  "damping_ratios": coupled.damping_ratios, "labels": coupled.labels,
                  "real_poles": real_poles, "loop": args.loop,
                  "negative_damping": coupled.negative_damping, "stable": coupled.stable}
        if stability is not None and not stability.stable:
            sys.stderr.write(f"pinflex modes: WARNING: the {args.loop} loop is UNSTABLE at this "
                             f"pose: {stability.describe()}\n")
    else:
        res = delta.modes(pose, args.count)
        result = {"pose": pose, "frequencies_hz": res.frequencies_hz,
                  "damping_ratios": res.damping_ratios, "labels": list(res.labels)}
    lines = [f"modes at pose {fmt(pose)} m" + (f" (coupled, loop {args.loop})" if args.coupled
                                                else " (mechanical)"),
             f"{'f [Hz]':>12} {'zeta':>10}  label"]
    rows = zip(result["frequencies_hz"], result["damping_ratios"], result["labels"], strict=True)
    lines += [f"{f:12.4f} {z:10.5f}  {lab}" + ("  UNSTABLE (negative damping)" if z < 0 else "")
              for f, z, lab in rows]
    if args.coupled:
        lines.append("real poles [1/s]: " + ", ".join(f"{r:.6g}" for r in real_poles))
        if stability is not None and not stability.stable:
            lines.append(f"UNSTABLE: {stability.describe()}")
    emit(args, result, "\n".join(lines))
    return 0
