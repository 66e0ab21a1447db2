"""``pinflex config``: the robot file of any kind with units and comments."""

from __future__ import annotations

import argparse
import sys
from typing import TYPE_CHECKING

from pinflex._tables import ROBOT_KINDS
from pinflex.cli.common import add_config, check_outputs, parameters
from pinflex.exceptions import ConfigError

if TYPE_CHECKING:
    from pinflex.robot_file import RobotFile, UrdfRobotFile

KINDS = (*ROBOT_KINDS, "urdf")
"""What ``--kind`` takes: the built-in kinds and ``urdf`` (a ``[robot] urdf`` file)."""


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``config`` command."""
    p = sub.add_parser(
        "config",
        description="Print a complete robot file (TOML) with every key's unit and meaning "
        "in a comment: the reference robot of a kind (--kind, default linear_delta), or the "
        "robot of --config with its defaults filled in. For a [robot] urdf file: its [drive] "
        "and [control] override keys, those it does not set commented out with the URDF's "
        "value. Edit it and pass it back with --config.",
    )
    add_config(p)
    p.add_argument("--kind", choices=KINDS, default=None,
                   help="the robot kind whose default file to print (default: linear_delta; "
                   "urdf needs --config naming a [robot] urdf file); with --config, the kind "
                   "it must describe")
    p.add_argument("--out", metavar="FILE", default=None,
                   help="write the file to FILE instead of standard output")
    p.set_defaults(func=run)


def _robot_file(args: argparse.Namespace) -> RobotFile:
    """The robot file to print: of ``--config``, or the default of ``--kind``."""
    from pinflex.params import DeltaParameters
    from pinflex.params_rotary import RotaryDeltaParameters

    if args.config is None:
        if args.kind == "urdf":
            raise ConfigError("--kind urdf: a URDF robot's file names its URDF; give it with "
                              '--config FILE (a file with [robot] urdf = "robot.urdf")',
                              key="--kind")
        return RotaryDeltaParameters() if args.kind == "rotary_delta" else DeltaParameters()
    params = parameters(args)
    if args.kind is not None and params.kind != args.kind:
        raise ConfigError(f"--kind {args.kind}: {args.config} describes a robot of kind "
                          f"{params.kind}", key="--kind")
    return params


def _extension_values(spec: UrdfRobotFile) -> dict[str, float]:
    """The URDF's own value of each override key that all its actuators share."""
    from dataclasses import replace

    from pinflex.calibration.keys import parameter_value
    from pinflex.rigid.model import RobotModel
    from pinflex.robot_file import numeric_keys

    bare = replace(spec, drive={}, control={})
    model = RobotModel.from_file(spec.urdf, spec.package_dirs)
    values = {}
    for key in numeric_keys(bare):
        try:
            values[key] = parameter_value(bare, key, model)
        except ConfigError:  # the actuators differ in it, or lack it
            continue
    return values


def run(args: argparse.Namespace) -> int:
    """Run ``pinflex config``."""
    from pinflex.fileio import atomic_write_text
    from pinflex.robot_file import UrdfRobotFile
    from pinflex.robot_keys import commented_toml

    check_outputs(args, {"--out": args.out})
    params = _robot_file(args)
    extension = _extension_values(params) if isinstance(params, UrdfRobotFile) else None
    text = commented_toml(params, extension)
    if args.out is None:
        sys.stdout.write(text)
    else:
        atomic_write_text(args.out, text)
    return 0
