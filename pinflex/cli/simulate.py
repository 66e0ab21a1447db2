"""``pinflex simulate``: nonlinear time simulation of the coupled robot."""

from __future__ import annotations

import argparse
import math
import sys
import tomllib
from pathlib import Path

from pinflex.cli.common import (
    add_config,
    add_json,
    add_unstable,
    check_outputs,
    emit,
    parameters,
    robot,
    warn_unstable,
)
from pinflex.cli.progress import add_progress_option, progress_bar
from pinflex.exceptions import ConfigError
from pinflex.servo.names import LOOPS

BAUMGARTE_RATE = 500.0
"""Default closure stabilisation rate [1/s]: keeps the loops closed to 1e-10 m at rtol 1e-6."""

HELP = """\
Simulate the coupled rigid-flexible-servo robot (IDAS, exact Jacobians) from rest
at the trajectory's start pose, held there by the drives, following TRAJECTORY
(a name: step, point_to_point, pick_and_place; or a TOML file with `name = ...`
and the trajectory's arguments as keys), with optional platform force pulses.
Trajectories are in end-effector space, checked against the robot's workspace;
pick_and_place is the robot kind's standard cycle (a [robot] urdf robot gives
its cycle points: pick = [x, y, z], place = [x, y, z] in the file).

Output FILE (written atomically): NPZ with keys
  format = "pinflex-simulation-1"; t (n,) [s]; q (n, nq); eta (n, nf) [m];
  platform (n, 3) [m]; sliders (n, 3) [m]; motor_speed (n, 3) [rad/s];
  motor_current (n, 3) [A]; voltage (n, 3) [V]; gear_torque (n, 3) [N m];
  rod_midspan_deflection (n, 6, 2) [m] (body y, z of each rod at L/2);
  loop_residual (n,) [m] (max closure error); config_toml (0-d str);
  coordinate_names (q then eta); state_names; x (n, n_states);
  real_time_factor (simulated / wall time).
Read it with numpy.load(FILE). The summary (--json) gives the real-time factor.
"""


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``simulate`` command."""
    p = subparsers.add_parser("simulate", description=HELP,
                              formatter_class=argparse.RawDescriptionHelpFormatter)
    add_config(p)
    p.add_argument("--trajectory", required=True, metavar="NAME|FILE",
                   help="trajectory name or TOML file")
    p.add_argument("--duration", type=float, default=None, metavar="T",
                   help="simulated time [s] (default: the trajectory's duration, >= 0.01 s)")
    p.add_argument("--out", required=True, metavar="FILE", help="output NPZ file")
    p.add_argument("--loop", choices=LOOPS, default="position", help="servo configuration")
    p.add_argument("--sample-rate", type=float, default=5000.0, metavar="HZ",
                   help="output samples per second [Hz] (default 5000)")
    p.add_argument("--rtol", type=float, default=1e-6, help="relative tolerance (default 1e-6)")
    p.add_argument("--atol", type=float, default=1e-10,
                   help="absolute tolerance, SI units (default 1e-10)")
    p.add_argument("--baumgarte", type=float, default=BAUMGARTE_RATE, metavar="RATE",
                   help="closure stabilisation rate [1/s] (0: none; default "
                   f"{BAUMGARTE_RATE:g}); it acts only on loop-closure errors")
    p.add_argument("--method", choices=("bdf", "rk4"), default="bdf",
                   help="bdf: IDAS, variable-step BDF with error control (--rtol, --atol); "
                   "rk4: fixed-step explicit Runge-Kutta, every linear mode's frequency to "
                   "0.1 %% (the real-time path: with --jit faster than real time)")
    p.add_argument("--max-step", type=float, default=None, metavar="H",
                   help="rk4 only: an upper bound on the step [s] (default: from the fastest "
                   "mode of the linearization)")
    p.add_argument("--unresolved", choices=("keep", "damp"), default="keep",
                   help="rk4 only: keep (default) the modes faster than the output's Nyquist "
                   "rate to 0.56 %% in frequency, or damp them (only stable: a longer step, "
                   "faster; the modes the output resolves keep 0.1 %%)")
    p.add_argument("--jit", action="store_true",
                   help="compile the equations to C first (bdf: about 2 min, rk4: about 15 s; "
                   "once, cached), then much faster")
    p.add_argument("--force-pulse", nargs=5, type=float, action="append", default=[],
                   metavar=("START", "DURATION", "FX", "FY", "FZ"),
                   help="a rectangular world force on the platform [s, s, N, N, N]; repeatable")
    add_progress_option(p)
    add_unstable(p)
    add_json(p)
    p.set_defaults(func=run)


def _read(spec: str) -> tuple[str, dict]:
    """A trajectory's name and arguments: a name, or a TOML file with ``name`` and arguments."""
    from pinflex.fileio import read_text_file

    path = Path(spec)
    if path.suffix != ".toml":
        return spec, {}
    try:
        data = tomllib.loads(read_text_file(path, "trajectory file"))
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"trajectory file '{spec}' is not valid TOML: {exc}",
                          key="--trajectory") from exc
    name = data.pop("name", None)
    if not isinstance(name, str):
        raise ConfigError(f"trajectory file '{spec}' needs a string key 'name'", key="name")
    return name, data


