"""Planning: a vibration-bounded minimum-time point-to-point move on the printer-like Delta.

Target: a planned point-to-point move in at most 30 s on one core. One plan is the
whole of ``pinflex plan`` after the robot file is read: the actuator path, the
coupled linear models at three path poses, the bisection of the move time (one
linear program per time), the nonlinear RK4 check of every round and the
tightening rounds. The integrator is compiled on the warm-up run (cached on disk
afterwards, as for ``pinflex plan``).
"""

from __future__ import annotations

import os
from pathlib import Path

from benchmarks.common import median_time, report

PRINTER = Path(__file__).resolve().parents[1] / "examples" / "printer_delta.toml"


def main() -> list[str]:
    """Run the benchmark; returns the report lines."""
    from pinflex.coupled.system import CoupledSystem
    from pinflex.motion.planning import MotionLimits, plan_move
    from pinflex.params import load_parameters

    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})  # one core
    cs = CoupledSystem(load_parameters(PRINTER), "velocity")
    limits = MotionLimits.from_robot(cs, residual_m=2e-6)
    moves = []
    stats = median_time(lambda: moves.append(plan_move(cs, [-0.015, 0.0, 0.0],
                                                       [0.015, 0.0, 0.0], limits)),
                        repeats=3, warmup=1)
    last = moves[-1]
    lines = [report("planned 30 mm move, 2 um bound (one core), target <= 30 s", stats, 1.0,
                    "s"),
             f"  move {1e3 * last.duration:.4g} ms, {last.rounds} round(s), {last.solves} "
             f"solves, measured residual {last.check.residual_vibration:.3g} m"]
    return lines


if __name__ == "__main__":
    for line in main():
        print(line)
