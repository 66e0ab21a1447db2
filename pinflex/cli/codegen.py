"""``pinflex codegen``: C source of one chain's servo drive and cascade controller."""

from __future__ import annotations

import argparse
from typing import Any

from pinflex.cli.common import add_config, add_json, check_outputs, emit, parameters
from pinflex.servo.names import DEFAULT_NAME


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``codegen`` command."""
    p = subparsers.add_parser(
        "codegen",
        description=(
            "Write NAME.c and NAME.h (CasADi code generation) with one chain's cascade "
            "controller, its drive with the gearbox spring, and the lumped no-mechanics "
            "closed loop, as continuous-time functions to embed in a real-time loop. The "
            "header comment documents the arguments and units. Any robot: a Delta kind's "
            "chains are equal; a URDF robot's chain is its first actuator or --actuator's, "
            "with the robot file's [drive]/[control] overrides (a robot without a lumped "
            "load has the rotor alone in the lumped loop)."
        ),
    )
    add_config(p)
    p.add_argument("--out", required=True, metavar="DIR", help="output directory")
    p.add_argument("--name", default=DEFAULT_NAME, help=f"base name (default {DEFAULT_NAME})")
    p.add_argument("--actuator", metavar="NAME",
                   help="the actuator whose chain to write (default: the first)")
    p.add_argument("--saturation", choices=("hard", "smooth"), default="hard",
                   help="voltage limit in the controller (default hard clip)")
    add_json(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run ``pinflex codegen``."""
    from pinflex.servo.codegen import generate_servo_code, servo_functions

    check_outputs(args, {"--out": args.out}, directories=("--out",))
    chain = _chain(args)
    source, header = generate_servo_code(chain, args.out, args.name, args.saturation)
    names = [f.name() for f in servo_functions(chain, args.saturation, args.name)]
    emit(args, {"source": str(source), "header": str(header), "functions": names},
         f"wrote {source} and {header} ({', '.join(names)})")
    return 0


def _chain(args: argparse.Namespace) -> Any:
    """The robot file of a Delta kind (its chains are equal), else the named actuator's chain."""
    from pinflex._checks import index_of
    from pinflex.flexible.robot import robot_of
    from pinflex.params import DeltaParameters
    from pinflex.params_rotary import RotaryDeltaParameters
    from pinflex.servo.codegen import ChainServo

    params = parameters(args)
    if isinstance(params, (DeltaParameters, RotaryDeltaParameters)) and args.actuator is None:
        return params
    robot = robot_of(params)
    actuated = robot.robot.actuated
    names = [a.actuator.name for a in actuated]
    i = 0 if args.actuator is None else index_of(names, args.actuator, "actuator")
    return ChainServo.of_actuator(actuated[i], robot.lumped_load_inertia)
