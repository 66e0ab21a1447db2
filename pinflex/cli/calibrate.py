"""``pinflex calibrate``: identify robot-file parameters from measured platform-z frequencies."""

from __future__ import annotations

import argparse
import math
import sys

from pinflex.cli.common import add_config, add_json, add_pose, check_outputs, emit, parameters
from pinflex.cli.progress import add_progress_option, progress_bar
from pinflex.exceptions import CalibrationError, ConfigError

MAX_RELATIVE_RESIDUAL = 1e-3
"""Default largest relative residual at which a calibration meets its targets."""

def _free(text: str):
    from pinflex.calibration.fit import FreeParameter

    key, sep, rng = text.partition("=")
    if not sep:
        return FreeParameter(key)
    lo, colon, hi = rng.partition(":")
    try:
        return FreeParameter(key, float(lo) if lo else None, float(hi) if hi else None)
    except ValueError:
        raise ConfigError(f"--free {text!r}: write KEY or KEY=LOWER:UPPER with numbers",
                          key="--free") from None


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``calibrate`` command."""
    p = subparsers.add_parser(
        "calibrate",
        description=(
            "Least squares (bounded trust region, exact eigenvalue sensitivities) on the "
            "relative differences between the model's lowest platform-z resonances (modes "
            "with a platform-z FRF residue share >= 1e-4, ascending) and the targets. "
            "The robot may be of any kind (a [robot] urdf file's keys are its [drive] and "
            "[control] overrides). Free parameters are robot-file keys with float values (e.g. "
            "drive.transmission, geometry.rod_spacing) or rod.outer_diameter, meaning a tube "
            "rod of unchanged mass (inner diameter follows). Bounds: KEY=LOWER:UPPER, default "
            "[x0/2, 2 x0] (rod.outer_diameter: [solid diameter, 2 x0]). Writes the calibrated "
            "robot file and reports the residual and the identifiability (rank and condition "
            "of the normalised sensitivity matrix)."
        ),
    )
    add_config(p)
    p.add_argument("--target-hz", nargs="+", type=float, required=True, metavar="F",
                   help="measured natural frequencies [Hz]")
    p.add_argument("--free", nargs="+", required=True, metavar="KEY[=LO:HI]",
                   help="free parameters, with optional bounds")
    add_pose(p, required=False, home=True)
    p.add_argument("--out", required=True, metavar="FILE", help="calibrated robot file (TOML)")
    p.add_argument("--max-residual", type=float, default=MAX_RELATIVE_RESIDUAL, metavar="R",
                   help="largest relative residual that meets a target (default "
                   f"{MAX_RELATIVE_RESIDUAL:g}); a fit above it writes nothing and exits 1")
    add_progress_option(p)
    add_json(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run ``pinflex calibrate``."""
    check_outputs(args, {"--out": args.out})
    params = parameters(args)
    from pinflex.calibration.fit import calibrate
    from pinflex.fileio import atomic_write_text

    bar = progress_bar(args, "evaluations", prefix="pinflex calibrate")

    def progress(evaluation: int, residual: float) -> None:
        if bar is not None:
            bar.update(evaluation, None, f"max relative residual {residual:.3e}")

    if not 0.0 < args.max_residual < 1.0:
        raise ConfigError(f"--max-residual {args.max_residual:g}: must lie in (0, 1)",
                          key="--max-residual")
    try:
        res = calibrate(params, args.target_hz, [_free(t) for t in args.free], args.pose,
                        progress=progress)
    finally:
        if bar is not None:
            bar.close()
    unmet = res.unmet_targets(args.max_residual)
    if unmet:
        bounds = "; ".join(f"{k} ended on its bound {v:.6g}" for k, v in res.at_bounds.items())
        raise CalibrationError(
            f"the fit did not meet {len(unmet)} of {len(res.target_hz)} targets within "
            f"{args.max_residual:g}: " + "; ".join(unmet) + (f"; {bounds}" if bounds else "")
            + f"; nothing written to {args.out} (widen the bounds or free other keys)")
    for key, bound in res.at_bounds.items():
        sys.stderr.write(f"pinflex calibrate: WARNING: {key} ended on its bound {bound:.6g} "
                         "(the targets are met, but a wider range might fit otherwise)\n")
    atomic_write_text(args.out, res.params.to_toml())
    result = {**res.to_dict(), "robot_file": args.out}
    cond = "inf" if not math.isfinite(res.condition) else f"{res.condition:.4g}"
    lines = [f"{k} = {v:.9g} (from {x0:.9g})" for k, v, x0 in zip(res.keys, res.values,
                                                                    res.initial, strict=True)]
    lines += [f"{k} = {v:.9g} (derived)" for k, v in res.derived.items()]
    lines.append("frequencies [Hz]: " + ", ".join(
        f"{m:.6f} (target {t:.6f})" for m, t in zip(res.model_hz, res.target_hz, strict=True)))
    lines.append(f"max relative residual {res.max_relative_residual:.3e}; sensitivity rank "
                 f"{res.rank} of {len(res.keys)}, condition {cond}"
                 + ("" if res.identifiable else " (NOT identifiable)"))
    lines.append(f"wrote {args.out}")
    emit(args, result, "\n".join(lines))
    return 0
