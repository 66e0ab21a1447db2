"""``pinflex plan``: the least-time move within the drive limits and a residual-vibration bound."""

from __future__ import annotations

import argparse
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

Exit status 2 for bad input (an unreachable pose, a bound <= 0, limits that leave
no move); 1 when the planned move still exceeds a limit after the last round.

JSON keys: duration_s, met, start, target, limits, measured, predicted,
planned_limits, rounds, solves, seconds, path_deviation_m, knots_s, jerks,
history, scurve (with --compare).
"""


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``plan`` command."""
    p = subparsers.add_parser("plan", description=HELP,
                              formatter_class=argparse.RawDescriptionHelpFormatter)
    add_config(p)
    p.add_argument("--loop", choices=LOOPS[1:], default="position", help="servo configuration")
    add_move_poses(p)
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
                   "residual (about 20 more simulations)")
    add_json(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run ``pinflex plan``."""
    from pinflex.coupled.system import CoupledSystem
    from pinflex.motion.planning import MotionLimits, MovePlanner, shortest_scurve

    params = parameters(args)
    cs = CoupledSystem(params, args.loop)
    limits = MotionLimits.from_robot(
        cs, args.residual, math.inf if args.rod_bending is None else args.rod_bending)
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
        "limits": {"voltage_v": limits.voltage_v, "current_a": limits.current_a,
                   "motor_speed_rad_s": limits.motor_speed_rad_s,
                   "residual_m": limits.residual_m, "rod_bending_m": limits.rod_bending_m},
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
            f"  peak voltage {measured['voltage_v']:.4g} V (U_max {limits.voltage_v:g}), "
            f"current {measured['current_a']:.4g} A (limit {limits.current_a:g}), "
            f"motor speed {measured['motor_speed_rad_s']:.4g} rad/s "
            f"(limit {limits.motor_speed_rad_s:g})",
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
