"""``pinflex shape``: an input shaper for a move, designed from the model and checked on it."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from pinflex.cli.common import (
    add_config,
    add_json,
    add_move_poses,
    emit,
    fmt,
    home_pose,
    move_poses,
    parameters,
)
from pinflex.exceptions import ConfigError
from pinflex.motion.shaper_kinds import KIND_NAMES
from pinflex.servo.names import LOOPS
from pinflex.sweep.defaults import VOLUME_FRACTION

if TYPE_CHECKING:
    import numpy as np

SATURATION_FRACTION = 0.999
"""A simulated move whose peak armature voltage reaches this fraction of the supply is
reported ``saturated`` (the drive's limit shapes it, not the command)."""

KLIPPER_NOT_APPLICABLE = (
    "not applicable to a {kind} robot: Klipper's [input_shaper] shapes the X and Y axes "
    "of a linear-Delta printer's firmware (use the shaper above in the robot's own "
    "trajectory generator)")
"""The JSON's ``klipper.not_applicable`` (and the text's line) for a robot of another kind."""

HELP = """\
Design an input shaper for an end-effector move and check it on the nonlinear model.

The move is a straight rest-to-rest move (--start, --target, --duration, --law) or
any named trajectory (--trajectory NAME|FILE, as `pinflex simulate`). The modes the
move excites are found from their participation in the direction of motion at
--samples poses along it (the coupled linear model: residue of the end-effector
displacement to the commands of the move, per unit acceleration), widened over a
--workspace-grid of poses; each band of excited frequencies gets a shaper robust
over it (--kind, or the shortest kind whose worst residual vibration over every
band is within --tolerance), and the band shapers are convolved. Unless
--no-verify, the unshaped and the shaped move are simulated on the nonlinear
coupled robot (compiled RK4; the first run compiles, then cached) and the residual
vibration after arrival [m], peak currents [A], voltages [V] are those measured; so is
the straight move shortened by the added delay and shaped ("equal_time": it arrives
with the unshaped move, so its reduction is not the later start of the measuring
window past a heavily damped mode).

For the linear Delta the JSON also holds a Klipper [input_shaper] section for the
volume of the grid, how the dominant X/Y frequencies spread over it, and how they
move with the effector mass (--effector-masses); for any other robot its "klipper"
holds "not_applicable" and why (Klipper is a linear-Delta printer's firmware).

The shaper works on any robot kind. The workspace grid is --workspace-grid points
over --bounds (default: linear Delta: the central half of its reachable box in x and
y, z -0.05..0.05 m; rotary Delta: the home pose +- half the arm length; a [robot]
urdf robot needs --bounds), kept where the robot's own kinematics reach it with
--margin (linear Delta: the rods' height; any other kind: a clearance).

A move that saturates the drive's voltage is flagged ("saturated": the shaper cannot
help there: slow the move down).

JSON keys: kind, impulse_times_s, impulse_amplitudes, added_delay_s, worst_case_residual,
bands, candidates, direction, sensitivity (frequency_error, residual per band),
verification (unshaped, shaped, reduction, equal_time), klipper (not_applicable for a robot
that is not a linear Delta), figure.
"""


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``shape`` command."""
    p = subparsers.add_parser("shape", description=HELP,
                              formatter_class=argparse.RawDescriptionHelpFormatter)
    add_config(p)
    p.add_argument("--loop", choices=LOOPS[1:], default="position", help="servo configuration")
    add_move_poses(p)
    p.add_argument("--duration", type=float, default=0.12, metavar="T",
                   help="move time [s] (default 0.12)")
    p.add_argument("--law", choices=("scurve", "quintic"), default="scurve",
                   help="motion law of the straight move (default scurve)")
    p.add_argument("--trajectory", default=None, metavar="NAME|FILE",
                   help="a named trajectory or TOML file instead of the straight move")
    p.add_argument("--kind", choices=("best", *KIND_NAMES), default="best",
                   help="shaper kind (default best: shortest within --tolerance)")
    p.add_argument("--tolerance", type=float, default=0.05,
                   help="worst residual vibration over every band that 'best' asks for "
                   "(fraction of the unshaped one; default 0.05)")
    p.add_argument("--vtol", type=float, default=None,
                   help="EI tolerance to hold fixed (default: optimised per band)")
    p.add_argument("--samples", type=int, default=5, help="poses along the move (default 5)")
    p.add_argument("--workspace-grid", nargs=3, type=int, default=[3, 3, 2],
                   metavar=("NX", "NY", "NZ"),
                   help="grid of workspace poses the shaper must also cover (default 3 3 2)")
    p.add_argument("--move-only", action="store_true",
                   help="design over the move's poses only (no workspace grid)")
    p.add_argument("--bounds", nargs=6, type=float, default=None,
                   metavar=("XMIN", "XMAX", "YMIN", "YMAX", "ZMIN", "ZMAX"),
                   help="box of the workspace grid [m] (default: linear Delta: the central "
                   f"{int(100 * VOLUME_FRACTION)} %% of the box where the rods stand --margin "
                   "high in x and y, z -0.05..0.05; rotary Delta: the home pose +- half the "
                   "arm length; a [robot] urdf robot needs --bounds)")
    p.add_argument("--margin", type=float, default=0.05,
                   help="kept inside the workspace grid [m]: linear Delta: the rods' height "
                   "(slider above platform); any other kind: a clearance (the poses --margin "
                   "away along +-x, +-y, +-z are reachable too) (default 0.05)")
    p.add_argument("--window", type=float, default=0.2,
                   help="time over which the residual vibration is measured after arrival "
                   "and the servo's settling [s] (default 0.2)")
    p.add_argument("--no-verify", action="store_true", help="skip the nonlinear simulations")
    p.add_argument("--effector-masses", nargs="*", type=float, default=None, metavar="KG",
                   help="effector masses for the Klipper mass study [kg] (default: the "
                   "file's mass, +50 %% and +100 %%; none given: no study)")
    p.add_argument("--figure", default=None, metavar="FILE",
                   help="write the residual-vibration curve against frequency error (PNG)")
    add_json(p)
    p.set_defaults(func=run)


def _grid_box(params, args) -> np.ndarray | None:
    """The workspace grid's box [m] (None with --move-only), refused before any model is built."""
    import numpy as np

    from pinflex.sweep.workspace_map import make_grid, working_box

    if args.move_only:
        return None
    box = (working_box(params, args.margin) if args.bounds is None
           else np.reshape(args.bounds, (3, 2)))
    make_grid(params, tuple(args.workspace_grid), box, args.margin)  # a bad grid or box
    return box


def _workspace(params, args, box: np.ndarray | None, robot) -> np.ndarray:
    import numpy as np

    from pinflex.sweep.workspace_map import reachable_grid

    if box is None:
        return np.zeros((0, 3))
    return reachable_grid(params, tuple(args.workspace_grid), box, args.margin, robot)


def _move(params, args, duration: float | None = None):
    """The move of the options (the straight one lasting ``duration`` [s] when given)."""
    from pinflex.cli.simulate import _trajectory
    from pinflex.motion.trajectories import PointToPoint

    if args.trajectory is not None:
        return _trajectory(args.trajectory, params)
    start, target = move_poses(args, home_pose(params))
    return PointToPoint(start, target, args.duration if duration is None else duration,
                        args.law, params=params)


def _equal_time(cs, params, args, design, plain) -> dict:
    """The shaped straight move shortened by the added delay: it arrives with the unshaped one.

    Past a heavily damped mode, part of the plain reduction is only the later start of the
    shaped move's window; at equal move time that part is gone.
    """
    from pinflex.motion.shaping import ShapedTrajectory, verify_move

    if args.trajectory is not None:
        return {"not_applicable": "a named trajectory (--trajectory) has no duration to "
                "shorten by the added delay"}
    if design.added_delay >= args.duration:
        return {"not_applicable": f"the added delay {1e3 * design.added_delay:.4g} ms is not "
                f"shorter than --duration {args.duration:g} s"}
    move = ShapedTrajectory(_move(params, args, args.duration - design.added_delay),
                            design.shaper)
    check, _ = verify_move(cs, move, args.window)
    return {**_check_dict(check, cs.drives[0].voltage_limit),
            "reduction": plain.residual_vibration / max(check.residual_vibration, 1e-300)}


def _check_dict(check, supply_voltage: float) -> dict:
    return {"saturated": check.peak_voltage >= SATURATION_FRACTION * supply_voltage,
            "arrival_s": check.arrival, "settle_s": check.settle,
            "residual_vibration_m": check.residual_vibration, "creep_m": check.creep,
            "peak_current_a": check.peak_current, "peak_voltage_v": check.peak_voltage,
            "peak_motor_speed_rad_s": check.peak_motor_speed,
            "peak_rod_deflection_m": check.peak_rod_deflection, "method": check.method}


def run(args: argparse.Namespace) -> int:
    """Run ``pinflex shape``."""
    from pinflex.coupled.system import CoupledSystem
    from pinflex.motion import klipper
    from pinflex.motion.shaping import sensitivity_curves, shape_move, verify_move
    from pinflex.params import DeltaParameters

    if not (args.tolerance > 0.0 and args.tolerance < 1.0):
        raise ConfigError(f"--tolerance {args.tolerance}: must lie in (0, 1) (0.05 = 5 % of "
                          "the unshaped vibration)", key="--tolerance")
    if not args.window > 0.0:
        raise ConfigError(f"--window {args.window}: must be positive [s]", key="--window")
    params = parameters(args)
    box = _grid_box(params, args)
    move = _move(params, args)
    cs = CoupledSystem(params, args.loop)
    workspace = _workspace(params, args, box, cs.robot)
    shaping = shape_move(cs, move, args.kind, samples=args.samples, workspace_poses=workspace,
                         tolerance=args.tolerance, vtol=args.vtol)
    design = shaping.design
    curves = sensitivity_curves(design)
    result: dict = {
        "kind": design.kind,
        "impulse_times_s": design.shaper.times,
        "impulse_amplitudes": design.shaper.amplitudes,
        "added_delay_s": design.added_delay,
        "worst_case_residual": design.worst_case,
        "direction": shaping.direction,
        "move_poses": shaping.move_poses,
        "workspace_poses": int(len(shaping.workspace_poses)),
        "bands": [{"f_min_hz": b.band.f_min, "f_max_hz": b.band.f_max,
                   "damping_ratio": b.band.damping_ratio, "participation_s": b.band.participation,
                   "design_frequency_hz": b.shaper.frequencies_hz[0],
                   "vtol": b.shaper.vtols[0], "worst_case_residual": b.worst_case}
                  for b in design.bands],
        "candidates": {k: {"added_delay_s": d, "worst_case_residual": w}
                       for k, (d, w) in design.candidates.items()},
        "sensitivity": [{"label": c.label, "design_frequency_hz": c.design_hz,
                         "frequency_error": c.error, "residual": c.residual} for c in curves],
    }
    if not args.no_verify:
        sys.stderr.write("pinflex shape: simulating the unshaped and the shaped moves "
                         "(nonlinear, RK4; the first run compiles the equations)\n")
        plain, _ = verify_move(cs, move, args.window)
        shaped, _ = verify_move(cs, shaping.trajectory, args.window)
        result["verification"] = {
            "unshaped": _check_dict(plain, cs.drives[0].voltage_limit),
            "shaped": _check_dict(shaped, cs.drives[0].voltage_limit),
            "reduction": plain.residual_vibration / max(shaped.residual_vibration, 1e-300),
            "equal_time": _equal_time(cs, params, args, design, plain)}
    if not isinstance(params, DeltaParameters):
        result["klipper"] = {"not_applicable": KLIPPER_NOT_APPLICABLE.format(kind=params.kind)}
    else:
        volume = workspace if len(workspace) else shaping.move_poses
        rec = klipper.recommend(cs, volume, args.kind, args.tolerance)
        masses = ([params.platform.mass * f for f in (1.0, 1.5, 2.0)]
                  if args.effector_masses is None else args.effector_masses)
        study = klipper.mass_study(params, args.loop, masses, shaping.move_poses[[0, -1]])
        result["klipper"] = {
            "section": rec.section, "shaper_type": rec.kind,
            "freq_x_hz": rec.frequencies_hz["x"], "freq_y_hz": rec.frequencies_hz["y"],
            "damping_ratio_x": rec.damping_ratios["x"], "damping_ratio_y": rec.damping_ratios["y"],
            "worst_case_residual": rec.worst_case,
            "volume": [{"pose": pose, "freq_x_hz": fx, "freq_y_hz": fy} for pose, fx, fy in zip(
                rec.axes["x"].poses, rec.axes["x"].frequencies_hz, rec.axes["y"].frequencies_hz,
                strict=True)],
            "volume_range_hz": {a: [float(m.frequencies_hz.min()), float(m.frequencies_hz.max())]
                                for a, m in rec.axes.items()},
            "effector_mass": [{"mass_kg": pt.mass_kg, "freq_x_hz": pt.frequencies_hz["x"],
                               "freq_y_hz": pt.frequencies_hz["y"]} for pt in study],
            "mass_exponent_x": klipper.scaling_exponent(study, "x"),
        }
    if args.figure is not None:
        from pinflex.plotting import save_figure
        from pinflex.report.figures import DPI, shaper_sensitivity

        result["figure"] = str(save_figure(shaper_sensitivity(
            curves, f"{design.kind} shaper, added delay {1e3 * design.added_delay:.3g} ms"),
            Path(args.figure), dpi=DPI))
    text = [f"shaper {design.kind}: {len(design.shaper.times)} impulses, added delay "
            f"{1e3 * design.added_delay:.4g} ms, worst residual {100 * design.worst_case:.3g} % "
            "over the bands",
            f"  times [s] {fmt(design.shaper.times)}",
            f"  amplitudes {fmt(design.shaper.amplitudes)}"]
    for b in design.bands:
        text.append(f"  band {b.band.f_min:.4g}-{b.band.f_max:.4g} Hz "
                    f"(zeta {b.band.damping_ratio:.3g}): designed at "
                    f"{b.shaper.frequencies_hz[0]:.4g} Hz")
    if "verification" in result:
        v = result["verification"]
        text.append(f"  nonlinear: residual {v['unshaped']['residual_vibration_m']:.3g} m "
                    "unshaped, "
                    f"{v['shaped']['residual_vibration_m']:.3g} m shaped ({v['reduction']:.3g}x); "
                    f"peak current {v['shaped']['peak_current_a']:.3g} A, voltage "
                    f"{v['shaped']['peak_voltage_v']:.3g} V")
        eq = v["equal_time"]
        text.append(f"  equal move time: {eq['not_applicable']}" if "not_applicable" in eq
                    else f"  equal move time (the move shortened by the delay): residual "
                    f"{eq['residual_vibration_m']:.3g} m shaped ({eq['reduction']:.3g}x); peak "
                    f"current {eq['peak_current_a']:.3g} A, voltage {eq['peak_voltage_v']:.3g} V")
    klip = result["klipper"]
    text.append(f"  Klipper: {klip['not_applicable']}" if "not_applicable" in klip
                else klip["section"].rstrip("\n"))
    emit(args, result, "\n".join(text))
    return 0
