"""``pinflex frf``: frequency response of the linearised servo system."""

from __future__ import annotations

import argparse
import math
from typing import TYPE_CHECKING

from pinflex.cli.common import (
    add_config,
    add_json,
    add_pose,
    add_unstable,
    check_outputs,
    emit,
    parameters,
    warn_unstable,
)
from pinflex.exceptions import ConfigError
from pinflex.servo.names import LOOPS

if TYPE_CHECKING:
    import numpy as np

    from pinflex.linear.model import LinearModel
    from pinflex.robot_file import RobotFile

MAX_FREQUENCIES = 100_000
"""Most frequencies of one response (--logspace N)."""

UNWRAP_POINTS_PER_DECADE = 100
"""Density of the internal grid along which the phase is unwrapped between requested points."""


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``frf`` command."""
    p = subparsers.add_parser(
        "frf",
        description=(
            "Complex frequency response from one input to one output of the system "
            "linearised at a pose: magnitude (output units per input unit) and phase "
            "(unwrapped, degrees). Inputs: platform_force_x|y|z [N], motor_voltage_i "
            "[V], speed_ref_i [rad/s], position_ref_i [m for the linear Delta, rad for the "
            "rotary Delta], load_torque_i [N m]; outputs: platform_x|y|z [m], "
            "motor_speed_i [rad/s], the actuator positions (slider_i [m] of the linear "
            "Delta, arm_i [rad] of the rotary Delta, actuator_i of a URDF robot), "
            "motor_current_i [A], armature_voltage_i [V] (i = 1, 2, 3 for the Deltas)."
        ),
    )
    add_config(p)
    add_pose(p, required=False, home=True)
    p.add_argument("--input", required=True, metavar="IN", help="input signal name")
    p.add_argument("--output", required=True, metavar="OUT", help="output signal name")
    freqs = p.add_mutually_exclusive_group(required=True)
    freqs.add_argument("--freqs", nargs="+", type=float, metavar="F", help="frequencies [Hz]")
    freqs.add_argument(
        "--logspace",
        nargs=3,
        type=float,
        metavar=("FMIN", "FMAX", "N"),
        help="N log-spaced frequencies from FMIN to FMAX [Hz]",
    )
    p.add_argument(
        "--loop",
        choices=LOOPS,
        default="position",
        help="servo configuration: open (no controller), velocity (velocity loops closed), "
        "position (cascade, default)",
    )
    p.add_argument(
        "--no-mechanics",
        action="store_true",
        help="replace the mechanism by the rigid load lumped onto each motor (the linear "
        "Delta's slider-side load, the rotary Delta's J_load; --pose is then ignored)",
    )
    p.add_argument("--plot", metavar="FILE", help="also write a Bode diagram (PNG) to FILE")
    add_unstable(p)
    add_json(p)
    p.set_defaults(func=run)


def frequencies(args: argparse.Namespace) -> np.ndarray:
    """The requested frequencies [Hz] from ``--freqs`` or ``--logspace``."""
    import numpy as np

    if args.logspace is not None:
        fmin, fmax, n = args.logspace
        if n != int(n) or n < 2:
            raise ConfigError(
                f"--logspace N = {n:g}: must be a whole number >= 2", key="--logspace"
            )
        if n > MAX_FREQUENCIES:
            raise ConfigError(f"--logspace N = {n:g}: more than the limit of {MAX_FREQUENCIES} "
                              "frequencies", key="--logspace")
        if not (0.0 < fmin < fmax and math.isfinite(fmax)):
            raise ConfigError(
                f"--logspace {fmin:g} {fmax:g}: need 0 < FMIN < FMAX", key="--logspace"
            )
        return np.geomspace(fmin, fmax, int(n))
    f = np.asarray(args.freqs, dtype=float)
    bad = f[~(np.isfinite(f) & (f > 0.0))]
    if bad.size:
        raise ConfigError(f"--freqs {bad[0]:g}: frequencies must be positive [Hz]", key="--freqs")
    return f


def linear_model(params: RobotFile, pose: list[float] | None, loop: str,
                 no_mechanics: bool) -> LinearModel:
    """The linear model that ``frf`` evaluates (``pose`` None: the robot's home pose)."""
    import numpy as np

    from pinflex.robot_file import UrdfRobotFile
    from pinflex.servo.loops import lumped_linear_model

    if no_mechanics:
        if isinstance(params, UrdfRobotFile):
            raise ConfigError(
                "--no-mechanics needs a robot kind with a lumped motor load (linear_delta, "
                "rotary_delta); a [robot] urdf robot has none", key="--no-mechanics",
            )  # fmt: skip
        signal = "arm" if params.kind == "rotary_delta" else "slider"
        return lumped_linear_model(params, loop, signal)
    from pinflex.coupled.linearization import coupled_linear_model
    from pinflex.coupled.system import CoupledSystem
    from pinflex.robots import build_robot

    rob = build_robot(params)
    at = rob.home_pose if pose is None else np.asarray(pose, dtype=float)
    return coupled_linear_model(CoupledSystem(rob, loop), at)


def response_with_phase(model: LinearModel, input: str, output: str,  # noqa: A002
                        freqs_hz: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Magnitude and unwrapped phase [deg] at ``freqs_hz``.

    The phase is unwrapped along a dense log grid merged with the requested
    frequencies, so sparse requests still get the continuous phase.
    """
    import numpy as np

    from pinflex.linear.bode import unwrapped_phase_deg

    f = np.asarray(freqs_hz, dtype=float)
    lo, hi = f.min(), f.max()
    n = int(math.ceil(math.log10(hi / lo) * UNWRAP_POINTS_PER_DECADE)) + 2 if hi > lo else 1
    grid = np.concatenate([f, np.geomspace(lo, hi, n)])
    h = model.frequency_response(grid, input, output)
    phase = unwrapped_phase_deg(grid, h)
    return np.abs(h[: f.size]), phase[: f.size]


def run(args: argparse.Namespace) -> int:
    """Run ``pinflex frf``."""
    from pinflex.linear.bode import save_bode
    from pinflex.servo.loops import check_signals

    check_outputs(args, {"--plot": args.plot})
    params = parameters(args)
    freqs = frequencies(args)
    model = linear_model(params, args.pose, args.loop, args.no_mechanics)
    check_signals(model, args.input, args.output, args.loop)
    at = "the home pose" if args.pose is None else f"pose {list(args.pose)} m"
    where = "without the mechanism" if args.no_mechanics else f"at {at}"
    warn_unstable(args, model, f"the {args.loop} loop {where}")
    magnitude, phase = response_with_phase(model, args.input, args.output, freqs)
    if args.plot:
        mech = "no mechanics" if args.no_mechanics else f"pose {args.pose or 'home'}"
        save_bode(args.plot, freqs, magnitude, phase,
                  title=f"{args.output} / {args.input}, loop {args.loop}, {mech}",
                  magnitude_label=f"|{args.output}/{args.input}|")
    result = {
        "freqs_hz": freqs,
        "magnitude": magnitude,
        "phase_deg": phase,
        "input": args.input,
        "output": args.output,
        "loop": args.loop,
        "mechanics": not args.no_mechanics,
    }
    lines = [f"{args.output} / {args.input} (loop {args.loop}):",
             f"{'f [Hz]':>12} {'|H|':>14} {'phase [deg]':>12}"]
    rows = zip(freqs, magnitude, phase, strict=True)
    lines += [f"{fk:12.6g} {mk:14.6g} {pk:12.3f}" for fk, mk, pk in rows]
    emit(args, result, "\n".join(lines))
    return 0
