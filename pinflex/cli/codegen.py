"""``pinflex codegen``: C source of one chain's servo drive and cascade controller."""

from __future__ import annotations

import argparse

from pinflex.cli.common import add_config, add_json, check_outputs, delta_kind, emit
from pinflex.servo.names import DEFAULT_NAME


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``codegen`` command."""
    p = subparsers.add_parser(
        "codegen",
        description=(
            "Write NAME.c and NAME.h (CasADi code generation) with one chain's cascade "
            "controller, its drive with the gearbox spring, and the lumped no-mechanics "
            "closed loop, as continuous-time functions to embed in a real-time loop. The "
            "header comment documents the arguments and units."
        ),
    )
    add_config(p)
    p.add_argument("--out", required=True, metavar="DIR", help="output directory")
    p.add_argument("--name", default=DEFAULT_NAME, help=f"base name (default {DEFAULT_NAME})")
    p.add_argument("--saturation", choices=("hard", "smooth"), default="hard",
                   help="voltage limit in the controller (default hard clip)")
    add_json(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run ``pinflex codegen``."""
    from pinflex.servo.codegen import generate_servo_code, servo_functions

    check_outputs(args, {"--out": args.out}, directories=("--out",))
    params = delta_kind(args, "codegen")
    source, header = generate_servo_code(params, args.out, args.name, args.saturation)
    names = [f.name() for f in servo_functions(params, args.saturation, args.name)]
    emit(args, {"source": str(source), "header": str(header), "functions": names},
         f"wrote {source} and {header} ({', '.join(names)})")
    return 0
