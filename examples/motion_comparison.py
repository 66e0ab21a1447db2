"""S-curve, input-shaped and planned moves on the printer-like Delta: time, residual, current.

For a short and a long move at the centre and at the edge of the volume, each
with the pinflex shaper designed for it (the modes its direction excites along
it and over the volume, ``pinflex.motion.shaping``):

* residual vibration at equal move time: the S-curve of duration T against the
  shaped S-curve whose base is shortened by the shaper's delay, so that both
  arrive at T (nonlinear simulation, RK4);
* move time at equal residual vibration: the shortest S-curve whose residual
  (linear model, bisection) is no larger than the shaped move's, against the
  shaped move's total time;
* peak motor current of each (nonlinear simulation);
* the planned move (``pinflex.motion.planning``) to a residual bound of
  ``PLAN_BOUND_M`` against the shortest straight S-curve with the same measured
  residual (both on the nonlinear simulation), and the plan's peak current.

The moves stay within the drive's 24 V: a 113 mm move at the edge in 0.2 s would
saturate it (peak voltage = U_max), and the saturated drive rings 20x more than
the linear model predicts, shaped or not.

Run: ``python examples/motion_comparison.py`` (a few minutes: every planned move is
tens of seconds; the first run compiles the simulation, then it is cached).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from pinflex.coupled.system import CoupledSystem
from pinflex.motion.planning import MotionLimits, plan_move
from pinflex.motion.planning import shortest_scurve as shortest_scurve_nonlinear
from pinflex.motion.shaping import ShapedTrajectory, linear_residuals, shape_move, verify_move
from pinflex.motion.trajectories import PointToPoint
from pinflex.params import load_parameters
from pinflex.sweep.workspace_map import make_grid

ROBOT = Path(__file__).resolve().parent / "printer_delta.toml"

MOVES = {
    "short, centre": (np.array([-0.005, 0.0, -0.05]), np.array([0.005, 0.0, -0.05]), 0.06),
    "long, centre": (np.array([-0.04, 0.0, -0.05]), np.array([0.04, 0.0, -0.05]), 0.2),
    "long, edge": (np.array([0.0, -0.08, -0.05]), np.array([0.08, 0.0, -0.05]), 0.35),
}
"""Name -> (start [m], target [m], S-curve time [s])."""

PLAN_BOUND_M = 2e-6
"""Residual vibration bound of the planned moves [m]."""


def shortest_scurve(cs, start, target, residual, t_lo, t_hi, rtol=0.01):
    """The least S-curve time [s] whose linear residual is at most ``residual`` [m].

    The residual of an S-curve is not monotone in its time (its spectrum has nulls),
    so the search scans, then bisects the first bracket.
    """
    times = np.linspace(t_lo, t_hi, 12)
    res = [linear_residuals(cs, [PointToPoint(start, target, t, "scurve")])[0] for t in times]
    ok = [i for i, r in enumerate(res) if r <= residual]
    if not ok:
        return float("nan")
    i = ok[0]
    if i == 0:
        return float(times[0])
    lo, hi = times[i - 1], times[i]
    while hi - lo > rtol * hi:
        mid = 0.5 * (lo + hi)
        if linear_residuals(cs, [PointToPoint(start, target, mid, "scurve")])[0] <= residual:
            hi = mid
        else:
            lo = mid
    return float(hi)


def main() -> None:
    """Print the comparison table."""
    params = load_parameters(ROBOT)
    cs = CoupledSystem(params, "velocity")
    volume = make_grid(params, (3, 3, 2), np.array([[-0.08, 0.08], [-0.08, 0.08],
                                                    [-0.1, 0.0]])).points()[1]
    print(f"{'move':16s}{'shaper':>10s}{'delay [ms]':>11s}{'T [ms]':>8s}{'S-curve [um]':>14s}"
          f"{'shaped, same T [um]':>21s}{'S-curve T at shaped residual [ms]':>35s}"
          f"{'shaped T [ms]':>15s}{'I S-curve/shaped [A]':>22s}{'planned T [ms]':>16s}"
          f"{'planned residual [um]':>23s}{'S-curve T at it [ms]':>22s}{'I planned [A]':>15s}")
    for name, (start, target, t_move) in MOVES.items():
        plain_move = PointToPoint(start, target, t_move, "scurve", params=params)
        # the shaper for this move: its direction along it and over the volume
        design = shape_move(cs, plain_move, workspace_poses=volume).design
        delay = design.added_delay
        same_time = ShapedTrajectory(PointToPoint(start, target, t_move - delay, "scurve",
                                                  params=params), design.shaper)
        shaped = ShapedTrajectory(plain_move, design.shaper)
        plain, _ = verify_move(cs, plain_move)
        equal_t, _ = verify_move(cs, same_time)
        full, _ = verify_move(cs, shaped)
        planned = plan_move(cs, start, target, MotionLimits.from_robot(cs, PLAN_BOUND_M))
        t_scurve = shortest_scurve_nonlinear(cs, start, target,
                                             planned.check.residual_vibration)["duration_s"]
        t_equal = shortest_scurve(cs, start, target, full.residual_vibration, 0.5 * t_move,
                                  6.0 * t_move)
        print(f"{name:16s}{design.kind:>10s}{1e3 * delay:11.1f}{1e3 * t_move:8.0f}"
              f"{1e6 * plain.residual_vibration:14.3g}"
              f"{1e6 * equal_t.residual_vibration:21.3g}{1e3 * t_equal:35.0f}"
              f"{1e3 * shaped.duration:15.0f}"
              f"{plain.peak_current:11.3g}/{full.peak_current:<10.3g}"
              f"{1e3 * planned.duration:16.1f}{1e6 * planned.check.residual_vibration:23.3g}"
              f"{1e3 * t_scurve:22.1f}{planned.check.peak_current:15.3g}"
              f"{'' if planned.met else '  (plan exceeds a limit)'}")


if __name__ == "__main__":
    main()
