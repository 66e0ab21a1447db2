"""``pinflex tune``: cascade gains for the widest position bandwidth within stated limits."""

from __future__ import annotations

import argparse
import math
import sys
from typing import Any

from pinflex.cli.common import (
    add_config,
    add_json,
    add_pose,
    add_unstable,
    check_outputs,
    emit,
    fmt,
    parameters,
    robot,
    warn_unstable,
)
from pinflex.cli.common import pose as common_pose
from pinflex.cli.progress import add_progress_option, progress_bar
from pinflex.exceptions import ConfigError


def _defaults():
    from pinflex.tuning.limits import GainBounds, TuningLimits

    return TuningLimits(), GainBounds()


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``tune`` command."""
    limits, bounds = _defaults()
    p = subparsers.add_parser(
        "tune",
        description=(
            "Maximise the -3 dB bandwidth of platform_z (the end effector's z) for the position "
            "references that move it along z (equal ones on the linear Delta; coupled linear "
            "model, mechanism included) at --pose over k_pp, k_pv, T_iv, the same on every "
            "actuator (positions in m, or rad on revolute actuators) "
            "(SLSQP on log gains with exact gradients), subject to the limits at --pose, "
            "at every --extra-pose and at the --worst poses of a coupled workspace map "
            "(lowest first frequency): damping ratio of every closed-loop mode, compliance "
            "peak |platform_z/platform_force_z| over the clamped-rotor static compliance, "
            "gain and phase margins of the velocity and position loops of every chain "
            "(broken at the chain's controller output, mechanism included). Writes the "
            "robot file with the tuned gains in its own [control] table to --out and, on the "
            "linear Delta, compares with the paper's sets. Any robot kind."
        ),
    )
    add_config(p)
    add_pose(p, required=False, home=True)
    p.add_argument("--out", metavar="FILE", required=True,
                   help="robot file (TOML) to write with the tuned gains")
    p.add_argument("--extra-pose", nargs=3, type=float, action="append", default=[],
                   metavar=("X", "Y", "Z"), help="another pose [m] to check (repeatable)")
    p.add_argument("--worst", type=int, default=2, metavar="K",
                   help="check the K lowest-frequency poses of a coupled map (0: no map; "
                        "default 2)")
    p.add_argument("--map-grid", nargs=3, type=int, default=[5, 5, 1],
                   metavar=("NX", "NY", "NZ"), help="grid of the map (default 5 5 1)")
    p.add_argument("--map-bounds", nargs=6, type=float, default=None,
                   metavar=("XMIN", "XMAX", "YMIN", "YMAX", "ZMIN", "ZMAX"),
                   help="box of the map [m] (default: the kind's workspace box; a [robot] "
                        "urdf robot has none: give it, or --worst 0)")
    p.add_argument("--workers", type=int, default=None, metavar="N",
                   help="processes of the map (default: one per core)")
    p.add_argument("--min-damping", type=float, default=limits.min_damping, metavar="ZETA",
                   help=f"smallest closed-loop damping ratio (default {limits.min_damping:g})")
    p.add_argument("--max-peak-ratio", type=float, default=limits.max_peak_ratio,
                   metavar="R", help="largest compliance peak over the clamped static "
                                     f"compliance (default {limits.max_peak_ratio:g})")
    p.add_argument("--min-gain-margin", type=float, default=limits.min_gain_margin_db,
                   metavar="DB", help="gain margin of every loop [dB] "
                                      f"(default {limits.min_gain_margin_db:g})")
    p.add_argument("--min-velocity-phase-margin", type=float,
                   default=limits.min_velocity_phase_margin_deg, metavar="DEG",
                   help="phase margin of the velocity loops [deg] "
                        f"(default {limits.min_velocity_phase_margin_deg:g})")
    p.add_argument("--min-position-phase-margin", type=float,
                   default=limits.min_position_phase_margin_deg, metavar="DEG",
                   help="phase margin of the position loops [deg] "
                        f"(default {limits.min_position_phase_margin_deg:g})")
    p.add_argument("--cascade-ratio", type=float, default=limits.cascade_ratio, metavar="R",
                   help="velocity-loop crossover at least R times the position loop's, every "
                        f"chain (default {limits.cascade_ratio:g}: the usual cascade order; "
                        "0 lifts it)")
    p.add_argument("--max-sensitivity", type=float, default=limits.max_sensitivity,
                   metavar="MS", help="largest sensitivity peak max 1/|1+L| of every loop "
                                      f"(default {limits.max_sensitivity:g} = 6 dB)")
    p.add_argument("--max-noise-gain", type=float, default=None, metavar="V_PER_UNIT",
                   help="largest high-frequency gain k_pv k_pp from position-measurement "
                        "noise to voltage [V/m, or V/rad on revolute actuators] (default: 1 %% "
                        "of the supply voltage per micrometre or microradian)")
    p.add_argument("--step", type=float, default=limits.step_m, metavar="M_OR_RAD",
                   help="position step [m, or rad on revolute actuators] whose first-instant "
                        "voltage k_pv k_pp step must stay within the supply voltage "
                        f"(default {limits.step_m:g})")
    p.add_argument("--check-move", action="store_true",
                   help="simulate the default point_to_point move (from the home pose, in "
                        "end-effector space) with the tuned gains on the nonlinear model (RK4, "
                        "compiled once) and report peak voltage, current and motor speed "
                        "against the drive limits")
    for name, unit, (lo, hi) in (("kpp", "(rad/s)/m or /rad", bounds.kpp),
                                 ("kpv", "V s/rad", bounds.kpv),
                                 ("tiv", "s", bounds.tiv)):
        p.add_argument(f"--{name}-range", nargs=2, type=float, default=[lo, hi],
                       metavar=("LO", "HI"),
                       help=f"search range of {name} [{unit}] (default {lo:g} {hi:g}; "
                            "equal values fix it)")
    add_progress_option(p)
    add_unstable(p)
    add_json(p)
    p.set_defaults(func=run)


def _check(args: argparse.Namespace) -> None:
    if args.worst < 0:
        raise ConfigError(f"--worst {args.worst}: must be a whole number >= 0", key="--worst")
    if any(n < 1 for n in args.map_grid):
        raise ConfigError(f"--map-grid {' '.join(map(str, args.map_grid))}: must be three whole "
                          "numbers >= 1", key="--map-grid")
    if args.workers is not None and args.workers < 1:
        raise ConfigError(f"--workers {args.workers}: must be a whole number >= 1",
                          key="--workers")


def _map_bounds(args: argparse.Namespace, params) -> list[list[float]] | None:
    """The map's box (3, 2) [m]: ``--map-bounds``, else the kind's (None).

    Raises:
        ConfigError: a robot without a workspace box, ``--worst`` > 0 and no ``--map-bounds``.
    """
    if args.map_bounds is not None:
        b = [float(v) for v in args.map_bounds]
        return [b[0:2], b[2:4], b[4:6]]
    if args.worst > 0 and params.kind == "urdf":
        raise ConfigError(
            f"--worst {args.worst}: a [robot] urdf robot has no default workspace box to map; "
            "give --map-bounds XMIN XMAX YMIN YMAX ZMIN ZMAX, or --worst 0", key="--worst",
        )  # fmt: skip
    return None


def _limits(args: argparse.Namespace):
    from pinflex.tuning.limits import GainBounds, TuningLimits

    options = (("min_damping", "--min-damping"), ("max_peak_ratio", "--max-peak-ratio"),
               ("min_gain_margin_db", "--min-gain-margin"),
               ("min_velocity_phase_margin_deg", "--min-velocity-phase-margin"),
               ("min_position_phase_margin_deg", "--min-position-phase-margin"),
               ("cascade_ratio", "--cascade-ratio"), ("max_sensitivity", "--max-sensitivity"),
               ("max_noise_gain", "--max-noise-gain"), ("step_m", "--step"))
    values = {"min_damping": args.min_damping, "max_peak_ratio": args.max_peak_ratio,
              "min_gain_margin_db": args.min_gain_margin,
              "min_velocity_phase_margin_deg": args.min_velocity_phase_margin,
              "min_position_phase_margin_deg": args.min_position_phase_margin,
              "cascade_ratio": args.cascade_ratio, "max_sensitivity": args.max_sensitivity,
              "max_noise_gain": args.max_noise_gain, "step_m": args.step}
    try:
        limits = TuningLimits(**values)
    except ConfigError as exc:
        option = dict(options).get(exc.key or "", exc.key)
        raise ConfigError(f"{option} {values.get(exc.key or '', '')}: "
                          f"{str(exc).split(': ', 1)[-1]}", key=option) from None
    bounds = GainBounds(kpp=tuple(args.kpp_range), kpv=tuple(args.kpv_range),
                        tiv=tuple(args.tiv_range))
    return limits, bounds


def _assessment(a) -> dict[str, Any]:
    return {"gains": a.gains, "bandwidth_hz": a.bandwidth_hz,
            "slider_bandwidth_hz": a.slider_bandwidth_hz, "feasible": a.feasible,
            "checks": {c.name: {"value": c.value if math.isfinite(c.value) else None,
                                "limit": c.limit, "satisfied": c.satisfied, "slack": c.slack,
                                "pose": c.pose, "chain": c.chain,
                                "at_hz": c.at_hz if math.isfinite(c.at_hz) else None}
                       for c in a.checks}}


def _table(res, stem: str) -> list[str]:
    cols = [("tuned", res.tuned), ("paper best", res.paper_best), ("start", res.start)]
    cols = [(name, a) for name, a in cols if a is not None]
    lines = [f"{'':34s}" + "".join(f"{name:>16s}" for name, _ in cols)]
    for key in ("kpp", "kpv", "tiv"):
        lines.append(f"{key:34s}" + "".join(f"{a.gains[key]:16.6g}" for _, a in cols))
    lines.append(f"{'bandwidth platform_z [Hz]':34s}"
                 + "".join(f"{a.bandwidth_hz:16.5g}" for _, a in cols))
    lines.append(f"{f'bandwidth {stem}_1 [Hz]':34s}"
                 + "".join(f"{a.slider_bandwidth_hz:16.5g}" for _, a in cols))
    for k, check in enumerate(res.tuned.checks):
        row = f"{check.name + ' (' + format(check.limit, 'g') + ')':34s}"
        for _, a in cols:
            c = a.checks[k]
            row += f"{c.value:15.5g}{'' if c.satisfied else '!'}" + (" " if c.satisfied else "")
        lines.append(row)
    return lines


OBJECTIVE = ("-3 dB bandwidth of platform_z for the position references that move the end "
             "effector along z (equal position_ref_1..3 on the linear Delta) at design_pose")
"""What ``tune`` maximises (its JSON's ``objective``)."""


def _progress(line: str) -> None:
    sys.stderr.write(f"pinflex tune: {line}\n")
    sys.stderr.flush()


def run(args: argparse.Namespace) -> int:
    """Run ``pinflex tune``."""
    _check(args)
    check_outputs(args, {"--out": args.out})
    params = parameters(args)
    limits, bounds = _limits(args)
    import numpy as np

    map_box = _map_bounds(args, params)
    from pinflex.sweep.engine import RunOptions
    from pinflex.tuning.optimize import (
        TuningProblem,
        position_unit,
        tune,
        worst_poses,
        write_tuned_robot,
    )

    rob = robot(args, params)
    unit = position_unit(rob)
    pose = common_pose(args, rob)
    from pinflex.coupled.linearization import coupled_linear_model
    from pinflex.coupled.system import CoupledSystem

    warn_unstable(args, coupled_linear_model(CoupledSystem(rob, "position"), pose),
                  f"the position loop of the robot file's gains (the start) at pose "
                  f"{pose.tolist()} m")
    extra = [np.asarray(p, dtype=float) for p in args.extra_pose]
    map_bar = progress_bar(args, "points", prefix="pinflex tune: map")
    worst = worst_poses(params, args.worst, tuple(args.map_grid),
                        RunOptions(workers=args.workers, progress=map_bar), map_box)
    poses = np.vstack([pose, *extra, *worst]) if (extra or len(worst)) else pose[None, :]
    problem = TuningProblem(rob, poses, limits, bounds)
    res = tune(problem, progress=None if args.no_progress else _progress)
    out = write_tuned_robot(params, res.tuned.gains, args.out)
    pb = res.paper_best
    result = {
        "tuned": _assessment(res.tuned), "paper_best": None if pb is None else _assessment(pb),
        "start": _assessment(res.start), "paper_sets": [_assessment(a) for a in res.paper],
        "limiting": res.limiting, "active_bounds": res.active_bounds,
        "limits": {"min_damping": limits.min_damping, "max_peak_ratio": limits.max_peak_ratio,
                   "min_gain_margin_db": limits.min_gain_margin_db,
                   "min_velocity_phase_margin_deg": limits.min_velocity_phase_margin_deg,
                   "min_position_phase_margin_deg": limits.min_position_phase_margin_deg,
                   "cascade_ratio": limits.cascade_ratio,
                   "max_sensitivity": limits.max_sensitivity,
                   "max_noise_gain_v_per_m": limits.limit("noise_gain", problem.supply_voltage),
                   "step_m": limits.step_m},
        "position_unit": unit,
        "bounds": {"kpp": list(bounds.kpp), "kpv": list(bounds.kpv), "tiv": list(bounds.tiv)},
        "poses": res.poses, "design_pose": pose, "iterations": res.iterations,
        "seconds": res.seconds, "out": str(out),
        "objective": OBJECTIVE,
    }
    move_check = _move_check(params, res.tuned.gains) if args.check_move else None
    if move_check is not None:
        result["move_check"] = move_check
    lines = [
        f"tuned at pose {fmt(pose, 4)} m (actuator positions in {unit}); limits checked at "
        f"{len(poses)} poses: " + ", ".join(fmt(p, 4) for p in poses),
        *_table(res, rob.actuator_signal),
        "('!' marks a limit not met)",
        f"limiting: {res.limiting}",
    ]
    if pb is not None:
        lines.append(
            f"bandwidth {res.tuned.bandwidth_hz:.4g} Hz vs the paper's best set "
            f"(kpp {pb.gains['kpp']:g}, kpv {pb.gains['kpv']:g}, tiv {pb.gains['tiv']:g}) "
            f"{pb.bandwidth_hz:.4g} Hz ({res.tuned.bandwidth_hz / pb.bandwidth_hz:.3g}x); the "
            f"paper's set {'meets' if pb.feasible else 'does not meet'} the limits")
    else:
        lines.append(f"bandwidth {res.tuned.bandwidth_hz:.4g} Hz against "
                     f"{res.start.bandwidth_hz:.4g} Hz at the robot file's gains")
    lines.append(f"SLSQP: {res.iterations} iterations, {res.seconds:.2f} s; wrote {out}")
    if move_check is not None:
        mc = move_check
        lines.append("nonlinear move with the tuned gains: peak voltage "
                     f"{mc['peak_voltage_v']:.4g} V (limit {_limit(mc['voltage_limit_v'])}), "
                     f"current {mc['peak_current_a']:.4g} A (limit "
                     f"{_limit(mc['current_limit_a'])}), motor speed "
                     f"{mc['peak_motor_speed_rad_s']:.4g} rad/s (limit "
                     f"{_limit(mc['motor_speed_limit_rad_s'])}): "
                     f"{'within' if mc['within_limits'] else 'OUTSIDE'} the limits")
    emit(args, result, "\n".join(lines))
    return 0


def _limit(value: float | None) -> str:
    return "none stated" if value is None else f"{value:g}"


def _move_check(params, gains: dict[str, float]) -> dict[str, Any]:
    """The default point_to_point move with the gains, on the nonlinear model (RK4).

    The move starts at the robot's home pose (end-effector space, as ``pinflex simulate``
    builds it); a limit the robot does not state (a URDF robot whose actuators and robot
    file give no ``max_current`` or ``max_motor_speed``) is reported as None, not judged.
    """
    from pinflex.coupled.system import CoupledSystem
    from pinflex.motion.planning import drive_limit
    from pinflex.motion.shaping import verify_move
    from pinflex.motion.trajectories import trajectory_by_name
    from pinflex.tuning.optimize import tuned_parameters

    tuned = tuned_parameters(params, gains)
    cs = CoupledSystem(tuned, "position")
    check, _ = verify_move(cs, trajectory_by_name("point_to_point", cs.robot))
    limits = {key: drive_limit(cs, key)
              for key in ("supply_voltage", "max_current", "max_motor_speed")}
    peaks = {"supply_voltage": check.peak_voltage, "max_current": check.peak_current,
             "max_motor_speed": check.peak_motor_speed}
    within = all(lim is None or peaks[k] <= lim for k, lim in limits.items())
    return {"trajectory": "point_to_point (default)", "peak_voltage_v": check.peak_voltage,
            "peak_current_a": check.peak_current,
            "peak_motor_speed_rad_s": check.peak_motor_speed,
            "residual_vibration_m": check.residual_vibration, "creep_m": check.creep,
            "voltage_limit_v": limits["supply_voltage"],
            "current_limit_a": limits["max_current"],
            "motor_speed_limit_rad_s": limits["max_motor_speed"], "within_limits": within}
