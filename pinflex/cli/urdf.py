"""``pinflex urdf``: write the URDF (with the pinflex extension) of a robot file."""

from __future__ import annotations

import argparse

from pinflex.cli.common import add_config, add_json, check_outputs, emit, parameters


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``urdf`` command."""
    p = sub.add_parser(
        "urdf",
        description="Generate the URDF of a robot file, with the pinflex extension "
        "(loop closures, actuators with their drive and control parameters, flexible "
        "links, end effector, home configuration), atomically. For a [robot] urdf file: "
        "its URDF with the file's [drive] and [control] overrides written into every "
        "actuator, so that the written URDF alone is the same robot.",
    )
    add_config(p)
    p.add_argument("--out", required=True, metavar="FILE", help="URDF file to write")
    add_json(p)
    p.set_defaults(func=run)


def urdf_text(params) -> str:
    """The URDF text of a robot-file object of any kind."""
    if params.kind == "linear_delta":
        from pinflex.delta.urdf import urdf_string

        return urdf_string(params)
    if params.kind == "rotary_delta":
        from pinflex.rotary.urdf import urdf_string as rotary_urdf

        return rotary_urdf(params)
    from pinflex.fileio import read_text_file
    from pinflex.rigid.extension import with_actuator_attributes

    text = read_text_file(params.urdf, "URDF")
    return with_actuator_attributes(text, {**params.drive, **params.control})


def run(args: argparse.Namespace) -> int:
    """Run ``pinflex urdf``."""
    from pinflex.fileio import atomic_write_text

    check_outputs(args, {"--out": args.out})
    path = atomic_write_text(args.out, urdf_text(parameters(args)))
    emit(args, {"urdf": str(path)}, f"wrote {path}")
    return 0
