"""``pinflex plan``: the least-time move within the drive limits and a residual-vibration bound."""

from __future__ import annotations

import argparse
import dataclasses
import math
import sys

from pinflex.cli.common import (
    add_config,
    add_json,
    add_move_poses,
    emit,
    move_poses,
    parameters,
)
from pinflex.motion.plan_defaults import DEFAULT_INTERVALS, DEFAULT_SPREAD, SOLVERS
from pinflex.servo.names import LOOPS

HELP = """\
Plan the least-time point-to-point move between two end-effector poses within the
drive's limits and a residual-vibration bound, and check it on the nonlinear model.

The move is synchronous in actuator space (every actuator from its start to its
target position along one path parameter with piecewise-constant jerk), so the
servo's commands are exactly linear in the plan. Its time is the least for which
the coupled linear models at the start, middle and end of the path, each with its
eigenvalues spread by --spread, all leave a residual vibration after arrival (and
the servo's settling) within --residual [m], with the armature voltage within the
drive's supply_voltage (U_max), the current within drive.max_current and the motor
speed within drive.max_motor_speed of the robot file (and the rod midspan bending
within --rod-bending [m], when given), at the knots and midpoints of the jerk
intervals. Each fixed-time problem is a linear program (CasADi, --solver).

Every plan is simulated on the nonlinear coupled robot (compiled RK4; the first
run compiles, then cached): the residual vibration, peak voltage, current, speed
and rod bending reported are the measured ones. While a measured figure exceeds its
limit, that limit is tightened in the optimiser and the move planned again; "met"
says whether the last round is within every limit. With --compare the shortest
straight S-curve with the same measured residual is searched for as well.

With --cycle the pick-and-place cycle is planned instead: pick P0, up to P1,
across to P2, down to place P3 and back, six moves (the robot's standard cycle,
scaled into its workspace as the pick_and_place trajectory is; or --pick and
--place, which a [robot] urdf robot needs; --lift the height). Every move is
planned as above, rest-to-rest with the residual bound at its stop (corners at
rest), and each one is planned (mirror images are not the same move in the
pose-dependent dynamics). The whole cycle, the moves back to back with
--dwell-place at P3 and --dwell-pick at P0 after it, is simulated on the
nonlinear robot: the residual at place (the cycle held there from its arrival)
and at pick (after the cycle) and the cycle's peak voltage, current, speed and
bending are the measured ones; a figure over its limit tightens that limit of
the moves concerned and they are planned again (up to 4 rounds). The cycle time
is the six move times and the dwells; "met" says whether the cycle's measured
figures are within every limit (a move whose own rest-to-rest check still misses
its corner's bound is marked with *). With --compare the shortest S-curve cycle
(the pick_and_place trajectory's, law scurve, no blending, the same dwells)
whose residuals at pick and place are within --residual is searched for, and the
shortest that also keeps the drive's limits (the S-curve knows none of them).

Exit status 2 for bad input (an unreachable pose, a bound <= 0, limits that leave
no move); 1 when the planned move (or cycle) still exceeds a limit after the last
round.

JSON keys: duration_s, met, start, target, limits, measured, predicted,
planned_limits, rounds, solves, seconds, path_deviation_m, knots_s, jerks,
history, scurve (with --compare).

JSON keys with --cycle: cycle_time_s, met, corners (P0..P3), dwell_place_s,
dwell_pick_s, limits, measured (residual_place_m, residual_pick_m, voltage_v,
current_a, motor_speed_rad_s, rod_bending_m), segments (per move: name, start,
target, begins_s, duration_s, met, rounds, solves, measured on its own
rest-to-rest simulation, path_deviation_m, knots_s, jerks), rounds, seconds,
history, scurve (with --compare: the shortest S-curve cycle within --residual at
pick and place: cycle_time_s, motion_time_s, segments_s, its measured figures,
searched_up_to_s), scurve_within_drive (the same, also within the drive's current,
speed and rod-bending limits with its voltage below U_max).
"""


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``plan`` command."""
    p = subparsers.add_parser("plan", description=HELP,
                              formatter_class=argparse.RawDescriptionHelpFormatter)
    add_config(p)
    p.add_argument("--loop", choices=LOOPS[1:], default="position", help="servo configuration")
    add_move_poses(p)
    p.add_argument("--cycle", action="store_true",
                   help="plan the pick-and-place cycle instead of one move")
    p.add_argument("--pick", nargs=3, type=float, default=None, metavar=("X", "Y", "Z"),
                   help="with --cycle: the pick point P0 [m] (with --place; default: the "
                   "robot's standard cycle)")
    p.add_argument("--place", nargs=3, type=float, default=None, metavar=("X", "Y", "Z"),
                   help="with --cycle: the place point P3 [m]")
    p.add_argument("--lift", type=float, default=None, metavar="M",
                   help="with --cycle: the lift at pick and place [m] (default: the standard "
                   "cycle's, scaled with it)")
    p.add_argument("--dwell-place", type=float, default=0.0, metavar="S",
                   help="with --cycle: rest at place before the way back [s] (default 0)")
    p.add_argument("--dwell-pick", type=float, default=0.0, metavar="S",
                   help="with --cycle: rest at pick after the cycle [s] (default 0)")
    p.add_argument("--residual", type=float, default=2e-6, metavar="M",
                   help="bound on the end effector's residual vibration after arrival [m] "
                   "(default 2e-6)")
    p.add_argument("--rod-bending", type=float, default=None, metavar="M",
                   help="bound on the rods' midspan bending during the move [m] (default none)")
    p.add_argument("--intervals", type=int, default=DEFAULT_INTERVALS,
                   help=f"jerk intervals of the move (default {DEFAULT_INTERVALS})")
    p.add_argument("--spread", type=float, default=DEFAULT_SPREAD,
                   help="relative eigenvalue spread the residual bound must hold over "
                   f"(default {DEFAULT_SPREAD})")
    p.add_argument("--window", type=float, default=0.2,
                   help="time over which the residual vibration is measured after arrival "
                   "and the servo's settling [s] (default 0.2)")
    p.add_argument("--solver", choices=SOLVERS, default="highs",
                   help="CasADi solver of the fixed-time linear programs (default highs)")
    p.add_argument("--compare", action="store_true",
                   help="also find the shortest straight S-curve with the same measured "
                   "residual (about 20 more simulations; with --cycle the shortest S-curve "
                   "cycle within --residual at pick and place)")
    add_json(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run ``pinflex plan``."""
    from pinflex.coupled.system import CoupledSystem
    from pinflex.motion.planning import MotionLimits, MovePlanner, shortest_scurve

    _check_mode(args)
    params = parameters(args)
    cs = CoupledSystem(params, args.loop)
    limits = MotionLimits.from_robot(
        cs, args.residual, math.inf if args.rod_bending is None else args.rod_bending)
    if args.cycle:
        return _run_cycle(args, cs, limits)
    start, target = move_poses(args, cs.robot.home_pose)
    planner = MovePlanner(cs, start, target, limits, args.intervals, args.spread,
                          args.window, args.solver)
    sys.stderr.write("pinflex plan: planning and simulating (nonlinear, RK4; the first run "
                     "compiles the equations)\n")
    move = planner.plan()
    measured = move.measured()
    result: dict = {
        "duration_s": move.duration, "met": move.met,
        "start": planner.path.start, "target": planner.path.target,
        "limits": dataclasses.asdict(limits),
        "measured": measured, "predicted": move.predicted,
        "planned_limits": move.planned_limits, "rounds": move.rounds, "solves": move.solves,
        "seconds": move.seconds, "path_deviation_m": move.path_deviation_m,
        "knots_s": move.trajectory.breakpoints, "jerks": move.trajectory.jerks,
        "history": move.history,
    }
    text = [f"planned move {1e3 * move.duration:.4g} ms "
            f"({'within every limit' if move.met else 'EXCEEDS a limit'} on the nonlinear "
            f"model; {move.rounds} round(s), {move.solves} solves, {move.seconds:.3g} s)",
            f"  residual vibration {measured['residual_m']:.3g} m (bound {limits.residual_m:g})",
            _peaks_line(measured, limits),
            f"  path: actuator-synchronous, {1e3 * move.path_deviation_m:.3g} mm off the chord"]
    if args.compare:
        scurve = shortest_scurve(cs, planner.path.start, planner.path.target,
                                 measured["residual_m"], window=args.window)
        result["scurve"] = scurve
        if math.isfinite(scurve["duration_s"]):
            saved = 100.0 * (1.0 - move.duration / scurve["duration_s"])
            text.append(f"  shortest S-curve with that residual: {1e3 * scurve['duration_s']:.4g}"
                        f" ms: the plan takes {saved:.3g} % less time")
        else:
            text.append(f"  no S-curve up to {scurve['searched_up_to_s']:g} s has that residual")
    emit(args, result, "\n".join(text))
    return 0 if move.met else 1