def _trajectory(spec: str, rob):
    """The trajectory of ``--trajectory`` (end-effector space), checked against the workspace.

    The linear Delta is checked by its rod rule (through its robot file), any other robot
    by its own reach.
    """
    from pinflex.motion.trajectories import trajectory_by_name

    name, data = _read(spec)
    return trajectory_by_name(name, rob, **data)


def run(args: argparse.Namespace) -> int:
    """Run ``pinflex simulate``."""
    import numpy as np

    from pinflex.coupled.simulate import (
        SATURATION_FRACTION,
        ForcePulse,
        reference_function,
        simulate,
    )
    from pinflex.coupled.system import CoupledSystem

    check_outputs(args, {"--out": args.out})
    params = parameters(args)
    rob = robot(args, params)
    traj = _trajectory(args.trajectory, rob)
    duration = args.duration if args.duration is not None else max(traj.duration, 0.01)
    if not (math.isfinite(duration) and duration > 0):
        raise ConfigError(f"--duration {duration}: must be positive [s]", key="--duration")
    pulses = [ForcePulse(a, b, (fx, fy, fz)) for a, b, fx, fy, fz in args.force_pulse]
    cs = CoupledSystem(rob, args.loop, baumgarte_rate=args.baumgarte)
    start_pose = np.asarray(traj.sample(0.0)[0], dtype=float)
    op = cs.operating_point(start_pose)
    commands = reference_function(cs, op, traj)
    if args.allow_unstable:
        from pinflex.coupled.linearization import coupled_linear_model

        warn_unstable(args, coupled_linear_model(cs, op=op), f"the {args.loop} loop at the "
                      f"start pose {start_pose.tolist()} m")

    bar = progress_bar(args, "s", prefix="pinflex simulate")

    if args.jit:
        from pinflex.coupled.compile_cache import cache_directory

        cost = "about 2 min" if args.method == "bdf" else "about 15 s"
        sys.stderr.write("pinflex simulate: --jit compiles the equations once per robot, sample "
                         f"rate and method settings ({cost}), cached in {cache_directory()}\n")
    res = simulate(cs, duration, op, commands, pulses, args.sample_rate, args.rtol, args.atol,
                   args.jit, None if bar is None else bar.update,
                   method=args.method, max_step=args.max_step,
                   allow_unstable=args.allow_unstable, unresolved=args.unresolved)
    res.save(args.out, params.to_toml())
    saturation = res.voltage_saturation()
    result = {
        "out": str(args.out),
        "duration_s": duration,
        "samples": int(res.t.size),
        "wall_time_s": res.wall_time,
        "real_time_factor": res.real_time_factor,
        "max_loop_residual_m": float(np.max(res.loop_residual)),
        "method": args.method,
        "unresolved": args.unresolved,
        "final_platform": res.y[-1, :3],
        "voltage_saturation": saturation,
    }
    text = (f"simulated {duration:.4g} s in {res.wall_time:.4g} s (real-time factor "
            f"{res.real_time_factor:.3g}); max loop residual {result['max_loop_residual_m']:.3g} "
            f"m; wrote {args.out}")
    if saturation["samples"]:
        note = (f"the armature voltage SATURATED (|V| >= {SATURATION_FRACTION:.0%} of the "
                f"{saturation['limit_v']:g} V supply) in {saturation['samples']} of "
                f"{res.t.size} samples, from t = {saturation['first_t_s']:.6g} s: the "
                "response is limited by the supply, not by the controller")
        text += "\n" + note
        sys.stderr.write(f"pinflex simulate: WARNING: {note}\n")
    emit(args, result, text)
    return 0
