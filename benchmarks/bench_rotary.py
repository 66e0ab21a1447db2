"""The rotary Delta: mechanical modes and coupled linearization per pose; an RK4 move.

Targets (one core), as the linear Delta's: mechanical modes under 2 ms per pose,
coupled linearization plus eigen-analysis under 5 ms per pose, the compiled RK4
simulation of a move (2 modes per plane, all loops closed) faster than real time.
With flexible arms (``[arm] flexible = true``, 2 shapes per arm plane): mechanical
modes under 4 ms per pose, RK4 faster than real time. Their second shapes (~3.6 kHz) lie
above a 2 kHz output's Nyquist rate (which resolves the first 20 modes, up to ~690 Hz), so
the flexible-arm move is run at 5 kHz and at 2 kHz, with those modes kept (the default)
and, at 2 kHz, damped (``unresolved="damp"``: 5 steps per sample instead of 12; at 5 kHz
the resolved 2.47 kHz mode sets the same step either way).
"""

from __future__ import annotations

import statistics
import time

import numpy as np

from benchmarks.common import median_time, report

BAUMGARTE = 500.0
"""Closure stabilisation [1/s]: the default of ``pinflex simulate``."""

POSES = (np.array([0.0, 0.0, -0.55]), np.array([0.10, -0.05, -0.60]),
         np.array([-0.12, 0.08, -0.48]))
"""The spec's check poses [m]."""


def main() -> list[str]:
    """Run the benchmark (rigid arms, then flexible arms); returns the report lines."""
    from pinflex.params_rotary import RotaryDeltaParameters

    flexible = RotaryDeltaParameters().with_values(**{"arm.flexible": True})
    return run(None, "rotary") + run(flexible, "rotary, flexible arms", FLEXIBLE_RUNS)


RUNS = ((5000.0, "keep"),)
"""The RK4 runs of the move: (output rate [Hz], treatment of unresolved modes)."""

FLEXIBLE_RUNS = ((5000.0, "keep"), (2000.0, "keep"), (2000.0, "damp"))
"""The flexible-arm robot's runs (module docstring)."""


def run(params, name: str, runs=RUNS) -> list[str]:
    """The benchmark of one rotary Delta (``params`` None: the spec's, rigid arms)."""
    from pinflex.coupled.linearization import coupled_linear_model
    from pinflex.coupled.simulate import reference_function, simulate
    from pinflex.coupled.system import CoupledSystem
    from pinflex.linear.analysis import modal_summary
    from pinflex.motion.trajectories import by_name
    from pinflex.rotary.robot import RotaryDelta

    lines = []
    robot = RotaryDelta(params)
    robot.modes(POSES[0])
    counter = iter(range(10**9))
    lines.append(report(f"{name}: modes per pose (equilibrium+eig)",
                        median_time(lambda: robot.modes(POSES[next(counter) % 3]), repeats=60)))
    cs = CoupledSystem(robot, "position", baumgarte_rate=BAUMGARTE)
    ops = [cs.operating_point(p) for p in POSES]
    lines.append(report(f"{name}: coupled linearization + eig per pose",
                        median_time(lambda: modal_summary(coupled_linear_model(
                            cs, op=ops[next(counter) % 3])), repeats=60)))
    home = POSES[0]
    traj = by_name("point_to_point", None, start=tuple(home),
                   target=tuple(home + [0.05, -0.03, 0.03]), duration=0.3)
    op = cs.operating_point(home)
    cmd = reference_function(cs, op, traj)
    for rate, unresolved in runs:
        def move(rate=rate, unresolved=unresolved):
            return simulate(cs, traj.duration, op, cmd, sample_rate_hz=rate, jit=True,
                            method="rk4", unresolved=unresolved)

        label = f"{name} rk4 {rate / 1e3:g} kHz, unresolved {unresolved}"
        start = time.perf_counter()
        move()
        lines.append(f"{label + ': compilation (cached) + first run':<52s} "
                     f"{time.perf_counter() - start:9.1f} s")
        results, cpu = [], []

        def timed(move=move, results=results, cpu=cpu):
            cpu_start = time.process_time()
            results.append(move())
            cpu.append(time.process_time() - cpu_start)

        stats = median_time(timed, repeats=3, warmup=0)
        lines.append(report(f"  point-to-point {traj.duration:.3g} s, "
                            f"step {results[0].rk4_step * 1e6:.3g} us", stats, 1.0, "s"))
        lines.append(f"{'  real-time factor (simulated / wall), median':<52s} "
                     f"{traj.duration / stats['median_s']:9.3f}")
        lines.append(f"{'  real-time factor (simulated / CPU), median':<52s} "
                     f"{traj.duration / statistics.median(cpu):9.3f}")
        lines.append(f"{'  max loop residual':<52s} "
                     f"{max(float(np.max(r.loop_residual)) for r in results):9.3g} m")
    return lines


if __name__ == "__main__":
    for line in main():
        print(line)