def _peaks_line(measured: dict[str, float], limits) -> str:
    """The text line of the measured drive peaks against their limits."""
    return (f"  peak voltage {measured['voltage_v']:.4g} V (U_max {limits.voltage_v:g}), "
            f"current {measured['current_a']:.4g} A (limit {limits.current_a:g}), "
            f"motor speed {measured['motor_speed_rad_s']:.4g} rad/s "
            f"(limit {limits.motor_speed_rad_s:g})")


def _check_mode(args: argparse.Namespace) -> None:
    """Refuse the options of one mode given to the other (before anything is computed)."""
    from pinflex.exceptions import ConfigError

    cycle_only = {"pick": args.pick, "place": args.place, "lift": args.lift,
                  "dwell-place": args.dwell_place or None, "dwell-pick": args.dwell_pick or None}
    if args.cycle:
        from pinflex.motion.cycle import check_dwell

        for name in ("start", "target"):
            if getattr(args, name) is not None:
                raise ConfigError(f"--{name} = {getattr(args, name)!r}: a cycle goes from "
                                  "--pick to --place, not from --start to --target",
                                  key=name)
        check_dwell("--dwell-place", args.dwell_place)
        check_dwell("--dwell-pick", args.dwell_pick)
        if args.lift is not None:
            from pinflex._checks import positive

            positive("--lift", args.lift)
        return
    for name, value in cycle_only.items():
        if value is not None:
            raise ConfigError(f"--{name} = {value!r}: it belongs to a cycle, which --cycle "
                              "plans", key=name)


