"""``pinflex config``: the robot file with units and comments."""

from __future__ import annotations

import argparse
import sys

from pinflex.cli.common import add_config, linear_delta


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``config`` command."""
    p = sub.add_parser(
        "config",
        description="Print a complete robot file (TOML) with every key's unit and meaning "
        "in a comment: the reference robot, or the robot of --config with its defaults "
        "filled in. Edit it and pass it back with --config.",
    )
    add_config(p)
    p.add_argument("--out", metavar="FILE", default=None,
                   help="write the file to FILE instead of standard output")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run ``pinflex config``."""
    from pinflex.fileio import atomic_write_text
    from pinflex.robot_keys import commented_toml

    text = commented_toml(linear_delta(args, "config"))
    if args.out is None:
        sys.stdout.write(text)
    else:
        atomic_write_text(args.out, text)
    return 0
