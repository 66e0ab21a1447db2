"""Shared pieces of the command line: common options, output and error handling.

Light at import (the standard library and :mod:`pinflex.exceptions` only), so that
the command modules can build their parsers from it without loading the numerical
stack (see :mod:`pinflex.cli.main`); each helper imports what it needs when called.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    import numpy as np

    from pinflex.robot_file import RobotFile


def add_config(parser: argparse.ArgumentParser) -> None:
    """Add ``--config FILE`` (default: the reference robot)."""
    parser.add_argument(
        "--config",
        metavar="FILE",
        default=None,
        help="robot file (TOML); default: the reference robot",
    )


def add_json(parser: argparse.ArgumentParser) -> None:
    """Add ``--json``: print one JSON object on standard output and nothing else."""
    parser.add_argument(
        "--json", action="store_true", help="print one JSON object on standard output"
    )


def add_pose(parser: argparse.ArgumentParser, required: bool = True, home: bool = False) -> None:
    """Add ``--pose X Y Z`` [m] (optional: the robot's home pose with ``home``, else 0 0 0)."""
    parser.add_argument(
        "--pose",
        nargs=3,
        type=float,
        metavar=("X", "Y", "Z"),
        required=required,
        default=None if required or home else [0.0, 0.0, 0.0],
        help="platform centre (end-effector origin) position [m] in the world frame"
        + ("; default: the robot's home pose" if home else ""),
    )


def add_unstable(parser: argparse.ArgumentParser) -> None:
    """Add ``--allow-unstable``: compute at an unstable operating point (with a warning)."""
    parser.add_argument("--allow-unstable", action="store_true",
                        help="go on when the closed loop is unstable at the operating point "
                        "(refused otherwise); a warning says so")


def warn_unstable(args: argparse.Namespace, model: Any, what: str) -> None:
    """Refuse an unstable ``model`` unless ``--allow-unstable``; then warn loudly on stderr."""
    from pinflex.linear.stability import check_stable

    res = check_stable(model, what, args.allow_unstable, "--allow-unstable")
    if not res.stable:
        sys.stderr.write(f"pinflex {args.command}: WARNING: {what} is UNSTABLE "
                         f"({res.describe()}); computing anyway (--allow-unstable): the "
                         "results describe no steady state\n")


def parameters(args: argparse.Namespace) -> RobotFile:
    """The robot file named by ``--config``, of any kind (default: the reference Delta)."""
    from pinflex.robot_file import load_robot_file

    return load_robot_file(args.config)


def home_pose(params: RobotFile) -> list[float]:
    """The home pose [m]: linear Delta 0 0 0, rotary 0 0 -L_b, a URDF robot's reference one.

    (A URDF robot's is its end effector in the extension's reference configuration.)
    """
    from pinflex.robot_file import UrdfRobotFile

    if isinstance(params, UrdfRobotFile):
        from pinflex.robots import build_robot

        return [float(v) for v in build_robot(params).home_pose]
    home = getattr(params, "home_pose", None)
    return [0.0, 0.0, 0.0] if home is None else [float(v) for v in home]


def robot(args: argparse.Namespace, params: RobotFile | None = None):
    """The robot of ``--config`` (or of ``params``): a :class:`~pinflex.flexible.robot.Robot`."""
    from pinflex.robots import build_robot

    return build_robot(parameters(args) if params is None else params)


def pose(args: argparse.Namespace, rob) -> np.ndarray:
    """``--pose`` [m], or the robot's home pose when it was not given."""
    import numpy as np

    if getattr(args, "pose", None) is None:
        return np.asarray(rob.home_pose, dtype=float)
    return np.asarray(args.pose, dtype=float)


def input_paths(args: argparse.Namespace) -> dict[str, str | None]:
    """The input files named on the command line (robot file, trajectory file, simulation)."""
    inputs: dict[str, str | None] = {"--config": getattr(args, "config", None)}
    trajectory = getattr(args, "trajectory", None)
    if trajectory is not None and Path(trajectory).suffix == ".toml":
        inputs["--trajectory"] = trajectory
    inputs["--sim"] = getattr(args, "sim", None)
    return inputs


def check_outputs(args: argparse.Namespace, outputs: Mapping[str, str | Path | None],
                  directories: Iterable[str] = ()) -> dict[str, Path]:
    """Check a command's outputs before it computes (see :func:`pinflex.fileio.check_output_paths`).

    No output may be a special file or a folder, lie in a missing folder, or be
    the same file as another output or as one of the command's inputs.
    """
    from pinflex.fileio import check_output_paths

    return check_output_paths(outputs, input_paths(args), directories)


def emit(args: argparse.Namespace, result: dict[str, Any], text: str) -> None:
    """Print ``result`` as one JSON object with ``--json``, else the human ``text``."""
    if getattr(args, "json", False):
        from pinflex.fileio import json_text

        sys.stdout.write(json_text(result) + "\n")
    else:
        sys.stdout.write(text.rstrip("\n") + "\n")


def fmt(values: Any, digits: int = 6) -> str:
    """Format a vector of numbers compactly."""
    import numpy as np

    return "[" + ", ".join(f"{v:.{digits}g}" for v in np.ravel(values)) + "]"


MOVE_OFFSET = (0.03, 0.0, 0.0)
"""Default target of a point-to-point command, from its start [m]."""


def add_move_poses(p: argparse.ArgumentParser) -> None:
    """``--start`` and ``--target`` [m]; by default the robot's home pose and 30 mm along x."""
    p.add_argument("--start", nargs=3, type=float, default=None, metavar=("X", "Y", "Z"),
                   help="start pose [m] (default: the robot's home pose; the linear Delta's "
                   "is 0 0 0)")
    p.add_argument("--target", nargs=3, type=float, default=None, metavar=("X", "Y", "Z"),
                   help="target pose [m] (default: the home pose + 0.03 0 0)")


def move_poses(args: argparse.Namespace, home: Iterable[float]) -> tuple[list[float], list[float]]:
    """``--start`` and ``--target`` [m], the defaults taken from ``home`` (the robot's home)."""
    at = [float(v) for v in home]
    start = at if args.start is None else list(args.start)
    target = ([h + d for h, d in zip(at, MOVE_OFFSET, strict=True)] if args.target is None
              else list(args.target))
    return start, target