def _run_cycle(args: argparse.Namespace, cs, limits) -> int:
    """``pinflex plan --cycle``."""
    from pinflex.motion.cycle import SCURVE_SPAN, plan_cycle, shortest_scurve_cycle

    sys.stderr.write("pinflex plan: planning the cycle's six moves and simulating them "
                     "(nonlinear, RK4; the first run compiles the equations)\n")
    lift = {} if args.lift is None else {"height": args.lift}
    cycle = plan_cycle(cs, limits, args.pick, args.place, dwell_place=args.dwell_place,
                       dwell_pick=args.dwell_pick, intervals=args.intervals,
                       spread=args.spread, window=args.window, solver=args.solver, **lift)
    scurves = None
    if args.compare:
        motion = cycle.cycle_time - cycle.dwell_place_s - cycle.dwell_pick_s
        dwells = {"dwell_place": args.dwell_place, "dwell_pick": args.dwell_pick,
                  "window": args.window}
        bound_only = shortest_scurve_cycle(cs, cycle.corners, limits.residual_m,
                                           SCURVE_SPAN[0] * motion, SCURVE_SPAN[1] * motion,
                                           **dwells)
        # within the drive's limits too: never shorter than within the bound alone
        first = bound_only["motion_time_s"]
        drive = (shortest_scurve_cycle(cs, cycle.corners, limits.residual_m, first,
                                       max(SCURVE_SPAN[1] * motion, 2.0 * first),
                                       limits=limits, **dwells)
                 if math.isfinite(first) else bound_only)
        scurves = (bound_only, drive)
    result, text = cycle_report(cycle, scurves)
    emit(args, result, text)
    return 0 if cycle.met else 1


