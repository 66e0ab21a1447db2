"""Entry point of the ``pinflex`` command line (also ``python -m pinflex``).

Each command lives in its own module of this package with a ``register(subparsers)``
function that adds its parser and sets ``func``. Only the module of the command being
run is imported, so ``pinflex --help`` and ``pinflex --version`` do not load the
numerical stack; :data:`COMMANDS` holds the one-line help of every command. Errors
become one sentence on standard error: exit status 2 for bad input (file, key, value,
unreachable pose), 1 for a failure inside (``-vv`` adds its traceback).

The parser/implementation split (``pinflex CMD --help`` loads no NumPy, SciPy, CasADi,
Pinocchio, matplotlib, pyarrow, ...; ``tests/test_api.py`` checks every command of
:data:`COMMANDS` by ``sys.modules``). A command module (``cli/<command>.py``):

- imports at module level only the standard library and the light modules:
  :mod:`pinflex.cli.common`, :mod:`pinflex.cli.progress`,
  :mod:`pinflex.cli.sweep_options`, :mod:`pinflex.exceptions`, and the import-free
  modules of names and defaults (:mod:`pinflex.servo.names` (``LOOPS``),
  :mod:`pinflex.sweep.defaults`, :mod:`pinflex.motion.shaper_kinds`,
  :mod:`pinflex.tuning.limits`);
- builds its parser in ``register`` from those alone: a default or a list of choices
  that the help shows lives in such a light module (add it there, and let the
  numerical module import it from there, so that it is written once);
- imports everything numerical (``numpy`` included) inside ``run`` and the helpers
  that ``run`` calls; names used only in annotations go under ``TYPE_CHECKING``.

A new command: its module with ``register`` and ``run`` as above, and one line in
:data:`COMMANDS`.
"""

from __future__ import annotations

import argparse
import importlib
import logging
import math
import re
import signal
import sys
import threading
from collections.abc import Sequence
from typing import Any, NamedTuple, NoReturn

from pinflex.exceptions import (
    ConfigError,
    PinflexError,
    SingularConfigurationError,
    UnreachablePoseError,
)

BAD_INPUT = (ConfigError, UnreachablePoseError, SingularConfigurationError, FileNotFoundError)
"""Exceptions that mean bad input (exit status 2); every other failure exits 1."""


class Command(NamedTuple):
    """Where a command is defined and what ``pinflex --help`` says about it."""

    module: str
    help: str


COMMANDS: dict[str, Command] = {
    "ik": Command("kinematics", "actuator positions for a platform position"),
    "fk": Command("kinematics", "platform position for actuator positions"),
    "statics": Command("statics", "static equilibrium under gravity at a pose"),
    "config": Command("config", "print the default robot file with units and comments"),
    "urdf": Command("urdf", "write the robot's URDF"),
    "frf": Command("frf", "frequency response of the linearised system"),
    "codegen": Command("codegen", "write the servo drive and controller as C source and header"),
    "view": Command("view", "show the robot in meshcat: a mode shape, the equilibrium or a "
                    "simulation"),
    "modes": Command("modes", "natural frequencies and damping ratios at a pose"),
    "simulate": Command("simulate", "nonlinear time simulation"),
    "map": Command("map", "natural frequencies over a grid of the workspace"),
    "sweep": Command("sweep", "natural frequencies over a grid of robot-file values (e.g. gains)"),
    "montecarlo": Command("sweep", "natural frequencies of robots drawn from tolerance "
                          "distributions"),
    "report": Command("report", "the paper's whole analysis: figures 14-24, frequency table, "
                      "calibration, trends"),
    "calibrate": Command("calibrate", "identify parameters so that the platform-z resonances "
                         "meet measured frequencies"),
    "tune": Command("tune", "tune k_pp, k_pv, T_iv for bandwidth within damping, peak and "
                    "margin limits"),
    "shape": Command("shape", "input shaper for a move (designed and verified)"),
    "plan": Command("plan", "least-time move within the drive limits and a residual-vibration "
                    "bound (planned and verified)"),
}
"""Every command, in the order of ``--help``: the :mod:`pinflex.cli` module that
registers it and its one-line help."""

NEGATIVE_NUMBER = re.compile(
    r"^-(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?$|^-(?:inf|infinity|nan)$", re.IGNORECASE)
"""A negative number as a value (``-1e-3``, ``-.5``, ``-inf``), never taken for an option."""


def finite_float(text: str) -> float:
    """An option's float value; NaN and infinities are refused."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"{text!r} is not a finite number")
    return value


class Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one sentence and that reads ``-1e-3`` as a value."""

    def __init__(self, *args, **kwargs) -> None:  # noqa: ANN002, ANN003 - argparse's own
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = NEGATIVE_NUMBER

    def error(self, message: str) -> NoReturn:
        """Print one sentence on standard error and exit with status 2."""
        self.exit(2, f"{self.prog}: {message} (see '{self.prog} --help')\n")


