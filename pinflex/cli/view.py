"""``pinflex view``: the robot in meshcat, its modes animated with the rods bending.

Without ``--sim`` or ``--static`` it animates a vibration mode at the pose (by
default the first rod-bending mode). ``--html FILE`` writes a self-contained
page that opens offline; otherwise a meshcat server starts, its URL is printed
and the command blocks until Ctrl-C.
"""

from __future__ import annotations

import argparse
import signal
import sys
import time

from pinflex.cli.common import add_config, add_pose, check_outputs, robot
from pinflex.cli.common import pose as pose_of
from pinflex.exceptions import ConfigError


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``view`` command."""
    p = sub.add_parser(
        "view",
        description="Show the robot in meshcat (a browser viewer). By default the first "
        "rod-bending mode at the pose is animated with the rods bending; --mode K picks "
        "mode K (1 = lowest), --static shows the static equilibrium, --sim FILE plays a "
        "'pinflex simulate' result. --html FILE writes a self-contained page that opens "
        "offline; without it the viewer's URL is printed and the command runs until Ctrl-C.",
    )
    add_config(p)
    add_pose(p, required=False, home=True)
    what = p.add_mutually_exclusive_group()
    what.add_argument("--mode", type=int, metavar="K", help="animate mode K (1 = lowest)")
    what.add_argument("--sim", metavar="FILE", help="play a 'pinflex simulate' result (NPZ)")
    what.add_argument("--static", action="store_true", help="show the static equilibrium")
    p.add_argument("--html", metavar="FILE", help="write a self-contained HTML page and exit")
    p.add_argument(
        "--scale", type=float, metavar="M", default=None,
        help="largest drawn displacement of a mode [m] (default: 12%% of the rod length)",
    )
    p.add_argument(
        "--exaggerate", type=float, metavar="X", default=1.0,
        help="draw the rods' elastic deflection X times larger with --sim or --static "
        "(real deflections are micrometres; default 1)",
    )
    p.add_argument(
        "--period", type=float, metavar="S", default=2.0,
        help="playback time of one mode cycle [s] (default 2)",
    )
    p.add_argument(
        "--speed", type=float, metavar="X", default=1.0,
        help="simulation playback speed, 1 = real time (default 1)",
    )
    p.add_argument(
        "--fps", type=float, default=30.0, help="playback frames per second (default 30)"
    )
    p.add_argument(
        "--color", choices=("strain", "deflection"), default=None,
        help="colour the rods by bending strain or elastic deflection",
    )
    p.add_argument("--workspace", action="store_true", help="draw the reachable workspace")
    p.add_argument(
        "--no-decorations", action="store_true", help="white background, no grid or axes"
    )
    p.add_argument("--paused", action="store_true", help="open the animation paused at frame 0")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run ``pinflex view``."""
    import numpy as np

    from pinflex.visual import (  # meshcat is heavy: imported only by this command
        delta_viewer,
        load_simulation,
        play_simulation,
        show_delta_mode,
        show_equilibrium,
    )

    for flag, value in (("--scale", args.scale), ("--period", args.period),
                        ("--speed", args.speed), ("--fps", args.fps),
                        ("--exaggerate", args.exaggerate)):
        if value is not None and not (np.isfinite(value) and value > 0.0):
            raise ConfigError(f"{flag} {value:g}: it must be a number > 0", key=flag[2:])
    check_outputs(args, {"--html": args.html})
    sim = load_simulation(args.sim) if args.sim else None
    delta = sim.delta if sim is not None else robot(args)
    pose = pose_of(args, delta)
    viewer = delta_viewer(
        delta,
        live=args.html is None,
        decorations=not args.no_decorations,
        workspace=args.workspace,
    )
    try:
        lines = []
        play = not args.paused
        if sim is not None:
            n = play_simulation(
                viewer, sim, args.speed, args.fps, args.color, play, args.exaggerate
            )
            lines.append(
                f"simulation {sim.path}: {sim.t[-1] - sim.t[0]:.6g} s at speed {args.speed:g}, "
                f"{n} frames"
            )
        elif args.static:
            show_equilibrium(viewer, delta, pose, args.color, args.exaggerate)
            lines.append(f"static equilibrium at pose {[float(v) for v in pose]} m")
        else:
            index = None
            modes = delta.modes(pose)
            if args.mode is not None:
                n_modes = modes.frequencies_hz.size
                if not 1 <= args.mode <= n_modes:
                    raise ConfigError(
                        f"--mode {args.mode}: the robot has {n_modes} modes at this pose; "
                        f"choose 1 .. {n_modes}",
                        key="mode",
                    )
                index = args.mode - 1
            modes, k = show_delta_mode(
                viewer, delta, pose, index, args.scale, args.period,
                args.color, play, modes,
            )
            lines.append(
                f"mode {k + 1} of {modes.frequencies_hz.size} at pose "
                f"{[float(v) for v in pose]} m: "
                f"{modes.frequencies_hz[k]:.6g} Hz, {modes.labels[k]}"
            )
        if viewer.colours is not None:
            c = viewer.colours
            lines.append(f"rod colours: {c.field} 0 (dark blue) .. {c.vmax:.3g} {c.unit} (red)")
        if args.html:
            path = viewer.write_html(args.html)
            lines.append(f"wrote {path}")
            sys.stdout.write("\n".join(lines) + "\n")
            return 0
        lines.append(f"meshcat viewer: {viewer.url}  (Ctrl-C to stop)")
        sys.stdout.write("\n".join(lines) + "\n")
        sys.stdout.flush()
        previous = signal.signal(signal.SIGTERM, _interrupt)  # a kill stops the server too
        try:
            while True:
                time.sleep(3600)
        except KeyboardInterrupt:
            return 0
        finally:
            signal.signal(signal.SIGTERM, previous)
    finally:
        viewer.close()


def _interrupt(signum: int, frame: object) -> None:
    raise KeyboardInterrupt