def cycle_report(cycle, scurves: tuple[dict, dict] | None = None) -> tuple[dict, str]:
    """The JSON object and the text of a planned cycle (and its S-curve comparison).

    ``scurves``: the shortest S-curve cycles within the residual bound, and within it and
    the drive's limits (:func:`~pinflex.motion.cycle.shortest_scurve_cycle`).
    """
    from pinflex.motion.cycle import CLIP_RTOL

    limits, measured = cycle.limits, cycle.measured()
    segments = [{"name": s.name, "start": s.move.trajectory.actuator_path.start,
                 "target": s.move.trajectory.actuator_path.target, "begins_s": s.begins_s,
                 "duration_s": s.duration, "met": s.move.met, "rounds": s.move.rounds,
                 "solves": s.move.solves, "measured": s.move.measured(),
                 "path_deviation_m": s.move.path_deviation_m,
                 "knots_s": s.move.trajectory.breakpoints, "jerks": s.move.trajectory.jerks}
                for s in cycle.segments]
    result: dict = {
        "cycle_time_s": cycle.cycle_time, "met": cycle.met, "corners": cycle.corners,
        "dwell_place_s": cycle.dwell_place_s, "dwell_pick_s": cycle.dwell_pick_s,
        "limits": dataclasses.asdict(limits),
        "measured": measured, "segments": segments, "rounds": cycle.rounds,
        "seconds": cycle.seconds, "history": cycle.history,
    }
    parts = ", ".join(f"{s.name} {1e3 * s.duration:.4g}{'' if s.move.met else '*'}"
                      for s in cycle.segments)
    dwells = (f" + dwells {1e3 * cycle.dwell_place_s:.4g} at place, "
              f"{1e3 * cycle.dwell_pick_s:.4g} at pick" if cycle.dwell_place_s
              or cycle.dwell_pick_s else "")
    text = [f"planned cycle {1e3 * cycle.cycle_time:.4g} ms "
            f"({'within every limit' if cycle.met else 'EXCEEDS a limit'} on the nonlinear "
            f"model; {cycle.rounds} round(s), {cycle.seconds:.3g} s)",
            f"  moves [ms]: {parts}{dwells}",
            *([] if all(s.move.met for s in cycle.segments) else [
                "  * the move's own rest-to-rest check exceeds a limit at its stop (residual "
                + ", ".join(f"{s.name} {s.move.measured()['residual_m']:.3g} m"
                            for s in cycle.segments if not s.move.met) + ")"]),
            f"  residual vibration at place {measured['residual_place_m']:.3g} m, at pick "
            f"{measured['residual_pick_m']:.3g} m (bound {limits.residual_m:g})",
            _peaks_line(measured, limits)]
    if scurves is not None:
        result["scurve"], result["scurve_within_drive"] = scurves
        for scurve, what in zip(scurves, ("within the bound at pick and place",
                                          "also within the drive's limits"), strict=True):
            if math.isfinite(scurve["cycle_time_s"]):
                saved = 100.0 * (1.0 - cycle.cycle_time / scurve["cycle_time_s"])
                clipped = (" (its drive saturates: peak voltage at U_max)"
                           if scurve["voltage_v"] >= (1.0 - CLIP_RTOL) * limits.voltage_v
                           else "")
                text.append(f"  shortest S-curve cycle {what}: "
                            f"{1e3 * scurve['cycle_time_s']:.4g} ms{clipped}, peak current "
                            f"{scurve['current_a']:.4g} A: the plan takes {saved:.3g} % less "
                            "time")
            else:
                text.append(f"  no S-curve cycle with motion up to "
                            f"{scurve['searched_up_to_s']:.3g} s is {what}")
    return result, "\n".join(text)