def _finite_floats(parser: argparse.ArgumentParser) -> None:
    """Make every float option of ``parser`` and its commands refuse NaN and infinities."""
    for action in parser._actions:
        if action.type is float:
            action.type = finite_float
        if isinstance(action, argparse._SubParsersAction):
            for command in action.choices.values():
                _finite_floats(command)


VERBOSITY = {0: logging.WARNING, 1: logging.INFO}
"""Log level by the count of ``-v`` (before or after the command); more is DEBUG."""


def _verbosity_parent() -> argparse.ArgumentParser:
    parent = argparse.ArgumentParser(add_help=False)
    parent.add_argument("--verbose", "-v", action="count", default=0, dest="verbose_after",
                        help="log progress to stderr (-vv: debug, with the traceback of an "
                        "internal error)")
    return parent


class _Registrar:
    """The subparsers action as a command module sees it.

    Adds the one-line help of :data:`COMMANDS` and ``-v``/``-vv`` to every command, so
    that a module only describes its own options.
    """

    def __init__(self, action: argparse._SubParsersAction) -> None:
        self._action = action
        self._parent = _verbosity_parent()

    def add_parser(self, name: str, **kwargs: Any) -> argparse.ArgumentParser:
        if name not in COMMANDS:
            raise KeyError(f"command '{name}' is missing from pinflex.cli.main.COMMANDS")
        kwargs.setdefault("help", COMMANDS[name].help)
        kwargs["parents"] = [*kwargs.get("parents", ()), self._parent]
        return self._action.add_parser(name, **kwargs)


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The argument parser; ``command``'s module registers its full parser.

    Args:
        command: the command to be run; ``None`` (or an unknown name) gives the
            parser of ``pinflex --help``, which imports no command module.
    """
    from pinflex._version import __version__

    parser = Parser(
        prog="pinflex",
        description="Dynamics of rigid-flexible coupled parallel robots (linear Delta).",
    )
    parser.add_argument("--verbose", "-v", action="count", default=0,
                        help="log progress to stderr (-vv: debug, with the traceback of an "
                        "internal error); also accepted after the command")
    parser.add_argument("--version", action="version", version=f"pinflex {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    registrar = _Registrar(sub)
    loaded = COMMANDS[command].module if command in COMMANDS else None
    for name, (module, help_) in COMMANDS.items():
        if module != loaded:
            registrar.add_parser(name, help=help_)
        elif name not in sub.choices:
            importlib.import_module(f"{__package__}.{module}").register(registrar)
    _finite_floats(parser)
    return parser


def _command_of(argv: Sequence[str]) -> str | None:
    """The first argument that is not an option (the top level has no valued options)."""
    return next((a for a in argv if not a.startswith("-")), None)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit status (also for a usage error or --help)."""
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser(_command_of(argv))
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # a usage error (2, one line written), --help or --version (0)
        return exc.code if isinstance(exc.code, int) else 2
    if args.command is None:
        parser.print_help()
        return 2
    verbosity = args.verbose + getattr(args, "verbose_after", 0)
    logging.basicConfig(
        level=VERBOSITY.get(verbosity, logging.DEBUG),
        format="%(levelname)s %(name)s: %(message)s",
        stream=sys.stderr,
    )
    terminated: list[int] = []
    previous = _on_sigterm(terminated)
    try:
        status = args.func(args)
    except KeyboardInterrupt:
        sys.stderr.write(f"pinflex {args.command}: "
                         f"{'terminated' if terminated else 'interrupted'}\n")
        status = 130
    except BAD_INPUT as exc:
        sys.stderr.write(f"pinflex {args.command}: {exc}\n")
        return 2
    except PinflexError as exc:
        sys.stderr.write(f"pinflex {args.command}: {exc}\n")
        return 1
    except Exception as exc:  # noqa: BLE001 - the command line reports, never tracebacks
        logging.getLogger(__name__).debug("internal error", exc_info=True)
        sys.stderr.write(f"pinflex {args.command}: internal error: {type(exc).__name__}: {exc}\n")
        return 1
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)
    status = int(status or 0)
    if terminated and status == 130:
        return 128 + signal.SIGTERM  # 143: ended by SIGTERM, like Ctrl-C
    return status


def _on_sigterm(received: list[int]):
    """Make SIGTERM end the run as Ctrl-C does (KeyboardInterrupt); the previous handler.

    Returns None when not in the main thread (a handler cannot be installed there).
    """
    if threading.current_thread() is not threading.main_thread():
        return None

    def handler(signum: int, frame: object) -> None:
        received.append(signum)
        raise KeyboardInterrupt

    return signal.signal(signal.SIGTERM, handler)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
