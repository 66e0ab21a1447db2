"""``pinflex ik`` and ``pinflex fk``: kinematics of any robot (the kind's closed forms if any).

The actuator positions are named by the robot: ``sliders`` [m] for the linear
Delta, ``arms`` [rad] for the rotary Delta; every robot also gives them as
``actuators`` (m or rad, actuator order). A robot without closed forms (a
``[robot] urdf`` file) uses the general Newton assembly from its reference
configuration.
"""

from __future__ import annotations

import argparse
from typing import TYPE_CHECKING

from pinflex.cli.common import add_config, add_json, add_pose, emit, fmt, robot
from pinflex.exceptions import ConfigError

if TYPE_CHECKING:
    import numpy as np

UNITS = {"slider": "m", "arm": "rad"}
"""Units of each kind's actuator positions (a generic robot's: m or rad per joint)."""


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``ik`` and ``fk`` commands."""
    ik = sub.add_parser(
        "ik",
        description="Inverse kinematics: the actuator positions that put the platform "
        "centre (the end effector's origin) at POSE: slider heights [m] of the linear "
        "Delta, arm angles [rad] of the rotary Delta, and every robot's 'actuators'. A "
        "pose outside the workspace exits 2 and names the chain that cannot reach.",
    )
    add_config(ik)
    add_pose(ik)
    add_json(ik)
    ik.set_defaults(func=run_ik)
    fk = sub.add_parser(
        "fk",
        description="Forward kinematics: the platform centre position [m] for the "
        "actuator positions: --sliders S1 S2 S3 [m] (linear Delta, the platform below "
        "the sliders), --arms A1 A2 A3 [rad] (rotary Delta, the platform below the "
        "elbows) or --actuators ... (any robot, actuator order).",
    )
    add_config(fk)
    given = fk.add_mutually_exclusive_group(required=True)
    given.add_argument("--sliders", nargs=3, type=float, metavar=("S1", "S2", "S3"),
                       help="slider heights [m] (linear Delta)")
    given.add_argument("--arms", nargs=3, type=float, metavar=("A1", "A2", "A3"),
                       help="arm angles [rad] (rotary Delta)")
    given.add_argument("--actuators", nargs="+", type=float, metavar="Q",
                       help="actuator positions [m or rad] in actuator order (any robot)")
    add_json(fk)
    fk.set_defaults(func=run_fk)


def _named(rob, values: np.ndarray) -> dict[str, object]:
    out: dict[str, object] = {}
    if rob.actuator_signal in UNITS:
        out[f"{rob.actuator_signal}s"] = values
    out["actuators"] = values
    return out


def _unit(rob) -> str:
    return UNITS.get(rob.actuator_signal, "m or rad")


def run_ik(args: argparse.Namespace) -> int:
    """Run ``pinflex ik``."""
    import numpy as np

    rob = robot(args)
    values = rob.actuators_of(rob.configuration(np.asarray(args.pose, dtype=float)))
    name = f"{rob.actuator_signal}s"
    emit(args, {"pose": list(args.pose), **_named(rob, values)},
         f"pose    {fmt(args.pose)} m\n{name:<7} {fmt(values, 9)} {_unit(rob)}")
    return 0


def run_fk(args: argparse.Namespace) -> int:
    """Run ``pinflex fk``."""
    import numpy as np

    rob = robot(args)
    for option, signal in (("sliders", "slider"), ("arms", "arm")):
        if getattr(args, option) is not None and rob.actuator_signal != signal:
            other = f"--{rob.actuator_signal}s or " if rob.actuator_signal in UNITS else ""
            raise ConfigError(
                f"--{option} is for a robot whose actuators are {option}; this robot's are "
                f"{rob.actuator_signal}s: give {other}--actuators", key=f"--{option}",
            )  # fmt: skip
    values = np.asarray(args.sliders or args.arms or args.actuators, dtype=float)
    n = len(rob.robot.actuated)
    if values.size != n:
        raise ConfigError(f"--actuators takes {n} values (the robot has {n} actuators), got "
                          f"{values.size}", key="--actuators")
    if all(np.isfinite(values)):
        pose = rob.pose_of(rob.configuration_from_actuators(values))
    else:
        raise ConfigError("actuator positions must be finite numbers", key="--actuators")
    name = f"{rob.actuator_signal}s"
    emit(args, {**_named(rob, values), "pose": pose},
         f"{name:<7} {fmt(values)} {_unit(rob)}\npose    {fmt(pose, 9)} m")
    return 0
